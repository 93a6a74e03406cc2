use std::path::Path;

use digitus::Scanner;
use digitus::exchange::{
    PlyCloud, PlyEncoding, ScanAxis, ScanTruth, pose_at, to_sorted_json_pretty, write_ply,
};
use digitus::instrument::{InstrumentFrame, acquire_laser, acquire_white_light};
use digitus::physics::{Mechanism, TruthPose};
use digitus::reconstruct::PoseCloud;
use digitus::{PerPhalanx, Phalanx};

use super::{Failure, write_atomic};

pub(crate) fn run(
    path: &Path,
    instrument: Scanner,
    motor_deg: f64,
    seed: Option<u64>,
    ascii: bool,
    out: &Path,
) -> Result<(), Failure> {
    let s = digitus::scenario::load_file(path)?;
    let seed = seed.unwrap_or(s.seed);
    let angles = s.sweep.motor_angles_deg();
    let k = pose_at(&angles, motor_deg).ok_or_else(|| {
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
        Scanner::Laser => {
            let run = acquire_laser(&s, seed, Some(&[k])).map_err(|e| Failure::Input(e.into()))?;
            let cloud = PlyCloud::of_pose(
                &PoseCloud::Labelled(run.scans[0].clouds_mm()),
                comment("laser arm frame; label 0 proximal, 1 medial, 2 distal"),
            );
            (cloud, run.frame, run.truth.poses[k].clone())
        }
        Scanner::WhiteLight => {
            let run =
                acquire_white_light(&s, seed, Some(&[k])).map_err(|e| Failure::Input(e.into()))?;
            let scan = &run.scans[0];
            let cloud = PlyCloud::of_pose(
                &PoseCloud::Coloured {
                    points: scan.points_mm(),
                    colours: scan.colours.clone(),
                },
                comment("white-light rig frame, z along the observation direction"),
            );
            (cloud, run.rig.frame, run.truth.poses[k].clone())
        }
    };
    let encoding = if ascii {
        PlyEncoding::Ascii
    } else {
        PlyEncoding::BinaryLittleEndian
    };
    let bytes = write_ply(&cloud, encoding).map_err(|e| Failure::Other(e.into()))?;
    write_atomic(out, &bytes).map_err(Failure::Other)?;

    let phalanges = PerPhalanx::from_fn(|p: Phalanx| {
        let j = p.index();
        let start = truth.links[j].hinge * 1e3;
        let dir = truth.links[j].axis;
        let end = start + dir * (m.lengths[j] * 1e3);
        ScanAxis {
            axis_start_mm: frame.to_instrument(start).to_array(),
            axis_end_mm: frame.to_instrument(end).to_array(),
            radius_mm: m.radii[j] * 1e3,
        }
    });
    let doc = ScanTruth {
        scenario: s.name.clone(),
        seed,
        instrument: instrument.name(),
        motor_deg,
        motor_actual_deg: truth.motor_actual.to_degrees(),
        joint_deg: PerPhalanx::from_array(truth.joints.map(f64::to_degrees)),
        phalanges,
        points: cloud.points.len(),
    };
    let truth_path = out.with_extension("truth.json");
    let text = to_sorted_json_pretty(&doc);
    write_atomic(&truth_path, text.as_bytes()).map_err(Failure::Other)?;
    outln!(
        "wrote {} ({} points) and {}",
        out.display(),
        cloud.points.len(),
        truth_path.display()
    );
    Ok(())
}
