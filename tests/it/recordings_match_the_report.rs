//! The rerun recording of `digitus run` and `digitus montecarlo`: decoded here in Rust, it
//! holds the documented entities, its time series carry report.json's values exactly, and it
//! is complete (footer and all) also when the command is interrupted with Ctrl-C.

use crate::common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::common::{digitus, quick_with, succeeds};
use digitus::report::rr;
use re_log_encoding::DecoderApp;
use rr::external::re_log_types::{LogMsg, StoreKind};
use rr::log::Chunk;
use serde_json::Value;

/// What a recording holds, decoded.
struct Decoded {
    /// Entity paths of the recording store (not the blueprint's).
    entities: BTreeSet<String>,
    /// Per time-series entity: (timeline value, scalar) on `timeline`.
    series: BTreeMap<String, Vec<(i64, f64)>>,
    /// Text documents by entity.
    texts: BTreeMap<String, String>,
    /// Points of `world/scan/laser/<phalanx>` per `motor_deg`, summed over the phalanges.
    laser_points: BTreeMap<i64, usize>,
    blueprint_messages: usize,
    /// Triangles of the meshes logged at each entity (the links as the scanners saw them).
    mesh_triangles: BTreeMap<String, usize>,
    /// Whether the file ends with its footer (the manifest of every chunk).
    has_footer: bool,
}

fn decode(path: &Path, timeline: &'static str) -> Decoded {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut it = DecoderApp::decode_lazy(std::io::BufReader::new(file));
    let mut d = Decoded {
        entities: BTreeSet::new(),
        series: BTreeMap::new(),
        texts: BTreeMap::new(),
        laser_points: BTreeMap::new(),
        blueprint_messages: 0,
        mesh_triangles: BTreeMap::new(),
        has_footer: false,
    };
    let triangles = rr::Mesh3D::descriptor_triangle_indices().component;
    let scalars = rr::Scalars::descriptor_scalars().component;
    let text = rr::TextDocument::descriptor_text().component;
    let positions = rr::Points3D::descriptor_positions().component;
    for msg in &mut it {
        let msg = msg.unwrap_or_else(|e| panic!("{}: undecodable: {e}", path.display()));
        let LogMsg::ArrowMsg(store, arrow) = msg else {
            continue;
        };
        if store.kind() == StoreKind::Blueprint {
            d.blueprint_messages += 1;
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
        let entity = chunk.entity_path().to_string();
        let entity = entity.trim_start_matches('/').to_string();
        d.entities.insert(entity.clone());
        let times: Option<Vec<i64>> = chunk
            .timelines()
            .get(&rr::TimelineName::from(timeline))
            .map(|t| t.times_raw().to_vec());
        if let Some(times) = &times {
            let values: Vec<Vec<f64>> = chunk
                .iter_component::<rr::components::Scalar>(scalars)
                .map(|batch| batch.iter().map(|s| s.0.0).collect())
                .collect();
            for (t, v) in times.iter().zip(&values) {
                if let [v] = v.as_slice() {
                    d.series.entry(entity.clone()).or_default().push((*t, *v));
                }
            }
            if entity.starts_with("world/scan/laser/") {
                for (t, batch) in times
                    .iter()
                    .zip(chunk.iter_component::<rr::components::Position3D>(positions))
                {
                    *d.laser_points.entry(*t).or_default() += batch.len();
                }
            }
        }
        for batch in chunk.iter_component::<rr::components::TriangleIndices>(triangles) {
            *d.mesh_triangles.entry(entity.clone()).or_default() += batch.len();
        }
        for batch in chunk.iter_component::<rr::components::Text>(text) {
            if let Some(t) = batch.first() {
                d.texts.insert(entity.clone(), t.as_str().to_string());
            }
        }
    }
    d.has_footer = it.rrd_manifests().is_ok_and(|m| !m.is_empty());
    for v in d.series.values_mut() {
        v.sort_by_key(|(t, _)| *t);
    }
    d
}

/// Whether the file decodes to its end and carries its footer.
fn complete(path: &Path) -> bool {
    let file = std::fs::File::open(path).unwrap();
    let mut it = DecoderApp::decode_lazy(std::io::BufReader::new(file));
    for msg in &mut it {
        if msg.is_err() {
            return false;
        }
    }
    it.rrd_manifests().is_ok_and(|m| !m.is_empty())
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

const SOURCES: [&str; 3] = ["laser", "white_light", "inclinometer"];
const PHALANGES: [&str; 3] = ["proximal", "medial", "distal"];

#[test]
fn run_recording_holds_the_layout_and_report_values() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = quick_with(tmp.path(), "s.toml", "");
    let out = tmp.path().join("out");
    let stdout = succeeds(digitus([
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]))
    .stdout;
    let rrd = out.join("recording.rrd");
    assert!(String::from_utf8_lossy(&stdout).contains("recording.rrd"));
    let partial: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .collect();
    assert!(partial.is_empty(), "left behind: {partial:?}");
    let d = decode(&rrd, "motor_deg");
    assert!(d.has_footer, "the recording has no footer");
    assert!(complete(&rrd));
    // The check itself: a recording cut short is not complete.
    let bytes = std::fs::read(&rrd).unwrap();
    let cut = tmp.path().join("cut.rrd");
    std::fs::write(&cut, &bytes[..bytes.len() - 64]).unwrap();
    assert!(!complete(&cut), "a truncated recording passed as complete");
    assert!(d.blueprint_messages > 0, "no blueprint in the recording");

    assert!(d.entities.contains("world/scan/white_light/cloud"));
    for p in PHALANGES {
        assert!(
            d.entities.contains(&format!("world/scan/laser/{p}")),
            "laser {p}"
        );
    }
    for s in ["laser", "white_light"] {
        assert!(
            d.entities.contains(&format!("world/scan/{s}")),
            "{s} placement"
        );
        assert!(d.entities.contains(&format!("world/fit/{s}/fingertip")));
        for p in PHALANGES {
            assert!(
                d.entities.contains(&format!("world/fit/{s}/{p}")),
                "fit {s} {p}"
            );
        }
    }
    for s in SOURCES {
        assert!(d.entities.contains(&format!("world/truth/{s}/fingertip")));
        for p in PHALANGES {
            assert!(
                d.entities.contains(&format!("world/truth/{s}/{p}")),
                "truth {s} {p}"
            );
            // The link as the scanners saw it: its mesh (here the nominal cylinder, tessellated
            // at 1 mm: hundreds of triangles), once.
            let n = d
                .mesh_triangles
                .get(&format!("world/truth/{s}/{p}"))
                .copied();
            assert!(
                n.is_some_and(|n| n > 300),
                "truth {s} {p}: mesh of {n:?} triangles"
            );
        }
    }
    assert!(d.entities.contains("world"));
    let summary = d.texts.get("summary").expect("a summary document");

    let report = json(&out.join("report.json"));
    assert!(summary.contains(report["scenario"].as_str().unwrap()));
    let poses = report["poses"].as_array().unwrap();
    // Every time series carries report.json's value at every pose, bit for bit.
    let mut checked = 0;
    for s in SOURCES {
        for p in PHALANGES {
            for (entity, key) in [
                (format!("angles/{s}/{p}"), "measured_deg"),
                (format!("truth/{s}/{p}"), "truth_deg"),
                (format!("error/{s}/{p}"), "error_deg"),
            ] {
                let series = d
                    .series
                    .get(&entity)
                    .unwrap_or_else(|| panic!("no {entity}"));
                let expected: Vec<(i64, f64)> = poses
                    .iter()
                    .filter_map(|pose| {
                        let v = pose["sources"][s][key][p].as_f64()?;
                        Some((pose["motor_deg"].as_f64().unwrap().round() as i64, v))
                    })
                    .collect();
                assert_eq!(series, &expected, "{entity}");
                checked += series.len();
            }
        }
    }
    for p in PHALANGES {
        let entity = format!("std_dev/{p}");
        let expected: Vec<(i64, f64)> = poses
            .iter()
            .filter_map(|pose| {
                Some((
                    pose["motor_deg"].as_f64().unwrap().round() as i64,
                    pose["std_dev_deg"][p].as_f64()?,
                ))
            })
            .collect();
        assert_eq!(d.series.get(&entity), Some(&expected), "{entity}");
        checked += expected.len();
    }
    assert!(checked >= 6 * 30, "only {checked} values compared");
    // One laser cloud per pose, each with points.
    assert_eq!(d.laser_points.len(), poses.len());
    assert!(
        d.laser_points.values().all(|&n| n > 1000),
        "{:?}",
        d.laser_points
    );

    // --no-rrd: no recording.
    let out2 = tmp.path().join("out2");
    succeeds(digitus([
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        out2.as_os_str(),
        "--no-rrd".as_ref(),
    ]));
    assert!(out2.join("report.json").exists());
    assert!(!out2.join("recording.rrd").exists());

    // A URL that is not one is bad input, named.
    let bad = digitus([
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        out2.as_os_str(),
        "--connect".as_ref(),
        "not a url".as_ref(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--connect"));
}

#[test]
fn interrupted_study_leaves_a_complete_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = quick_with(tmp.path(), "s.toml", "");
    let out = tmp.path().join("study");
    let child = std::process::Command::new(common::bin())
        .args(["montecarlo".as_ref(), scenario.as_os_str()])
        .args(["--trials", "400", "--threads", "1", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let trials = out.join("trials.jsonl");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&trials).map_or(0, |t| t.lines().count()) < 2 {
        assert!(
            started.elapsed().as_secs() < 300,
            "no trial finished in 300 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // A second process on the same folder stops at once: the study holds its lock.
    let second = common::digitus([
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(second.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&second.stderr).contains("another digitus process"));
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let output = child.wait_with_output().unwrap();
    assert_eq!(
        output.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let rrd = out.join("recording.rrd");
    assert!(String::from_utf8_lossy(&output.stderr).contains("recording.rrd"));
    let d = decode(&rrd, "trial");
    assert!(d.has_footer, "the interrupted recording has no footer");
    assert!(complete(&rrd));
    // Every trial in trials.jsonl at the interruption is in the recording, with its value.
    let records: Vec<Value> = std::fs::read_to_string(&trials)
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let series = d
        .series
        .get("trial/std_dev_mean/medial")
        .expect("trial series");
    assert!(series.len() >= 2);
    for r in &records {
        let t = r["trial"].as_i64().unwrap();
        let v = r["std_dev_mean_deg"]["medial"].as_f64().unwrap();
        assert!(
            series.contains(&(t, v)),
            "trial {t} ({v}) missing from {series:?}"
        );
    }
}

#[test]
fn a_failed_run_keeps_a_complete_recording_and_no_temporary_files() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = quick_with(tmp.path(), "s.toml", "");
    let out = tmp.path().join("out");
    // report.json cannot be written: a folder stands in its place.
    std::fs::create_dir_all(out.join("report.json").join("x")).unwrap();
    let run = digitus([
        "run".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(run.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&run.stderr).contains("report.json"));
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        // The folder's lock stays, by design (README: outputs); nothing else hidden may.
        .filter(|n| n.starts_with('.') && n != ".digitus.lock")
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
    assert!(complete(&out.join("recording.rrd")));
}

/// Ctrl-C at any moment of a run, the final flush included: the process ends with 0 or 130,
/// and what it leaves is a complete recording or none, never a partial file.
#[test]
fn a_run_interrupted_at_any_moment_leaves_a_complete_recording_or_none() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = quick_with(tmp.path(), "s.toml", "");
    for k in 0..15u64 {
        let out = tmp.path().join(format!("run{k}"));
        let mut child = std::process::Command::new(common::bin())
            .args(["run".as_ref(), scenario.as_os_str(), "--out".as_ref()])
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(100 + 100 * k));
        let _ = std::process::Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        // Before any recording starts, Ctrl-C's default action ends the process (SIGINT).
        use std::os::unix::process::ExitStatusExt;
        assert!(
            matches!(status.code(), Some(0) | Some(130)) || status.signal() == Some(2),
            "interrupt {k}: {status:?}"
        );
        let names: Vec<String> = std::fs::read_dir(&out)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        assert!(
            !names.iter().any(|n| n.ends_with(".partial")),
            "interrupt {k} left {names:?}"
        );
        let rrd = out.join("recording.rrd");
        if rrd.exists() {
            assert!(complete(&rrd), "interrupt {k}: an incomplete recording");
        }
    }
}
