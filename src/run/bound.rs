//! The Cramér–Rao bound of the scanners' joint angles from the fit's own Jacobian: one run's
//! clouds with each point's noise (the instrument knows it), fitted by the built-in pipeline,
//! and at each pose's solution the information of the points about the constrained finger
//! (`reconstruct::joint_angle_bound`). Correct for the white light's partial arcs, where the
//! closed form for points all round a cylinder (`study/crlb.rs`) is too optimistic.
//!
//! Two point sets, two bounds: the points the fit was given (after the pipeline's purge and
//! split: what the fit's efficiency is measured against), and every point the instrument
//! returned from each phalanx's surface (what the pipeline's clean-up costs before the fit).
//! The white light's purge drops most of the points near the silhouettes, where the surface
//! turns away from the camera and neighbouring pixels land far apart in depth: the points
//! that carry the most information across the view.

use std::collections::HashMap;

use super::RunError;
use crate::instrument::{Links, acquire_laser_sigmas, acquire_white_light_sigmas};
use crate::reconstruct::{FittedAxis, NominalFinger, Pipeline, PoseCloud, joint_angle_bound};
use crate::scenario::Scenario;
use crate::study::{ScannerBounds, trial_seed};
use crate::{PerPhalanx, PerSource, Phalanx, Scanner};

/// Per phalanx, points (mm) with their σ off the surface (mm).
type Surface = [Vec<([f64; 3], f64)>; 3];

/// Per scanner and pose, the bounds' variances (deg²) of the joint angles of trial 0's run
/// (the proximal one: its axis now and in the reference pose, the first bounded, added; none
/// at the reference itself, where the angle is zero by definition), over the fit's points and
/// over all the surface's.
pub fn scanner_bounds(s: &Scenario) -> Result<ScannerBounds, RunError> {
    let seed = trial_seed(s.seed, 0);
    let links = Links::from_scenario(s, seed);
    let (laser, white_light) = rayon::join(
        || acquire_laser_sigmas(s, seed, &links),
        || acquire_white_light_sigmas(s, seed, &links),
    );
    let finger = NominalFinger::from_scenario(s);

    let (clouds, laser_surface): (Vec<PoseCloud>, Vec<Surface>) = laser?
        .into_iter()
        .map(|(c, sig)| {
            let surface = std::array::from_fn(|j| {
                c[j].iter()
                    .zip(&sig[j])
                    .filter_map(|(p, s)| s.map(|s| (*p, s)))
                    .collect()
            });
            (PoseCloud::Labelled(c), surface)
        })
        .unzip();
    let laser = pose_bounds(
        &Pipeline::for_scanner(s, Scanner::Laser),
        &clouds,
        &laser_surface,
        &finger,
    );
    let (clouds, wl_surface): (Vec<PoseCloud>, Vec<Surface>) = white_light?
        .into_iter()
        .map(|((points, colours), sig)| {
            let surface = Phalanx::ALL.map(|q| {
                points
                    .iter()
                    .zip(&sig)
                    .filter_map(|(x, s)| s.filter(|(b, _)| *b == q).map(|(_, s)| (*x, s)))
                    .collect()
            });
            (PoseCloud::Coloured { points, colours }, surface)
        })
        .unzip();
    let white_light = pose_bounds(
        &Pipeline::for_scanner(s, Scanner::WhiteLight),
        &clouds,
        &wl_surface,
        &finger,
    );
    let [laser_fit, laser_cloud] = laser;
    let [wl_fit, wl_cloud] = white_light;
    Ok(ScannerBounds {
        fit: PerSource {
            laser: laser_fit,
            white_light: wl_fit,
            inclinometer: Vec::new(),
        },
        cloud: PerSource {
            laser: laser_cloud,
            white_light: wl_cloud,
            inclinometer: Vec::new(),
        },
    })
}

/// One scanner's sweep: the joints' bound variances per pose over the fit's points (the
/// pipeline's split of the pose's cloud, each point on its own phalanx's surface) and over
/// all the surface's points, at the pipeline's fitted axes.
fn pose_bounds(
    pipeline: &Pipeline<'_>,
    clouds: &[PoseCloud],
    surface: &[Surface],
    finger: &NominalFinger,
) -> [Vec<Option<PerPhalanx<Option<f64>>>>; 2] {
    let fits = pipeline.sweep(clouds);
    let (mut fit, mut all) = (Vec::new(), Vec::new());
    for ((cloud, surface), pose) in clouds.iter().zip(surface).zip(&fits.poses) {
        let Ok(f) = &pose.fit else {
            fit.push(None);
            all.push(None);
            continue;
        };
        all.push(bound_of(
            surface.each_ref().map(|s| s.as_slice()),
            &f.axes,
            finger,
        ));
        // The split copies the points bit for bit: each kept point finds its σ by its bits.
        // A point of another body, or an outlier, has none and stays out, as above.
        let fitted: Option<Surface> = pipeline.split(cloud).ok().map(|split| {
            std::array::from_fn(|j| {
                let sigma: HashMap<[u64; 3], f64> = surface[j]
                    .iter()
                    .map(|(p, s)| (p.map(f64::to_bits), *s))
                    .collect();
                split.clouds[j]
                    .iter()
                    .filter_map(|p| sigma.get(&p.map(f64::to_bits)).map(|s| (*p, *s)))
                    .collect()
            })
        });
        fit.push(
            fitted.and_then(|c| bound_of(c.each_ref().map(|s| s.as_slice()), &f.axes, finger)),
        );
    }
    [joints(fit), joints(all)]
}

fn bound_of(
    on: [&[([f64; 3], f64)]; 3],
    axes: &[FittedAxis; 3],
    finger: &NominalFinger,
) -> Option<[f64; 3]> {
    let points: [Vec<[f64; 3]>; 3] = on.map(|c| c.iter().map(|(p, _)| *p).collect());
    let sigma: [Vec<f64>; 3] = on.map(|c| c.iter().map(|(_, s)| *s).collect());
    joint_angle_bound(
        [&points[0], &points[1], &points[2]],
        [&sigma[0], &sigma[1], &sigma[2]],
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
