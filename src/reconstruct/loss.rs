//! Robust losses on the point residuals, applied inside the least-squares solver by the
//! square-root transform: a residual r becomes sign(r)·√(2ρ(r)), whose square is the loss
//! ρ(r), with derivative ψ(r)/r̃ (ψ = ρ′). The solver then minimises Σρ(r) directly.

use crate::scenario::LossKind;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RobustLoss {
    pub kind: LossKind,
    /// mm; the residual at which the loss leaves the quadratic.
    pub scale: f64,
}

impl RobustLoss {
    /// The transformed residual and its derivative with respect to r.
    pub(crate) fn apply(&self, r: f64) -> (f64, f64) {
        let c = self.scale;
        match self.kind {
            LossKind::Squared => (r, 1.0),
            LossKind::Huber => {
                if r.abs() <= c {
                    (r, 1.0)
                } else {
                    let t = (2.0 * c * r.abs() - c * c).sqrt();
                    (t.copysign(r), c / t)
                }
            }
            LossKind::Cauchy => {
                let u = (r / c).powi(2);
                if u < 1e-12 {
                    return (r, 1.0);
                }
                let t = c * u.ln_1p().sqrt();
                (t.copysign(r), (r.abs() / (1.0 + u)) / t)
            }
        }
    }

    /// ρ(r): the loss a residual contributes (half its transformed square).
    #[cfg(test)]
    fn rho(&self, r: f64) -> f64 {
        0.5 * self.apply(r).0.powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transformed_squares_are_the_losses_and_derivatives_match() {
        for kind in [LossKind::Squared, LossKind::Huber, LossKind::Cauchy] {
            let loss = RobustLoss { kind, scale: 0.3 };
            for r in [-2.0, -0.31, -0.1, 1e-9, 0.05, 0.29, 0.7, 5.0] {
                let expect = match kind {
                    LossKind::Squared => 0.5 * r * r,
                    LossKind::Huber if f64::abs(r) <= 0.3 => 0.5 * r * r,
                    LossKind::Huber => 0.3 * f64::abs(r) - 0.045,
                    LossKind::Cauchy => 0.045 * (1.0 + (r / 0.3) * (r / 0.3)).ln(),
                };
                assert!((loss.rho(r) - expect).abs() < 1e-12, "{kind:?} ρ({r})");
                let h = 1e-7;
                let numeric = (loss.apply(r + h).0 - loss.apply(r - h).0) / (2.0 * h);
                assert!((loss.apply(r).1 - numeric).abs() < 1e-5, "{kind:?} at {r}");
            }
        }
    }
}
