//! The shards of one study put back together, or refused: every shard must be of the same
//! study (the same fingerprint), each once, none missing, none cut short. A refusal names the
//! folder and what is wrong with it, so that a user of a hundred Slurm tasks knows which to run
//! again. The merge itself is order-independent: the records are put in trial order.

use std::path::PathBuf;

use super::driver::StudyMode;
use super::error::StudyError;
use super::folder::{StudyHeader, merge_records};
use super::trial::TrialRecord;

/// One study folder as read: where it is, its `study.json` and its records.
#[derive(Clone, Debug)]
pub struct ShardFolder {
    pub dir: PathBuf,
    pub header: StudyHeader,
    pub records: Vec<TrialRecord>,
}

/// The shards' study: its header (no shard) and every record once, in trial order.
#[derive(Clone, Debug)]
pub struct MergedStudy {
    pub header: StudyHeader,
    pub records: Vec<TrialRecord>,
}

/// At most this many trial indices in a message.
const LISTED: usize = 8;

fn listed(items: &[u64]) -> String {
    let mut s: Vec<String> = items.iter().take(LISTED).map(u64::to_string).collect();
    if items.len() > LISTED {
        s.push(format!("… ({} in all)", items.len()));
    }
    s.join(", ")
}

/// Checks that `folders` are the shards of one study and joins them.
pub fn merge_shards(folders: Vec<ShardFolder>) -> Result<MergedStudy, StudyError> {
    let fault = |m: String| Err(StudyError::Folder(m));
    let Some(first) = folders.first() else {
        return fault("merge: expected at least one study folder".into());
    };
    let reference = first.header.clone();
    let name = |f: &ShardFolder| f.dir.display().to_string();
    for f in &folders[1..] {
        if !f.header.same_study(&reference) {
            let what = f.header.differences(&reference);
            return fault(format!(
                "{}: a shard of another study than {} (fingerprint {} against {}; {} differ{})",
                name(f),
                name(first),
                f.header.fingerprint,
                reference.fingerprint,
                if what.is_empty() {
                    "the fingerprints".to_string()
                } else {
                    what.join(", ")
                },
                if what.len() == 1 { "s" } else { "" },
            ));
        }
    }
    // Shards of one study, each once, all of them.
    let sharded = folders.iter().filter(|f| f.header.shard.is_some()).count();
    if sharded > 0 && sharded < folders.len() || sharded == 0 && folders.len() > 1 {
        let whole = folders
            .iter()
            .find(|f| f.header.shard.is_none())
            .expect("one folder is not a shard");
        return fault(format!(
            "{}: a whole study, not a shard: merge joins the shards of one study",
            name(whole)
        ));
    }
    if sharded > 0 {
        let n = first.header.shard.expect("every folder is a shard").1;
        let mut by_k: Vec<Option<&ShardFolder>> = vec![None; n as usize];
        for f in &folders {
            let s = f.header.shard.expect("every folder is a shard");
            if s.1 != n {
                return fault(format!(
                    "{}: shard {}/{}, where {} is of {n}",
                    name(f),
                    s.0,
                    s.1,
                    name(first)
                ));
            }
            let slot = &mut by_k[s.0 as usize - 1];
            if let Some(other) = slot {
                return fault(format!(
                    "{} and {} are both shard {}/{n}",
                    name(other),
                    name(f),
                    s.0
                ));
            }
            *slot = Some(f);
        }
        let missing: Vec<u64> = (1..=n)
            .filter(|k| by_k[*k as usize - 1].is_none())
            .collect();
        if !missing.is_empty() {
            return fault(format!(
                "shard{} {} of {n} missing: given {} of the {n}",
                if missing.len() == 1 { "" } else { "s" },
                listed(&missing),
                folders.len()
            ));
        }
        // Each shard holds exactly its own trials of a fixed-size study.
        if let StudyMode::Fixed { trials } = reference.mode {
            for f in &folders {
                let s = f.header.shard.expect("every folder is a shard");
                let foreign: Vec<u64> = f
                    .records
                    .iter()
                    .map(|r| r.trial)
                    .filter(|&i| !s.contains(i) || i >= trials as u64)
                    .collect();
                if !foreign.is_empty() {
                    return fault(format!(
                        "{}: holds trial{} {}, not of shard {}/{n} of {trials} trials",
                        name(f),
                        if foreign.len() == 1 { "" } else { "s" },
                        listed(&foreign),
                        s.0
                    ));
                }
                let mut have: Vec<u64> = f.records.iter().map(|r| r.trial).collect();
                have.sort_unstable();
                have.dedup();
                let expected: Vec<u64> = (0..trials as u64).filter(|&i| s.contains(i)).collect();
                let absent: Vec<u64> = expected
                    .iter()
                    .copied()
                    .filter(|i| have.binary_search(i).is_err())
                    .collect();
                if !absent.is_empty() {
                    return fault(format!(
                        "{}: shard {}/{n} cut short, {} of its {} trials (missing trial{} {}): run it again with --resume",
                        name(f),
                        s.0,
                        have.len(),
                        expected.len(),
                        if absent.len() == 1 { "" } else { "s" },
                        listed(&absent)
                    ));
                }
            }
        }
    }
    let mut header = reference;
    header.shard = None;
    let records = merge_records(folders.into_iter().map(|f| f.records).collect())?;
    Ok(MergedStudy { header, records })
}
