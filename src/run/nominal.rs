//! The nominal finger's sweep, and true joint angles in the units scoring speaks.

use super::error::RunError;
use crate::physics::{RunConditions, TruthSweep, simulate_sweep};
use crate::scenario::Scenario;

/// The nominal finger's sweep (no run-to-run variation): the "truth" of the laws and the
/// fingertip. It depends on the scenario alone, so a study computes it once for all trials.
#[derive(Clone, Debug)]
pub struct NominalTruth(TruthSweep);

impl NominalTruth {
    pub fn sweep(&self) -> &TruthSweep {
        &self.0
    }

    /// Its joint angles per pose, degrees, proximal relative to the first pose.
    pub fn joint_deg(&self) -> Vec<[f64; 3]> {
        let p0 = self.0.poses.first().map_or(0.0, |p| p.joints[0]);
        self.0
            .poses
            .iter()
            .map(|p| [p.joints[0] - p0, p.joints[1], p.joints[2]].map(f64::to_degrees))
            .collect()
    }
}

/// Simulates the nominal finger's sweep.
pub fn nominal_truth(s: &Scenario) -> Result<NominalTruth, RunError> {
    let motor = s.sweep.motor_angles_deg();
    Ok(NominalTruth(simulate_sweep(
        s,
        &RunConditions::nominal(motor.len()),
    )?))
}

/// A run's true joint angles per pose, degrees (the proximal one absolute).
pub fn truth_deg(t: &TruthSweep) -> Vec<[f64; 3]> {
    t.poses
        .iter()
        .map(|p| p.joints.map(f64::to_degrees))
        .collect()
}
