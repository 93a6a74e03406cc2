//! Instrument 1: a laser line scanner on a measuring arm, a few centimetres from the surface.
//! The operator sweeps each phalanx from several directions; the arm delivers one cloud per
//! phalanx, in the arm's frame, and each keeps a band of the neighbouring bodies near its
//! hinges (the operators crop by hand).

use glam::{DMat3, DVec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::scenario::LaserArm;

use super::error::InstrumentError;
use super::frame::InstrumentFrame;
use super::noise::{RangeNoise, quantise};
use super::scene::{Body, Hit, Scene};
use super::systematics::{LaserErrors, Rigid};

/// Where a delivered point came from: kept for scoring and tests, never for reconstruction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointTruth {
    /// The noiseless hit, base frame, mm.
    pub hit: DVec3,
    pub normal: DVec3,
    pub body: Body,
    /// Position of the scanner for this return, base frame, mm.
    pub viewpoint: DVec3,
    /// The laser pass that measured it (phalanx · passes + pass, in scan order); 0 for the
    /// white light's single view.
    pub pass: u32,
}

/// One laser acquisition of one pose: three per-phalanx clouds in the arm's frame, mm.
#[derive(Clone, Debug, PartialEq)]
pub struct LaserScan {
    pub clouds: [Vec<DVec3>; 3],
    pub truth: [Vec<PointTruth>; 3],
    /// Rays cast for this scan.
    pub rays: usize,
}

impl LaserScan {
    /// The three clouds as plain mm coordinates, as a file would hold them (no truth).
    pub fn clouds_mm(&self) -> [Vec<[f64; 3]>; 3] {
        self.clouds
            .each_ref()
            .map(|c| c.iter().map(|p| p.to_array()).collect())
    }
}

/// Checks the arm's settings before any ray is cast.
pub fn check_laser(cfg: &LaserArm, scene: &Scene) -> Result<(), InstrumentError> {
    let bad = |m: String| {
        Err(InstrumentError::Placement {
            instrument: "laser",
            message: m,
        })
    };
    let widest = scene.axes.iter().map(|a| a.radius).fold(0.0, f64::max);
    if !(cfg.standoff_mm > widest) {
        return bad(format!(
            "standoff_mm = {} puts the scanner inside the finger (the widest phalanx has radius {widest} mm)",
            cfg.standoff_mm
        ));
    }
    if cfg.passes == 0
        || !(cfg.line_pitch_mm > 0.0)
        || !(cfg.point_pitch_mm > 0.0)
        || !(cfg.line_half_length_mm > 0.0)
    {
        return Err(InstrumentError::NoRays {
            instrument: "laser",
            message: format!(
                "passes = {}, line_pitch_mm = {}, point_pitch_mm = {}, line_half_length_mm = {}: expected ≥ 1 pass and positive pitches and length",
                cfg.passes, cfg.line_pitch_mm, cfg.point_pitch_mm, cfg.line_half_length_mm
            ),
        });
    }
    Ok(())
}

/// The arm as set up for one sweep: its frame and its systematic errors, and the pose being
/// scanned (the per-pose draws of the systematics are keyed by it).
#[derive(Clone, Copy, Debug)]
pub struct LaserSetup<'a> {
    pub frame: &'a InstrumentFrame,
    pub errors: &'a LaserErrors,
    pub pose: usize,
}

/// Scans the posed finger with an arm free of systematic errors. Points are expressed in
/// `frame`.
pub fn scan_laser(
    cfg: &LaserArm,
    scene: &Scene,
    frame: &InstrumentFrame,
    rng: &mut impl Rng,
) -> Result<LaserScan, InstrumentError> {
    let none = LaserErrors::none();
    scan(
        cfg,
        scene,
        LaserSetup {
            frame,
            errors: &none,
            pose: 0,
        },
        rng,
        true,
    )
}

/// Scans the posed finger with the arm of `setup`, its systematic errors included.
pub fn scan_laser_with(
    cfg: &LaserArm,
    scene: &Scene,
    setup: LaserSetup,
    rng: &mut impl Rng,
) -> Result<LaserScan, InstrumentError> {
    scan(cfg, scene, setup, rng, true)
}

/// [`scan_laser_with`] without the per-point truth (`truth` left empty), the same points from
/// the same draws: what a run that only reconstructs needs. The truth (four vectors a point)
/// was a 10 MB allocation per pose of paper.toml.
pub fn scan_laser_points(
    cfg: &LaserArm,
    scene: &Scene,
    setup: LaserSetup,
    rng: &mut impl Rng,
) -> Result<LaserScan, InstrumentError> {
    scan(cfg, scene, setup, rng, false)
}

/// One pass of the head: the direction it scans from and the motion its points take (the
/// pass's registration error about its centre).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pass {
    /// The head's axes (columns: along the line, along the scan, back towards the head).
    pub axes: DMat3,
    pub registration: Rigid,
}

/// The measurement chain of every laser return, shared by the finger's scan and the
/// acceptance test's: range errors along the ray (white noise, bias, speckle), the pass's
/// motions (registration and hand-eye), the arm's errors in its frame (volumetric field,
/// scale), the arm's frame, quantisation.
pub(crate) struct LaserChain<'a> {
    pub cfg: &'a LaserArm,
    pub noise: RangeNoise,
    pub errors: &'a LaserErrors,
    pub frame: &'a InstrumentFrame,
}

impl LaserChain<'_> {
    pub fn new<'a>(
        cfg: &'a LaserArm,
        errors: &'a LaserErrors,
        frame: &'a InstrumentFrame,
    ) -> LaserChain<'a> {
        LaserChain {
            cfg,
            noise: range_noise(cfg),
            errors,
            frame,
        }
    }

    /// The declared 1σ off the surface of a return along `dir` that hit `hit` (the range
    /// noise on the normal and the quantisation), mm; `scale` grows the range noise.
    pub fn normal_sigma_mm(&self, hit: &Hit, dir: DVec3, scale: f64) -> f64 {
        self.noise
            .normal_sigma_mm(
                hit.point,
                dir,
                hit.normal,
                hit.point,
                scale,
                self.cfg.resolution_mm,
            )
            .unwrap_or(0.0)
    }

    /// The motion of the points of one line of `pass` whose head is at `centre`.
    pub fn line_motion(&self, pass: &Pass, centre: DVec3) -> Rigid {
        let he = self.errors.hand_eye.in_frame(pass.axes, centre);
        pass.registration.after(he)
    }

    /// The return of a ray along `dir` that hit `hit` on paint `paint`, with this line's
    /// speckle and the stripe's edge error (`range_error_mm`, along the ray) and `motion`, in
    /// the arm's frame; None if it dropped out.
    pub fn measure(
        &self,
        hit: &Hit,
        dir: DVec3,
        paint: usize,
        range_error_mm: f64,
        motion: Option<&Rigid>,
        rng: &mut impl Rng,
    ) -> Option<DVec3> {
        let mut measured = self.noise.measure(hit.point, dir, hit.normal, rng)?;
        if self.errors.biases_range() {
            let cos = (-dir.dot(hit.normal)).clamp(0.0, 1.0);
            measured += dir * self.errors.range_bias_mm(paint, cos);
        }
        if range_error_mm != 0.0 {
            measured += dir * range_error_mm;
        }
        if let Some(m) = motion {
            measured = m.apply(measured);
        }
        let arm = self.frame.to_instrument(measured);
        let arm = if self.errors.moves_points() {
            self.errors.in_arm_frame(arm)
        } else {
            arm
        };
        Some(quantise(arm, self.cfg.resolution_mm))
    }
}

fn scan(
    cfg: &LaserArm,
    scene: &Scene,
    setup: LaserSetup,
    rng: &mut impl Rng,
    keep_truth: bool,
) -> Result<LaserScan, InstrumentError> {
    let mut scans = scan_each(cfg, scene, &[setup], std::slice::from_mut(rng), keep_truth)?;
    Ok(scans.remove(0))
}

/// [`scan_laser_points`] with the arm of each of `setups` (the same pose, each setup's white
/// noise from its own stream in `rngs`): one scan each, the same points and draws as each
/// scan made alone, from one casting of the passes' rays (they depend on the pose and the
/// arm's settings, not on its errors). A run scores itself with and without the systematic
/// errors so; the casting is most of a scan.
pub fn scan_laser_points_each<R: Rng>(
    cfg: &LaserArm,
    scene: &Scene,
    setups: &[LaserSetup],
    rngs: &mut [R],
) -> Result<Vec<LaserScan>, InstrumentError> {
    scan_each(cfg, scene, setups, rngs, false)
}

/// What one setup of [`scan_each`] carries from pass to pass.
struct SetupScan<'a> {
    setup: LaserSetup<'a>,
    chain: LaserChain<'a>,
    registrations: Vec<Rigid>,
    speckle: Option<(f64, f64)>,
    speckle_rng: rand_chacha::ChaCha12Rng,
    stripe: Option<f64>,
    scan: LaserScan,
}

fn scan_each<R: Rng>(
    cfg: &LaserArm,
    scene: &Scene,
    setups: &[LaserSetup],
    rngs: &mut [R],
    keep_truth: bool,
) -> Result<Vec<LaserScan>, InstrumentError> {
    check_laser(cfg, scene)?;
    assert_eq!(setups.len(), rngs.len(), "one stream a setup");
    let passes = cfg.passes as usize;
    let mut each: Vec<SetupScan> = setups
        .iter()
        .map(|&setup| SetupScan {
            setup,
            chain: LaserChain::new(cfg, setup.errors, setup.frame),
            registrations: setup.errors.registrations(setup.pose, 3 * passes),
            speckle: setup.errors.speckle(cfg.point_pitch_mm),
            speckle_rng: setup.errors.speckle_stream(setup.pose),
            stripe: setup.errors.stripe_half_width_mm(),
            scan: LaserScan {
                clouds: Default::default(),
                truth: Default::default(),
                rays: 0,
            },
        })
        .collect();
    let mut speckle_line: Vec<f64> = Vec::new();
    let n_points = (cfg.line_half_length_mm / cfg.point_pitch_mm).floor() as i64;
    let (mut origins, mut hits) = (Vec::new(), Vec::new());
    let (mut grid, mut cast_at) = (Vec::new(), Vec::new());
    for j in 0..3 {
        let ax = scene.axes[j];
        let a = ax.direction();
        let e1 = DVec3::Z;
        let e2 = a.cross(e1).normalize();
        let margin = cfg.hinge_band_mm + 1.0;
        let n_lines = ((ax.length() + 2.0 * margin) / cfg.line_pitch_mm).ceil() as usize;
        // At most one point a ray: no reallocation as the cloud grows (capped, so that an
        // absurd pitch grows the vector instead of reserving beyond memory).
        let most = (cfg.passes as usize)
            .saturating_mul(n_lines + 1)
            .saturating_mul(2 * n_points.max(0) as usize + 1)
            .min(1 << 22);
        for e in &mut each {
            e.scan.clouds[j].reserve(most);
            if keep_truth {
                e.scan.truth[j].reserve(most);
            }
        }
        let mid = 0.5 * (ax.start + ax.end);
        for k in 0..cfg.passes {
            let phi = std::f64::consts::TAU * k as f64 / cfg.passes as f64;
            let n = e1 * phi.cos() + e2 * phi.sin();
            let t = a.cross(n);
            let dir = -n;
            // Every line of the pass is cast first (four rays at a time, no random draw comes
            // between them), then measured in order: the edge model needs each ray's
            // neighbours on the lines either side. The scanner head cannot be inside another
            // body (a closed finger curls its distal phalanx over the others): no ray from
            // there.
            let width = (2 * n_points + 1) as usize;
            let lines = n_lines + 1;
            grid.clear();
            grid.resize(lines * width, Cast::Blocked);
            let origin_of = |line: usize, i: usize| {
                let s = -margin + line as f64 * cfg.line_pitch_mm;
                ax.start
                    + a * s
                    + n * cfg.standoff_mm
                    + t * ((i as f64 - n_points as f64) * cfg.point_pitch_mm)
            };
            let mut cast_rays = 0;
            for line in 0..lines {
                cast_at.clear();
                origins.clear();
                // The line's heads lie on a segment: only the bodies near it can hold one.
                let (first, last) = (origin_of(line, 0), origin_of(line, width - 1));
                let slack = DVec3::splat(1e-9);
                let near = scene.containment_near(first.min(last) - slack, first.max(last) + slack);
                for i in 0..width {
                    let o = origin_of(line, i);
                    if !near.contains(o) {
                        cast_at.push(i);
                        origins.push(o);
                    }
                }
                cast_rays += origins.len();
                hits.clear();
                scene.cast_line(
                    Body::phalanx(j),
                    &origins,
                    dir,
                    2.0 * cfg.standoff_mm,
                    &mut hits,
                );
                for (&i, h) in cast_at.iter().zip(&hits) {
                    grid[line * width + i] = match h {
                        Some(h) => Cast::Hit(*h),
                        None => Cast::Miss,
                    };
                }
            }
            for (e, rng) in each.iter_mut().zip(rngs.iter_mut()) {
                let SetupScan {
                    setup,
                    chain,
                    registrations,
                    speckle,
                    speckle_rng,
                    stripe,
                    scan,
                } = e;
                scan.rays += cast_rays;
                let pass = Pass {
                    axes: DMat3::from_cols(t, a, n),
                    registration: registrations[j * passes + k as usize]
                        .about(mid + n * cfg.standoff_mm),
                };
                let moves = setup.errors.moves_points();
                for line in 0..lines {
                    let s = -margin + line as f64 * cfg.line_pitch_mm;
                    let centre = ax.start + a * s + n * cfg.standoff_mm;
                    let motion = moves.then(|| chain.line_motion(&pass, centre));
                    let row = &grid[line * width..(line + 1) * width];
                    let cast_here = row.iter().filter(|c| !matches!(c, Cast::Blocked)).count();
                    speckle_line.clear();
                    if let Some((rho, sigma)) = *speckle {
                        ar1(&mut speckle_line, cast_here, rho, sigma, speckle_rng);
                    }
                    let mut k_cast = 0usize;
                    for (i, c) in row.iter().enumerate() {
                        let hit = match c {
                            Cast::Blocked => continue,
                            Cast::Miss => {
                                k_cast += 1;
                                continue;
                            }
                            Cast::Hit(h) => *h,
                        };
                        let sp = speckle_line.get(k_cast).copied().unwrap_or(0.0);
                        k_cast += 1;
                        if !keeps(j, &hit.body, hit.point, scene, cfg.hinge_band_mm) {
                            continue;
                        }
                        let origin = origin_of(line, i);
                        let edge_mm = match *stripe {
                            Some(half) => {
                                // An edge lies between this line and a neighbour that sees
                                // something else; the stripe reaches it if it is within half
                                // the width.
                                let probe = StripeProbe {
                                    scene,
                                    origin,
                                    dir,
                                    reach: 2.0 * cfg.standoff_mm,
                                    half,
                                };
                                let mut e = 0.0;
                                for (side, l) in
                                    [(1.0, Some(line + 1)), (-1.0, line.checked_sub(1))]
                                {
                                    let Some(l) = l.filter(|&l| l < lines) else {
                                        continue;
                                    };
                                    if grid[l * width + i].differs_from(&hit) {
                                        e += probe.edge_error_mm(
                                            setup.errors,
                                            &hit,
                                            a * side,
                                            side,
                                            &mut scan.rays,
                                        );
                                    }
                                }
                                e
                            }
                            None => 0.0,
                        };
                        let Some(p) = chain.measure(
                            &hit,
                            dir,
                            hit.body.index(),
                            sp + edge_mm,
                            motion.as_ref(),
                            rng,
                        ) else {
                            continue;
                        };
                        scan.clouds[j].push(p);
                        if !keep_truth {
                            continue;
                        }
                        scan.truth[j].push(PointTruth {
                            hit: hit.point,
                            normal: hit.normal,
                            body: hit.body,
                            viewpoint: origin,
                            pass: (j * passes + k as usize) as u32,
                        });
                    }
                }
            }
        }
    }
    Ok(each.into_iter().map(|e| e.scan).collect())
}

/// What one ray of a pass met: nothing, a surface, or no ray at all (its origin lies inside
/// a body).
#[derive(Clone, Copy, Debug)]
enum Cast {
    Blocked,
    Miss,
    Hit(Hit),
}

impl Cast {
    /// Whether a stripe from `hit` towards this ray crosses an edge: it meets nothing, or
    /// another body (another paint, and where their surfaces differ in range, a depth edge).
    fn differs_from(&self, hit: &Hit) -> bool {
        match self {
            Cast::Blocked => false,
            Cast::Miss => true,
            Cast::Hit(h) => h.body != hit.body,
        }
    }
}

/// Bisections that place an edge across the stripe: to 2⁻⁷ of half its width (0.3 µm for
/// paper.toml's stripe, well under the arm's 1 µm resolution), seven rays an edge.
const EDGE_BISECTIONS: usize = 7;

/// The rays across the stripe of one return: from its origin moved across the line, along
/// the same direction.
struct StripeProbe<'a> {
    scene: &'a Scene,
    origin: DVec3,
    dir: DVec3,
    reach: f64,
    half: f64,
}

impl StripeProbe<'_> {
    /// The range error of the return `hit` from an edge on the side `across` (a unit vector
    /// along the scan direction times `side`): none if the stripe's far end on that side
    /// still sees `hit`'s body; else the edge placed by bisection, each part's range read by
    /// a ray through its middle (exact where a part's range is linear across the stripe),
    /// and the error of [`LaserErrors::stripe_edge_error_mm`]. Counts its rays into `rays`.
    fn edge_error_mm(
        &self,
        errors: &LaserErrors,
        hit: &Hit,
        across: DVec3,
        side: f64,
        rays: &mut usize,
    ) -> f64 {
        let mut probe = |x: f64| {
            let o = self.origin + across * x;
            if self.scene.contains(o) {
                return Cast::Blocked;
            }
            *rays += 1;
            match self.scene.cast(o, self.dir, self.reach) {
                Some(h) => Cast::Hit(h),
                None => Cast::Miss,
            }
        };
        let mut other = probe(self.half);
        if !other.differs_from(hit) {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0, self.half);
        for _ in 0..EDGE_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            match probe(mid) {
                Cast::Blocked => return 0.0,
                c if c.differs_from(hit) => {
                    hi = mid;
                    other = c;
                }
                _ => lo = mid,
            }
        }
        let d = 0.5 * (lo + hi);
        // Each part's range at its middle, where it sees the part's own surface.
        let own_range = match probe(0.5 * (d - self.half)) {
            Cast::Hit(h) if h.body == hit.body => h.distance,
            _ => hit.distance,
        };
        let beyond = match (other, probe(0.5 * (d + self.half))) {
            (Cast::Hit(edge), Cast::Hit(h)) if h.body == edge.body => {
                Some((h.body.index(), h.distance - own_range))
            }
            (Cast::Hit(edge), _) => Some((edge.body.index(), edge.distance - own_range)),
            _ => None,
        };
        own_range - hit.distance + errors.stripe_edge_error_mm(d, side, hit.body.index(), beyond)
    }
}

/// `n` values of a stationary AR(1) process of coefficient `rho` and σ `sigma` into `out`.
pub(crate) fn ar1(out: &mut Vec<f64>, n: usize, rho: f64, sigma: f64, r: &mut impl Rng) {
    let innovation = (1.0 - rho * rho).max(0.0).sqrt();
    let mut z: f64 = StandardNormal.sample(r);
    for i in 0..n {
        if i > 0 {
            let e: f64 = StandardNormal.sample(r);
            z = rho * z + innovation * e;
        }
        out.push(sigma * z);
    }
}

fn range_noise(cfg: &LaserArm) -> RangeNoise {
    RangeNoise::new(
        cfg.range_noise_mm,
        cfg.incidence_noise_gain,
        cfg.grazing_dropout_deg,
        cfg.outlier_fraction,
        cfg.outlier_range_mm,
    )
}

/// For the Cramér–Rao bound: each point of a scan kept with its truth, how far off its surface
/// the noise puts it (1σ, mm), where the point lies on the phalanx of its own cloud and is no
/// outlier; None for the neighbours' strips and the outliers. `frame` is the scan's.
pub fn laser_point_sigmas(
    cfg: &LaserArm,
    frame: &InstrumentFrame,
    scan: &LaserScan,
) -> [Vec<Option<f64>>; 3] {
    let noise = range_noise(cfg);
    std::array::from_fn(|j| {
        scan.clouds[j]
            .iter()
            .zip(&scan.truth[j])
            .map(|(p, t)| {
                if t.body.index() != j {
                    return None;
                }
                let dir = (t.hit - t.viewpoint).normalize();
                noise.normal_sigma_mm(
                    t.hit,
                    dir,
                    t.normal,
                    frame.to_base(*p),
                    1.0,
                    cfg.resolution_mm,
                )
            })
            .collect()
    })
}

/// Whether phalanx `j`'s cloud keeps a hit on `body`: its own surface always; a neighbour's
/// (the previous phalanx or the base, the next phalanx) only within `band` of the shared hinge
/// measured along the neighbour's own axis, the strip an operator leaves when cropping by hand;
/// never the table.
fn keeps(j: usize, body: &Body, p: DVec3, scene: &Scene, band: f64) -> bool {
    match body {
        b if b.index() == j => true,
        Body::Table => false,
        b => {
            let i = b.index();
            let nb = if i == 3 {
                scene.base_axis
            } else {
                scene.axes[i]
            };
            let along = (p - nb.start).dot(nb.direction());
            let before = (j == 0 && i == 3) || (j > 0 && i == j - 1);
            let after = i == j + 1;
            (before && along >= nb.length() - band) || (after && along <= band)
        }
    }
}
