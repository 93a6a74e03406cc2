//! A study on disk: `study.json` (the scenario and the study's settings, checked on resume and
//! by merge), `trials.jsonl` (one record per line, appended as each trial finishes, in
//! completion order; a last line cut short by a kill is dropped on reading) and, written by the
//! caller, `summary.json`.

use std::fs::OpenOptions;
use std::io::{BufRead, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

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
    /// The digitus that ran it: another version may make other trials of the same seed.
    #[serde(default)]
    pub digitus_version: String,
    /// The SHA-256 of the scenario's content and of each link mesh's triangles (which the
    /// scenario names only by path), computed when the study began, with them in hand.
    #[serde(default)]
    pub scenario_digest: String,
    /// What every shard of the study shares (see [`StudyHeader::new`]).
    #[serde(default)]
    pub fingerprint: String,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of `s`'s content and of each of its link meshes' triangles.
fn scenario_digest(s: &Scenario) -> String {
    let mut h = Sha256::new();
    h.update(serde_json::to_vec(s).expect("a scenario serialises"));
    for p in crate::Phalanx::ALL {
        if let Some(m) = s.phalanges[p]
            .mesh
            .as_ref()
            .and_then(|m| m.triangles.as_ref())
        {
            h.update(p.to_string().as_bytes());
            for c in m.vertices.iter().flatten() {
                h.update(c.to_le_bytes());
            }
            for i in m.triangles.iter().flatten() {
                h.update(i.to_le_bytes());
            }
        }
    }
    hex(&h.finalize())
}

/// This digitus's version, as study headers record it.
pub const DIGITUS_VERSION: &str = env!("CARGO_PKG_VERSION");

impl StudyHeader {
    /// The header of a study of `scenario` (its meshes loaded) run by this digitus, with its
    /// fingerprint: the first 16 hex digits of the SHA-256 of the scenario's digest (its whole
    /// content, seed included, and each link mesh's triangles), the mode and size, the
    /// reconstructor and the digitus version — what every shard of one study shares, whichever
    /// shard it is.
    pub fn new(
        scenario: Scenario,
        mode: StudyMode,
        shard: Option<Shard>,
        reconstructor: Option<String>,
    ) -> StudyHeader {
        let mut h = StudyHeader {
            scenario,
            mode,
            shard,
            reconstructor,
            digitus_version: DIGITUS_VERSION.to_string(),
            scenario_digest: String::new(),
            fingerprint: String::new(),
        };
        h.scenario_digest = scenario_digest(&h.scenario);
        h.fingerprint = h.compute_fingerprint();
        h
    }

    /// Whether a study with this header may go on from the records of `earlier`. A fixed-size
    /// study may be resumed with more (or fewer) trials: trial i is the same trial in both.
    pub fn resumes(&self, earlier: &StudyHeader) -> bool {
        match (&earlier.mode, &self.mode) {
            (StudyMode::Fixed { .. }, StudyMode::Fixed { .. }) => {
                earlier.scenario_digest == self.scenario_digest
                    && earlier.shard == self.shard
                    && earlier.reconstructor == self.reconstructor
                    && earlier.digitus_version == self.digitus_version
            }
            _ => earlier.fingerprint == self.fingerprint && earlier.shard == self.shard,
        }
    }

    /// Whether `other` is another shard of the same study: the same fingerprint, and the same
    /// content (a header written by hand could carry any fingerprint).
    pub fn same_study(&self, other: &StudyHeader) -> bool {
        self.fingerprint == other.fingerprint && self.differences(other).is_empty()
    }

    fn compute_fingerprint(&self) -> String {
        #[derive(Serialize)]
        struct Study<'a> {
            scenario: &'a str,
            mode: &'a StudyMode,
            reconstructor: &'a Option<String>,
            digitus_version: &'a str,
        }
        let bytes = serde_json::to_vec(&Study {
            scenario: &self.scenario_digest,
            mode: &self.mode,
            reconstructor: &self.reconstructor,
            digitus_version: &self.digitus_version,
        })
        .expect("a study header serialises");
        hex(&Sha256::digest(&bytes)[..8])
    }

    /// Which of the fingerprint's parts differ from `other`'s, for a message.
    pub fn differences(&self, other: &StudyHeader) -> Vec<&'static str> {
        let mut d = Vec::new();
        if self.scenario_digest != other.scenario_digest || self.scenario != other.scenario {
            d.push("scenario");
        }
        if self.mode != other.mode {
            d.push("trials or mode");
        }
        if self.reconstructor != other.reconstructor {
            d.push("reconstructor");
        }
        if self.digitus_version != other.digitus_version {
            d.push("digitus version");
        }
        d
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
