//! Every class of bad scenario is rejected with the file, the line of the fault, the key and
//! what was expected; `digitus validate` exits 2 on them and 0 on a valid file.

use crate::common;

use std::path::Path;

use digitus::scenario::{ScenarioError, load_str};

/// Replaces the first line of paper.toml that starts with `old` (within `[section]`) by `new`.
fn edit(section: &str, old: &str, new: &str) -> String {
    let text = common::paper_text();
    let mut in_section = section.is_empty();
    let mut done = false;
    let mut out = Vec::new();
    for line in text.lines() {
        if line.starts_with('[') {
            in_section = line.trim() == format!("[{section}]");
        }
        if in_section && !done && line.trim_start().starts_with(old) {
            out.push(new.to_string());
            done = true;
        } else {
            out.push(line.to_string());
        }
    }
    assert!(done, "no line `{old}` in [{section}]");
    out.join("\n")
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle present")
        + 1
}

fn reject(text: &str, key: &str, needle: &str, expect_words: &[&str]) {
    let err = load_str(text, Path::new("bad.toml")).expect_err("must be rejected");
    let msg = err.to_string();
    assert_eq!(err.key(), Some(key), "{msg}");
    assert_eq!(err.line(), Some(line_of(text, needle)), "{msg}");
    assert!(msg.starts_with("bad.toml:"), "{msg}");
    assert!(msg.contains(key), "{msg}");
    for w in expect_words {
        assert!(msg.contains(w), "`{w}` missing from: {msg}");
    }
}

#[test]
fn unknown_key() {
    let t = edit("phalanges.medial", "mass_g", "mass_g = 7.0\nmas_kg = 0.007");
    reject(
        &t,
        "phalanges.medial.mas_kg",
        "mas_kg",
        &["unknown field", "expected"],
    );
}

#[test]
fn wrong_type() {
    let t = edit("phalanges.distal", "radius_mm", "radius_mm = \"seven\"");
    reject(
        &t,
        "phalanges.distal.radius_mm",
        "\"seven\"",
        &["invalid type", "expected"],
    );
}

#[test]
fn missing_key() {
    let t = edit("actuator", "pulley_radius_mm", "");
    let err = load_str(&t, Path::new("bad.toml")).unwrap_err();
    assert!(
        err.to_string().contains("missing field `pulley_radius_mm`"),
        "{err}"
    );
    assert!(err.key().unwrap().starts_with("actuator"), "{err}");
}

#[test]
fn non_positive_length() {
    let t = edit("phalanges.proximal", "length_mm", "length_mm = 0.0");
    reject(
        &t,
        "phalanges.proximal.length_mm",
        "length_mm = 0.0",
        &["expected a finite number > 0"],
    );
}

#[test]
fn non_positive_radius() {
    let t = edit("phalanges.medial", "radius_mm", "radius_mm = -8.0");
    reject(
        &t,
        "phalanges.medial.radius_mm",
        "radius_mm = -8.0",
        &["> 0", "-8"],
    );
}

#[test]
fn non_positive_mass() {
    let t = edit("phalanges.distal", "mass_g", "mass_g = 0");
    // An integer where a float is expected is still a number for serde's f64.
    reject(&t, "phalanges.distal.mass_g", "mass_g = 0", &["> 0"]);
}

#[test]
fn joint_limits_out_of_order() {
    let t = edit("joints.medial", "upper_limit_deg", "upper_limit_deg = 10.0");
    reject(
        &t,
        "joints.medial.upper_limit_deg",
        "upper_limit_deg = 10.0",
        &["out of order", "lower_limit_deg"],
    );
}

#[test]
fn step_not_positive() {
    let t = edit("sweep", "step_deg", "step_deg = 0.0   # none");
    reject(&t, "sweep.step_deg", "step_deg = 0.0", &["> 0"]);
}

#[test]
fn empty_sweep() {
    let t = edit("sweep", "stop_deg", "stop_deg = -10.0");
    reject(&t, "sweep.stop_deg", "stop_deg = -10.0", &["empty"]);
}

#[test]
fn negative_noise() {
    let t = edit("variation", "servo_error_deg", "servo_error_deg = -0.1");
    reject(
        &t,
        "variation.servo_error_deg",
        "servo_error_deg = -0.1",
        &["≥ 0"],
    );
}

#[test]
fn malformed_toml() {
    let t = edit("actuator", "pretension_mm", "pretension_mm = = 1");
    let err = load_str(&t, Path::new("bad.toml")).unwrap_err();
    assert!(matches!(err, ScenarioError::Syntax { .. }));
    assert_eq!(
        err.line(),
        Some(line_of(&t, "pretension_mm = = 1")),
        "{err}"
    );
}

#[test]
fn validate_command_exit_codes() {
    let good = common::root().join("scenarios/paper.toml");
    let ok = std::process::Command::new(common::bin())
        .args(["validate", good.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );

    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        edit("joints.distal", "upper_limit_deg", "upper_limit_deg = 1.0"),
    )
    .unwrap();
    let out = std::process::Command::new(common::bin())
        .args(["validate", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml:") && err.contains("joints.distal.upper_limit_deg"),
        "{err}"
    );

    let missing = dir.path().join("nope.toml");
    let out = std::process::Command::new(common::bin())
        .args(["validate", missing.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.toml"));
}

#[test]
fn unknown_reconstruction_method() {
    let t = edit("reconstruct", "method", "method = \"ransac\"");
    reject(
        &t,
        "reconstruct.method",
        "method = \"ransac\"",
        &["unknown variant", "paper", "chain"],
    );
}

#[test]
fn non_positive_loss_scale() {
    let t = edit(
        "reconstruct",
        "loss_scale_sigmas",
        "loss_scale_sigmas = 0.0",
    );
    reject(
        &t,
        "reconstruct.loss_scale_sigmas",
        "loss_scale_sigmas = 0.0",
        &["> 0"],
    );
}

#[test]
fn edge_artefact_models_without_their_parameters() {
    // A stripe needs a triangulation angle and a reflectance per paint.
    let t = edit(
        "instruments.laser.systematics",
        "triangulation_angle_deg",
        "triangulation_angle_deg = 0.0",
    );
    reject(
        &t,
        "instruments.laser.systematics.triangulation_angle_deg",
        "triangulation_angle_deg = 0.0",
        &["(0, 90)", "0.08"],
    );
    let t = edit(
        "instruments.laser.systematics",
        "paint_reflectance",
        "paint_reflectance = [0.86, 0.0, 0.16, 0.78, 0.12]",
    );
    reject(
        &t,
        "instruments.laser.systematics.paint_reflectance[1]",
        "paint_reflectance = [0.86, 0.0",
        &["> 0"],
    );
    // Regression: an array element's fault is reported at its own line, not its table's.
    let t = edit(
        "instruments.laser.systematics",
        "paint_range_bias_mm",
        "paint_range_bias_mm = [0.004, 2.0, 0.005, 0.0, 0.0]",
    );
    reject(
        &t,
        "instruments.laser.systematics.paint_range_bias_mm[1]",
        "paint_range_bias_mm = [0.004, 2.0",
        &["[-1, 1]"],
    );
    // A mixing window is bounded (its cost grows with its area) and needs a depth step.
    let t = edit(
        "instruments.white_light.systematics",
        "mixed_depth_window_px",
        "mixed_depth_window_px = 500.0",
    );
    reject(
        &t,
        "instruments.white_light.systematics.mixed_depth_window_px",
        "mixed_depth_window_px = 500.0",
        &["0 to 64"],
    );
    let t = edit(
        "instruments.white_light.systematics",
        "depth_edge_mm",
        "depth_edge_mm = -1.0",
    );
    reject(
        &t,
        "instruments.white_light.systematics.depth_edge_mm",
        "depth_edge_mm = -1.0",
        &["> 0"],
    );
    let t = edit(
        "instruments.white_light.systematics",
        "depth_edge_removed_fraction",
        "depth_edge_removed_fraction = 1.5",
    );
    reject(
        &t,
        "instruments.white_light.systematics.depth_edge_removed_fraction",
        "depth_edge_removed_fraction = 1.5",
        &["[0, 1]"],
    );
    let t = edit(
        "instruments.inclinometer",
        "cable_torque_nmm",
        "cable_torque_nmm = -0.2",
    );
    reject(
        &t,
        "instruments.inclinometer.cable_torque_nmm",
        "cable_torque_nmm = -0.2",
        &["≥ 0"],
    );
}

#[test]
fn friction_out_of_range_or_without_what_it_needs() {
    // A capstan coefficient above 1 is no channel a tendon slides in.
    let t = edit("actuator", "channel_friction", "channel_friction = 1.5");
    reject(
        &t,
        "actuator.channel_friction",
        "channel_friction = 1.5",
        &["0–1", "1.5"],
    );
    let t = edit("joints.medial", "tendon_wrap_deg", "tendon_wrap_deg = -5.0");
    reject(
        &t,
        "joints.medial.tendon_wrap_deg",
        "tendon_wrap_deg = -5.0",
        &["0–360"],
    );
    let t = edit("actuator", "backlash_deg", "backlash_deg = nan");
    reject(&t, "actuator.backlash_deg", "backlash_deg = nan", &["NaN"]);
    // Load-dependent pin friction needs the pin's radius; a rubbing antagonist needs an
    // extensible line. Both faults name the key that is missing, at its table: paper.toml's
    // pins and antagonist without it.
    let t = edit("phalanges.medial.pin", "radius_mm", "");
    reject(
        &t,
        "phalanges.medial.pin.radius_mm",
        "[phalanges.medial.pin]",
        &["μ·r·|reaction|"],
    );
    let t = edit("antagonist", "line_stiffness_n_per_mm", "");
    reject(
        &t,
        "antagonist.line_stiffness_n_per_mm",
        "[antagonist]",
        &["elastic line"],
    );
}
