//! On the 11 poses of ideal.toml (paper.toml's finger as perfect cylinders) with the default
//! instrument noise, the whole pipeline (purge, split, minimax start, three-cylinder fit, joint
//! angles), seeing only the clouds and the nominal radii and lengths, recovers the joint angles
//! within the targets: RMS ≤ 0.1° per phalanx for the laser and ≤ 0.5° for the white light,
//! in both formulations.

use crate::common;

use digitus::instrument::{acquire_laser, acquire_white_light};
use digitus::physics::TruthSweep;
use digitus::reconstruct::{
    FingerFit, NominalFinger, ReconstructSettings, View, fit_finger, split_by_colour,
    split_labelled, sweep_angles,
};
use digitus::scenario::{FitMethod, Scenario};

/// RMS error per phalanx of the reconstructed angles against the truth defined the same way
/// (proximal relative to the reference pose).
fn rms_errors(fits: &[FingerFit], truth: &TruthSweep) -> [f64; 3] {
    let refs: Vec<Option<&FingerFit>> = fits.iter().map(Some).collect();
    let angles = sweep_angles(&refs).unwrap();
    let r = angles.reference_pose;
    let mut sum = [0.0; 3];
    for (k, a) in angles.joint_deg.iter().enumerate() {
        let a = a.unwrap();
        let t = truth.poses[k].joints;
        let t0 = truth.poses[r].joints[0];
        let truth_deg = [
            (t[0] - t0).to_degrees(),
            t[1].to_degrees(),
            t[2].to_degrees(),
        ];
        for j in 0..3 {
            sum[j] += (a[j] - truth_deg[j]).powi(2);
        }
    }
    sum.map(|s| (s / fits.len() as f64).sqrt())
}

/// Fits every scan of a run with both formulations and checks the RMS errors against `limit`.
fn check<T>(
    instrument: &str,
    scans: &[T],
    truth: &TruthSweep,
    limit: f64,
    fit: impl Fn(&T, &Scenario) -> FingerFit,
) {
    for method in [FitMethod::Paper, FitMethod::Chain] {
        let mut s = common::ideal();
        s.reconstruct.method = method;
        let fits: Vec<FingerFit> = scans.iter().map(|scan| fit(scan, &s)).collect();
        let rms = rms_errors(&fits, truth);
        eprintln!("{instrument}, {method:?}: RMS error {rms:.4?}°");
        for f in &fits {
            eprintln!("  {:?}", f.diagnostics);
        }
        assert!(
            rms.iter().all(|e| *e <= limit),
            "{instrument} {method:?}: {rms:?}"
        );
    }
}

#[test]
fn laser_angles_within_a_tenth_of_a_degree_rms() {
    let s = common::ideal();
    let finger = NominalFinger::from_scenario(&s);
    let run = acquire_laser(&s, 1, None).unwrap();
    check("laser", &run.scans, &run.truth, 0.1, |scan, s| {
        let clouds = scan.clouds_mm();
        let settings = ReconstructSettings::from(&s.reconstruct);
        let split = split_labelled(&clouds, &settings.split).unwrap();
        fit_finger(
            &split,
            &finger,
            &settings.fit,
            View::Complete,
            &digitus::reconstruct::Weighting::Equal,
        )
        .unwrap()
    });
}

#[test]
fn white_light_angles_within_half_a_degree_rms() {
    let s = common::ideal();
    let finger = NominalFinger::from_scenario(&s);
    let run = acquire_white_light(&s, 1, None).unwrap();
    check("white light", &run.scans, &run.truth, 0.5, |scan, s| {
        let pts: Vec<[f64; 3]> = scan.points_mm();
        let settings = ReconstructSettings::from(&s.reconstruct);
        let split = split_by_colour(
            &pts,
            &scan.colours,
            &s.instruments.white_light.colours,
            &settings.split,
        )
        .unwrap();
        fit_finger(
            &split,
            &finger,
            &settings.fit,
            View::Partial,
            &digitus::reconstruct::Weighting::Equal,
        )
        .unwrap()
    });
}
