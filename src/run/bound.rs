//! The Cramér–Rao bound of the scanners' joint angles from the fit's own Jacobian: one run's
//! clouds with each point's noise (the instrument knows it), fitted by the built-in pipeline,
//! and at each pose's solution the information of the points about the constrained finger
//! (`reconstruct::joint_angle_bound`). Correct for the white light's partial arcs, where the
//! closed form for points all round a cylinder (`study/crlb.rs`) is too optimistic.

use super::RunError;
use crate::instrument::{Links, acquire_laser_sigmas, acquire_white_light_sigmas};
use crate::reconstruct::{NominalFinger, Pipeline, PoseCloud, View, joint_angle_bound};
use crate::scenario::Scenario;
use crate::study::{PoseBounds, trial_seed};
use crate::{PerPhalanx, PerSource, Phalanx};

/// Per scanner and pose, the bound's variances (deg²) of the joint angles of trial 0's run
/// (the proximal one: its axis now and in the reference pose, the first bounded, added; none
/// at the reference itself, where the angle is zero by definition).
pub fn scanner_bounds(s: &Scenario) -> Result<PoseBounds, RunError> {
    let seed = trial_seed(s.seed, 0);
    let links = Links::from_scenario(s, seed);
    let (laser, white_light) = rayon::join(
        || acquire_laser_sigmas(s, seed, &links),
        || acquire_white_light_sigmas(s, seed, &links),
    );
    let finger = NominalFinger::from_scenario(s);
    let paints = s.instruments.white_light.colours;
    let laser_pipeline = Pipeline {
        finger,
        settings: (&s.reconstruct).into(),
        view: View::Complete,
        paints: &paints,
    };
    let wl_pipeline = Pipeline {
        view: View::Partial,
        ..laser_pipeline.clone()
    };

    let (clouds, sigmas): (Vec<_>, Vec<_>) = laser?.into_iter().unzip();
    let clouds: Vec<PoseCloud> = clouds.into_iter().map(PoseCloud::Labelled).collect();
    let fits = laser_pipeline.sweep(&clouds);
    let laser = clouds
        .iter()
        .zip(&sigmas)
        .zip(&fits.poses)
        .map(|((cloud, sig), pose)| {
            let (PoseCloud::Labelled(c), Ok(fit)) = (cloud, &pose.fit) else {
                return None;
            };
            let on = |j: usize| -> (Vec<[f64; 3]>, Vec<f64>) {
                c[j].iter()
                    .zip(&sig[j])
                    .filter_map(|(p, s)| s.map(|s| (*p, s)))
                    .unzip()
            };
            bound_of([on(0), on(1), on(2)], &fit.axes, &finger)
        })
        .collect();

    let (clouds, sigmas): (Vec<_>, Vec<_>) = white_light?.into_iter().unzip();
    let clouds: Vec<PoseCloud> = clouds
        .into_iter()
        .map(|(points, colours)| PoseCloud::Coloured { points, colours })
        .collect();
    let fits = wl_pipeline.sweep(&clouds);
    let white_light = clouds
        .iter()
        .zip(&sigmas)
        .zip(&fits.poses)
        .map(|((cloud, sig), pose)| {
            let (PoseCloud::Coloured { points, .. }, Ok(fit)) = (cloud, &pose.fit) else {
                return None;
            };
            let on = |p: Phalanx| -> (Vec<[f64; 3]>, Vec<f64>) {
                points
                    .iter()
                    .zip(sig)
                    .filter_map(|(x, s)| s.filter(|(q, _)| *q == p).map(|(_, s)| (*x, s)))
                    .unzip()
            };
            bound_of(Phalanx::ALL.map(on), &fit.axes, &finger)
        })
        .collect();
    Ok(PerSource {
        laser: joints(laser),
        white_light: joints(white_light),
        inclinometer: Vec::new(),
    })
}

fn bound_of(
    on: [(Vec<[f64; 3]>, Vec<f64>); 3],
    axes: &[crate::reconstruct::FittedAxis; 3],
    finger: &NominalFinger,
) -> Option<[f64; 3]> {
    joint_angle_bound(
        [&on[0].0, &on[1].0, &on[2].0],
        [&on[0].1, &on[1].1, &on[2].1],
        axes,
        finger,
    )
}

/// Per pose, the joints' variances from the axes' (the proximal axis's in-plane direction, the
/// medial and distal joints).
fn joints(poses: Vec<Option<[f64; 3]>>) -> Vec<Option<PerPhalanx<Option<f64>>>> {
    let reference = poses.iter().position(Option::is_some);
    poses
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let v = (*v)?;
            let proximal = reference
                .filter(|&r| r != k)
                .and_then(|r| poses[r])
                .map(|r| v[0] + r[0]);
            Some(PerPhalanx {
                proximal,
                medial: Some(v[1]),
                distal: Some(v[2]),
            })
        })
        .collect()
}
