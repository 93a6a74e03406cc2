//! One acquisition run of an instrument: its own physical sweep, its frame placed once for the
//! whole sweep, and a scan of every pose, each draw on its own keyed stream.

use rapier3d_f64::glamx::DVec3;
use rayon::prelude::*;

use crate::physics::{Mechanism, RunConditions, TruthSweep, simulate_sweep};
use crate::rng;
use crate::scenario::Scenario;

use super::error::InstrumentError;
use super::frame::InstrumentFrame;
use super::laser::{LaserScan, check_laser, scan_laser};
use super::scene::Scene;
use super::white_light::{ColourScan, WhiteLightRig, scan_white_light};

/// A laser run: truth of its sweep, the arm's frame and one scan per pose.
pub struct LaserRun {
    pub truth: TruthSweep,
    pub frame: InstrumentFrame,
    pub scans: Vec<LaserScan>,
}

/// A white-light run.
pub struct WhiteLightRun {
    pub truth: TruthSweep,
    pub rig: WhiteLightRig,
    pub scans: Vec<ColourScan>,
}

/// The finger's nominal centre for aiming instruments: mid-way along the open finger, mm.
fn aim(m: &Mechanism) -> DVec3 {
    DVec3::new(0.5 * m.lengths.iter().sum::<f64>() * 1e3, 0.0, 0.0)
}

/// The arm's frame for a sweep: nominally looking down −z at the finger from 200 mm, moved by
/// the scenario's jitter.
pub fn laser_frame(s: &Scenario, seed: u64) -> InstrumentFrame {
    let m = Mechanism::from_scenario(s);
    let cfg = &s.instruments.laser;
    let mut r = rng::stream(seed, "instrument/laser/placement", 0);
    InstrumentFrame::looking(aim(&m) + DVec3::new(0.0, 0.0, 200.0), -DVec3::Z, DVec3::X).jittered(
        cfg.frame_jitter_deg,
        cfg.frame_jitter_mm,
        &mut r,
    )
}

/// The camera pair for a sweep.
pub fn white_light_rig(s: &Scenario, seed: u64) -> Result<WhiteLightRig, InstrumentError> {
    let m = Mechanism::from_scenario(s);
    let mut r = rng::stream(seed, "instrument/white_light/placement", 0);
    WhiteLightRig::place(
        &s.instruments.white_light,
        aim(&m) + DVec3::new(0.0, 20.0, 0.0),
        &mut r,
    )
}

/// Runs the laser's own sweep and scans the poses selected by `poses` (all if None).
pub fn acquire_laser(
    s: &Scenario,
    seed: u64,
    poses: Option<&[usize]>,
) -> Result<LaserRun, InstrumentError> {
    let m = Mechanism::from_scenario(s);
    let frame = laser_frame(s, seed);
    let truth = simulate_sweep(s, &RunConditions::draw(s, seed, "laser"))?;
    let all: Vec<usize> = (0..truth.poses.len()).collect();
    // Poses scan in parallel: each draws from its own stream, so the result is the same on
    // any number of threads.
    let scans = poses
        .unwrap_or(&all)
        .par_iter()
        .map(|&k| {
            let scene = Scene::new(&m, &truth.poses[k], Some(s.instruments.table.offset_mm));
            check_laser(&s.instruments.laser, &scene)?;
            let mut r = rng::stream(seed, "instrument/laser/noise", k as u64);
            scan_laser(&s.instruments.laser, &scene, &frame, &mut r)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(LaserRun {
        truth,
        frame,
        scans,
    })
}

/// Runs the white light's own sweep and scans the selected poses.
pub fn acquire_white_light(
    s: &Scenario,
    seed: u64,
    poses: Option<&[usize]>,
) -> Result<WhiteLightRun, InstrumentError> {
    let m = Mechanism::from_scenario(s);
    let rig = white_light_rig(s, seed)?;
    let truth = simulate_sweep(s, &RunConditions::draw(s, seed, "white_light"))?;
    let all: Vec<usize> = (0..truth.poses.len()).collect();
    let scans = poses
        .unwrap_or(&all)
        .par_iter()
        .map(|&k| {
            let scene = Scene::new(&m, &truth.poses[k], Some(s.instruments.table.offset_mm));
            let mut r = rng::stream(seed, "instrument/white_light/noise", k as u64);
            scan_white_light(&s.instruments.white_light, &scene, &rig, &mut r)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(WhiteLightRun { truth, rig, scans })
}
