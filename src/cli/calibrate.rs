use std::path::Path;

use anyhow::Context;

use digitus::Phalanx;
use digitus::physics::{TargetCurves, calibrate};

use super::{Failure, write_atomic};

pub(crate) fn run(
    path: &Path,
    target: &Path,
    out: Option<&Path>,
    restarts: usize,
    rounds: usize,
    write: bool,
) -> Result<(), Failure> {
    let s = digitus::scenario::load_file(path)?;
    let text = digitus::input::read_text(target, digitus::input::TABLE)
        .with_context(|| format!("{}: cannot read", target.display()))
        .map_err(Failure::Input)?;
    let curves = TargetCurves::from_csv(&text, &target.display().to_string())
        .map_err(|e| Failure::Input(e.into()))?;
    let report = calibrate(&s, &curves, restarts, rounds).map_err(|e| Failure::Other(e.into()))?;
    for p in Phalanx::ALL {
        outln!(
            "{:>8}: RMS {:.3}°, largest {:.3}° from the target",
            p.name(),
            report.rms_deg[p.index()],
            report.max_deg[p.index()]
        );
    }
    let original = digitus::input::read_text(path, digitus::input::SCENARIO)
        .with_context(|| format!("{}: cannot read", path.display()))
        .map_err(Failure::Input)?;
    let fitted = digitus::scenario::rewrite(&original, &s, &report.scenario)
        .map_err(|e| Failure::Other(anyhow::anyhow!("{}: {e}", path.display())))?;
    match (out, write) {
        (Some(o), _) => {
            write_atomic(o, fitted.as_bytes()).map_err(Failure::Other)?;
            outln!("wrote {}", o.display());
        }
        (None, true) => {
            write_atomic(path, fitted.as_bytes()).map_err(Failure::Other)?;
            outln!("updated {}", path.display());
        }
        (None, false) => {
            let doc: toml::Value = toml::to_string(&report.scenario)
                .ok()
                .and_then(|t| toml::from_str(&t).ok())
                .context("serialising the scenario")
                .map_err(Failure::Other)?;
            for section in ["joints", "actuator", "antagonist"] {
                if let Some(v) = doc.get(section) {
                    let mut t = toml::Table::new();
                    t.insert(section.into(), v.clone());
                    outln!("{}", toml::to_string_pretty(&t).expect("table"));
                }
            }
        }
    }
    Ok(())
}
