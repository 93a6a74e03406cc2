//! The rerun recording of a run or a study: what the run saw in 3-D beside the numbers of its
//! report, on the `motor_deg` timeline (a study's trials on `trial`).
//!
//! Entity layout (README, "Recording"):
//! - `world`: view coordinates (y up: gravity is −y) and the annotation context that names and
//!   colours the classes: 0 proximal, 1 medial, 2 distal, then the white light's other paints.
//! - `world/truth/<source>/<phalanx>`: the true phalanx of the source's own run as the link the
//!   scanners saw (its mesh in the link frame, placed at each pose; mm); `world/truth/<source>/fingertip`: the true
//!   fingertip's path so far (line strip).
//! - `world/scan/<source>`: the instrument's placement (instrument → base, static); the cloud
//!   as delivered, in the instrument's frame, classed by phalanx: the laser's three clouds as
//!   `world/scan/laser/<phalanx>`, the white light's one as `world/scan/white_light/cloud`
//!   (each point classed by its nearest paint).
//! - `world/fit/<source>`: the same placement; `world/fit/<source>/<phalanx>`: the fitted
//!   cylinders; `world/fit/<source>/fingertip`: the fitted fingertip's path so far.
//! - `angles/<source>/<phalanx>`, `truth/<source>/<phalanx>`, `error/<source>/<phalanx>`,
//!   `std_dev/<phalanx>`: the report's per-pose numbers, degrees (the same f64 values).
//! - `failures`: a text log line per failed pose; `summary`: the report's summary as markdown.
//! - A budget's: `budget/<source>/<phalanx>/<arm>` (arms `all_on`, `all_off`, `<term>_alone`),
//!   each pose's RMS error over the trials, degrees; `budget`: the pooled budget as markdown.
//!
//! Timelines: `motor_deg` (the commanded shaft rotation rounded to whole degrees: the paper's
//! 18° steps are exact) and `pose` (the pose's index, exact whatever the steps). The scene is
//! placed with the instrument frames the simulation knows (truth): the reconstruction never saw
//! them.
//!
//! Never opens files or viewers: the caller hands a stream with its sinks set.

use glam::{DQuat, DVec3};

use super::error::ReportError;
use super::rr::{self, RecordingStream};
use super::scene::{RunScene, ScannerScene};
use crate::physics::{LinkPose, TruthSweep};
use crate::reconstruct::{FittedAxis, PoseCloud};
use crate::score::RunReport;
use crate::study::{Budget, StudySummary, TrialRecord};
use crate::{PerPhalanx, Phalanx, Source};

/// The application id the viewer groups digitus recordings under.
pub const APPLICATION_ID: &str = "digitus";

fn err(e: impl std::fmt::Display) -> ReportError {
    ReportError::Recording(e.to_string())
}

/// The value of the `motor_deg` timeline for a motor angle.
pub fn motor_time(motor_deg: f64) -> i64 {
    motor_deg.round() as i64
}

/// The layout the viewer opens on: the 3-D scene beside the joint angles, their errors and the
/// inclinometer-to-scanner spread (Fig. 11); the summary in a tab behind the scene.
pub fn run_blueprint() -> rr::blueprint::Blueprint {
    use rr::blueprint::{
        Blueprint, Horizontal, Spatial3DView, Tabs, TextDocumentView, TimeSeriesView, Vertical,
    };
    Blueprint::new(Horizontal::new([
        Tabs::new([
            Spatial3DView::new("finger").with_origin("/world").into(),
            TextDocumentView::new("summary")
                .with_origin("/summary")
                .into(),
        ])
        .into(),
        Vertical::new([
            TimeSeriesView::new("joint angles (°)")
                .with_origin("/angles")
                .into(),
            TimeSeriesView::new("error against truth (°)")
                .with_origin("/error")
                .into(),
            TimeSeriesView::new("std dev across sources, Fig. 11 (°)")
                .with_origin("/std_dev")
                .into(),
            TimeSeriesView::new("hysteresis, closing and reopening (°; sweeps that reopen)")
                .with_origin("/hysteresis")
                .into(),
        ])
        .into(),
    ]))
    .with_auto_views(false)
}

/// The layout of a study: the per-trial figures and the summary.
pub fn study_blueprint() -> rr::blueprint::Blueprint {
    use rr::blueprint::{Blueprint, Horizontal, TextDocumentView, TimeSeriesView, Vertical};
    Blueprint::new(Horizontal::new([
        Vertical::new([
            TimeSeriesView::new("sweep RMS error per trial (°)")
                .with_origin("/trial/rms_error")
                .into(),
            TimeSeriesView::new("Fig. 11 mean per trial (°)")
                .with_origin("/trial/std_dev_mean")
                .into(),
        ])
        .into(),
        TextDocumentView::new("summary")
            .with_origin("/summary")
            .into(),
    ]))
    .with_auto_views(false)
}

/// The class colours: the white light's paints (proximal, medial, distal, others).
fn log_world(rec: &RecordingStream, paints: &[[u8; 3]]) -> Result<(), ReportError> {
    rec.log_static("world", &rr::ViewCoordinates::RIGHT_HAND_Y_UP())
        .map_err(err)?;
    let classes: Vec<rr::datatypes::ClassDescriptionMapElem> = (0..paints.len().max(3))
        .map(|k| {
            let label = match Phalanx::ALL.get(k) {
                Some(p) => p.to_string(),
                None => format!("other paint {}", k - 2),
            };
            let c = paints.get(k).copied().unwrap_or([200, 200, 200]);
            (k as u16, label.as_str(), rr::datatypes::Rgba32::from(c)).into()
        })
        .collect();
    rec.log_static("world", &rr::AnnotationContext::new(classes))
        .map_err(err)
}

fn quat_z_to(dir: DVec3) -> rr::Quaternion {
    let q = DQuat::from_rotation_arc(DVec3::Z, dir.normalize());
    rr::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32])
}

/// Cylinders from (start, end, radius) in mm, classed by phalanx.
fn cylinders(
    c: &[([f64; 3], [f64; 3], f64)],
    fill: rr::components::FillMode,
) -> Vec<rr::Cylinders3D> {
    c.iter()
        .enumerate()
        .map(|(j, (a, b, r))| {
            let (a, b) = (DVec3::from_array(*a), DVec3::from_array(*b));
            let mid = (a + b) * 0.5;
            rr::Cylinders3D::from_lengths_and_radii([(b - a).length() as f32], [*r as f32])
                .with_centers([[mid.x as f32, mid.y as f32, mid.z as f32]])
                .with_quaternions([quat_z_to(b - a)])
                .with_class_ids([j as u16])
                .with_fill_mode(fill)
        })
        .collect()
}

/// The true phalanges of a sweep's pose `k` (base frame, mm): the proximal hinge, then along
/// the axis for the nominal length.
fn truth_segments(
    t: &TruthSweep,
    k: usize,
    j: usize,
    scene: &RunScene,
) -> ([f64; 3], [f64; 3], f64) {
    let l = &t.poses[k].links[j];
    let a = l.hinge * 1000.0;
    let b = a + l.axis * scene.finger.length_mm[j];
    (a.to_array(), b.to_array(), scene.finger.radius_mm[j])
}

fn fit_segments(f: &[FittedAxis; 3]) -> [([f64; 3], [f64; 3], f64); 3] {
    f.each_ref().map(|a| (a.start_mm, a.end_mm, a.radius_mm))
}

fn strip(points: &[[f64; 3]]) -> rr::LineStrips3D {
    let p: Vec<[f32; 3]> = points.iter().map(|p| p.map(|x| x as f32)).collect();
    rr::LineStrips3D::new([p])
}

fn placement(s: &ScannerScene) -> rr::Transform3D {
    let q = s.frame.rotation;
    let o = s.frame.origin;
    rr::Transform3D::from_translation_rotation(
        [o.x as f32, o.y as f32, o.z as f32],
        rr::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32]),
    )
}

/// The white light's points classed by their nearest paint (the laser's clouds come labelled).
fn classes(c: &PoseCloud, paints: &[[u8; 3]]) -> Vec<u16> {
    let PoseCloud::Coloured { colours, .. } = c else {
        return Vec::new();
    };
    let nearest = |c: &[u8; 3]| {
        let d = |p: &[u8; 3]| {
            (0..3)
                .map(|i| (i32::from(c[i]) - i32::from(p[i])).pow(2))
                .sum::<i32>()
        };
        (0..paints.len())
            .min_by_key(|&k| d(&paints[k]))
            .unwrap_or(0) as u16
    };
    colours.iter().map(nearest).collect()
}

/// Points as a `Points3D:positions` batch, built straight from a flat f32 buffer. rerun's
/// generated serialiser goes element by element through options and iterator adaptors: on
/// paper.toml's 1.3 million laser points it took 100 of the recording's 120 ms.
fn positions(points: &[[f64; 3]]) -> Result<rr::SerializedComponentBatch, ReportError> {
    use rr::Loggable as _;
    use rr::external::arrow::array::{FixedSizeListArray, Float32Array};
    use rr::external::arrow::datatypes::DataType;
    let DataType::FixedSizeList(field, 3) = rr::components::Position3D::arrow_datatype() else {
        return Err(err("Position3D is not a list of three floats"));
    };
    let flat: Vec<f32> = points.iter().flatten().map(|&x| x as f32).collect();
    let array = FixedSizeListArray::try_new(
        field,
        3,
        std::sync::Arc::new(Float32Array::from(flat)),
        None,
    )
    .map_err(err)?;
    Ok(rr::SerializedComponentBatch::new(
        std::sync::Arc::new(array),
        rr::Points3D::descriptor_positions(),
    ))
}

/// One row of a large archetype as its own chunk, past the batcher: the batcher would copy
/// the clouds once more to concatenate them into 2 MiB chunks.
fn send_row(
    rec: &RecordingStream,
    entity: String,
    k: usize,
    motor_deg: f64,
    points: rr::Points3D,
) -> Result<(), ReportError> {
    let times = [
        rr::log::TimeColumn::new_sequence("pose", [k as i64]),
        rr::log::TimeColumn::new_sequence("motor_deg", [motor_time(motor_deg)]),
    ];
    let columns: Vec<rr::SerializedComponentColumn> =
        rr::AsComponents::as_serialized_batches(&points)
            .into_iter()
            .map(|b| {
                let n = b.array.len();
                b.partitioned([n])
            })
            .collect::<Result<_, _>>()
            .map_err(err)?;
    rec.send_columns(entity, times, columns).map_err(err)
}

fn set_pose(rec: &RecordingStream, k: usize, motor_deg: f64) {
    rec.set_time_sequence("pose", k as i64);
    rec.set_time_sequence("motor_deg", motor_time(motor_deg));
}

/// The scene of one scanner: placement (static), then per pose the cloud, the fitted and the
/// true cylinders, and the fingertips' paths so far.
fn log_scanner(
    rec: &RecordingStream,
    name: &str,
    s: &ScannerScene,
    scene: &RunScene,
    motor_deg: &[f64],
) -> Result<(), ReportError> {
    rec.log_static(format!("world/scan/{name}"), &placement(s))
        .map_err(err)?;
    log_link_meshes(rec, name, scene)?;
    rec.log_static(format!("world/fit/{name}"), &placement(s))
        .map_err(err)?;
    let mut tip_truth = Vec::new();
    let mut tip_fit = Vec::new();
    for (k, &m) in motor_deg.iter().enumerate() {
        set_pose(rec, k, m);
        match s.clouds.get(k) {
            // One entity per phalanx, its class splatted: no per-point class array for the
            // million points of a laser sweep.
            Some(PoseCloud::Labelled(parts)) => {
                for (j, part) in parts.iter().enumerate() {
                    let mut points = rr::Points3D::update_fields()
                        .with_class_ids([j as u16])
                        .with_radii([0.15f32]);
                    points.positions = Some(positions(part)?);
                    send_row(
                        rec,
                        format!("world/scan/{name}/{}", Phalanx::ALL[j]),
                        k,
                        m,
                        points,
                    )?;
                }
            }
            Some(c @ PoseCloud::Coloured { points: p, .. }) => {
                let mut points = rr::Points3D::update_fields()
                    .with_class_ids(classes(c, &scene.paints))
                    .with_radii([0.15f32]);
                points.positions = Some(positions(p)?);
                send_row(rec, format!("world/scan/{name}/cloud"), k, m, points)?;
            }
            None => {}
        }
        if k < s.truth.poses.len() {
            let seg = Phalanx::ALL.map(|p| truth_segments(&s.truth, k, p.index(), scene));
            log_truth_links(
                rec,
                name,
                PerPhalanx::from_fn(|p| &s.truth.poses[k].links[p.index()]),
            )?;
            tip_truth.push(seg[2].1);
            rec.log(format!("world/truth/{name}/fingertip"), &strip(&tip_truth))
                .map_err(err)?;
        }
        match s.fits.get(k).and_then(Option::as_ref) {
            Some(f) => {
                let seg = fit_segments(f);
                // Wireframes, so the points on the surface stay in sight.
                for (j, c) in cylinders(&seg, rr::components::FillMode::DenseWireframe)
                    .iter()
                    .enumerate()
                {
                    rec.log(format!("world/fit/{name}/{}", Phalanx::ALL[j]), c)
                        .map_err(err)?;
                }
                tip_fit.push(seg[2].1);
                rec.log(format!("world/fit/{name}/fingertip"), &strip(&tip_fit))
                    .map_err(err)?;
            }
            None => {
                // No fit at this pose: clear the last pose's cylinders so the view does not
                // show a stale fit.
                for p in Phalanx::ALL {
                    rec.log(format!("world/fit/{name}/{p}"), &rr::Clear::flat())
                        .map_err(err)?;
                }
            }
        }
    }
    Ok(())
}

/// The links as the scanners saw them, once per source: each mesh in its link frame (mm),
/// coloured by its phalanx's class, at `world/truth/<source>/<phalanx>`; the pose then moves
/// it ([`log_truth_links`]).
fn log_link_meshes(rec: &RecordingStream, name: &str, scene: &RunScene) -> Result<(), ReportError> {
    for (p, m) in scene.links.iter() {
        let positions: Vec<[f32; 3]> = m.vertices.iter().map(|v| v.map(|x| x as f32)).collect();
        let mesh = rr::Mesh3D::new(positions)
            .with_triangle_indices(m.triangles.iter().map(|t| rr::datatypes::UVec3D::from(*t)))
            .with_class_ids([p.index() as u16]);
        rec.log_static(format!("world/truth/{name}/{p}"), &mesh)
            .map_err(err)?;
    }
    Ok(())
}

/// Each link of a pose placed: its frame's origin on the proximal pin (mm), turned about +z
/// by the link's angle, so the mesh logged in the link frame sits where the truth has it.
fn log_truth_links(
    rec: &RecordingStream,
    name: &str,
    links: PerPhalanx<&LinkPose>,
) -> Result<(), ReportError> {
    for (p, l) in links.iter() {
        let o = l.hinge * 1000.0;
        let half = 0.5 * l.axis.y.atan2(l.axis.x);
        let t = rr::Transform3D::from_translation_rotation(
            [o.x as f32, o.y as f32, o.z as f32],
            rr::Quaternion::from_xyzw([0.0, 0.0, half.sin() as f32, half.cos() as f32]),
        );
        rec.log(format!("world/truth/{name}/{p}"), &t)
            .map_err(err)?;
    }
    Ok(())
}

/// The inclinometer's true finger: phalanx j from the run with the sensor on phalanx j.
fn log_inclinometer_truth(
    rec: &RecordingStream,
    scene: &RunScene,
    motor_deg: &[f64],
) -> Result<(), ReportError> {
    log_link_meshes(rec, Source::Inclinometer.name(), scene)?;
    let mut tip = Vec::new();
    for (k, &m) in motor_deg.iter().enumerate() {
        if scene.inclinometer.values().any(|t| k >= t.poses.len()) {
            break;
        }
        set_pose(rec, k, m);
        let seg = Phalanx::ALL.map(|p| truth_segments(&scene.inclinometer[p], k, p.index(), scene));
        log_truth_links(
            rec,
            Source::Inclinometer.name(),
            PerPhalanx::from_fn(|p| &scene.inclinometer[p].poses[k].links[p.index()]),
        )?;
        tip.push(seg[2].1);
        rec.log("world/truth/inclinometer/fingertip", &strip(&tip))
            .map_err(err)?;
    }
    Ok(())
}

fn cell(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.4}")).unwrap_or_else(|| "–".into())
}

fn row(label: &str, v: &PerPhalanx<Option<f64>>) -> String {
    let c = v.map(cell).into_array();
    format!("| {label} | {} | {} | {} |\n", c[0], c[1], c[2])
}

/// The report's summary as markdown.
pub fn run_summary_markdown(r: &RunReport) -> String {
    let sm = &r.summary;
    let mut md = format!(
        "# {} — seed {}\n\n{} poses, {} failed; fit method `{:?}`{}.\n\n",
        r.scenario,
        r.seed,
        r.poses.len(),
        sm.failed_poses,
        r.method,
        r.estimates
            .as_ref()
            .map(|e| format!("; scanners' angles from {e}"))
            .unwrap_or_default()
    );
    md.push_str("| degrees | proximal | medial | distal |\n|---|---|---|---|\n");
    md.push_str(&row("RMS error laser", &sm.rms_error_deg.laser));
    md.push_str(&row("RMS error white light", &sm.rms_error_deg.white_light));
    md.push_str(&row(
        "RMS error inclinometer",
        &sm.rms_error_deg.inclinometer,
    ));
    if let Some(off) = &r.without_systematics_rms_error_deg {
        for (source, rms) in off.iter() {
            md.push_str(&row(
                &format!(
                    "RMS error {}, systematics off",
                    source.name().replace('_', " ")
                ),
                rms,
            ));
        }
    }
    md.push_str(&row("std dev mean (Fig. 11)", &sm.std_dev_mean_deg));
    md.push_str(&row("std dev peak (Fig. 11)", &sm.std_dev_peak_deg));
    md.push_str(&row(
        "repeatability (truth spread)",
        &sm.repeatability_std_dev_mean_deg,
    ));
    md.push_str("\n## Beside the paper\n\n| check | run | paper | |\n|---|---|---|---|\n");
    for c in &r.reproduction.checks {
        md.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            c.name,
            cell(c.value),
            c.paper,
            if c.pass { "ok" } else { "**off**" }
        ));
    }
    md.push_str(&format!(
        "\nReproduces Fig. 11 and Table 1: **{}**.\n",
        if r.reproduction.pass { "yes" } else { "no" }
    ));
    md
}

/// Logs a run: the world (if the scene is given: `digitus score` has no clouds), the time
/// series of the report, the failures and the summary. The blueprint is the caller's to send.
pub fn record_run(
    rec: &RecordingStream,
    report: &RunReport,
    scene: Option<&RunScene>,
) -> Result<(), ReportError> {
    let motor: Vec<f64> = report.poses.iter().map(|p| p.motor_deg).collect();
    if let Some(scene) = scene {
        log_world(rec, &scene.paints)?;
        log_scanner(rec, Source::Laser.name(), &scene.laser, scene, &motor)?;
        log_scanner(
            rec,
            Source::WhiteLight.name(),
            &scene.white_light,
            scene,
            &motor,
        )?;
        log_inclinometer_truth(rec, scene, &motor)?;
    }
    for source in Source::ALL {
        for p in Phalanx::ALL {
            for kind in ["angles", "truth", "error"] {
                rec.log_static(
                    format!("{kind}/{source}/{p}"),
                    &rr::SeriesLines::new().with_names([format!("{kind} {source} {p}")]),
                )
                .map_err(err)?;
            }
            if source == Source::ALL[0] {
                rec.log_static(
                    format!("std_dev/{p}"),
                    &rr::SeriesLines::new().with_names([format!("std dev {p}")]),
                )
                .map_err(err)?;
            }
        }
    }
    for (k, pose) in report.poses.iter().enumerate() {
        set_pose(rec, k, pose.motor_deg);
        for (source, s) in pose.sources.iter() {
            for p in Phalanx::ALL {
                let mut series = vec![("truth", Some(s.truth_deg[p]))];
                series.push(("angles", s.measured_deg.map(|m| m[p])));
                series.push(("error", s.error_deg.map(|m| m[p])));
                for (kind, v) in series {
                    if let Some(v) = v {
                        rec.log(format!("{kind}/{source}/{p}"), &rr::Scalars::single(v))
                            .map_err(err)?;
                    }
                }
            }
            if let Some(f) = &s.failure {
                rec.log(
                    "failures",
                    &rr::TextLog::new(format!("{source}, pose {k} ({} °): {f}", pose.motor_deg))
                        .with_level(rr::TextLogLevel::WARN),
                )
                .map_err(err)?;
            }
        }
        for (p, v) in pose.std_dev_deg.iter() {
            if let Some(v) = *v {
                rec.log(format!("std_dev/{p}"), &rr::Scalars::single(v))
                    .map_err(err)?;
            }
        }
    }
    if let Some(h) = &report.hysteresis {
        log_loops(rec, h)?;
    }
    rec.log_static(
        "summary",
        &rr::TextDocument::from_markdown(run_summary_markdown(report)),
    )
    .map_err(err)
}

/// Each joint's hysteresis loop, the nominal finger's and each source's, as two series on the
/// `motor_deg` timeline: closing and reopening, side by side at each shaft angle.
fn log_loops(rec: &RecordingStream, h: &crate::score::Hysteresis) -> Result<(), ReportError> {
    let mut series: Vec<(String, &crate::score::JointLoop)> = Vec::new();
    for p in Phalanx::ALL {
        series.push((format!("hysteresis/truth/{p}"), &h.truth[p]));
        for source in Source::ALL {
            series.push((format!("hysteresis/{source}/{p}"), &h.sources[source][p]));
        }
    }
    for (path, joint_loop) in series {
        for (way, values) in [
            ("closing", &joint_loop.closing_deg),
            ("reopening", &joint_loop.reopening_deg),
        ] {
            let entity = format!("{path}/{way}");
            rec.log_static(
                entity.as_str(),
                &rr::SeriesLines::new().with_names([entity.replace('/', " ")]),
            )
            .map_err(err)?;
            for (motor, v) in h.motor_deg.iter().zip(values) {
                if let Some(v) = v {
                    rec.reset_time();
                    rec.set_time_sequence("motor_deg", motor_time(*motor));
                    rec.log(entity.as_str(), &rr::Scalars::single(*v))
                        .map_err(err)?;
                }
            }
        }
    }
    rec.reset_time();
    Ok(())
}

/// Logs one finished trial of a study on the `trial` timeline: each source's RMS error over
/// its sweep, and Fig. 11's mean and peak.
pub fn record_trial(rec: &RecordingStream, r: &TrialRecord) -> Result<(), ReportError> {
    rec.set_time_sequence("trial", r.trial as i64);
    if let Some(f) = &r.failure {
        return rec
            .log(
                "failures",
                &rr::TextLog::new(format!("trial {}: {f}", r.trial))
                    .with_level(rr::TextLogLevel::WARN),
            )
            .map_err(err);
    }
    for source in Source::ALL {
        for p in Phalanx::ALL {
            if let Some(v) = r.sweep_rms_deg(source, p) {
                rec.log(
                    format!("trial/rms_error/{source}/{p}"),
                    &rr::Scalars::single(v),
                )
                .map_err(err)?;
            }
        }
    }
    for p in Phalanx::ALL {
        for (kind, v) in [
            ("std_dev_mean", r.std_dev_mean_deg[p]),
            ("std_dev_peak", r.std_dev_peak_deg[p]),
        ] {
            if let Some(v) = v {
                rec.log(format!("trial/{kind}/{p}"), &rr::Scalars::single(v))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

/// A study's summary as markdown (static `summary`).
pub fn record_study_summary(rec: &RecordingStream, s: &StudySummary) -> Result<(), ReportError> {
    let mut md = format!(
        "# {} — Monte-Carlo, seed {}\n\n{} trials ({} failed as a whole); {:.0} % reproduce the \
         paper's Fig. 11 and Table 1.\n\n| RMS error, pooled (95 % CI) | proximal | medial | distal |\n|---|---|---|---|\n",
        s.scenario,
        s.seed,
        s.trials,
        s.failed_trials,
        100.0 * s.reproduction_fraction
    );
    for (source, st) in s.error_deg.iter() {
        let c = st.as_ref().map(|d| {
            d.as_ref()
                .map(|d| format!("{:.4} ({:.4}–{:.4})", d.rms, d.rms_ci95[0], d.rms_ci95[1]))
                .unwrap_or_else(|| "–".into())
        });
        md.push_str(&format!(
            "| {source} | {} | {} | {} |\n",
            c.proximal, c.medial, c.distal
        ));
    }
    rec.log_static("summary", &rr::TextDocument::from_markdown(md))
        .map_err(err)
}

/// The layout of a budget's recording: each source's arms along the sweep beside the table.
pub fn budget_blueprint() -> rr::blueprint::Blueprint {
    use rr::blueprint::{Blueprint, Horizontal, TextDocumentView, TimeSeriesView, Vertical};
    let views = Source::ALL
        .iter()
        .map(|s| {
            TimeSeriesView::new(format!("{s}: RMS error of each arm (°)"))
                .with_origin(format!("/budget/{s}"))
                .into()
        })
        .collect::<Vec<_>>();
    Blueprint::new(Horizontal::new([
        Vertical::new(views).into(),
        TextDocumentView::new("budget")
            .with_origin("/budget_table")
            .into(),
    ]))
    .with_auto_views(false)
}

/// A budget: each arm's RMS error pose by pose (on `motor_deg` and `pose`), and the pooled
/// budget as markdown (static `budget_table`).
pub fn record_budget(rec: &RecordingStream, b: &Budget) -> Result<(), ReportError> {
    for (k, pose) in b.poses.iter().enumerate() {
        rec.set_time_sequence("motor_deg", motor_time(pose.motor_deg));
        rec.set_time_sequence("pose", k as i64);
        for (source, phalanges) in pose.error_deg.iter() {
            for (p, pb) in phalanges.iter() {
                let Some(pb) = pb else { continue };
                let arms = [
                    ("all_on".to_string(), &pb.all_on),
                    ("all_off".to_string(), &pb.all_off),
                ]
                .into_iter()
                .chain(
                    pb.terms
                        .iter()
                        .map(|t| (format!("{}_alone", t.term), &t.alone)),
                );
                for (arm, e) in arms {
                    rec.log(
                        format!("budget/{source}/{p}/{arm}"),
                        &rr::Scalars::single(e.rms_deg),
                    )
                    .map_err(err)?;
                }
            }
        }
    }
    let mut md = format!(
        "# {} — error budget, seed {}, {} trials an arm\n\nShare: the term alone's mean square \
         above the all-off floor, of the all-on one's.\n\n| source | phalanx | arm | bias ° | RMS ° (95 %) | share |\n|---|---|---|---|---|---|\n",
        b.scenario, b.seed, b.trials_per_arm
    );
    for (source, phalanges) in b.error_deg.iter() {
        for (p, pb) in phalanges.iter() {
            let Some(pb) = pb else { continue };
            let mut row = |arm: &str, e: &crate::study::ArmError, share: String| {
                md.push_str(&format!(
                    "| {source} | {p} | {arm} | {:+.4} | {:.4} ({:.4}–{:.4}) | {share} |\n",
                    e.bias_deg, e.rms_deg, e.rms_ci95_deg[0], e.rms_ci95_deg[1]
                ));
            };
            row("all on", &pb.all_on, "100 %".into());
            for t in &pb.terms {
                row(
                    &format!("{} alone", t.term),
                    &t.alone,
                    format!("{:.0} %", 100.0 * t.share),
                );
            }
            row("all off", &pb.all_off, "floor".into());
        }
    }
    md.push_str("\n## Not modelled\n\n");
    for d in &b.not_modelled {
        md.push_str(&format!("- **{}**: {}\n", d.factor, d.why));
    }
    rec.log_static("budget_table", &rr::TextDocument::from_markdown(md))
        .map_err(err)
}
