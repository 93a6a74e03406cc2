//! Every acquisition of a run: each scanner's own sweep and clouds, and the inclinometer's
//! three mountings (each its own sweep), side by side — each draws from its own streams, so
//! the order they run in changes nothing.

use rayon::prelude::*;

use super::error::RunError;
use crate::instrument::{
    InclinometerRun, InstrumentFrame, Links, acquire_laser_clouds, acquire_white_light_clouds,
    read_inclinometer,
};
use crate::physics::TruthSweep;
use crate::reconstruct::PoseCloud;
use crate::scenario::Scenario;
use crate::{PerPhalanx, Phalanx};

/// One scanner's run: its sweep (truth), where it stood and the clouds it delivered.
#[derive(Clone, Debug)]
pub struct ScannerRun {
    /// The physical sweep the scanner acquired.
    pub truth: TruthSweep,
    /// Instrument frame → finger base frame (mm), fixed for the sweep.
    pub frame: InstrumentFrame,
    /// Per pose, the cloud as delivered (mm, instrument frame): the laser's three phalanx
    /// clouds, the white light's one coloured cloud.
    pub clouds: Vec<PoseCloud>,
}

/// What a run's instruments delivered.
#[derive(Clone, Debug)]
pub struct Acquisitions {
    pub laser: ScannerRun,
    pub white_light: ScannerRun,
    /// The inclinometer on each phalanx, each mounting its own sweep.
    pub inclinometer: PerPhalanx<InclinometerRun>,
}

/// Acquires with every source under `seed`.
/// The links are made once: both scanners see the same finger.
pub fn acquire(s: &Scenario, seed: u64) -> Result<Acquisitions, RunError> {
    let links = Links::from_scenario(s, seed);
    let (laser, (white, inclinometer)) = rayon::join(
        || acquire_laser_clouds(s, seed, &links),
        || {
            rayon::join(
                || acquire_white_light_clouds(s, seed, &links),
                || {
                    Phalanx::ALL
                        .par_iter()
                        .map(|&p| read_inclinometer(s, seed, p))
                        .collect::<Result<Vec<_>, _>>()
                },
            )
        },
    );
    let (truth, frame, clouds) = laser?;
    let laser = ScannerRun {
        truth,
        frame,
        clouds: clouds.into_iter().map(PoseCloud::Labelled).collect(),
    };
    let (truth, rig, clouds) = white?;
    let white_light = ScannerRun {
        truth,
        frame: rig.frame,
        clouds: clouds
            .into_iter()
            .map(|(points, colours)| PoseCloud::Coloured { points, colours })
            .collect(),
    };
    let [proximal, medial, distal] = <[InclinometerRun; 3]>::try_from(inclinometer?)
        .unwrap_or_else(|_| unreachable!("one run per mounting"));
    Ok(Acquisitions {
        laser,
        white_light,
        inclinometer: PerPhalanx {
            proximal,
            medial,
            distal,
        },
    })
}
