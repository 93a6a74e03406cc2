//! On the synthetic white-light clouds of ideal.toml (paper.toml's finger as perfect cylinders)
//! (one partial view, outliers, mixed colours), colour segmentation, the radius and detached-
//! cluster purges and the per-phalanx cylinder fit recover every phalanx axis within 0.1°, seeing
//! only the cloud, the paints and the nominal radii.
//!
//! Regression: at seed 1, pose 9 (162°), 32 points of the table and the base whose mixed colours
//! were nearest the medial paint, about 70 mm from the medial phalanx, survived the radius purge;
//! the minimax start followed them and the medial start fit was left without points (TooFewPoints).
//! The detached-cluster purge removes them.

use crate::common;

use digitus::instrument::acquire_white_light;
use digitus::physics::Mechanism;
use digitus::reconstruct::{fit_phalanx, main_clusters, nearest_colour, radius_inliers};

#[test]
fn white_light_phalanx_axes_within_a_tenth_of_a_degree() {
    let s = common::ideal();
    let m = Mechanism::from_scenario(&s);
    let paints = s.instruments.white_light.colours;
    let run = acquire_white_light(&s, 1, None).unwrap();
    let mut worst: f64 = 0.0;
    for (k, scan) in run.scans.iter().enumerate() {
        let class = nearest_colour(&scan.colours, &paints);
        for j in 0..3 {
            let pts: Vec<[f64; 3]> = scan
                .points
                .iter()
                .zip(&class)
                .filter(|(_, c)| **c == j)
                .map(|(p, _)| p.to_array())
                .collect();
            let keep = radius_inliers(&pts, 0.6, 3);
            let pts: Vec<[f64; 3]> = pts
                .iter()
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(p, _)| *p)
                .collect();
            let main = main_clusters(&pts, 2.0, 0.1);
            let pts: Vec<[f64; 3]> = pts
                .iter()
                .zip(&main)
                .filter(|(_, k)| **k)
                .map(|(p, _)| *p)
                .collect();
            let r = m.radii[j] * 1e3;
            // A half-visible cylinder's points lie 2r/π in front of its axis: start behind them.
            let (fit, _) = fit_phalanx(&pts, r, 2.0 * r / std::f64::consts::PI).unwrap();
            let axis = run
                .rig
                .frame
                .dir_to_instrument(run.truth.poses[k].links[j].axis);
            let err = common::axis_error_deg(fit.direction, axis);
            assert!(err < 0.1, "pose {k}, phalanx {j}: axis off by {err:.4}°");
            worst = worst.max(err);
        }
    }
    eprintln!("largest white-light axis error over 11 poses × 3 phalanges: {worst:.4}°");
}
