//! The scanners' systematic errors as drawn for one sweep: what `[instruments.<name>.
//! systematics]` declares, turned into the fields, rigid motions and scales that move the
//! measured points. Each draw comes from its own stream (`instrument/<name>/<term>`), never
//! from the white noise's, so that switching a term on or off leaves every other error of the
//! run as it was (common random numbers), and a scenario without systematics scans exactly as
//! before.

use glam::{DMat3, DQuat, DVec2, DVec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use wide::f64x4;

use crate::rng;

use super::scene::Hit;
use crate::scenario::{LaserSystematics, WhiteLightSystematics};

fn gauss(r: &mut impl Rng) -> f64 {
    StandardNormal.sample(r)
}

/// Features of a random Fourier field: enough that a value is close to Gaussian (a sum of 32
/// independent cosines), few enough that a point costs 32 cosines per axis pair.
const FEATURES: usize = 32;

/// The features in lanes of four: the cosines are evaluated four at a time
/// (`wide::f64x4::sin_cos`). One libm cosine a feature was a tenth of a laser scan's time and
/// most of what the systematics added to it (a pose of paper.toml: 230 → 395 ms).
const LANES: usize = FEATURES / 4;

/// Σ_k amp_k·cos(freq_k·x + phase_k) over one coordinate's lanes.
fn lane_sum(amp: &[f64x4; LANES], cosines: &[f64x4; LANES]) -> f64 {
    let mut acc = f64x4::ZERO;
    for k in 0..LANES {
        acc = amp[k].mul_add(cosines[k], acc);
    }
    acc.reduce_add()
}

/// Four features' draws as lanes.
fn lanes(values: &[f64]) -> [f64x4; LANES] {
    std::array::from_fn(|k| f64x4::new(std::array::from_fn(|l| values[4 * k + l])))
}

/// A smooth, zero-mean random displacement field over space with a Gaussian covariance
/// kernel: σ² per coordinate at a point, correlation exp(−d²/(2ℓ²)) between two points d apart
/// (random Fourier features, Rahimi and Recht 2007: frequencies drawn from the kernel's
/// spectrum N(0, 1/ℓ²), uniform phases, amplitudes N(0, 2σ²/K)).
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothField3 {
    /// Frequency (per coordinate), phase and amplitude (per coordinate) of each feature.
    freq: [[f64x4; LANES]; 3],
    phase: [f64x4; LANES],
    amp: [[f64x4; LANES]; 3],
}

impl SmoothField3 {
    pub fn draw(sigma: f64, correlation: f64, r: &mut impl Rng) -> SmoothField3 {
        let a = sigma * (2.0 / FEATURES as f64).sqrt();
        let (mut freq, mut phase, mut amp) =
            ([[0.0; FEATURES]; 3], [0.0; FEATURES], [[0.0; FEATURES]; 3]);
        for k in 0..FEATURES {
            for f in &mut freq {
                f[k] = gauss(r) / correlation;
            }
            phase[k] = std::f64::consts::TAU * r.random::<f64>();
            for c in &mut amp {
                c[k] = gauss(r) * a;
            }
        }
        SmoothField3 {
            freq: freq.map(|f| lanes(&f)),
            phase: lanes(&phase),
            amp: amp.map(|c| lanes(&c)),
        }
    }

    pub fn at(&self, p: DVec3) -> DVec3 {
        let (x, y, z) = (f64x4::splat(p.x), f64x4::splat(p.y), f64x4::splat(p.z));
        let cosines: [f64x4; LANES] = std::array::from_fn(|k| {
            let arg = self.freq[0][k].mul_add(
                x,
                self.freq[1][k].mul_add(y, self.freq[2][k].mul_add(z, self.phase[k])),
            );
            arg.sin_cos().1
        });
        DVec3::new(
            lane_sum(&self.amp[0], &cosines),
            lane_sum(&self.amp[1], &cosines),
            lane_sum(&self.amp[2], &cosines),
        )
    }
}

/// [`SmoothField3`] over an image, pixels to pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothField2 {
    freq: [[f64x4; LANES]; 2],
    phase: [f64x4; LANES],
    amp: [[f64x4; LANES]; 2],
}

impl SmoothField2 {
    pub fn draw(sigma: f64, correlation: f64, r: &mut impl Rng) -> SmoothField2 {
        let a = sigma * (2.0 / FEATURES as f64).sqrt();
        let (mut freq, mut phase, mut amp) =
            ([[0.0; FEATURES]; 2], [0.0; FEATURES], [[0.0; FEATURES]; 2]);
        for k in 0..FEATURES {
            for f in &mut freq {
                f[k] = gauss(r) / correlation;
            }
            phase[k] = std::f64::consts::TAU * r.random::<f64>();
            for c in &mut amp {
                c[k] = gauss(r) * a;
            }
        }
        SmoothField2 {
            freq: freq.map(|f| lanes(&f)),
            phase: lanes(&phase),
            amp: amp.map(|c| lanes(&c)),
        }
    }

    pub fn at(&self, u: DVec2) -> DVec2 {
        let (x, y) = (f64x4::splat(u.x), f64x4::splat(u.y));
        let cosines: [f64x4; LANES] = std::array::from_fn(|k| {
            let arg = self.freq[0][k].mul_add(x, self.freq[1][k].mul_add(y, self.phase[k]));
            arg.sin_cos().1
        });
        DVec2::new(
            lane_sum(&self.amp[0], &cosines),
            lane_sum(&self.amp[1], &cosines),
        )
    }
}

/// A rigid motion p ↦ m·p + t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rigid {
    pub m: DMat3,
    pub t: DVec3,
}

impl Rigid {
    pub const IDENTITY: Rigid = Rigid {
        m: DMat3::IDENTITY,
        t: DVec3::ZERO,
    };

    /// A random motion: a rotation of 1σ `deg` about a uniformly random axis and a translation
    /// of 1σ `mm` per axis, about the origin.
    pub fn draw(mm: f64, deg: f64, r: &mut impl Rng) -> Rigid {
        let axis = DVec3::new(gauss(r), gauss(r), gauss(r)).normalize_or(DVec3::Z);
        let angle = deg.to_radians() * gauss(r);
        let t = DVec3::new(gauss(r), gauss(r), gauss(r)) * mm;
        Rigid {
            m: DMat3::from_quat(DQuat::from_axis_angle(axis, angle)),
            t,
        }
    }

    /// This motion performed about `c` instead of the origin.
    pub fn about(self, c: DVec3) -> Rigid {
        Rigid {
            m: self.m,
            t: c - self.m * c + self.t,
        }
    }

    /// This motion expressed in a frame whose axes are the columns of `axes` (unit, base
    /// frame) with origin `c`: p ↦ c + axes·(m·axesᵀ(p − c) + t).
    pub fn in_frame(self, axes: DMat3, c: DVec3) -> Rigid {
        let m = axes * self.m * axes.transpose();
        Rigid {
            m,
            t: c - m * c + axes * self.t,
        }
    }

    /// `self` after `first`.
    pub fn after(self, first: Rigid) -> Rigid {
        Rigid {
            m: self.m * first.m,
            t: self.m * first.t + self.t,
        }
    }

    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.m * p + self.t
    }
}

/// The laser arm's systematic errors for one sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct LaserErrors {
    seed: u64,
    pub terms: LaserSystematics,
    /// The volumetric field over the arm's frame, mm.
    pub volumetric: Option<SmoothField3>,
    /// The hand-eye residual in the head's frame (axes: along the line, along the scan, back
    /// towards the head).
    pub hand_eye: Rigid,
}

impl LaserErrors {
    /// No systematic error.
    pub fn none() -> LaserErrors {
        LaserErrors {
            seed: 0,
            terms: LaserSystematics::default(),
            volumetric: None,
            hand_eye: Rigid::IDENTITY,
        }
    }

    /// The errors of `terms` drawn for the sweep of `seed`.
    pub fn draw(terms: &LaserSystematics, seed: u64) -> LaserErrors {
        let volumetric = (terms.volumetric_error_mm > 0.0).then(|| {
            let mut r = rng::stream(seed, "instrument/laser/volumetric", 0);
            SmoothField3::draw(
                terms.volumetric_error_mm,
                terms.volumetric_correlation_mm,
                &mut r,
            )
        });
        let hand_eye = if terms.hand_eye_mm > 0.0 || terms.hand_eye_deg > 0.0 {
            let mut r = rng::stream(seed, "instrument/laser/hand_eye", 0);
            Rigid::draw(terms.hand_eye_mm, terms.hand_eye_deg, &mut r)
        } else {
            Rigid::IDENTITY
        };
        LaserErrors {
            seed,
            terms: terms.clone(),
            volumetric,
            hand_eye,
        }
    }

    /// Whether any term moves a point after the ray's own range errors.
    pub fn moves_points(&self) -> bool {
        self.volumetric.is_some()
            || self.hand_eye != Rigid::IDENTITY
            || self.terms.scale_error_ppm != 0.0
            || self.registers()
    }

    pub fn registers(&self) -> bool {
        self.terms.registration_mm > 0.0 || self.terms.registration_deg > 0.0
    }

    /// The registration errors of pose `pose`'s passes, `count` of them in scan order, each
    /// about the origin (the scan places it about the pass's centre).
    pub fn registrations(&self, pose: usize, count: usize) -> Vec<Rigid> {
        if !self.registers() {
            return vec![Rigid::IDENTITY; count];
        }
        let mut r = rng::stream(self.seed, "instrument/laser/registration", pose as u64);
        (0..count)
            .map(|_| {
                Rigid::draw(
                    self.terms.registration_mm,
                    self.terms.registration_deg,
                    &mut r,
                )
            })
            .collect()
    }

    /// The range bias along the ray on paint `paint` (0–4) at incidence of cosine `cos`, mm.
    pub fn range_bias_mm(&self, paint: usize, cos: f64) -> f64 {
        let t = &self.terms;
        let tan2 = (1.0 - cos * cos) / (cos * cos).max(1e-12);
        t.range_bias_mm + t.paint_range_bias_mm[paint] + t.incidence_range_bias_mm * tan2.min(100.0)
    }

    pub fn biases_range(&self) -> bool {
        let t = &self.terms;
        t.range_bias_mm != 0.0
            || t.incidence_range_bias_mm != 0.0
            || t.paint_range_bias_mm.iter().any(|b| *b != 0.0)
    }

    /// The arm's errors of a point in its own frame (mm): the volumetric field, then the scale.
    pub fn in_arm_frame(&self, p: DVec3) -> DVec3 {
        let p = match &self.volumetric {
            Some(f) => p + f.at(p),
            None => p,
        };
        if self.terms.scale_error_ppm != 0.0 {
            p * (1.0 + 1e-6 * self.terms.scale_error_ppm)
        } else {
            p
        }
    }

    /// Speckle's AR(1) coefficient between points `pitch_mm` apart along a line, and its σ.
    pub fn speckle(&self, pitch_mm: f64) -> Option<(f64, f64)> {
        let t = &self.terms;
        (t.speckle_noise_mm > 0.0).then(|| {
            let rho = if t.speckle_correlation_mm > 0.0 {
                (-pitch_mm / t.speckle_correlation_mm).exp()
            } else {
                0.0
            };
            (rho, t.speckle_noise_mm)
        })
    }

    /// The stream of pose `pose`'s speckle.
    pub fn speckle_stream(&self, pose: usize) -> rand_chacha::ChaCha12Rng {
        rng::stream(self.seed, "instrument/laser/speckle", pose as u64)
    }

    /// Half the stripe's width, mm, when edge artefacts are modelled.
    pub fn stripe_half_width_mm(&self) -> Option<f64> {
        (self.terms.stripe_width_mm > 0.0).then_some(0.5 * self.terms.stripe_width_mm)
    }

    /// The range error (mm along the ray, positive away from the head) of a return on paint
    /// `own` whose stripe meets an edge `d` mm from its centre (0 ≤ d < half the width), on
    /// the side `side` (+1 along the scan direction, −1 against it). Beyond the edge the
    /// stripe falls on paint `other` at `range_step_mm` farther along the ray, or on nothing
    /// (None).
    ///
    /// The stripe is a box of width w across the line; the camera, offset along the scan
    /// direction by the triangulation angle α, reads a part of the stripe at range r and
    /// offset x across the line at r + x·cot α, and its peak detector returns the centroid of
    /// the peak, the parts weighted by their width and reflectance R: with the own part on
    /// [−w/2, d] and the other on [d, w/2], Σ R·width·(r + centre·cot α) / Σ R·width, against
    /// r for a stripe wholly on its own surface. Two parts whose readings lie farther apart
    /// than the stripe's own reading width (w·cot α) are two peaks: the stronger is returned,
    /// alone.
    pub fn stripe_edge_error_mm(
        &self,
        d: f64,
        side: f64,
        own: usize,
        other: Option<(usize, f64)>,
    ) -> f64 {
        let t = &self.terms;
        let half = 0.5 * t.stripe_width_mm;
        let cot = 1.0 / t.triangulation_angle_deg.to_radians().tan();
        let w_own = t.paint_reflectance[own] * (d + half);
        let c_own = 0.5 * (d - half);
        let Some((paint, step)) = other else {
            return side * cot * c_own;
        };
        let w_other = t.paint_reflectance[paint] * (half - d);
        let c_other = 0.5 * (d + half);
        if step.abs() > 2.0 * half * cot {
            return if w_other > w_own {
                step + side * cot * c_other
            } else {
                side * cot * c_own
            };
        }
        let total = w_own + w_other;
        if !(total > 0.0) {
            return 0.0;
        }
        side * cot * (w_own * c_own + w_other * c_other) / total + w_other * step / total
    }
}

/// One camera's residual distortion, pixels to pixels, about its principal point.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraDistortion {
    /// Radial amplitude at the corner, px.
    radial: f64,
    /// Brown's tangential coefficients at the corner, px.
    tangential: DVec2,
    field: Option<SmoothField2>,
    /// Half the sensor's diagonal, px.
    corner: f64,
}

impl CameraDistortion {
    fn none() -> CameraDistortion {
        CameraDistortion {
            radial: 0.0,
            tangential: DVec2::ZERO,
            field: None,
            corner: 1.0,
        }
    }

    fn is_none(&self) -> bool {
        self.radial == 0.0 && self.tangential == DVec2::ZERO && self.field.is_none()
    }

    /// The shift of image point `u` (px from the principal point), px.
    pub fn at(&self, u: DVec2) -> DVec2 {
        let x = u / self.corner;
        let r2 = x.length_squared();
        let radial = u * (self.radial / self.corner * r2);
        let (p1, p2) = (self.tangential.x, self.tangential.y);
        let tangential = DVec2::new(
            2.0 * p1 * x.x * x.y + p2 * (r2 + 2.0 * x.x * x.x),
            p1 * (r2 + 2.0 * x.y * x.y) + 2.0 * p2 * x.x * x.y,
        );
        let field = self.field.as_ref().map_or(DVec2::ZERO, |f| f.at(u));
        radial + tangential + field
    }
}

/// The white-light system's systematic errors for one sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct WhiteLightErrors {
    seed: u64,
    pub terms: WhiteLightSystematics,
    pub cameras: [CameraDistortion; 2],
}

impl WhiteLightErrors {
    pub fn none() -> WhiteLightErrors {
        WhiteLightErrors {
            seed: 0,
            terms: WhiteLightSystematics::default(),
            cameras: [CameraDistortion::none(), CameraDistortion::none()],
        }
    }

    /// The errors of `terms` drawn for the sweep of `seed`, for a sensor of `pixels`.
    pub fn draw(terms: &WhiteLightSystematics, pixels: [u32; 2], seed: u64) -> WhiteLightErrors {
        let corner = 0.5 * DVec2::new(pixels[0] as f64, pixels[1] as f64).length();
        let cameras = std::array::from_fn(|i| {
            let mut r = rng::stream(seed, "instrument/white_light/distortion", i as u64);
            let radial = terms.radial_distortion_px * gauss(&mut r);
            let tangential =
                DVec2::new(gauss(&mut r), gauss(&mut r)) * terms.tangential_distortion_px;
            let field = (terms.distortion_field_px > 0.0).then(|| {
                SmoothField2::draw(
                    terms.distortion_field_px,
                    terms.distortion_correlation_px.max(1.0),
                    &mut r,
                )
            });
            CameraDistortion {
                radial,
                tangential,
                field,
                corner: corner.max(1.0),
            }
        });
        WhiteLightErrors {
            seed,
            terms: terms.clone(),
            cameras,
        }
    }

    pub fn distorts(&self) -> bool {
        !self.cameras.iter().all(CameraDistortion::is_none)
    }

    pub fn scales(&self) -> bool {
        self.terms.scale_error_ppm != 0.0 || self.terms.depth_scale_error_ppm != 0.0
    }

    pub fn biases_range(&self) -> bool {
        self.terms.range_bias_mm != 0.0 || self.terms.paint_range_bias_mm.iter().any(|b| *b != 0.0)
    }

    /// The matching window's correlated range variates of pose `pose` over a `cols` × `rows`
    /// grid of delivered points `pixel_step` sensor pixels apart, row by row, each of unit
    /// variance: the sum of white variates over a square of the window's width in grid steps
    /// (at least one) about the point, divided by the square's side, so two points share the
    /// variance of their windows' overlap. None when the noise is white.
    pub fn window_variates(
        &self,
        pose: usize,
        cols: usize,
        rows: usize,
        pixel_step: u32,
    ) -> Option<Vec<f64>> {
        let w = self.terms.matching_window_px;
        if !(w > 0.0) {
            return None;
        }
        let side = ((w / pixel_step.max(1) as f64).round() as usize).max(1);
        let (gc, gr) = (cols + side, rows + side);
        let mut r = rng::stream(self.seed, "instrument/white_light/window", pose as u64);
        // A summed-area table over the grid padded by the window on the high side.
        let mut sat = vec![0.0; (gc + 1) * (gr + 1)];
        for y in 0..gr {
            let mut row = 0.0;
            for x in 0..gc {
                row += gauss(&mut r);
                sat[(y + 1) * (gc + 1) + x + 1] = sat[y * (gc + 1) + x + 1] + row;
            }
        }
        let at = |x: usize, y: usize| sat[y * (gc + 1) + x];
        let norm = 1.0 / side as f64;
        Some(
            (0..rows)
                .flat_map(|y| (0..cols).map(move |x| (x, y)))
                .map(|(x, y)| {
                    (at(x + side, y + side) - at(x, y + side) - at(x + side, y) + at(x, y)) * norm
                })
                .collect(),
        )
    }

    /// The range bias on paint `paint` (0–4), mm.
    pub fn range_bias_mm(&self, paint: usize) -> f64 {
        self.terms.range_bias_mm + self.terms.paint_range_bias_mm[paint]
    }

    /// The mixing window over a `cols` × `rows` grid of camera 1's depths (`depths`, row by
    /// row, mm along each pixel's ray; NaN where the ray meets nothing), its points
    /// `pixel_step` sensor pixels apart; None when depths are not mixed.
    pub fn depth_window<'a>(
        &self,
        depths: &'a [f64],
        cols: usize,
        rows: usize,
        pixel_step: u32,
    ) -> Option<DepthWindow<'a>> {
        let w = self.terms.mixed_depth_window_px;
        if !(w > 0.0) {
            return None;
        }
        // A box of width w pixels sampled every `pixel_step` pixels: each sample stands for
        // the pixels within half a step of it, and weighs the share of them inside the box.
        let step = pixel_step.max(1) as f64;
        let half = ((0.5 * w / step) + 0.5).floor() as usize;
        let weights = (0..=half)
            .map(|k| {
                let (a, b) = ((k as f64 - 0.5) * step, (k as f64 + 0.5) * step);
                let (a, b) = (a.max(-0.5 * w), b.min(0.5 * w));
                ((b - a) / step).clamp(0.0, 1.0)
            })
            .collect();
        Some(DepthWindow {
            depths,
            cols,
            rows,
            weights,
            edge_mm: self.terms.depth_edge_mm,
        })
    }

    /// The stream of the discontinuity filter's draws for pose (or placement) `pose`.
    pub fn depth_edge_stream(&self, pose: usize) -> rand_chacha::ChaCha12Rng {
        rng::stream(self.seed, "instrument/white_light/depth_edge", pose as u64)
    }

    /// Whether a point at a depth edge is removed, from a uniform variate `u` in [0, 1).
    pub fn removes_at_edge(&self, u: f64) -> bool {
        u < self.terms.depth_edge_removed_fraction
    }

    /// The scale errors of a point in the rig frame: depth (z) then isotropic, about the rig's
    /// origin.
    pub fn scaled(&self, p: DVec3) -> DVec3 {
        let t = &self.terms;
        let p = DVec3::new(p.x, p.y, p.z * (1.0 + 1e-6 * t.depth_scale_error_ppm));
        p * (1.0 + 1e-6 * t.scale_error_ppm)
    }

    /// Where the system triangulates a point `q` (rig frame, mm) whose image in each camera is
    /// shifted by that camera's distortion: each camera at `cameras[i]` (rig frame) looks along
    /// +z with its image plane at `z = wd` and pixels of `pixel_mm`; the two distorted rays
    /// meet (nearly) near `q`, and the midpoint of their closest approach is the point
    /// delivered. An undistorted pair returns `q` to round-off.
    pub fn triangulated(&self, q: DVec3, cameras: [DVec3; 2], wd: f64, pixel_mm: f64) -> DVec3 {
        let ray = |i: usize| {
            let c = cameras[i];
            let rel = q - c;
            // The image point on the plane z = wd, relative to the principal point.
            let s = (wd - c.z) / rel.z;
            let u = DVec2::new(rel.x * s, rel.y * s) / pixel_mm;
            let shifted = (u + self.cameras[i].at(u)) * pixel_mm;
            let d = DVec3::new(shifted.x, shifted.y, wd - c.z);
            (c, d.normalize())
        };
        let ((c1, d1), (c2, d2)) = (ray(0), ray(1));
        // Closest approach of c1 + s·d1 and c2 + t·d2.
        let w = c1 - c2;
        let (a, b, c) = (d1.dot(d1), d1.dot(d2), d2.dot(d2));
        let (d, e) = (d1.dot(w), d2.dot(w));
        let den = a * c - b * b;
        if den.abs() < 1e-15 {
            return q;
        }
        let s = (b * e - c * d) / den;
        let t = (a * e - b * d) / den;
        0.5 * ((c1 + d1 * s) + (c2 + d2 * t))
    }
}

/// Camera 1's depths over the grid of one view, mixed over a window as a window-based
/// matcher mixes them: the weighted mean of the depths within a box about a point, the
/// window's weights separable (one per grid offset, the same along both axes).
pub struct DepthWindow<'a> {
    depths: &'a [f64],
    cols: usize,
    rows: usize,
    /// Weight of grid offset 0, ±1, … ±half.
    weights: Vec<f64>,
    edge_mm: f64,
}

/// The hit a window-based matcher delivers for grid point `i` of camera 1 (at `camera`,
/// looking along `dir`), and whether its window straddles a depth edge: the hit moved to the
/// window's mixed depth along the ray (its surface normal kept for the noise), or the hit
/// itself when depths are not mixed.
pub(crate) fn mixed_hit(
    window: Option<&DepthWindow>,
    i: usize,
    hit: Hit,
    camera: DVec3,
    dir: DVec3,
) -> (Hit, bool) {
    let Some(w) = window else {
        return (hit, false);
    };
    let (depth, edge) = w.at(i);
    let moved = Hit {
        point: camera + dir * depth,
        distance: depth,
        ..hit
    };
    (moved, edge)
}

impl DepthWindow<'_> {
    /// The mixed depth at grid point `i` (mm) and whether its window straddles a depth edge:
    /// two neighbouring samples in it (along a row or a column) whose depths differ by more
    /// than the threshold. A step between neighbours, not the window's span: a steep but
    /// continuous flank changes by the grid pitch times its slope between neighbours, which
    /// stays below a millimetre up to the grazing angles the system drops, while the window's
    /// span there is several times that. Brute force, (2·half + 1)² reads a point: a few per
    /// cent of the point's ray casts at the window widths allowed.
    pub fn at(&self, i: usize) -> (f64, bool) {
        let own = self.depths[i];
        let (cx, cy) = ((i % self.cols) as i64, (i / self.cols) as i64);
        let half = self.weights.len() as i64 - 1;
        let (mut sum, mut weight) = (0.0, 0.0);
        let mut edge = false;
        let depth = |x: i64, y: i64| {
            if x < 0 || y < 0 || x >= self.cols as i64 || y >= self.rows as i64 {
                f64::NAN
            } else {
                self.depths[y as usize * self.cols + x as usize]
            }
        };
        for dy in -half..=half {
            let wy = self.weights[dy.unsigned_abs() as usize];
            for dx in -half..=half {
                let w = wy * self.weights[dx.unsigned_abs() as usize];
                let (x, y) = (cx + dx, cy + dy);
                let d = depth(x, y);
                if d.is_nan() || w == 0.0 {
                    continue;
                }
                sum += w * d;
                weight += w;
                // The step to the previous sample in the row and in the column, where that
                // one is in the window too (NaN compares false: no step to nothing).
                let left = dx > -half && self.weights[(dx - 1).unsigned_abs() as usize] > 0.0;
                let up = dy > -half && self.weights[(dy - 1).unsigned_abs() as usize] > 0.0;
                edge |= left && (d - depth(x - 1, y)).abs() > self.edge_mm;
                edge |= up && (d - depth(x, y - 1)).abs() > self.edge_mm;
            }
        }
        if weight > 0.0 {
            (sum / weight, edge)
        } else {
            (own, false)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_smooth_field_has_its_variance_and_its_gaussian_correlation() {
        // Over many draws, each coordinate at a point has variance σ² and two points d apart
        // correlate as exp(−d²/(2ℓ²)) (the kernel the features sample), computed here from
        // the draws alone. 4000 draws: the sampling error of a variance is about 2 %, of a
        // correlation about 0.02.
        let (sigma, ell) = (0.5, 40.0);
        let mut r = rand_chacha::ChaCha12Rng::seed_from_u64(11);
        let (p, q) = (
            DVec3::new(3.0, -7.0, 20.0),
            DVec3::new(3.0 + 30.0, -7.0, 20.0),
        );
        let (mut vp, mut vq, mut cov) = (0.0, 0.0, 0.0);
        let n = 4000;
        for _ in 0..n {
            let f = SmoothField3::draw(sigma, ell, &mut r);
            let (a, b) = (f.at(p), f.at(q));
            vp += a.x * a.x;
            vq += b.y * b.y;
            cov += a.z * b.z;
        }
        let (vp, vq, cov) = (vp / n as f64, vq / n as f64, cov / n as f64);
        let expected = (-(30.0f64 * 30.0) / (2.0 * ell * ell)).exp();
        assert!((vp / (sigma * sigma) - 1.0).abs() < 0.08, "variance {vp}");
        assert!((vq / (sigma * sigma) - 1.0).abs() < 0.08, "variance {vq}");
        assert!(
            (cov / (sigma * sigma) - expected).abs() < 0.08,
            "correlation {} against {expected}",
            cov / (sigma * sigma)
        );
    }

    #[test]
    fn a_smooth_field_has_its_declared_rms_and_correlation() {
        // Over many independent draws at two points d apart: the variance per coordinate is
        // σ², and the correlation exp(−d²/2ℓ²).
        let (sigma, ell, d) = (0.05, 100.0, 80.0);
        let (mut s00, mut s01) = (0.0, 0.0);
        let n = 4000;
        for k in 0..n {
            let mut r = rand_chacha::ChaCha12Rng::seed_from_u64(k);
            let f = SmoothField3::draw(sigma, ell, &mut r);
            let (a, b) = (
                f.at(DVec3::new(10.0, 20.0, 30.0)),
                f.at(DVec3::new(10.0 + d, 20.0, 30.0)),
            );
            s00 += a.x * a.x;
            s01 += a.x * b.x;
        }
        let var = s00 / n as f64;
        let corr = s01 / s00;
        assert!(
            (var.sqrt() / sigma - 1.0).abs() < 0.05,
            "rms {} against {sigma}",
            var.sqrt()
        );
        let expected = (-d * d / (2.0 * ell * ell)).exp();
        assert!(
            (corr - expected).abs() < 0.05,
            "correlation {corr} against {expected}"
        );
    }

    #[test]
    fn rigid_motions_compose_and_move_about_their_centre() {
        let mut r = rand_chacha::ChaCha12Rng::seed_from_u64(3);
        let a = Rigid::draw(1.0, 5.0, &mut r);
        let c = DVec3::new(5.0, -2.0, 9.0);
        let about = a.about(c);
        // The centre moves by the translation alone.
        assert!((about.apply(c) - (c + a.t)).length() < 1e-12);
        let b = Rigid::draw(0.5, 2.0, &mut r);
        let p = DVec3::new(1.0, 2.0, 3.0);
        assert!((b.after(a).apply(p) - b.apply(a.apply(p))).length() < 1e-12);
        // Distances are kept.
        let q = DVec3::new(-4.0, 0.5, 7.0);
        assert!(((a.apply(p) - a.apply(q)).length() - (p - q).length()).abs() < 1e-12);
    }

    #[test]
    fn an_undistorted_pair_triangulates_the_point_itself() {
        let e = WhiteLightErrors::none();
        let cams = [DVec3::new(-100.0, 0.0, 0.0), DVec3::new(100.0, 0.0, 0.0)];
        let q = DVec3::new(12.0, -30.0, 340.0);
        assert!((e.triangulated(q, cams, 350.0, 0.08) - q).length() < 1e-9);
    }

    #[test]
    fn a_horizontal_shift_in_one_camera_moves_the_point_in_depth_as_the_disparity_says() {
        // Camera 2's image shifted by δ px along x: disparity grows by δ·pixel, and depth
        // z = b·f/disparity falls by z²·δ·pixel/(b·f) (f = wd, the image plane's distance);
        // the midpoint construction splits the lateral change.
        let mut e = WhiteLightErrors::none();
        let delta = 0.5;
        // One feature of zero frequency and phase (cos = 1) and amplitude δ along x.
        let mut along_x = [f64x4::ZERO; LANES];
        along_x[0] = f64x4::new([delta, 0.0, 0.0, 0.0]);
        e.cameras[1].field = Some(SmoothField2 {
            freq: [[f64x4::ZERO; LANES]; 2],
            phase: [f64x4::ZERO; LANES],
            amp: [along_x, [f64x4::ZERO; LANES]],
        });
        let (b, wd, pix) = (200.0, 350.0, 0.08);
        let cams = [
            DVec3::new(-b / 2.0, 0.0, 0.0),
            DVec3::new(b / 2.0, 0.0, 0.0),
        ];
        let q = DVec3::new(0.0, 0.0, 350.0);
        let p = e.triangulated(q, cams, wd, pix);
        // Disparity x1 − x2 on the plane z = wd: b·wd/z; camera 2's image moved +δ·pix, so
        // the disparity falls by δ·pix and the depth grows.
        let z = b * wd / (b * wd / q.z - delta * pix);
        assert!((p.z - z).abs() < 1e-9, "{} against {z}", p.z);
    }
}
