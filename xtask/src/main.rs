//! Project chores: `cargo xtask ci` (what CI runs: `.ci/run`, the one definition of the CI steps)
//! and `cargo xtask bench`.

use std::process::Command;

use anyhow::{Context, Result, bail};

fn cargo(args: &[&str]) -> Result<()> {
    eprintln!("$ cargo {}", args.join(" "));
    let status = Command::new(env!("CARGO"))
        .args(args)
        .status()
        .context("running cargo")?;
    if !status.success() {
        bail!("cargo {} failed ({status})", args.join(" "));
    }
    Ok(())
}

fn main() -> Result<()> {
    let task = std::env::args().nth(1).unwrap_or_default();
    match task.as_str() {
        "ci" => {
            let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .parent()
                .context("xtask sits inside the workspace")?;
            let status = Command::new("bash")
                .arg(root.join(".ci/run"))
                .status()
                .context("running .ci/run")?;
            if !status.success() {
                bail!(".ci/run failed ({status})");
            }
        }
        "test" => cargo(&["test", "--release", "--workspace"])?,
        "bench" => cargo(&[
            "bench",
            "--bench",
            "sweep",
            "--bench",
            "instruments",
            "--bench",
            "reconstruct",
            "--bench",
            "run",
            "--bench",
            "montecarlo",
            "--bench",
            "exchange",
        ])?,
        _ => bail!("usage: cargo xtask ci|test|bench"),
    }
    Ok(())
}
