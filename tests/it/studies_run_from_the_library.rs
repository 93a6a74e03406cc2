//! A study driven from the library, without the binary: the run layer's trials through the
//! study driver, kept in memory. Sharded and resumed studies end with the uninterrupted one's
//! records and summary.

use digitus::run::Run;
use digitus::study::{MemorySink, Shard, StudyMode, StudyPlan, TrialRecord, merge_records};

use crate::common::quick;

fn plan(trials: usize, shard: Option<Shard>) -> StudyPlan {
    StudyPlan {
        mode: StudyMode::Fixed { trials },
        shard,
    }
}

#[test]
fn a_library_study_resumed_or_sharded_equals_the_uninterrupted_one() {
    let s = quick();
    let nominal = digitus::run::nominal_truth(&s).unwrap();
    let run = Run::new(&s).nominal(&nominal);

    let sink = MemorySink::new();
    let whole = run.study(&plan(3, None), Vec::new(), &sink).unwrap();
    let mut seen: Vec<TrialRecord> = sink.into_records();
    seen.sort_by_key(|r| r.trial);
    assert_eq!(seen.len(), 3, "the sink received every trial");
    assert_eq!(whole.trials, 3);
    assert_eq!(whole.failed_trials, 0, "{:?}", seen[0].failure);

    // Two shards, each in its own sink, merged.
    let mut shards = Vec::new();
    for k in [2, 1] {
        let sink = MemorySink::new();
        run.study(&plan(3, Shard::new(k, 2)), Vec::new(), &sink)
            .unwrap();
        let records = sink.into_records();
        assert!(records.iter().all(|r| r.trial % 2 == k - 1));
        shards.push(records);
    }
    let merged = merge_records(shards).unwrap();
    assert_eq!(
        merged, seen,
        "merged shards hold the uninterrupted study's records"
    );
    let from_shards = run
        .study(&plan(3, None), merged, &MemorySink::new())
        .unwrap();
    assert_eq!(from_shards, whole);

    // Interrupted after trial 0, resumed: only trials 1 and 2 run, and the summary is the same.
    let sink = MemorySink::new();
    let resumed = run
        .study(&plan(3, None), seen[..1].to_vec(), &sink)
        .unwrap();
    let mut ran: Vec<u64> = sink.into_records().iter().map(|r| r.trial).collect();
    ran.sort();
    assert_eq!(ran, [1, 2]);
    assert_eq!(resumed, whole);
    assert_eq!(
        serde_json::to_string(&resumed).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
}
