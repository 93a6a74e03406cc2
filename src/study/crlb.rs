//! The Cramér–Rao lower bound beside the scanners' measured spread: from the fit's own
//! Jacobian at one run's solution, per pose (`run::scanner_bounds`, both scanners: correct for
//! the white light's partial arcs), and in closed form for the laser, as a check of the
//! all-round case.
//!
//! The closed form:
//! A line of N points spread evenly over a length L, each off by independent noise σ across
//! it, has a direction uncertainty of at least √12·σ/(L·√N): the positions along it have
//! variance L²/12. On a cylinder whose points cover the whole circumference, a point's radial
//! noise acts on a given tilt plane with weight cos φ, so only half of the points' information
//! serves each of the two tilt components: σ_θ ≥ √24·σ/(L·√N) (field notes). The laser sees
//! its phalanges all round, so that is the bound per axis; a joint angle is the difference of
//! two axes' in-plane directions (the proximal one: its axis now and in the reference pose),
//! so the variances add. σ is the laser's range noise at normal incidence: the radial noise
//! of a ray at incidence θ is σ₀(1 + tan²θ)·cos θ ≥ σ₀, so the bound stays a lower bound.
//! It is the bound of a fit of each cylinder alone: the finger fit's hinge and coplanarity
//! constraints add information, so the constrained estimate may come out slightly below it.

use serde::{Deserialize, Serialize};

use super::trial::TrialRecord;
use crate::scenario::Scenario;
use crate::{PerPhalanx, PerSource, Phalanx};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CramerRaoPhalanx {
    /// The bound, RMS over the poses and trials (the root of the mean variance), degrees.
    pub bound_deg: f64,
    /// The laser's error spread: root of the mean over the poses of each pose's variance over
    /// the trials, degrees (None with fewer than two trials).
    pub measured_std_dev_deg: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CramerRao {
    /// The per-axis form used, in words.
    pub bound: String,
    pub range_noise_mm: f64,
    pub laser: PerPhalanx<Option<CramerRaoPhalanx>>,
    /// The bound from the fit's Jacobian, per scanner and phalanx (the inclinometer: none).
    #[serde(default)]
    pub jacobian: Option<PerSource<PerPhalanx<Option<Efficiency>>>>,
}

/// Per scanner and pose, the Jacobian bound's variance of each joint angle, deg² (None where
/// the pose has none; the inclinometer's list is empty).
pub type PoseBounds = PerSource<Vec<Option<PerPhalanx<Option<f64>>>>>;

/// The Jacobian bounds of one run: over the points the fit was given (after the pipeline's
/// purge and split), and over every point the instrument returned from the surfaces.
#[derive(Clone, Debug, PartialEq)]
pub struct ScannerBounds {
    pub fit: PoseBounds,
    pub cloud: PoseBounds,
}

/// A scanner's spread beside its Jacobian bound, over the poses that have both.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Efficiency {
    /// Root of the mean over the poses of the bound's variance, degrees: the bound of the
    /// points the fit was given.
    pub bound_deg: f64,
    /// The same over every point the instrument returned from the phalanges' surfaces (the
    /// purge and split left aside): above `bound_deg`'s information by what the pipeline's
    /// clean-up drops (None in summaries written before it was reported).
    #[serde(default)]
    pub cloud_bound_deg: Option<f64>,
    /// Root of the mean over the same poses of each pose's error variance over the trials,
    /// degrees.
    pub measured_std_dev_deg: f64,
    /// Measured over bound: 1 for an efficient estimator, above for one that loses
    /// information (a robust loss, unweighted points of unequal noise, a wrong model).
    pub efficiency: f64,
    /// Poses pooled.
    pub poses: usize,
}

/// Each scanner's efficiency: the per-pose spreads of `poses` (a study's, with at least two
/// trials) against the fit's bounds of `bounds`, with the cloud's bound over the same poses.
pub fn efficiency(
    poses: &[super::summary::PoseStats],
    bounds: &ScannerBounds,
) -> PerSource<PerPhalanx<Option<Efficiency>>> {
    PerSource::from_fn(|src| {
        PerPhalanx::from_fn(|p| {
            let at = |b: &PoseBounds, k: usize| b[src].get(k).copied().flatten().and_then(|b| b[p]);
            let (mut bound, mut cloud, mut measured, mut n) = (0.0, Some(0.0), 0.0, 0usize);
            for (k, pose) in poses.iter().enumerate() {
                let d = pose.error_deg[src][p].as_ref().filter(|d| d.n >= 2);
                if let (Some(b), Some(d)) = (at(&bounds.fit, k), d) {
                    bound += b;
                    cloud = cloud.zip(at(&bounds.cloud, k)).map(|(c, b)| c + b);
                    measured += d.std_dev * d.std_dev;
                    n += 1;
                }
            }
            (n > 0).then(|| {
                let (b, m) = ((bound / n as f64).sqrt(), (measured / n as f64).sqrt());
                Efficiency {
                    bound_deg: b,
                    cloud_bound_deg: cloud.map(|c| (c / n as f64).sqrt()),
                    measured_std_dev_deg: m,
                    efficiency: m / b,
                    poses: n,
                }
            })
        })
    })
}

/// The bound and the measured spread over `records` (successful trials, in trial order).
pub fn cramer_rao(s: &Scenario, records: &[&TrialRecord]) -> CramerRao {
    let sigma = s.instruments.laser.range_noise_mm;
    let length = Phalanx::ALL.map(|p| s.phalanges.get(p).length_mm);
    let axis_var = |points: usize, j: usize| {
        let b = 24f64.sqrt() * sigma / (length[j] * (points as f64).sqrt());
        b * b
    };
    let n = s.sweep.motor_angles_deg().len();
    let laser = PerPhalanx::from_fn(|joint| {
        let j = joint.index();
        // Joint j is read from axes (a, b) at poses (pose, reference or pose).
        let mut var_sum = 0.0;
        let mut count = 0usize;
        for r in records {
            let reference = r.laser_points.iter().position(Option::is_some);
            for k in 0..n.min(r.laser_points.len()) {
                let Some(pts) = r.laser_points[k] else {
                    continue;
                };
                let pts = pts.to_array();
                let v = match joint {
                    Phalanx::Proximal => {
                        let Some(rf) = reference.filter(|&rf| rf != k) else {
                            continue;
                        };
                        let Some(ref_pts) = r.laser_points[rf] else {
                            continue;
                        };
                        axis_var(pts[0], 0) + axis_var(ref_pts.proximal, 0)
                    }
                    _ => axis_var(pts[j - 1], j - 1) + axis_var(pts[j], j),
                };
                var_sum += v;
                count += 1;
            }
        }
        if count == 0 {
            return None;
        }
        let bound_deg = (var_sum / count as f64).sqrt().to_degrees();
        // Measured: each pose's variance over the trials, averaged over the poses.
        let mut vars = Vec::new();
        for k in 0..n {
            let e: Vec<f64> = records
                .iter()
                .filter_map(|r| r.error_deg.laser.get(k).copied().flatten())
                .map(|e| e[joint])
                .collect();
            if e.len() < 2 || (joint == Phalanx::Proximal && e.iter().all(|x| *x == 0.0)) {
                continue; // the reference pose's proximal angle is zero by definition
            }
            let m = e.iter().sum::<f64>() / e.len() as f64;
            vars.push(e.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (e.len() - 1) as f64);
        }
        let measured_std_dev_deg =
            (!vars.is_empty()).then(|| (vars.iter().sum::<f64>() / vars.len() as f64).sqrt());
        Some(CramerRaoPhalanx {
            bound_deg,
            measured_std_dev_deg,
        })
    });
    CramerRao {
        bound: "√24·σ/(L·√N) per axis (full circumference), variances of the two axes added".into(),
        range_noise_mm: sigma,
        laser,
        jacobian: None,
    }
}
