//! `digitus reconstruct` runs the pipeline on PLY files written by `digitus scan` (labelled
//! laser clouds, per-phalanx laser files, coloured white-light clouds): its JSON has the
//! documented shape and angles that match the scans' truth files; an unreadable file fails
//! its pose alone, with exit code 1.

use crate::common;

use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn scan(dir: &Path, instrument: &str, motor: f64) -> std::path::PathBuf {
    let out = dir.join(format!("{instrument}_{motor}.ply"));
    let st = Command::new(common::bin())
        .args(["scan", "scenarios/ideal.toml", "--instrument", instrument])
        .args(["--motor-deg", &motor.to_string(), "--out"])
        .arg(&out)
        .current_dir(common::root())
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    out
}

fn truth(ply: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(ply.with_extension("truth.json")).unwrap()).unwrap()
}

fn reconstruct(args: &[&str], files: &[&Path]) -> (std::process::ExitStatus, Value, String) {
    let out = Command::new(common::bin())
        .args(["reconstruct", "--finger", "scenarios/ideal.toml", "--json"])
        .args(args)
        .args(files)
        .current_dir(common::root())
        .output()
        .unwrap();
    let doc = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (
        out.status,
        doc,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Largest difference between the reconstructed angles and the truth files' (the proximal
/// relative to the first pose's), degrees.
fn worst_error(doc: &Value, truths: &[Value]) -> f64 {
    let poses = doc["poses"].as_array().unwrap();
    let p0 = truths[0]["joint_deg"]["proximal"].as_f64().unwrap();
    let mut worst: f64 = 0.0;
    for (pose, t) in poses.iter().zip(truths) {
        for name in ["proximal", "medial", "distal"] {
            let got = pose["joint_deg"][name].as_f64().unwrap();
            let mut want = t["joint_deg"][name].as_f64().unwrap();
            if name == "proximal" {
                want -= p0;
            }
            worst = worst.max((got - want).abs());
        }
    }
    worst
}

#[test]
fn laser_and_white_light_files_reconstruct_to_their_truth() {
    let dir = tempfile::tempdir().unwrap();
    for (instrument, limit) in [("laser", 0.01), ("white_light", 0.1)] {
        let files: Vec<_> = [0.0, 90.0, 180.0]
            .iter()
            .map(|&m| scan(dir.path(), instrument, m))
            .collect();
        let truths: Vec<Value> = files.iter().map(|f| truth(f)).collect();
        let refs: Vec<&Path> = files.iter().map(|f| f.as_path()).collect();
        let (status, doc, err) = reconstruct(&["--instrument", instrument], &refs);
        assert!(status.success(), "{instrument}: {err}");
        assert_eq!(doc["instrument"], instrument);
        assert_eq!(doc["method"], "paper");
        assert_eq!(doc["reference_pose"], 0);
        let poses = doc["poses"].as_array().unwrap();
        assert_eq!(poses.len(), 3);
        for p in poses {
            assert_eq!(p["status"], "ok");
            assert_eq!(p["axes"].as_array().unwrap().len(), 3);
            let d = &p["diagnostics"];
            for key in [
                "residual_rms_mm",
                "robust_sigma_mm",
                "coplanarity_mm",
                "hinge_gap_mm",
                "evaluations",
                "converged",
                "condition_number",
            ] {
                assert!(!d[key].is_null(), "diagnostics.{key} missing");
            }
            assert_eq!(d["converged"], true);
        }
        let worst = worst_error(&doc, &truths);
        assert!(worst < limit, "{instrument}: off by {worst}°");

        // The chain formulation from the command line agrees.
        let (status, chain, _) =
            reconstruct(&["--instrument", instrument, "--method", "chain"], &refs);
        assert!(status.success());
        assert_eq!(chain["method"], "chain");
        assert!(worst_error(&chain, &truths) < limit);
    }
}

#[test]
fn per_phalanx_laser_files_and_an_unreadable_file() {
    let dir = tempfile::tempdir().unwrap();
    let labelled = scan(dir.path(), "laser", 144.0);
    // Split the labelled file into three per-phalanx ASCII PLYs.
    let cloud = digitus::exchange::read_ply(&std::fs::read(&labelled).unwrap(), "x").unwrap();
    let labels = cloud.labels.clone().unwrap();
    let mut parts = Vec::new();
    for (j, name) in ["proximal", "medial", "distal"].iter().enumerate() {
        let part = digitus::exchange::PlyCloud {
            points: cloud
                .points
                .iter()
                .zip(&labels)
                .filter(|(_, l)| **l == j as i32)
                .map(|(p, _)| *p)
                .collect(),
            labels: None,
            colours: None,
            comments: vec![],
        };
        let path = dir.path().join(format!("{name}.ply"));
        std::fs::write(
            &path,
            digitus::exchange::write_ply(&part, digitus::exchange::PlyEncoding::Ascii).unwrap(),
        )
        .unwrap();
        parts.push(path);
    }
    let (status, doc, err) = reconstruct(
        &[
            "--instrument",
            "laser",
            "--proximal",
            parts[0].to_str().unwrap(),
            "--medial",
            parts[1].to_str().unwrap(),
            "--distal",
            parts[2].to_str().unwrap(),
        ],
        &[],
    );
    assert!(status.success(), "{err}");
    let (_, whole, _) = reconstruct(&["--instrument", "laser"], &[&labelled]);
    for name in ["medial", "distal"] {
        let a = doc["poses"][0]["joint_deg"][name].as_f64().unwrap();
        let b = whole["poses"][0]["joint_deg"][name].as_f64().unwrap();
        assert!((a - b).abs() < 1e-9, "{name}: {a} vs {b}");
    }

    // An unreadable file: its pose fails, the other is reported, exit code 1.
    let missing = dir.path().join("missing.ply");
    let (status, doc, err) = reconstruct(&["--instrument", "laser"], &[&labelled, &missing]);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("1 of 2 poses failed"), "{err}");
    assert_eq!(doc["poses"][0]["status"], "ok");
    assert_eq!(doc["poses"][1]["status"], "failed");
    assert!(
        doc["poses"][1]["error"]
            .as_str()
            .unwrap()
            .contains("missing.ply")
    );
    // A white-light file given as laser: the error names the file and the missing labels.
    let wl = scan(dir.path(), "white_light", 0.0);
    let (status, doc, _) = reconstruct(&["--instrument", "laser"], &[&wl]);
    assert_eq!(status.code(), Some(1));
    let e = doc["poses"][0]["error"].as_str().unwrap();
    assert!(
        e.contains("white_light_0.ply") && e.contains("label"),
        "{e}"
    );
}
