//! `calibrate` recovers the curves of a known mechanism from a perturbed start, and rejects a
//! malformed target file with the line and column at fault.

use crate::common;

use digitus::Phalanx;
use digitus::physics::{Mechanism, TargetCurves, calibrate, compare_to_target, oracle_sweep};

/// A finger with every calibrated value well inside calibration's bounds and no upper stop
/// reached, so that the target is exactly representable.
fn known_finger() -> digitus::scenario::Scenario {
    let mut s = common::ideal();
    let values = [
        (7.0, -0.06, 0.5, -40.0, 90.0),
        (5.0, -0.03, 0.8, -30.0, 110.0),
        (4.0, 0.0, 1.0, -40.0, 115.0),
    ];
    for (p, (arm, slope, k, rest, upper)) in Phalanx::ALL.into_iter().zip(values) {
        let j = s.joints.get_mut(p);
        j.moment_arm_mm = arm;
        j.moment_arm_slope_mm_per_deg = slope;
        j.moment_arm_curvature_mm_per_deg2 = 0.0;
        j.spring_stiffness_nmm_per_deg = k;
        j.spring_rest_deg = rest;
        j.upper_limit_deg = upper;
        j.antagonist_moment_arm_mm = 2.0;
    }
    s.actuator.pretension_mm = 0.5;
    s.antagonist.pulley_radius_mm = 1.0;
    s.antagonist.stiffness_n_per_mm = 0.5;
    s.antagonist.preload_n = 2.0;
    s
}

#[test]
fn recovers_its_own_curves_from_a_perturbed_start() {
    let truth = known_finger();
    let m = Mechanism::from_scenario(&truth);
    let target = TargetCurves::sample(0.0, 180.0, 2.0, |_| [0.0; 3]);
    let motors: Vec<f64> = target.motor_deg.iter().map(|d| d.to_radians()).collect();
    let q = oracle_sweep(&m, &motors).unwrap();
    let target = TargetCurves {
        motor_deg: target.motor_deg,
        joints_deg: q.iter().map(|v| v.map(f64::to_degrees)).collect(),
    };

    let mut start = truth.clone();
    for (p, f) in Phalanx::ALL.into_iter().zip([1.05, 0.95, 1.04]) {
        let j = start.joints.get_mut(p);
        j.spring_stiffness_nmm_per_deg *= f;
        j.moment_arm_mm *= 2.0 - f;
    }
    let (before, _) = compare_to_target(&start, &target).unwrap();
    let report = calibrate(&start, &target, 3, 4).unwrap();
    eprintln!(
        "before {before:.3?}, after {:?}, {} evaluations, costs {:?}",
        report.rms_deg, report.evaluations, report.attempt_costs
    );
    assert!(
        before.iter().any(|r| *r > 1.0),
        "the perturbation must matter: {before:?}"
    );
    for r in report.rms_deg {
        assert!(r < 0.05, "calibration left {r}° RMS: {:?}", report.rms_deg);
    }
}

#[test]
fn malformed_target_names_line_and_column() {
    let bad = "motor_deg,proximal_deg,medial_deg,distal_deg\n0,1,2,3\n1,1,x,3\n";
    let err = TargetCurves::from_csv(bad, "t.csv")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("t.csv") && err.contains("line 3") && err.contains("medial_deg"),
        "{err}"
    );
    let missing = "motor_deg,proximal_deg,distal_deg\n0,1,3\n";
    let err = TargetCurves::from_csv(missing, "t.csv")
        .unwrap_err()
        .to_string();
    assert!(err.contains("medial_deg"), "{err}");
}
