//! `digitus reconstruct`: the paper's pipeline on clouds from PLY files, one pose per file (or
//! per triple of per-phalanx files), in sweep order. A file that cannot be read or a pose that
//! does not reconstruct is reported with its error; the other poses still reconstruct, and the
//! exit code is 1 if any pose failed.

use std::path::{Path, PathBuf};

use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};
use serde_json::json;

use digitus::instrument::{Instrument, PlyCloud, read_ply};
use digitus::reconstruct::{NominalFinger, Pipeline, PoseCloud, View};
use digitus::scenario::{FitMethod, Phalanx};

use super::Failure;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario giving the finger's nominal radii and lengths, the paints and the
    /// reconstruction settings ([reconstruct]).
    #[arg(long)]
    finger: PathBuf,
    /// laser (a `label` per vertex: 0 proximal, 1 medial, 2 distal) or white_light (red,
    /// green, blue per vertex).
    #[arg(long)]
    instrument: String,
    /// One PLY per pose.
    files: Vec<PathBuf>,
    /// Per-phalanx laser clouds instead: one of each per pose, repeated for several poses.
    #[arg(long)]
    proximal: Vec<PathBuf>,
    #[arg(long)]
    medial: Vec<PathBuf>,
    #[arg(long)]
    distal: Vec<PathBuf>,
    /// Override the scenario's method.
    #[arg(long, value_parser = ["paper", "chain"])]
    method: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

fn read(path: &Path) -> Result<PlyCloud, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    read_ply(&bytes, &path.display().to_string()).map_err(|e| e.to_string())
}

/// A laser PLY with a `label` per vertex: 0 proximal, 1 medial, 2 distal; other labels are not
/// the finger and are left out.
fn labelled(path: &Path) -> Result<PoseCloud, String> {
    let c = read(path)?;
    let labels = c.labels.ok_or_else(|| {
        format!(
            "{}: expected a `label` vertex property (0 proximal, 1 medial, 2 distal) in a laser cloud; \
             give per-phalanx files with --proximal/--medial/--distal otherwise",
            path.display()
        )
    })?;
    let mut clouds: [Vec<[f64; 3]>; 3] = Default::default();
    for (p, l) in c.points.into_iter().zip(labels) {
        if (0..3).contains(&l) {
            clouds[l as usize].push(p);
        }
    }
    Ok(PoseCloud::Labelled(clouds))
}

fn coloured(path: &Path) -> Result<PoseCloud, String> {
    let c = read(path)?;
    let colours = c.colours.ok_or_else(|| {
        format!(
            "{}: expected red, green and blue vertex properties in a white-light cloud",
            path.display()
        )
    })?;
    Ok(PoseCloud::Coloured {
        points: c.points,
        colours,
    })
}

pub(crate) fn run(a: Args) -> Result<(), Failure> {
    let mut s = digitus::scenario::load_file(&a.finger)?;
    match a.method.as_deref() {
        Some("chain") => s.reconstruct.method = FitMethod::Chain,
        Some(_) => s.reconstruct.method = FitMethod::Paper,
        None => {}
    }
    let instrument: Instrument = a
        .instrument
        .parse()
        .map_err(|e: digitus::instrument::InstrumentError| Failure::Input(e.into()))?;
    let split_files = !(a.proximal.is_empty() && a.medial.is_empty() && a.distal.is_empty());
    let usage = |m: String| Failure::Input(anyhow::anyhow!(m));
    if split_files {
        if instrument != Instrument::Laser {
            return Err(usage(
                "--proximal/--medial/--distal are per-phalanx laser clouds: use --instrument laser"
                    .into(),
            ));
        }
        if !a.files.is_empty() {
            return Err(usage(
                "give either labelled PLY files or --proximal/--medial/--distal, not both".into(),
            ));
        }
        if a.proximal.len() != a.medial.len() || a.medial.len() != a.distal.len() {
            return Err(usage(format!(
                "expected as many --proximal as --medial and --distal files (one of each per pose), found {}, {} and {}",
                a.proximal.len(),
                a.medial.len(),
                a.distal.len()
            )));
        }
    } else if a.files.is_empty() {
        return Err(usage("expected at least one PLY file".into()));
    }

    // Each pose: its name and its cloud, or why it could not be read.
    let inputs: Vec<(String, Result<PoseCloud, String>)> = if split_files {
        (0..a.proximal.len())
            .map(|k| {
                let files = [&a.proximal[k], &a.medial[k], &a.distal[k]];
                let name = files
                    .iter()
                    .map(|f| f.display().to_string())
                    .collect::<Vec<_>>()
                    .join("+");
                let mut clouds: [Vec<[f64; 3]>; 3] = Default::default();
                for (j, f) in files.iter().enumerate() {
                    match read(f) {
                        Ok(c) => clouds[j] = c.points,
                        Err(e) => return (name, Err(e)),
                    }
                }
                (name, Ok(PoseCloud::Labelled(clouds)))
            })
            .collect()
    } else {
        a.files
            .iter()
            .map(|f| {
                let cloud = match instrument {
                    Instrument::Laser => labelled(f),
                    Instrument::WhiteLight => coloured(f),
                };
                (f.display().to_string(), cloud)
            })
            .collect()
    };

    let pipeline = Pipeline {
        finger: NominalFinger::from_scenario(&s),
        settings: (&s.reconstruct).into(),
        view: match instrument {
            Instrument::Laser => View::Complete,
            Instrument::WhiteLight => View::Partial,
        },
        paints: &s.instruments.white_light.colours,
    };
    // Unreadable files become failed poses; the readable ones go through the pipeline together,
    // so that the first of them is the proximal reference.
    let mut readable: Vec<PoseCloud> = Vec::new();
    let inputs: Vec<(String, Result<(), String>)> = inputs
        .into_iter()
        .map(|(name, cloud)| {
            let status = cloud.map(|c| readable.push(c));
            (name, status)
        })
        .collect();
    let sweep = pipeline.sweep(&readable);
    let mut results = sweep.poses.into_iter();
    let mut angle_iter = sweep
        .angles
        .as_ref()
        .map(|a| a.joint_deg.clone())
        .unwrap_or_default()
        .into_iter();
    let mut failed = 0;
    let mut rows = Vec::new();
    for (name, cloud) in &inputs {
        let outcome: Result<(digitus::reconstruct::PoseReconstruction, Option<[f64; 3]>), String> =
            match cloud {
                Err(e) => Err(e.clone()),
                Ok(_) => {
                    let pose = results.next().expect("one result per readable pose");
                    let angles = angle_iter.next().flatten();
                    match &pose.fit {
                        Err(e) => Err(e.to_string()),
                        Ok(_) => Ok((pose, angles)),
                    }
                }
            };
        if outcome.is_err() {
            failed += 1;
        }
        rows.push((name.clone(), outcome));
    }

    let by_name = |v: [f64; 3]| {
        let mut m = serde_json::Map::new();
        for p in Phalanx::ALL {
            m.insert(p.name().into(), json!(v[p.index()]));
        }
        serde_json::Value::Object(m)
    };
    if a.json {
        let poses: Vec<_> = rows
            .iter()
            .map(|(name, o)| match o {
                Err(e) => json!({ "file": name, "status": "failed", "error": e }),
                Ok((pose, angles)) => {
                    let fit = pose.fit.as_ref().expect("a fitted pose");
                    let axes: Vec<_> = Phalanx::ALL
                        .iter()
                        .map(|p| {
                            let ax = &fit.axes[p.index()];
                            json!({
                                "phalanx": p.name(), "start_mm": ax.start_mm, "end_mm": ax.end_mm,
                                "direction": ax.direction, "radius_mm": ax.radius_mm,
                            })
                        })
                        .collect();
                    json!({
                        "file": name, "status": "ok",
                        "joint_deg": angles.map(by_name),
                        "axes": axes,
                        "diagnostics": fit.diagnostics,
                        "split": pose.split,
                    })
                }
            })
            .collect();
        let doc = json!({
            "finger": a.finger.display().to_string(),
            "instrument": instrument.name(),
            "method": s.reconstruct.method,
            "plane_normal": sweep.angles.as_ref().map(|a| a.plane_normal),
            "reference_pose": sweep.angles.as_ref().map(|a| a.reference_pose),
            "poses": poses,
        });
        outln!(
            "{}",
            serde_json::to_string_pretty(&doc).expect("JSON of plain values")
        );
    } else {
        let mut t = Table::new();
        t.load_preset(UTF8_FULL_CONDENSED).set_header(vec![
            "pose",
            "proximal °",
            "medial °",
            "distal °",
            "σ mm (p/m/d)",
            "coplanarity mm",
            "evaluations",
            "converged",
            "condition",
        ]);
        for (name, o) in &rows {
            match o {
                Err(e) => {
                    t.add_row(vec![name.clone(), format!("FAILED: {e}")]);
                }
                Ok((pose, angles)) => {
                    let d = &pose.fit.as_ref().expect("a fitted pose").diagnostics;
                    let ang = angles
                        .map(|v| v.map(|x| format!("{x:.3}")))
                        .unwrap_or_else(|| ["–".into(), "–".into(), "–".into()]);
                    t.add_row(vec![
                        name.clone(),
                        ang[0].clone(),
                        ang[1].clone(),
                        ang[2].clone(),
                        d.robust_sigma_mm
                            .iter()
                            .map(|x| format!("{x:.3}"))
                            .collect::<Vec<_>>()
                            .join("/"),
                        format!("{:.2e}", d.coplanarity_mm),
                        d.evaluations.to_string(),
                        if d.converged {
                            "yes".into()
                        } else {
                            "NO".into()
                        },
                        format!("{:.0}", d.condition_number),
                    ]);
                }
            }
        }
        let reference = sweep
            .angles
            .as_ref()
            .map(|a| format!("proximal angle relative to pose {}", a.reference_pose + 1))
            .unwrap_or_else(|| "no pose reconstructed".into());
        outln!(
            "{} method, {} — {reference}\n{t}",
            match s.reconstruct.method {
                FitMethod::Paper => "paper",
                FitMethod::Chain => "chain",
            },
            instrument.name()
        );
    }
    if failed > 0 {
        return Err(Failure::Other(anyhow::anyhow!(
            "{failed} of {} poses failed",
            rows.len()
        )));
    }
    Ok(())
}
