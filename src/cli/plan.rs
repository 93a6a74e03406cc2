//! `digitus plan SCENARIO --shards N [--trials T | --adaptive] [--threads K] --out DIR`: what a
//! scheduler needs to run a study on many machines (docs/cluster.md): `DIR/plan.json`,
//! `shards.txt` (one shard's command a line), `slurm.sh` (a job array), `github-actions.yml`
//! (a job matrix and the merge) and `merge.sh`.

use std::path::Path;

use anyhow::anyhow;

use digitus::study::ClusterPlan;

use super::{Failure, write_atomic};

/// The most shards a plan may have (a Slurm array's usual limit is far below).
const MAX_SHARDS: u64 = 100_000;

/// What `plan` was asked for.
pub(crate) struct PlanArgs<'a> {
    pub scenario: &'a Path,
    pub shards: u64,
    pub trials: Option<usize>,
    pub adaptive: bool,
    pub threads: usize,
    /// Plan an error budget of these terms (every one if empty) instead of a study.
    pub budget: Option<Vec<String>>,
    pub out: &'a Path,
}

pub(crate) fn run(a: PlanArgs) -> Result<(), Failure> {
    let _lock = super::output::lock_folder(a.out).map_err(Failure::Input)?;
    let s = digitus::scenario::load_file(a.scenario)?;
    if !(1..=MAX_SHARDS).contains(&a.shards) {
        return Err(Failure::Input(anyhow!(
            "--shards: expected 1 to {MAX_SHARDS}, found {}",
            a.shards
        )));
    }
    super::check_threads(Some(a.threads))?;
    if a.adaptive && a.budget.is_some() {
        return Err(Failure::Input(anyhow!(
            "--budget needs a fixed number of trials an arm, not --adaptive"
        )));
    }
    let plan = if a.adaptive {
        ClusterPlan::adaptive(&s, a.scenario, a.out, a.shards, a.threads)
    } else {
        let trials = a.trials.unwrap_or(s.montecarlo.trials);
        let most = digitus::scenario::MAX_TRIALS;
        if !(2..=most).contains(&trials) {
            return Err(Failure::Input(anyhow!(
                "--trials: expected 2 to {most}, found {trials}"
            )));
        }
        if (trials as u64) < a.shards {
            return Err(Failure::Input(anyhow!(
                "--shards: {} shards of {trials} trials would leave some empty",
                a.shards
            )));
        }
        match a.budget {
            Some(names) => {
                let names = if names.is_empty() {
                    digitus::run::Influence::ALL
                        .iter()
                        .map(|t| t.name().to_string())
                        .collect()
                } else {
                    for n in &names {
                        if digitus::run::Influence::parse(n).is_none() {
                            return Err(Failure::Input(anyhow!(
                                "--budget: no influence factor `{n}`"
                            )));
                        }
                    }
                    names
                };
                ClusterPlan::budget(&s, a.scenario, a.out, a.shards, trials, a.threads, names)
            }
            None => ClusterPlan::fixed(&s, a.scenario, a.out, a.shards, trials, a.threads),
        }
    };
    write_plan(&plan)?;
    outln!(
        "study {}: {} trials in {} shards; wrote {} (plan.json, shards.txt, slurm.sh, github-actions.yml, merge.sh)",
        plan.fingerprint,
        plan.trials,
        plan.shards,
        plan.dir.display()
    );
    Ok(())
}

/// Writes `plan` and the scheduler files into its folder.
pub(crate) fn write_plan(plan: &ClusterPlan) -> Result<(), Failure> {
    let files = [
        (
            "plan.json",
            serde_json::to_string_pretty(plan).map_err(|e| Failure::Other(e.into()))? + "\n",
        ),
        ("shards.txt", plan.shard_commands()),
        ("slurm.sh", plan.slurm()),
        ("github-actions.yml", plan.github_actions()),
        (
            "merge.sh",
            format!("#!/bin/sh\nset -eu\n{}", plan.merge_command()),
        ),
    ];
    for (name, text) in files {
        write_atomic(&plan.dir.join(name), text.as_bytes()).map_err(Failure::Other)?;
    }
    Ok(())
}

/// Reads a `plan.json` written by `plan` (or by `merge` for the next wave).
pub(crate) fn read_plan(path: &Path) -> Result<ClusterPlan, Failure> {
    let bytes = digitus::input::read(path, digitus::input::DOCUMENT)
        .map_err(|e| Failure::Input(anyhow!("{}: cannot read: {e}", path.display())))?;
    serde_json::from_slice(&bytes).map_err(|e| {
        Failure::Input(anyhow!(
            "{}: expected a digitus plan (`digitus plan`): {e}",
            path.display()
        ))
    })
}
