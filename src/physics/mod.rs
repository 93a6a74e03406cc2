//! Ground truth: a rapier3d-f64 model of the tendon-driven finger, swept quasi-statically over
//! the motor angles, and an independent quasi-static oracle that solves the same statics
//! without rapier.
//!
//! Everything here is SI (m, kg, s, rad, N). Scenario values (mm, g, degrees) are converted
//! once, in [`Mechanism::from_scenario`].

mod calibrate;
mod error;
mod mechanism;
mod oracle;
mod run;
mod sweep;
mod tendon;
mod truth;
mod world;

pub use calibrate::{CalibrationReport, TargetCurves, calibrate, compare_to_target};
pub use error::PhysicsError;
pub use mechanism::{FrictionModel, JointModel, Mechanism};
pub use oracle::{closing_sweep, dead_band_excess, equilibrium, oracle_sweep, softest_stiffness};
pub use run::RunConditions;
pub use sweep::simulate_sweep;
pub use tendon::{Tendon, Tendons};
pub use truth::{LinkPose, TruthPose, TruthSweep};
pub use world::FingerWorld;
