//! One cylinder of known radius fitted to points by geometric least squares: the residual of a
//! point is its distance to the axis minus the radius (not the squared-radius algebraic form,
//! which biases fits to partial arcs, field notes). Levenberg–Marquardt on the
//! normal equations (`solver.rs` says why not the crate); four parameters, re-centred on the starting axis, so the fit
//! is free of the singularities of a global angle parametrisation.

use nalgebra::{DMatrix, DVector, Vector3};

use super::solver::{NormalProblem, minimise, symmetrise};
use super::tube::{F, Lanes, masked};
use crate::reconstruct::error::ReconstructError;
use crate::reconstruct::split::select;

/// A fitted cylinder: a point on its axis, its unit direction, the RMS of the residuals and the
/// solver's iterations.
#[derive(Clone, Debug, PartialEq)]
pub struct CylinderFit {
    pub point: [f64; 3],
    pub direction: [f64; 3],
    pub rms_mm: f64,
    pub evaluations: usize,
}

struct Problem<'a> {
    points: &'a Lanes,
    radius: f64,
    c0: Vector3<f64>,
    d0: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
}

impl Problem<'_> {
    fn axis(&self, x: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let d = (self.d0 + self.e1 * x[0] + self.e2 * x[1]).normalize();
        (self.c0 + self.e1 * x[2] + self.e2 * x[3], d)
    }
}

/// A vector splatted over the lanes.
fn splat(v: &Vector3<f64>) -> [F; 3] {
    [F::splat(v.x), F::splat(v.y), F::splat(v.z)]
}

/// The loops over the points run four lanes at a time on clouds laid out by coordinate, as the
/// finger fit's do (`tube.rs`, which says why): each lane sums its own points.
impl NormalProblem for Problem<'_> {
    fn len(&self) -> usize {
        4
    }

    fn cost(&self, x: &[f64]) -> f64 {
        let (c, d) = self.axis(x);
        let ([cx, cy, cz], [dx, dy, dz]) = (splat(&c), splat(&d));
        let radius = F::splat(self.radius);
        let mut sum = F::ZERO;
        self.points.for_each_group(|x, y, z, mask| {
            let (wx, wy, wz) = (x - cx, y - cy, z - cz);
            // |w × d| − R.
            let (ax, ay, az) = (wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx);
            let r = masked((ax * ax + ay * ay + az * az).sqrt() - radius, mask);
            sum += r * r;
        });
        sum.reduce_add()
    }

    fn rows(&self) -> usize {
        self.points.len()
    }

    fn normal_equations(&self, x: &[f64], jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>) {
        // Analytic: r = |w − (w·d)d| − R with w = p − c. With n the unit radial direction,
        // ∂r/∂c = −n (for moves perpendicular to d) and ∂r/∂d = −(w·d)·n.
        let (c, d) = self.axis(x);
        let raw = self.d0 + self.e1 * x[0] + self.e2 * x[1];
        let norm = raw.norm();
        // ∂d/∂x_k = (I − d dᵀ) e_k / |raw|.
        let dd = [
            (self.e1 - d * d.dot(&self.e1)) / norm,
            (self.e2 - d * d.dot(&self.e2)) / norm,
        ];
        let ([cx, cy, cz], [dx, dy, dz]) = (splat(&c), splat(&d));
        let (g0, g1, f1, f2) = (
            splat(&dd[0]),
            splat(&dd[1]),
            splat(&self.e1),
            splat(&self.e2),
        );
        let radius = F::splat(self.radius);
        let tiny = F::splat(1e-12);
        // Summed in a fixed 4 × 4 block of lanes and added once.
        let mut block = [F::ZERO; 10];
        let mut rhs = [F::ZERO; 4];
        self.points.for_each_group(|x, y, z, mask| {
            let (wx, wy, wz) = (x - cx, y - cy, z - cz);
            let along = wx * dx + wy * dy + wz * dz;
            let (qx, qy, qz) = (wx - dx * along, wy - dy * along, wz - dz * along);
            let dist = (qx * qx + qy * qy + qz * qz).sqrt();
            // `max(1e-12)` as a comparison.
            let dist = dist.simd_gt(tiny).select(dist, tiny);
            let inv = F::ONE / dist;
            let (nx, ny, nz) = (qx * inv, qy * inv, qz * inv);
            let r = masked(dist - radius, mask);
            let dot = |g: &[F; 3]| nx * g[0] + ny * g[1] + nz * g[2];
            let row = [
                masked(-along * dot(&g0), mask),
                masked(-along * dot(&g1), mask),
                masked(-dot(&f1), mask),
                masked(-dot(&f2), mask),
            ];
            let mut idx = 0;
            for a in 0..4 {
                rhs[a] += row[a] * r;
                for b in a..4 {
                    block[idx] += row[a] * row[b];
                    idx += 1;
                }
            }
        });
        let mut idx = 0;
        for a in 0..4 {
            jtr[a] += rhs[a].reduce_add();
            for b in a..4 {
                jtj[(a, b)] += block[idx].reduce_add();
                idx += 1;
            }
        }
        symmetrise(jtj);
    }
}

/// Fits a cylinder of `radius` to `points`, starting from the axis through `start_point` along
/// `start_direction`. For a partial arc the start must lie on the axis side of the surface (a
/// cylinder of the same radius also fits the arc from the other side): the pipeline starts
/// behind the surface along the observation direction.
pub fn fit_cylinder(
    points: &[[f64; 3]],
    radius: f64,
    start_point: [f64; 3],
    start_direction: [f64; 3],
) -> Result<CylinderFit, ReconstructError> {
    if points.len() < 6 {
        return Err(ReconstructError::TooFewPoints {
            found: points.len(),
            needed: 6,
        });
    }
    if let Some(index) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(ReconstructError::NonFinite { index });
    }
    let pts: Vec<Vector3<f64>> = points
        .iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]))
        .collect();
    let lanes = Lanes::new(&pts);
    let d0 = Vector3::from(start_direction);
    if !(d0.norm() > 0.0) {
        return Err(ReconstructError::Degenerate);
    }
    let d0 = d0.normalize();
    let helper = if d0.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = d0.cross(&helper).normalize();
    let e2 = d0.cross(&e1);
    let problem = Problem {
        points: &lanes,
        radius,
        c0: Vector3::from(start_point),
        d0,
        e1,
        e2,
    };
    let (x, report) = minimise(&problem, vec![0.0; 4]);
    if !report.cost.is_finite() {
        return Err(ReconstructError::Degenerate);
    }
    let (c, d) = problem.axis(&x);
    let rms_mm = (report.cost / pts.len() as f64).sqrt();
    // Report the axis point nearest the points' centroid, the direction with positive
    // component along the start.
    let centroid = pts.iter().fold(Vector3::zeros(), |a, p| a + p) / pts.len() as f64;
    let d = if d.dot(&d0) < 0.0 { -d } else { d };
    let point = c + d * (centroid - c).dot(&d);
    Ok(CylinderFit {
        point: point.into(),
        direction: d.into(),
        rms_mm,
        evaluations: report.evaluations,
    })
}

/// The robust start of [`fit_phalanx`] works on an even subsample of at most this many points;
/// the final fit uses every inlier. Measured on a 50 000-point laser phalanx: the start on all
/// points took two thirds of the fit's time and moved the final axis by less than 1e-9°.
const START_POINTS: usize = 4000;

/// 1.4826 × the median of |r| over the selected residuals: a robust σ. O(n).
pub(crate) fn robust_sigma(mut abs: Vec<f64>) -> f64 {
    if abs.is_empty() {
        return 0.0;
    }
    abs.iter_mut().for_each(|r| *r = r.abs());
    let mid = abs.len() / 2;
    let (_, median, _) = abs.select_nth_unstable_by(mid, f64::total_cmp);
    1.4826 * *median
}

/// A phalanx cylinder fitted to a cloud that may carry neighbours' points near the hinges,
/// end caps and outliers: start from the minimax direction (eqs. 1–9) through the centroid,
/// fit the central part only, then keep the points that lie on the fitted surface (within
/// three robust standard deviations, MAD-based) and refit, twice: first on an even subsample,
/// then on all points. `behind` moves the start along +z of the instrument frame (the
/// observation direction) for partial views. Returns the fit and which points it kept.
pub fn fit_phalanx(
    points: &[[f64; 3]],
    radius: f64,
    behind: f64,
) -> Result<(CylinderFit, Vec<bool>), ReconstructError> {
    let (fit, keep, _) = start_phalanx(points, radius, behind)?;
    let fit = fit_cylinder(&select(points, &keep), radius, fit.point, fit.direction)?;
    Ok((fit, keep))
}

/// [`fit_phalanx`] without its last pass: the fit of the subsample's inliers, which of all the
/// points lie within three robust σ of it, and all the points' residuals to it. The finger fit
/// starts from this.
pub(crate) fn start_phalanx(
    points: &[[f64; 3]],
    radius: f64,
    behind: f64,
) -> Result<(CylinderFit, Vec<bool>, Vec<f64>), ReconstructError> {
    // The minimax line of eqs. 1–9 only starts the fit, whose optimum is on all the points: it
    // is taken on the same even subsample as the start fit. On all of a laser pose's points
    // its hull prefilter took a quarter of the pose's fitting time.
    let stride = points.len().div_ceil(START_POINTS).max(1);
    let sub: Vec<[f64; 3]> = points.iter().step_by(stride).copied().collect();
    let d0 = super::minimax::phalanx_direction(&sub, super::minimax::Eq9::AsPrinted)?;
    let n = points.len() as f64;
    let c = points
        .iter()
        .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]])
        .map(|x| x / n);
    // Points on (or near) one line leave the cylinder's axis undetermined: a line is a
    // generator of every cylinder through it.
    let spread = points
        .iter()
        .map(|p| {
            let w = Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
            w.cross(&Vector3::from(d0)).norm()
        })
        .fold(0.0, f64::max);
    if !(spread > 0.05 * radius) {
        return Err(ReconstructError::Degenerate);
    }
    let start = [c[0], c[1], c[2] + behind];
    let along: Vec<f64> = sub
        .iter()
        .map(|p| (0..3).map(|k| (p[k] - c[k]) * d0[k]).sum())
        .collect();
    let (lo, hi) = along
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
            (a.min(s), b.max(s))
        });
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let central: Vec<bool> = along
        .iter()
        .map(|s| (s - mid).abs() <= 0.6 * half)
        .collect();
    // The fit of the central part starts the finger fit as it is. A robust refit on the
    // subsample's inliers first (as before) cost a third of a white-light pose's fitting time;
    // without it no white-light angle of paper.toml's run moved by more than 8e-4° (laser
    // 4e-5°), against errors of 0.005–0.013°. The finger fit is robust itself.
    let fit = fit_cylinder(&select(&sub, &central), radius, start, d0)?;
    // Which of all the points lie within three robust σ (σ from the central points). Where
    // the subsample is every point (white-light phalanges), its residuals are all of them.
    let sub_res = residuals(&sub, radius, &fit);
    let sigma = robust_sigma(
        sub_res
            .iter()
            .zip(&central)
            .filter(|(_, k)| **k)
            .map(|(r, _)| *r)
            .collect(),
    )
    .max(1e-6);
    let res = if stride == 1 {
        sub_res
    } else {
        residuals(points, radius, &fit)
    };
    let keep: Vec<bool> = res.iter().map(|r| r.abs() <= 3.0 * sigma).collect();
    Ok((fit, keep, res))
}

/// Distance to the fitted axis minus the radius, per point, mm.
pub fn residuals(points: &[[f64; 3]], radius: f64, fit: &CylinderFit) -> Vec<f64> {
    let c = Vector3::from(fit.point);
    let d = Vector3::from(fit.direction);
    points
        .iter()
        .map(|p| (Vector3::from(*p) - c).cross(&d).norm() - radius)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a cylinder around the axis (origin, dir), over the angular range `arc` (rad)
    /// centred on the side facing −z, with Gaussian radial noise `sigma`.
    fn cylinder(dir: [f64; 3], radius: f64, arc: f64, sigma: f64, seed: u64) -> Vec<[f64; 3]> {
        use rand::Rng;
        use rand_distr::{Distribution, Normal};
        let mut r = crate::rng::stream(seed, "test/cylinder-fit", 0);
        let d = Vector3::from(dir).normalize();
        let e1 = d.cross(&Vector3::z()).normalize();
        let e2 = d.cross(&e1);
        let noise = Normal::new(0.0, sigma.max(1e-300)).unwrap();
        (0..4000)
            .map(|_| {
                let t: f64 = r.random_range(-20.0..20.0);
                let phi: f64 = r.random_range(-0.5 * arc..0.5 * arc);
                let n = e1 * phi.sin() - e2 * phi.cos();
                let n = if n.z > 0.0 && arc < std::f64::consts::TAU {
                    -n
                } else {
                    n
                };
                let rr = radius
                    + if sigma > 0.0 {
                        noise.sample(&mut r)
                    } else {
                        0.0
                    };
                (d * t + n * rr).into()
            })
            .collect()
    }

    fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
        let (a, b) = (Vector3::from(a).normalize(), Vector3::from(b).normalize());
        a.dot(&b).abs().min(1.0).acos().to_degrees()
    }

    #[test]
    fn lane_passes_equal_the_point_by_point_sums_for_every_cloud_size() {
        // The padding of the last group of four must add nothing, whatever the size.
        let pts = cylinder([1.0, 0.3, 0.2], 5.0, 3.0, 0.05, 9);
        let d0 = Vector3::new(1.0, 0.25, 0.2).normalize();
        let e1 = d0.cross(&Vector3::x()).normalize();
        let e2 = d0.cross(&e1);
        for n in [6, 7, 8, 9, 10, 101] {
            let p: Vec<Vector3<f64>> = pts[..n].iter().map(|p| Vector3::from(*p)).collect();
            let lanes = Lanes::new(&p);
            let problem = Problem {
                points: &lanes,
                radius: 5.0,
                c0: Vector3::new(0.1, -0.2, 0.3),
                d0,
                e1,
                e2,
            };
            let x = [0.01, -0.02, 0.1, 0.05];
            let (c, d) = problem.axis(&x);
            let raw = d0 + e1 * x[0] + e2 * x[1];
            let dd = [
                (e1 - d * d.dot(&e1)) / raw.norm(),
                (e2 - d * d.dot(&e2)) / raw.norm(),
            ];
            let (mut cost, mut jtj, mut jtr) = (0.0, [[0.0; 4]; 4], [0.0; 4]);
            for q in &p {
                let w = q - c;
                let along = w.dot(&d);
                let perp = w - d * along;
                let n = perp / perp.norm();
                let r = perp.norm() - 5.0;
                cost += r * r;
                let row = [
                    -along * n.dot(&dd[0]),
                    -along * n.dot(&dd[1]),
                    -n.dot(&e1),
                    -n.dot(&e2),
                ];
                for a in 0..4 {
                    jtr[a] += row[a] * r;
                    for b in 0..4 {
                        jtj[a][b] += row[a] * row[b];
                    }
                }
            }
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
            assert!(close(problem.cost(&x), cost), "n {n}: cost");
            let (mut m, mut v) = (DMatrix::zeros(4, 4), DVector::zeros(4));
            problem.normal_equations(&x, &mut m, &mut v);
            for a in 0..4 {
                assert!(close(v[a], jtr[a]), "n {n}: Jᵀr[{a}]");
                for b in 0..4 {
                    assert!(close(m[(a, b)], jtj[a][b]), "n {n}: JᵀJ[{a}][{b}]");
                }
            }
        }
    }

    #[test]
    fn recovers_a_noiseless_cylinder_from_a_rough_start() {
        let dir = [0.9, 0.3, 0.2];
        for arc in [std::f64::consts::TAU, 2.0] {
            let pts = cylinder(dir, 8.0, arc, 0.0, 1);
            let centroid = pts
                .iter()
                .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]])
                .map(|x| x / pts.len() as f64);
            // The arc faces −z (towards the viewer): start behind the surface, along +z, as the
            // pipeline does from the observation direction; the full cylinder from its centroid.
            let behind = if arc < 6.0 { 4.0 } else { 0.0 };
            let start = [centroid[0], centroid[1], centroid[2] + behind];
            let fit = fit_cylinder(&pts, 8.0, start, [1.0, 0.1, 0.0]).unwrap();
            assert!(
                angle_deg(fit.direction, dir) < 1e-6,
                "arc {arc}: {}°",
                angle_deg(fit.direction, dir)
            );
            assert!(fit.rms_mm < 1e-9, "rms {}", fit.rms_mm);
        }
    }

    #[test]
    fn a_noisy_partial_arc_gives_an_unbiased_direction() {
        let dir = [0.8, -0.5, 0.3];
        let errors: Vec<f64> = (0..10)
            .map(|seed| {
                let pts = cylinder(dir, 8.0, 2.2, 0.05, seed);
                let fit = fit_cylinder(&pts, 8.0, [0.0, 0.0, 3.0], [0.8, -0.45, 0.25]).unwrap();
                assert!((fit.rms_mm / 0.05 - 1.0).abs() < 0.1, "rms {}", fit.rms_mm);
                angle_deg(fit.direction, dir)
            })
            .collect();
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        assert!(
            mean < 0.1,
            "mean direction error {mean}° on a 126° arc with σ = 0.05 mm"
        );
    }

    #[test]
    fn too_few_or_bad_points_are_typed_errors() {
        assert!(matches!(
            fit_cylinder(&[[0.0; 3]; 3], 8.0, [0.0; 3], [1.0, 0.0, 0.0]),
            Err(ReconstructError::TooFewPoints { .. })
        ));
        let mut pts = cylinder([1.0, 0.0, 0.0], 8.0, 3.0, 0.0, 2);
        pts[7][1] = f64::NAN;
        assert_eq!(
            fit_cylinder(&pts, 8.0, [0.0; 3], [1.0, 0.0, 0.0]),
            Err(ReconstructError::NonFinite { index: 7 })
        );
    }
}
