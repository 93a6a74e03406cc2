use std::path::Path;

use anyhow::Context;
use serde_json::json;

use digitus::instrument::{
    Instrument, InstrumentFrame, PlyCloud, acquire_laser, acquire_white_light, write_ply,
};
use digitus::physics::{Mechanism, TruthPose};
use digitus::scenario::Phalanx;

use super::{Failure, write_atomic};

pub(crate) fn run(
    path: &Path,
    instrument: &str,
    motor_deg: f64,
    seed: Option<u64>,
    ascii: bool,
    out: &Path,
) -> Result<(), Failure> {
    let s = digitus::scenario::load_file(path)?;
    let instrument: Instrument = instrument
        .parse()
        .map_err(|e: digitus::instrument::InstrumentError| Failure::Input(e.into()))?;
    let seed = seed.unwrap_or(s.seed);
    let angles = s.sweep.motor_angles_deg();
    let k = angles
        .iter()
        .position(|a| (a - motor_deg).abs() < 1e-9)
        .ok_or_else(|| {
            Failure::Input(anyhow::anyhow!(
                "--motor-deg {motor_deg}: expected one of the sweep's motor angles in {} ({})",
                path.display(),
                angles
                    .iter()
                    .map(|a| format!("{a}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
    let m = Mechanism::from_scenario(&s);
    let comment = |frame: &str| {
        vec![
            format!(
                "digitus scan {} seed {seed} motor_deg {motor_deg}",
                instrument.name()
            ),
            format!("units mm, {frame}"),
        ]
    };
    let (cloud, frame, truth): (PlyCloud, InstrumentFrame, TruthPose) = match instrument {
        Instrument::Laser => {
            let run = acquire_laser(&s, seed, Some(&[k])).map_err(|e| Failure::Input(e.into()))?;
            let scan = &run.scans[0];
            let mut points = Vec::new();
            let mut labels = Vec::new();
            for (j, c) in scan.clouds.iter().enumerate() {
                points.extend(c.iter().map(|p| p.to_array()));
                labels.extend(std::iter::repeat_n(j as i32, c.len()));
            }
            let cloud = PlyCloud {
                points,
                labels: Some(labels),
                colours: None,
                comments: comment("laser arm frame; label 0 proximal, 1 medial, 2 distal"),
            };
            (cloud, run.frame, run.truth.poses[k].clone())
        }
        Instrument::WhiteLight => {
            let run =
                acquire_white_light(&s, seed, Some(&[k])).map_err(|e| Failure::Input(e.into()))?;
            let scan = &run.scans[0];
            let cloud = PlyCloud {
                points: scan.points_mm(),
                labels: None,
                colours: Some(scan.colours.clone()),
                comments: comment("white-light rig frame, z along the observation direction"),
            };
            (cloud, run.rig.frame, run.truth.poses[k].clone())
        }
    };
    let bytes = write_ply(&cloud, ascii).map_err(|e| Failure::Other(e.into()))?;
    write_atomic(out, &bytes).map_err(Failure::Other)?;

    let mut joints = serde_json::Map::new();
    let mut axes = serde_json::Map::new();
    for p in Phalanx::ALL {
        let j = p.index();
        joints.insert(p.name().into(), json!(truth.joints[j].to_degrees()));
        let start = truth.links[j].hinge * 1e3;
        let dir = truth.links[j].axis;
        let end = start + dir * (m.lengths[j] * 1e3);
        axes.insert(
            p.name().into(),
            json!({
                "axis_start_mm": frame.to_instrument(start).to_array(),
                "axis_end_mm": frame.to_instrument(end).to_array(),
                "radius_mm": m.radii[j] * 1e3,
            }),
        );
    }
    let doc = json!({
        "scenario": s.name, "seed": seed, "instrument": instrument.name(),
        "motor_deg": motor_deg, "motor_actual_deg": truth.motor_actual.to_degrees(),
        "joint_deg": joints, "phalanges": axes, "points": cloud.points.len(),
    });
    let truth_path = out.with_extension("truth.json");
    let text = serde_json::to_string_pretty(&doc)
        .context("truth JSON")
        .map_err(Failure::Other)?;
    write_atomic(&truth_path, text.as_bytes()).map_err(Failure::Other)?;
    outln!(
        "wrote {} ({} points) and {}",
        out.display(),
        cloud.points.len(),
        truth_path.display()
    );
    Ok(())
}
