//! The report of one run: every source's sweep scored against the truth of its own run, and the
//! paper's statistics.
//!
//! Definitions, the same for every source and for truth:
//! - medial and distal: relative rotations (laser, white light: between the fitted axes;
//!   inclinometer: the difference of two phalanges' inclinations, each from its own mounting's
//!   sweep);
//! - proximal: the rotation since the sweep's reference pose (the first the source measured).
//!   The truth of a source's pose is its own run's truth, proximal relative to the same pose;
//!   for the inclinometer each phalanx's truth comes from the sweep its mounting rode.
//! - "truth" in the logistic and fingertip sections is the nominal finger (no run-to-run
//!   variation): the finger as designed, the analogue of Table 1.

use serde::Serialize;
use serde::ser::SerializeMap;

use super::fingertip::{fingertip_at, fingertip_mm};
use super::hysteresis::{Hysteresis, hysteresis};
use super::logistic::{LogisticFit, fit_logistic};
use super::ranges::{MotionRange, motion_ranges};
use super::reproduction::{Reproduction, reproduction};
use super::stats::{ErrorStats, sample_std_dev};
use crate::paper::{Logistic, TABLE1};
use crate::reconstruct::NominalFinger;
use crate::scenario::Scenario;
use crate::{PerPhalanx, PerSource, Phalanx, Source};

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

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseReport {
    pub motor_deg: f64,
    pub sources: PerSource<SourcePose>,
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
    pub rms_error_deg: PerSource<PerPhalanx<Option<f64>>>,
    pub error_deg: PerSource<PerPhalanx<Option<ErrorStats>>>,
    /// Mean over the poses of the runs' truth spread: what repeatability alone contributes to
    /// Fig. 11.
    pub repeatability_std_dev_mean_deg: PerPhalanx<Option<f64>>,
    pub failed_poses: usize,
}

/// Fitted logistic laws, per phalanx (None where the fit failed or too few poses measured).
pub type Laws = PerPhalanx<Option<LogisticFit>>;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogisticReport {
    /// The nominal finger's laws.
    pub truth: Laws,
    #[serde(flatten)]
    pub sources: PerSource<Laws>,
    /// Table 1, for comparison.
    pub paper: PerPhalanx<Logistic>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RangesReport {
    pub threshold_deg_per_deg: f64,
    /// The nominal finger's ranges.
    pub truth: Option<Vec<MotionRange>>,
    #[serde(flatten)]
    pub sources: PerSource<Option<Vec<MotionRange>>>,
    /// Table 1's curves through the same rule, and the paper's five ranges as stated.
    pub table1: Vec<MotionRange>,
    pub paper: Vec<MotionRange>,
}

/// Eq. 11 at one pose (from the measured angles) and eq. 12 (from the fitted laws), mm.
/// Written as `motor_deg`, `truth_mm`, `<source>_mm` for each source, `truth_law_mm`,
/// `table1_law_mm`.
#[derive(Clone, Debug, PartialEq)]
pub struct FingertipPose {
    pub motor_deg: f64,
    pub truth_mm: Option<[f64; 2]>,
    pub sources_mm: PerSource<Option<[f64; 2]>>,
    pub truth_law_mm: Option<[f64; 2]>,
    pub table1_law_mm: [f64; 2],
}

impl Serialize for FingertipPose {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut m = serializer.serialize_map(Some(4 + Source::ALL.len()))?;
        m.serialize_entry("motor_deg", &self.motor_deg)?;
        m.serialize_entry("truth_mm", &self.truth_mm)?;
        for (source, tip) in self.sources_mm.iter() {
            m.serialize_entry(&format!("{source}_mm"), tip)?;
        }
        m.serialize_entry("truth_law_mm", &self.truth_law_mm)?;
        m.serialize_entry("table1_law_mm", &self.table1_law_mm)?;
        m.end()
    }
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
    /// What the instruments' systematic errors cost: each source's RMS error (degrees) in the
    /// same run with them switched off (the same physical runs and white noise: common random
    /// numbers), beside `summary.rms_error_deg` with them on; absent when the scenario has
    /// none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub without_systematics_rms_error_deg: Option<PerSource<PerPhalanx<Option<f64>>>>,
    /// Each joint's loop, closing against reopening, for a sweep that reopens.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<Hysteresis>,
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

    /// The measured angles per pose, None where the pose failed.
    fn rows(&self) -> Vec<Option<[f64; 3]>> {
        self.angles
            .iter()
            .map(|a| a.as_ref().ok().copied())
            .collect()
    }
}

/// The inclinometer as a source: each phalanx's inclination read on its own mounting's sweep
/// (`readings`, degrees, per mounting and pose); the joint angles are differences of
/// inclinations (the proximal one relative to the first pose read), and each joint's truth is
/// its angle on the sweep of the mounting that measured it (`mount_truth_deg`, per mounting,
/// per pose, proximal absolute).
pub fn inclinometer_sweep(
    readings: PerPhalanx<&[Option<f64>]>,
    mount_truth_deg: PerPhalanx<&[[f64; 3]]>,
) -> SourceSweep {
    let n = readings.proximal.len();
    let reading = |p: Phalanx, k: usize| readings[p].get(k).copied().flatten();
    let reference = (0..n).find(|&k| reading(Phalanx::Proximal, k).is_some());
    let angles = (0..n)
        .map(|k| {
            let read = PerPhalanx::from_fn(|p| reading(p, k));
            match (reference, read.proximal, read.medial, read.distal) {
                (Some(r), Some(p), Some(m), Some(d)) => {
                    Ok([p - reading(Phalanx::Proximal, r).unwrap_or(p), m - p, d - m])
                }
                _ => {
                    Err("gravity has no component in the flexion plane: no inclination".to_string())
                }
            }
        })
        .collect();
    let truth_deg = (0..n)
        .map(|k| PerPhalanx::from_fn(|p| mount_truth_deg[p][k][p.index()]).into_array())
        .collect();
    SourceSweep {
        angles,
        truth_deg,
        points: vec![None; n],
    }
}

/// The laws of eq. 10 over the closing poses: Table 1 is a closing sweep, and a finger that
/// reopens comes back along another curve (its hysteresis, reported apart).
fn laws_of(theta: &[f64], rows: &[Option<[f64; 3]>]) -> Laws {
    let closing = closing_poses(theta);
    PerPhalanx::from_fn(|p| {
        let (t, y): (Vec<f64>, Vec<f64>) = theta[..closing]
            .iter()
            .zip(rows)
            .filter_map(|(t, r)| r.map(|r| (*t, r[p.index()])))
            .unzip();
        fit_logistic(&t, &y).ok()
    })
}

/// How many poses the sweep spends closing: up to its largest shaft angle, inclusive.
fn closing_poses(theta: &[f64]) -> usize {
    theta
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
        .map_or(0, |(k, _)| k + 1)
}

/// The three laws' coefficients, if every phalanx has one.
fn coefficients(laws: &Laws) -> Option<[Logistic; 3]> {
    Some([laws.proximal?, laws.medial?, laws.distal?].map(|f| f.coefficients))
}

fn ranges_of(laws: &Laws) -> Option<Vec<MotionRange>> {
    coefficients(laws).map(|l| motion_ranges(&l, RANGE_THRESHOLD, 0.0, 180.0, 0.5))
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

/// One source at pose `k`: its truth `t` beside what it measured.
fn source_pose(m: &SourceSweep, t: [f64; 3], k: usize) -> SourcePose {
    let points = m.points[k].map(PerPhalanx::from_array);
    match &m.angles[k] {
        Ok(a) => SourcePose {
            truth_deg: PerPhalanx::from_array(t),
            measured_deg: Some(PerPhalanx::from_array(*a)),
            error_deg: Some(PerPhalanx::from_fn(|p| a[p.index()] - t[p.index()])),
            failure: None,
            points,
        },
        Err(e) => SourcePose {
            truth_deg: PerPhalanx::from_array(t),
            measured_deg: None,
            error_deg: None,
            failure: Some(e.clone()),
            points,
        },
    }
}

/// Every pose: each source beside its truth, and Fig. 11's spread of the measured and of the
/// true angles across the sources.
fn poses_of(
    motor: &[f64],
    sources: &PerSource<SourceSweep>,
    truths: &PerSource<Vec<[f64; 3]>>,
) -> Vec<PoseReport> {
    (0..motor.len())
        .map(|k| {
            let spread = |p: Phalanx, of_truth: bool| {
                let v: Vec<f64> = Source::ALL
                    .iter()
                    .filter_map(|&s| {
                        if of_truth {
                            Some(truths[s][k][p.index()])
                        } else {
                            sources[s].angles[k].as_ref().ok().map(|a| a[p.index()])
                        }
                    })
                    .collect();
                sample_std_dev(&v)
            };
            PoseReport {
                motor_deg: motor[k],
                sources: PerSource::from_fn(|s| source_pose(&sources[s], truths[s][k], k)),
                std_dev_deg: PerPhalanx::from_fn(|p| spread(p, false)),
                truth_std_dev_deg: PerPhalanx::from_fn(|p| spread(p, true)),
            }
        })
        .collect()
}

/// The error statistics and Fig. 11's mean and peak over the sweep.
fn summary_of(
    poses: &[PoseReport],
    sources: &PerSource<SourceSweep>,
    truths: &PerSource<Vec<[f64; 3]>>,
) -> Summary {
    let error_deg = PerSource::from_fn(|s| {
        PerPhalanx::from_fn(|p| {
            ErrorStats::of(
                sources[s]
                    .angles
                    .iter()
                    .zip(&truths[s])
                    .filter_map(|(a, t)| a.as_ref().ok().map(|a| (a[p.index()], t[p.index()]))),
            )
        })
    });
    let sd = |p: Phalanx| mean_and_peak(poses.iter().map(|r| r.std_dev_deg[p]));
    let rep = |p: Phalanx| mean_and_peak(poses.iter().map(|r| r.truth_std_dev_deg[p])).0;
    Summary {
        std_dev_mean_deg: PerPhalanx::from_fn(|p| sd(p).0),
        std_dev_peak_deg: PerPhalanx::from_fn(|p| sd(p).1),
        rms_error_deg: error_deg.map(|e| e.map(|e| e.map(|e| e.rms))),
        repeatability_std_dev_mean_deg: PerPhalanx::from_fn(rep),
        failed_poses: sources
            .values()
            .map(|m| m.angles.iter().filter(|a| a.is_err()).count())
            .sum(),
        error_deg,
    }
}

/// Eqs. 11 and 12 at every pose.
fn fingertips_of(
    length_mm: [f64; 3],
    motor: &[f64],
    sources: &PerSource<SourceSweep>,
    nominal_deg: &[[f64; 3]],
    truth_laws: &Laws,
) -> Vec<FingertipPose> {
    let truth_law = coefficients(truth_laws);
    (0..motor.len())
        .map(|k| FingertipPose {
            motor_deg: motor[k],
            truth_mm: nominal_deg.get(k).map(|a| fingertip_mm(length_mm, *a)),
            sources_mm: sources.as_ref().map(|m| {
                m.angles[k]
                    .as_ref()
                    .ok()
                    .map(|a| fingertip_mm(length_mm, *a))
            }),
            truth_law_mm: truth_law.map(|l| fingertip_at(length_mm, &l, motor[k])),
            table1_law_mm: fingertip_at(length_mm, &TABLE1, motor[k]),
        })
        .collect()
}

/// The report of a run from its sources' sweeps and the nominal finger's true angles
/// (degrees, proximal relative to the first pose): what `run` and `score` share.
pub fn report_from(
    s: &Scenario,
    seed: u64,
    sources: PerSource<SourceSweep>,
    nominal_deg: &[[f64; 3]],
) -> RunReport {
    let finger = NominalFinger::from_scenario(s);
    let motor = s.sweep.motor_angles_deg();
    let truths = sources.as_ref().map(SourceSweep::truth);
    let poses = poses_of(&motor, &sources, &truths);
    let summary = summary_of(&poses, &sources, &truths);

    let nominal_rows: Vec<Option<[f64; 3]>> = nominal_deg.iter().copied().map(Some).collect();
    let logistic = LogisticReport {
        truth: laws_of(&motor, &nominal_rows),
        sources: sources.as_ref().map(|m| laws_of(&motor, &m.rows())),
        paper: PerPhalanx::from_array(TABLE1),
    };
    let ranges = RangesReport {
        threshold_deg_per_deg: RANGE_THRESHOLD,
        truth: ranges_of(&logistic.truth),
        sources: logistic.sources.as_ref().map(ranges_of),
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
    let fingertip = fingertips_of(
        finger.length_mm,
        &motor,
        &sources,
        nominal_deg,
        &logistic.truth,
    );
    let reproduction = reproduction(&summary, &logistic);
    let hysteresis = hysteresis(&motor, &nominal_rows, &sources.as_ref().map(|m| m.rows()));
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
        without_systematics_rms_error_deg: None,
        hysteresis,
    }
}
