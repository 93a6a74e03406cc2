//! Scoring: a run's sources against truth and beside the paper — the sample standard deviation
//! across sources (Fig. 11), error statistics, the logistic fit of eq. 10 (Table 1), the motion
//! ranges (Fig. 15), the fingertip (eqs. 11–12) and the reproduction checks.
//!
//! Input: angles in degrees (measured and true) against motor rotation; never clouds, files or
//! processes. The run layer ([`crate::run`]) runs the stages and hands their angles here.

mod error;
mod fingertip;
mod hysteresis;
mod logistic;
mod ranges;
mod report;
mod reproduction;
mod stats;

pub use error::ScoreError;
pub use fingertip::{fingertip_at, fingertip_mm};
pub use hysteresis::{Hysteresis, JointLoop, hysteresis, loop_pairs};
pub use logistic::{LogisticFit, fit_logistic};
pub use ranges::{MotionRange, motion_ranges};
pub use report::{
    FingertipPose, Laws, LogisticReport, PoseReport, RANGE_THRESHOLD, RangesReport, RunReport,
    SourcePose, SourceSweep, Summary, inclinometer_sweep, report_from,
};
pub use reproduction::{
    MIN_R_SQUARED, PEAK_TOLERANCE_DEG, Reproduction, ReproductionCheck, reproduction,
};
pub use stats::{ErrorStats, sample_std_dev};
