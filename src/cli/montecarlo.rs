//! `digitus montecarlo` and `digitus merge`: Monte-Carlo studies on disk.
//!
//! A study folder holds `study.json` (the scenario and the study's settings), `trials.jsonl`
//! (one line per finished trial, appended as soon as it finishes, in completion order) and
//! `summary.json` (written atomically at the end, from the records in trial order). With
//! `[[montecarlo.sweep]]` the folder holds one such study per grid point under `grid/NNN/`,
//! and `sensitivity.json` with `plots/sensitivity_<key>.svg`.

use std::fs::OpenOptions;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, anyhow};
use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use digitus::reconstruct::ExternalReconstructor;
use digitus::scenario::Scenario;
use digitus::score::{NominalTruth, nominal_truth};
use digitus::study::{
    StudySummary, TrialRecord, adaptive_check, grid_points, run_trial, summarize,
};

use super::recording::{Recording, RecordingArgs};
use super::{Failure, write_atomic};

#[derive(clap::Args)]
pub(crate) struct MonteCarloArgs {
    scenario: PathBuf,
    /// Trials of a fixed-size study (default: `[montecarlo] trials`, 64).
    #[arg(long, conflicts_with = "adaptive")]
    trials: Option<usize>,
    /// Batches of `[montecarlo] batch` trials until stable (JCGM 101 §7.9).
    #[arg(long)]
    adaptive: bool,
    /// Adaptive mode: significant digits (default: `[montecarlo] ndig`, 2).
    #[arg(long, requires = "adaptive")]
    ndig: Option<u32>,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only shard K of N (trials with index ≡ K − 1 mod N), e.g. `--shard 2/4`.
    #[arg(long, value_parser = parse_shard)]
    shard: Option<(u64, u64)>,
    /// Continue the study in --out from its trials.jsonl.
    #[arg(long)]
    resume: bool,
    /// Output folder (default: out/<scenario name>/montecarlo/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Reconstruct with this program instead of the built-in pipeline.
    #[arg(long, value_name = "CMD ARGS")]
    reconstructor: Option<String>,
    #[command(flatten)]
    recording: RecordingArgs,
}

fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("expected K/N (for example 1/2), found `{s}`"))?;
    let k: u64 = k
        .trim()
        .parse()
        .map_err(|_| format!("`{k}`: expected a whole number"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("`{n}`: expected a whole number"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("expected 1 ≤ K ≤ N, found {k}/{n}"));
    }
    Ok((k, n))
}

/// How the trials are chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case")]
enum Mode {
    Fixed {
        trials: usize,
    },
    Adaptive {
        batch: usize,
        max_trials: usize,
        ndig: u32,
    },
}

/// `study.json`: what a study folder holds, checked on --resume and by merge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct StudyHeader {
    scenario: Scenario,
    #[serde(flatten)]
    mode: Mode,
    shard: Option<(u64, u64)>,
    /// The external reconstructor's command line, if one replaced the built-in pipeline.
    reconstructor: Option<String>,
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

fn other(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Other(e.into())
}

/// The records of `path` (a trials.jsonl), dropping a last line cut short by a kill and
/// truncating the file to the complete lines.
fn read_records(path: &Path) -> anyhow::Result<Vec<TrialRecord>> {
    let Ok(f) = std::fs::File::open(path) else {
        return Ok(Vec::new());
    };
    let mut records = Vec::new();
    let mut good = 0u64;
    let mut reader = std::io::BufReader::new(f);
    let mut line = String::new();
    let mut number = 0usize;
    loop {
        line.clear();
        let n = reader.read_line(&mut line)?;
        if n == 0 {
            break;
        }
        number += 1;
        if !line.ends_with('\n') {
            break; // cut short: the process died while writing it
        }
        let r: TrialRecord = serde_json::from_str(line.trim_end())
            .with_context(|| format!("{}:{number}: expected a trial record", path.display()))?;
        records.push(r);
        good += n as u64;
    }
    let len = std::fs::metadata(path)?.len();
    if good < len {
        OpenOptions::new().write(true).open(path)?.set_len(good)?;
    }
    Ok(records)
}

fn header_path(dir: &Path) -> PathBuf {
    dir.join("study.json")
}

fn read_header(dir: &Path) -> anyhow::Result<StudyHeader> {
    let p = header_path(dir);
    let bytes = std::fs::read(&p).with_context(|| format!("{}: cannot read", p.display()))?;
    serde_json::from_slice(&bytes)
        .with_context(|| format!("{}: expected a digitus study header", p.display()))
}

/// Runs `indices` (the ones not yet in `records`) and appends each record to `file` as soon
/// as it is done.
fn run_batch(
    s: &Scenario,
    nominal: &NominalTruth,
    external: Option<&ExternalReconstructor>,
    indices: Vec<u64>,
    file: &Mutex<std::fs::File>,
    bar: &indicatif::ProgressBar,
    rec: Option<&Recording>,
) -> anyhow::Result<Vec<TrialRecord>> {
    indices
        .into_par_iter()
        .map(|i| {
            let r = run_trial(s, nominal, i, external);
            // Into the recording first: a study interrupted in between has the trial in its
            // recording and runs it again on --resume.
            if let Some(rec) = rec {
                rec.each(|s| digitus::report::record_trial(s, &r))?;
            }
            let mut line = serde_json::to_string(&r)?;
            line.push('\n');
            {
                let mut f = file
                    .lock()
                    .map_err(|_| anyhow!("trials file lock poisoned"))?;
                f.write_all(line.as_bytes())?;
                f.flush()?;
            }
            bar.inc(1);
            Ok(r)
        })
        .collect()
}

/// One study in `dir`.
fn study(
    s: &Scenario,
    dir: &Path,
    mode: Mode,
    shard: Option<(u64, u64)>,
    resume: bool,
    external: Option<&ExternalReconstructor>,
    recording: &RecordingArgs,
) -> Result<StudySummary, Failure> {
    let header = StudyHeader {
        scenario: s.clone(),
        mode: mode.clone(),
        shard,
        reconstructor: external.map(|e| e.argv.join(" ")),
    };
    let trials_path = dir.join("trials.jsonl");
    if resume {
        let old = read_header(dir).map_err(input)?;
        // A fixed-size study may be resumed with more (or fewer) trials: trial i is the same
        // trial in both.
        let same = match (&old.mode, &header.mode) {
            (Mode::Fixed { .. }, Mode::Fixed { .. }) => {
                old.scenario == header.scenario
                    && old.shard == header.shard
                    && old.reconstructor == header.reconstructor
            }
            _ => old == header,
        };
        if !same {
            return Err(input(anyhow!(
                "{}: holds a study of another scenario, mode or shard; resume it with the same \
                 scenario and options, or choose another --out",
                header_path(dir).display()
            )));
        }
        let json = serde_json::to_vec_pretty(&header).map_err(other)?;
        write_atomic(&header_path(dir), &json).map_err(other)?;
    } else {
        if std::fs::metadata(&trials_path).is_ok_and(|m| m.len() > 0) {
            return Err(input(anyhow!(
                "{}: a study is already there; pass --resume to continue it, or choose another --out",
                trials_path.display()
            )));
        }
        let json = serde_json::to_vec_pretty(&header).map_err(other)?;
        write_atomic(&header_path(dir), &json).map_err(other)?;
    }
    let mut records = read_records(&trials_path).map_err(input)?;
    records.sort_by_key(|r| r.trial);
    records.dedup_by_key(|r| r.trial);
    if let Mode::Fixed { trials } = mode {
        records.retain(|r| r.trial < trials as u64);
    }
    let rec = Recording::start(
        recording,
        dir,
        &format!("{} Monte-Carlo", s.name),
        digitus::report::study_blueprint(),
    )?;
    if let Some(rec) = &rec {
        // A resumed study's recording holds every trial, the earlier ones too.
        for r in &records {
            rec.each(|s| digitus::report::record_trial(s, r))
                .map_err(|e| other(anyhow!(e)))?;
        }
    }
    let file = Mutex::new(
        OpenOptions::new()
            .create(true)
            .append(true)
            .open(&trials_path)
            .with_context(|| format!("opening {}", trials_path.display()))
            .map_err(other)?,
    );
    let nominal = nominal_truth(s).map_err(|e| other(anyhow!(e)))?;
    let in_shard = |i: &u64| shard.is_none_or(|(k, n)| i % n == k - 1);
    let done =
        |records: &[TrialRecord], i: u64| records.binary_search_by_key(&i, |r| r.trial).is_ok();
    let bar = |n: u64| {
        let b = indicatif::ProgressBar::new(n);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} {bar:40} {pos}/{len} trials, {elapsed} (eta {eta})",
            )
            .expect("progress template"),
        );
        b.set_message(s.name.clone());
        b
    };
    let mut adaptive = None;
    match mode {
        Mode::Fixed { trials } => {
            let pending: Vec<u64> = (0..trials as u64)
                .filter(in_shard)
                .filter(|&i| !done(&records, i))
                .collect();
            let b = bar(pending.len() as u64);
            let new = run_batch(s, &nominal, external, pending, &file, &b, rec.as_ref())
                .map_err(other)?;
            b.finish_and_clear();
            records.extend(new);
        }
        Mode::Adaptive {
            batch,
            max_trials,
            ndig,
        } => {
            let b = bar(max_trials as u64);
            b.set_position(records.len() as u64);
            loop {
                records.sort_by_key(|r| r.trial);
                let complete = records.len() / batch * batch;
                let report = adaptive_check(&records[..complete], batch, ndig);
                let at_limit = complete >= max_trials;
                if report.stable || at_limit {
                    let mut report = report;
                    report.stopped_at_limit = !report.stable;
                    records.truncate(complete);
                    adaptive = Some(report);
                    break;
                }
                let next: Vec<u64> = (complete as u64..(complete + batch) as u64)
                    .filter(|&i| !done(&records, i))
                    .collect();
                let new = run_batch(s, &nominal, external, next, &file, &b, rec.as_ref())
                    .map_err(other)?;
                records.extend(new);
            }
            b.finish_and_clear();
        }
    }
    let mut summary = summarize(s, &records);
    summary.adaptive = adaptive;
    let json = serde_json::to_vec_pretty(&summary).map_err(other)?;
    write_atomic(&dir.join("summary.json"), &json).map_err(other)?;
    if let Some(rec) = rec {
        rec.each(|s| digitus::report::record_study_summary(s, &summary))
            .map_err(|e| other(anyhow!(e)))?;
        rec.finish()?;
    }
    Ok(summary)
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, Failure> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(other)
}

fn cell(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.4}")).unwrap_or_else(|| "–".into())
}

fn table(summary: &StudySummary) -> String {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED).set_header(vec![
        "source",
        "phalanx",
        "RMS °",
        "RMS 95 % CI °",
        "mean °",
        "std dev °",
        "2.5–97.5 % °",
        "CRLB °",
    ]);
    let sources = [
        ("laser", &summary.error_deg.laser),
        ("white_light", &summary.error_deg.white_light),
        ("inclinometer", &summary.error_deg.inclinometer),
    ];
    for (i, (name, e)) in sources.iter().enumerate() {
        for (j, d) in e.to_array().iter().enumerate() {
            let crlb = if i == 0 {
                summary.cramer_rao.laser.to_array()[j].map(|c| c.bound_deg)
            } else {
                None
            };
            let mut row = vec![name.to_string(), ["proximal", "medial", "distal"][j].into()];
            match d {
                Some(d) => row.extend([
                    format!("{:.4}", d.rms),
                    format!("{:.4}–{:.4}", d.rms_ci95[0], d.rms_ci95[1]),
                    format!("{:+.4}", d.mean),
                    format!("{:.4}", d.std_dev),
                    format!("{:+.3} … {:+.3}", d.p2_5, d.p97_5),
                ]),
                None => row.extend(std::iter::repeat_n("–".to_string(), 5)),
            }
            row.push(cell(crlb));
            t.add_row(row);
        }
    }
    let fig11 = |d: &digitus::score::PerPhalanx<Option<digitus::study::Distribution>>| {
        d.to_array()
            .map(|d| {
                d.map(|d| format!("{:.2} ({:.2}–{:.2})", d.median, d.p2_5, d.p97_5))
                    .unwrap_or_else(|| "–".into())
            })
            .join(" / ")
    };
    format!(
        "{} — seed {}, {} trials ({} failed)\n{t}\nFig. 11 std dev mean, median (95 %): {}\nFig. 11 std dev peak, median (95 %): {}\nruns reproducing Fig. 11 and Table 1: {:.0} %",
        summary.scenario,
        summary.seed,
        summary.trials,
        summary.failed_trials,
        fig11(&summary.std_dev_mean_deg),
        fig11(&summary.std_dev_peak_deg),
        summary.reproduction_fraction * 100.0
    )
}

pub(crate) fn run(a: MonteCarloArgs) -> Result<(), Failure> {
    let s = digitus::scenario::load_file(&a.scenario)?;
    if a.shard.is_some() && a.adaptive {
        return Err(input(anyhow!(
            "--shard needs a fixed number of trials: an adaptive study decides batch by batch"
        )));
    }
    let mc = &s.montecarlo;
    let mode = if a.adaptive {
        Mode::Adaptive {
            batch: mc.batch,
            max_trials: mc.max_trials,
            ndig: a.ndig.unwrap_or(mc.ndig),
        }
    } else {
        let trials = a.trials.unwrap_or(mc.trials);
        if trials < 2 {
            return Err(input(anyhow!(
                "--trials: expected at least 2, found {trials}"
            )));
        }
        Mode::Fixed { trials }
    };
    if let Some(n) = a.ndig
        && !(1..=6).contains(&n)
    {
        return Err(input(anyhow!("--ndig: expected 1 to 6, found {n}")));
    }
    let dir = a
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(&s.name).join("montecarlo"));
    let pool = pool(a.threads)?;
    let grid = grid_points(&s);
    let external = super::external(a.reconstructor.as_deref(), &s)?;
    pool.install(|| {
        if grid.is_empty() {
            let summary = study(&s, &dir, mode, a.shard, a.resume, external.as_ref(), &a.recording)?;
            outln!("{}\nwrote {}", table(&summary), dir.join("summary.json").display());
            return Ok(());
        }
        let mut done = Vec::new();
        for p in &grid {
            let sub = p.scenario(&s).map_err(input)?;
            let sub_dir = dir.join("grid").join(format!("{:03}", p.index));
            let summary = study(
                &sub,
                &sub_dir,
                mode.clone(),
                a.shard,
                a.resume,
                external.as_ref(),
                &a.recording,
            )?;
            let label: Vec<String> = p.values.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            outln!("{}: {}\n{}", sub_dir.display(), label.join(", "), table(&summary));
            done.push((p.clone(), summary));
        }
        let json = serde_json::to_vec_pretty(&serde_json::json!({
            "scenario": s.name,
            "seed": s.seed,
            "points": done.iter().map(|(p, st)| serde_json::json!({
                "index": p.index,
                "values": p.values.iter().map(|(k, v)| (k.clone(), *v)).collect::<std::collections::BTreeMap<_, _>>(),
                "dir": format!("grid/{:03}", p.index),
                "error_deg": st.error_deg,
            })).collect::<Vec<_>>(),
        }))
        .map_err(other)?;
        write_atomic(&dir.join("sensitivity.json"), &json).map_err(other)?;
        for key in s.montecarlo.sweep.iter().map(|p| &p.key) {
            let points: Vec<(f64, &StudySummary)> = done
                .iter()
                .filter_map(|(p, st)| p.values.iter().find(|(k, _)| k == key).map(|(_, v)| (*v, st)))
                .collect();
            let fig = digitus::report::sensitivity(key, &points).map_err(|e| other(anyhow!(e)))?;
            write_atomic(&dir.join("plots").join(&fig.file_name), fig.svg.as_bytes()).map_err(other)?;
        }
        outln!("wrote {} and {}", dir.join("sensitivity.json").display(), dir.join("plots").display());
        Ok(())
    })
}

/// `digitus merge DIR… --out DIR`: the shards' trials as one study.
pub(crate) fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), Failure> {
    let mut header: Option<StudyHeader> = None;
    let mut records: Vec<TrialRecord> = Vec::new();
    for d in dirs {
        let h = read_header(d).map_err(input)?;
        if let Some(first) = &header {
            if first.scenario != h.scenario
                || first.mode != h.mode
                || first.reconstructor != h.reconstructor
            {
                return Err(input(anyhow!(
                    "{}: a study of another scenario or mode than {}",
                    header_path(d).display(),
                    header_path(&dirs[0]).display()
                )));
            }
        } else {
            header = Some(h);
        }
        records.extend(read_records(&d.join("trials.jsonl")).map_err(input)?);
    }
    let Some(mut header) = header else {
        return Err(input(anyhow!("merge: expected at least one study folder")));
    };
    records.sort_by_key(|r| r.trial);
    for w in records.windows(2) {
        if w[0].trial == w[1].trial && w[0] != w[1] {
            return Err(input(anyhow!(
                "trial {} differs between two of the folders: they are not shards of one study",
                w[0].trial
            )));
        }
    }
    records.dedup_by_key(|r| r.trial);
    header.shard = None;
    let mut lines = String::new();
    for r in &records {
        lines.push_str(&serde_json::to_string(r).map_err(other)?);
        lines.push('\n');
    }
    write_atomic(
        &header_path(out),
        &serde_json::to_vec_pretty(&header).map_err(other)?,
    )
    .map_err(other)?;
    write_atomic(&out.join("trials.jsonl"), lines.as_bytes()).map_err(other)?;
    let summary = summarize(&header.scenario, &records);
    write_atomic(
        &out.join("summary.json"),
        &serde_json::to_vec_pretty(&summary).map_err(other)?,
    )
    .map_err(other)?;
    outln!(
        "{}\nwrote {}",
        table(&summary),
        out.join("summary.json").display()
    );
    Ok(())
}
