//! Helpers the behaviour modules share: the project root, paper.toml and ideal.toml, the
//! digitus binary.

use std::path::{Path, PathBuf};

use digitus::scenario::{Scenario, load_file};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn paper() -> Scenario {
    load_file(&root().join("scenarios/paper.toml")).expect("paper.toml is valid")
}

/// scenarios/ideal.toml: paper.toml's finger as perfect cylinders (no as-built feature): the
/// finger on which the fits' accuracy and the plumbing are pinned.
pub fn ideal() -> Scenario {
    load_file(&root().join("scenarios/ideal.toml")).expect("ideal.toml is valid")
}

/// scenarios/ci/quick.toml: paper.toml (as built) with six poses and sparser instruments.
pub fn quick() -> Scenario {
    load_file(&root().join("scenarios/ci/quick.toml")).expect("quick.toml is valid")
}

pub fn paper_text() -> String {
    std::fs::read_to_string(root().join("scenarios/paper.toml")).unwrap()
}

pub fn bin() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_digitus"))
}

/// Angle between a fitted axis direction and a true one, degrees (sign-free).
pub fn axis_error_deg(fitted: [f64; 3], truth: glam::DVec3) -> f64 {
    glam::DVec3::from_array(fitted)
        .normalize()
        .dot(truth.normalize())
        .abs()
        .min(1.0)
        .acos()
        .to_degrees()
}

/// Writes `dir/name`: a scenario that extends scenarios/ci/ideal.toml (quick.toml's sampling on
/// the ideal finger, where every pose converges) with `extra` (TOML).
pub fn quick_with(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let path = dir.join(name);
    let text = format!(
        "extends = \"{}\"\n{extra}",
        root().join("scenarios/ci/ideal.toml").display()
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs the `digitus` binary from the project root.
pub fn digitus<I, S>(args: I) -> std::process::Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    std::process::Command::new(bin())
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

/// Asserts that the command succeeded, showing its output otherwise; returns the output.
pub fn succeeds(out: std::process::Output) -> std::process::Output {
    assert!(
        out.status.success(),
        "{:?}\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
