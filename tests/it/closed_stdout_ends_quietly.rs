//! Regression: `digitus truth … | head -3` panicked ("failed printing to stdout: Broken pipe")
//! once `head` had closed the pipe. A closed stdout now ends the command quietly.

use crate::common;

use std::process::{Command, Stdio};

#[test]
fn a_closed_stdout_is_not_a_panic() {
    let mut child = Command::new(common::bin())
        .args(["truth", "scenarios/paper.toml"])
        .current_dir(common::root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the read end before the command prints (it simulates a sweep first).
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}
