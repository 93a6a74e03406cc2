//! A study planned with `digitus plan`, its shards run by a stand-in scheduler (`xargs -P 2`)
//! and merged in any order, is byte for byte the study run on one machine; `merge` refuses a
//! shard of another study, a missing, a duplicated and a truncated shard, naming it; the Slurm
//! script is valid bash and the GitHub Actions snippet valid YAML; an adaptive plan runs in
//! waves, each resuming the last one's shards.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{bin, digitus, root, succeeds};

/// Asserts exit `code` and that stderr holds each of `needles`.
fn fails_with(o: &std::process::Output, code: i32, needles: &[&str]) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{e}");
    for n in needles {
        assert!(e.contains(n), "expected `{n}` in: {e}");
    }
}

/// `digitus plan scenarios/ci/quick.toml --out dir` with `args`.
fn plan(dir: &Path, args: &[&str]) {
    let mut a = vec![
        "plan",
        "scenarios/ci/quick.toml",
        "--out",
        dir.to_str().unwrap(),
    ];
    a.extend_from_slice(args);
    succeeds(digitus(a));
}

/// Runs the plan's shards.txt through `xargs -P 2`, digitus on the PATH, from the repository.
fn run_shards(dir: &Path) {
    let path = format!(
        "{}:{}",
        bin().parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let shards = std::fs::File::open(dir.join("shards.txt")).unwrap();
    let out = Command::new("xargs")
        .args(["-P", "2", "-I", "CMD", "sh", "-c", "CMD"])
        .stdin(shards)
        .env("PATH", path)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn shard(dir: &Path, k: u64, n: u64) -> PathBuf {
    dir.join(format!("shard-{k}-of-{n}"))
}

fn merge(dirs: &[PathBuf], out: &Path, extra: &[&str]) -> std::process::Output {
    let mut a: Vec<&std::ffi::OsStr> = vec!["merge".as_ref()];
    a.extend(dirs.iter().map(|d| d.as_os_str()));
    a.push("--out".as_ref());
    a.push(out.as_os_str());
    a.extend(extra.iter().map(|s| std::ffi::OsStr::new(*s)));
    digitus(a)
}

fn fingerprint(dir: &Path) -> String {
    let h: digitus::study::StudyHeader =
        serde_json::from_slice(&std::fs::read(dir.join("study.json")).unwrap()).unwrap();
    h.fingerprint
}

/// The lines of a trials.jsonl in trial order.
fn sorted_lines(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines: Vec<(u64, String)> = text
        .lines()
        .map(|l| {
            let r: digitus::study::TrialRecord = serde_json::from_str(l).unwrap();
            (r.trial, l.to_string())
        })
        .collect();
    lines.sort();
    lines.into_iter().map(|(_, l)| l).collect()
}

#[test]
fn four_shards_through_xargs_merge_in_any_order_to_the_unsharded_study() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("plan");
    plan(&dir, &["--shards", "4", "--trials", "8"]);
    let planned: digitus::study::ClusterPlan =
        serde_json::from_slice(&std::fs::read(dir.join("plan.json")).unwrap()).unwrap();
    run_shards(&dir);
    for k in 1..=4 {
        assert_eq!(
            fingerprint(&shard(&dir, k, 4)),
            planned.fingerprint,
            "shard {k}"
        );
    }
    let whole = tmp.path().join("whole");
    succeeds(digitus([
        "montecarlo".as_ref(),
        "scenarios/ci/quick.toml".as_ref(),
        "--trials".as_ref(),
        "8".as_ref(),
        "--threads".as_ref(),
        "2".as_ref(),
        "--no-rrd".as_ref(),
        "--out".as_ref(),
        whole.as_os_str(),
    ]));
    assert_eq!(fingerprint(&whole), planned.fingerprint);
    let reference = std::fs::read(whole.join("summary.json")).unwrap();
    for (i, order) in [[3u64, 1, 4, 2], [4, 3, 2, 1]].iter().enumerate() {
        let out = tmp.path().join(format!("merged-{i}"));
        let dirs: Vec<PathBuf> = order.iter().map(|k| shard(&dir, *k, 4)).collect();
        let plan_file = dir.join("plan.json");
        succeeds(merge(&dirs, &out, &["--plan", plan_file.to_str().unwrap()]));
        assert!(
            std::fs::read(out.join("summary.json")).unwrap() == reference,
            "merged in the order {order:?}: summary.json differs from the unsharded study's"
        );
        assert_eq!(
            sorted_lines(&out.join("trials.jsonl")),
            sorted_lines(&whole.join("trials.jsonl"))
        );
    }

    // The scheduler files: a valid bash script for a job array of four, a YAML job matrix.
    let slurm = std::fs::read_to_string(dir.join("slurm.sh")).unwrap();
    assert!(slurm.contains("#SBATCH --array=1-4"), "{slurm}");
    assert!(
        slurm.contains("--shard ${SLURM_ARRAY_TASK_ID}/4"),
        "{slurm}"
    );
    let syntax = Command::new("bash")
        .args(["-n", dir.join("slurm.sh").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        syntax.status.success(),
        "{}",
        String::from_utf8_lossy(&syntax.stderr)
    );
    let yaml = std::fs::read_to_string(dir.join("github-actions.yml")).unwrap();
    let docs =
        yaml_rust2::YamlLoader::load_from_str(&yaml).unwrap_or_else(|e| panic!("{e}\n{yaml}"));
    let jobs = &docs[0];
    let matrix: Vec<i64> = jobs["study"]["strategy"]["matrix"]["shard"]
        .as_vec()
        .unwrap_or_else(|| panic!("no matrix in\n{yaml}"))
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    assert_eq!(matrix, [1, 2, 3, 4]);
    assert_eq!(jobs["merge"]["needs"].as_str(), Some("study"));
    let run = jobs["study"]["steps"][1]["run"].as_str().unwrap();
    assert!(run.contains("--shard ${{ matrix.shard }}/4"), "{run}");
}

#[test]
fn merge_refuses_a_foreign_a_missing_a_duplicated_and_a_truncated_shard_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("plan");
    plan(&dir, &["--shards", "4", "--trials", "8"]);
    run_shards(&dir);
    let other = tmp.path().join("other");
    plan(&other, &["--shards", "4", "--trials", "12"]);
    let all: Vec<PathBuf> = (1..=4).map(|k| shard(&dir, k, 4)).collect();
    let out = tmp.path().join("out");

    // A shard of another study: the same scenario, another size.
    let foreign = shard(&other, 3, 4);
    succeeds(digitus([
        "montecarlo".as_ref(),
        "scenarios/ci/quick.toml".as_ref(),
        "--trials".as_ref(),
        "12".as_ref(),
        "--shard".as_ref(),
        "3/4".as_ref(),
        "--threads".as_ref(),
        "2".as_ref(),
        "--no-rrd".as_ref(),
        "--out".as_ref(),
        foreign.as_os_str(),
    ]));
    let mixed = [
        all[0].clone(),
        all[1].clone(),
        foreign.clone(),
        all[3].clone(),
    ];
    fails_with(
        &merge(&mixed, &out, &[]),
        2,
        &[
            foreign.to_str().unwrap(),
            "another study",
            "trials or mode differs",
        ],
    );

    // A missing shard.
    fails_with(
        &merge(&[all[0].clone(), all[1].clone(), all[3].clone()], &out, &[]),
        2,
        &["shard 3 of 4 missing"],
    );

    // A duplicated one: shard 2 copied to another folder and given twice.
    let copy = tmp.path().join("copy-of-2");
    copy_dir(&all[1], &copy);
    let twice = [
        all[0].clone(),
        all[1].clone(),
        copy.clone(),
        all[2].clone(),
        all[3].clone(),
    ];
    fails_with(
        &merge(&twice, &out, &[]),
        2,
        &[
            all[1].to_str().unwrap(),
            copy.to_str().unwrap(),
            "both shard 2/4",
        ],
    );

    // A truncated one: shard 4 lost its last trial (a task killed, its record never written).
    let cut = tmp.path().join("cut-4");
    copy_dir(&all[3], &cut);
    let trials = cut.join("trials.jsonl");
    let text = std::fs::read_to_string(&trials).unwrap();
    let kept: String = text.lines().take(1).map(|l| format!("{l}\n")).collect();
    std::fs::write(&trials, kept).unwrap();
    let short = [all[0].clone(), all[1].clone(), all[2].clone(), cut.clone()];
    fails_with(
        &merge(&short, &out, &[]),
        2,
        &[
            cut.to_str().unwrap(),
            "shard 4/4 cut short",
            "1 of its 2 trials",
            "--resume",
        ],
    );

    // Against the plan: a shard of the other plan's study is named.
    let plan_file = dir.join("plan.json");
    fails_with(
        &merge(&mixed, &out, &["--plan", plan_file.to_str().unwrap()]),
        2,
        &[
            foreign.to_str().unwrap(),
            "a shard of another study or wave",
        ],
    );
    assert!(
        !out.join("summary.json").exists(),
        "nothing is written on a refusal"
    );
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn an_adaptive_plan_runs_in_waves_that_resume_the_last_ones_shards() {
    let tmp = tempfile::tempdir().unwrap();
    // Batches of 4, stable only to 6 digits: never within these waves.
    let scenario = tmp.path().join("adaptive.toml");
    std::fs::write(
        &scenario,
        format!(
            "extends = \"{}\"\nname = \"adaptive\"\n\n[montecarlo]\nbatch = 4\nndig = 6\nmax_trials = 16\n",
            root().join("scenarios/ci/quick.toml").display()
        ),
    )
    .unwrap();
    let dir = tmp.path().join("plan");
    succeeds(digitus([
        "plan".as_ref(),
        scenario.as_os_str(),
        "--shards".as_ref(),
        "2".as_ref(),
        "--adaptive".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ]));
    let read = || -> digitus::study::ClusterPlan {
        serde_json::from_slice(&std::fs::read(dir.join("plan.json")).unwrap()).unwrap()
    };
    assert_eq!(read().trials, 8, "two batches of four a shard");
    run_shards(&dir);
    let shards = [shard(&dir, 1, 2), shard(&dir, 2, 2)];
    let plan_file = dir.join("plan.json");
    let out = tmp.path().join("merged");
    let o = succeeds(merge(
        &shards,
        &out,
        &["--plan", plan_file.to_str().unwrap()],
    ));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("not yet stable after 8 trials: wave 2"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let second = read();
    assert_eq!(
        (second.trials, second.adaptive.as_ref().unwrap().wave),
        (16, 2)
    );
    let commands = std::fs::read_to_string(dir.join("shards.txt")).unwrap();
    assert!(
        commands
            .lines()
            .all(|l| l.contains("--trials 16") && l.ends_with("--resume")),
        "{commands}"
    );
    // Wave 2 resumes the shards' folders; the merge is then at the scenario's limit.
    run_shards(&dir);
    let o = succeeds(merge(
        &shards,
        &out,
        &["--plan", plan_file.to_str().unwrap()],
    ));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("not stable after 16 trials"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(read().trials, 16, "no wave beyond max_trials");
    // The waves' 16 trials are the unsharded study's.
    let whole = tmp.path().join("whole");
    succeeds(digitus([
        "montecarlo".as_ref(),
        scenario.as_os_str(),
        "--trials".as_ref(),
        "16".as_ref(),
        "--no-rrd".as_ref(),
        "--out".as_ref(),
        whole.as_os_str(),
    ]));
    assert_eq!(
        sorted_lines(&out.join("trials.jsonl")),
        sorted_lines(&whole.join("trials.jsonl"))
    );
    let summary: digitus::study::StudySummary =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let report = summary.adaptive.expect("the adaptive report");
    assert!(!report.stable && report.stopped_at_limit && report.batches == 4);
}

#[test]
fn a_budget_in_four_shards_through_xargs_merges_to_the_unsharded_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("plan");
    plan(
        &dir,
        &[
            "--shards",
            "4",
            "--trials",
            "4",
            "--budget",
            "as_built,laser_noise",
        ],
    );
    let commands = std::fs::read_to_string(dir.join("shards.txt")).unwrap();
    assert!(
        commands.lines().all(|l| l.starts_with("digitus budget ")),
        "{commands}"
    );
    run_shards(&dir);
    let whole = tmp.path().join("whole");
    succeeds(digitus([
        "budget".as_ref(),
        "scenarios/ci/quick.toml".as_ref(),
        "--trials".as_ref(),
        "4".as_ref(),
        "--terms".as_ref(),
        "as_built,laser_noise".as_ref(),
        "--threads".as_ref(),
        "2".as_ref(),
        "--out".as_ref(),
        whole.as_os_str(),
    ]));
    let reference = std::fs::read(whole.join("budget.json")).unwrap();
    let out = tmp.path().join("merged");
    let dirs: Vec<PathBuf> = [2u64, 4, 1, 3].iter().map(|k| shard(&dir, *k, 4)).collect();
    succeeds(merge(&dirs, &out, &[]));
    assert!(
        std::fs::read(out.join("budget.json")).unwrap() == reference,
        "the merged budget.json differs from the unsharded budget's"
    );
    // A shard missing from a budget is named as from a study, arm by arm.
    fails_with(
        &merge(&dirs[..3], &tmp.path().join("short"), &[]),
        2,
        &["shard 3 of 4 missing"],
    );
}
