//! Scoring: errors against truth and the paper's statistics — the sample standard deviation
//! across sources (Fig. 11), error statistics, the logistic fit of eq. 10 (Table 1), the
//! motion ranges (Fig. 15) and the fingertip (eqs. 11–12).
//!
//! Input: angles in degrees (measured and true) against motor rotation; never clouds.

mod error;
mod fingertip;
mod logistic;
mod per_phalanx;
mod ranges;
mod reproduction;
mod run;
mod scene;
mod stats;

pub use error::ScoreError;
pub use fingertip::{fingertip_at, fingertip_mm};
pub use logistic::{LogisticFit, fit_logistic};
pub use per_phalanx::PerPhalanx;
pub use ranges::{MotionRange, motion_ranges};
pub use reproduction::{
    MIN_R_SQUARED, PEAK_TOLERANCE_DEG, Reproduction, ReproductionCheck, reproduction,
};
pub use run::{
    FingertipPose, Laws, LogisticReport, NominalTruth, PoseReport, RANGE_THRESHOLD, RangesReport,
    RunReport, SOURCES, SourcePose, SourceSweep, Sources, Summary, external_angles, geometry_json,
    inclinometer_sweep, nominal_truth, report_from, score_run, score_run_scene, score_run_using,
    score_run_with, truth_deg,
};
pub use scene::{RunScene, ScannerScene};
pub use stats::{ErrorStats, sample_std_dev};
