//! Levenberg–Marquardt on the normal equations, for the point fits.
//!
//! Why not the `levenberg-marquardt` crate (which the calibration uses): it factors the full
//! m × n Jacobian by pivoted Householder QR every iteration, which dominates a 110 000-point
//! laser pose and leaves the fit far from the 5 M points a second per core the pipeline needs
//! (docs/performance.md). The point fits are tall (10⁴–10⁵ rows) and small (4–15 columns) with condition numbers below ~10³,
//! so accumulating JᵀJ and Jᵀr point by point (O(m·n²/2) flops, no m × n matrix in memory)
//! and solving the n × n damped system by Cholesky loses nothing that matters: squaring a
//! condition number of 10³ leaves f64 ten digits.
//!
//! The damping follows Nielsen's rule (λ scaled by the gain ratio); Marquardt's diagonal
//! scaling makes the step invariant to the parameters' units (mm and rad mix here).

use nalgebra::{DMatrix, DVector};

/// A least-squares problem that can form its own normal equations.
pub(crate) trait NormalProblem {
    /// Parameters.
    fn len(&self) -> usize;
    /// Residuals (points and penalties).
    fn rows(&self) -> usize;
    /// The cost at x: Σ r², or Σ 2ρ(r) under a robust loss.
    fn cost(&self, x: &[f64]) -> f64;
    /// Adds JᵀWJ and JᵀWr at x to `jtj` and `jtr` (both zeroed by the caller); W holds the
    /// loss weights (1 for plain least squares).
    fn normal_equations(&self, x: &[f64], jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>);
    /// [`normal_equations`](NormalProblem::normal_equations) and the cost at the same x. A
    /// problem that can take the cost in the same pass over its points overrides this; the
    /// cost must equal `cost(x)` bit for bit.
    fn normal_equations_and_cost(
        &self,
        x: &[f64],
        jtj: &mut DMatrix<f64>,
        jtr: &mut DVector<f64>,
    ) -> f64 {
        self.normal_equations(x, jtj, jtr);
        self.cost(x)
    }
}

/// How a minimisation ended.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Report {
    /// Normal-equation assemblies (iterations) plus trial cost evaluations.
    pub evaluations: usize,
    pub iterations: usize,
    pub converged: bool,
    pub termination: &'static str,
    /// JᵀJ at the last assembly, the solution or a converged step before it (for the
    /// conditioning figure).
    pub jtj: DMatrix<f64>,
    pub cost: f64,
}

pub(crate) const MAX_ITERATIONS: usize = 100;

/// Converged when an accepted step lowers the cost by less than this fraction. With m points
/// the cost is about m·σ², and a parameter k standard errors off its optimum adds about k²σ²:
/// at 1e-10 and m = 10⁴–10⁵ the parameters stand within 0.003 standard errors of the optimum.
/// A noiseless fit ends on the step test instead.
const FTOL: f64 = 1e-10;

/// Minimises Σ r² from `x`.
pub(crate) fn minimise(p: &impl NormalProblem, mut x: Vec<f64>) -> (Vec<f64>, Report) {
    let n = p.len();
    let mut jtj = DMatrix::zeros(n, n);
    let mut jtr = DVector::zeros(n);
    let mut lambda = -1.0;
    let mut nu = 2.0;
    let mut termination = "iteration limit";
    let mut converged = false;
    let mut cost = f64::NAN;
    let mut evaluations = 0;
    let mut iterations = 0;
    // The predicted reductions of the last two accepted steps and the gain ratio of the last
    // (for the geometric-tail test).
    let mut last_predicted = [f64::NAN; 2];
    let mut last_rho = f64::NAN;
    'outer: while iterations < MAX_ITERATIONS {
        iterations += 1;
        jtj.fill(0.0);
        jtr.fill(0.0);
        if iterations == 1 {
            // The start's cost with its normal equations (after that, each accepted step's
            // cost comes from its trial evaluation).
            cost = p.normal_equations_and_cost(&x, &mut jtj, &mut jtr);
        } else {
            p.normal_equations(&x, &mut jtj, &mut jtr);
        }
        evaluations += 1;
        if !cost.is_finite() {
            termination = "non-finite residuals";
            break;
        }
        let scale: Vec<f64> = (0..n).map(|k| jtj[(k, k)]).collect();
        let max_diag = scale.iter().copied().fold(0.0, f64::max);
        if max_diag == 0.0 || cost < 1e-28 {
            termination = "residuals zero";
            converged = true;
            break;
        }
        if lambda < 0.0 {
            lambda = 1e-3;
        }
        // Gradient test: every parameter's scaled gradient is negligible.
        let gmax = (0..n)
            .map(|k| jtr[k].abs() / (scale[k].max(1e-300) * cost).sqrt())
            .fold(0.0, f64::max);
        if gmax < 1e-12 {
            termination = "gradient";
            converged = true;
            break;
        }
        loop {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * scale[k].max(1e-12 * max_diag);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= nu;
                nu *= 2.0;
                if nu > 1e30 {
                    termination = "singular system";
                    break 'outer;
                }
                continue;
            };
            let step = chol.solve(&(-&jtr));
            let xn: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let new_cost = p.cost(&xn);
            evaluations += 1;
            // Predicted reduction of |r + Jδ|²: −2δ·Jᵀr − δᵀJᵀJδ.
            let predicted = -2.0 * step.dot(&jtr) - step.dot(&(&jtj * &step));
            let actual = cost - new_cost;
            let small_step = step
                .iter()
                .zip(&x)
                .all(|(d, xi)| d.abs() <= 1e-10 * (xi.abs() + 1e-3));
            if new_cost.is_finite() && actual > 0.0 && predicted > 0.0 {
                let rho = actual / predicted;
                lambda *= f64::max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0).powi(3));
                nu = 2.0;
                x = xn;
                // The step moved the parameters by less than a tenth of their standard errors
                // (its Mahalanobis length² δᵀJᵀJδ ≈ predicted, against σ̂² = cost/(m − n)):
                // further iterations cannot change the result at any precision the data hold.
                // (Only where the residuals outnumber the parameters enough to estimate σ̂.)
                let m = p.rows();
                let noise = 0.01 * cost / (m.saturating_sub(n)).max(1) as f64;
                let within_noise = m > 2 * n && predicted <= noise;
                // The same bound on the steps still to come: where the model predicts well
                // (gain ratio within 25 % of 1 on this step and the one before) and the
                // reductions shrink geometrically (each of the last two ratios q ≤ ½, the
                // larger taken as the rate: the first, big step of a fit says nothing about
                // the rate after it), what remains is about Σ predicted·qᵏ = predicted·q/(1 − q).
                // On paper.toml's white-light fits this ends the start fits and the finger fit
                // one iteration earlier; the laser's full-set finger fits, whose model
                // overshoots (gain 0.3–0.6), do not pass it, its start fits do.
                let ratios = [
                    predicted / last_predicted[1],
                    last_predicted[1] / last_predicted[0],
                ];
                // (NaN until three steps were accepted: no test before.)
                let q = if ratios.iter().all(|r| r.is_finite()) {
                    ratios[0].max(ratios[1])
                } else {
                    f64::INFINITY
                };
                let reliable = |g: f64| (0.75..=1.25).contains(&g);
                let tail_within_noise = m > 2 * n
                    && reliable(rho)
                    && reliable(last_rho)
                    && q <= 0.5
                    && predicted * q / (1.0 - q) <= noise;
                last_predicted = [last_predicted[1], predicted];
                last_rho = rho;
                if actual <= FTOL * cost || small_step || within_noise || tail_within_noise {
                    cost = new_cost;
                    termination = if small_step {
                        "step"
                    } else if within_noise {
                        "step within 0.1 standard error"
                    } else if tail_within_noise {
                        "geometric tail within 0.1 standard error"
                    } else {
                        "cost"
                    };
                    converged = true;
                    // JᵀJ stays the one assembled a (negligible) step before: good enough for
                    // the conditioning figure, and one pass over the points cheaper.
                    break 'outer;
                }
                cost = new_cost;
                break;
            }
            if small_step {
                termination = "step";
                converged = true;
                break 'outer;
            }
            lambda *= nu;
            nu *= 2.0;
            if nu > 1e30 {
                termination = "no further improvement";
                converged = true;
                break 'outer;
            }
        }
    }
    (
        x,
        Report {
            evaluations,
            iterations,
            converged,
            termination,
            jtj,
            cost,
        },
    )
}

/// √(λmax/λmin) of JᵀJ after scaling to unit diagonal: how well the data pin the parameters
/// down (1 is ideal; above ~1e8 some combination is unobserved). Capped at 1e16.
pub(crate) fn condition_number(jtj: &DMatrix<f64>) -> f64 {
    let n = jtj.nrows();
    let scale: Vec<f64> = (0..n)
        .map(|k| 1.0 / jtj[(k, k)].sqrt().max(1e-300))
        .collect();
    let scaled = DMatrix::from_fn(n, n, |r, c| jtj[(r, c)] * scale[r] * scale[c]);
    let eig = nalgebra::SymmetricEigen::new(scaled).eigenvalues;
    let (lo, hi) = (eig.min(), eig.max());
    if lo <= 0.0 || !lo.is_finite() {
        1e16
    } else {
        (hi / lo).sqrt().min(1e16)
    }
}

/// Adds w·(row ⊗ row) over `cols` to JᵀJ (upper triangle and mirror at the end) and w·row·r
/// to Jᵀr. `row` holds the Jacobian entries of `cols`, in that order.
#[inline]
pub(crate) fn accumulate(
    jtj: &mut DMatrix<f64>,
    jtr: &mut DVector<f64>,
    cols: &[usize],
    row: &[f64],
    r: f64,
) {
    for (a, &ka) in cols.iter().enumerate() {
        jtr[ka] += row[a] * r;
        for (b, &kb) in cols.iter().enumerate().skip(a) {
            jtj[(ka, kb)] += row[a] * row[b];
        }
    }
}

/// Copies the upper triangle of JᵀJ to the lower (after [`accumulate`]).
pub(crate) fn symmetrise(jtj: &mut DMatrix<f64>) {
    let n = jtj.nrows();
    for r in 0..n {
        for c in 0..r {
            jtj[(r, c)] = jtj[(c, r)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10(y − x²), 1 − x).
    struct Rosenbrock;
    impl NormalProblem for Rosenbrock {
        fn len(&self) -> usize {
            2
        }
        fn cost(&self, x: &[f64]) -> f64 {
            (10.0 * (x[1] - x[0] * x[0])).powi(2) + (1.0 - x[0]).powi(2)
        }
        fn rows(&self) -> usize {
            2
        }
        fn normal_equations(&self, x: &[f64], jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>) {
            let r = [10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]];
            let rows = [[-20.0 * x[0], 10.0], [-1.0, 0.0]];
            for (row, ri) in rows.iter().zip(r) {
                accumulate(jtj, jtr, &[0, 1], row, ri);
            }
            symmetrise(jtj);
        }
    }

    #[test]
    fn finds_the_rosenbrock_minimum() {
        let (x, report) = minimise(&Rosenbrock, vec![-1.2, 1.0]);
        assert!(report.converged, "{report:?}");
        assert!(
            (x[0] - 1.0).abs() < 1e-8 && (x[1] - 1.0).abs() < 1e-8,
            "{x:?}"
        );
    }

    #[test]
    fn a_rank_deficient_problem_still_terminates() {
        struct Flat;
        impl NormalProblem for Flat {
            fn len(&self) -> usize {
                2
            }
            fn cost(&self, x: &[f64]) -> f64 {
                (x[0] + x[1] - 1.0).powi(2)
            }
            fn rows(&self) -> usize {
                1
            }
            fn normal_equations(&self, x: &[f64], jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>) {
                let r = x[0] + x[1] - 1.0;
                accumulate(jtj, jtr, &[0, 1], &[1.0, 1.0], r);
                symmetrise(jtj);
            }
        }
        let (x, report) = minimise(&Flat, vec![0.0, 0.0]);
        assert!((x[0] + x[1] - 1.0).abs() < 1e-9, "{x:?} {report:?}");
        assert!(condition_number(&report.jtj) >= 1e8);
    }
}
