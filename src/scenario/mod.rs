//! Scenario files: the TOML description of one experiment (finger, tendons, sweep, run-to-run
//! variation), parsed with serde and validated with the file, line and column of every fault.
//!
//! Units are in the key names (`length_mm`, `mass_g`, `*_deg`, `*_n_per_mm`): files speak mm, g,
//! N and degrees. Conversion to SI happens in [`crate::physics`], never here.

mod error;
mod exact;
mod load;
mod model;
mod rewrite;
mod study;
mod systematics;

pub use error::ScenarioError;
pub(crate) use load::validate;
pub use load::{
    MAX_LASER_RAYS, MAX_MESH_TRIANGLES, MAX_POSES, MAX_STEPS_PER_POSE, MAX_TRIALS,
    MAX_WHITE_LIGHT_PIXELS, load_file, load_str, with_overrides,
};
pub use model::{
    Actuator, Antagonist, AsBuilt, Base, FitMethod, Flat, Inclinometer, Instruments, Joint, Joints,
    LaserArm, LinkAxis, LinkMesh, LossKind, Phalanges, PhalanxGeometry, PhysicsSettings, PinFit,
    PointWeights, Reconstruction, Scenario, Sweep, Table, Variation, WhiteLight,
};
pub use rewrite::rewrite;
pub use study::{
    BudgetGates, Gates, MonteCarlo, MonteCarloGates, ParameterSweep, PhalanxBounds, SourceBounds,
    TermBounds, TermSourceBounds,
};
pub use systematics::{
    Accelerometer, InclinometerAcceptance, LaserSystematics, ScannerAcceptance, SensingAxes,
    WhiteLightSystematics,
};
