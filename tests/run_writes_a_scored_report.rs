//! `digitus run` on paper.toml with a fixed seed writes report.json in the documented shape,
//! poses.csv (one row per pose, source and phalanx) and the SVG figures; every source measures every pose; the
//! nominal finger's fitted laws follow eq. 10 (R² ≥ 0.98) and give the paper's sequence of
//! five motion ranges.

mod common;

use std::process::Command;

use serde_json::Value;

#[test]
fn run_writes_report_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(common::bin())
        .args(["run", "scenarios/paper.toml", "--seed", "7", "--out"])
        .arg(dir.path())
        .current_dir(common::root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("std dev mean (Fig. 11)"), "{stdout}");

    let r: Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("report.json")).unwrap()).unwrap();
    assert_eq!(r["scenario"], "paper");
    assert_eq!(r["seed"], 7);
    let poses = r["poses"].as_array().unwrap();
    assert_eq!(poses.len(), 11);
    let names = ["proximal", "medial", "distal"];
    for (k, p) in poses.iter().enumerate() {
        assert_eq!(p["motor_deg"].as_f64().unwrap(), 18.0 * k as f64);
        for src in ["laser", "white_light", "inclinometer"] {
            let s = &p["sources"][src];
            assert!(s["failure"].is_null(), "{src} pose {k}: {}", s["failure"]);
            for n in names {
                let t = s["truth_deg"][n].as_f64().unwrap();
                let m = s["measured_deg"][n].as_f64().unwrap();
                let e = s["error_deg"][n].as_f64().unwrap();
                assert!((m - t - e).abs() < 1e-9);
            }
        }
        for n in names {
            assert!(p["std_dev_deg"][n].as_f64().unwrap() >= 0.0);
        }
    }
    // The reference pose: every source's proximal angle starts at zero.
    for src in ["laser", "white_light", "inclinometer"] {
        assert_eq!(poses[0]["sources"][src]["measured_deg"]["proximal"], 0.0);
    }
    let sm = &r["summary"];
    for n in names {
        assert!(
            sm["std_dev_mean_deg"][n].as_f64().unwrap()
                <= sm["std_dev_peak_deg"][n].as_f64().unwrap()
        );
        // The laser is the reference instrument: well inside the issue 3 targets here too.
        assert!(sm["rms_error_deg"]["laser"][n].as_f64().unwrap() < 0.1);
        assert!(sm["rms_error_deg"]["white_light"][n].as_f64().unwrap() < 0.5);
    }
    for n in names {
        let law = &r["logistic"]["truth"][n];
        assert!(law["r_squared"].as_f64().unwrap() >= 0.98, "{n}: {law}");
        for k in ["a", "b", "c", "d"] {
            assert!(law["coefficients"][k].is_number());
        }
    }
    let seq: Vec<Vec<bool>> = r["ranges"]["truth"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            m["rotating"]
                .as_array()
                .unwrap()
                .iter()
                .map(|b| b.as_bool().unwrap())
                .collect()
        })
        .collect();
    let paper: Vec<Vec<bool>> = digitus::paper::MOTION_RANGES
        .iter()
        .map(|m| m.2.to_vec())
        .collect();
    assert_eq!(seq, paper, "the nominal finger's motion ranges");
    assert_eq!(r["fingertip"].as_array().unwrap().len(), 11);

    for name in [
        "angles",
        "std_dev",
        "logistic_proximal",
        "logistic_medial",
        "logistic_distal",
        "derivatives",
        "fingertip",
    ] {
        let svg = std::fs::read_to_string(dir.path().join("plots").join(format!("{name}.svg")))
            .unwrap_or_else(|e| panic!("plots/{name}.svg: {e}"));
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name}"
        );
        assert!(
            svg.contains("<text") && svg.contains("<polyline"),
            "{name}: labels and lines"
        );
        if !matches!(name, "std_dev" | "derivatives") {
            assert!(svg.contains("<circle"), "{name}: the measured points");
        }
    }
    let csv = std::fs::read_to_string(dir.path().join("poses.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 11 * 3 * 3);
    assert!(lines[0].starts_with("motor_deg,source,phalanx,truth_deg,measured_deg,error_deg"));
}

/// A source whose every pose fails (here the white light, with the proximal phalanx painted
/// the table's colour) is reported as failed pose by pose; the other sources, the standard
/// deviations (from the two left) and the rest of the report still complete.
#[test]
fn a_failing_source_is_reported_and_the_run_completes() {
    let mut s = common::paper();
    s.instruments.white_light.colours[0] = s.instruments.white_light.colours[4];
    let r = digitus::score::score_run(&s, 7).unwrap();
    assert_eq!(r.summary.failed_poses, 11);
    for p in &r.poses {
        let wl = &p.sources.white_light;
        assert!(wl.measured_deg.is_none());
        let why = wl.failure.as_deref().unwrap();
        assert!(why.contains("proximal"), "{why}");
        assert!(p.sources.laser.measured_deg.is_some());
        assert!(p.sources.inclinometer.measured_deg.is_some());
        assert!(
            p.std_dev_deg.medial.is_some(),
            "two sources still give a spread"
        );
    }
    assert!(r.logistic.white_light.medial.is_none());
    assert!(r.logistic.laser.medial.is_some());
    assert!(r.summary.rms_error_deg.white_light.medial.is_none());
}
