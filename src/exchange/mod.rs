//! Every file format digitus reads or writes, once: serde types and their readers and writers.
//! The commands, the dataset writer and the external reconstructor all go through these; no
//! document is put together by hand anywhere else.
//!
//! | file | type |
//! | --- | --- |
//! | PLY clouds (`scan`, `dataset`, the reconstructor's `CLOUD.ply`, `reconstruct`'s input) | [`PlyCloud`] |
//! | `reconstruct --json`, and a reconstructor's output | [`ReconstructDocument`], [`parse_reconstructor_output`] |
//! | the reconstructor's `GEOMETRY.json` | [`Geometry`] |
//! | a dataset's `manifest.json` and `truth/truth.json` | [`Manifest`], [`DatasetTruth`] |
//! | an estimates file (`score --estimates`) | [`read_estimates`] |
//! | `inclinometer.csv` | [`write_inclinometer_csv`], [`read_inclinometer_csv`] |
//! | a link's mesh (`[phalanges.<name>] mesh`, `digitus mesh`): STL, OBJ, PLY with faces | [`TriangleMesh`], [`read_mesh`], [`write_stl`] |
//! | `truth --json`, the scan's `FILE.truth.json` | [`TruthDocument`], [`ScanTruth`] |
//!
//! The run's own outputs (`report.json`, `summary.json`, `trials.jsonl`, `study.json`) are the
//! serde types of the stages that make them (`score::RunReport`, `study::StudySummary`, …).
//! Units are in the key names: mm, degrees, newtons.

mod dataset;
mod error;
mod json;
mod mesh;
mod ply;
mod reconstruct;
mod truth;

pub use dataset::{
    DatasetTruth, ESTIMATES_HELP, Estimates, INCLINOMETER_COLUMNS, Manifest, ManifestFile,
    ManifestFinger, ManifestTable, Paints, read_estimates, read_inclinometer_csv,
    write_inclinometer_csv,
};
pub use error::ExchangeError;
pub use json::{to_sorted_json, to_sorted_json_pretty};
pub use mesh::{MeshFormat, TriangleMesh, check_mesh, read_mesh, write_stl};
pub use ply::{PlyCloud, PlyEncoding, read_ply, write_ply};
pub use reconstruct::{
    AxisDocument, Geometry, PoseDocument, ReconstructDocument, joint_deg_of,
    parse_reconstructor_output,
};
pub use truth::{ScanAxis, ScanTruth, TruthDocument, TruthPoseDocument};

/// How close a motor angle given in a file or on the command line must be to one of the
/// sweep's, degrees, to name that pose.
pub const MOTOR_DEG_TOLERANCE: f64 = 1e-6;

/// The first pose of the sweep (motor angles `motor`, degrees) at motor angle `m`.
pub fn pose_at(motor: &[f64], m: f64) -> Option<usize> {
    motor
        .iter()
        .position(|x| (x - m).abs() < MOTOR_DEG_TOLERANCE)
}
