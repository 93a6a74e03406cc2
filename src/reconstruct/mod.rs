//! The paper's reconstruction pipeline (§3.2–3.3): purge, split into phalanges (by label or
//! by colour, with a majority-vote clean-up), minimax line directions (eqs. 1–9), a start fit
//! per cylinder, the constrained three-cylinder fit (`paper` or `chain` formulation, robust
//! loss), and the joint angles.
//!
//! Input: clouds in the instrument's own frame (mm) and the finger's nominal radii and
//! lengths ([`NominalFinger`]); never truth. Output: fitted axes, diagnostics, angles.

mod angles;
mod error;
mod estimate;
mod fit;
mod nominal;
mod pipeline;
mod pose_cloud;
mod settings;
mod split;

pub use angles::{SweepAngles, sweep_angles, sweep_angles_of};
pub use error::ReconstructError;
pub use estimate::{PoseEstimate, estimate_angles};
pub use fit::{
    CylinderFit, Eq9, FingerFit, FitDiagnostics, FitSettings, FittedAxis, PointNoise, View,
    Weighting, fit_cylinder, fit_finger, fit_phalanx, joint_angle_bound, minimax_direction_2d,
    minimax_direction_2d_brute_force, phalanx_direction, residuals, width_2d,
};
pub use nominal::NominalFinger;
pub use pipeline::{Pipeline, PoseReconstruction, SplitSummary, SweepReconstruction};
pub use pose_cloud::PoseCloud;
pub use settings::ReconstructSettings;
pub use split::{
    PhalanxClouds, SplitSettings, main_clusters, majority_vote, nearest_colour, radius_inliers,
    split_by_colour, split_labelled,
};
