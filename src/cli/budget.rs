//! `digitus budget SCENARIO [--trials N] [--terms a,b,…] [--threads N] [--out DIR]`: where each
//! degree of error comes from — the influence factors' arms as Monte-Carlo studies with common
//! random numbers — as `DIR/budget.json` and a table.

use std::path::PathBuf;

use anyhow::anyhow;
use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};

use digitus::run::{Influence, Run};
use digitus::study::Budget;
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
    /// Output folder (default: out/<scenario name>/budget/).
    #[arg(long)]
    out: Option<PathBuf>,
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
    let budget = pool
        .install(|| Run::new(&s).budget(&terms, a.trials))
        .map_err(|e| Failure::Other(e.into()))?;
    let json = serde_json::to_vec_pretty(&budget).map_err(|e| Failure::Other(e.into()))?;
    let file = dir.join("budget.json");
    write_atomic(&file, &json).map_err(Failure::Other)?;
    outln!("{}\nwrote {}", table(&budget), file.display());
    Ok(())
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
