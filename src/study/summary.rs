//! A study's summary: every statistic from the trial records alone, in trial order, so that
//! any thread count, sharding or resumption gives the same bytes.

use serde::{Deserialize, Serialize};

use super::adaptive::AdaptiveReport;
use super::crlb::{CramerRao, cramer_rao};
use super::distribution::{Distribution, distribution};
use super::trial::TrialRecord;
use crate::scenario::Scenario;
use crate::{PerPhalanx, PerSource, Phalanx, Source};

type Stats = PerPhalanx<Option<Distribution>>;

/// One pose's error statistics over the trials, per source and phalanx.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseStats {
    pub motor_deg: f64,
    pub error_deg: PerSource<Stats>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudySummary {
    pub scenario: String,
    pub seed: u64,
    /// Trials summarised, and the smallest and largest index among them.
    pub trials: usize,
    pub first_trial: Option<u64>,
    pub last_trial: Option<u64>,
    /// Trials whose acquisition failed as a whole.
    pub failed_trials: usize,
    /// Failed poses per source, over all trials.
    pub failed_poses: PerSource<usize>,
    /// Error (measured − truth) per pose, source and phalanx.
    pub poses: Vec<PoseStats>,
    /// Error pooled over every pose and trial; its `rms_ci95` is the gate's RMS bound.
    pub error_deg: PerSource<Stats>,
    /// Each trial's RMS error over its sweep: how much one run's figure varies.
    pub sweep_rms_error_deg: PerSource<Stats>,
    /// Fig. 11's mean and peak over the sweep, per trial.
    pub std_dev_mean_deg: Stats,
    pub std_dev_peak_deg: Stats,
    pub r_squared: PerSource<Stats>,
    /// Share of trials meeting every reproduction check (Fig. 11, Table 1).
    pub reproduction_fraction: f64,
    pub cramer_rao: CramerRao,
    /// Set in adaptive mode.
    pub adaptive: Option<AdaptiveReport>,
}

fn of(values: impl Iterator<Item = Option<f64>>) -> Option<Distribution> {
    let v: Vec<f64> = values.flatten().collect();
    distribution(&v)
}

fn rms(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = values.flatten().collect();
    (!v.is_empty()).then(|| (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt())
}

/// Summarises `records` (any order: they are sorted by trial index first).
pub fn summarize(s: &Scenario, records: &[TrialRecord]) -> StudySummary {
    let mut recs: Vec<&TrialRecord> = records.iter().collect();
    recs.sort_by_key(|r| r.trial);
    let ok: Vec<&TrialRecord> = recs
        .iter()
        .copied()
        .filter(|r| r.failure.is_none())
        .collect();
    let motor = s.sweep.motor_angles_deg();
    let n = motor.len();
    let err = |r: &TrialRecord, s: Source, k: usize, p: Phalanx| {
        r.error_deg[s].get(k).copied().flatten().map(|e| e[p])
    };
    let poses = (0..n)
        .map(|k| PoseStats {
            motor_deg: motor[k],
            error_deg: PerSource::from_fn(|s| {
                PerPhalanx::from_fn(|p| of(ok.iter().map(|r| err(r, s, k, p))))
            }),
        })
        .collect();
    let pooled = PerSource::from_fn(|s| {
        PerPhalanx::from_fn(|p| of(ok.iter().flat_map(|r| (0..n).map(move |k| err(r, s, k, p)))))
    });
    let sweep_rms = PerSource::from_fn(|s| {
        PerPhalanx::from_fn(|p| of(ok.iter().map(|r| rms((0..n).map(|k| err(r, s, k, p))))))
    });
    let per_phalanx = |f: &dyn Fn(&TrialRecord) -> PerPhalanx<Option<f64>>| {
        PerPhalanx::from_fn(|p| of(ok.iter().map(|r| f(r)[p])))
    };
    let failed_poses = PerSource::from_fn(|s| {
        ok.iter()
            .map(|r| r.error_deg[s].iter().filter(|e| e.is_none()).count())
            .sum()
    });
    StudySummary {
        scenario: s.name.clone(),
        seed: s.seed,
        trials: recs.len(),
        first_trial: recs.first().map(|r| r.trial),
        last_trial: recs.last().map(|r| r.trial),
        failed_trials: recs.len() - ok.len(),
        failed_poses,
        poses,
        error_deg: pooled,
        sweep_rms_error_deg: sweep_rms,
        std_dev_mean_deg: per_phalanx(&|r| r.std_dev_mean_deg),
        std_dev_peak_deg: per_phalanx(&|r| r.std_dev_peak_deg),
        r_squared: PerSource::from_fn(|s| per_phalanx(&|r| r.r_squared[s])),
        reproduction_fraction: if recs.is_empty() {
            0.0
        } else {
            ok.iter().filter(|r| r.reproduction).count() as f64 / recs.len() as f64
        },
        cramer_rao: cramer_rao(s, &ok),
        adaptive: None,
    }
}
