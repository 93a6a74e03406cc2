//! One acquisition run of an instrument: its own physical sweep, its frame placed once for the
//! whole sweep, and a scan of every pose, each draw on its own keyed stream.

use glam::DVec3;
use rayon::prelude::*;

use crate::Scanner;
use crate::physics::{Mechanism, RunConditions, TruthSweep, simulate_sweep};
use crate::rng;
use crate::scenario::Scenario;

use super::error::InstrumentError;
use super::frame::InstrumentFrame;
use super::laser::{
    LaserScan, LaserSetup, laser_point_sigmas, scan_laser_points_each, scan_laser_with,
};
use super::link::Links;
use super::scene::Scene;
use super::systematics::{LaserErrors, WhiteLightErrors};
use super::white_light::{
    ColourScan, WhiteLightRig, WhiteLightSetup, scan_white_light_points_each,
    scan_white_light_with, white_light_point_sigmas,
};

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

/// The arm's systematic errors for a sweep.
pub fn laser_errors(s: &Scenario, seed: u64) -> LaserErrors {
    LaserErrors::draw(&s.instruments.laser.systematics, seed)
}

/// The white-light system's systematic errors for a sweep.
pub fn white_light_errors(s: &Scenario, seed: u64) -> WhiteLightErrors {
    let w = &s.instruments.white_light;
    WhiteLightErrors::draw(&w.systematics, w.pixels, seed)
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

/// The instrument's own physical sweep (run name `name`) and a scan of each selected pose
/// (all if None) by `scan`, as [`scan_poses`] makes them.
fn acquire<T: Send>(
    s: &Scenario,
    seed: u64,
    links: &Links,
    name: &str,
    poses: Option<&[usize]>,
    scan: impl Fn(usize, &Scene, &mut rand_chacha::ChaCha12Rng) -> Result<T, InstrumentError> + Sync,
) -> Result<(TruthSweep, Vec<T>), InstrumentError> {
    let truth = simulate_sweep(s, &RunConditions::draw(s, seed, name))?;
    let scans = scan_poses(s, links, &truth, poses, |k, scene| {
        let mut r = rng::stream(seed, &format!("instrument/{name}/noise"), k as u64);
        scan(k, scene, &mut r)
    })?;
    Ok((truth, scans))
}

/// A scan by `scan` of each selected pose of `truth` (all if None), the instrument's own
/// sweep. Poses scan in parallel: each draws from its own streams, keyed by the pose's index,
/// so the result is the same on any number of threads.
fn scan_poses<T: Send>(
    s: &Scenario,
    links: &Links,
    truth: &TruthSweep,
    poses: Option<&[usize]>,
    scan: impl Fn(usize, &Scene) -> Result<T, InstrumentError> + Sync,
) -> Result<Vec<T>, InstrumentError> {
    let m = Mechanism::from_scenario(s);
    let all: Vec<usize> = (0..truth.poses.len()).collect();
    poses
        .unwrap_or(&all)
        .par_iter()
        // One task a pose: a pose takes tens of milliseconds, and a thread left with a run of
        // them at the end of a sweep would keep the others idle (rayon splits a slice into a
        // few runs, and a run being walked cannot be stolen).
        .with_max_len(1)
        .map(|&k| {
            let pose = truth
                .poses
                .get(k)
                .ok_or_else(|| InstrumentError::Placement {
                    instrument: "acquisition",
                    message: format!(
                        "pose {k} is not in the sweep of {} poses",
                        truth.poses.len()
                    ),
                })?;
            let scene = Scene::with_links(&m, links, pose, Some(s.instruments.table.offset_mm));
            scan(k, &scene)
        })
        .collect()
}

/// The conditions of `scanner`'s own physical sweep under `seed` (the run named after it).
pub fn scanner_conditions(s: &Scenario, seed: u64, scanner: Scanner) -> RunConditions {
    RunConditions::draw(s, seed, scanner.name())
}

/// The white-noise stream of `scanner`'s scan of pose `k`.
fn noise_stream(seed: u64, scanner: Scanner, k: usize) -> rand_chacha::ChaCha12Rng {
    rng::stream(
        seed,
        &format!("instrument/{}/noise", scanner.name()),
        k as u64,
    )
}

/// Runs the laser's own sweep and scans the poses selected by `poses` (all if None).
pub fn acquire_laser(
    s: &Scenario,
    seed: u64,
    poses: Option<&[usize]>,
) -> Result<LaserRun, InstrumentError> {
    let frame = laser_frame(s, seed);
    let errors = laser_errors(s, seed);
    let cfg = &s.instruments.laser;
    let links = Links::from_scenario(s, seed);
    let (truth, scans) = acquire(s, seed, &links, "laser", poses, |pose, scene, r| {
        let setup = LaserSetup {
            frame: &frame,
            errors: &errors,
            pose,
        };
        scan_laser_with(cfg, scene, setup, r)
    })?;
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
    let rig = white_light_rig(s, seed)?;
    let errors = white_light_errors(s, seed);
    let cfg = &s.instruments.white_light;
    let links = Links::from_scenario(s, seed);
    let (truth, scans) = acquire(s, seed, &links, "white_light", poses, |pose, scene, r| {
        let setup = WhiteLightSetup {
            rig: &rig,
            errors: &errors,
            pose,
        };
        scan_white_light_with(cfg, scene, setup, r)
    })?;
    Ok(WhiteLightRun { truth, rig, scans })
}

/// One laser pose as plain clouds, mm: proximal, medial, distal.
pub type LabelledClouds = [Vec<[f64; 3]>; 3];
/// One white-light pose as plain points (mm) and their colours.
pub type ColouredCloud = (Vec<[f64; 3]>, Vec<[u8; 3]>);

/// The laser's clouds (mm, arm frame, without the per-point truth) of every pose of `truth`,
/// the laser's own sweep of `s` under `seed`: once for the arm's systematic errors of each of
/// `variants` (scenarios that differ from `s` in those errors alone; `&[s]` for the run
/// itself), from one casting of each pose's rays. `links` are the finger's links for `seed`
/// ([`Links::from_scenario`]), made once for every instrument of the run. The arm's frame,
/// and per variant its clouds per pose; each pose's scan is reduced as soon as it is made.
pub fn scan_laser_sweep(
    s: &Scenario,
    variants: &[&Scenario],
    seed: u64,
    links: &Links,
    truth: &TruthSweep,
) -> Result<(InstrumentFrame, Vec<Vec<LabelledClouds>>), InstrumentError> {
    let frame = laser_frame(s, seed);
    let errors: Vec<LaserErrors> = variants.iter().map(|v| laser_errors(v, seed)).collect();
    let cfg = &s.instruments.laser;
    let per_pose = scan_poses(s, links, truth, None, |pose, scene| {
        let setups: Vec<LaserSetup> = errors
            .iter()
            .map(|errors| LaserSetup {
                frame: &frame,
                errors,
                pose,
            })
            .collect();
        let mut rngs: Vec<_> = errors
            .iter()
            .map(|_| noise_stream(seed, Scanner::Laser, pose))
            .collect();
        let scans = scan_laser_points_each(cfg, scene, &setups, &mut rngs)?;
        Ok(scans.iter().map(LaserScan::clouds_mm).collect::<Vec<_>>())
    })?;
    Ok((frame, by_variant(per_pose, variants.len())))
}

/// The white light's coloured clouds (mm, rig frame, without the per-point truth) of every
/// pose of `truth`, once for the rig's systematic errors of each of `variants`, as
/// [`scan_laser_sweep`] makes the laser's.
pub fn scan_white_light_sweep(
    s: &Scenario,
    variants: &[&Scenario],
    seed: u64,
    links: &Links,
    truth: &TruthSweep,
) -> Result<(WhiteLightRig, Vec<Vec<ColouredCloud>>), InstrumentError> {
    let rig = white_light_rig(s, seed)?;
    let errors: Vec<WhiteLightErrors> = variants
        .iter()
        .map(|v| white_light_errors(v, seed))
        .collect();
    let cfg = &s.instruments.white_light;
    let per_pose = scan_poses(s, links, truth, None, |pose, scene| {
        let setups: Vec<WhiteLightSetup> = errors
            .iter()
            .map(|errors| WhiteLightSetup {
                rig: &rig,
                errors,
                pose,
            })
            .collect();
        let mut rngs: Vec<_> = errors
            .iter()
            .map(|_| noise_stream(seed, Scanner::WhiteLight, pose))
            .collect();
        let scans = scan_white_light_points_each(cfg, scene, &setups, &mut rngs)?;
        Ok(scans
            .into_iter()
            .map(|scan| (scan.points_mm(), scan.colours))
            .collect::<Vec<_>>())
    })?;
    Ok((rig, by_variant(per_pose, variants.len())))
}

/// Per pose, a value per variant → per variant, a value per pose.
fn by_variant<T>(per_pose: Vec<Vec<T>>, variants: usize) -> Vec<Vec<T>> {
    let mut out: Vec<Vec<T>> = (0..variants)
        .map(|_| Vec::with_capacity(per_pose.len()))
        .collect();
    for pose in per_pose {
        for (v, x) in out.iter_mut().zip(pose) {
            v.push(x);
        }
    }
    out
}

/// One laser pose for the Cramér–Rao bound: the clouds as delivered, and each point's noise
/// off its phalanx (1σ, mm; None off it or for an outlier: [`laser_point_sigmas`]).
pub type LaserSigmas = (LabelledClouds, [Vec<Option<f64>>; 3]);

/// One white-light pose for the bound: the cloud as delivered, and each point's phalanx and
/// noise off it ([`white_light_point_sigmas`]).
pub type WhiteLightSigmas = (ColouredCloud, Vec<Option<(crate::Phalanx, f64)>>);

/// The laser run of [`acquire_laser_clouds`] (the same draws, so the same clouds), with each
/// point's noise for the Cramér–Rao bound; each pose's truth is dropped once it is reduced.
pub fn acquire_laser_sigmas(
    s: &Scenario,
    seed: u64,
    links: &Links,
) -> Result<Vec<LaserSigmas>, InstrumentError> {
    let frame = laser_frame(s, seed);
    let errors = laser_errors(s, seed);
    let cfg = &s.instruments.laser;
    let (_, poses) = acquire(s, seed, links, "laser", None, |pose, scene, r| {
        let setup = LaserSetup {
            frame: &frame,
            errors: &errors,
            pose,
        };
        scan_laser_with(cfg, scene, setup, r)
            .map(|scan| (scan.clouds_mm(), laser_point_sigmas(cfg, &frame, &scan)))
    })?;
    Ok(poses)
}

/// The white-light run of [`acquire_white_light_clouds`], with each point's noise for the
/// bound.
pub fn acquire_white_light_sigmas(
    s: &Scenario,
    seed: u64,
    links: &Links,
) -> Result<Vec<WhiteLightSigmas>, InstrumentError> {
    let rig = white_light_rig(s, seed)?;
    let errors = white_light_errors(s, seed);
    let cfg = &s.instruments.white_light;
    let (_, poses) = acquire(s, seed, links, "white_light", None, |pose, scene, r| {
        let setup = WhiteLightSetup {
            rig: &rig,
            errors: &errors,
            pose,
        };
        scan_white_light_with(cfg, scene, setup, r).map(|scan| {
            let sigmas = white_light_point_sigmas(cfg, &rig, &scan);
            ((scan.points_mm(), scan.colours), sigmas)
        })
    })?;
    Ok(poses)
}
