//! Scoring: errors against truth and the paper's statistics. So far: the logistic fit of eq. 10
//! (Section 6, Table 1).
//!
//! Input: angles in degrees (measured and true) against motor rotation; never clouds.

mod error;
mod logistic;

pub use error::ScoreError;
pub use logistic::{LogisticFit, fit_logistic};
