//! One trial's record: a run with the trial's own seed, reduced to what the summary needs.

use rand::RngCore;
use serde::{Deserialize, Serialize};

use crate::score::RunReport;
use crate::{PerPhalanx, PerSource, Phalanx, Source};

/// The seed of trial `index` of a study under `seed`: from those two alone, so a trial gives
/// the same result whichever thread, shard or resumed process runs it.
pub fn trial_seed(seed: u64, index: u64) -> u64 {
    crate::rng::stream(seed, "montecarlo/trial", index).next_u64()
}

/// What one trial contributes to a study (one line of `trials.jsonl`). Angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRecord {
    pub trial: u64,
    pub seed: u64,
    /// Why the whole trial failed (an acquisition error), if it did; the rest is then empty.
    pub failure: Option<String>,
    /// Per source, per pose: measured − truth per phalanx; None where the pose failed.
    pub error_deg: PerSource<Vec<Option<PerPhalanx<f64>>>>,
    /// The laser's points per phalanx and pose, for the Cramér–Rao bound.
    pub laser_points: Vec<Option<PerPhalanx<usize>>>,
    /// Fig. 11 over the sweep.
    pub std_dev_mean_deg: PerPhalanx<Option<f64>>,
    pub std_dev_peak_deg: PerPhalanx<Option<f64>>,
    /// Logistic R² per source and phalanx.
    pub r_squared: PerSource<PerPhalanx<Option<f64>>>,
    /// Whether the run met every reproduction check (Fig. 11, Table 1).
    pub reproduction: bool,
    /// Failed poses, as "source, pose k (motor °): why".
    pub failures: Vec<String>,
}

impl TrialRecord {
    /// The RMS error of `source` and `phalanx` over the poses of this trial's sweep that were
    /// measured; None if none was.
    pub fn sweep_rms_deg(&self, source: Source, phalanx: Phalanx) -> Option<f64> {
        let v: Vec<f64> = self.error_deg[source]
            .iter()
            .flatten()
            .map(|e| e[phalanx])
            .collect();
        (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
    }

    /// Why this record cannot be a trial of a sweep of `poses` poses, if it cannot: a trial
    /// that ran has one entry per pose in every source's errors and in the laser's point
    /// counts (a failed trial has none).
    pub fn shape_fault(&self, poses: usize) -> Option<String> {
        let lists = self
            .error_deg
            .iter()
            .map(|(source, v)| (format!("error_deg.{source}"), v.len()))
            .chain([("laser_points".to_string(), self.laser_points.len())]);
        for (key, n) in lists {
            match self.failure {
                Some(_) if n != 0 => {
                    return Some(format!(
                        "{key} has {n} entries, expected none: the trial failed as a whole"
                    ));
                }
                None if n != poses => {
                    return Some(format!(
                        "{key} has {n} entries, expected {poses}, one per pose of the sweep"
                    ));
                }
                _ => {}
            }
        }
        None
    }

    /// The record of a trial whose run could not be made at all.
    pub fn failed(trial: u64, seed: u64, why: String) -> TrialRecord {
        TrialRecord {
            trial,
            seed,
            failure: Some(why),
            error_deg: PerSource::default(),
            laser_points: Vec::new(),
            std_dev_mean_deg: PerPhalanx::default(),
            std_dev_peak_deg: PerPhalanx::default(),
            r_squared: PerSource::default(),
            reproduction: false,
            failures: Vec::new(),
        }
    }

    /// The record of trial `trial`, seeded with `seed`, from its run's report.
    pub fn of(trial: u64, seed: u64, r: &RunReport) -> TrialRecord {
        let mut failures = Vec::new();
        for p in &r.poses {
            for (source, sp) in p.sources.iter() {
                if let Some(why) = &sp.failure {
                    failures.push(format!("{source}, pose at {}°: {why}", p.motor_deg));
                }
            }
        }
        TrialRecord {
            trial,
            seed,
            failure: None,
            error_deg: PerSource::from_fn(|s| {
                r.poses.iter().map(|p| p.sources[s].error_deg).collect()
            }),
            laser_points: r.poses.iter().map(|p| p.sources.laser.points).collect(),
            std_dev_mean_deg: r.summary.std_dev_mean_deg,
            std_dev_peak_deg: r.summary.std_dev_peak_deg,
            r_squared: r
                .logistic
                .sources
                .as_ref()
                .map(|l| l.map(|f| f.map(|f| f.r_squared))),
            reproduction: r.reproduction.pass,
            failures,
        }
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

    fn record(poses: usize) -> TrialRecord {
        TrialRecord {
            error_deg: PerSource::from_fn(|_| vec![None; poses]),
            laser_points: vec![None; poses],
            failure: None,
            ..TrialRecord::failed(2, 5, String::new())
        }
    }

    #[test]
    fn a_record_has_one_entry_per_pose_in_every_list() {
        assert_eq!(record(3).shape_fault(3), None);
        assert_eq!(TrialRecord::failed(2, 5, "x".into()).shape_fault(3), None);
        let mut failed = record(3);
        failed.failure = Some("x".into());
        let why = failed.shape_fault(3).unwrap();
        assert!(
            why.contains("error_deg.laser has 3 entries, expected none"),
            "{why}"
        );
        let mut r = record(3);
        r.laser_points.pop();
        let why = r.shape_fault(3).unwrap();
        assert!(
            why.contains("laser_points has 2 entries, expected 3"),
            "{why}"
        );
        r.laser_points.extend([None, None]);
        let why = r.shape_fault(3).unwrap();
        assert!(why.contains("laser_points has 4 entries"), "{why}");
        let mut r = record(3);
        r.error_deg.white_light.push(None);
        let why = r.shape_fault(3).unwrap();
        assert!(
            why.contains("error_deg.white_light has 4 entries, expected 3"),
            "{why}"
        );
    }

    #[test]
    fn unknown_fields_of_a_record_are_refused() {
        let mut v = serde_json::to_value(record(2)).unwrap();
        assert_eq!(
            serde_json::from_value::<TrialRecord>(v.clone()).unwrap(),
            record(2)
        );
        v["bogus"] = serde_json::Value::from(1);
        let e = serde_json::from_value::<TrialRecord>(v)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `bogus`"), "{e}");
    }
}
