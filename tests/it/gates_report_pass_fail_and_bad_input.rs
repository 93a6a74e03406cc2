//! `digitus gate`: every gate of scenarios/ci passes (exit 0, JUnit without failures); a gate
//! tighter than what the scenario achieves fails with exit code 1, naming the gate, in the
//! table, the error and the JUnit XML; a scenario without gates or with a bad bound is bad
//! input (exit 2).

use crate::common;

fn gate(args: &[&str]) -> std::process::Output {
    common::digitus(std::iter::once("gate").chain(args.iter().copied()))
}

#[test]
fn gates_pass_fail_and_reject_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let junit = tmp.path().join("gates.xml");
    let out = gate(&[
        "scenarios/ci/quick.toml",
        "--junit",
        junit.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("montecarlo.rms_error_upper95_deg.white_light.distal"),
        "{stdout}"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("failures=\"0\""), "{xml}");
    assert!(
        xml.contains("<testcase name=\"rms_error_deg.laser.medial\""),
        "{xml}"
    );

    // Too tight: the white light's distal RMS error cannot be 1e-6°.
    let tight = common::quick_with(
        tmp.path(),
        "tight.toml",
        "[gates.rms_error_deg]\nwhite_light = { distal = 1e-6 }\n",
    );
    let junit2 = tmp.path().join("tight.xml");
    let out = gate(&[tight.to_str().unwrap(), "--junit", junit2.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stdout.contains("FAIL"), "{stdout}");
    assert!(
        stderr.contains("rms_error_deg.white_light.distal"),
        "{stderr}"
    );
    assert!(stderr.contains("1 gate(s) failed"), "{stderr}");
    let xml = std::fs::read_to_string(&junit2).unwrap();
    assert!(xml.contains("failures=\"1\""), "{xml}");
    assert!(xml.contains("rms_error_deg.white_light.distal = "), "{xml}");

    // No [gates]: nothing to check is bad input.
    let out = gate(&["scenarios/paper.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no [gates]"));

    // A negative bound: bad input, naming the file, line and key.
    let bad = common::quick_with(
        tmp.path(),
        "bad.toml",
        "\n[gates.std_dev_mean_deg]\nmedial = -1.0\n",
    );
    let out = gate(&[bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.toml:4:") && stderr.contains("gates.std_dev_mean_deg.medial"),
        "{stderr}"
    );
}

#[test]
fn budget_gates_bound_each_term_and_refuse_unknown_terms() {
    let tmp = tempfile::tempdir().unwrap();
    // On the ideal finger the laser's noise is the whole of its error above the floor (share
    // 1) and the white light's noise none of it (share 0); no laser noise reaches 1e-7°.
    let gated = common::quick_with(
        tmp.path(),
        "budget.toml",
        "[gates.budget]\ntrials = 2\nterms = [\"laser_noise\", \"white_light_noise\"]\n\
         laser_noise.laser.distal = { rms_deg = 1.0, share = 1.0 }\n\
         white_light_noise.laser.distal.share = 1e-9\n\
         laser_noise.laser.medial.rms_deg = 1e-7\n",
    );
    let out = gate(&[gated.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stdout}{stderr}");
    assert!(
        stdout.contains("budget.laser_noise.laser.distal.share")
            && stdout.contains("budget.white_light_noise.laser.distal.share"),
        "{stdout}"
    );
    assert!(
        stderr.contains("1 gate(s) failed")
            && stderr.contains("budget.laser_noise.laser.medial.rms_deg"),
        "{stderr}"
    );

    // A term the registry does not know, and a bound on a term the budget leaves out: bad
    // input naming the file, the line of the term's key and the key.
    for (name, extra, expected, term) in [
        (
            "thumb.toml",
            "[gates.budget]\ntrials = 2\nthumb.laser.distal.rms_deg = 1.0\n",
            "gates.budget.thumb",
            "thumb.",
        ),
        (
            "left_out.toml",
            "[gates.budget]\ntrials = 2\nterms = [\"laser_noise\"]\nas_built.laser.distal.rms_deg = 1.0\n",
            "gates.budget.as_built",
            "as_built.",
        ),
    ] {
        let bad = common::quick_with(tmp.path(), name, extra);
        let line = std::fs::read_to_string(&bad)
            .unwrap()
            .lines()
            .position(|l| l.starts_with(term))
            .unwrap()
            + 1;
        let out = gate(&[bad.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("{name}:{line}:")) && stderr.contains(expected),
            "expected {name}:{line}: and {expected}: {stderr}"
        );
    }
}
