//! Robust losses on the point residuals. The solver minimises Σ 2ρ(r) by iteratively
//! reweighted least squares inside Levenberg–Marquardt: each point enters the normal equations
//! with the weight w(r) = ρ′(r)/r, which makes the gradient exact (Σ ψ(r)·∇r) and, for Huber
//! and Cauchy, the model a majoriser of the loss, with no logarithm or root per point per
//! assembly (as transforming each residual to sign(r)·√(2ρ(r)) would need).
//!
//! The loops over the points evaluate the loss four lanes at a time (`tube.rs`); the point-
//! by-point forms here (`cost`, `weight`, `CostSum`) are the definitions those are tested
//! against.

use crate::scenario::LossKind;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RobustLoss {
    pub kind: LossKind,
    /// mm; the residual at which the loss leaves the quadratic.
    pub scale: f64,
}

impl RobustLoss {
    /// 2ρ(r): a point's contribution to the cost (r² for squared loss).
    #[cfg(test)]
    pub(crate) fn cost(&self, r: f64) -> f64 {
        let c = self.scale;
        match self.kind {
            LossKind::Squared => r * r,
            LossKind::Huber if r.abs() <= c => r * r,
            LossKind::Huber => 2.0 * c * r.abs() - c * c,
            LossKind::Cauchy => c * c * (r / c).powi(2).ln_1p(),
        }
    }

    /// ρ′(r)/r: the point's weight in the normal equations.
    #[cfg(test)]
    pub(crate) fn weight(&self, r: f64) -> f64 {
        let c = self.scale;
        match self.kind {
            LossKind::Squared => 1.0,
            LossKind::Huber if r.abs() <= c => 1.0,
            LossKind::Huber => c / r.abs(),
            LossKind::Cauchy => 1.0 / (1.0 + (r / c).powi(2)),
        }
    }
}

/// Σ 2ρ(r) over many residuals. For the Cauchy loss, Σ c²·ln(1 + uᵢ) is taken as
/// c²·ln Π(1 + uᵢ), the product folded into the sum before it can overflow: one logarithm per
/// thousands of points instead of one per point (`ln_1p` per point is a large share of a laser
/// pose's reconstruction). The product's rounding is a relative 1e-16 a factor, far inside the
/// solver's 1e-10 cost tolerance.
#[cfg(test)]
pub(crate) struct CostSum {
    loss: RobustLoss,
    sum: f64,
    product: f64,
}

#[cfg(test)]
impl CostSum {
    pub(crate) fn new(loss: RobustLoss) -> CostSum {
        CostSum {
            loss,
            sum: 0.0,
            product: 1.0,
        }
    }

    #[inline]
    pub(crate) fn add(&mut self, r: f64) {
        if self.loss.kind != LossKind::Cauchy {
            self.sum += self.loss.cost(r);
            return;
        }
        let u = (r / self.loss.scale).powi(2);
        if !(u < 1e100) {
            self.sum += u.ln_1p(); // a far outlier (or NaN): on its own
            return;
        }
        self.product *= 1.0 + u;
        if self.product > 1e150 {
            self.sum += self.product.ln();
            self.product = 1.0;
        }
    }

    pub(crate) fn total(&self) -> f64 {
        match self.loss.kind {
            LossKind::Cauchy => self.loss.scale.powi(2) * (self.sum + self.product.ln()),
            _ => self.sum,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cost_sum_equals_the_sum_of_costs() {
        for kind in [LossKind::Squared, LossKind::Huber, LossKind::Cauchy] {
            let loss = RobustLoss { kind, scale: 0.03 };
            let residuals: Vec<f64> = (0..200_000)
                .map(|i| {
                    let x = (i as f64 * 0.618_033_988_75).fract() - 0.5;
                    if i % 997 == 0 { 3.0 * x } else { 0.02 * x }
                })
                .chain([1e60, -1e60])
                .collect();
            let mut s = CostSum::new(loss);
            let mut plain = 0.0;
            for &r in &residuals {
                s.add(r);
                plain += loss.cost(r);
            }
            assert!(
                ((s.total() - plain) / plain).abs() < 1e-12,
                "{kind:?}: {} vs {plain}",
                s.total()
            );
        }
    }

    #[test]
    fn costs_are_the_losses_and_weights_their_slopes() {
        for kind in [LossKind::Squared, LossKind::Huber, LossKind::Cauchy] {
            let loss = RobustLoss { kind, scale: 0.3 };
            for r in [-2.0, -0.31, -0.1, 1e-3, 0.05, 0.29, 0.7, 5.0] {
                let rho = match kind {
                    LossKind::Squared => 0.5 * r * r,
                    LossKind::Huber if f64::abs(r) <= 0.3 => 0.5 * r * r,
                    LossKind::Huber => 0.3 * f64::abs(r) - 0.045,
                    LossKind::Cauchy => 0.045 * (1.0 + (r / 0.3) * (r / 0.3)).ln(),
                };
                assert!((loss.cost(r) - 2.0 * rho).abs() < 1e-12, "{kind:?} ρ({r})");
                // w = ρ′/r, with ρ′ = d(cost/2)/dr numerically.
                let h = 1e-7;
                let slope = (loss.cost(r + h) - loss.cost(r - h)) / (4.0 * h);
                assert!((loss.weight(r) * r - slope).abs() < 1e-6, "{kind:?} at {r}");
            }
        }
    }
}
