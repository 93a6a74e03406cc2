//! Synthetic instruments: a laser arm, a white-light stereo scanner and an inclinometer that
//! see the finger as the paper's instruments did (§3.1–3.2, §5), defects included.
//!
//! Units here are mm (clouds are delivered in mm, in each instrument's own frame). Rays are
//! cast against the posed finger: the phalanx and base cylinders placed where the physics stage
//! left each body, plus the table as a half-space.

mod acceptance;
mod acquire;
mod error;
mod frame;
mod inclinometer;
mod laser;
mod link;
mod noise;
mod scene;
mod section;
mod systematics;
mod white_light;

pub use acceptance::{
    AcceptanceFigures, AcceptanceReport, AcceptanceSetup, Artefact, ArtefactCloud, ArtefactSizes,
    DISCARDED_SHARE, LASER_VOLUME_MM, PlacementFigures, PlacementScan, Test, acceptance,
    inclinometer_acceptance, laser_acceptance, laser_acceptance_scans, scanner_figures,
    white_light_acceptance, white_light_acceptance_scans,
};
pub use acquire::{
    ColouredCloud, LabelledClouds, LaserRun, LaserSigmas, WhiteLightRun, WhiteLightSigmas,
    acquire_laser, acquire_laser_sigmas, acquire_white_light, acquire_white_light_sigmas,
    laser_errors, laser_frame, scan_laser_sweep, scan_white_light_sweep, scanner_conditions,
    white_light_errors, white_light_rig,
};
pub use error::InstrumentError;
pub use frame::InstrumentFrame;
pub use inclinometer::{
    InclinometerRun, InclinometerSensor, MountingSweeps, inclinometer_run, mounting_sweeps,
    read_inclinometer, read_mounting,
};
pub use laser::{
    LaserScan, LaserSetup, PointTruth, check_laser, laser_point_sigmas, scan_laser,
    scan_laser_points, scan_laser_points_each, scan_laser_with,
};
pub use link::{LinkBody, LinkFrame, LinkTemplates, Links, as_built_mesh};
pub use scene::{Body, Hit, LineCast, PhalanxAxis, Scene};
pub use systematics::{CameraDistortion, LaserErrors, Rigid, SmoothField3, WhiteLightErrors};
pub use white_light::{
    ColourScan, WhiteLightRig, WhiteLightSetup, scan_white_light, scan_white_light_points,
    scan_white_light_points_each, scan_white_light_with, white_light_point_sigmas,
};
