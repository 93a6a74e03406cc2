//! Bring your own algorithm: `dataset` then `score` with the built-in reconstructor's own
//! estimates reproduces `run`'s report for the same seed; `--reconstructor` with a program that
//! forwards to `digitus reconstruct` gives the built-in scores; malformed, missing and
//! non-numeric estimates fail their poses with the file, the entry and what was expected; a
//! reconstructor that exits non-zero or hangs fails only its pose.

use crate::common;

use crate::common::{digitus, succeeds};

use std::path::Path;
use std::process::Command;

use serde_json::{Value, json};

const QUICK: &str = "scenarios/ci/ideal.toml";

fn report(dir: &Path) -> Value {
    let mut r: Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    r.as_object_mut().unwrap().remove("estimates");
    r
}

/// The built-in reconstructor's estimates of a dataset, in the plain format.
fn builtin_estimates(ds: &Path) -> Value {
    let manifest: Value =
        serde_json::from_slice(&std::fs::read(ds.join("manifest.json")).unwrap()).unwrap();
    let mut poses = Vec::new();
    for src in ["laser", "white_light"] {
        let files: Vec<&Value> = manifest["files"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|f| f["source"] == src)
            .collect();
        let paths: Vec<String> = files
            .iter()
            .map(|f| ds.join(f["path"].as_str().unwrap()).display().to_string())
            .collect();
        let mut args = vec![
            "reconstruct",
            "--finger",
            QUICK,
            "--instrument",
            src,
            "--json",
        ];
        args.extend(paths.iter().map(String::as_str));
        let out = succeeds(digitus(&args));
        let r: Value = serde_json::from_slice(&out.stdout).unwrap();
        for (f, p) in files.iter().zip(r["poses"].as_array().unwrap()) {
            poses.push(
                json!({"source": src, "motor_deg": f["motor_deg"], "joint_deg": p["joint_deg"]}),
            );
        }
    }
    json!({ "poses": poses })
}

#[test]
fn a_dataset_scored_with_the_builtin_estimates_reproduces_run() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("ds");
    succeeds(digitus(["dataset", QUICK, "--out", ds.to_str().unwrap()]));
    // The truth is apart: nothing outside truth/ holds a true angle or the seed.
    let manifest = std::fs::read_to_string(ds.join("manifest.json")).unwrap();
    assert!(
        !manifest.contains("seed") && !manifest.contains("truth"),
        "{manifest}"
    );
    assert!(ds.join("truth/truth.json").exists());
    assert!(ds.join("laser/pose_00.ply").exists() && ds.join("white_light/pose_05.ply").exists());

    let est = tmp.path().join("est.json");
    std::fs::write(&est, builtin_estimates(&ds).to_string()).unwrap();
    let scored = tmp.path().join("scored");
    succeeds(digitus([
        "score",
        ds.to_str().unwrap(),
        "--estimates",
        est.to_str().unwrap(),
        "--out",
        scored.to_str().unwrap(),
    ]));
    let ran = tmp.path().join("ran");
    succeeds(digitus(["run", QUICK, "--out", ran.to_str().unwrap()]));
    assert_eq!(
        report(&scored),
        report(&ran),
        "score of the built-in estimates = run"
    );
    for f in ["poses.csv", "plots/angles.svg", "plots/std_dev.svg"] {
        assert!(scored.join(f).exists(), "{f}");
    }

    // Broken estimates: each fails its own pose, naming the file, the entry and what was
    // expected; the rest is scored.
    let mut bad = builtin_estimates(&ds);
    let poses = bad["poses"].as_array_mut().unwrap();
    poses[0]["joint_deg"]["medial"] = json!("x"); // laser at 0°
    poses.remove(1); // laser at 36°: missing
    poses.push(json!({"source": "sonar", "motor_deg": 0.0, "joint_deg": {}}));
    let dup = poses
        .iter()
        .find(|p| p["source"] == "white_light")
        .unwrap()
        .clone();
    poses.push(dup); // white light at 0°: twice
    let bad_path = tmp.path().join("bad.json");
    std::fs::write(&bad_path, bad.to_string()).unwrap();
    let out_dir = tmp.path().join("bad_scored");
    let out = digitus([
        "score",
        ds.to_str().unwrap(),
        "--estimates",
        bad_path.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    // Written, scored, and exit 1: some poses failed.
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("failed"), "{stderr}");
    assert!(stderr.contains("sonar"), "{stderr}");
    let r = report(&out_dir);
    let failure = |k: usize, src: &str| {
        r["poses"][k]["sources"][src]["failure"]
            .as_str()
            .unwrap_or("")
            .to_string()
    };
    let f = failure(0, "laser");
    assert!(
        f.contains("bad.json")
            && f.contains("poses[0]")
            && f.contains("joint_deg.medial")
            && f.contains("expected a finite number"),
        "{f}"
    );
    let f = failure(1, "laser");
    assert!(f.contains("no estimate for laser at 36°"), "{f}");
    let f = failure(0, "white_light");
    assert!(f.contains("two estimates for white_light at 0°"), "{f}");
    assert!(
        r["estimate_problems"][0]
            .as_str()
            .unwrap()
            .contains("poses["),
        "{}",
        r["estimate_problems"]
    );
    assert!(r["poses"][2]["sources"]["laser"]["measured_deg"]["medial"].is_number());
    assert!(r["summary"]["rms_error_deg"]["laser"]["medial"].is_number());

    // Not JSON at all: bad input, naming the file.
    std::fs::write(&bad_path, "{ not json").unwrap();
    let out = digitus([
        "score",
        ds.to_str().unwrap(),
        "--estimates",
        bad_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.json"));
}

#[test]
fn an_external_reconstructor_is_scored_like_the_builtin_and_fails_alone() {
    let tmp = tempfile::tempdir().unwrap();
    // Forwards each pose to `digitus reconstruct`, except pose 1 (exits 3) and pose 2 (hangs).
    let script = tmp.path().join("forward.sh");
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\n\
             # usage: forward.sh CLOUD.ply GEOMETRY.json\n\
             case \"$1\" in\n\
             *pose_01.ply) [ -n \"$FAIL\" ] && {{ echo boom >&2; exit 3; }} ;;\n\
             *pose_02.ply) [ -n \"$FAIL\" ] && exec sleep 30 ;;\n\
             esac\n\
             instrument=$(grep -o '\"instrument\":\"[a-z_]*\"' \"$2\" | cut -d'\"' -f4)\n\
             exec \"{}\" reconstruct --finger \"{}\" --instrument \"$instrument\" \"$1\" --json\n",
            common::bin().display(),
            common::root().join(QUICK).display()
        ),
    )
    .unwrap();
    let command = format!("sh {}", script.display());
    let ext = tmp.path().join("ext");
    succeeds(digitus([
        "run",
        QUICK,
        "--out",
        ext.to_str().unwrap(),
        "--reconstructor",
        &command,
    ]));
    let ran = tmp.path().join("ran");
    succeeds(digitus(["run", QUICK, "--out", ran.to_str().unwrap()]));
    assert_eq!(
        report(&ext),
        report(&ran),
        "forwarding to digitus reconstruct = built-in"
    );

    // Failing and hanging poses, with a 2 s timeout.
    let s = common::quick_with(
        tmp.path(),
        "timeout.toml",
        "[reconstruct]\nexternal_timeout_s = 2.0\n",
    );
    let failing = tmp.path().join("failing");
    let out = Command::new(common::bin())
        .args([
            "run",
            s.to_str().unwrap(),
            "--out",
            failing.to_str().unwrap(),
            "--reconstructor",
            &command,
        ])
        .env("FAIL", "1")
        .output()
        .unwrap();
    // The failed poses make it exit 1, with the report written.
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let r = report(&failing);
    for src in ["laser", "white_light"] {
        let f = r["poses"][1]["sources"][src]["failure"].as_str().unwrap();
        assert!(f.contains("failed") && f.contains("boom"), "{f}");
        let f = r["poses"][2]["sources"][src]["failure"].as_str().unwrap();
        assert!(f.contains("did not finish within 2 s"), "{f}");
        for k in [0, 3, 4, 5] {
            assert!(
                r["poses"][k]["sources"][src]["measured_deg"]["distal"].is_number(),
                "{src} {k}"
            );
        }
    }
}
