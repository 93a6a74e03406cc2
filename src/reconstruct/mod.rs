//! The paper's reconstruction pipeline (§3.2–3.3). This module holds its first step so far:
//! the minimax line directions of eqs. 1–9. The constrained cylinder fit and the joint angles
//! follow with the reconstruction issue.
//!
//! Input: a phalanx's points in the instrument frame (mm), nothing else.

mod cylinder;
mod error;
mod minimax;

pub use cylinder::{CylinderFit, fit_cylinder, fit_phalanx, residuals};
pub use error::ReconstructError;
pub use minimax::{
    Eq9, minimax_direction_2d, minimax_direction_2d_brute_force, phalanx_direction, width_2d,
};
