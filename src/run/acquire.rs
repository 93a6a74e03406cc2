//! Every acquisition of a run: each scanner's own sweep and clouds, and the inclinometer's
//! three mountings (each its own sweep), side by side — each draws from its own streams, so
//! the order they run in changes nothing.

use rayon::prelude::*;

use super::error::RunError;
use crate::instrument::{
    InclinometerRun, InstrumentFrame, LinkTemplates, Links, MountingSweeps, mounting_sweeps,
    read_mounting, scan_laser_sweep, scan_white_light_sweep, scanner_conditions,
};
use crate::physics::{TruthSweep, simulate_sweep};
use crate::reconstruct::PoseCloud;
use crate::scenario::Scenario;
use crate::{PerPhalanx, Phalanx, Scanner};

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

/// Where a run's links come from.
#[derive(Clone, Copy)]
pub enum LinkSource<'a> {
    /// Built for the run from its scenario ([`Links::from_scenario`]).
    Scenario,
    /// Refitted from templates made once for the scenario ([`Links::from_templates`]): the
    /// same links, made faster.
    Templates(&'a LinkTemplates),
}

/// Acquires with every source under `seed`.
pub fn acquire(s: &Scenario, seed: u64) -> Result<Acquisitions, RunError> {
    let mut each = acquire_each(s, &[s], seed, LinkSource::Scenario)?;
    Ok(each.swap_remove(0))
}

/// Acquires with every source under `seed`, once with the instruments of each of `variants`:
/// scenarios that differ from `s` in the instruments' systematic errors alone (a run and the
/// same run without them). The finger's physical sweeps, its links and every scanner ray are
/// made once, for `s`, and shared: the variants' acquisitions are those each would make alone
/// under `seed` (the same streams), at the cost of one run and the measurements of the rest.
pub fn acquire_each(
    s: &Scenario,
    variants: &[&Scenario],
    seed: u64,
    links: LinkSource,
) -> Result<Vec<Acquisitions>, RunError> {
    let bare = without_systematics(s);
    assert!(
        variants.iter().all(|v| without_systematics(v) == bare),
        "acquire_each: a variant differs from the scenario in more than its systematic errors"
    );
    // The links (a few hundred ms for paper.toml's meshes) alongside the scanners' sweeps,
    // then their scans; the inclinometer's sweeps, which no scan waits for, beside all that.
    let scanned = || {
        let (links, (laser_truth, white_truth)) = rayon::join(
            || match links {
                LinkSource::Scenario => Links::from_scenario(s, seed),
                LinkSource::Templates(t) => Links::from_templates(s, t, seed),
            },
            || {
                let sweep = |scanner| simulate_sweep(s, &scanner_conditions(s, seed, scanner));
                rayon::join(|| sweep(Scanner::Laser), || sweep(Scanner::WhiteLight))
            },
        );
        let (laser_truth, white_truth) = (laser_truth?, white_truth?);
        let (laser, white) = rayon::join(
            || scan_laser_sweep(s, variants, seed, &links, &laser_truth),
            || scan_white_light_sweep(s, variants, seed, &links, &white_truth),
        );
        Ok::<_, RunError>((laser_truth, white_truth, laser?, white?))
    };
    let (scanned, mountings) = rayon::join(scanned, || {
        Phalanx::ALL
            .par_iter()
            .with_max_len(1)
            .map(|&p| mounting_sweeps(s, seed, p))
            .collect::<Result<Vec<_>, _>>()
    });
    let (laser_truth, white_truth, (frame, laser), (rig, white)) = scanned?;
    let mountings = mountings?;
    let acquisitions = variants
        .iter()
        .zip(laser.into_iter().zip(white))
        .map(|(v, (laser, white))| Acquisitions {
            laser: ScannerRun {
                truth: laser_truth.clone(),
                frame,
                clouds: laser.into_iter().map(PoseCloud::Labelled).collect(),
            },
            white_light: ScannerRun {
                truth: white_truth.clone(),
                frame: rig.frame,
                clouds: white
                    .into_iter()
                    .map(|(points, colours)| PoseCloud::Coloured { points, colours })
                    .collect(),
            },
            inclinometer: read_mountings(v, seed, &mountings),
        })
        .collect();
    Ok(acquisitions)
}

/// `s` with every instrument's systematic errors switched off: the twin a run prices them
/// against.
pub(crate) fn without_systematics(s: &Scenario) -> Scenario {
    let mut off = s.clone();
    for t in crate::Influence::SYSTEMATICS {
        t.switch_off(&mut off);
    }
    off
}

/// The inclinometer of `s` read on each mounting's sweeps.
fn read_mountings(
    s: &Scenario,
    seed: u64,
    mountings: &[MountingSweeps],
) -> PerPhalanx<InclinometerRun> {
    PerPhalanx::from_fn(|p| {
        let sweeps = mountings
            .iter()
            .find(|m| m.mounting == p)
            .cloned()
            .unwrap_or_else(|| unreachable!("one sweep per mounting"));
        read_mounting(s, seed, sweeps)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_acquired_together_are_what_each_acquires_alone() {
        // ci/quick.toml's instruments have every kind of systematic error (the laser's stripe
        // edges cast rays of their own, the white light's window shares noise, the
        // inclinometer's accelerometer has its bias and scale errors): its
        // systematics-free twin, acquired alongside from the same rays, must be point for
        // point what it acquires alone, and the scenario's own acquisition too.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ci/quick.toml");
        let s = crate::scenario::load_file(&path).unwrap();
        assert!(!s.instruments.laser.systematics.is_off());
        assert!(!s.instruments.white_light.systematics.is_off());
        let off = without_systematics(&s);
        let seed = 5;
        let together = acquire_each(&s, &[&s, &off], seed, LinkSource::Scenario).unwrap();
        for (v, got) in [&s, &off].into_iter().zip(&together) {
            let alone = acquire(v, seed).unwrap();
            assert_eq!(got.laser.clouds, alone.laser.clouds);
            assert_eq!(got.white_light.clouds, alone.white_light.clouds);
            assert_eq!(got.laser.frame, alone.laser.frame);
            for p in Phalanx::ALL {
                assert_eq!(got.inclinometer[p], alone.inclinometer[p]);
            }
        }
        // And the two differ: the systematics moved the points and the readings.
        assert_ne!(together[0].laser.clouds, together[1].laser.clouds);
        assert_ne!(
            together[0].white_light.clouds,
            together[1].white_light.clouds
        );
        let readings =
            |a: &Acquisitions| Phalanx::ALL.map(|p| a.inclinometer[p].readings_deg.clone());
        assert_ne!(readings(&together[0]), readings(&together[1]));
    }
}
