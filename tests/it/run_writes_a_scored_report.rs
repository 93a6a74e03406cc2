//! `digitus run` on ideal.toml (paper.toml's finger as perfect cylinders, on which issue 4 tuned
//! the variation) with its own (fixed) seed reproduces Fig. 11 and Table 1 (issue 4's target) and
//! writes report.json in the documented shape, poses.csv (one row per pose, source and phalanx) and
//! the SVG figures; every source measures every pose; the nominal finger's fitted laws follow eq.
//! 10 (R² ≥ 0.98) and give the paper's sequence of five motion ranges.

use crate::common;

use std::process::Command;

use serde_json::Value;

#[test]
fn run_writes_the_report_and_reproduces_the_paper_on_the_scenario_seed() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(common::bin())
        .args(["run", "scenarios/ideal.toml", "--out"])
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
    assert_eq!(r["scenario"], "ideal");
    // The scenario's own seed: the fixed seed the reproduction target is checked on.
    let scenario =
        digitus::scenario::load_file(&common::root().join("scenarios/ideal.toml")).unwrap();
    assert_eq!(r["seed"], scenario.seed);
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
            assert!(law[k].is_number(), "{n}: {law}");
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
    // The reproduction target of issue 4, from the report's own numbers: Fig. 11's means below
    // 3°, its peaks near 5.5° (medial) and 5° (distal) within ±1.5°, and every source's
    // logistic R² at least 0.98 (Table 1: 0.986–0.995).
    for n in names {
        let mean = sm["std_dev_mean_deg"][n].as_f64().unwrap();
        assert!(mean < 3.0, "Fig. 11 mean, {n}: {mean}");
    }
    let medial = sm["std_dev_peak_deg"]["medial"].as_f64().unwrap();
    assert!((medial - 5.5).abs() <= 1.5, "Fig. 11 medial peak {medial}");
    let distal = sm["std_dev_peak_deg"]["distal"].as_f64().unwrap();
    assert!((distal - 5.0).abs() <= 1.5, "Fig. 11 distal peak {distal}");
    for src in ["laser", "white_light", "inclinometer"] {
        for n in names {
            let r2 = r["logistic"][src][n]["r_squared"].as_f64().unwrap();
            assert!(r2 >= 0.98, "logistic R² {src} {n}: {r2}");
        }
    }
    // The report says the same of itself, check by check.
    let checks = r["reproduction"]["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 3 + 2 + 9);
    assert!(checks.iter().all(|c| c["pass"] == true), "{checks:?}");
    assert_eq!(r["reproduction"]["pass"], true);
    assert!(
        stdout.contains("reproduces Fig. 11 and Table 1: yes"),
        "{stdout}"
    );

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
    let mut s = common::ideal();
    s.instruments.white_light.colours[0] = s.instruments.white_light.colours[4];
    let r = digitus::run::Run::new(&s).seed(7).report().unwrap();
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
    assert!(r.logistic.sources.white_light.medial.is_none());
    assert!(r.logistic.sources.laser.medial.is_some());
    assert!(r.summary.rms_error_deg.white_light.medial.is_none());
}
