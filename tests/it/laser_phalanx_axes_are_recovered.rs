//! The reconstruction's per-phalanx cylinder fit (minimax start, central fit, robust refit) on the
//! synthetic laser clouds of ideal.toml (paper.toml's finger as perfect cylinders) recovers every
//! phalanx axis to within 0.01°; it sees only the clouds (instrument frame) and the nominal radii.

use crate::common;

use digitus::instrument::acquire_laser;
use digitus::physics::Mechanism;
use digitus::reconstruct::fit_phalanx;

#[test]
fn laser_phalanx_axes_within_a_hundredth_of_a_degree() {
    let s = common::ideal();
    let m = Mechanism::from_scenario(&s);
    let run = acquire_laser(&s, 1, None).unwrap();
    let mut worst: f64 = 0.0;
    for (k, scan) in run.scans.iter().enumerate() {
        for j in 0..3 {
            let pts: Vec<[f64; 3]> = scan.clouds[j].iter().map(|p| p.to_array()).collect();
            let (fit, _) = fit_phalanx(&pts, m.radii[j] * 1e3, 0.0).unwrap();
            // Truth, for scoring only: the axis in the arm's frame.
            let axis = run
                .frame
                .dir_to_instrument(run.truth.poses[k].links[j].axis);
            let err = common::axis_error_deg(fit.direction, axis);
            assert!(err < 0.01, "pose {k}, phalanx {j}: axis off by {err:.4}°");
            assert!(
                fit.rms_mm < 0.02,
                "pose {k}, phalanx {j}: residual RMS {:.4} mm",
                fit.rms_mm
            );
            worst = worst.max(err);
        }
    }
    eprintln!("largest laser axis error over 11 poses × 3 phalanges: {worst:.4}°");
}
