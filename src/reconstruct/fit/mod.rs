//! Three phalanx clouds into three fitted axes (paper §3.3): the minimax directions of eqs.
//! 1–9, a start fit per cylinder, the constrained three-cylinder fit and its diagnostics.
//!
//! `minimax` (eqs. 1–9), `cylinder` (one cylinder of known radius), `three_cylinders` (the
//! joint fit's parametrisations and least-squares problem), `tube` (the point-to-tube
//! residual and the loops over the points, in lanes), `loss` (the robust losses), `weights` (how the points are weighed),
//! `solver` (Levenberg–Marquardt on the normal equations), `finger` (one pose's fit from its
//! phalanx clouds).

mod cylinder;
mod finger;
mod loss;
mod minimax;
mod solver;
mod three_cylinders;
mod tube;
mod weights;

pub use cylinder::{CylinderFit, fit_cylinder, fit_phalanx, residuals};
pub use finger::{
    FingerFit, FitDiagnostics, FitSettings, FittedAxis, View, fit_finger, joint_angle_bound,
};
pub use minimax::{
    Eq9, minimax_direction_2d, minimax_direction_2d_brute_force, phalanx_direction, width_2d,
};
pub(crate) use three_cylinders::{V3, plane_normal};
pub use weights::{PointNoise, Weighting};
