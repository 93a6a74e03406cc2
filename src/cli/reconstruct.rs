//! `digitus reconstruct`: the paper's pipeline on clouds from PLY files, one pose per file (or
//! per triple of per-phalanx files), in sweep order. A file that cannot be read or a pose that
//! does not reconstruct is reported with its error; the other poses still reconstruct, and the
//! exit code is 1 if any pose failed.

use std::path::{Path, PathBuf};

use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};

use digitus::Scanner;
use digitus::exchange::{
    AxisDocument, PlyCloud, PoseDocument, ReconstructDocument, read_ply, to_sorted_json_pretty,
};
use digitus::reconstruct::{Pipeline, PoseCloud, PoseReconstruction};
use digitus::scenario::FitMethod;
use digitus::{PerPhalanx, Phalanx};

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
    instrument: Scanner,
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
    let bytes = digitus::input::read(path, digitus::input::PLY)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    read_ply(&bytes, &path.display().to_string()).map_err(|e| e.to_string())
}

/// A laser PLY with a `label` per vertex: 0 proximal, 1 medial, 2 distal; other labels are not
/// the finger and are left out.
fn labelled(path: &Path) -> Result<PoseCloud, String> {
    read(path)?.into_labelled().ok_or_else(|| {
        format!(
            "{}: expected a `label` vertex property (0 proximal, 1 medial, 2 distal) in a laser cloud; \
             give per-phalanx files with --proximal/--medial/--distal otherwise",
            path.display()
        )
    })
}

fn coloured(path: &Path) -> Result<PoseCloud, String> {
    read(path)?.into_coloured().ok_or_else(|| {
        format!(
            "{}: expected red, green and blue vertex properties in a white-light cloud",
            path.display()
        )
    })
}

pub(crate) fn run(a: Args) -> Result<(), Failure> {
    let mut s = digitus::scenario::load_file(&a.finger)?;
    match a.method.as_deref() {
        Some("chain") => s.reconstruct.method = FitMethod::Chain,
        Some(_) => s.reconstruct.method = FitMethod::Paper,
        None => {}
    }
    let instrument = a.instrument;
    let inputs = inputs(&a, instrument)?;
    let pipeline = Pipeline::for_scanner(&s, instrument);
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
    let mut rows: Vec<Row> = Vec::new();
    for (name, cloud) in &inputs {
        let outcome = match cloud {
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

    if a.json {
        let doc = ReconstructDocument {
            finger: a.finger.display().to_string(),
            instrument: instrument.name(),
            method: s.reconstruct.method,
            plane_normal: sweep.angles.as_ref().map(|a| a.plane_normal),
            reference_pose: sweep.angles.as_ref().map(|a| a.reference_pose),
            poses: rows
                .iter()
                .map(|(name, o)| pose_document(name, o))
                .collect(),
        };
        outln!("{}", to_sorted_json_pretty(&doc));
    } else {
        let reference = sweep.angles.as_ref().map(|a| a.reference_pose);
        outln!(
            "{}",
            table(s.reconstruct.method, instrument, reference, &rows)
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

/// One pose of the `--json` document.
fn pose_document(
    file: &str,
    outcome: &Result<(PoseReconstruction, Option<[f64; 3]>), String>,
) -> PoseDocument {
    match outcome {
        Err(e) => PoseDocument::Failed {
            file: file.to_string(),
            error: e.clone(),
        },
        Ok((pose, angles)) => {
            let fit = pose.fit.as_ref().expect("a fitted pose");
            PoseDocument::Ok {
                file: file.to_string(),
                joint_deg: angles.map(PerPhalanx::from_array),
                axes: Phalanx::ALL
                    .iter()
                    .map(|&p| {
                        let ax = &fit.axes[p.index()];
                        AxisDocument {
                            phalanx: p,
                            start_mm: ax.start_mm,
                            end_mm: ax.end_mm,
                            direction: ax.direction,
                            radius_mm: ax.radius_mm,
                        }
                    })
                    .collect(),
                diagnostics: Box::new(fit.diagnostics.clone()),
                split: pose.split,
            }
        }
    }
}

/// A pose's name and what became of it.
type Row = (
    String,
    Result<(PoseReconstruction, Option<[f64; 3]>), String>,
);

/// The poses as a table, with the method, the instrument and the proximal reference pose.
fn table(method: FitMethod, instrument: Scanner, reference: Option<usize>, rows: &[Row]) -> String {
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
    for (name, o) in rows {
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
    let reference = reference
        .map(|r| format!("proximal angle relative to pose {}", r + 1))
        .unwrap_or_else(|| "no pose reconstructed".into());
    format!(
        "{} method, {} — {reference}\n{t}",
        match method {
            FitMethod::Paper => "paper",
            FitMethod::Chain => "chain",
        },
        instrument.name()
    )
}

/// A pose's name and its cloud, or why it could not be read.
type Input = (String, Result<PoseCloud, String>);

/// Each pose the arguments name.
fn inputs(a: &Args, instrument: Scanner) -> Result<Vec<Input>, Failure> {
    let split_files = !(a.proximal.is_empty() && a.medial.is_empty() && a.distal.is_empty());
    let usage = |m: String| Failure::Input(anyhow::anyhow!(m));
    if split_files {
        if instrument != Scanner::Laser {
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
    Ok(if split_files {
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
                    Scanner::Laser => labelled(f),
                    Scanner::WhiteLight => coloured(f),
                };
                (f.display().to_string(), cloud)
            })
            .collect()
    })
}
