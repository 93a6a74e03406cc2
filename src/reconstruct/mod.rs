//! The paper's reconstruction pipeline (§3.2–3.3): purge, split into phalanges (by label or
//! by colour, with a majority-vote clean-up), minimax line directions (eqs. 1–9), a start fit
//! per cylinder, the constrained three-cylinder fit (`paper` or `chain` formulation, robust
//! loss), and the joint angles.
//!
//! Input: clouds in the instrument's own frame (mm) and the finger's nominal radii and
//! lengths ([`NominalFinger`]); never truth. Output: fitted axes, diagnostics, angles.

mod angles;
mod cluster;
mod cylinder;
mod error;
mod estimate;
mod finger;
mod grid;
mod loss;
mod minimax;
mod nominal;
mod pipeline;
mod purge;
mod segment;
mod solver;
mod sweep;
mod tube;
mod vote;

pub use angles::{SweepAngles, sweep_angles, sweep_angles_of};
pub use cluster::main_clusters;
pub use cylinder::{CylinderFit, fit_cylinder, fit_phalanx, residuals};
pub use error::ReconstructError;
pub use estimate::{PoseEstimate, estimate_angles};
pub use minimax::{
    Eq9, minimax_direction_2d, minimax_direction_2d_brute_force, phalanx_direction, width_2d,
};
pub use nominal::NominalFinger;
pub use pipeline::{
    FingerFit, FitDiagnostics, FittedAxis, PhalanxClouds, View, fit_finger, split_by_colour,
    split_labelled,
};
pub use purge::radius_inliers;
pub use segment::nearest_colour;
pub use sweep::{Pipeline, PoseCloud, PoseReconstruction, SplitSummary, SweepReconstruction};
pub use vote::majority_vote;
