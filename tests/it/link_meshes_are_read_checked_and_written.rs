//! Link meshes: `digitus mesh` writes each link as the scanners see it; a scenario's
//! `[phalanges.<name>] mesh` reads one back (relative to the file that names it) and the
//! scanners see the same link; a broken mesh is refused naming the scenario, the key, the
//! mesh file and the fault.

use std::path::{Path, PathBuf};

use digitus::run::Run;
use digitus::scenario::load_file;

use crate::common::{digitus, root, succeeds};

/// The medial phalanx of paper.toml as built and on its pins (without their friction), every
/// other link nominal, at ci/ideal.toml's sampling: `dir/asbuilt.toml`.
fn medial_as_built(dir: &Path) -> PathBuf {
    let paper = std::fs::read_to_string(root().join("scenarios/paper.toml")).unwrap();
    let start = paper.find("[phalanges.medial.as_built]").unwrap();
    let end = start + paper[start..].find("\n[phalanges.distal]").unwrap();
    let path = dir.join("asbuilt.toml");
    std::fs::write(
        &path,
        format!(
            "extends = \"{}\"\nname = \"asbuilt\"\n\n{}\n",
            root().join("scenarios/ci/ideal.toml").display(),
            // The link's geometry and its seat on the pins, not the pin's friction (ci/ideal's
            // finger is the friction-free one).
            paper[start..end]
                .lines()
                .filter(|l| !l.starts_with("radius_mm") && !l.starts_with("friction_coefficient"))
                .collect::<Vec<_>>()
                .join("\n")
        ),
    )
    .unwrap();
    path
}

/// `dir/name`: ci/ideal.toml with the medial link read from `mesh` (as written).
fn with_mesh(dir: &Path, name: &str, mesh: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(
        &path,
        format!(
            "extends = \"{}\"\nname = \"meshed\"\n\n[phalanges.medial]\nmesh = \"{mesh}\"\n",
            root().join("scenarios/ci/ideal.toml").display()
        ),
    )
    .unwrap();
    path
}

#[test]
fn a_written_link_read_back_is_the_link_the_scanners_saw() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = medial_as_built(tmp.path());
    let meshes = tmp.path().join("meshes");
    let out = succeeds(digitus([
        "mesh".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        meshes.as_os_str(),
    ]));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("medial.stl"), "{stdout}");
    for p in ["proximal", "medial", "distal"] {
        assert!(meshes.join(format!("{p}.stl")).is_file(), "{p}.stl");
    }
    // Read back relative to the scenario that names it. The mesh holds the body where it sits
    // off its pins (the pin offset); the pin's clearance is the scenario's to say again.
    let a = load_file(&scenario).unwrap();
    let clearance = a.phalanges.medial.pin.clearance_mm;
    assert!(clearance > 0.0 && a.phalanges.medial.pin.offset_mm != [0.0; 2]);
    let meshed = tmp.path().join("meshed.toml");
    std::fs::write(
        &meshed,
        format!(
            "extends = \"{}\"\nname = \"meshed\"\n\n[phalanges.medial]\nmesh = \"meshes/medial.stl\"\n\n[phalanges.medial.pin]\nclearance_mm = {clearance}\n",
            root().join("scenarios/ci/ideal.toml").display()
        ),
    )
    .unwrap();
    let b = load_file(&meshed).unwrap();
    assert!(
        b.phalanges
            .medial
            .mesh
            .as_ref()
            .unwrap()
            .triangles
            .is_some()
    );
    let ra = Run::new(&a).report().unwrap();
    let rb = Run::new(&b).report().unwrap();
    // The STL holds single-precision vertices (about 1e-6 mm here): the scans differ by that,
    // and by the noise draws a flipped silhouette ray shifts, not by the link.
    for (src, pa) in ra.summary.rms_error_deg.iter() {
        let pb = &rb.summary.rms_error_deg[src];
        for (p, x) in pa.iter() {
            let (x, y) = (x.unwrap_or(f64::NAN), pb[p].unwrap_or(f64::NAN));
            assert!(
                (x - y).abs() <= 0.05 * x.abs() + 2e-4,
                "{src} {p}: as built {x}°, read back {y}°"
            );
        }
    }
    // The as-built medial link is not the ideal one: its error is far above the ideal floor.
    let ideal = Run::new(&load_file(&root().join("scenarios/ci/ideal.toml")).unwrap())
        .report()
        .unwrap();
    let laser = |r: &digitus::score::RunReport| r.summary.rms_error_deg.laser.medial.unwrap();
    assert!(
        laser(&ra) > 10.0 * laser(&ideal),
        "as built {}°, ideal {}°",
        laser(&ra),
        laser(&ideal)
    );
}

/// A binary STL's triangles, rewritten by `f` on each triangle's nine coordinates.
fn rewrite_stl(bytes: &[u8], f: impl Fn(&mut [f32; 9])) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for t in out[84..].chunks_exact_mut(50) {
        let mut v = [0f32; 9];
        for (k, c) in v.iter_mut().enumerate() {
            let at = 12 + 4 * k;
            *c = f32::from_le_bytes(t[at..at + 4].try_into().unwrap());
        }
        f(&mut v);
        for (k, c) in v.iter().enumerate() {
            let at = 12 + 4 * k;
            t[at..at + 4].copy_from_slice(&c.to_le_bytes());
        }
    }
    out
}

#[test]
fn a_broken_mesh_is_refused_naming_the_key_the_file_and_the_fault() {
    let tmp = tempfile::tempdir().unwrap();
    let meshes = tmp.path().join("meshes");
    succeeds(digitus([
        "mesh".as_ref(),
        root().join("scenarios/paper.toml").as_os_str(),
        "--out".as_ref(),
        meshes.as_os_str(),
    ]));
    let good = std::fs::read(meshes.join("medial.stl")).unwrap();
    let n = (good.len() - 84) / 50;
    let mut open = good[..84 + 50 * (n - 1)].to_vec();
    open[80..84].copy_from_slice(&((n - 1) as u32).to_le_bytes());
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "truncated.stl",
            good[..good.len() - 20].to_vec(),
            "truncated",
        ),
        ("open.stl", open, "not a closed surface"),
        (
            "metres.stl",
            rewrite_stl(&good, |v| v.iter_mut().for_each(|c| *c *= 1e-3)),
            "implausibly scaled",
        ),
        (
            "inches.stl",
            rewrite_stl(&good, |v| v.iter_mut().for_each(|c| *c /= 25.4)),
            "implausibly scaled",
        ),
        (
            "elsewhere.stl",
            rewrite_stl(&good, |v| {
                for k in 0..3 {
                    v[3 * k] += 100.0;
                }
            }),
            "implausibly scaled or placed",
        ),
        (
            "inside_out.stl",
            rewrite_stl(&good, |v| {
                for k in 0..3 {
                    v.swap(3 + k, 6 + k);
                }
            }),
            "inside out",
        ),
        (
            "nan.stl",
            rewrite_stl(&good, |v| v[4] = f32::NAN),
            "expected finite coordinates",
        ),
        ("empty.stl", Vec::new(), "not a readable STL file"),
    ];
    for (name, bytes, fault) in cases {
        std::fs::write(meshes.join(name), &bytes).unwrap();
        let scenario = with_mesh(
            tmp.path(),
            &format!("{name}.toml"),
            &format!("meshes/{name}"),
        );
        let out = digitus(["validate".as_ref(), scenario.as_os_str()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(
            stderr.contains(&format!("{name}.toml:5:")),
            "{name}: the scenario and line: {stderr}"
        );
        assert!(stderr.contains("phalanges.medial.mesh"), "{name}: {stderr}");
        assert!(stderr.contains(name), "{name}: the mesh file: {stderr}");
        assert!(
            stderr.contains(fault),
            "{name}: expected `{fault}`: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // A file that is not there, and a device.
    for (mesh, fault) in [
        ("meshes/absent.stl", "cannot read"),
        ("/dev/zero", "expected a regular file"),
    ] {
        let scenario = with_mesh(tmp.path(), "missing.toml", mesh);
        let out = digitus(["validate".as_ref(), scenario.as_os_str()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(fault) && stderr.contains(mesh), "{stderr}");
    }
    // A mesh and as-built features for one link: one or the other.
    let both = tmp.path().join("both.toml");
    std::fs::write(
        &both,
        format!(
            "extends = \"{}\"\n\n[phalanges.medial]\nmesh = \"meshes/medial.stl\"\n",
            root().join("scenarios/paper.toml").display()
        ),
    )
    .unwrap();
    let out = digitus(["validate".as_ref(), both.as_os_str()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("either a mesh or as-built features"),
        "{stderr}"
    );
}
