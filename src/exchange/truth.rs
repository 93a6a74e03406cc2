//! The truth as digitus prints it: `digitus truth --json` (a sweep's true joint angles and
//! inclinations) and the sidecar `FILE.truth.json` that `digitus scan` writes beside a cloud.

use serde::Serialize;

use crate::PerPhalanx;

/// `digitus truth --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruthDocument {
    pub scenario: String,
    pub seed: u64,
    pub poses: Vec<TruthPoseDocument>,
}

/// One pose of a [`TruthDocument`]: degrees, newtons.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruthPoseDocument {
    pub motor_deg: f64,
    pub motor_actual_deg: f64,
    pub joint_deg: PerPhalanx<f64>,
    /// Each phalanx's inclination above the horizontal; None where gravity has no component
    /// in the flexion plane.
    pub inclination_deg: Option<PerPhalanx<f64>>,
    pub tension_n: f64,
    pub antagonist_tension_n: f64,
    pub settled: bool,
}

/// `FILE.truth.json` beside a scanned cloud: the true pose in the instrument's frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanTruth {
    pub scenario: String,
    pub seed: u64,
    pub instrument: &'static str,
    pub motor_deg: f64,
    pub motor_actual_deg: f64,
    pub joint_deg: PerPhalanx<f64>,
    /// Each phalanx's pin line (the cylinder's axis), mm, instrument frame.
    pub phalanges: PerPhalanx<ScanAxis>,
    pub points: usize,
}

/// A phalanx's true axis in a [`ScanTruth`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanAxis {
    pub axis_start_mm: [f64; 3],
    pub axis_end_mm: [f64; 3],
    pub radius_mm: f64,
}
