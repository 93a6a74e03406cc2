//! The study driver: which trials a study runs, in what batches, and when it stops — a fixed
//! number of trials, or JCGM 101 §7.9's adaptive batches — over any shard of the trial indices
//! and resumed from the records an earlier process left. Every finished trial goes to a
//! [`TrialSink`] as soon as it is done (`trials.jsonl` is one sink, memory another); the result
//! is the records in trial order, so thread count, sharding and resumption cannot change the
//! summary.
//!
//! The driver does not know what a trial is: it is handed a function from the trial's index to
//! its record (the run layer's `run_trial`, or anything else).

use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::adaptive::{AdaptiveReport, adaptive_check};
use super::error::StudyError;
use super::trial::TrialRecord;

/// How the trials are chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case")]
pub enum StudyMode {
    /// Trials 0 … trials − 1.
    Fixed { trials: usize },
    /// Batches of `batch` trials until every output quantity is stable to `ndig` significant
    /// digits, or `max_trials` is reached.
    Adaptive {
        batch: usize,
        max_trials: usize,
        ndig: u32,
    },
}

/// Shard `k` of `n` (1 ≤ k ≤ n): the trials whose index is k − 1 modulo n.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard(pub u64, pub u64);

impl Shard {
    /// Shard `k` of `n`, if 1 ≤ k ≤ n.
    pub fn new(k: u64, n: u64) -> Option<Shard> {
        (n > 0 && (1..=n).contains(&k)).then_some(Shard(k, n))
    }

    /// Whether trial `index` belongs to the shard.
    pub fn contains(self, index: u64) -> bool {
        index % self.1 == self.0 - 1
    }
}

/// What a study runs: its mode, and the shard of the indices it runs (all if None).
#[derive(Clone, Debug, PartialEq)]
pub struct StudyPlan {
    pub mode: StudyMode,
    pub shard: Option<Shard>,
}

/// Where finished trials go, one at a time, as soon as each is done (from any thread).
pub trait TrialSink: Sync {
    fn record(&self, record: &TrialRecord) -> Result<(), StudyError>;
}

/// A sink that keeps the records in memory, in the order they finished.
#[derive(Debug, Default)]
pub struct MemorySink(Mutex<Vec<TrialRecord>>);

impl MemorySink {
    pub fn new() -> MemorySink {
        MemorySink::default()
    }

    /// The records received, in the order they finished.
    pub fn into_records(self) -> Vec<TrialRecord> {
        self.0.into_inner().unwrap_or_else(|e| e.into_inner())
    }
}

impl TrialSink for MemorySink {
    fn record(&self, record: &TrialRecord) -> Result<(), StudyError> {
        self.0
            .lock()
            .map_err(|_| StudyError::Sink("memory sink lock poisoned".into()))?
            .push(record.clone());
        Ok(())
    }
}

/// What a driven study gives: every record (those it was resumed from and the new ones) in
/// trial order, and the adaptive procedure's report in adaptive mode.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyOutcome {
    pub records: Vec<TrialRecord>,
    pub adaptive: Option<AdaptiveReport>,
}

/// Runs the trials of `plan` not already among `prior` (records of an earlier process of the
/// same study, in any order; duplicates and, for a fixed study, trials beyond its size are
/// dropped), in parallel on the current rayon pool, handing each new record to `sink`.
pub fn drive_study(
    plan: &StudyPlan,
    prior: Vec<TrialRecord>,
    sink: &dyn TrialSink,
    trial: &(dyn Fn(u64) -> TrialRecord + Sync),
) -> Result<StudyOutcome, StudyError> {
    let mut records = prior;
    records.sort_by_key(|r| r.trial);
    records.dedup_by_key(|r| r.trial);
    let in_shard = |i: &u64| plan.shard.is_none_or(|s| s.contains(*i));
    let done =
        |records: &[TrialRecord], i: u64| records.binary_search_by_key(&i, |r| r.trial).is_ok();
    let mut adaptive = None;
    match plan.mode {
        StudyMode::Fixed { trials } => {
            records.retain(|r| r.trial < trials as u64);
            let pending: Vec<u64> = (0..trials as u64)
                .filter(in_shard)
                .filter(|&i| !done(&records, i))
                .collect();
            let new = run_batch(pending, sink, trial)?;
            records.extend(new);
        }
        StudyMode::Adaptive {
            batch,
            max_trials,
            ndig,
        } => loop {
            records.sort_by_key(|r| r.trial);
            let complete = records.len() / batch * batch;
            let report = adaptive_check(&records[..complete], batch, ndig);
            if report.stable || complete >= max_trials {
                let mut report = report;
                report.stopped_at_limit = !report.stable;
                records.truncate(complete);
                adaptive = Some(report);
                break;
            }
            let next: Vec<u64> = (complete as u64..(complete + batch) as u64)
                .filter(|&i| !done(&records, i))
                .collect();
            let new = run_batch(next, sink, trial)?;
            records.extend(new);
        },
    }
    records.sort_by_key(|r| r.trial);
    Ok(StudyOutcome { records, adaptive })
}

/// Runs `indices` and hands each record to `sink` as soon as it is done.
fn run_batch(
    indices: Vec<u64>,
    sink: &dyn TrialSink,
    trial: &(dyn Fn(u64) -> TrialRecord + Sync),
) -> Result<Vec<TrialRecord>, StudyError> {
    indices
        .into_par_iter()
        // One task a trial: no thread is left with a run of trials while another idles.
        .with_max_len(1)
        .map(|i| {
            let r = trial(i);
            sink.record(&r)?;
            Ok(r)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{PerPhalanx, PerSource};

    /// A trial whose errors are a function of its index alone: the driver's bookkeeping is
    /// checked without running the physics.
    fn fake(i: u64) -> TrialRecord {
        let e = |k: u64| {
            Some(PerPhalanx::from_fn(|p| {
                ((i * 7 + k * 3 + p.index() as u64) % 11) as f64 * 0.1 - 0.5
            }))
        };
        TrialRecord {
            trial: i,
            seed: i * 31 + 1,
            failure: None,
            error_deg: PerSource::from_fn(|_| (0..4).map(e).collect()),
            laser_points: vec![Some(PerPhalanx::from_array([100, 200, 300])); 4],
            std_dev_mean_deg: PerPhalanx::from_fn(|p| Some(i as f64 + p.index() as f64)),
            std_dev_peak_deg: PerPhalanx::default(),
            r_squared: PerSource::default(),
            reproduction: i.is_multiple_of(3),
            failures: Vec::new(),
        }
    }

    fn fixed(trials: usize, shard: Option<Shard>) -> StudyPlan {
        StudyPlan {
            mode: StudyMode::Fixed { trials },
            shard,
        }
    }

    #[test]
    fn shards_resumption_and_the_uninterrupted_study_give_the_same_records() {
        let whole = drive_study(&fixed(13, None), Vec::new(), &MemorySink::new(), &fake).unwrap();
        assert_eq!(whole.records.len(), 13);
        assert!(
            whole
                .records
                .iter()
                .enumerate()
                .all(|(i, r)| r.trial == i as u64)
        );

        // Three shards, merged in any order.
        let mut merged = Vec::new();
        for k in [3, 1, 2] {
            let sink = MemorySink::new();
            let part = drive_study(&fixed(13, Shard::new(k, 3)), Vec::new(), &sink, &fake).unwrap();
            assert!(part.records.iter().all(|r| r.trial % 3 == k - 1));
            assert_eq!(sink.into_records().len(), part.records.len());
            merged.extend(part.records);
        }
        let merged = drive_study(&fixed(13, None), merged, &MemorySink::new(), &|_| {
            panic!("every trial is there already")
        })
        .unwrap();
        assert_eq!(merged, whole);

        // Interrupted after five trials (one of them twice), then resumed: only the rest runs.
        let first = drive_study(&fixed(5, None), Vec::new(), &MemorySink::new(), &fake).unwrap();
        let mut prior = first.records.clone();
        prior.push(first.records[2].clone());
        let sink = MemorySink::new();
        let resumed = drive_study(&fixed(13, None), prior, &sink, &fake).unwrap();
        let mut ran: Vec<u64> = sink.into_records().iter().map(|r| r.trial).collect();
        ran.sort();
        assert_eq!(ran, (5..13).collect::<Vec<_>>());
        assert_eq!(resumed, whole);
    }

    #[test]
    fn an_adaptive_study_stops_on_complete_batches_and_resumes_to_the_same_end() {
        let plan = StudyPlan {
            mode: StudyMode::Adaptive {
                batch: 4,
                max_trials: 24,
                ndig: 1,
            },
            shard: None,
        };
        let whole = drive_study(&plan, Vec::new(), &MemorySink::new(), &fake).unwrap();
        let n = whole.records.len();
        assert!(n.is_multiple_of(4) && (8..=24).contains(&n), "{n}");
        let report = whole.adaptive.as_ref().unwrap();
        assert_eq!(report.stopped_at_limit, !report.stable);
        // Resumed from a partial batch: the same records and the same decision.
        let prior: Vec<TrialRecord> = whole.records[..6].to_vec();
        let resumed = drive_study(&plan, prior, &MemorySink::new(), &fake).unwrap();
        assert_eq!(resumed, whole);
    }

    #[test]
    fn a_sink_that_fails_stops_the_study_with_its_error() {
        struct Full;
        impl TrialSink for Full {
            fn record(&self, _: &TrialRecord) -> Result<(), StudyError> {
                Err(StudyError::Sink("disk full".into()))
            }
        }
        let e = drive_study(&fixed(3, None), Vec::new(), &Full, &fake).unwrap_err();
        assert!(e.to_string().contains("disk full"), "{e}");
        assert_eq!(Shard::new(0, 3), None);
        assert_eq!(Shard::new(4, 3), None);
        assert_eq!(Shard::new(1, 0), None);
    }
}
