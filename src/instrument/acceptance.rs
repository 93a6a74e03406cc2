//! Acceptance tests of the synthetic instruments, as a metrology lab runs them on the real
//! ones: VDI/VDE 2634 Part 2 (and ISO 10360-8) for the scanners — a sphere in several
//! positions (probing error form P_F and size P_S), a ball bar in several orientations
//! (sphere-spacing error SD), a plane (flatness F) — and a tilt-table sweep for the
//! inclinometer (largest deviation). Each artefact is scanned through the instrument's own
//! measurement chain (the one its finger scans use: noise, systematics, frame, quantisation),
//! so the figures say what the scenario's instrument is, in the terms of its datasheet.
//!
//! The guideline lets a small share of points go before the form figures are computed: the
//! largest 0.3 % of the residuals of each fit are dropped and the fit repeated (VDI/VDE 2634
//! Part 2, 2012, as the field notes and the issue read it; the share is reported).

use glam::{DMat3, DVec3};
use nalgebra::{Matrix3, Matrix4, SymmetricEigen, Vector4};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::physics::Mechanism;
use crate::rng;
use crate::scenario::{LaserArm, ScannerAcceptance, Scenario, WhiteLight};
use crate::{Scanner, Source};

use super::acquire::{laser_errors, laser_frame, white_light_errors, white_light_rig};
use super::error::InstrumentError;
use super::inclinometer::Mounted;
use super::laser::{LaserChain, Pass, ar1};
use super::noise::Mix;
use super::scene::{Body, Hit};
use super::systematics::mixed_hit;
use super::white_light::WhiteLightChain;

/// The share of each fit's points the guideline lets go (the largest residuals).
pub const DISCARDED_SHARE: f64 = 0.003;

/// Artefacts are matte grey, like the base: their range bias is the base's paint's.
const ARTEFACT_PAINT: usize = 3;

/// A test artefact, in the base frame (laser) or the rig's frame (white light), mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Artefact {
    Sphere {
        centre: DVec3,
        radius: f64,
    },
    /// A square plate: centre, unit normal (towards the instrument), unit in-plane axis, half
    /// side.
    Plate {
        centre: DVec3,
        normal: DVec3,
        u: DVec3,
        half: f64,
    },
}

impl Artefact {
    fn centre(&self) -> DVec3 {
        match *self {
            Artefact::Sphere { centre, .. } | Artefact::Plate { centre, .. } => centre,
        }
    }

    /// Radius of a sphere about the centre that holds the artefact.
    fn reach(&self) -> f64 {
        match *self {
            Artefact::Sphere { radius, .. } => radius,
            Artefact::Plate { half, .. } => half * std::f64::consts::SQRT_2,
        }
    }

    /// Entry distance and outward normal of a ray from outside.
    fn cast(&self, o: DVec3, d: DVec3, max: f64) -> Option<(f64, DVec3)> {
        match *self {
            Artefact::Sphere { centre, radius } => {
                let rel = o - centre;
                let b = rel.dot(d);
                let c = rel.length_squared() - radius * radius;
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let t = -b - disc.sqrt();
                (t >= 0.0 && t <= max).then(|| (t, (rel + d * t) / radius))
            }
            Artefact::Plate {
                centre,
                normal,
                u,
                half,
            } => {
                let dn = d.dot(normal);
                // Only the face towards the instrument is scanned.
                if dn >= -1e-12 {
                    return None;
                }
                let t = (centre - o).dot(normal) / dn;
                let p = o + d * t - centre;
                let v = normal.cross(u);
                (t >= 0.0 && t <= max && p.dot(u).abs() <= half && p.dot(v).abs() <= half)
                    .then_some((t, normal))
            }
        }
    }
}

/// The first hit of a ray among `artefacts`, with the artefact's index.
fn cast(artefacts: &[Artefact], o: DVec3, d: DVec3, max: f64) -> Option<(usize, Hit)> {
    let mut best: Option<(usize, Hit)> = None;
    for (i, a) in artefacts.iter().enumerate() {
        if let Some((t, n)) = a.cast(o, d, max)
            && best.is_none_or(|(_, h)| t < h.distance)
        {
            best = Some((
                i,
                Hit {
                    point: o + d * t,
                    normal: n,
                    distance: t,
                    body: Body::Base,
                },
            ));
        }
    }
    best
}

/// The artefacts' sizes and where they go, from the scenario's acceptance table and the
/// guideline's rules.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArtefactSizes {
    /// Edge of the cubic measuring volume, mm.
    pub volume_mm: f64,
    pub sphere_diameter_mm: f64,
    pub ball_bar_length_mm: f64,
    pub plane_size_mm: f64,
}

impl ArtefactSizes {
    /// The sizes of `a`, its zeros replaced by the guideline's rules for a volume of edge
    /// `own_volume_mm` (when `a.volume_mm` is 0).
    pub fn of(a: &ScannerAcceptance, own_volume_mm: f64) -> ArtefactSizes {
        let volume = if a.volume_mm > 0.0 {
            a.volume_mm
        } else {
            own_volume_mm
        };
        let diagonal = volume * 3f64.sqrt();
        let or = |v: f64, rule: f64| if v > 0.0 { v } else { rule };
        let sphere = or(a.sphere_diameter_mm, diagonal / 7.0);
        ArtefactSizes {
            volume_mm: volume,
            sphere_diameter_mm: sphere,
            ball_bar_length_mm: or(a.ball_bar_length_mm, (0.3 * diagonal).max(1.5 * sphere)),
            plane_size_mm: or(a.plane_size_mm, 0.5 * diagonal),
        }
    }

    /// The sphere's seven positions: the volume's centre and ±0.35 of its edge along each axis.
    fn sphere_positions(&self, centre: DVec3, axes: DMat3) -> Vec<DVec3> {
        let k = 0.35 * self.volume_mm;
        let mut out = vec![centre];
        for a in 0..3 {
            for s in [-1.0, 1.0] {
                out.push(centre + axes.col(a) * (s * k));
            }
        }
        out
    }

    /// The ball bar's seven orientations about the centre: three face diagonals and the four
    /// space diagonals of the volume. None lies along the line of sight (`axes.col(2)`): a
    /// bar along it hides one sphere behind the other from a single view.
    fn bar_orientations(axes: DMat3) -> Vec<DVec3> {
        let (x, y, z) = (axes.col(0), axes.col(1), axes.col(2));
        let mut out: Vec<DVec3> = [x + y, x + z, y + z]
            .into_iter()
            .map(DVec3::normalize)
            .collect();
        for (sy, sz) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            out.push((axes.col(0) + axes.col(1) * sy + axes.col(2) * sz).normalize());
        }
        out
    }

    /// The plane's three placements: facing the instrument (along `-axes.col(2)`), and tilted
    /// by 30° about each in-plane axis.
    fn plane_placements(&self, centre: DVec3, axes: DMat3) -> Vec<Artefact> {
        let facing = -axes.col(2);
        let half = 0.5 * self.plane_size_mm;
        let tilt = 30f64.to_radians();
        [
            DMat3::IDENTITY,
            DMat3::from_axis_angle(axes.col(0), tilt),
            DMat3::from_axis_angle(axes.col(1), tilt),
        ]
        .into_iter()
        .map(|r| Artefact::Plate {
            centre,
            normal: r * facing,
            u: r * axes.col(0),
            half,
        })
        .collect()
    }
}

/// Points of a least-squares sphere (free radius): centre, radius, each point's radial
/// residual. Algebraic start (|p|² = 2c·p + k, linear), then Gauss–Newton on the geometric
/// residual |p − c| − r.
fn fit_sphere(points: &[DVec3]) -> Option<(DVec3, f64, Vec<f64>)> {
    if points.len() < 4 {
        return None;
    }
    let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let mut a = Matrix4::<f64>::zeros();
    let mut b = Vector4::<f64>::zeros();
    for p in points {
        let q = *p - mean;
        let row = Vector4::new(2.0 * q.x, 2.0 * q.y, 2.0 * q.z, 1.0);
        a += row * row.transpose();
        b += row * q.length_squared();
    }
    let x = a.lu().solve(&b)?;
    let mut c = DVec3::new(x[0], x[1], x[2]);
    let mut r = (x[3] + c.length_squared()).max(0.0).sqrt();
    for _ in 0..20 {
        let mut a = Matrix4::<f64>::zeros();
        let mut g = Vector4::<f64>::zeros();
        for p in points {
            let d = *p - mean - c;
            let len = d.length();
            if len == 0.0 {
                continue;
            }
            let e = d / len;
            let row = Vector4::new(-e.x, -e.y, -e.z, -1.0);
            let res = len - r;
            a += row * row.transpose();
            g += row * res;
        }
        let step = a.lu().solve(&(-g))?;
        c += DVec3::new(step[0], step[1], step[2]);
        r += step[3];
        if step.norm() < 1e-12 * (1.0 + r) {
            break;
        }
    }
    let res = points
        .iter()
        .map(|p| (*p - mean - c).length() - r)
        .collect();
    Some((c + mean, r, res))
}

/// A least-squares plane's residuals (the smallest principal direction of the points).
fn plane_residuals(points: &[DVec3]) -> Option<Vec<f64>> {
    if points.len() < 3 {
        return None;
    }
    let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let mut m = Matrix3::<f64>::zeros();
    for p in points {
        let q = *p - mean;
        let v = nalgebra::Vector3::new(q.x, q.y, q.z);
        m += v * v.transpose();
    }
    let eig = SymmetricEigen::new(m);
    let k = eig.eigenvalues.imin();
    let n = eig.eigenvectors.column(k);
    let n = DVec3::new(n[0], n[1], n[2]);
    Some(points.iter().map(|p| (*p - mean).dot(n)).collect())
}

/// The points less the guideline's share with the largest residuals.
fn trimmed(points: &[DVec3], residuals: &[f64]) -> Vec<DVec3> {
    let drop = (DISCARDED_SHARE * points.len() as f64).floor() as usize;
    if drop == 0 {
        return points.to_vec();
    }
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| residuals[a].abs().total_cmp(&residuals[b].abs()));
    order[..points.len() - drop]
        .iter()
        .map(|&i| points[i])
        .collect()
}

fn range(r: &[f64]) -> f64 {
    let (lo, hi) = r
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    hi - lo
}

/// One sphere's figures: form (residual range) and size (fitted minus calibrated diameter),
/// after the guideline's trim; and its centre.
fn sphere_figures(points: &[DVec3], diameter: f64) -> Option<(f64, f64, DVec3)> {
    let (_, _, res) = fit_sphere(points)?;
    let kept = trimmed(points, &res);
    let (c, r, res) = fit_sphere(&kept)?;
    Some((range(&res), 2.0 * r - diameter, c))
}

fn plane_figure(points: &[DVec3]) -> Option<f64> {
    let res = plane_residuals(points)?;
    let kept = trimmed(points, &res);
    Some(range(&plane_residuals(&kept)?))
}

/// What one scanner test gives: the figures, and for each what it was computed from.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AcceptanceFigures {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probing_error_form_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probing_error_size_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sphere_spacing_error_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flatness_error_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_deviation_deg: Option<f64>,
}

impl AcceptanceFigures {
    /// Each figure with its target, by name, in order.
    pub fn pairs<'a>(
        &'a self,
        targets: &'a AcceptanceFigures,
    ) -> Vec<(&'static str, f64, Option<f64>)> {
        [
            (
                "probing_error_form_mm",
                self.probing_error_form_mm,
                targets.probing_error_form_mm,
            ),
            (
                "probing_error_size_mm",
                self.probing_error_size_mm,
                targets.probing_error_size_mm,
            ),
            (
                "sphere_spacing_error_mm",
                self.sphere_spacing_error_mm,
                targets.sphere_spacing_error_mm,
            ),
            (
                "flatness_error_mm",
                self.flatness_error_mm,
                targets.flatness_error_mm,
            ),
            (
                "max_deviation_deg",
                self.max_deviation_deg,
                targets.max_deviation_deg,
            ),
        ]
        .into_iter()
        .filter_map(|(n, f, t)| f.map(|f| (n, f, t)))
        .collect()
    }
}

/// The artefacts a test used and how many points each fit saw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AcceptanceSetup {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sizes: Option<ArtefactSizes>,
    /// Sphere positions, ball-bar orientations, plane placements; or the tilt table's angles
    /// and mountings.
    pub sphere_positions: usize,
    pub ball_bar_orientations: usize,
    pub plane_placements: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tilt_angles: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mountings: Option<usize>,
    /// The fewest points any fit saw, and the share of each fit's points left out.
    pub fewest_points: usize,
    pub discarded_share: f64,
    /// Each placement's figure (the scanners').
    #[serde(skip_serializing_if = "Option::is_none")]
    pub per_placement: Option<PlacementFigures>,
}

/// `digitus acceptance`'s report (`--json` prints it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AcceptanceReport {
    pub instrument: Source,
    pub figures: AcceptanceFigures,
    pub targets: AcceptanceFigures,
    /// Whether every figure with a target is within it (sizes and spacings by magnitude).
    pub pass: bool,
    pub setup: AcceptanceSetup,
}

impl AcceptanceReport {
    fn new(
        instrument: Source,
        figures: AcceptanceFigures,
        targets: AcceptanceFigures,
        setup: AcceptanceSetup,
    ) -> AcceptanceReport {
        let pass = figures
            .pairs(&targets)
            .iter()
            .all(|(_, f, t)| t.is_none_or(|t| f.abs() <= t));
        AcceptanceReport {
            instrument,
            figures,
            targets,
            pass,
            setup,
        }
    }
}

fn targets_of(a: &ScannerAcceptance) -> AcceptanceFigures {
    AcceptanceFigures {
        probing_error_form_mm: a.probing_error_form_mm,
        probing_error_size_mm: a.probing_error_size_mm,
        sphere_spacing_error_mm: a.sphere_spacing_error_mm,
        flatness_error_mm: a.flatness_error_mm,
        max_deviation_deg: None,
    }
}

/// What one artefact of a placement gave: the points (instrument frame, mm) and each point's
/// 1σ off the surface by the instrument's declared noise at its incidence and depth (mm).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ArtefactCloud {
    pub points: Vec<DVec3>,
    pub sigma_mm: Vec<f64>,
}

/// Which test a placement is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Test {
    Sphere,
    BallBar,
    Plane,
}

/// One placement of the test: its artefacts and what each gave.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacementScan {
    pub test: Test,
    pub artefacts: Vec<Artefact>,
    pub clouds: Vec<ArtefactCloud>,
}

/// The figure of each placement, in order: the test's figures are the worst of these.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlacementFigures {
    pub sphere_form_mm: Vec<f64>,
    pub sphere_size_mm: Vec<f64>,
    pub ball_bar_mm: Vec<f64>,
    pub flatness_mm: Vec<f64>,
}

/// The placements of a scanner's test (spheres, ball bars, planes, about `centre` along
/// `axes`), each scanned by `scan` (placement index, artefacts) into one cloud per artefact.
fn scan_placements(
    sizes: ArtefactSizes,
    centre: DVec3,
    axes: DMat3,
    scan: impl Fn(usize, &[Artefact]) -> Vec<ArtefactCloud> + Sync,
) -> Vec<PlacementScan> {
    let radius = 0.5 * sizes.sphere_diameter_mm;
    let mut placements: Vec<(Test, Vec<Artefact>)> = sizes
        .sphere_positions(centre, axes)
        .into_iter()
        .map(|c| (Test::Sphere, vec![Artefact::Sphere { centre: c, radius }]))
        .collect();
    let half = 0.5 * sizes.ball_bar_length_mm;
    for d in ArtefactSizes::bar_orientations(axes) {
        placements.push((
            Test::BallBar,
            vec![
                Artefact::Sphere {
                    centre: centre - d * half,
                    radius,
                },
                Artefact::Sphere {
                    centre: centre + d * half,
                    radius,
                },
            ],
        ));
    }
    for p in sizes.plane_placements(centre, axes) {
        placements.push((Test::Plane, vec![p]));
    }
    placements
        .into_par_iter()
        .enumerate()
        .map(|(i, (test, artefacts))| PlacementScan {
            test,
            clouds: scan(i, &artefacts),
            artefacts,
        })
        .collect()
}

/// The guideline's figures of a scanner's placements: per placement, and the worst (form and
/// flatness the largest; size and spacing the largest in magnitude, with its sign).
pub fn scanner_figures(
    instrument: Source,
    sizes: ArtefactSizes,
    scans: &[PlacementScan],
) -> Result<(AcceptanceFigures, PlacementFigures), InstrumentError> {
    let fault = |what: String| InstrumentError::Placement {
        instrument: match instrument {
            Source::Laser => "laser",
            Source::WhiteLight => "white_light",
            Source::Inclinometer => "inclinometer",
        },
        message: what,
    };
    let mut per = PlacementFigures::default();
    for (i, p) in scans.iter().enumerate() {
        let fitted = |k: usize| {
            let c = &p.clouds[k];
            sphere_figures(&c.points, sizes.sphere_diameter_mm).ok_or_else(|| {
                fault(format!(
                    "placement {} ({:?}): artefact {} gave {} points, too few to fit",
                    i + 1,
                    p.test,
                    k + 1,
                    c.points.len()
                ))
            })
        };
        match p.test {
            Test::Sphere => {
                let (form, size, _) = fitted(0)?;
                per.sphere_form_mm.push(form);
                per.sphere_size_mm.push(size);
            }
            Test::BallBar => {
                let (a, b) = (fitted(0)?.2, fitted(1)?.2);
                per.ball_bar_mm
                    .push((b - a).length() - sizes.ball_bar_length_mm);
            }
            Test::Plane => {
                let c = &p.clouds[0];
                per.flatness_mm.push(plane_figure(&c.points).ok_or_else(|| {
                    fault(format!(
                        "placement {} (plane) gave {} points, too few to fit",
                        i + 1,
                        c.points.len()
                    ))
                })?);
            }
        }
    }
    let largest = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let signed = |v: &[f64]| {
        v.iter()
            .copied()
            .fold(0.0, |w: f64, x| if x.abs() > w.abs() { x } else { w })
    };
    let figures = AcceptanceFigures {
        probing_error_form_mm: Some(largest(&per.sphere_form_mm)),
        probing_error_size_mm: Some(signed(&per.sphere_size_mm)),
        sphere_spacing_error_mm: Some(signed(&per.ball_bar_mm)),
        flatness_error_mm: Some(largest(&per.flatness_mm)),
        max_deviation_deg: None,
    };
    Ok((figures, per))
}

/// A scanner's whole test: the placements scanned, their figures, the report.
fn scanner_test(
    instrument: Source,
    acceptance: &ScannerAcceptance,
    sizes: ArtefactSizes,
    scans: Vec<PlacementScan>,
) -> Result<AcceptanceReport, InstrumentError> {
    let (figures, per) = scanner_figures(instrument, sizes, &scans)?;
    let count = |t: Test| scans.iter().filter(|p| p.test == t).count();
    let setup = AcceptanceSetup {
        sizes: Some(sizes),
        sphere_positions: count(Test::Sphere),
        ball_bar_orientations: count(Test::BallBar),
        plane_placements: count(Test::Plane),
        tilt_angles: None,
        mountings: None,
        fewest_points: scans
            .iter()
            .flat_map(|p| p.clouds.iter().map(|c| c.points.len()))
            .min()
            .unwrap_or(0),
        discarded_share: DISCARDED_SHARE,
        per_placement: Some(per),
    };
    Ok(AcceptanceReport::new(
        instrument,
        figures,
        targets_of(acceptance),
        setup,
    ))
}

/// The laser's measuring volume when the scenario gives none: a 200 mm cube about the
/// finger, the region its scans use with room to spare (an assumption; the arm itself reaches
/// 1.2–4.5 m).
pub const LASER_VOLUME_MM: f64 = 200.0;

/// The laser arm's acceptance test: artefacts about the finger's nominal centre, along the
/// arm frame's axes, each scanned as the arm scans a phalanx (passes from evenly spaced
/// directions about an axis, parallel rays from the head; a plate from its normal).
pub fn laser_acceptance(s: &Scenario, seed: u64) -> Result<AcceptanceReport, InstrumentError> {
    let (sizes, scans) = laser_acceptance_scans(s, seed)?;
    scanner_test(Source::Laser, &s.instruments.laser.acceptance, sizes, scans)
}

/// The laser's acceptance artefacts as scanned, placement by placement.
pub fn laser_acceptance_scans(
    s: &Scenario,
    seed: u64,
) -> Result<(ArtefactSizes, Vec<PlacementScan>), InstrumentError> {
    let cfg = &s.instruments.laser;
    check_passes(cfg)?;
    let frame = laser_frame(s, seed);
    let errors = laser_errors(s, seed);
    let chain = LaserChain::new(cfg, &errors, &frame);
    let sizes = ArtefactSizes::of(&cfg.acceptance, LASER_VOLUME_MM);
    let m = Mechanism::from_scenario(s);
    let centre = DVec3::new(0.5 * m.lengths.iter().sum::<f64>() * 1e3, 0.0, 0.0);
    let axes = DMat3::from_quat(frame.rotation);
    let scans = scan_placements(sizes, centre, axes, |placement, artefacts| {
        laser_scan(cfg, &chain, placement, artefacts, seed)
    });
    Ok((sizes, scans))
}

fn check_passes(cfg: &LaserArm) -> Result<(), InstrumentError> {
    if cfg.passes == 0 || !(cfg.line_pitch_mm > 0.0) || !(cfg.point_pitch_mm > 0.0) {
        return Err(InstrumentError::NoRays {
            instrument: "laser",
            message: "expected ≥ 1 pass and positive pitches".into(),
        });
    }
    Ok(())
}

/// One placement scanned by the arm: one cloud per artefact (the operator keeps each
/// artefact's points), the arm's frame.
fn laser_scan(
    cfg: &LaserArm,
    chain: &LaserChain,
    placement: usize,
    artefacts: &[Artefact],
    seed: u64,
) -> Vec<ArtefactCloud> {
    let errors = chain.errors;
    let mut r = rng::stream(seed, "instrument/laser/acceptance", placement as u64);
    let mut speckle_rng = errors.speckle_stream(1_000_000 + placement);
    let speckle = errors.speckle(cfg.point_pitch_mm);
    let moves = errors.moves_points();
    // (head direction n, axis a) per pass of each artefact.
    let mut passes: Vec<(usize, DVec3, DVec3)> = Vec::new();
    for (i, a) in artefacts.iter().enumerate() {
        match *a {
            Artefact::Sphere { .. } => {
                let axis = DVec3::X;
                let (e1, e2) = (DVec3::Z, axis.cross(DVec3::Z));
                for k in 0..cfg.passes {
                    let phi = std::f64::consts::TAU * k as f64 / cfg.passes as f64;
                    passes.push((i, e1 * phi.cos() + e2 * phi.sin(), axis));
                }
            }
            Artefact::Plate { normal, u, .. } => passes.push((i, normal, u)),
        }
    }
    let registrations = errors.registrations(1_000_000 + placement, passes.len());
    let mut out = vec![ArtefactCloud::default(); artefacts.len()];
    let mut line = Vec::new();
    for (p, &(i, n, a)) in passes.iter().enumerate() {
        let target = artefacts[i];
        let reach = target.reach() + 1.0;
        let standoff = cfg.standoff_mm + reach;
        let t = a.cross(n);
        let head = target.centre() + n * standoff;
        let pass = Pass {
            axes: DMat3::from_cols(t, a, n),
            registration: registrations[p].about(head),
        };
        let lines = (2.0 * reach / cfg.line_pitch_mm).ceil() as i64;
        let points = (reach / cfg.point_pitch_mm).ceil() as i64;
        for l in 0..=lines {
            let centre = head + a * (-reach + l as f64 * cfg.line_pitch_mm);
            let motion = moves.then(|| chain.line_motion(&pass, centre));
            line.clear();
            if let Some((rho, sigma)) = speckle {
                ar1(
                    &mut line,
                    (2 * points + 1) as usize,
                    rho,
                    sigma,
                    &mut speckle_rng,
                );
            }
            for (q, k) in (-points..=points).enumerate() {
                let o = centre + t * (k as f64 * cfg.point_pitch_mm);
                let Some((hit_i, hit)) = cast(artefacts, o, -n, 2.0 * standoff) else {
                    continue;
                };
                if hit_i != i {
                    continue;
                }
                let sp = line.get(q).copied().unwrap_or(0.0);
                if let Some(m) =
                    chain.measure(&hit, -n, ARTEFACT_PAINT, sp, motion.as_ref(), &mut r)
                {
                    out[i].points.push(m);
                    out[i].sigma_mm.push(chain.normal_sigma_mm(&hit, -n, 1.0));
                }
            }
        }
    }
    out
}

/// The white light's acceptance test: artefacts in the rig's measuring volume (centred on
/// its aim point at the working distance, along the rig's axes), each placement one view.
pub fn white_light_acceptance(
    s: &Scenario,
    seed: u64,
) -> Result<AcceptanceReport, InstrumentError> {
    let (sizes, scans) = white_light_acceptance_scans(s, seed)?;
    scanner_test(
        Source::WhiteLight,
        &s.instruments.white_light.acceptance,
        sizes,
        scans,
    )
}

/// The white light's acceptance artefacts as scanned, placement by placement.
pub fn white_light_acceptance_scans(
    s: &Scenario,
    seed: u64,
) -> Result<(ArtefactSizes, Vec<PlacementScan>), InstrumentError> {
    let cfg = &s.instruments.white_light;
    let rig = white_light_rig(s, seed)?;
    let errors = white_light_errors(s, seed);
    let chain = WhiteLightChain::new(cfg, &errors, &rig);
    // The rig's own volume: half its field of view (an assumption: the depth of field of a
    // stereo pair at 30–40 cm is a fraction of its width).
    let sizes = ArtefactSizes::of(&cfg.acceptance, 0.5 * cfg.field_of_view_mm);
    if cfg.pixel_step == 0 || cfg.pixels[0] == 0 || cfg.pixels[1] == 0 {
        return Err(InstrumentError::NoRays {
            instrument: "white_light",
            message: "expected pixels and pixel_step ≥ 1".into(),
        });
    }
    // In the base frame, where the chain takes its hits.
    let axes = DMat3::from_quat(rig.frame.rotation);
    let centre = rig
        .frame
        .to_base(DVec3::new(0.0, 0.0, cfg.working_distance_mm));
    let scans = scan_placements(sizes, centre, axes, |placement, artefacts| {
        white_light_scan(cfg, &chain, placement, artefacts, seed)
    });
    Ok((sizes, scans))
}

/// One placement seen by the rig: camera 1's pixel grid over the artefacts' projected bounds,
/// each point kept where camera 2 sees it too; one cloud per artefact, rig frame.
fn white_light_scan(
    cfg: &WhiteLight,
    chain: &WhiteLightChain,
    placement: usize,
    artefacts: &[Artefact],
    seed: u64,
) -> Vec<ArtefactCloud> {
    let rig = chain.rig;
    let f = &rig.frame;
    let wd = cfg.working_distance_mm;
    let (c1, c2) = (rig.cameras[0], rig.cameras[1]);
    let cam1 = f.to_instrument(c1);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for a in artefacts {
        for d in [
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            -DVec3::X,
            -DVec3::Y,
            -DVec3::Z,
        ] {
            let q = f.to_instrument(a.centre() + d * a.reach()) - cam1;
            if q.z > 1e-6 {
                let s = (wd - cam1.z) / q.z;
                for (k, c) in [q.x * s + cam1.x, q.y * s + cam1.y].into_iter().enumerate() {
                    lo[k] = lo[k].min(c);
                    hi[k] = hi[k].max(c);
                }
            }
        }
    }
    let pitch = rig.pixel_mm * cfg.pixel_step as f64;
    let mut out = vec![ArtefactCloud::default(); artefacts.len()];
    if !(hi[0] > lo[0] && hi[1] > lo[1]) {
        return out;
    }
    let cols = ((hi[0] - lo[0]) / pitch).floor() as usize + 1;
    let rows = ((hi[1] - lo[1]) / pitch).floor() as usize + 1;
    let window = chain
        .errors
        .window_variates(1_000_000 + placement, cols, rows, cfg.pixel_step);
    let mut r = rng::stream(seed, "instrument/white_light/acceptance", placement as u64);
    let ray = |ix: usize, iy: usize| {
        let (x, y) = (lo[0] + ix as f64 * pitch, lo[1] + iy as f64 * pitch);
        (f.to_base(DVec3::new(x, y, wd)) - c1).normalize()
    };
    // Camera 1's rays first, as the finger's scan casts them, so that the depths can be mixed
    // over the matching window.
    let first: Vec<Option<(usize, Hit)>> = (0..rows)
        .flat_map(|iy| (0..cols).map(move |ix| (ix, iy)))
        .map(|(ix, iy)| cast(artefacts, c1, ray(ix, iy), 3.0 * wd))
        .collect();
    let depths: Vec<f64> = if chain.errors.terms.mixed_depth_window_px > 0.0 {
        first
            .iter()
            .map(|h| h.map_or(f64::NAN, |(_, h)| h.distance))
            .collect()
    } else {
        Vec::new()
    };
    let mixing = chain
        .errors
        .depth_window(&depths, cols, rows, cfg.pixel_step);
    let mut edge_rng = chain.errors.depth_edge_stream(1_000_000 + placement);
    for iy in 0..rows {
        for ix in 0..cols {
            let dir = ray(ix, iy);
            let Some((i, hit)) = first[iy * cols + ix] else {
                continue;
            };
            let to2 = c2 - hit.point;
            if hit.normal.dot(to2) <= 0.0 {
                continue;
            }
            let d2 = to2.length();
            match cast(artefacts, c2, -to2 / d2, d2 + 1.0) {
                Some((_, h2)) if (h2.distance - d2).abs() < 1e-3 => {}
                _ => continue,
            }
            let mix = Mix::at(window.as_deref(), iy * cols + ix);
            let (seen_at, at_edge) = mixed_hit(mixing.as_ref(), iy * cols + ix, hit, c1, dir);
            let removed = at_edge && chain.errors.removes_at_edge(edge_rng.random::<f64>());
            let measured = chain.measure(&seen_at, dir, ARTEFACT_PAINT, mix, &mut r);
            if let Some(p) = measured.filter(|_| !removed) {
                out[i].points.push(p);
                out[i].sigma_mm.push(chain.normal_sigma_mm(&hit, dir));
            }
        }
    }
    out
}

/// The inclinometer's acceptance test: each of the table's mountings (its own draws of the
/// sensor's errors) read at every angle of the tilt table's sweep, gravity in the sensor's
/// plane; the figure is the largest |reading − table angle|. The sensor's own errors only:
/// the clamp's misalignment on a phalanx is not the instrument's.
pub fn inclinometer_acceptance(s: &Scenario, seed: u64) -> AcceptanceReport {
    // The sensor sits on the table's reference face, not in a phalanx's clamp: its mounting
    // misalignment and offset are the clamp's, not the instrument's.
    let mut cfg = s.instruments.inclinometer.clone();
    cfg.misalignment_deg = 0.0;
    let cfg = &cfg;
    let a = &cfg.acceptance;
    let n = ((a.to_deg - a.from_deg) / a.step_deg).floor() as usize + 1;
    let mut worst: f64 = 0.0;
    for m in 0..a.mountings {
        let name = format!("instrument/inclinometer/acceptance/{m}");
        let mut mounted = Mounted::new(
            cfg,
            0.0,
            (1.0, 0.0),
            rng::stream(seed, &name, 0),
            rng::stream(seed, &format!("{name}/accelerometer"), 0),
        );
        for k in 0..n {
            let angle = a.from_deg + k as f64 * a.step_deg;
            if let Some(read) = mounted.read(Some(angle)) {
                worst = worst.max((read - angle).abs());
            }
        }
    }
    let figures = AcceptanceFigures {
        max_deviation_deg: Some(worst),
        ..AcceptanceFigures::default()
    };
    let targets = AcceptanceFigures {
        max_deviation_deg: a.max_deviation_deg,
        ..AcceptanceFigures::default()
    };
    let setup = AcceptanceSetup {
        sizes: None,
        sphere_positions: 0,
        ball_bar_orientations: 0,
        plane_placements: 0,
        tilt_angles: Some(n),
        mountings: Some(a.mountings as usize),
        fewest_points: 0,
        discarded_share: 0.0,
        per_placement: None,
    };
    AcceptanceReport::new(Source::Inclinometer, figures, targets, setup)
}

/// The acceptance test of `instrument`.
pub fn acceptance(
    s: &Scenario,
    seed: u64,
    instrument: Source,
) -> Result<AcceptanceReport, InstrumentError> {
    match instrument.scanner() {
        Some(Scanner::Laser) => laser_acceptance(s, seed),
        Some(Scanner::WhiteLight) => white_light_acceptance(s, seed),
        None => Ok(inclinometer_acceptance(s, seed)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::Distribution;

    fn sphere_points(c: DVec3, r: f64, n: usize, noise: f64, seed: u64) -> Vec<DVec3> {
        let mut g = rand_chacha::ChaCha12Rng::seed_from_u64(seed);
        let normal = rand_distr::Normal::new(0.0, 1.0).unwrap();
        (0..n)
            .map(|_| {
                let v = DVec3::new(
                    normal.sample(&mut g),
                    normal.sample(&mut g),
                    normal.sample(&mut g),
                )
                .normalize();
                // A cap only (z > −0.2), as one view sees.
                let v = if v.z < -0.2 { -v } else { v };
                c + v * (r + noise * normal.sample(&mut g))
            })
            .collect()
    }

    #[test]
    fn the_sphere_fit_recovers_a_cap_to_round_off() {
        let c = DVec3::new(12.0, -40.0, 300.0);
        let pts = sphere_points(c, 15.0, 2000, 0.0, 1);
        let (cc, r, res) = fit_sphere(&pts).unwrap();
        assert!((cc - c).length() < 1e-9 && (r - 15.0).abs() < 1e-9);
        assert!(range(&res) < 1e-9);
    }

    #[test]
    fn the_plane_fit_gives_zero_flatness_on_a_plane() {
        let n = DVec3::new(0.2, -0.3, 1.0).normalize();
        let u = n.any_orthonormal_vector();
        let v = n.cross(u);
        let pts: Vec<DVec3> = (0..400)
            .map(|k| DVec3::new(5.0, 6.0, 7.0) + u * (k % 20) as f64 + v * (k / 20) as f64)
            .collect();
        assert!(plane_figure(&pts).unwrap() < 1e-9);
    }

    #[test]
    fn the_trim_drops_the_largest_share_of_residuals() {
        let pts: Vec<DVec3> = (0..1000).map(|k| DVec3::splat(k as f64)).collect();
        let res: Vec<f64> = (0..1000).map(|k| k as f64 - 500.0).collect();
        let kept = trimmed(&pts, &res);
        assert_eq!(kept.len(), 997);
        // The three largest |residuals| are 0 (−500), 999 (499) and 1 (−499).
        for gone in [0.0, 999.0, 1.0] {
            assert!(!kept.contains(&DVec3::splat(gone)));
        }
    }
}
