//! The finger fit of paper §3.3: three cylinders of the known radii and hinge-to-hinge lengths
//! fitted together by nonlinear least squares (Levenberg–Marquardt
//! on the normal equations, `solver.rs`), in one of two formulations:
//!
//! - `paper`: each cylinder free, a hinge point and a direction (15 parameters); the hinge
//!   continuity (the end of one cylinder is the start of the next) and the coplanarity of the
//!   axes enter as weighted penalties, as the paper describes;
//! - `chain`: a planar kinematic chain, the base hinge point, the plane's normal and three
//!   in-plane angles (8 parameters): continuity and coplanarity hold by construction.
//!
//! Each point's residual is its geometric distance to its own cylinder's lateral surface, a
//! tube of finite length: the distance to the axis minus the radius between the two hinges,
//! the distance to the tube's rim beyond them. The finite length is what places each cylinder
//! along its axis. A robust loss (see `loss.rs`) bounds the pull of the points that are not on
//! the surface (end caps, neighbours' points near a hinge, outliers).
//!
//! Parameters are offsets from the start, so the solver starts at zero and no global angle
//! chart is involved. The Jacobian is analytic per point, chained through the derivatives of
//! the three axes with respect to the parameters, which are taken by central differences of
//! the small axis map (a handful of vectors, not the points).

use nalgebra::{DMatrix, DVector, SymmetricEigen, Vector3};

use super::loss::RobustLoss;
use super::solver::{NormalProblem, accumulate, condition_number, minimise, symmetrise};
use super::tube::{Lanes, Tube, cost_sum, normal_sums, tube_point};
use crate::reconstruct::error::ReconstructError;
use crate::scenario::FitMethod;

pub(crate) type V3 = Vector3<f64>;

/// The three phalanx axes: each cylinder's proximal hinge point and unit direction (towards
/// the tip), mm, instrument frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Axes {
    pub hinge: [V3; 3],
    pub dir: [V3; 3],
}

/// The solver's account of one fit.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Solved {
    pub axes: Axes,
    pub evaluations: usize,
    pub converged: bool,
    pub termination: String,
    /// √(λmax/λmin) of the column-scaled normal matrix at the solution.
    pub condition_number: f64,
}

/// Orthonormal pair perpendicular to a unit vector.
pub(crate) fn perpendiculars(d: V3) -> [V3; 2] {
    let helper = if d.x.abs() < 0.9 { V3::x() } else { V3::y() };
    let e1 = d.cross(&helper).normalize();
    [e1, d.cross(&e1)]
}

/// The map from parameters (offsets from the start) to the three axes.
enum Param {
    Paper {
        h0: [V3; 3],
        d0: [V3; 3],
        e: [[V3; 2]; 3],
    },
    Chain {
        h0: V3,
        n0: V3,
        e: [V3; 2],
        u0: V3,
        phi0: [f64; 3],
        length: [f64; 3],
    },
}

impl Param {
    fn new(method: FitMethod, start: &Axes, length: [f64; 3]) -> Param {
        match method {
            FitMethod::Paper => Param::Paper {
                h0: start.hinge,
                d0: start.dir,
                e: start.dir.map(perpendiculars),
            },
            FitMethod::Chain => {
                let n0 = plane_normal(&start.dir);
                let u0 = (start.dir[0] - n0 * n0.dot(&start.dir[0])).normalize();
                let v0 = n0.cross(&u0);
                Param::Chain {
                    h0: start.hinge[0],
                    n0,
                    e: perpendiculars(n0),
                    u0,
                    phi0: start.dir.map(|d| d.dot(&v0).atan2(d.dot(&u0))),
                    length,
                }
            }
        }
    }

    fn len(&self) -> usize {
        match self {
            Param::Paper { .. } => 15,
            Param::Chain { .. } => 8,
        }
    }

    fn axes(&self, x: &[f64]) -> Axes {
        match self {
            Param::Paper { h0, d0, e } => Axes {
                hinge: std::array::from_fn(|j| {
                    h0[j] + V3::new(x[5 * j], x[5 * j + 1], x[5 * j + 2])
                }),
                dir: std::array::from_fn(|j| {
                    (d0[j] + e[j][0] * x[5 * j + 3] + e[j][1] * x[5 * j + 4]).normalize()
                }),
            },
            Param::Chain {
                h0,
                n0,
                e,
                u0,
                phi0,
                length,
            } => {
                let n = (n0 + e[0] * x[3] + e[1] * x[4]).normalize();
                let u = (u0 - n * n.dot(u0)).normalize();
                let v = n.cross(&u);
                let dir: [V3; 3] = std::array::from_fn(|j| {
                    let phi = phi0[j] + x[5 + j];
                    u * phi.cos() + v * phi.sin()
                });
                let mut hinge = [h0 + V3::new(x[0], x[1], x[2]); 3];
                for j in 1..3 {
                    hinge[j] = hinge[j - 1] + dir[j - 1] * length[j - 1];
                }
                Axes { hinge, dir }
            }
        }
    }
}

/// The step of the axis map's central differences.
const AXIS_STEP: f64 = 1e-6;

impl Param {
    /// ∂(hinge_j, dir_j)/∂x for each phalanx (6 × n each), by central differences of the axis
    /// map; `also(k, plus, minus)` sees the axes at x ± the step in parameter k.
    fn axis_derivatives(
        &self,
        x: &[f64],
        mut also: impl FnMut(usize, &Axes, &Axes),
    ) -> [DMatrix<f64>; 3] {
        let n = self.len();
        let mut g: [DMatrix<f64>; 3] = std::array::from_fn(|_| DMatrix::zeros(6, n));
        let mut xp = x.to_vec();
        for k in 0..n {
            xp[k] = x[k] + AXIS_STEP;
            let plus = self.axes(&xp);
            xp[k] = x[k] - AXIS_STEP;
            let minus = self.axes(&xp);
            xp[k] = x[k];
            for j in 0..3 {
                let dh = (plus.hinge[j] - minus.hinge[j]) / (2.0 * AXIS_STEP);
                let dd = (plus.dir[j] - minus.dir[j]) / (2.0 * AXIS_STEP);
                for a in 0..3 {
                    g[j][(a, k)] = dh[a];
                    g[j][(3 + a, k)] = dd[a];
                }
            }
            also(k, &plus, &minus);
        }
        g
    }
}

/// The normal of the plane that best holds three directions (the eigenvector of Σ d dᵀ with the
/// smallest eigenvalue). For a straight finger it is any perpendicular of the common axis.
pub(crate) fn plane_normal(dirs: &[V3]) -> V3 {
    let m = dirs
        .iter()
        .fold(nalgebra::Matrix3::zeros(), |a, d| a + d * d.transpose());
    let eig = SymmetricEigen::new(m);
    let k = eig.eigenvalues.imin();
    eig.eigenvectors.column(k).into_owned().normalize()
}

struct Problem<'a> {
    clouds: [&'a Lanes; 3],
    radius: [f64; 3],
    length: [f64; 3],
    loss: [RobustLoss; 3],
    param: Param,
    /// Multiplies the penalty residuals of the paper formulation (0 for the chain).
    penalty: f64,
    /// Mean length, mm: turns the coplanarity triple product into a length.
    mean_length: f64,
}

const PENALTIES: usize = 7;

/// The most parameters one phalanx's axis depends on (8 for the distal phalanx in the chain).
const MAX_ACTIVE: usize = 8;

impl Problem<'_> {
    fn penalties(&self, a: &Axes) -> [f64; PENALTIES] {
        let mut out = [0.0; PENALTIES];
        for j in 0..2 {
            let gap = a.hinge[j] + a.dir[j] * self.length[j] - a.hinge[j + 1];
            for k in 0..3 {
                out[3 * j + k] = self.penalty * gap[k];
            }
        }
        out[6] = self.penalty * self.mean_length * a.dir[0].cross(&a.dir[1]).dot(&a.dir[2]);
        out
    }

    fn tube(&self, a: &Axes, j: usize) -> Tube {
        Tube {
            hinge: a.hinge[j],
            dir: a.dir[j],
            length: self.length[j],
            radius: self.radius[j],
        }
    }

    fn cost_at(&self, x: &[f64]) -> f64 {
        let a = self.param.axes(x);
        let mut cost = 0.0;
        for j in 0..3 {
            cost += cost_sum(self.clouds[j], &self.tube(&a, j), self.loss[j]);
        }
        if self.penalty > 0.0 {
            cost += self.penalties(&a).iter().map(|v| v * v).sum::<f64>();
        }
        cost
    }

    /// ∂(hinge_j, dir_j)/∂x for each phalanx (6 × n each), by central differences of the axis
    /// map, and the same for the penalties.
    fn axis_derivatives(&self, x: &[f64]) -> ([DMatrix<f64>; 3], DMatrix<f64>) {
        let n = self.param.len();
        let mut gp = DMatrix::zeros(PENALTIES, n);
        let g = self.param.axis_derivatives(x, |k, plus, minus| {
            if self.penalty > 0.0 {
                let (pp, pm) = (self.penalties(plus), self.penalties(minus));
                for r in 0..PENALTIES {
                    gp[(r, k)] = (pp[r] - pm[r]) / (2.0 * AXIS_STEP);
                }
            }
        });
        (g, gp)
    }

    /// The normal equations at x, and with `COST` the cost at x (`cost_at`, bit for bit: the
    /// same residuals summed in the same order; NaN without). Only the first pass of a fit
    /// needs the cost: the sum is left out of the others' loop over the points.
    fn assemble<const COST: bool>(
        &self,
        x: &[f64],
        jtj: &mut DMatrix<f64>,
        jtr: &mut DVector<f64>,
    ) -> f64 {
        let mut cost = 0.0;
        let a = self.param.axes(x);
        let n = self.param.len();
        let (g, gp) = self.axis_derivatives(x);
        for j in 0..3 {
            // The parameters this phalanx's axis depends on (5 of 15 for the paper method).
            let active: Vec<usize> = (0..n)
                .filter(|&k| (0..6).any(|q| g[j][(q, k)] != 0.0))
                .collect();
            // Its nonzero axis derivatives: (column among `active`, component, value); 9 for
            // the paper method instead of the 30 of the dense 6 × 5 block.
            let terms: Vec<(usize, usize, f64)> = active
                .iter()
                .enumerate()
                .flat_map(|(a, &k)| {
                    let gj = &g[j];
                    (0..6).filter_map(move |q| {
                        let v = gj[(q, k)];
                        (v != 0.0).then_some((a, q, v))
                    })
                })
                .collect();
            // A phalanx's axis depends on at most 8 parameters (the distal one in the chain).
            // Each point's gradient is a 6-vector in (hinge, direction): the points' weighted
            // outer products are summed in a fixed 6 × 6 array (21 products a point, no
            // indirection) and mapped to the parameters once, block = Gᵀ·M·G with G the
            // axis derivatives: fewer indexed products a point than mapping every point's
            // gradient to the parameters first (docs/performance.md).
            let k = active.len();
            assert!(k <= MAX_ACTIVE, "an axis depends on {k} parameters");
            let sums = normal_sums::<COST>(self.clouds[j], &self.tube(&a, j), self.loss[j]);
            let (m6, v6) = (sums.m, sums.v);
            if COST {
                cost += sums.cost;
            }
            let mut full = [[0.0f64; 6]; 6];
            let mut idx = 0;
            for r in 0..6 {
                for c in r..6 {
                    full[r][c] = m6[idx];
                    full[c][r] = m6[idx];
                    idx += 1;
                }
            }
            // Map through G (its nonzero entries in `terms`).
            let mut mg = [[0.0f64; MAX_ACTIVE]; 6]; // M·G, 6 × k
            for &(c, q, v) in &terms {
                for r in 0..6 {
                    mg[r][c] += full[r][q] * v;
                }
            }
            let mut block = [[0.0f64; MAX_ACTIVE]; MAX_ACTIVE];
            let mut rhs = [0.0f64; MAX_ACTIVE];
            for &(r, q, v) in &terms {
                rhs[r] += v * v6[q];
                for c in 0..k {
                    block[r][c] += v * mg[q][c];
                }
            }
            for r in 0..k {
                jtr[active[r]] += rhs[r];
                for c in r..k {
                    let (a, b) = (active[r].min(active[c]), active[r].max(active[c]));
                    jtj[(a, b)] += block[r][c];
                }
            }
        }
        if self.penalty > 0.0 {
            let all: Vec<usize> = (0..n).collect();
            let penalties = self.penalties(&a);
            for (r, &v) in penalties.iter().enumerate() {
                let row: Vec<f64> = (0..n).map(|k| gp[(r, k)]).collect();
                accumulate(jtj, jtr, &all, &row, v);
            }
            cost += penalties.iter().map(|v| v * v).sum::<f64>();
        }
        symmetrise(jtj);
        if COST { cost } else { f64::NAN }
    }
}

impl NormalProblem for Problem<'_> {
    fn len(&self) -> usize {
        self.param.len()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        self.cost_at(x)
    }
    fn rows(&self) -> usize {
        self.clouds.iter().map(|c| c.len()).sum::<usize>()
            + if self.penalty > 0.0 { PENALTIES } else { 0 }
    }
    fn normal_equations(&self, x: &[f64], jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>) {
        self.assemble::<false>(x, jtj, jtr);
    }
    fn normal_equations_and_cost(
        &self,
        x: &[f64],
        jtj: &mut DMatrix<f64>,
        jtr: &mut DVector<f64>,
    ) -> f64 {
        self.assemble::<true>(x, jtj, jtr)
    }
}

/// Everything the finger fit needs besides the points.
pub(crate) struct FitSetup {
    pub method: FitMethod,
    pub radius: [f64; 3],
    pub length: [f64; 3],
    pub loss: [RobustLoss; 3],
    /// Penalty weight relative to all points seeing the same error (paper method only).
    pub constraint_weight: f64,
}

/// Above three times this many points the fit first runs on an even subsample of about this
/// size and then on all points from there: the subsample does the travelling, the full set
/// the last iterations. The optimum is the full set's. Measured on the laser poses of
/// paper.toml: against the fit on all points from the start it halves the passes over the
/// points; a 10 000-point subsample leaves the full set 10 evaluations per pose where a
/// 3 000-point one left 13.5.
const COARSE_POINTS: usize = 10000;

/// Fits the three cylinders from `start`, every point alike.
pub(crate) fn solve(
    clouds: [&[V3]; 3],
    start: &Axes,
    setup: &FitSetup,
) -> Result<Solved, ReconstructError> {
    solve_with(clouds, None, start, setup)
}

/// Fits the three cylinders from `start`, each point's residual multiplied by its scale
/// (`scales`, one per point: σ_ref/σ of that point, weighted least squares).
pub(crate) fn solve_weighted(
    clouds: [&[V3]; 3],
    scales: [&[f64]; 3],
    start: &Axes,
    setup: &FitSetup,
) -> Result<Solved, ReconstructError> {
    solve_with(clouds, Some(scales), start, setup)
}

fn solve_with(
    clouds: [&[V3]; 3],
    scales: Option<[&[f64]; 3]>,
    start: &Axes,
    setup: &FitSetup,
) -> Result<Solved, ReconstructError> {
    let total: usize = clouds.iter().map(|c| c.len()).sum();
    if total <= 3 * COARSE_POINTS {
        return solve_once(clouds, scales, start, setup);
    }
    let stride = total.div_ceil(COARSE_POINTS);
    let sub: [Vec<V3>; 3] = clouds.map(|c| c.iter().step_by(stride).copied().collect());
    let sub_scales: Option<[Vec<f64>; 3]> =
        scales.map(|s| s.map(|c| c.iter().step_by(stride).copied().collect()));
    let coarse = solve_once(
        [&sub[0], &sub[1], &sub[2]],
        sub_scales
            .as_ref()
            .map(|s| [&s[0][..], &s[1][..], &s[2][..]]),
        start,
        setup,
    )?;
    let mut fine = solve_once(clouds, scales, &coarse.axes, setup)?;
    fine.evaluations += coarse.evaluations;
    Ok(fine)
}

fn solve_once(
    clouds: [&[V3]; 3],
    scales: Option<[&[f64]; 3]>,
    start: &Axes,
    setup: &FitSetup,
) -> Result<Solved, ReconstructError> {
    let total: usize = clouds.iter().map(|c| c.len()).sum();
    let param = Param::new(setup.method, start, setup.length);
    let n = param.len();
    let penalty = match setup.method {
        FitMethod::Paper => setup.constraint_weight * (total as f64).sqrt(),
        FitMethod::Chain => 0.0,
    };
    let lanes: [Lanes; 3] = match scales {
        None => clouds.map(Lanes::new),
        Some(s) => std::array::from_fn(|j| Lanes::weighted(clouds[j], s[j])),
    };
    let problem = Problem {
        clouds: [&lanes[0], &lanes[1], &lanes[2]],
        radius: setup.radius,
        length: setup.length,
        loss: setup.loss,
        param,
        penalty,
        mean_length: setup.length.iter().sum::<f64>() / 3.0,
    };
    let (x, report) = minimise(&problem, vec![0.0; n]);
    if !report.cost.is_finite() {
        return Err(ReconstructError::Solver(
            "the finger fit met non-finite residuals".into(),
        ));
    }
    let axes = problem.param.axes(&x);
    if !axes
        .hinge
        .iter()
        .chain(&axes.dir)
        .all(|v| v.iter().all(|c| c.is_finite()))
    {
        return Err(ReconstructError::Solver(
            "the finger fit ended on non-finite axes".into(),
        ));
    }
    Ok(Solved {
        axes,
        evaluations: report.evaluations,
        converged: report.converged,
        termination: report.termination.to_string(),
        condition_number: condition_number(&report.jtj),
    })
}

/// The Cramér–Rao bound of the constrained finger at `axes`: the information of points with
/// independent Gaussian noise off their tubes (`sigma_mm`, 1σ each) about the chain's eight
/// parameters (base hinge, plane normal, three in-plane angles: the constraints the fit
/// imposes, by construction), through each point's tube residual gradient (the fit's own
/// residual) at `axes`. Returns the variances (rad²) of the proximal axis's in-plane angle and
/// of the medial and distal joint angles (differences of the in-plane angles, exact in the
/// chain); None if the points leave a parameter undetermined.
pub(crate) fn chain_bound(
    points: [&[V3]; 3],
    sigma_mm: [&[f64]; 3],
    axes: &Axes,
    length: [f64; 3],
    radius: [f64; 3],
) -> Option<[f64; 3]> {
    let param = Param::new(FitMethod::Chain, axes, length);
    let n = param.len();
    let x = vec![0.0; n];
    let at = param.axes(&x);
    // ∂(hinge_j, dir_j)/∂x by central differences of the small axis map.
    let g = param.axis_derivatives(&x, |_, _, _| {});
    let mut fisher = DMatrix::zeros(n, n);
    for j in 0..3 {
        let mut m = nalgebra::Matrix6::<f64>::zeros();
        for (p, s) in points[j].iter().zip(sigma_mm[j]) {
            let (_, grad) = tube_point(
                p.x,
                p.y,
                p.z,
                &at.hinge[j],
                &at.dir[j],
                length[j],
                radius[j],
            );
            let v = nalgebra::Vector6::from_column_slice(&grad);
            m += v * v.transpose() / (s * s);
        }
        fisher += g[j].transpose() * m * &g[j];
    }
    let c = fisher.cholesky()?.inverse();
    let var = [
        c[(5, 5)],
        c[(5, 5)] + c[(6, 6)] - 2.0 * c[(5, 6)],
        c[(6, 6)] + c[(7, 7)] - 2.0 * c[(6, 7)],
    ];
    var.iter().all(|v| v.is_finite() && *v > 0.0).then_some(var)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::LossKind;

    /// Three axes of a roughly bent finger. Neither coplanar (the distal direction leaves z = 0)
    /// nor continuous (the medial axis misses the distal hinge by 2.5 mm): the tests that use
    /// it need neither, and the chain map must make both hold from such a start.
    fn bent_start() -> Axes {
        Axes {
            hinge: [
                V3::zeros(),
                V3::new(40.0, 0.0, 0.0),
                V3::new(60.0, 10.0, 0.0),
            ],
            dir: [
                V3::x(),
                V3::new(0.9, 0.44, 0.0).normalize(),
                V3::new(0.3, 0.95, 0.05).normalize(),
            ],
        }
    }

    #[test]
    fn the_cost_of_the_normal_equation_pass_is_the_cost() {
        // Points scattered about three tubes (some beyond the hinges, some far off): the cost
        // the assembly takes on the way must be `cost_at`'s, bit for bit, for both methods.
        let start = bent_start();
        let length = [40.0, 25.0, 20.0];
        let mut k = 0.123_f64;
        let mut next = || {
            k = (k * 7919.0 + 0.317).fract();
            k
        };
        let clouds: Vec<Vec<V3>> = (0..3)
            .map(|j| {
                let [e1, e2] = perpendiculars(start.dir[j]);
                (0..500)
                    .map(|_| {
                        let t = (next() * 1.2 - 0.1) * length[j];
                        let a = next() * std::f64::consts::TAU;
                        let r = 8.0 + (next() - 0.5) * if next() < 0.05 { 6.0 } else { 0.1 };
                        start.hinge[j] + start.dir[j] * t + (e1 * a.cos() + e2 * a.sin()) * r
                    })
                    .collect()
            })
            .collect();
        let lanes: Vec<Lanes> = clouds.iter().map(|c| Lanes::new(c)).collect();
        for method in [FitMethod::Paper, FitMethod::Chain] {
            for kind in [LossKind::Squared, LossKind::Cauchy] {
                let problem = Problem {
                    clouds: [&lanes[0], &lanes[1], &lanes[2]],
                    radius: [8.0; 3],
                    length,
                    loss: [RobustLoss { kind, scale: 0.1 }; 3],
                    param: Param::new(method, &start, length),
                    penalty: if method == FitMethod::Paper {
                        30.0
                    } else {
                        0.0
                    },
                    mean_length: 85.0 / 3.0,
                };
                let n = problem.param.len();
                for scale in [0.0, 1e-3, 0.05] {
                    let x: Vec<f64> = (0..n).map(|i| scale * (i as f64 - 3.0)).collect();
                    let mut jtj = DMatrix::zeros(n, n);
                    let mut jtr = DVector::zeros(n);
                    let with = problem.normal_equations_and_cost(&x, &mut jtj, &mut jtr);
                    assert_eq!(with, problem.cost(&x), "{method:?} {kind:?} at {scale}");
                }
            }
        }
    }

    #[test]
    fn a_fit_that_stops_on_its_geometric_tail_is_within_noise_of_the_optimum() {
        // White-light-like clouds: the half of each tube facing −z, Gaussian noise, 2 %
        // outliers, a Cauchy loss, a start a few standard errors off. Wherever the solver stops
        // (the geometric-tail test included), a second minimisation from there moves the
        // parameters by less than 0.15 standard errors (Mahalanobis length² ≤ 0.0225·σ̂²).
        use rand::Rng;
        use rand_distr::{Distribution, Normal};
        // A finger that the chain can hold: plane z = 0, hinges continuous.
        let length = [40.0, 25.0, 20.0];
        let dir =
            [0.0f64, 30.0, 70.0].map(|a| V3::new(a.to_radians().cos(), a.to_radians().sin(), 0.0));
        let mut hinge = [V3::zeros(); 3];
        for j in 1..3 {
            hinge[j] = hinge[j - 1] + dir[j - 1] * length[j - 1];
        }
        let truth = Axes { hinge, dir };
        let mut tails = 0;
        for seed in 0..6u64 {
            let mut r = crate::rng::stream(seed, "test/finger-tail", 0);
            let noise = Normal::new(0.0, 0.03).unwrap();
            let clouds: Vec<Vec<V3>> = (0..3)
                .map(|j| {
                    let [e1, e2] = perpendiculars(truth.dir[j]);
                    (0..1500)
                        .map(|_| {
                            let t = r.random_range(0.05..0.95) * length[j];
                            let a = r.random_range(0.0..std::f64::consts::TAU);
                            let radial = e1 * a.cos() + e2 * a.sin();
                            let radial = if radial.z > 0.0 { -radial } else { radial };
                            let e = if r.random_range(0.0..1.0) < 0.02 {
                                r.random_range(-3.0..3.0)
                            } else {
                                noise.sample(&mut r)
                            };
                            truth.hinge[j] + truth.dir[j] * t + radial * (8.0 + e)
                        })
                        .collect()
                })
                .collect();
            let mut start = truth;
            for j in 0..3 {
                start.hinge[j] += V3::new(0.5, -0.4, 0.3) * (j as f64 + 1.0);
                start.dir[j] = (start.dir[j] + V3::new(0.0, 0.02, -0.03)).normalize();
            }
            for method in [FitMethod::Paper, FitMethod::Chain] {
                let lanes: Vec<Lanes> = clouds.iter().map(|c| Lanes::new(c)).collect();
                let problem = Problem {
                    clouds: [&lanes[0], &lanes[1], &lanes[2]],
                    radius: [8.0; 3],
                    length,
                    loss: [RobustLoss {
                        kind: LossKind::Cauchy,
                        scale: 0.09,
                    }; 3],
                    param: Param::new(method, &start, length),
                    penalty: if method == FitMethod::Paper {
                        (4500.0f64).sqrt()
                    } else {
                        0.0
                    },
                    mean_length: 85.0 / 3.0,
                };
                let n = problem.param.len();
                let (x1, first) = minimise(&problem, vec![0.0; n]);
                assert!(first.converged, "{method:?} seed {seed}: {first:?}");
                tails += (first.termination == "geometric tail within 0.1 standard error") as usize;

                let (x2, second) = minimise(&problem, x1.clone());
                let mut jtj = DMatrix::zeros(n, n);
                let mut jtr = DVector::zeros(n);
                problem.normal_equations(&x2, &mut jtj, &mut jtr);
                let d = DVector::from_iterator(n, x1.iter().zip(&x2).map(|(a, b)| a - b));
                let length2 = d.dot(&(&jtj * &d));
                let sigma2 = second.cost / (problem.rows() - n) as f64;
                assert!(
                    length2 <= 0.0225 * sigma2,
                    "{method:?} seed {seed}: stopped {:.3} standard errors from the optimum ({})",
                    (length2 / sigma2).sqrt(),
                    first.termination
                );
            }
        }
        // The test must see the rule at work.
        assert!(tails > 0, "no fit stopped on its geometric tail");
    }

    #[test]
    fn the_chain_map_is_coplanar_and_continuous() {
        let start = bent_start();
        let p = Param::new(FitMethod::Chain, &start, [40.0, 25.0, 20.0]);
        let a = p.axes(&[0.1, -0.2, 0.3, 0.05, -0.02, 0.1, 0.2, -0.1]);
        let n = a.dir[0].cross(&a.dir[1]).normalize();
        assert!(a.dir[2].dot(&n).abs() < 1e-12);
        for j in 0..2 {
            assert!((a.hinge[j] + a.dir[j] * [40.0, 25.0][j] - a.hinge[j + 1]).norm() < 1e-12);
        }
    }
}
