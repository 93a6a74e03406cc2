//! digitus: a simulation-backed validation harness for the vision-based measurement of the
//! joint angles of an underactuated, tendon-driven finger (Cosenza et al., 2022).
//!
//! Data flows one way: [`scenario`] → [`physics`] → [`instrument`] → [`reconstruct`] →
//! [`score`] → [`study`] → [`report`], composed by the [`run`] layer; every file format is
//! [`exchange`]'s. The stages share one vocabulary: [`Phalanx`], [`Source`] and the containers
//! keyed by them, [`PerPhalanx`] and [`PerSource`].
//! The library never prints; the `digitus` binary (`src/main.rs`, `src/cli/`) does.

mod csv_line;
pub mod exchange;
pub mod input;
pub mod instrument;
pub mod paper;
pub mod physics;
pub mod reconstruct;
pub mod report;
pub mod rng;
pub mod run;
pub mod scenario;
pub mod score;
pub mod study;
mod vocabulary;

pub use vocabulary::{Influence, PerPhalanx, PerSource, Phalanx, Scanner, Source};
