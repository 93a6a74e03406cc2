//! A sweep's clouds through the pipeline: every pose on its own (in parallel; nothing random,
//! so the result does not depend on the thread count), a failing pose recorded with its
//! error, then the joint angles of the poses that reconstructed.

use rayon::prelude::*;

use super::angles::{SweepAngles, sweep_angles};
use super::error::ReconstructError;
use super::fit::{FingerFit, PointNoise, View, Weighting, fit_finger};
use super::nominal::NominalFinger;
use super::pose_cloud::PoseCloud;
use super::settings::ReconstructSettings;
use super::split::{PhalanxClouds, split_by_colour, split_labelled};
use crate::Scanner;
use crate::scenario::{PointWeights, Scenario};

/// What the pipeline needs besides the clouds.
#[derive(Clone, Debug)]
pub struct Pipeline<'a> {
    pub finger: NominalFinger,
    pub settings: ReconstructSettings,
    pub view: View,
    /// Paints of the colour classes: proximal, medial, distal, then any others (base, table).
    pub paints: &'a [[u8; 3]],
    pub weighting: Weighting,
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

impl<'a> Pipeline<'a> {
    /// The pipeline a scenario sets up for one scanner's clouds: its nominal finger and
    /// `[reconstruct]` settings, the scanner's view (all round, or one side), the white
    /// light's paints, and with `point_weights = "noise_model"` the scanner's declared noise
    /// (the white light's: its first camera is the rays' origin; the laser arm's passes each
    /// have their own, so its points stay equal).
    pub fn for_scanner(s: &'a Scenario, scanner: Scanner) -> Pipeline<'a> {
        let wl = &s.instruments.white_light;
        let weighting = match (s.reconstruct.point_weights, scanner) {
            (PointWeights::NoiseModel, Scanner::WhiteLight) => Weighting::Noise(PointNoise {
                // The rig's frame has its origin midway between the cameras, x along the
                // baseline (`instrument::WhiteLightRig`); camera 1 casts the rays.
                viewpoint_mm: [-0.5 * wl.baseline_mm, 0.0, 0.0],
                range_noise_mm: wl.range_noise_mm,
                incidence_gain: wl.incidence_noise_gain,
                reference_depth_mm: wl.working_distance_mm,
                resolution_mm: wl.resolution_mm,
            }),
            _ => Weighting::Equal,
        };
        Pipeline {
            finger: NominalFinger::from_scenario(s),
            settings: (&s.reconstruct).into(),
            view: match scanner {
                Scanner::Laser => View::Complete,
                Scanner::WhiteLight => View::Partial,
            },
            paints: &wl.colours,
            weighting,
        }
    }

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
                fit: fit_finger(
                    &split,
                    &self.finger,
                    &self.settings.fit,
                    self.view,
                    &self.weighting,
                ),
            },
        }
    }

    /// Every pose of a sweep, in sweep order (the first that reconstructs is the proximal
    /// reference).
    pub fn sweep(&self, clouds: &[PoseCloud]) -> SweepReconstruction {
        // One task a pose, so that no thread is left with a run of them while another idles.
        let poses: Vec<PoseReconstruction> = clouds
            .par_iter()
            .with_max_len(1)
            .map(|c| self.pose(c))
            .collect();
        let fits: Vec<Option<&FingerFit>> = poses.iter().map(|p| p.fit.as_ref().ok()).collect();
        let angles = sweep_angles(&fits);
        SweepReconstruction { poses, angles }
    }
}
