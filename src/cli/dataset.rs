//! `digitus dataset` and `digitus score`: the acquisition runs of `run` as files for any
//! reconstructor, and the scoring of its estimates against the truth kept apart.
//!
//! A dataset folder holds `manifest.json` (every file with its source, pose and motor angle;
//! the finger's nominal radii and lengths; the paints), `laser/pose_KK.ply` (`x y z label`),
//! `white_light/pose_KK.ply` (`x y z red green blue`), `inclinometer.csv`
//! (`motor_deg,mounting,inclination_deg`) and, separately, `truth/truth.json` (the scenario,
//! the seed and every run's true joint angles): hand out the folder without `truth/`.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use digitus::instrument::{
    PlyCloud, acquire_laser_clouds, acquire_white_light_clouds, read_inclinometer, write_ply,
};
use digitus::reconstruct::{ExternalPose, NominalFinger, joint_deg_of};
use digitus::scenario::{Phalanx, Scenario};
use digitus::score::{
    SourceSweep, external_angles, inclinometer_sweep, nominal_truth, report_from, truth_deg,
};

use super::{Failure, write_atomic};

/// `truth/truth.json`. Joint angles in degrees per pose: proximal, medial, distal; the
/// proximal one absolute (scoring makes it relative to each source's reference pose).
#[derive(Serialize, Deserialize)]
struct Truth {
    scenario: Scenario,
    seed: u64,
    motor_deg: Vec<f64>,
    laser_joint_deg: Vec<[f64; 3]>,
    white_light_joint_deg: Vec<[f64; 3]>,
    /// Each inclinometer mounting's own sweep (proximal, medial, distal mounting).
    inclinometer_joint_deg: [Vec<[f64; 3]>; 3],
    /// The nominal finger (no run-to-run variation), proximal relative to the first pose.
    nominal_joint_deg: Vec<[f64; 3]>,
}

fn other(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Other(e.into())
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

pub(crate) fn dataset(path: &Path, seed: Option<u64>, out: &Path) -> Result<(), Failure> {
    let s = digitus::scenario::load_file(path)?;
    let seed = seed.unwrap_or(s.seed);
    let motor = s.sweep.motor_angles_deg();
    let acq = |e: digitus::instrument::InstrumentError| other(anyhow!("acquisition: {e}"));
    let (laser_truth, _, laser) = acquire_laser_clouds(&s, seed).map_err(acq)?;
    let (wl_truth, _, wl) = acquire_white_light_clouds(&s, seed).map_err(acq)?;
    let incl = Phalanx::ALL
        .map(|p| read_inclinometer(&s, seed, p))
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(acq)?;
    let nominal = nominal_truth(&s).map_err(|e| other(anyhow!(e)))?;

    let mut files = Vec::new();
    for (k, clouds) in laser.iter().enumerate() {
        let cloud = PlyCloud {
            points: clouds.iter().flatten().copied().collect(),
            labels: Some(
                clouds
                    .iter()
                    .enumerate()
                    .flat_map(|(j, c)| std::iter::repeat_n(j as i32, c.len()))
                    .collect(),
            ),
            colours: None,
            comments: vec![format!(
                "digitus dataset: laser, pose {k}, motor {}°",
                motor[k]
            )],
        };
        let name = format!("laser/pose_{k:02}.ply");
        write_atomic(&out.join(&name), &write_ply(&cloud, false).map_err(other)?).map_err(other)?;
        files.push(json!({"source": "laser", "pose": k, "motor_deg": motor[k], "path": name}));
    }
    for (k, (points, colours)) in wl.iter().enumerate() {
        let cloud = PlyCloud {
            points: points.clone(),
            labels: None,
            colours: Some(colours.clone()),
            comments: vec![format!(
                "digitus dataset: white light, pose {k}, motor {}°",
                motor[k]
            )],
        };
        let name = format!("white_light/pose_{k:02}.ply");
        write_atomic(&out.join(&name), &write_ply(&cloud, false).map_err(other)?).map_err(other)?;
        files
            .push(json!({"source": "white_light", "pose": k, "motor_deg": motor[k], "path": name}));
    }
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(["motor_deg", "mounting", "inclination_deg"])
        .map_err(other)?;
    for (j, run) in incl.iter().enumerate() {
        for (k, r) in run.readings_deg.iter().enumerate() {
            csv.write_record([
                format!("{}", motor[k]),
                Phalanx::ALL[j].name().to_string(),
                r.map(|v| format!("{v}")).unwrap_or_default(),
            ])
            .map_err(other)?;
        }
    }
    write_atomic(
        &out.join("inclinometer.csv"),
        &csv.into_inner().map_err(|e| other(anyhow!("{e}")))?,
    )
    .map_err(other)?;
    let f = NominalFinger::from_scenario(&s);
    let manifest = json!({
        "dataset": s.name,
        "finger": {
            "radius_mm": f.radius_mm,
            "length_mm": f.length_mm,
            "phalanges": ["proximal", "medial", "distal"],
        },
        "paints": {
            "proximal": s.instruments.white_light.colours[0],
            "medial": s.instruments.white_light.colours[1],
            "distal": s.instruments.white_light.colours[2],
            "base": s.instruments.white_light.colours[3],
            "table": s.instruments.white_light.colours[4],
        },
        "motor_deg": motor,
        "files": files,
        "inclinometer": {"path": "inclinometer.csv", "columns": ["motor_deg", "mounting", "inclination_deg"]},
        "estimates": "score with `digitus score DIR --estimates EST.json`: {\"poses\":[{\"source\":\"laser\"|\"white_light\",\"motor_deg\":…,\"joint_deg\":{\"proximal\":…,\"medial\":…,\"distal\":…}}, …]}",
    });
    write_atomic(
        &out.join("manifest.json"),
        &serde_json::to_vec_pretty(&manifest).map_err(other)?,
    )
    .map_err(other)?;
    let nominal_deg = nominal.joint_deg();
    let truth = Truth {
        scenario: s.clone(),
        seed,
        motor_deg: motor.clone(),
        laser_joint_deg: truth_deg(&laser_truth),
        white_light_joint_deg: truth_deg(&wl_truth),
        inclinometer_joint_deg: [0, 1, 2].map(|j| truth_deg(&incl[j].sweep)),
        nominal_joint_deg: nominal_deg,
    };
    write_atomic(
        &out.join("truth").join("truth.json"),
        &serde_json::to_vec_pretty(&truth).map_err(other)?,
    )
    .map_err(other)?;
    outln!(
        "{} — seed {seed}: {} laser and {} white-light clouds, inclinometer.csv and manifest.json in {}; the truth in {}",
        s.name,
        laser.len(),
        wl.len(),
        out.display(),
        out.join("truth").display()
    );
    Ok(())
}

fn read_json(path: &Path) -> Result<Value, Failure> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("{}: cannot read", path.display()))
        .map_err(input)?;
    serde_json::from_slice(&bytes)
        .with_context(|| format!("{}: expected JSON", path.display()))
        .map_err(input)
}

/// The estimates of one source, per pose of the sweep, with a reason for every pose that has
/// none (missing, malformed, duplicated).
fn estimates_of(
    file: &str,
    entries: &[Value],
    source: &str,
    motor: &[f64],
    problems: &mut Vec<String>,
) -> Vec<Result<ExternalPose, String>> {
    let mut out: Vec<Option<Result<ExternalPose, String>>> = vec![None; motor.len()];
    let mut first: Vec<Option<usize>> = vec![None; motor.len()];
    for (i, e) in entries.iter().enumerate() {
        let at = format!("{file}: poses[{i}]");
        let found = |v: Option<&Value>| v.map_or("nothing".to_string(), |v| v.to_string());
        let src = e.get("source").and_then(Value::as_str);
        if !matches!(src, Some("laser" | "white_light")) {
            // Reported once, with the laser's pass.
            if source == "laser" {
                problems.push(format!(
                    "{at}: expected \"source\": \"laser\" or \"white_light\", found {}",
                    found(e.get("source"))
                ));
            }
            continue;
        }
        if src != Some(source) {
            continue;
        }
        let Some(m) = e.get("motor_deg").and_then(Value::as_f64) else {
            problems.push(format!(
                "{at}: expected a number \"motor_deg\", found {}",
                found(e.get("motor_deg"))
            ));
            continue;
        };
        let Some(k) = motor.iter().position(|x| (x - m).abs() < 1e-6) else {
            problems.push(format!(
                "{at}: motor_deg {m} is not a pose of the sweep ({motor:?})"
            ));
            continue;
        };
        let parsed = e
            .get("joint_deg")
            .ok_or_else(|| format!("{at}: joint_deg: missing"))
            .and_then(|j| joint_deg_of(j, &format!("{at}: joint_deg")))
            .and_then(|joint_deg| {
                let axes = match e.get("axes") {
                    None | Some(Value::Null) => None,
                    Some(a) => Some(axes_of(a).map_err(|why| format!("{at}: axes: {why}"))?),
                };
                Ok(ExternalPose { joint_deg, axes })
            });
        out[k] = Some(match first[k] {
            Some(f) => Err(format!(
                "{file}: two estimates for {source} at {m}°: poses[{f}] and poses[{i}]"
            )),
            None => parsed,
        });
        first[k].get_or_insert(i);
    }
    out.into_iter()
        .enumerate()
        .map(|(k, r)| {
            r.unwrap_or_else(|| Err(format!("{file}: no estimate for {source} at {}°", motor[k])))
        })
        .collect()
}

fn axes_of(a: &Value) -> Result<[[f64; 3]; 3], String> {
    let a = a
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or("expected three [x, y, z] directions (proximal, medial, distal)")?;
    let v = |x: &Value| -> Result<[f64; 3], String> {
        let x = x.get("direction").unwrap_or(x);
        let c = x
            .as_array()
            .filter(|c| c.len() == 3 && c.iter().all(|v| v.as_f64().is_some_and(f64::is_finite)))
            .ok_or_else(|| format!("expected [x, y, z], found {x}"))?;
        Ok([0, 1, 2].map(|i| c[i].as_f64().unwrap()))
    };
    Ok([v(&a[0])?, v(&a[1])?, v(&a[2])?])
}

fn inclinometer_of(path: &Path, motor: &[f64]) -> Result<[Vec<Option<f64>>; 3], Failure> {
    let mut r = csv::Reader::from_path(path)
        .with_context(|| format!("{}: cannot read", path.display()))
        .map_err(input)?;
    let mut out: [Vec<Option<f64>>; 3] = std::array::from_fn(|_| vec![None; motor.len()]);
    for (i, rec) in r.records().enumerate() {
        let rec = rec
            .with_context(|| format!("{}: row {}", path.display(), i + 2))
            .map_err(input)?;
        let bad = |what: &str| {
            input(anyhow!(
                "{}: row {}: expected {what}, found `{}`",
                path.display(),
                i + 2,
                rec.iter().collect::<Vec<_>>().join(",")
            ))
        };
        let m: f64 = rec
            .get(0)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| bad("a motor_deg"))?;
        let k = motor
            .iter()
            .position(|x| (x - m).abs() < 1e-6)
            .ok_or_else(|| bad("a motor angle of the sweep"))?;
        let j = Phalanx::ALL
            .iter()
            .position(|p| Some(p.name()) == rec.get(1))
            .ok_or_else(|| bad("a mounting: proximal, medial or distal"))?;
        out[j][k] = match rec.get(2).unwrap_or("") {
            "" => None,
            v => Some(v.parse().map_err(|_| bad("an inclination_deg"))?),
        };
    }
    Ok(out)
}

pub(crate) fn score(
    dir: &Path,
    estimates: &Path,
    out: Option<PathBuf>,
    recording: &super::recording::RecordingArgs,
) -> Result<(), Failure> {
    let truth_path = dir.join("truth").join("truth.json");
    let truth: Truth = serde_json::from_value(read_json(&truth_path)?)
        .with_context(|| format!("{}: expected a digitus dataset truth", truth_path.display()))
        .map_err(input)?;
    let s = &truth.scenario;
    let motor = &truth.motor_deg;
    let est = read_json(estimates)?;
    let file = estimates.display().to_string();
    let entries = est
        .get("poses")
        .and_then(Value::as_array)
        .ok_or_else(|| input(anyhow!("{file}: expected {{\"poses\": [ … ]}} at the top")))?;
    let mut problems = Vec::new();
    let laser = estimates_of(&file, entries, "laser", motor, &mut problems);
    let wl = estimates_of(&file, entries, "white_light", motor, &mut problems);
    for p in &problems {
        eprintln!("warning: {p}");
    }
    let readings = inclinometer_of(&dir.join("inclinometer.csv"), motor)?;
    let sweep = |r: &[Result<ExternalPose, String>], t: &[[f64; 3]]| SourceSweep {
        angles: external_angles(r),
        truth_deg: t.to_vec(),
        points: vec![None; r.len()],
    };
    let incl = inclinometer_sweep(
        [0, 1, 2].map(|j| readings[j].as_slice()),
        [0, 1, 2].map(|j| truth.inclinometer_joint_deg[j].as_slice()),
    );
    let mut report = report_from(
        s,
        truth.seed,
        [
            sweep(&laser, &truth.laser_joint_deg),
            sweep(&wl, &truth.white_light_joint_deg),
            incl,
        ],
        &truth.nominal_joint_deg,
    );
    report.estimates = Some(format!("estimates: {file}"));
    report.estimate_problems = problems;
    let out = out.unwrap_or_else(|| dir.join("score"));
    // No clouds or fits here: the recording holds the numbers and the summary.
    let rec = super::recording::Recording::start(
        recording,
        &out,
        &format!("{} seed {} (scored estimates)", s.name, truth.seed),
        digitus::report::run_blueprint(),
    )?;
    super::run::write_outputs(&report, &out)?;
    super::run::print_recording(super::run::log_recording(rec, &report, None)?);
    Ok(())
}
