//! `digitus budget SCENARIO [--trials N] [--terms a,b,…] [--threads N] [--shard K/N] [--resume]
//! [--out DIR]`: where each degree of error comes from — the influence factors' arms as
//! Monte-Carlo studies with common random numbers — as `DIR/budget.json`, a table, a
//! stacked-bar figure per source (`DIR/plots/budget_<source>.svg`) and a recording
//! (`DIR/recording.rrd`).

use std::path::PathBuf;

use anyhow::anyhow;
use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};

use digitus::run::{Influence, budget_arms, budget_of, budget_terms};
use digitus::study::{Budget, BudgetStudy, Shard, StudyMode, StudyPlan};
use digitus::{Phalanx, Source};

use super::{Failure, write_atomic};

/// What `budget` was asked for.
#[derive(clap::Args, Debug)]
pub(crate) struct BudgetArgs {
    scenario: PathBuf,
    /// Trials of each arm.
    #[arg(long, default_value_t = 20)]
    trials: usize,
    /// The terms to budget, comma-separated (default: every one; `digitus budget --help`
    /// lists them in its table).
    #[arg(long, value_delimiter = ',')]
    terms: Vec<String>,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only shard K of N of every arm (trials with index ≡ K − 1 mod N); join the shards
    /// with `digitus merge`.
    #[arg(long, value_parser = super::montecarlo::parse_shard)]
    shard: Option<Shard>,
    /// Continue the budget in --out from its arms' trials.jsonl.
    #[arg(long)]
    resume: bool,
    /// Output folder (default: out/<scenario name>/budget/).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    recording: super::recording::RecordingArgs,
}

pub(crate) fn run(a: BudgetArgs) -> Result<(), Failure> {
    let s = digitus::scenario::load_file(&a.scenario)?;
    let terms: Vec<Influence> = if a.terms.is_empty() {
        Influence::ALL.to_vec()
    } else {
        a.terms
            .iter()
            .map(|n| {
                Influence::parse(n).ok_or_else(|| {
                    let known: Vec<&str> = Influence::ALL.iter().map(|t| t.name()).collect();
                    Failure::Input(anyhow!(
                        "--terms: no influence factor `{n}`; expected some of {}",
                        known.join(", ")
                    ))
                })
            })
            .collect::<Result<_, _>>()?
    };
    let most = digitus::scenario::MAX_TRIALS;
    if !(2..=most).contains(&a.trials) {
        return Err(Failure::Input(anyhow!(
            "--trials: expected 2 to {most}, found {}",
            a.trials
        )));
    }
    super::check_threads(a.threads)?;
    let dir = a
        .out
        .unwrap_or_else(|| super::output::default_out(&s.name).join("budget"));
    let _lock = super::output::lock_folder(&dir).map_err(Failure::Input)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .map_err(|e| Failure::Other(e.into()))?;
    let terms = budget_terms(&terms);
    let plan = StudyPlan {
        mode: StudyMode::Fixed { trials: a.trials },
        shard: a.shard,
    };
    let arms = budget_arms(&s, &terms);
    let header = BudgetStudy {
        terms: terms.iter().map(|t| t.name().to_string()).collect(),
        trials_per_arm: a.trials,
        shard: a.shard,
        arms: arms.iter().map(|(n, _)| n.clone()).collect(),
    };
    let json = serde_json::to_vec_pretty(&header).map_err(|e| Failure::Other(e.into()))?;
    write_atomic(&dir.join(STUDY), &json).map_err(Failure::Other)?;
    let quiet = super::recording::RecordingArgs {
        spawn: false,
        connect: None,
        no_rrd: true,
    };
    let mut studies = Vec::with_capacity(arms.len());
    for (name, arm) in &arms {
        let arm_dir = dir.join("arms").join(name);
        studies.push(
            pool.install(|| {
                super::montecarlo::study(arm, &arm_dir, &plan, a.resume, None, &quiet)
            })?,
        );
    }
    if let Some(Shard(k, n)) = a.shard {
        outln!(
            "shard {k}/{n} of the budget ({} arms of {} trials) in {}; join the shards with `digitus merge`",
            arms.len(),
            a.trials,
            dir.display()
        );
        return Ok(());
    }
    write_budget(&budget_of(&terms, &studies, a.trials), &dir, &a.recording)
}

/// The folder's `budget-study.json`.
pub(crate) const STUDY: &str = "budget-study.json";

/// Writes `DIR/budget.json`, its figures and its recording, and prints the table.
pub(crate) fn write_budget(
    budget: &Budget,
    dir: &std::path::Path,
    recording: &super::recording::RecordingArgs,
) -> Result<(), Failure> {
    let other = |e: anyhow::Error| Failure::Other(e);
    let json = serde_json::to_vec_pretty(budget).map_err(|e| other(e.into()))?;
    let file = dir.join("budget.json");
    write_atomic(&file, &json).map_err(other)?;
    for fig in digitus::report::budget_figures(budget).map_err(|e| other(anyhow!(e)))? {
        write_atomic(&dir.join("plots").join(&fig.file_name), fig.svg.as_bytes()).map_err(other)?;
    }
    let rec = super::recording::Recording::start(
        recording,
        dir,
        &format!("{} budget", budget.scenario),
        digitus::report::budget_blueprint(),
    )?;
    if let Some(rec) = rec {
        rec.each(|s| digitus::report::record_budget(s, budget))
            .map_err(|e| other(anyhow!(e)))?;
        rec.finish()?;
    }
    outln!(
        "{}\nwrote {} and plots/budget_<source>.svg",
        table(budget),
        file.display()
    );
    Ok(())
}

/// `digitus merge` of budget folders: each arm's shards merged as a study's are (refused
/// unless every shard, once and whole), then the budget of the merged arms.
pub(crate) fn merge(dirs: &[PathBuf], out: &std::path::Path) -> Result<(), Failure> {
    let mut header: Option<BudgetStudy> = None;
    for d in dirs {
        let p = d.join(STUDY);
        let bytes = digitus::input::read(&p, digitus::input::DOCUMENT)
            .map_err(|e| Failure::Input(anyhow!("{}: cannot read: {e}", p.display())))?;
        let h: BudgetStudy = serde_json::from_slice(&bytes).map_err(|e| {
            Failure::Input(anyhow!(
                "{}: expected a digitus budget header: {e}",
                p.display()
            ))
        })?;
        if let Some(first) = &header
            && (first.terms != h.terms || first.trials_per_arm != h.trials_per_arm)
        {
            return Err(Failure::Input(anyhow!(
                "{}: a shard of another budget (terms {:?}, {} trials an arm) than {} ({:?}, {})",
                p.display(),
                h.terms,
                h.trials_per_arm,
                dirs[0].join(STUDY).display(),
                first.terms,
                first.trials_per_arm
            )));
        }
        header.get_or_insert(h);
    }
    let Some(header) = header else {
        return Err(Failure::Input(anyhow!(
            "merge: expected at least one folder"
        )));
    };
    let terms: Vec<Influence> = header
        .terms
        .iter()
        .map(|n| {
            Influence::parse(n).ok_or_else(|| {
                Failure::Input(anyhow!(
                    "{}: no influence factor `{n}`",
                    dirs[0].join(STUDY).display()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let mut studies = Vec::with_capacity(header.arms.len());
    for arm in &header.arms {
        let arm_dirs: Vec<PathBuf> = dirs.iter().map(|d| d.join("arms").join(arm)).collect();
        studies.push(super::montecarlo::merge_study(
            &arm_dirs,
            &out.join("arms").join(arm),
        )?);
    }
    let whole = BudgetStudy {
        shard: None,
        ..header.clone()
    };
    let json = serde_json::to_vec_pretty(&whole).map_err(|e| Failure::Other(e.into()))?;
    write_atomic(&out.join(STUDY), &json).map_err(Failure::Other)?;
    write_budget(
        &budget_of(&terms, &studies, header.trials_per_arm),
        out,
        &super::recording::RecordingArgs::default(),
    )
}

fn table(b: &Budget) -> String {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header([
        "source",
        "phalanx",
        "arm",
        "bias °",
        "std dev °",
        "RMS °",
        "RMS 95 % °",
        "share",
    ]);
    let f = |x: f64| format!("{x:+.4}");
    for src in Source::ALL {
        for p in Phalanx::ALL {
            let Some(pb) = &b.error_deg[src][p] else {
                continue;
            };
            let mut row = |arm: &str, e: &digitus::study::ArmError, share: String| {
                t.add_row([
                    src.to_string(),
                    p.to_string(),
                    arm.to_string(),
                    f(e.bias_deg),
                    format!("{:.4}", e.std_dev_deg),
                    format!("{:.4}", e.rms_deg),
                    format!("{:.4}–{:.4}", e.rms_ci95_deg[0], e.rms_ci95_deg[1]),
                    share,
                ]);
            };
            row("all on", &pb.all_on, "100 %".into());
            for tb in &pb.terms {
                row(
                    &format!("{} alone", tb.term),
                    &tb.alone,
                    format!("{:.0} %", 100.0 * tb.share),
                );
            }
            row("all off", &pb.all_off, "floor".into());
        }
    }
    let declared: Vec<String> = b
        .not_modelled
        .iter()
        .map(|d| format!("- {}: {}", d.factor, d.why))
        .collect();
    format!(
        "{} — seed {}, {} trials an arm, {} terms\n{t}\nshare: the term alone's mean square above the all-off floor, of the all-on one's\nnot modelled:\n{}",
        b.scenario,
        b.seed,
        b.trials_per_arm,
        b.terms.len(),
        declared.join("\n")
    )
}
