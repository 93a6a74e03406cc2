#![allow(dead_code)]
use std::path::{Path, PathBuf};

use digitus::scenario::{Scenario, load_file};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn paper() -> Scenario {
    load_file(&root().join("scenarios/paper.toml")).expect("paper.toml is valid")
}

pub fn paper_text() -> String {
    std::fs::read_to_string(root().join("scenarios/paper.toml")).unwrap()
}

pub fn bin() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_digitus"))
}
