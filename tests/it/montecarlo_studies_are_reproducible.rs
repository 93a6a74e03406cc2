//! A Monte-Carlo study's summary depends on the scenario and the trial indices alone: 1 and 2
//! threads give identical `summary.json`; two shards merged equal the unsharded study; a
//! study killed after some trials and resumed equals the uninterrupted one.

use crate::common;

use std::path::Path;
use std::process::{Command, Stdio};

fn montecarlo(dir: &Path, extra: &[&str]) {
    let dir = dir.display().to_string();
    let mut args = vec![
        "montecarlo",
        "scenarios/ci/ideal.toml",
        "--trials",
        "16",
        "--out",
        &dir,
    ];
    args.extend(extra);
    common::succeeds(common::digitus(args));
}

fn summary(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("summary.json")).unwrap()
}

#[test]
fn thread_count_sharding_and_resumption_do_not_change_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("one");
    let two = tmp.path().join("two");
    montecarlo(&one, &["--threads", "1"]);
    montecarlo(&two, &["--threads", "2"]);
    let reference = summary(&one);
    assert_eq!(reference, summary(&two), "1 and 2 threads");

    let s: serde_json::Value = serde_json::from_slice(&reference).unwrap();
    assert_eq!(s["trials"], 16);
    assert_eq!(s["failed_trials"], 0);
    let laser = &s["error_deg"]["laser"]["medial"];
    assert!(laser["rms"].as_f64().unwrap() < 0.05, "{laser}");
    assert!(laser["rms_ci95"][0].as_f64().unwrap() <= laser["rms"].as_f64().unwrap());
    let lines = std::fs::read_to_string(one.join("trials.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 16);

    // Shards 1/2 and 2/2, merged.
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    montecarlo(&a, &["--shard", "1/2"]);
    montecarlo(&b, &["--shard", "2/2"]);
    let a_lines = std::fs::read_to_string(a.join("trials.jsonl")).unwrap();
    assert_eq!(a_lines.lines().count(), 8);
    let merged = tmp.path().join("merged");
    common::succeeds(common::digitus([
        "merge".as_ref(),
        a.as_os_str(),
        b.as_os_str(),
        "--out".as_ref(),
        merged.as_os_str(),
    ]));
    assert_eq!(reference, summary(&merged), "two shards merged");

    // Killed after a few trials (SIGKILL: no chance to tidy up), then resumed.
    let killed = tmp.path().join("killed");
    let mut child = Command::new(common::bin())
        .args([
            "montecarlo",
            "scenarios/ci/ideal.toml",
            "--trials",
            "16",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&killed)
        .current_dir(common::root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let trials = killed.join("trials.jsonl");
    let start = std::time::Instant::now();
    loop {
        let n = std::fs::read_to_string(&trials)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if n >= 3 {
            break;
        }
        assert!(start.elapsed().as_secs() < 120, "no trials written");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !killed.join("summary.json").exists(),
        "killed before the end"
    );
    let done = std::fs::read_to_string(&trials).unwrap().lines().count();
    assert!(done < 16, "killed after {done} trials");
    // A line cut short by the kill is dropped on resume.
    let mut cut = std::fs::read_to_string(&trials).unwrap();
    cut.push_str("{\"trial\":15,\"seed\":12");
    std::fs::write(&trials, cut).unwrap();
    montecarlo(&killed, &["--threads", "1", "--resume"]);
    assert_eq!(reference, summary(&killed), "killed and resumed");

    // Resuming with another mode is refused, naming the folder.
    let out = Command::new(common::bin())
        .args([
            "montecarlo",
            "scenarios/ci/ideal.toml",
            "--adaptive",
            "--resume",
            "--out",
        ])
        .arg(&killed)
        .current_dir(common::root())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("study.json"));
}
