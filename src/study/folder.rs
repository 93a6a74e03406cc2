//! A study on disk: `study.json` (the scenario and the study's settings, checked on resume and
//! by merge), `trials.jsonl` (one record per line, appended as each trial finishes, in
//! completion order; a last line cut short by a kill is dropped on reading) and, written by the
//! caller, `summary.json`.

use std::fs::OpenOptions;
use std::io::{BufRead, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use super::driver::{Shard, StudyMode, TrialSink};
use super::error::StudyError;
use super::trial::TrialRecord;
use crate::scenario::Scenario;

/// `study.json`: what a study folder holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyHeader {
    pub scenario: Scenario,
    #[serde(flatten)]
    pub mode: StudyMode,
    pub shard: Option<Shard>,
    /// The external reconstructor's command line, if one replaced the built-in pipeline.
    pub reconstructor: Option<String>,
}

impl StudyHeader {
    /// Whether a study with this header may go on from the records of `earlier`. A fixed-size
    /// study may be resumed with more (or fewer) trials: trial i is the same trial in both.
    pub fn resumes(&self, earlier: &StudyHeader) -> bool {
        match (&earlier.mode, &self.mode) {
            (StudyMode::Fixed { .. }, StudyMode::Fixed { .. }) => {
                earlier.scenario == self.scenario
                    && earlier.shard == self.shard
                    && earlier.reconstructor == self.reconstructor
            }
            _ => earlier == self,
        }
    }

    /// Whether `other` is another shard of the same study.
    pub fn same_study(&self, other: &StudyHeader) -> bool {
        self.scenario == other.scenario
            && self.mode == other.mode
            && self.reconstructor == other.reconstructor
    }
}

/// The header of the study in `dir`.
pub fn header_path(dir: &Path) -> PathBuf {
    dir.join("study.json")
}

/// The records file of the study in `dir`.
pub fn trials_path(dir: &Path) -> PathBuf {
    dir.join("trials.jsonl")
}

/// Reads `dir/study.json`.
pub fn read_header(dir: &Path) -> Result<StudyHeader, StudyError> {
    let p = header_path(dir);
    let bytes = crate::input::read(&p, crate::input::DOCUMENT)
        .map_err(|e| StudyError::Folder(format!("{}: cannot read: {e}", p.display())))?;
    serde_json::from_slice(&bytes).map_err(|e| {
        StudyError::Folder(format!(
            "{}: expected a digitus study header: {e}",
            p.display()
        ))
    })
}

/// The records of `path` (a trials.jsonl; none if it does not exist), dropping a last line cut
/// short by a kill and truncating the file to the complete lines.
pub fn read_records(path: &Path) -> Result<Vec<TrialRecord>, StudyError> {
    let io = |e: std::io::Error| StudyError::Folder(format!("{}: {e}", path.display()));
    if !path.exists() {
        return Ok(Vec::new());
    }
    let f = crate::input::open_regular(path, crate::input::RECORD_LINE).map_err(io)?;
    let mut records = Vec::new();
    let mut good = 0u64;
    let mut reader = std::io::BufReader::new(f);
    let mut line = String::new();
    let mut number = 0usize;
    loop {
        line.clear();
        let limit = crate::input::RECORD_LINE;
        let n = (&mut reader)
            .take(limit.bytes + 1)
            .read_line(&mut line)
            .map_err(io)?;
        if n == 0 {
            break;
        }
        number += 1;
        if n as u64 > limit.bytes {
            return Err(StudyError::Folder(format!(
                "{}:{number}: expected a trial record of at most {limit}",
                path.display()
            )));
        }
        if !line.ends_with('\n') {
            break; // cut short: the process died while writing it
        }
        let r: TrialRecord = serde_json::from_str(line.trim_end()).map_err(|e| {
            StudyError::Folder(format!(
                "{}:{number}: expected a trial record: {e}",
                path.display()
            ))
        })?;
        records.push(r);
        good += n as u64;
    }
    let len = std::fs::metadata(path).map_err(io)?.len();
    if good < len {
        OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|f| f.set_len(good))
            .map_err(io)?;
    }
    Ok(records)
}

/// The records as `trials.jsonl` lines.
pub fn records_jsonl(records: &[TrialRecord]) -> String {
    let mut lines = String::new();
    for r in records {
        lines.push_str(&serde_json::to_string(r).expect("a trial record serialises"));
        lines.push('\n');
    }
    lines
}

/// A sink appending each record to a `trials.jsonl` as one line, flushed at once, so a study
/// killed at any moment loses at most the line being written.
#[derive(Debug)]
pub struct JsonlSink {
    path: PathBuf,
    file: Mutex<std::fs::File>,
}

impl JsonlSink {
    /// Opens `path` for appending (creating it); a symbolic link there is not followed.
    pub fn append(path: &Path) -> Result<JsonlSink, StudyError> {
        use std::os::unix::fs::OpenOptionsExt;
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(path)
            .map_err(|e| StudyError::Sink(format!("opening {}: {e}", path.display())))?;
        Ok(JsonlSink {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }
}

impl TrialSink for JsonlSink {
    fn record(&self, record: &TrialRecord) -> Result<(), StudyError> {
        let mut line = serde_json::to_string(record)
            .map_err(|e| StudyError::Sink(format!("trial {}: {e}", record.trial)))?;
        line.push('\n');
        let mut f = self
            .file
            .lock()
            .map_err(|_| StudyError::Sink("trials file lock poisoned".into()))?;
        f.write_all(line.as_bytes())
            .and_then(|_| f.flush())
            .map_err(|e| StudyError::Sink(format!("writing {}: {e}", self.path.display())))
    }
}

/// The shards' records as one study: every record once, in trial order. A trial present in two
/// folders with different records means they are not shards of one study.
pub fn merge_records(shards: Vec<Vec<TrialRecord>>) -> Result<Vec<TrialRecord>, StudyError> {
    let mut records: Vec<TrialRecord> = shards.into_iter().flatten().collect();
    records.sort_by_key(|r| r.trial);
    for w in records.windows(2) {
        if w[0].trial == w[1].trial && w[0] != w[1] {
            return Err(StudyError::Folder(format!(
                "trial {} differs between two of the folders: they are not shards of one study",
                w[0].trial
            )));
        }
    }
    records.dedup_by_key(|r| r.trial);
    Ok(records)
}
