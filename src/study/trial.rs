//! One trial: `score_run` with the trial's own seed, reduced to what the summary needs.

use rand::RngCore;
use serde::{Deserialize, Serialize};

use crate::reconstruct::ExternalReconstructor;
use crate::scenario::Scenario;
use crate::score::{NominalTruth, PerPhalanx, RunReport, Sources, score_run_using};

/// The seed of trial `index` of a study under `seed`: from those two alone, so a trial gives
/// the same result whichever thread, shard or resumed process runs it.
pub fn trial_seed(seed: u64, index: u64) -> u64 {
    crate::rng::stream(seed, "montecarlo/trial", index).next_u64()
}

/// What one trial contributes to a study (one line of `trials.jsonl`). Angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    pub trial: u64,
    pub seed: u64,
    /// Why the whole trial failed (an acquisition error), if it did; the rest is then empty.
    pub failure: Option<String>,
    /// Per source, per pose: measured − truth per phalanx; None where the pose failed.
    pub error_deg: Sources<Vec<Option<PerPhalanx<f64>>>>,
    /// The laser's points per phalanx and pose, for the Cramér–Rao bound.
    pub laser_points: Vec<Option<PerPhalanx<usize>>>,
    /// Fig. 11 over the sweep.
    pub std_dev_mean_deg: PerPhalanx<Option<f64>>,
    pub std_dev_peak_deg: PerPhalanx<Option<f64>>,
    /// Logistic R² per source and phalanx.
    pub r_squared: Sources<PerPhalanx<Option<f64>>>,
    /// Whether the run met every reproduction check (Fig. 11, Table 1).
    pub reproduction: bool,
    /// Failed poses, as "source, pose k (motor °): why".
    pub failures: Vec<String>,
}

impl TrialRecord {
    /// The RMS error of source `i` (laser, white light, inclinometer), phalanx `j`, over the
    /// poses of this trial's sweep that were measured; None if none was.
    pub fn sweep_rms_deg(&self, i: usize, j: usize) -> Option<f64> {
        let e = match i {
            0 => &self.error_deg.laser,
            1 => &self.error_deg.white_light,
            _ => &self.error_deg.inclinometer,
        };
        let v: Vec<f64> = e.iter().flatten().map(|e| e.to_array()[j]).collect();
        (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
    }

    fn failed(trial: u64, seed: u64, why: String) -> TrialRecord {
        TrialRecord {
            trial,
            seed,
            failure: Some(why),
            error_deg: Sources::default(),
            laser_points: Vec::new(),
            std_dev_mean_deg: PerPhalanx::default(),
            std_dev_peak_deg: PerPhalanx::default(),
            r_squared: Sources::default(),
            reproduction: false,
            failures: Vec::new(),
        }
    }

    fn of(trial: u64, seed: u64, r: &RunReport) -> TrialRecord {
        let per_source = |i: usize| -> Vec<Option<PerPhalanx<f64>>> {
            r.poses
                .iter()
                .map(|p| source(&p.sources, i).error_deg)
                .collect()
        };
        let mut failures = Vec::new();
        for p in &r.poses {
            for (i, name) in crate::score::SOURCES.iter().enumerate() {
                if let Some(why) = &source(&p.sources, i).failure {
                    failures.push(format!("{name}, pose at {}°: {why}", p.motor_deg));
                }
            }
        }
        let r2 = |l: &crate::score::Laws| {
            PerPhalanx::from_array(l.to_array().map(|f| f.map(|f| f.r_squared)))
        };
        TrialRecord {
            trial,
            seed,
            failure: None,
            error_deg: Sources {
                laser: per_source(0),
                white_light: per_source(1),
                inclinometer: per_source(2),
            },
            laser_points: r.poses.iter().map(|p| p.sources.laser.points).collect(),
            std_dev_mean_deg: r.summary.std_dev_mean_deg,
            std_dev_peak_deg: r.summary.std_dev_peak_deg,
            r_squared: Sources {
                laser: r2(&r.logistic.laser),
                white_light: r2(&r.logistic.white_light),
                inclinometer: r2(&r.logistic.inclinometer),
            },
            reproduction: r.reproduction.pass,
            failures,
        }
    }
}

fn source<T>(s: &Sources<T>, i: usize) -> &T {
    match i {
        0 => &s.laser,
        1 => &s.white_light,
        _ => &s.inclinometer,
    }
}

/// Runs trial `index` of the study of `s` under the scenario's seed, the scanners' poses
/// reconstructed by `external` if given.
pub fn run_trial(
    s: &Scenario,
    nominal: &NominalTruth,
    index: u64,
    external: Option<&ExternalReconstructor>,
) -> TrialRecord {
    let seed = trial_seed(s.seed, index);
    match score_run_using(s, seed, Some(nominal), external) {
        Ok(r) => TrialRecord::of(index, seed, &r),
        Err(e) => TrialRecord::failed(index, seed, e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_seeds_depend_on_seed_and_index_only() {
        assert_eq!(trial_seed(7, 3), trial_seed(7, 3));
        assert_ne!(trial_seed(7, 3), trial_seed(7, 4));
        assert_ne!(trial_seed(7, 3), trial_seed(8, 3));
    }
}
