//! Hostile and careless input (issue 18), one test per class of defect: each ends with the
//! documented exit code (2 bad input, 1 some poses failed) and a message naming the file or
//! key, and none panics, hangs or allocates without bound.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use wait_timeout::ChildExt;

use crate::common::{bin, digitus, quick_with, root, succeeds};

/// Runs digitus in `cwd`, killed (and the test failed) if it outlasts `limit`: a hang guard,
/// far above what any of these commands takes.
fn digitus_within(cwd: &Path, args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    match child.wait_timeout(limit).unwrap() {
        Some(_) => child.wait_with_output().unwrap(),
        None => {
            let _ = child.kill();
            panic!("digitus {args:?} hung for more than {limit:?}");
        }
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn fails_with(o: &Output, code: i32, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "expected `{n}` in: {e}");
    }
}

/// Every value that is well-formed but impossible, or implies unbounded work, is refused by
/// `validate` (and so by every command) with its key and its range, before any work.
#[test]
fn impossible_values_and_unbounded_work_are_refused_by_key() {
    let dir = tempfile::tempdir().unwrap();
    let flats = format!(
        "[phalanges.medial.as_built]\nflats = [{}]",
        vec!["{ azimuth_deg = 90.0, depth_mm = 1.0, from_mm = 0.0, to_mm = 3.0 }"; 17].join(", ")
    );
    let cases = [
        (
            "[phalanges.medial]\nlength_mm = 1e300",
            "phalanges.medial.length_mm",
        ),
        (
            "[phalanges.distal]\nmass_g = 1e-300",
            "phalanges.distal.mass_g",
        ),
        (
            "[actuator]\ntendon_stiffness_n_per_mm = 1e300",
            "actuator.tendon_stiffness_n_per_mm",
        ),
        ("[physics]\ntimestep_ms = 1e-9", "physics.timestep_ms"),
        ("[physics]\nramp_deg_per_s = 1e-9", "physics.ramp_deg_per_s"),
        (
            "[physics]\nsettle_steps = 4000000000\nmax_settle_steps = 4000000000",
            "physics.settle_steps",
        ),
        (
            "[sweep]\nstart_deg = -1e300\nstop_deg = 1e300",
            "sweep.start_deg",
        ),
        (
            "[variation]\nservo_error_deg = 1e300",
            "variation.servo_error_deg",
        ),
        (
            "[instruments.laser]\npasses = 1000000",
            "instruments.laser.passes",
        ),
        (
            "[instruments.laser]\nline_pitch_mm = 1e-9",
            "instruments.laser.line_pitch_mm",
        ),
        (
            "[instruments.white_light]\npixels = [100000, 100000]",
            "instruments.white_light.pixels",
        ),
        (
            "[reconstruct]\nexternal_timeout_s = 1e300",
            "reconstruct.external_timeout_s",
        ),
        ("[montecarlo]\ntrials = 1000000000000", "montecarlo.trials"),
        // The medial link tessellated at 0.02 mm: about 7.5·10⁶ triangles.
        (
            "[phalanges.medial.as_built]\ntessellation_mm = 0.02",
            "phalanges.medial.as_built.tessellation_mm",
        ),
        (flats.as_str(), "phalanges.medial.as_built.flats"),
        (
            "[phalanges.distal.pin]\noffset_mm = [0.0, 9.0]",
            "phalanges.distal.pin.offset_mm",
        ),
        (
            "[phalanges.proximal.pin]\nclearance_mm = -0.01",
            "phalanges.proximal.pin.clearance_mm",
        ),
        // The fingertip has no pin for a fork; a tongue as wide as its slot is jammed in it.
        (
            "[phalanges.distal.as_built]\nfork_slot_width_mm = 7.0\nfork_slot_depth_mm = 8.0",
            "phalanges.distal.as_built.fork_slot_width_mm",
        ),
        (
            "[phalanges.proximal.as_built]\nfork_slot_width_mm = 7.4\nfork_slot_depth_mm = 9.0\n\n[phalanges.medial.as_built]\ntongue_width_mm = 7.4\ntongue_length_mm = 9.0",
            "phalanges.medial.as_built.tongue_width_mm",
        ),
        // A feature of two keys with one of them zero.
        (
            "[phalanges.proximal.as_built]\npin_boss_radius_mm = 3.0\npin_boss_height_mm = 0.0",
            "phalanges.proximal.as_built.pin_boss_height_mm",
        ),
        (
            "[phalanges.medial.as_built]\nfillet_radius_mm = 1e300",
            "phalanges.medial.as_built.fillet_radius_mm",
        ),
        // A boss past a square end; prongs held by 2 mm of full section between the tongue
        // and the slot.
        (
            "[phalanges.proximal.as_built]\npin_boss_radius_mm = 3.0\npin_boss_height_mm = 0.5",
            "phalanges.proximal.as_built.pin_boss_radius_mm",
        ),
        (
            "[phalanges.medial.as_built]\ntongue_width_mm = 6.0\ntongue_length_mm = 14.0\nfork_slot_width_mm = 7.0\nfork_slot_depth_mm = 14.0",
            "phalanges.medial.as_built.fork_slot_depth_mm",
        ),
    ];
    for (i, &(extra, key)) in cases.iter().enumerate() {
        let name = format!("bad{i}.toml");
        let path = quick_with(dir.path(), &name, extra);
        let o = digitus_within(
            &root(),
            &["validate", path.to_str().unwrap()],
            Duration::from_secs(30),
        );
        fails_with(&o, 2, &[key, &name, "expected"]);
    }
}

/// A fixed-size array with too many elements is refused as one with too few is, at its file,
/// line and key, not trimmed to its length.
#[test]
fn fixed_size_arrays_of_the_wrong_length_are_refused_by_key() {
    let dir = tempfile::tempdir().unwrap();
    let colours = "[220, 40, 40], [40, 180, 60], [40, 80, 220], [200, 200, 200], [30, 30, 30]";
    let cases = [
        (
            "[physics]\ngravity_mm_per_s2 = [0.0, -9810.0, 0.0, 1.0]".to_string(),
            "physics.gravity_mm_per_s2",
            "invalid length 4, expected an array of length 3",
        ),
        (
            "[physics]\ngravity_mm_per_s2 = [0.0, -9810.0]".to_string(),
            "physics.gravity_mm_per_s2",
            "invalid length 2, expected an array of length 3",
        ),
        (
            "[phalanges.medial.pin]\noffset_mm = [0.01, 0.02, 0.03]".to_string(),
            "phalanges.medial.pin.offset_mm",
            "invalid length 3, expected an array of length 2",
        ),
        (
            "[instruments.white_light]\npixels = [3296, 2472, 99]".to_string(),
            "instruments.white_light.pixels",
            "invalid length 3, expected an array of length 2",
        ),
        (
            format!("[instruments.white_light]\ncolours = [{colours}, [1, 2, 3]]"),
            "instruments.white_light.colours",
            "invalid length 6, expected an array of length 5",
        ),
        (
            format!(
                "[instruments.white_light]\ncolours = [{}]",
                colours.replacen("[220, 40, 40]", "[220, 40, 40, 7]", 1)
            ),
            "instruments.white_light.colours",
            "invalid length 4, expected an array of length 3",
        ),
    ];
    for (i, (extra, key, why)) in cases.iter().enumerate() {
        let name = format!("long{i}.toml");
        let path = quick_with(dir.path(), &name, extra);
        let o = digitus_within(
            &root(),
            &["validate", path.to_str().unwrap()],
            Duration::from_secs(30),
        );
        fails_with(&o, 2, &[&format!("{name}:3:"), key, why]);
    }
}

/// Special files and bases that are not scenarios are refused without being read.
#[test]
fn special_files_and_foreign_bases_are_refused_without_reading() {
    let o = digitus_within(&root(), &["validate", "/dev/zero"], Duration::from_secs(30));
    fails_with(&o, 2, &["/dev/zero", "character device"]);
    let o = digitus_within(&root(), &["validate", "/tmp"], Duration::from_secs(30));
    fails_with(&o, 2, &["/tmp", "directory"]);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.toml");
    std::fs::write(&p, "extends = \"/etc/passwd\"\n").unwrap();
    let o = digitus_within(
        &root(),
        &["validate", p.to_str().unwrap()],
        Duration::from_secs(30),
    );
    fails_with(&o, 2, &["s.toml", "extends", "ending in .toml"]);
    assert!(
        !stderr(&o).contains("root:"),
        "the base's text is not quoted"
    );
    // A PLY that is a device fails its pose, named.
    let o = digitus_within(
        &root(),
        &[
            "reconstruct",
            "--finger",
            "scenarios/ci/ideal.toml",
            "--instrument",
            "white_light",
            "/dev/zero",
        ],
        Duration::from_secs(30),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("character device") || stderr(&o).contains("character device"));
}

/// `--threads` and `--trials` beyond any machine are usage errors, not a hang.
#[test]
fn thread_and_trial_counts_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        vec!["--threads", "100000"],
        vec!["--trials", "2000000"],
        vec!["--threads", "0"],
    ] {
        let mut a = vec!["montecarlo", "scenarios/ci/ideal.toml", "--no-rrd", "--out"];
        a.push(dir.path().to_str().unwrap());
        a.extend(args.iter().copied());
        let o = digitus_within(&root(), &a, Duration::from_secs(30));
        fails_with(&o, 2, &[args[0], "expected"]);
    }
}

/// `digitus score DS --estimates EST --no-rrd --out OUT`.
fn score(ds: &Path, est: &Path, out: &Path) -> Output {
    digitus_within(
        &root(),
        &[
            "score",
            ds.to_str().unwrap(),
            "--estimates",
            est.to_str().unwrap(),
            "--no-rrd",
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    )
}

/// `dir/ds`: a dataset of scenarios/ci/ideal.toml.
fn quick_dataset(dir: &Path) -> std::path::PathBuf {
    let ds = dir.join("ds");
    succeeds(digitus([
        "dataset",
        "scenarios/ci/ideal.toml",
        "--out",
        ds.to_str().unwrap(),
    ]));
    ds
}

/// A dataset's truth is checked against itself and its sweep before scoring; inclinometer rows
/// must be finite and once per pose and mounting.
#[test]
fn a_tampered_dataset_is_refused_with_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let ds = quick_dataset(dir.path());
    let truth_path = ds.join("truth/truth.json");
    let truth = std::fs::read_to_string(&truth_path).unwrap();
    let est = dir.path().join("est.json");
    std::fs::write(&est, r#"{"poses": []}"#).unwrap();
    let score = |out: &str| score(&ds, &est, &dir.path().join(out));
    // Fewer truth rows than poses (was an index out of bounds).
    let mut v: serde_json::Value = serde_json::from_str(&truth).unwrap();
    v["laser_joint_deg"].as_array_mut().unwrap().pop();
    std::fs::write(&truth_path, v.to_string()).unwrap();
    fails_with(&score("a"), 2, &["truth.json", "laser_joint_deg", "rows"]);
    // A sweep edited inside it.
    let mut v: serde_json::Value = serde_json::from_str(&truth).unwrap();
    v["scenario"]["sweep"]["step_deg"] = serde_json::json!(-1.0);
    std::fs::write(&truth_path, v.to_string()).unwrap();
    fails_with(&score("b"), 2, &["truth.json", "sweep.step_deg"]);
    let mut v: serde_json::Value = serde_json::from_str(&truth).unwrap();
    v["scenario"]["sweep"]["step_deg"] = serde_json::json!(18.0);
    std::fs::write(&truth_path, v.to_string()).unwrap();
    fails_with(&score("c"), 2, &["truth.json", "motor_deg"]);
    std::fs::write(&truth_path, &truth).unwrap();
    // Inclinometer rows: NaN, then a duplicate.
    let csv_path = ds.join("inclinometer.csv");
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let first = csv.lines().nth(1).unwrap().to_string();
    let cells: Vec<&str> = first.split(',').collect();
    let nan = csv.replacen(&first, &format!("{},{},NaN", cells[0], cells[1]), 1);
    std::fs::write(&csv_path, nan).unwrap();
    fails_with(&score("d"), 2, &["inclinometer.csv", "line 2", "finite"]);
    std::fs::write(&csv_path, format!("{csv}{first}\n")).unwrap();
    fails_with(
        &score("e"),
        2,
        &["inclinometer.csv", "one reading per motor angle"],
    );
}

/// `inclinometer.csv` must have its header and one row per motor angle and mounting; an
/// empty cell fails its pose naming the file, and errors give the line of the file.
#[test]
fn the_inclinometer_table_is_checked_row_by_row() {
    let dir = tempfile::tempdir().unwrap();
    let ds = quick_dataset(dir.path());
    let est = dir.path().join("est.json");
    std::fs::write(&est, r#"{"poses": []}"#).unwrap();
    let score = |out: &str| score(&ds, &est, &dir.path().join(out));
    let csv_path = ds.join("inclinometer.csv");
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    let second: Vec<&str> = lines[2].split(',').collect();
    let (motor, mounting) = (second[0], second[1]);
    // A missing row (was defaulted and blamed on gravity).
    std::fs::write(&csv_path, csv.replacen(&format!("{}\n", lines[2]), "", 1)).unwrap();
    fails_with(
        &score("a"),
        2,
        &[
            "inclinometer.csv",
            &format!("no row for motor_deg {motor}° on the {mounting} mounting"),
        ],
    );
    // A header that is not the columns.
    std::fs::write(
        &csv_path,
        csv.replacen(
            "motor_deg,mounting,inclination_deg",
            "motor,mounting,inclination_deg",
            1,
        ),
    )
    .unwrap();
    fails_with(
        &score("b"),
        2,
        &[
            "inclinometer.csv",
            "line 1",
            "expected the header `motor_deg,mounting,inclination_deg`",
        ],
    );
    // Blank lines count: the bad row is on line 6 of the file.
    let bad = format!("{},{},abc", second[0], second[1]);
    std::fs::write(
        &csv_path,
        csv.replacen(&format!("{}\n", lines[2]), &format!("\n\n\n{bad}\n"), 1),
    )
    .unwrap();
    fails_with(&score("c"), 2, &["inclinometer.csv", "line 6", &bad]);
    // An empty cell fails its pose, naming the file, the motor angle and the mounting.
    std::fs::write(
        &csv_path,
        csv.replacen(lines[2], &format!("{motor},{mounting},"), 1),
    )
    .unwrap();
    let out = dir.path().join("d");
    fails_with(&score("d"), 1, &["failed"]);
    let report = std::fs::read_to_string(out.join("report.json")).unwrap();
    let why =
        format!("inclinometer.csv: no inclination_deg at {motor}° on the {mounting} mounting");
    assert!(report.contains(&why), "expected `{why}` in {report}");
    assert!(!report.contains("gravity has no component"), "{report}");
}

/// Keys an estimates file or a dataset's truth does not have are refused by name, not ignored.
#[test]
fn unknown_keys_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let ds = quick_dataset(dir.path());
    let est = dir.path().join("est.json");
    let out = |name: &str| dir.path().join(name);
    std::fs::write(&est, r#"{"poses": [], "bogus": 1}"#).unwrap();
    fails_with(
        &score(&ds, &est, &out("a")),
        2,
        &["est.json", "unknown key `bogus`"],
    );
    let entry = |extra: &str| {
        format!(
            r#"{{"poses": [{{"source":"laser","motor_deg":0,"joint_deg":{{"proximal":0,"medial":1,"distal":2{extra}}}}}]}}"#
        )
    };
    std::fs::write(&est, entry(r#","thumb":5"#)).unwrap();
    fails_with(&score(&ds, &est, &out("b")), 1, &["failed"]);
    let report = std::fs::read_to_string(out("b").join("report.json")).unwrap();
    assert!(
        report.contains("poses[0]: joint_deg: unknown key `thumb`"),
        "{report}"
    );
    std::fs::write(&est, entry("")).unwrap();
    let truth_path = ds.join("truth/truth.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&truth_path).unwrap()).unwrap();
    v["bogus"] = serde_json::json!(1);
    std::fs::write(&truth_path, v.to_string()).unwrap();
    fails_with(
        &score(&ds, &est, &out("c")),
        2,
        &["truth.json", "unknown field `bogus`"],
    );
}

/// Estimates with a degenerate axis or an absurd angle fail their pose with the reason, and a
/// run or score where any pose failed exits 1 with everything written.
#[test]
fn degenerate_estimates_fail_their_pose_and_the_exit_code_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let ds = quick_dataset(dir.path());
    let est = dir.path().join("est.json");
    let pose = |motor: u32, axes: &str, medial: &str| {
        format!(
            r#"{{"source":"laser","motor_deg":{motor},"joint_deg":{{"proximal":0,"medial":{medial},"distal":0}},"axes":{axes}}}"#
        )
    };
    let unit = "[[1,0,0],[1,0,0],[1,0,0]]";
    std::fs::write(
        &est,
        format!(
            r#"{{"poses":[{},{},{}]}}"#,
            pose(0, "[[0,0,0],[1,0,0],[1,0,0]]", "1"),
            pose(36, "[[1e308,0,0],[1,0,0],[1,0,0]]", "1"),
            pose(72, unit, "1e308")
        ),
    )
    .unwrap();
    let out = dir.path().join("score");
    let o = score(&ds, &est, &out);
    fails_with(&o, 1, &["failed"]);
    let report = std::fs::read_to_string(out.join("report.json")).unwrap();
    for reason in [
        "expected a direction of length",
        "expected a joint angle within",
    ] {
        assert!(
            report.contains(reason) || stderr(&o).contains(reason),
            "{reason}"
        );
    }
}

/// A reconstructor whose child keeps the pipes open, one that prints without end, and one that
/// fails: each fails its poses, the run ends, and the exit code is 1.
#[test]
fn runaway_reconstructors_are_ended_and_fail_their_poses() {
    let dir = tempfile::tempdir().unwrap();
    let s = quick_with(
        dir.path(),
        "s.toml",
        "[sweep]\nstep_deg = 90.0\n[reconstruct]\nexternal_timeout_s = 5.0",
    );
    // Prints an estimate and exits, leaving a child that holds stdout for 10 minutes.
    let lingering = dir.path().join("lingering.sh");
    std::fs::write(
        &lingering,
        "sleep 600 &\necho '{\"joint_deg\":{\"proximal\":0,\"medial\":0,\"distal\":0}}'\n",
    )
    .unwrap();
    for (program, reason) in [
        (format!("sh {}", lingering.display()), ""),
        // 20 MB on standard output.
        (
            "sh -c 'head -c 20000000 /dev/zero'".to_string(),
            "printed more than 16 MiB",
        ),
        ("false".to_string(), "failed"),
    ] {
        let out = dir.path().join("out");
        let o = digitus_within(
            &root(),
            &[
                "run",
                s.to_str().unwrap(),
                "--no-rrd",
                "--out",
                out.to_str().unwrap(),
                "--reconstructor",
                &program,
            ],
            Duration::from_secs(120),
        );
        if reason.is_empty() {
            succeeds(o);
        } else {
            fails_with(&o, 1, &["failed"]);
            let report = std::fs::read_to_string(out.join("report.json")).unwrap();
            assert!(report.contains(reason), "{reason}: {report}");
        }
    }
}

/// Outputs go only where asked: a planted symlink or a device is not written through, and a
/// scenario's name cannot lead the default folder out of `out/`.
#[test]
fn outputs_never_follow_links_or_leave_out() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out_dir");
    std::fs::create_dir(&out).unwrap();
    let victim = dir.path().join("victim");
    std::fs::write(&victim, "keep").unwrap();
    std::os::unix::fs::symlink(&victim, out.join("report.json")).unwrap();
    let o = digitus_within(
        &root(),
        &[
            "run",
            "scenarios/ci/ideal.toml",
            "--no-rrd",
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(120),
    );
    fails_with(&o, 1, &["report.json", "symbolic link"]);
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    let o = digitus_within(
        &root(),
        &["gate", "scenarios/ci/ideal.toml", "--junit", "/dev/full"],
        Duration::from_secs(30),
    );
    fails_with(&o, 2, &["/dev/full", "character device", "not replaced"]);
    // A scenario named ../../escaped, run without --out from a scratch folder.
    let cwd = dir.path().join("work");
    std::fs::create_dir(&cwd).unwrap();
    let s = quick_with(
        dir.path(),
        "named.toml",
        "name = \"../../escaped\"\n[sweep]\nstep_deg = 90.0",
    );
    succeeds(digitus_within(
        &cwd,
        &["run", s.to_str().unwrap(), "--no-rrd"],
        Duration::from_secs(120),
    ));
    assert!(!dir.path().join("escaped").exists());
    assert!(!Path::new("/escaped").exists());
    assert!(
        cwd.join("out")
            .join(".._.._escaped")
            .join("report.json")
            .exists()
    );
}

/// `digitus montecarlo SCENARIO --trials N --threads 2 --no-rrd --out OUT EXTRA…` from the root.
fn montecarlo(scenario: &str, out: &Path, trials: usize, extra: &[&str]) -> Output {
    let trials = trials.to_string();
    let mut args = vec![
        "montecarlo",
        scenario,
        "--trials",
        &trials,
        "--threads",
        "2",
        "--no-rrd",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    digitus_within(&root(), &args, Duration::from_secs(300))
}

/// `--resume` refuses records that are not its study's: another seed's trials copied in.
#[test]
fn resume_refuses_another_studys_records() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    let other = quick_with(dir.path(), "other.toml", "seed = 99");
    let study = |scenario: &str, out: &Path, extra: &[&str]| montecarlo(scenario, out, 3, extra);
    succeeds(study("scenarios/ci/ideal.toml", &a, &[]));
    succeeds(study(other.to_str().unwrap(), &b, &[]));
    let foreign = std::fs::read_to_string(a.join("trials.jsonl")).unwrap();
    std::fs::write(b.join("trials.jsonl"), &foreign).unwrap();
    let o = study(other.to_str().unwrap(), &b, &["--resume"]);
    fails_with(&o, 2, &["trials.jsonl", "not a trial of this study"]);
    // Nothing was truncated or rewritten.
    assert_eq!(
        std::fs::read_to_string(b.join("trials.jsonl")).unwrap(),
        foreign
    );
}

/// `--resume` and `merge` refuse a record that does not fit the sweep (a laser point count per
/// pose) or has a field a record does not, naming the file and line, and leave the file as is.
#[test]
fn study_records_must_fit_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let study = |extra: &[&str]| montecarlo("scenarios/ci/ideal.toml", &a, 2, extra);
    succeeds(study(&[]));
    let trials = a.join("trials.jsonl");
    let good = std::fs::read_to_string(&trials).unwrap();
    let records: Vec<serde_json::Value> = good
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let write = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut r = records.clone();
        edit(&mut r[1]);
        let text: String = r.iter().map(|r| format!("{r}\n")).collect();
        std::fs::write(&trials, &text).unwrap();
        text
    };
    let merge = |out: &str| {
        digitus_within(
            &root(),
            &[
                "merge",
                a.to_str().unwrap(),
                "--out",
                dir.path().join(out).to_str().unwrap(),
            ],
            Duration::from_secs(60),
        )
    };
    type Edit = fn(&mut serde_json::Value);
    let cases: [(Edit, &str); 3] = [
        (
            |r| {
                r["laser_points"].as_array_mut().unwrap().pop();
            },
            "laser_points has 5 entries, expected 6",
        ),
        (
            |r| {
                let first = r["laser_points"][0].clone();
                r["laser_points"].as_array_mut().unwrap().push(first);
            },
            "laser_points has 7 entries, expected 6",
        ),
        (
            |r| r["bogus"] = serde_json::json!(1),
            "unknown field `bogus`",
        ),
    ];
    for (k, (edit, why)) in cases.into_iter().enumerate() {
        let text = write(&edit);
        fails_with(&study(&["--resume"]), 2, &["trials.jsonl:2", why]);
        assert_eq!(std::fs::read_to_string(&trials).unwrap(), text);
        fails_with(&merge(&format!("m{k}")), 2, &["trials.jsonl:2", why]);
    }
}

/// A write that fails part-way (here the file-size limit, `ulimit -f`, standing in for a full
/// disk) fails the command with the file named and leaves no temporary file behind.
#[test]
fn a_failed_write_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let script = format!(
        "ulimit -f 20; trap '' XFSZ; exec '{}' run scenarios/ci/ideal.toml --no-rrd --out '{}'",
        bin().display(),
        out.display()
    );
    let o = Command::new("sh")
        .args(["-c", &script])
        .current_dir(root())
        .output()
        .unwrap();
    fails_with(&o, 1, &["writing", "File too large"]);
    // The message names the file asked for, not the temporary one.
    assert!(!stderr(&o).contains("/.report.json."), "{}", stderr(&o));
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') && n != ".digitus.lock")
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// Runs digitus in `cwd` and returns its output and its peak resident memory in MB, from the
/// kernel's account of the child (`wait4`'s `ru_maxrss`, kB on Linux).
fn digitus_peak(cwd: &Path, args: &[&str]) -> (Output, f64) {
    let child = Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    // Read the pipes on threads while the child runs, then reap it with its usage.
    let mut child = child;
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let o = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut out, &mut v).unwrap();
        v
    });
    let e = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut err, &mut v).unwrap();
        v
    });
    let mut status = 0;
    // SAFETY: rusage is plain data, filled by the kernel; the pid is our own child's.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4: {}", std::io::Error::last_os_error());
    use std::os::unix::process::ExitStatusExt;
    let output = Output {
        status: std::process::ExitStatus::from_raw(status),
        stdout: o.join().unwrap(),
        stderr: e.join().unwrap(),
    };
    (output, usage.ru_maxrss as f64 / 1024.0)
}

/// Inputs that once blew memory up (issue 18: /dev/zero as a layer, a 50 MB TOML array, a PLY
/// header declaring a billion points, files far past their limits, a reconstructor printing
/// without end) are refused within a bounded peak: the process's resident memory stays within
/// 50 MB of what validating a good scenario takes (about 100 MB, most of it the binary's own
/// pages), against gigabytes before.
#[test]
fn oversized_input_is_refused_within_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A 50 MB TOML array in a scenario (its limit is 4 MiB).
    let mut big = String::from("name = \"big\"\nx = [");
    big.push_str(&"1.0, ".repeat(10_000_000));
    big.push_str("1.0]\n");
    std::fs::write(d.join("big.toml"), &big).unwrap();
    // Sparse files far past their limits: no byte of them is read.
    for (name, len) in [("huge.ply", 8u64 << 30), ("huge.json", 2 << 30)] {
        std::fs::File::create(d.join(name))
            .unwrap()
            .set_len(len)
            .unwrap();
    }
    // A small PLY whose header declares a billion vertices.
    std::fs::write(
        d.join("liar.ply"),
        "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty double x\nproperty double y\nproperty double z\nproperty int label\nend_header\n",
    )
    .unwrap();
    let ext = quick_with(d, "zero.toml", "");
    let text = std::fs::read_to_string(&ext).unwrap().replace(
        &format!("\"{}\"", root().join("scenarios/ci/ideal.toml").display()),
        "\"/dev/zero.toml\"",
    );
    std::fs::write(d.join("zero.toml"), text).unwrap();
    let ds = quick_dataset(d);
    let s = quick_with(d, "s.toml", "[sweep]\nstep_deg = 90.0");
    let cases: Vec<(Vec<String>, i32, &str)> = vec![
        (
            vec!["validate".into(), "big.toml".into()],
            2,
            "big.toml: cannot read: expected a scenario of at most 4 MiB, found 50000023 bytes\n",
        ),
        (
            vec!["validate".into(), "zero.toml".into()],
            2,
            "/dev/zero.toml",
        ),
        (
            vec![
                "reconstruct".into(),
                "--finger".into(),
                root().join("scenarios/ci/ideal.toml").display().to_string(),
                "--instrument".into(),
                "laser".into(),
                "huge.ply".into(),
            ],
            // Each file is a pose of `reconstruct`: an unreadable one fails its pose.
            1,
            "huge.ply: cannot read: expected a PLY cloud of at most 1024 MiB",
        ),
        (
            vec![
                "reconstruct".into(),
                "--finger".into(),
                root().join("scenarios/ci/ideal.toml").display().to_string(),
                "--instrument".into(),
                "laser".into(),
                "liar.ply".into(),
            ],
            1,
            "declares 1000000000 `vertex` elements",
        ),
        (
            vec![
                "score".into(),
                ds.display().to_string(),
                "--estimates".into(),
                "huge.json".into(),
                "--out".into(),
                "score".into(),
            ],
            2,
            "huge.json",
        ),
        (
            vec![
                "run".into(),
                s.display().to_string(),
                "--no-rrd".into(),
                "--out".into(),
                "out".into(),
                "--reconstructor".into(),
                "sh -c 'head -c 200000000 /dev/zero'".into(),
            ],
            1,
            "failed",
        ),
    ];
    let good = root().join("scenarios/ci/ideal.toml");
    let (o, baseline) = digitus_peak(d, &["validate", good.to_str().unwrap()]);
    assert!(o.status.success());
    for (args, code, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (o, peak) = digitus_peak(d, &args);
        // `reconstruct` prints a failed pose's reason in its table, the others on stderr.
        let e = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
        assert_eq!(o.status.code(), Some(code), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{e}");
        assert!(e.contains(needle), "{args:?}: expected `{needle}` in: {e}");
        // Regression: the reason of an unreadable scenario was printed twice.
        assert!(e.matches("expected a").count() <= 1, "{e}");
        assert!(
            peak < baseline + 50.0,
            "{args:?}: peak {peak:.0} MB, validating a good scenario {baseline:.0} MB"
        );
        eprintln!(
            "{:?}: refused at a peak of {peak:.0} MB (a good scenario's validation: {baseline:.0} MB)",
            args[0]
        );
    }
}
