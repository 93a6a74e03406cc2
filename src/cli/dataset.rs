//! `digitus dataset` and `digitus score`: the acquisition runs of `run` as files for any
//! reconstructor, and the scoring of its estimates against the truth kept apart.
//!
//! A dataset folder holds `manifest.json` (every file with its source, pose and motor angle;
//! the finger's nominal radii and lengths; the paints), `laser/pose_KK.ply` (`x y z label`),
//! `white_light/pose_KK.ply` (`x y z red green blue`), `inclinometer.csv`
//! (`motor_deg,mounting,inclination_deg`) and, separately, `truth/truth.json` (the scenario,
//! the seed and every run's true joint angles): hand out the folder without `truth/`.

use std::path::{Path, PathBuf};

use anyhow::Context;

use digitus::exchange::{
    DatasetTruth, ESTIMATES_HELP, INCLINOMETER_COLUMNS, Manifest, ManifestFile, ManifestFinger,
    ManifestTable, Paints, PlyCloud, PlyEncoding, read_estimates, read_inclinometer_csv,
    to_sorted_json_pretty, write_inclinometer_csv, write_ply,
};
use digitus::reconstruct::{NominalFinger, estimate_angles};
use digitus::run::{acquire, nominal_truth, truth_deg};
use digitus::score::{SourceSweep, inclinometer_sweep, report_from};
use digitus::{PerPhalanx, PerSource, Phalanx, Source};

use super::{Failure, write_atomic};

fn other(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Other(e.into())
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

pub(crate) fn dataset(path: &Path, seed: Option<u64>, out: &Path) -> Result<(), Failure> {
    let _lock = super::output::lock_folder(out).map_err(input)?;
    let s = digitus::scenario::load_file(path)?;
    let seed = seed.unwrap_or(s.seed);
    let motor = s.sweep.motor_angles_deg();
    let acquired = acquire(&s, seed).map_err(other)?;
    let nominal = nominal_truth(&s).map_err(other)?;

    let mut files = Vec::new();
    for (source, run, what) in [
        (Source::Laser, &acquired.laser, "laser"),
        (Source::WhiteLight, &acquired.white_light, "white light"),
    ] {
        for (k, cloud) in run.clouds.iter().enumerate() {
            let comments = vec![format!(
                "digitus dataset: {what}, pose {k}, motor {}°",
                motor[k]
            )];
            let bytes = write_ply(
                &PlyCloud::of_pose(cloud, comments),
                PlyEncoding::BinaryLittleEndian,
            )
            .map_err(other)?;
            let name = format!("{source}/pose_{k:02}.ply");
            write_atomic(&out.join(&name), &bytes).map_err(other)?;
            files.push(ManifestFile {
                source,
                pose: k,
                motor_deg: motor[k],
                path: name,
            });
        }
    }
    let readings = acquired
        .inclinometer
        .as_ref()
        .map(|r| r.readings_deg.as_slice());
    let csv = write_inclinometer_csv(&motor, readings).map_err(other)?;
    write_atomic(&out.join("inclinometer.csv"), &csv).map_err(other)?;
    let f = NominalFinger::from_scenario(&s);
    let manifest = Manifest {
        dataset: s.name.clone(),
        finger: ManifestFinger {
            radius_mm: f.radius_mm,
            length_mm: f.length_mm,
            phalanges: Phalanx::ALL,
        },
        paints: Paints::of(&s.instruments.white_light.colours),
        motor_deg: motor.clone(),
        files,
        inclinometer: ManifestTable {
            path: "inclinometer.csv",
            columns: INCLINOMETER_COLUMNS,
        },
        estimates: ESTIMATES_HELP,
    };
    write_atomic(
        &out.join("manifest.json"),
        to_sorted_json_pretty(&manifest).as_bytes(),
    )
    .map_err(other)?;
    let truth = DatasetTruth {
        scenario: s.clone(),
        seed,
        motor_deg: motor.clone(),
        laser_joint_deg: truth_deg(&acquired.laser.truth),
        white_light_joint_deg: truth_deg(&acquired.white_light.truth),
        inclinometer_joint_deg: acquired
            .inclinometer
            .as_ref()
            .map(|r| truth_deg(&r.unloaded))
            .into_array(),
        inclinometer_loaded_joint_deg: acquired
            .inclinometer
            .as_ref()
            .map(|r| truth_deg(&r.sweep))
            .into_array(),
        nominal_joint_deg: nominal.joint_deg(),
    };
    write_atomic(
        &out.join("truth").join("truth.json"),
        &serde_json::to_vec_pretty(&truth).map_err(other)?,
    )
    .map_err(other)?;
    outln!(
        "{} — seed {seed}: {} laser and {} white-light clouds, inclinometer.csv and manifest.json in {}; the truth in {}",
        s.name,
        acquired.laser.clouds.len(),
        acquired.white_light.clouds.len(),
        out.display(),
        out.join("truth").display()
    );
    Ok(())
}

fn read(path: &Path, limit: digitus::input::Limit) -> Result<Vec<u8>, Failure> {
    digitus::input::read(path, limit)
        .with_context(|| format!("{}: cannot read", path.display()))
        .map_err(input)
}

pub(crate) fn score(
    dir: &Path,
    estimates: &Path,
    out: Option<PathBuf>,
    recording: &super::recording::RecordingArgs,
) -> Result<(), Failure> {
    let truth_path = dir.join("truth").join("truth.json");
    let truth = DatasetTruth::read(
        &read(&truth_path, digitus::input::DOCUMENT)?,
        &truth_path.display().to_string(),
    )
    .map_err(input)?;
    let s = &truth.scenario;
    let motor = &truth.motor_deg;
    let file = estimates.display().to_string();
    let est =
        read_estimates(&read(estimates, digitus::input::DOCUMENT)?, &file, motor).map_err(input)?;
    for p in &est.problems {
        eprintln!("warning: {p}");
    }
    let csv_path = dir.join("inclinometer.csv");
    let readings = read_inclinometer_csv(
        &read(&csv_path, digitus::input::TABLE)?,
        &csv_path.display().to_string(),
        motor,
    )
    .map_err(input)?;
    let sweep =
        |r: &[Result<digitus::reconstruct::PoseEstimate, String>], t: &[[f64; 3]]| SourceSweep {
            angles: estimate_angles(r),
            truth_deg: t.to_vec(),
            points: vec![None; r.len()],
        };
    let mount_truth = PerPhalanx::from_array(truth.inclinometer_joint_deg.clone());
    let mut inclinometer = inclinometer_sweep(
        readings.as_ref().map(Vec::as_slice),
        mount_truth.as_ref().map(Vec::as_slice),
    );
    // A pose without an inclination is one whose cell the file leaves empty: say so, with the
    // file, the motor angle and the mounting, rather than guess why the sensor read none.
    for (k, a) in inclinometer.angles.iter_mut().enumerate() {
        let empty: Vec<&str> = Phalanx::ALL
            .iter()
            .filter(|&&p| readings[p][k].is_none())
            .map(|p| p.name())
            .collect();
        if a.is_err() && !empty.is_empty() {
            *a = Err(format!(
                "{}: no inclination_deg at {}° on the {} mounting{} (the cell is empty: the \
                 sensor read none)",
                csv_path.display(),
                motor[k],
                empty.join(" and "),
                if empty.len() > 1 { "s" } else { "" }
            ));
        }
    }
    let mut report = report_from(
        s,
        truth.seed,
        PerSource {
            laser: sweep(&est.laser, &truth.laser_joint_deg),
            white_light: sweep(&est.white_light, &truth.white_light_joint_deg),
            inclinometer,
        },
        &truth.nominal_joint_deg,
    );
    report.estimates = Some(format!("estimates: {file}"));
    report.estimate_problems = est.problems;
    let out = out.unwrap_or_else(|| dir.join("score"));
    let _lock = super::output::lock_folder(&out).map_err(input)?;
    // No clouds or fits here: the recording holds the numbers and the summary.
    let rec = super::recording::Recording::start(
        recording,
        &out,
        &format!("{} seed {} (scored estimates)", s.name, truth.seed),
        digitus::report::run_blueprint(),
    )?;
    super::run::write_outputs(&report, &out)?;
    super::run::print_recording(super::run::log_recording(rec, &report, None)?);
    super::run::some_failed(&report)
}
