use std::path::Path;

use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};
use digitus::PerPhalanx;
use digitus::exchange::{TruthDocument, TruthPoseDocument, to_sorted_json_pretty};
use digitus::physics::{RunConditions, simulate_sweep};

use super::Failure;

pub(crate) fn run(path: &Path, seed: Option<u64>, as_json: bool) -> Result<(), Failure> {
    let s = digitus::scenario::load_file(path)?;
    let seed = seed.unwrap_or(s.seed);
    let run = RunConditions::draw(&s, seed, "truth");
    let sweep = simulate_sweep(&s, &run).map_err(|e| Failure::Other(e.into()))?;
    if as_json {
        let deg = |v: [f64; 3]| PerPhalanx::from_array(v.map(f64::to_degrees));
        let doc = TruthDocument {
            scenario: s.name.clone(),
            seed,
            poses: sweep
                .poses
                .iter()
                .map(|p| TruthPoseDocument {
                    motor_deg: p.motor_commanded.to_degrees(),
                    motor_actual_deg: p.motor_actual.to_degrees(),
                    joint_deg: deg(p.joints),
                    inclination_deg: p.inclinations.map(deg),
                    tension_n: p.tension,
                    antagonist_tension_n: p.antagonist_tension,
                    settled: p.settled,
                })
                .collect(),
        };
        outln!("{}", to_sorted_json_pretty(&doc));
        return Ok(());
    }
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED).set_header(vec![
        "motor °",
        "proximal °",
        "medial °",
        "distal °",
        "incl. prox °",
        "incl. med °",
        "incl. dist °",
        "tension N",
        "settled",
    ]);
    for p in &sweep.poses {
        let inc = p
            .inclinations
            .map(|v| v.map(|a| format!("{:.3}", a.to_degrees())))
            .unwrap_or_else(|| ["–".into(), "–".into(), "–".into()]);
        t.add_row(vec![
            format!("{:.1}", p.motor_commanded.to_degrees()),
            format!("{:.3}", p.joints[0].to_degrees()),
            format!("{:.3}", p.joints[1].to_degrees()),
            format!("{:.3}", p.joints[2].to_degrees()),
            inc[0].clone(),
            inc[1].clone(),
            inc[2].clone(),
            format!("{:.3}", p.tension),
            if p.settled { "yes".into() } else { "NO".into() },
        ]);
    }
    outln!("{} — seed {seed}\n{t}", s.name);
    Ok(())
}
