//! A declared parameter sweep runs one study per grid point and draws the sensitivity curves;
//! an adaptive study runs whole batches and reports its JCGM 101 §7.9 stability check.

use crate::common;

#[test]
fn a_parameter_sweep_gives_one_study_per_point_and_sensitivity_curves() {
    let tmp = tempfile::tempdir().unwrap();
    let s = common::quick_with(
        tmp.path(),
        "sweep.toml",
        "[[montecarlo.sweep]]\nkey = \"instruments.white_light.range_noise_mm\"\nvalues = [0.01, 0.3]\n",
    );
    let out_dir = tmp.path().join("out");
    common::succeeds(common::digitus([
        "montecarlo",
        s.to_str().unwrap(),
        "--trials",
        "2",
        "--out",
        out_dir.to_str().unwrap(),
    ]));
    let sens: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("sensitivity.json")).unwrap()).unwrap();
    let points = sens["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    let rms = |k: usize| {
        points[k]["error_deg"]["white_light"]["distal"]["rms"]
            .as_f64()
            .unwrap()
    };
    // Thirty times the noise: a larger white-light error.
    assert!(rms(1) > rms(0), "{} vs {}", rms(1), rms(0));
    for k in 0..2 {
        assert!(out_dir.join(format!("grid/{k:03}/summary.json")).exists());
    }
    let svg = std::fs::read_to_string(
        out_dir.join("plots/sensitivity_instruments_white_light_range_noise_mm.svg"),
    )
    .unwrap();
    assert!(
        svg.contains("<polyline") && svg.contains("white light"),
        "{svg}"
    );
}

#[test]
fn an_adaptive_study_runs_whole_batches_and_reports_its_stability() {
    let tmp = tempfile::tempdir().unwrap();
    let s = common::quick_with(
        tmp.path(),
        "adaptive.toml",
        "[montecarlo]\nbatch = 3\nmax_trials = 6\n",
    );
    let out_dir = tmp.path().join("out");
    common::succeeds(common::digitus([
        "montecarlo",
        s.to_str().unwrap(),
        "--adaptive",
        "--ndig",
        "2",
        "--out",
        out_dir.to_str().unwrap(),
    ]));
    let sm: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).unwrap()).unwrap();
    let a = &sm["adaptive"];
    // Two significant digits of the inclinometer's spread cannot be stable after six trials:
    // the study stops at its limit, after two batches, and says so.
    assert_eq!(a["batches"], 2);
    assert_eq!(sm["trials"], 6);
    assert_eq!(a["stable"], false);
    assert_eq!(a["stopped_at_limit"], true);
    assert_eq!(a["quantities"].as_array().unwrap().len(), 9);
    let q = &a["quantities"][0];
    assert!(q["tolerance"].as_f64().unwrap() > 0.0, "{q}");
}
