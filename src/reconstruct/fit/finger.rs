//! One pose's finger fit (paper §3.3) from its phalanx clouds: per-cylinder start fits
//! (`start_phalanx`), hinge-band clean-up, the start axes, the three-cylinder fit, the
//! diagnostics.
//!
//! The paper starts its three-cylinder fit from the minimax directions (eq. 9). Here each
//! cylinder is first fitted alone from that direction (`start_phalanx`), which gives the joint
//! fit a point on each axis (on the axis side of a partial arc: a cylinder of the same radius
//! also fits the arc from the other side), the robust scale of each phalanx's residuals (the
//! loss scale) and the points that belong to a neighbour. The joint fit's optimum does not
//! depend on the start when it converges; a start from the bare minimax directions was not
//! tried.

use serde::Serialize;

use super::cylinder::{CylinderFit, start_phalanx};
use super::loss::RobustLoss;
use super::three_cylinders::{
    Axes, FitSetup, V3, chain_bound, plane_normal, solve, solve_weighted,
};
use super::tube::tube_distance;
use super::weights::{Weighting, residual_scales};
use crate::reconstruct::error::ReconstructError;
use crate::reconstruct::nominal::NominalFinger;
use crate::reconstruct::split::PhalanxClouds;
use crate::scenario::{FitMethod, LossKind};

/// What the finger fit reads of the reconstruction settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitSettings {
    /// The formulation: `Paper` (penalties) or `Chain` (constraints exact).
    pub method: FitMethod,
    /// The robust loss on the point residuals.
    pub loss: LossKind,
    /// The loss scale, in robust standard deviations of each phalanx's residuals after its
    /// start fit.
    pub loss_scale_sigmas: f64,
    /// Weight of the `Paper` method's hinge-continuity and coplanarity penalties, relative to
    /// all of a pose's points seeing the same error.
    pub constraint_weight: f64,
}

/// How much of each phalanx's surface the instrument saw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// All around (the laser arm).
    Complete,
    /// One side, seen along +z of the instrument frame (the white-light pair): the axes lie
    /// behind the points.
    Partial,
}

/// One fitted phalanx cylinder, mm, instrument frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FittedAxis {
    /// The proximal hinge point.
    pub start_mm: [f64; 3],
    /// The distal end: the next hinge, or the fingertip.
    pub end_mm: [f64; 3],
    /// Unit direction from start to end.
    pub direction: [f64; 3],
    pub radius_mm: f64,
}

/// How well one pose's fit went.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitDiagnostics {
    pub method: FitMethod,
    /// Points each phalanx's fit used (after purge, split and hinge-band clean-up).
    pub points: [usize; 3],
    /// RMS of the geometric residuals (distance to the cylinder's surface) per phalanx.
    pub residual_rms_mm: [f64; 3],
    /// 1.4826 × median |residual| per phalanx: the noise the fit sees, outliers aside.
    pub robust_sigma_mm: [f64; 3],
    /// Share of each phalanx's points farther than three robust σ from its surface: end caps,
    /// neighbours' points near the hinges, outliers. The robust loss bounds their pull; they
    /// dominate `residual_rms_mm`.
    pub off_surface_fraction: [f64; 3],
    /// Largest distance of the six cylinder end points from their least-squares plane.
    pub coplanarity_mm: f64,
    /// Distance from the end of each cylinder to the start of the next (proximal–medial,
    /// medial–distal).
    pub hinge_gap_mm: [f64; 2],
    /// Neighbour points removed from each cloud near the hinges.
    pub band_points_removed: usize,
    /// Residual evaluations the solver made.
    pub evaluations: usize,
    pub converged: bool,
    /// The solver's termination reason.
    pub termination: String,
    /// √(λmax/λmin) of the column-scaled normal matrix (1e16 = singular; a straight finger in
    /// the chain method leaves its plane's roll unobserved).
    pub condition_number: f64,
}

/// One pose's reconstruction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FingerFit {
    pub axes: [FittedAxis; 3],
    pub diagnostics: FitDiagnostics,
}

impl FingerFit {
    pub fn directions(&self) -> [[f64; 3]; 3] {
        self.axes.each_ref().map(|a| a.direction)
    }
}

fn v(p: &[f64; 3]) -> V3 {
    V3::new(p[0], p[1], p[2])
}

fn robust_sigma(res: impl Iterator<Item = f64>) -> f64 {
    super::cylinder::robust_sigma(res.collect())
}

/// The Cramér–Rao bound of one pose's joint angles at the fitted `axes`, from the points on
/// each phalanx (mm, the axes' frame) and each point's noise off its surface (1σ, mm): the
/// information the fit's own residual (the point-to-tube distance) carries about the
/// constrained finger (coplanar axes, continuous hinges). The variances (deg²) of the proximal
/// axis's in-plane direction and of the medial and distal joint angles; None if the points
/// leave the finger undetermined. It is not part of the reconstruction: what each point's
/// noise is, the caller knows from the instrument.
pub fn joint_angle_bound(
    points: [&[[f64; 3]]; 3],
    sigma_mm: [&[f64]; 3],
    axes: &[FittedAxis; 3],
    finger: &NominalFinger,
) -> Option<[f64; 3]> {
    let pts: [Vec<V3>; 3] = points.map(|c| c.iter().map(|p| V3::from(*p)).collect());
    let a = Axes {
        hinge: axes.each_ref().map(|f| V3::from(f.start_mm)),
        dir: axes.each_ref().map(|f| V3::from(f.direction).normalize()),
    };
    chain_bound(
        [&pts[0], &pts[1], &pts[2]],
        sigma_mm,
        &a,
        finger.length_mm,
        finger.radius_mm,
    )
    // rad² to deg².
    .map(|v| v.map(|r| r * (180.0 / std::f64::consts::PI).powi(2)))
}

/// Fits the finger to one pose's phalanx clouds, seeing only the clouds, the nominal radii
/// and lengths, and with `Weighting::Noise` the instrument's declared noise model.
pub fn fit_finger(
    clouds: &PhalanxClouds,
    finger: &NominalFinger,
    settings: &FitSettings,
    view: View,
    weighting: &Weighting,
) -> Result<FingerFit, ReconstructError> {
    // Each cylinder alone, from its minimax direction.
    let mut starts: Vec<(CylinderFit, Vec<bool>, Vec<f64>)> = Vec::with_capacity(3);
    for j in 0..3 {
        let r = finger.radius_mm[j];
        let behind = match view {
            View::Complete => 0.0,
            View::Partial => 2.0 * r / std::f64::consts::PI,
        };
        starts.push(start_phalanx(&clouds.clouds[j], r, behind).map_err(|e| e.in_phalanx(j))?);
    }
    // σ of each start's kept points (their residuals come with the start).
    let sigma: [f64; 3] = std::array::from_fn(|j| {
        let (_, keep, res) = &starts[j];
        robust_sigma(res.iter().zip(keep).filter(|(_, k)| **k).map(|(r, _)| *r))
    });

    // Hinge bands: a point the own start rejects but a neighbour's start fits goes.
    let mut used: [Vec<V3>; 3] = Default::default();
    let mut band_points_removed = 0;
    for j in 0..3usize {
        let neighbours: Vec<usize> = [j.wrapping_sub(1), j + 1]
            .into_iter()
            .filter(|&k| k < 3)
            .collect();
        for (p, keep) in clouds.clouds[j].iter().zip(&starts[j].1) {
            let foreign = !keep
                && neighbours.iter().any(|&k| {
                    let f = &starts[k].0;
                    let off = (v(p) - v(&f.point)).cross(&v(&f.direction)).norm();
                    (off - finger.radius_mm[k]).abs() <= 3.0 * sigma[k].max(1e-6)
                });
            if foreign {
                band_points_removed += 1;
            } else {
                used[j].push(v(p));
            }
        }
    }

    // Orient each direction towards the tip (from the centroids of the points it kept) and
    // place each cylinder's hinge so that it is centred on the extent of those points.
    let centroid: [V3; 3] = std::array::from_fn(|j| {
        let (sum, n) = clouds.clouds[j]
            .iter()
            .zip(&starts[j].1)
            .filter(|(_, k)| **k)
            .fold((V3::zeros(), 0usize), |(s, n), (p, _)| (s + v(p), n + 1));
        sum / n.max(1) as f64
    });
    let mut start = Axes {
        hinge: [V3::zeros(); 3],
        dir: [V3::zeros(); 3],
    };
    for j in 0..3 {
        let mut d = v(&starts[j].0.direction);
        let toward = if j < 2 {
            centroid[j + 1] - centroid[j]
        } else {
            centroid[2] - centroid[1]
        };
        if d.dot(&toward) < 0.0 {
            d = -d;
        }
        let c = v(&starts[j].0.point);
        let (lo, hi) = clouds.clouds[j]
            .iter()
            .zip(&starts[j].1)
            .filter(|(_, k)| **k)
            .map(|(p, _)| (v(p) - c).dot(&d))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                (a.min(t), b.max(t))
            });
        start.hinge[j] = c + d * (0.5 * (lo + hi) - 0.5 * finger.length_mm[j]);
        start.dir[j] = d;
    }

    let setup = FitSetup {
        method: settings.method,
        radius: finger.radius_mm,
        length: finger.length_mm,
        loss: std::array::from_fn(|j| RobustLoss {
            kind: settings.loss,
            scale: (settings.loss_scale_sigmas * sigma[j]).max(1e-6),
        }),
        constraint_weight: settings.constraint_weight,
    };
    let points = [&used[0][..], &used[1][..], &used[2][..]];
    let mut solved = solve(points, &start, &setup)?;
    if let Weighting::Noise(noise) = weighting {
        // Each point's σ at its depth and incidence on the equal-weight fit, then the fit
        // again from there. One round: the incidences move with the axes by far less than
        // the weights' own uncertainty.
        let scales: [Vec<f64>; 3] =
            std::array::from_fn(|j| residual_scales(points[j], &solved.axes, j, noise));
        let first = solved.evaluations;
        solved = solve_weighted(
            points,
            [&scales[0][..], &scales[1][..], &scales[2][..]],
            &solved.axes,
            &setup,
        )?;
        solved.evaluations += first;
    }
    let a = solved.axes;

    // The residuals alone (`tube_distance` is `tube_residual`'s residual without the
    // gradients: 8 % of a white-light pose's fit went into the gradients thrown away here).
    let res: [Vec<f64>; 3] = std::array::from_fn(|j| {
        used[j]
            .iter()
            .map(|p| {
                tube_distance(
                    p,
                    &a.hinge[j],
                    &a.dir[j],
                    finger.length_mm[j],
                    finger.radius_mm[j],
                )
            })
            .collect()
    });
    let sigma_fit: [f64; 3] = std::array::from_fn(|j| robust_sigma(res[j].iter().copied()));
    if !solved.converged {
        return Err(ReconstructError::NotConverged {
            termination: solved.termination,
            evaluations: solved.evaluations,
        });
    }
    // A fit whose typical residual is a tenth of the radius has not found the phalanx: the
    // angles it would give mean nothing.
    for j in 0..3 {
        if !(sigma_fit[j] <= 0.1 * finger.radius_mm[j]) {
            return Err(ReconstructError::PoorFit {
                phalanx: crate::Phalanx::ALL[j],
                sigma_mm: sigma_fit[j],
                radius_mm: finger.radius_mm[j],
            });
        }
    }
    let ends: [V3; 3] = std::array::from_fn(|j| a.hinge[j] + a.dir[j] * finger.length_mm[j]);
    let corners: Vec<V3> = a.hinge.iter().chain(&ends).copied().collect();
    let mean = corners.iter().sum::<V3>() / 6.0;
    let spread: Vec<V3> = corners.iter().map(|c| c - mean).collect();
    let normal = plane_normal(&spread);
    let coplanarity_mm = spread
        .iter()
        .map(|c| c.dot(&normal).abs())
        .fold(0.0, f64::max);
    Ok(FingerFit {
        axes: std::array::from_fn(|j| FittedAxis {
            start_mm: a.hinge[j].into(),
            end_mm: ends[j].into(),
            direction: a.dir[j].into(),
            radius_mm: finger.radius_mm[j],
        }),
        diagnostics: FitDiagnostics {
            method: settings.method,
            points: std::array::from_fn(|j| used[j].len()),
            residual_rms_mm: std::array::from_fn(|j| {
                (res[j].iter().map(|r| r * r).sum::<f64>() / res[j].len().max(1) as f64).sqrt()
            }),
            robust_sigma_mm: sigma_fit,
            off_surface_fraction: std::array::from_fn(|j| {
                let limit = 3.0 * sigma_fit[j];
                res[j].iter().filter(|r| r.abs() > limit).count() as f64
                    / res[j].len().max(1) as f64
            }),
            coplanarity_mm,
            hinge_gap_mm: [0, 1].map(|j| (ends[j] - a.hinge[j + 1]).norm()),
            band_points_removed,
            evaluations: solved.evaluations,
            converged: solved.converged,
            termination: solved.termination,
            condition_number: solved.condition_number,
        },
    })
}
