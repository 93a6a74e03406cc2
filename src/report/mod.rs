//! Reports: the figures of a run as SVG (the paper's Figs. 10–15 and 17, with the truth the
//! paper did not have) and its rerun recording. JSON and CSV are serialisations of
//! `score::RunReport`, written by the CLI.
//!
//! Input: a scored run (and what it saw, [`RunScene`], for the recording); output: SVG text,
//! log calls on a recording stream the caller set up. Never opens files or viewers, never prints.

mod error;
mod plots;
mod recording;
pub mod rr;
mod rrd_writer;
mod scene;

pub use error::ReportError;
pub use plots::{Figure, budget_figures, figures, sensitivity};
pub use recording::{
    APPLICATION_ID, budget_blueprint, motor_time, record_budget, record_run, record_study_summary,
    record_trial, run_blueprint, run_summary_markdown, study_blueprint,
};
pub use rrd_writer::{RrdWriter, RrdWriterHandle, rrd_writer};
pub use scene::{RunScene, ScannerScene};
