//! What a run saw, kept beside its report for the recording: where each scanner stood, the
//! true finger of each source's run, the clouds as delivered and the fitted cylinders.
//!
//! Scoring itself never reads this: it is the evidence behind the numbers, for a person to
//! look at (`record_run`). Monte-Carlo trials do not keep it.

use crate::PerPhalanx;
use crate::instrument::InstrumentFrame;
use crate::physics::TruthSweep;
use crate::reconstruct::{FittedAxis, NominalFinger, PoseCloud};

/// One scanner's run.
#[derive(Clone, Debug)]
pub struct ScannerScene {
    /// Instrument frame → finger base frame (mm), fixed for the sweep.
    pub frame: InstrumentFrame,
    /// The physical sweep the scanner acquired (truth).
    pub truth: TruthSweep,
    /// Per pose, the cloud as the instrument delivered it (mm, instrument frame).
    pub clouds: Vec<PoseCloud>,
    /// Per pose, the fitted cylinders (mm, instrument frame); None where the pose failed or an
    /// external program reconstructed it without axes.
    pub fits: Vec<Option<[FittedAxis; 3]>>,
}

/// Everything a run saw.
#[derive(Clone, Debug)]
pub struct RunScene {
    pub laser: ScannerScene,
    pub white_light: ScannerScene,
    /// The inclinometer's three runs: the sweep with the sensor on the proximal, medial and
    /// distal phalanx.
    pub inclinometer: PerPhalanx<TruthSweep>,
    /// The nominal radii and lengths (what the reconstruction was given).
    pub finger: NominalFinger,
    /// The white-light paints: proximal, medial, distal, then the others (base, table).
    pub paints: Vec<[u8; 3]>,
    /// Each link as the scanners saw it, for display: its mesh in the link frame (mm), as
    /// built or the nominal cylinder, tessellated no finer than 1 mm (the user's mesh as is).
    pub links: PerPhalanx<crate::exchange::TriangleMesh>,
}
