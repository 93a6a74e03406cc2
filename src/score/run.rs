//! One `digitus run`: an acquisition run per source (laser, white light, the inclinometer's
//! three mountings), each its own physical sweep; every pose reconstructed; scored against the
//! truth of the source's own run.
//!
//! Definitions, the same for every source and for truth:
//! - medial and distal: relative rotations (laser, white light: between the fitted axes;
//!   inclinometer: the difference of two phalanges' inclinations, each from its own mounting's
//!   sweep);
//! - proximal: the rotation since the sweep's reference pose (the first the source measured).
//!   The truth of a source's pose is its own run's truth, proximal relative to the same pose;
//!   for the inclinometer each phalanx's truth comes from the sweep its mounting rode.
//! - "truth" in the logistic and fingertip sections is the nominal finger (no run-to-run
//!   variation, `RunConditions::nominal`): the finger as designed, the analogue of Table 1.

use rayon::prelude::*;
use serde::Serialize;

use super::error::ScoreError;
use super::fingertip::{fingertip_at, fingertip_mm};
use super::logistic::{LogisticFit, fit_logistic};
use super::per_phalanx::PerPhalanx;
use super::ranges::{MotionRange, motion_ranges};
use super::reproduction::{Reproduction, reproduction};
use super::scene::{RunScene, ScannerScene};
use super::stats::{ErrorStats, sample_std_dev};
use crate::instrument::Instrument;
use crate::instrument::{acquire_laser_clouds, acquire_white_light_clouds, read_inclinometer};
use crate::paper::{Logistic, TABLE1};
use crate::physics::{RunConditions, TruthSweep, simulate_sweep};
use crate::reconstruct::{
    ExternalPose, ExternalReconstructor, FittedAxis, NominalFinger, Pipeline, PoseCloud, View,
    sweep_angles_of,
};
use crate::scenario::{Phalanx, Scenario};

/// The sources, in report order.
pub const SOURCES: [&str; 3] = ["laser", "white_light", "inclinometer"];

/// The rotating threshold of the motion ranges, degrees per degree (see `ranges.rs`).
pub const RANGE_THRESHOLD: f64 = 0.05;

/// One source at one pose.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SourcePose {
    pub truth_deg: PerPhalanx<f64>,
    pub measured_deg: Option<PerPhalanx<f64>>,
    pub error_deg: Option<PerPhalanx<f64>>,
    /// Why the pose was not measured, if it was not.
    pub failure: Option<String>,
    /// Points each phalanx's fit saw (scanners with the built-in pipeline; not written).
    #[serde(skip)]
    pub points: Option<PerPhalanx<usize>>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct Sources<T> {
    pub laser: T,
    pub white_light: T,
    pub inclinometer: T,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseReport {
    pub motor_deg: f64,
    pub sources: Sources<SourcePose>,
    /// Fig. 11: sample standard deviation (n − 1) of the sources' measured angles; None where
    /// fewer than two sources measured.
    pub std_dev_deg: PerPhalanx<Option<f64>>,
    /// Run-to-run repeatability: sample standard deviation of the three runs' true angles.
    pub truth_std_dev_deg: PerPhalanx<Option<f64>>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub std_dev_mean_deg: PerPhalanx<Option<f64>>,
    pub std_dev_peak_deg: PerPhalanx<Option<f64>>,
    pub rms_error_deg: Sources<PerPhalanx<Option<f64>>>,
    pub error_deg: Sources<PerPhalanx<Option<ErrorStats>>>,
    /// Mean over the poses of the runs' truth spread: what repeatability alone contributes to
    /// Fig. 11.
    pub repeatability_std_dev_mean_deg: PerPhalanx<Option<f64>>,
    pub failed_poses: usize,
}

/// Fitted logistic laws, per phalanx (None where the fit failed or too few poses measured).
pub type Laws = PerPhalanx<Option<LogisticFit>>;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogisticReport {
    pub truth: Laws,
    pub laser: Laws,
    pub white_light: Laws,
    pub inclinometer: Laws,
    /// Table 1, for comparison.
    pub paper: PerPhalanx<Logistic>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RangesReport {
    pub threshold_deg_per_deg: f64,
    pub truth: Option<Vec<MotionRange>>,
    pub laser: Option<Vec<MotionRange>>,
    pub white_light: Option<Vec<MotionRange>>,
    pub inclinometer: Option<Vec<MotionRange>>,
    /// Table 1's curves through the same rule, and the paper's five ranges as stated.
    pub table1: Vec<MotionRange>,
    pub paper: Vec<MotionRange>,
}

/// Eq. 11 at one pose (from the measured angles) and eq. 12 (from the fitted laws), mm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FingertipPose {
    pub motor_deg: f64,
    pub truth_mm: Option<[f64; 2]>,
    pub laser_mm: Option<[f64; 2]>,
    pub white_light_mm: Option<[f64; 2]>,
    pub inclinometer_mm: Option<[f64; 2]>,
    pub truth_law_mm: Option<[f64; 2]>,
    pub table1_law_mm: [f64; 2],
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    pub scenario: String,
    pub seed: u64,
    pub method: crate::scenario::FitMethod,
    pub poses: Vec<PoseReport>,
    pub summary: Summary,
    pub logistic: LogisticReport,
    pub ranges: RangesReport,
    pub fingertip: Vec<FingertipPose>,
    /// The run beside Fig. 11 and Table 1.
    pub reproduction: Reproduction,
    /// Where the scanners' angles came from when not from the built-in pipeline (`digitus
    /// score --estimates`, `--reconstructor`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimates: Option<String>,
    /// Estimate entries that belong to no pose (malformed source or motor angle), each with
    /// the file, the entry's index and what was expected.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub estimate_problems: Vec<String>,
}

/// One source's sweep as scoring needs it: the measured angles per pose (proximal relative to
/// the source's first measured pose; Err where the pose failed, with the reason), the true
/// joint angles of the source's run (absolute, degrees: the proximal is made relative to the
/// same reference pose when scored), and the points each phalanx's fit saw (scanners).
#[derive(Clone, Debug, PartialEq)]
pub struct SourceSweep {
    pub angles: Vec<Result<[f64; 3], String>>,
    pub truth_deg: Vec<[f64; 3]>,
    pub points: Vec<Option<[usize; 3]>>,
}

impl SourceSweep {
    /// The reference pose: the first the source measured.
    fn reference(&self) -> usize {
        self.angles.iter().position(Result::is_ok).unwrap_or(0)
    }

    /// The truth in the shared definition: proximal relative to the reference pose.
    fn truth(&self) -> Vec<[f64; 3]> {
        let p0 = self.truth_deg.get(self.reference()).map_or(0.0, |t| t[0]);
        self.truth_deg
            .iter()
            .map(|t| [t[0] - p0, t[1], t[2]])
            .collect()
    }
}

type Measured = SourceSweep;

/// A scanner's fitted axes per pose (None where the pose failed), for the scene.
type Fits = Vec<Option<[FittedAxis; 3]>>;

fn deg(v: [f64; 3]) -> [f64; 3] {
    v.map(f64::to_degrees)
}

/// A run's true joint angles per pose, degrees.
pub fn truth_deg(t: &TruthSweep) -> Vec<[f64; 3]> {
    t.poses.iter().map(|p| deg(p.joints)).collect()
}

/// Truth joints in degrees, proximal relative to pose `reference`.
fn relative_truth(t: &TruthSweep, reference: usize) -> Vec<[f64; 3]> {
    let p0 = t.poses[reference].joints[0];
    t.poses
        .iter()
        .map(|p| deg([p.joints[0] - p0, p.joints[1], p.joints[2]]))
        .collect()
}

/// The inclinometer as a source: phalanx j's inclination read on mounting j's sweep; the joint
/// angles are differences of inclinations (the proximal one relative to the first pose read),
/// and each joint's truth is its angle on the sweep of the mounting that measured it.
pub fn inclinometer_sweep(
    readings: [&[Option<f64>]; 3],
    mount_truth_deg: [&[[f64; 3]]; 3],
) -> SourceSweep {
    let n = readings[0].len();
    let reading = |j: usize, k: usize| readings[j].get(k).copied().flatten();
    let reference = (0..n).find(|&k| reading(0, k).is_some());
    let angles = (0..n)
        .map(
            |k| match (reference, reading(0, k), reading(1, k), reading(2, k)) {
                (Some(r), Some(p), Some(m), Some(d)) => {
                    Ok([p - reading(0, r).unwrap_or(p), m - p, d - m])
                }
                _ => {
                    Err("gravity has no component in the flexion plane: no inclination".to_string())
                }
            },
        )
        .collect();
    let truth_deg = (0..n)
        .map(|k| {
            [
                mount_truth_deg[0][k][0],
                mount_truth_deg[1][k][1],
                mount_truth_deg[2][k][2],
            ]
        })
        .collect();
    SourceSweep {
        angles,
        truth_deg,
        points: vec![None; n],
    }
}

fn scanner(
    truth: &TruthSweep,
    clouds: &[PoseCloud],
    pipeline: &Pipeline<'_>,
) -> Result<(Measured, Fits), ScoreError> {
    let sweep = pipeline.sweep(clouds);
    let fits = sweep
        .poses
        .iter()
        .map(|p| p.fit.as_ref().ok().map(|f| f.axes.clone()))
        .collect();
    let angles = sweep
        .poses
        .iter()
        .enumerate()
        .map(|(k, p)| match &p.fit {
            Err(e) => Err(e.to_string()),
            Ok(_) => sweep
                .angles
                .as_ref()
                .and_then(|a| a.joint_deg[k])
                .ok_or_else(|| "no angles".to_string()),
        })
        .collect();
    let points = sweep
        .poses
        .iter()
        .map(|p| p.split.map(|s| s.points))
        .collect();
    Ok((
        Measured {
            angles,
            truth_deg: truth_deg(truth),
            points,
        },
        fits,
    ))
}

fn acquisition(e: impl std::fmt::Display) -> ScoreError {
    ScoreError::Acquisition(e.to_string())
}

fn laws_of(theta: &[f64], rows: &[Option<[f64; 3]>]) -> Laws {
    let fit = |j: usize| {
        let (t, y): (Vec<f64>, Vec<f64>) = theta
            .iter()
            .zip(rows)
            .filter_map(|(t, r)| r.map(|r| (*t, r[j])))
            .unzip();
        fit_logistic(&t, &y).ok()
    };
    PerPhalanx::from_array([fit(0), fit(1), fit(2)])
}

fn ranges_of(laws: &Laws) -> Option<Vec<MotionRange>> {
    let l = [laws.proximal?, laws.medial?, laws.distal?].map(|f| f.coefficients);
    Some(motion_ranges(&l, RANGE_THRESHOLD, 0.0, 180.0, 0.5))
}

fn mean_and_peak(values: impl Iterator<Item = Option<f64>>) -> (Option<f64>, Option<f64>) {
    let v: Vec<f64> = values.flatten().collect();
    if v.is_empty() {
        return (None, None);
    }
    (
        Some(v.iter().sum::<f64>() / v.len() as f64),
        Some(v.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
    )
}

/// The nominal finger's sweep (no run-to-run variation): the "truth" of the laws and the
/// fingertip. It depends on the scenario alone, so a study computes it once for all trials.
#[derive(Clone, Debug)]
pub struct NominalTruth(TruthSweep);

impl NominalTruth {
    pub fn sweep(&self) -> &TruthSweep {
        &self.0
    }

    /// Its joint angles per pose, degrees, proximal relative to the first pose.
    pub fn joint_deg(&self) -> Vec<[f64; 3]> {
        relative_truth(&self.0, 0)
    }
}

/// Simulates the nominal finger's sweep.
pub fn nominal_truth(s: &Scenario) -> Result<NominalTruth, ScoreError> {
    let motor = s.sweep.motor_angles_deg();
    simulate_sweep(s, &RunConditions::nominal(motor.len()))
        .map(NominalTruth)
        .map_err(acquisition)
}

/// Runs every source's acquisition, reconstructs and scores.
pub fn score_run(s: &Scenario, seed: u64) -> Result<RunReport, ScoreError> {
    score_runs(s, seed, None, None, false).map(|(r, _)| r)
}

/// [`score_run`] with the nominal sweep given (or simulated if None) and the scanners' poses
/// reconstructed by an external program instead of the built-in pipeline (if given).
pub fn score_run_using(
    s: &Scenario,
    seed: u64,
    nominal: Option<&NominalTruth>,
    external: Option<&ExternalReconstructor>,
) -> Result<RunReport, ScoreError> {
    score_runs(s, seed, nominal, external, false).map(|(r, _)| r)
}

/// [`score_run_using`], keeping what the run saw (clouds, fits, the true fingers) for the
/// recording.
pub fn score_run_scene(
    s: &Scenario,
    seed: u64,
    nominal: Option<&NominalTruth>,
    external: Option<&ExternalReconstructor>,
) -> Result<(RunReport, RunScene), ScoreError> {
    let (report, scene) = score_runs(s, seed, nominal, external, true)?;
    Ok((report, scene.expect("the scene was asked for")))
}

/// The nominal geometry handed to an external reconstructor, as JSON.
pub fn geometry_json(s: &Scenario, instrument: Instrument) -> serde_json::Value {
    let f = NominalFinger::from_scenario(s);
    serde_json::json!({
        "instrument": instrument.name(),
        "radius_mm": f.radius_mm,
        "length_mm": f.length_mm,
        "paints": s.instruments.white_light.colours,
    })
}

/// One scanner's sweep through an external program, pose by pose.
fn external_scanner(
    s: &Scenario,
    truth: &TruthSweep,
    clouds: &[PoseCloud],
    instrument: Instrument,
    ext: &ExternalReconstructor,
) -> Result<(Measured, Fits), ScoreError> {
    let io = |e: std::io::Error| ScoreError::Input(format!("external reconstructor: {e}"));
    let dir = tempfile::Builder::new()
        .prefix("digitus-reconstructor-")
        .tempdir()
        .map_err(io)?;
    let geometry = dir.path().join("geometry.json");
    std::fs::write(&geometry, geometry_json(s, instrument).to_string()).map_err(io)?;
    let results: Vec<Result<ExternalPose, String>> = clouds
        .par_iter()
        .enumerate()
        .map(|(k, c)| ext.pose(c, k, &geometry, dir.path()))
        .collect();
    Ok((
        Measured {
            angles: external_angles(&results),
            truth_deg: truth_deg(truth),
            points: vec![None; clouds.len()],
        },
        vec![None; clouds.len()],
    ))
}

/// The external poses' joint angles in the shared definition (see `reconstruct::external`).
pub fn external_angles(results: &[Result<ExternalPose, String>]) -> Vec<Result<[f64; 3], String>> {
    let reference = results.iter().position(Result::is_ok);
    let all_axes = results
        .iter()
        .all(|r| r.as_ref().map_or(true, |p| p.axes.is_some()));
    let swept = if all_axes {
        let dirs: Vec<Option<[[f64; 3]; 3]>> = results
            .iter()
            .map(|r| r.as_ref().ok().and_then(|p| p.axes))
            .collect();
        sweep_angles_of(&dirs)
    } else {
        None
    };
    results
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let p = r.as_ref().map_err(Clone::clone)?;
            match &swept {
                // Axes from every pose: the angles are read from them as from the built-in
                // pipeline's, about the sweep's finger plane.
                Some(a) => a.joint_deg[k].ok_or_else(|| "no angles".to_string()),
                None => {
                    let r0 = reference.and_then(|i| results[i].as_ref().ok());
                    let p0 = r0.map_or(0.0, |r| r.joint_deg[0]);
                    Ok([p.joint_deg[0] - p0, p.joint_deg[1], p.joint_deg[2]])
                }
            }
        })
        .collect()
}

/// [`score_run`] with the nominal sweep already simulated (the same for every seed).
pub fn score_run_with(
    s: &Scenario,
    seed: u64,
    nominal: &NominalTruth,
) -> Result<RunReport, ScoreError> {
    score_runs(s, seed, Some(nominal), None, false).map(|(r, _)| r)
}

fn score_runs(
    s: &Scenario,
    seed: u64,
    given: Option<&NominalTruth>,
    external: Option<&ExternalReconstructor>,
    keep_scene: bool,
) -> Result<(RunReport, Option<RunScene>), ScoreError> {
    let finger = NominalFinger::from_scenario(s);
    let paints = s.instruments.white_light.colours;

    // The acquisitions are independent runs, each on its own streams: run them side by side.
    let (laser, (white, (inclino, nominal))) = rayon::join(
        || acquire_laser_clouds(s, seed),
        || {
            rayon::join(
                || acquire_white_light_clouds(s, seed),
                || {
                    rayon::join(
                        || {
                            Phalanx::ALL
                                .par_iter()
                                .map(|&p| read_inclinometer(s, seed, p))
                                .collect::<Result<Vec<_>, _>>()
                        },
                        || match given {
                            Some(n) => Ok(n.clone()),
                            None => nominal_truth(s),
                        },
                    )
                },
            )
        },
    );
    let (laser, white, inclino, nominal) = (
        laser.map_err(acquisition)?,
        white.map_err(acquisition)?,
        inclino.map_err(acquisition)?,
        nominal?.0,
    );

    let laser_pipeline = Pipeline {
        finger,
        settings: (&s.reconstruct).into(),
        view: View::Complete,
        paints: &paints,
    };
    let wl_pipeline = Pipeline {
        view: View::Partial,
        ..laser_pipeline.clone()
    };
    let (laser_truth, laser_frame, laser_clouds) = laser;
    let (wl_truth, wl_rig, wl_clouds) = white;
    let laser_clouds: Vec<PoseCloud> = laser_clouds.into_iter().map(PoseCloud::Labelled).collect();
    let wl_clouds: Vec<PoseCloud> = wl_clouds
        .into_iter()
        .map(|(points, colours)| PoseCloud::Coloured { points, colours })
        .collect();
    let ((measured_laser, laser_fits), (measured_wl, wl_fits)) = match external {
        None => (
            scanner(&laser_truth, &laser_clouds, &laser_pipeline)?,
            scanner(&wl_truth, &wl_clouds, &wl_pipeline)?,
        ),
        Some(ext) => (
            external_scanner(s, &laser_truth, &laser_clouds, Instrument::Laser, ext)?,
            external_scanner(s, &wl_truth, &wl_clouds, Instrument::WhiteLight, ext)?,
        ),
    };

    // The inclinometer: phalanx j's inclination from mounting j's sweep.
    let mount_truth: Vec<Vec<[f64; 3]>> = inclino.iter().map(|r| truth_deg(&r.sweep)).collect();
    let measured_incl = inclinometer_sweep(
        [0, 1, 2].map(|j| inclino[j].readings_deg.as_slice()),
        [0, 1, 2].map(|j| mount_truth[j].as_slice()),
    );
    let nominal_deg = NominalTruth(nominal).joint_deg();
    let mut report = report_from(
        s,
        seed,
        [measured_laser, measured_wl, measured_incl],
        &nominal_deg,
    );
    report.estimates = external.map(|e| format!("reconstructor: {}", e.argv.join(" ")));
    let scene = keep_scene.then(|| RunScene {
        laser: ScannerScene {
            frame: laser_frame,
            truth: laser_truth,
            clouds: laser_clouds,
            fits: laser_fits,
        },
        white_light: ScannerScene {
            frame: wl_rig.frame,
            truth: wl_truth,
            clouds: wl_clouds,
            fits: wl_fits,
        },
        inclinometer: <[TruthSweep; 3]>::try_from(
            inclino.into_iter().map(|r| r.sweep).collect::<Vec<_>>(),
        )
        .expect("one run per mounting"),
        finger,
        paints: paints.to_vec(),
    });
    Ok((report, scene))
}

/// The report of a run from its three sources' sweeps and the nominal finger's true angles
/// (degrees, proximal relative to the first pose): what `run` and `score` share.
pub fn report_from(
    s: &Scenario,
    seed: u64,
    sources: [SourceSweep; 3],
    nominal_deg: &[[f64; 3]],
) -> RunReport {
    let finger = NominalFinger::from_scenario(s);
    let motor = s.sweep.motor_angles_deg();
    let n = motor.len();
    let [measured_laser, measured_wl, measured_incl] = sources;
    let truths = [
        measured_laser.truth(),
        measured_wl.truth(),
        measured_incl.truth(),
    ];
    let all = [&measured_laser, &measured_wl, &measured_incl];

    let source_pose = |i: usize, k: usize| {
        let m = all[i];
        let t = truths[i][k];
        match &m.angles[k] {
            Ok(a) => SourcePose {
                truth_deg: PerPhalanx::from_array(t),
                measured_deg: Some(PerPhalanx::from_array(*a)),
                error_deg: Some(PerPhalanx::from_array([0, 1, 2].map(|j| a[j] - t[j]))),
                failure: None,
                points: m.points[k].map(PerPhalanx::from_array),
            },
            Err(e) => SourcePose {
                truth_deg: PerPhalanx::from_array(t),
                measured_deg: None,
                error_deg: None,
                failure: Some(e.clone()),
                points: m.points[k].map(PerPhalanx::from_array),
            },
        }
    };
    let poses: Vec<PoseReport> = (0..n)
        .map(|k| {
            let spread = |j: usize, truth: bool| {
                let v: Vec<f64> = all
                    .iter()
                    .enumerate()
                    .filter_map(|(i, m)| {
                        if truth {
                            Some(truths[i][k][j])
                        } else {
                            m.angles[k].as_ref().ok().map(|a| a[j])
                        }
                    })
                    .collect();
                sample_std_dev(&v)
            };
            PoseReport {
                motor_deg: motor[k],
                sources: Sources {
                    laser: source_pose(0, k),
                    white_light: source_pose(1, k),
                    inclinometer: source_pose(2, k),
                },
                std_dev_deg: PerPhalanx::from_array([0, 1, 2].map(|j| spread(j, false))),
                truth_std_dev_deg: PerPhalanx::from_array([0, 1, 2].map(|j| spread(j, true))),
            }
        })
        .collect();

    let per_source = |f: &dyn Fn(&Measured, usize) -> Option<ErrorStats>| Sources {
        laser: PerPhalanx::from_array([0, 1, 2].map(|j| f(&measured_laser, j))),
        white_light: PerPhalanx::from_array([0, 1, 2].map(|j| f(&measured_wl, j))),
        inclinometer: PerPhalanx::from_array([0, 1, 2].map(|j| f(&measured_incl, j))),
    };
    let stats = |m: &Measured, j: usize| {
        ErrorStats::of(
            m.angles
                .iter()
                .zip(&m.truth())
                .filter_map(|(a, t)| a.as_ref().ok().map(|a| (a[j], t[j]))),
        )
    };
    let error_deg = per_source(&stats);
    let rms = |s: &PerPhalanx<Option<ErrorStats>>| {
        PerPhalanx::from_array(s.to_array().map(|e| e.map(|e| e.rms)))
    };
    let sd = |j: usize| mean_and_peak(poses.iter().map(|p| p.std_dev_deg.to_array()[j]));
    let rep = |j: usize| mean_and_peak(poses.iter().map(|p| p.truth_std_dev_deg.to_array()[j])).0;
    let summary = Summary {
        std_dev_mean_deg: PerPhalanx::from_array([0, 1, 2].map(|j| sd(j).0)),
        std_dev_peak_deg: PerPhalanx::from_array([0, 1, 2].map(|j| sd(j).1)),
        rms_error_deg: Sources {
            laser: rms(&error_deg.laser),
            white_light: rms(&error_deg.white_light),
            inclinometer: rms(&error_deg.inclinometer),
        },
        repeatability_std_dev_mean_deg: PerPhalanx::from_array([0, 1, 2].map(rep)),
        failed_poses: all
            .iter()
            .map(|m| m.angles.iter().filter(|a| a.is_err()).count())
            .sum(),
        error_deg,
    };

    let rows = |m: &Measured| -> Vec<Option<[f64; 3]>> {
        m.angles.iter().map(|a| a.as_ref().ok().copied()).collect()
    };
    let nominal_truth: Vec<Option<[f64; 3]>> = nominal_deg.iter().copied().map(Some).collect();
    let logistic = LogisticReport {
        truth: laws_of(&motor, &nominal_truth),
        laser: laws_of(&motor, &rows(&measured_laser)),
        white_light: laws_of(&motor, &rows(&measured_wl)),
        inclinometer: laws_of(&motor, &rows(&measured_incl)),
        paper: PerPhalanx::from_array(TABLE1),
    };
    let ranges = RangesReport {
        threshold_deg_per_deg: RANGE_THRESHOLD,
        truth: ranges_of(&logistic.truth),
        laser: ranges_of(&logistic.laser),
        white_light: ranges_of(&logistic.white_light),
        inclinometer: ranges_of(&logistic.inclinometer),
        table1: motion_ranges(&TABLE1, RANGE_THRESHOLD, 0.0, 180.0, 0.5),
        paper: crate::paper::MOTION_RANGES
            .iter()
            .map(|&(a, b, rotating)| MotionRange {
                start_deg: a,
                end_deg: b,
                rotating,
            })
            .collect(),
    };
    let law = |l: &Laws| -> Option<[Logistic; 3]> {
        Some([l.proximal?, l.medial?, l.distal?].map(|f| f.coefficients))
    };
    let truth_law = law(&logistic.truth);
    let fingertip = (0..n)
        .map(|k| {
            let tip = |m: &Measured| {
                m.angles[k]
                    .as_ref()
                    .ok()
                    .map(|a| fingertip_mm(finger.length_mm, *a))
            };
            FingertipPose {
                motor_deg: motor[k],
                truth_mm: nominal_truth[k].map(|a| fingertip_mm(finger.length_mm, a)),
                laser_mm: tip(&measured_laser),
                white_light_mm: tip(&measured_wl),
                inclinometer_mm: tip(&measured_incl),
                truth_law_mm: truth_law.map(|l| fingertip_at(finger.length_mm, &l, motor[k])),
                table1_law_mm: fingertip_at(finger.length_mm, &TABLE1, motor[k]),
            }
        })
        .collect();
    let reproduction = reproduction(&summary, &logistic);
    RunReport {
        scenario: s.name.clone(),
        seed,
        method: s.reconstruct.method,
        poses,
        summary,
        logistic,
        ranges,
        fingertip,
        reproduction,
        estimates: None,
        estimate_problems: Vec::new(),
    }
}
