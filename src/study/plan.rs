//! A study planned for the schedulers users already have: the shard commands (one a line, for
//! `xargs -P` or any runner), a Slurm job-array script, a GitHub Actions job matrix, and the
//! merge — no scheduler of digitus's own. `plan.json` is the plan itself; an adaptive study
//! runs in waves of fixed-size shards, each wave resuming the last one's folders with more
//! trials, until `merge --plan` finds the results stable (JCGM 101 §7.9's batches, a wave of
//! them at a time).
//!
//! This module renders text; writing it is the caller's.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::driver::StudyMode;
use super::folder::StudyHeader;
use crate::scenario::Scenario;

/// Core seconds a trial, for the Slurm time limit: twice paper.toml's 2.2 s measured on the
/// development machine (docs/cluster.md), an assumption for an unknown cluster.
const SECONDS_A_TRIAL: f64 = 5.0;

/// An adaptive study's waves: each adds `wave_trials` trials (a whole number of batches per
/// shard) until the results are stable to `ndig` digits or `max_trials` are run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waves {
    pub batch: usize,
    pub ndig: u32,
    pub max_trials: usize,
    pub wave_trials: usize,
    /// The wave this plan runs, from 1.
    pub wave: u32,
}

/// `plan.json`: one study's shards and how to run them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClusterPlan {
    /// The scenario file, as the plan was given it (the shards' machines must see it there).
    pub scenario: PathBuf,
    /// The plan's folder: the shard folders are in it, and the merged study.
    pub dir: PathBuf,
    pub shards: u64,
    /// Trials of the study (of this wave, for an adaptive one).
    pub trials: usize,
    /// Worker threads of each shard.
    pub threads: usize,
    /// The fingerprint every shard's `study.json` will carry.
    pub fingerprint: String,
    pub adaptive: Option<Waves>,
    /// An error budget's terms, for a plan of `digitus budget` shards (every arm, the same
    /// trials): `trials` is then an arm's.
    #[serde(default)]
    pub budget: Option<Vec<String>>,
}

/// `s` quoted for a POSIX shell where it needs to be.
pub fn shell_quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:+,@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

impl ClusterPlan {
    /// A fixed study of `trials` trials of `s` (read from `scenario`) in `shards` shards.
    pub fn fixed(
        s: &Scenario,
        scenario: &Path,
        dir: &Path,
        shards: u64,
        trials: usize,
        threads: usize,
    ) -> ClusterPlan {
        ClusterPlan {
            scenario: scenario.to_path_buf(),
            dir: dir.to_path_buf(),
            shards,
            trials,
            threads,
            fingerprint: fingerprint(s, trials),
            adaptive: None,
            budget: None,
        }
    }

    /// An error budget of `terms` over `trials` trials an arm, every arm in `shards` shards.
    pub fn budget(
        s: &Scenario,
        scenario: &Path,
        dir: &Path,
        shards: u64,
        trials: usize,
        threads: usize,
        terms: Vec<String>,
    ) -> ClusterPlan {
        ClusterPlan {
            budget: Some(terms),
            ..ClusterPlan::fixed(s, scenario, dir, shards, trials, threads)
        }
    }

    /// The first wave of an adaptive study of `s`: `[montecarlo] batch` trials a shard (at
    /// least two batches in all, so that the first merge can judge stability).
    pub fn adaptive(
        s: &Scenario,
        scenario: &Path,
        dir: &Path,
        shards: u64,
        threads: usize,
    ) -> ClusterPlan {
        let batch = s.montecarlo.batch;
        let wave_trials = batch * shards.max(2) as usize;
        let mut plan = ClusterPlan::fixed(s, scenario, dir, shards, wave_trials, threads);
        plan.adaptive = Some(Waves {
            batch,
            ndig: s.montecarlo.ndig,
            max_trials: s.montecarlo.max_trials,
            wave_trials,
            wave: 1,
        });
        plan
    }

    /// The next wave of an adaptive plan (None for a fixed one, or at its trial limit).
    pub fn next_wave(&self, s: &Scenario) -> Option<ClusterPlan> {
        let w = self.adaptive.as_ref()?;
        if self.trials >= w.max_trials {
            return None;
        }
        let trials = (self.trials + w.wave_trials).min(w.max_trials);
        Some(ClusterPlan {
            trials,
            fingerprint: fingerprint(s, trials),
            adaptive: Some(Waves {
                wave: w.wave + 1,
                ..w.clone()
            }),
            ..self.clone()
        })
    }

    /// Shard `k`'s folder.
    pub fn shard_dir(&self, k: u64) -> PathBuf {
        self.dir.join(format!("shard-{k}-of-{}", self.shards))
    }

    /// Where `merge` writes the study.
    pub fn merged_dir(&self) -> PathBuf {
        self.dir.join("merged")
    }

    fn resumes(&self) -> bool {
        self.adaptive.as_ref().is_some_and(|w| w.wave > 1)
    }

    /// Shard `k`'s command line, `digitus` first; `shard` is how the command names the shard
    /// (its number, or a scheduler's variable).
    fn command(&self, k: &str, dir: &str) -> String {
        let (what, extra) = match &self.budget {
            Some(terms) => (
                "budget",
                format!(" --terms {}", shell_quote(&terms.join(","))),
            ),
            None => ("montecarlo", " --no-rrd".to_string()),
        };
        let mut c = format!(
            "digitus {what} {}{extra} --trials {} --shard {k}/{} --threads {} --out {dir}",
            shell_quote(&self.scenario.to_string_lossy()),
            self.trials,
            self.shards,
            self.threads,
        );
        if self.resumes() {
            c.push_str(" --resume");
        }
        c
    }

    /// One shard's command a line, for `xargs -P J -I CMD sh -c CMD < shards.txt`.
    pub fn shard_commands(&self) -> String {
        (1..=self.shards)
            .map(|k| {
                self.command(
                    &k.to_string(),
                    &shell_quote(&self.shard_dir(k).to_string_lossy()),
                ) + "\n"
            })
            .collect()
    }

    /// The merge, every shard by name.
    pub fn merge_command(&self) -> String {
        let dirs: Vec<String> = (1..=self.shards)
            .map(|k| shell_quote(&self.shard_dir(k).to_string_lossy()))
            .collect();
        let mut c = format!(
            "digitus merge {} --out {}",
            dirs.join(" "),
            shell_quote(&self.merged_dir().to_string_lossy())
        );
        if self.adaptive.is_some() {
            c.push_str(&format!(
                " --plan {}",
                shell_quote(&self.dir.join("plan.json").to_string_lossy())
            ));
        }
        c + "\n"
    }

    fn describe(&self) -> String {
        let wave = match &self.adaptive {
            Some(w) => format!(", adaptive wave {}", w.wave),
            None => String::new(),
        };
        format!(
            "digitus study {}: {}, {} trials in {} shards of {} thread{}{wave}",
            self.fingerprint,
            self.scenario.display(),
            self.trials,
            self.shards,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
        )
    }

    /// A Slurm job array, one shard a task (`sbatch slurm.sh`; then the merge, e.g.
    /// `sbatch --dependency=afterok:JOB merge.sh`).
    pub fn slurm(&self) -> String {
        let per_shard = self.trials.div_ceil(self.shards as usize);
        let seconds =
            (per_shard as f64 * SECONDS_A_TRIAL / self.threads as f64).ceil() as u64 + 600;
        let dir = shell_quote(&self.dir.to_string_lossy());
        let shard_dir = format!(
            "\"{}/shard-${{SLURM_ARRAY_TASK_ID}}-of-{}\"",
            self.dir.to_string_lossy().replace('"', "\\\""),
            self.shards
        );
        format!(
            "#!/bin/bash
# {describe}
# One shard a task; merge when all are done: {merge}#SBATCH --job-name=digitus-{fp}
#SBATCH --array=1-{n}
#SBATCH --cpus-per-task={threads}
# paper.toml peaked at 109 MB on one thread, 199 MB on two (docs/cluster.md): 256 MB and
# 150 MB a thread leave room.
#SBATCH --mem={mem}M
# An estimate: {per_shard} trials a shard at {sec} s of a core each (an assumption: twice
# paper.toml's time on the development machine), plus ten minutes.
#SBATCH --time={h:02}:{m:02}:{s:02}
#SBATCH --output={dir}/slurm-%A_%a.out
set -euo pipefail
DIGITUS=\"${{DIGITUS:-digitus}}\"
\"$DIGITUS\"{command}
",
            describe = self.describe(),
            merge = self.merge_command(),
            fp = self.fingerprint,
            n = self.shards,
            threads = self.threads,
            mem = 256 + 150 * self.threads,
            sec = SECONDS_A_TRIAL,
            h = seconds / 3600,
            m = seconds / 60 % 60,
            s = seconds % 60,
            command = self
                .command("${SLURM_ARRAY_TASK_ID}", &shard_dir)
                .trim_start_matches("digitus"),
        )
    }

    /// A GitHub Actions job matrix, one shard a job, and the merge: to paste under a
    /// workflow's `jobs:` (digitus on the runners' PATH, the scenario in the repository).
    pub fn github_actions(&self) -> String {
        let shards: Vec<String> = (1..=self.shards).map(|k| k.to_string()).collect();
        let dir = self.dir.to_string_lossy();
        let shard_dir = format!("{dir}/shard-${{{{ matrix.shard }}}}-of-{}", self.shards);
        let command = self.command("${{ matrix.shard }}", &shell_quote(&shard_dir));
        let downloads: String = (1..=self.shards)
            .map(|k| {
                format!(
                    "    - uses: actions/download-artifact@v4
      with:
        name: digitus-{fp}-shard-{k}
        path: {path}
",
                    fp = self.fingerprint,
                    path = yaml_quote(&self.shard_dir(k).to_string_lossy()),
                )
            })
            .collect();
        format!(
            "# {describe}
study:
  runs-on: ubuntu-latest
  strategy:
    fail-fast: false
    matrix:
      shard: [{shards}]
  steps:
    - uses: actions/checkout@v4
    - name: shard ${{{{ matrix.shard }}}} of {n}
      run: |
        {command}
    - uses: actions/upload-artifact@v4
      with:
        name: digitus-{fp}-shard-${{{{ matrix.shard }}}}
        path: {upload}
merge:
  needs: study
  runs-on: ubuntu-latest
  steps:
    - uses: actions/checkout@v4
{downloads}    - name: merge
      run: |
        {merge}    - uses: actions/upload-artifact@v4
      with:
        name: digitus-{fp}
        path: {merged}
",
            describe = self.describe(),
            shards = shards.join(", "),
            n = self.shards,
            fp = self.fingerprint,
            upload = yaml_quote(&shard_dir),
            merge = self.merge_command(),
            merged = yaml_quote(&self.merged_dir().to_string_lossy()),
        )
    }
}

/// `s` as a double-quoted YAML scalar.
fn yaml_quote(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The fingerprint of a fixed study of `trials` trials of `s` run by this digitus, unsharded
/// (every shard's is the same).
fn fingerprint(s: &Scenario, trials: usize) -> String {
    StudyHeader::new(s.clone(), StudyMode::Fixed { trials }, None, None).fingerprint
}
