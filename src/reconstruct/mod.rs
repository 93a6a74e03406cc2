//! The paper's reconstruction pipeline (§3.2–3.3). So far: purge (radius outliers), colour
//! segmentation, the minimax line directions of eqs. 1–9, and the per-phalanx cylinder fit.
//! The three-cylinder constrained fit and the joint angles follow with the reconstruction issue.
//!
//! Input: a phalanx's points in the instrument frame (mm), nothing else.

mod cylinder;
mod error;
mod minimax;
mod purge;
mod segment;

pub use cylinder::{CylinderFit, fit_cylinder, fit_phalanx, residuals};
pub use error::ReconstructError;
pub use minimax::{
    Eq9, minimax_direction_2d, minimax_direction_2d_brute_force, phalanx_direction, width_2d,
};
pub use purge::radius_inliers;
pub use segment::nearest_colour;
