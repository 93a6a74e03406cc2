//! A sweep's clouds through the pipeline: every pose on its own (in parallel; nothing random,
//! so the result does not depend on the thread count), a failing pose recorded with its
//! error, then the joint angles of the poses that reconstructed.

use rayon::prelude::*;

use super::angles::{SweepAngles, sweep_angles};
use super::error::ReconstructError;
use super::fit::{FingerFit, View, fit_finger};
use super::nominal::NominalFinger;
use super::pose_cloud::PoseCloud;
use super::settings::ReconstructSettings;
use super::split::{PhalanxClouds, split_by_colour, split_labelled};

/// What the pipeline needs besides the clouds.
#[derive(Clone, Debug)]
pub struct Pipeline<'a> {
    pub finger: NominalFinger,
    pub settings: ReconstructSettings,
    pub view: View,
    /// Paints of the colour classes: proximal, medial, distal, then any others (base, table).
    pub paints: &'a [[u8; 3]],
}

/// One pose's outcome: the split clouds' bookkeeping and the fit, or the error.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseReconstruction {
    pub split: Option<SplitSummary>,
    pub fit: Result<FingerFit, ReconstructError>,
}

/// What the purge and the split did to a pose's cloud.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SplitSummary {
    pub points: [usize; 3],
    pub purged: usize,
    pub detached: usize,
    pub relabelled: usize,
    pub other: usize,
}

/// A sweep's reconstruction.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepReconstruction {
    pub poses: Vec<PoseReconstruction>,
    /// None if no pose reconstructed.
    pub angles: Option<SweepAngles>,
}

impl Pipeline<'_> {
    /// Purge and split one pose's cloud.
    pub fn split(&self, cloud: &PoseCloud) -> Result<PhalanxClouds, ReconstructError> {
        match cloud {
            PoseCloud::Labelled(c) => split_labelled(c, &self.settings.split),
            PoseCloud::Coloured { points, colours } => {
                split_by_colour(points, colours, self.paints, &self.settings.split)
            }
        }
    }

    /// One pose through the whole pipeline.
    pub fn pose(&self, cloud: &PoseCloud) -> PoseReconstruction {
        match self.split(cloud) {
            Err(e) => PoseReconstruction {
                split: None,
                fit: Err(e),
            },
            Ok(split) => PoseReconstruction {
                split: Some(SplitSummary {
                    points: split.clouds.each_ref().map(Vec::len),
                    purged: split.purged,
                    detached: split.detached,
                    relabelled: split.relabelled,
                    other: split.other,
                }),
                fit: fit_finger(&split, &self.finger, &self.settings.fit, self.view),
            },
        }
    }

    /// Every pose of a sweep, in sweep order (the first that reconstructs is the proximal
    /// reference).
    pub fn sweep(&self, clouds: &[PoseCloud]) -> SweepReconstruction {
        let poses: Vec<PoseReconstruction> = clouds.par_iter().map(|c| self.pose(c)).collect();
        let fits: Vec<Option<&FingerFit>> = poses.iter().map(|p| p.fit.as_ref().ok()).collect();
        let angles = sweep_angles(&fits);
        SweepReconstruction { poses, angles }
    }
}
