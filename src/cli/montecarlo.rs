//! `digitus montecarlo` and `digitus merge`: Monte-Carlo studies on disk.
//!
//! A study folder holds `study.json` (the scenario and the study's settings), `trials.jsonl`
//! (one line per finished trial, appended as soon as it finishes, in completion order) and
//! `summary.json` (written atomically at the end, from the records in trial order). With
//! `[[montecarlo.sweep]]` the folder holds one such study per grid point under `grid/NNN/`,
//! and `sensitivity.json` with `plots/sensitivity_<key>.svg`.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};
use serde::Serialize;

use digitus::run::{ExternalReconstructor, Run};
use digitus::scenario::Scenario;
use digitus::study::{
    JsonlSink, Shard, ShardFolder, StudyError, StudyHeader, StudyMode, StudyPlan, StudySummary,
    TrialRecord, TrialSink, adaptive_check, grid_points, header_path, merge_shards, read_header,
    read_records, records_jsonl, trials_path,
};
use digitus::{Phalanx, Source};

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
    shard: Option<Shard>,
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

pub(crate) fn parse_shard(s: &str) -> Result<Shard, String> {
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
    Shard::new(k, n).ok_or_else(|| format!("expected 1 ≤ K ≤ N, found {k}/{n}"))
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

fn other(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Other(e.into())
}

fn study_error(e: StudyError) -> Failure {
    match e {
        StudyError::Folder(_) => input(e),
        _ => other(e),
    }
}

/// The study's sink: each finished trial into the recording first (a study interrupted in
/// between has the trial in its recording and runs it again on --resume), then appended to
/// trials.jsonl, then counted on the progress bar.
struct FolderSink<'a> {
    file: JsonlSink,
    bar: indicatif::ProgressBar,
    recording: Option<&'a Recording>,
}

impl TrialSink for FolderSink<'_> {
    fn record(&self, r: &TrialRecord) -> Result<(), StudyError> {
        if let Some(rec) = self.recording {
            rec.each(|s| digitus::report::record_trial(s, r))
                .map_err(|e| StudyError::Sink(format!("recording: {e:#}")))?;
        }
        self.file.record(r)?;
        self.bar.inc(1);
        Ok(())
    }
}

/// One study in `dir`.
pub(crate) fn study(
    s: &Scenario,
    dir: &Path,
    plan: &StudyPlan,
    resume: bool,
    external: Option<&ExternalReconstructor>,
    recording: &RecordingArgs,
) -> Result<StudySummary, Failure> {
    let header = StudyHeader::new(
        s.clone(),
        plan.mode.clone(),
        plan.shard,
        external.map(|e| e.argv.join(" ")),
    );
    let trials = trials_path(dir);
    if resume {
        let old = read_header(dir).map_err(study_error)?;
        if !header.resumes(&old) {
            return Err(input(anyhow!(
                "{}: holds a study of another scenario, mode or shard; resume it with the same \
                 scenario and options, or choose another --out",
                header_path(dir).display()
            )));
        }
    } else if std::fs::metadata(&trials).is_ok_and(|m| m.len() > 0) {
        return Err(input(anyhow!(
            "{}: a study is already there; pass --resume to continue it, or choose another --out",
            trials.display()
        )));
    }
    let mut prior = read_records(&trials).map_err(study_error)?;
    belong(&prior, s, &trials)?;
    let json = serde_json::to_vec_pretty(&header).map_err(other)?;
    write_atomic(&header_path(dir), &json).map_err(other)?;
    prior.sort_by_key(|r| r.trial);
    prior.dedup_by_key(|r| r.trial);
    if let StudyMode::Fixed { trials } = plan.mode {
        prior.retain(|r| r.trial < trials as u64);
    }
    let rec = Recording::start(
        recording,
        dir,
        &format!("{} Monte-Carlo", s.name),
        digitus::report::study_blueprint(),
    )?;
    if let Some(rec) = &rec {
        // A resumed study's recording holds every trial, the earlier ones too.
        for r in &prior {
            rec.each(|s| digitus::report::record_trial(s, r))
                .map_err(|e| other(anyhow!(e)))?;
        }
    }
    let bar = indicatif::ProgressBar::new(match plan.mode {
        StudyMode::Fixed { trials } => (0..trials as u64)
            .filter(|&i| plan.shard.is_none_or(|sh| sh.contains(i)))
            .filter(|i| prior.binary_search_by_key(i, |r| r.trial).is_err())
            .count() as u64,
        StudyMode::Adaptive { max_trials, .. } => max_trials as u64,
    });
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} {bar:40} {pos}/{len} trials, {elapsed} (eta {eta})",
        )
        .expect("progress template"),
    );
    bar.set_message(s.name.clone());
    if let StudyMode::Adaptive { .. } = plan.mode {
        bar.set_position(prior.len() as u64);
    }
    let sink = FolderSink {
        file: JsonlSink::append(&trials).map_err(study_error)?,
        bar,
        recording: rec.as_ref(),
    };
    let mut run = Run::new(s);
    if let Some(ext) = external {
        run = run.reconstructor(ext);
    }
    let summary = run.study(plan, prior, &sink).map_err(|e| match e {
        digitus::run::RunError::Study(e) => study_error(e),
        e => other(e),
    })?;
    sink.bar.finish_and_clear();
    let json = serde_json::to_vec_pretty(&summary).map_err(other)?;
    write_atomic(&dir.join("summary.json"), &json).map_err(other)?;
    if let Some(rec) = rec {
        rec.each(|s| digitus::report::record_study_summary(s, &summary))
            .map_err(|e| other(anyhow!(e)))?;
        rec.finish()?;
    }
    Ok(summary)
}

/// Refuses records that are not this study's: each trial's seed must be the one the scenario's
/// seed gives its index, and each source's errors and the laser's point counts must have one
/// entry per pose of the sweep. `records` are the file's lines, in order (`read_records`).
fn belong(records: &[TrialRecord], s: &Scenario, file: &Path) -> Result<(), Failure> {
    let poses = s.sweep.motor_angles_deg().len();
    for (i, r) in records.iter().enumerate() {
        let why = if r.seed != digitus::study::trial_seed(s.seed, r.trial) {
            Some("its seed is not the one the scenario's seed gives it".to_string())
        } else {
            r.shape_fault(poses)
        };
        if let Some(why) = why {
            return Err(input(anyhow!(
                "{}:{}: trial {} is not a trial of this study ({why}); refusing to go on from it",
                file.display(),
                i + 1,
                r.trial,
            )));
        }
    }
    Ok(())
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, Failure> {
    super::check_threads(threads)?;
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
        "CRLB, all round °",
        "CRLB, fit's points °",
        "CRLB, every point °",
        "efficiency",
    ]);
    for (source, e) in summary.error_deg.iter() {
        for (p, d) in e.iter() {
            let crlb = match source {
                Source::Laser => summary.cramer_rao.laser[p].map(|c| c.bound_deg),
                _ => None,
            };
            let jacobian = summary
                .cramer_rao
                .jacobian
                .as_ref()
                .and_then(|j| j[source][p]);
            let mut row = vec![source.to_string(), p.to_string()];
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
            row.push(cell(jacobian.map(|j| j.bound_deg)));
            row.push(cell(jacobian.and_then(|j| j.cloud_bound_deg)));
            row.push(
                jacobian
                    .map(|j| format!("{:.2}", j.efficiency))
                    .unwrap_or_else(|| "–".into()),
            );
            t.add_row(row);
        }
    }
    let fig11 = |d: &digitus::PerPhalanx<Option<digitus::study::Distribution>>| {
        Phalanx::ALL
            .map(|p| {
                d[p].map(|d| format!("{:.2} ({:.2}–{:.2})", d.median, d.p2_5, d.p97_5))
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
        StudyMode::Adaptive {
            batch: mc.batch,
            max_trials: mc.max_trials,
            ndig: a.ndig.unwrap_or(mc.ndig),
        }
    } else {
        let trials = a.trials.unwrap_or(mc.trials);
        let most = digitus::scenario::MAX_TRIALS;
        if !(2..=most).contains(&trials) {
            return Err(input(anyhow!(
                "--trials: expected 2 to {most}, found {trials}"
            )));
        }
        StudyMode::Fixed { trials }
    };
    let plan = StudyPlan {
        mode,
        shard: a.shard,
    };
    if let Some(n) = a.ndig
        && !(1..=6).contains(&n)
    {
        return Err(input(anyhow!("--ndig: expected 1 to 6, found {n}")));
    }
    let dir = a
        .out
        .unwrap_or_else(|| super::output::default_out(&s.name).join("montecarlo"));
    let pool = pool(a.threads)?;
    let _lock = super::output::lock_folder(&dir).map_err(input)?;
    let grid = grid_points(&s);
    let external = super::external(a.reconstructor.as_deref(), &s)?;
    pool.install(|| {
        if grid.is_empty() {
            let summary = study(&s, &dir, &plan, a.resume, external.as_ref(), &a.recording)?;
            outln!(
                "{}\nwrote {}",
                table(&summary),
                dir.join("summary.json").display()
            );
            return Ok(());
        }
        let mut done = Vec::new();
        for p in &grid {
            let sub = p.scenario(&s).map_err(input)?;
            let sub_dir = dir.join("grid").join(format!("{:03}", p.index));
            let summary = study(
                &sub,
                &sub_dir,
                &plan,
                a.resume,
                external.as_ref(),
                &a.recording,
            )?;
            let label: Vec<String> = p.values.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            outln!(
                "{}: {}\n{}",
                sub_dir.display(),
                label.join(", "),
                table(&summary)
            );
            done.push((p.clone(), summary));
        }
        let doc = Sensitivity {
            scenario: s.name.clone(),
            seed: s.seed,
            points: done
                .iter()
                .map(|(p, st)| SensitivityPoint {
                    index: p.index,
                    values: p.values.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                    dir: format!("grid/{:03}", p.index),
                    error_deg: st.error_deg,
                })
                .collect(),
        };
        let json = digitus::exchange::to_sorted_json_pretty(&doc).into_bytes();
        write_atomic(&dir.join("sensitivity.json"), &json).map_err(other)?;
        for key in s.montecarlo.sweep.iter().map(|p| &p.key) {
            let points: Vec<(f64, &StudySummary)> = done
                .iter()
                .filter_map(|(p, st)| {
                    p.values
                        .iter()
                        .find(|(k, _)| k == key)
                        .map(|(_, v)| (*v, st))
                })
                .collect();
            let fig = digitus::report::sensitivity(key, &points).map_err(|e| other(anyhow!(e)))?;
            write_atomic(&dir.join("plots").join(&fig.file_name), fig.svg.as_bytes())
                .map_err(other)?;
        }
        outln!(
            "wrote {} and {}",
            dir.join("sensitivity.json").display(),
            dir.join("plots").display()
        );
        Ok(())
    })
}

/// `sensitivity.json`: a parameter sweep's grid points and their pooled errors.
#[derive(Serialize)]
struct Sensitivity {
    scenario: String,
    seed: u64,
    points: Vec<SensitivityPoint>,
}

#[derive(Serialize)]
struct SensitivityPoint {
    index: usize,
    values: std::collections::BTreeMap<String, f64>,
    dir: String,
    error_deg: digitus::PerSource<digitus::PerPhalanx<Option<digitus::study::Distribution>>>,
}

/// The study folders `dirs`, each read and its records checked.
fn read_folders(dirs: &[PathBuf]) -> Result<Vec<ShardFolder>, Failure> {
    let mut folders = Vec::with_capacity(dirs.len());
    for d in dirs {
        let header = read_header(d).map_err(study_error)?;
        let records = read_records(&trials_path(d)).map_err(study_error)?;
        belong(&records, &header.scenario, &trials_path(d))?;
        folders.push(ShardFolder {
            dir: d.clone(),
            header,
            records,
        });
    }
    Ok(folders)
}

/// The shards `dirs` of one study merged into `out` (study.json, trials.jsonl, summary.json),
/// or refused: its summary.
pub(crate) fn merge_study(dirs: &[PathBuf], out: &Path) -> Result<StudySummary, Failure> {
    let merged = merge_shards(read_folders(dirs)?).map_err(study_error)?;
    let (header, records) = (merged.header, merged.records);
    write_atomic(
        &header_path(out),
        &serde_json::to_vec_pretty(&header).map_err(other)?,
    )
    .map_err(other)?;
    write_atomic(&trials_path(out), records_jsonl(&records).as_bytes()).map_err(other)?;
    let summary = digitus::run::summarize_study(&header.scenario, &records);
    write_atomic(
        &out.join("summary.json"),
        &serde_json::to_vec_pretty(&summary).map_err(other)?,
    )
    .map_err(other)?;
    Ok(summary)
}

/// `digitus merge DIR… --out DIR [--plan PLAN]`: the shards' trials as one study, refused
/// unless they are every shard of one study, each once and whole. With the plan of an adaptive
/// study, says whether the results are stable, and if not writes the next wave into the plan's
/// folder.
pub(crate) fn merge(dirs: &[PathBuf], out: &Path, plan: Option<&Path>) -> Result<(), Failure> {
    let _lock = super::output::lock_folder(out).map_err(input)?;
    if dirs.iter().any(|d| d.join(super::budget::STUDY).exists()) {
        if plan.is_some() {
            return Err(input(anyhow!(
                "--plan: a budget's shards are merged without a plan"
            )));
        }
        return super::budget::merge(dirs, out);
    }
    let folders = read_folders(dirs)?;
    let plan = match plan {
        Some(p) => Some((p, super::plan::read_plan(p)?)),
        None => None,
    };
    if let Some((p, plan)) = &plan
        && let Some(f) = folders
            .iter()
            .find(|f| f.header.fingerprint != plan.fingerprint)
    {
        return Err(input(anyhow!(
            "{}: fingerprint {}, where the plan {} runs study {} ({} trials): a shard of another study or wave",
            f.dir.display(),
            f.header.fingerprint,
            p.display(),
            plan.fingerprint,
            plan.trials
        )));
    }
    let merged = merge_shards(folders).map_err(study_error)?;
    let (header, records) = (merged.header, merged.records);
    write_atomic(
        &header_path(out),
        &serde_json::to_vec_pretty(&header).map_err(other)?,
    )
    .map_err(other)?;
    write_atomic(&trials_path(out), records_jsonl(&records).as_bytes()).map_err(other)?;
    let mut summary = digitus::run::summarize_study(&header.scenario, &records);
    let mut next = None;
    if let Some((p, plan)) = &plan
        && let Some(w) = &plan.adaptive
    {
        let complete = records.len() / w.batch * w.batch;
        let mut report = adaptive_check(&records[..complete], w.batch, w.ndig);
        if !report.stable {
            match plan.next_wave(&header.scenario) {
                Some(n) => next = Some((p.to_path_buf(), n)),
                None => report.stopped_at_limit = true,
            }
        }
        summary.adaptive = Some(report);
    }
    write_atomic(
        &out.join("summary.json"),
        &serde_json::to_vec_pretty(&summary).map_err(other)?,
    )
    .map_err(other)?;
    if let Some(report) = &summary.adaptive {
        match &next {
            _ if report.stable => outln!(
                "stable to {} significant digits after {} trials",
                report.ndig,
                records.len()
            ),
            Some((p, n)) => {
                super::plan::write_plan(n)?;
                outln!(
                    "not yet stable after {} trials: wave {} ({} trials) written to {}; run its shards, then merge again",
                    records.len(),
                    n.adaptive.as_ref().map_or(0, |w| w.wave),
                    n.trials,
                    p.display()
                )
            }
            None => outln!(
                "not stable after {} trials, the scenario's max_trials: the study stops here",
                records.len()
            ),
        }
    }
    outln!(
        "{}\nwrote {}",
        table(&summary),
        out.join("summary.json").display()
    );
    Ok(())
}
