//! Instrument 2: a white-light stereo system, two 8-megapixel cameras 30–40 cm away, one
//! viewpoint. A point exists only where both cameras see the surface; the system returns one
//! merged cloud with the image colour of every point. Colours mix along every edge of the
//! image (mixed pixels), so a colour segmentation mislabels a thin band there.

use glam::DVec3;
use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::scenario::WhiteLight;

use super::error::InstrumentError;
use super::frame::InstrumentFrame;
use super::laser::PointTruth;
use super::noise::{Mix, RangeNoise, quantise};
use super::scene::{Body, Hit, Scene};
use super::systematics::{WhiteLightErrors, mixed_hit};

/// The camera pair, base frame, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WhiteLightRig {
    /// z along the observation direction, origin midway between the cameras.
    pub frame: InstrumentFrame,
    pub cameras: [DVec3; 2],
    /// Pixel footprint at the working distance, mm.
    pub pixel_mm: f64,
}

impl WhiteLightRig {
    /// The rig looking at `target` (base frame, mm) from the scenario's direction and distance,
    /// moved by the placement jitter drawn from `rng`.
    pub fn place(
        cfg: &WhiteLight,
        target: DVec3,
        rng: &mut impl Rng,
    ) -> Result<WhiteLightRig, InstrumentError> {
        if !(cfg.working_distance_mm > 0.0 && cfg.baseline_mm >= 0.0 && cfg.field_of_view_mm > 0.0)
        {
            return Err(InstrumentError::Placement {
                instrument: "white_light",
                message:
                    "expected working_distance_mm > 0, baseline_mm ≥ 0 and field_of_view_mm > 0"
                        .into(),
            });
        }
        let (az, el) = (cfg.azimuth_deg.to_radians(), cfg.elevation_deg.to_radians());
        let towards_cameras = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let centre = target + towards_cameras * cfg.working_distance_mm;
        let frame = InstrumentFrame::looking(centre, -towards_cameras, DVec3::X).jittered(
            cfg.frame_jitter_deg,
            cfg.frame_jitter_mm,
            rng,
        );
        let half = 0.5 * cfg.baseline_mm;
        let cameras = [
            frame.to_base(DVec3::new(-half, 0.0, 0.0)),
            frame.to_base(DVec3::new(half, 0.0, 0.0)),
        ];
        let pixel_mm = cfg.field_of_view_mm / cfg.pixels[0].max(1) as f64;
        Ok(WhiteLightRig {
            frame,
            cameras,
            pixel_mm,
        })
    }
}

/// One white-light acquisition of one pose: one merged cloud in the rig's frame, mm, with the
/// RGB colour of each point.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourScan {
    pub points: Vec<DVec3>,
    pub colours: Vec<[u8; 3]>,
    pub truth: Vec<PointTruth>,
    pub rays: usize,
}

impl ColourScan {
    /// The points as plain mm coordinates (no truth).
    pub fn points_mm(&self) -> Vec<[f64; 3]> {
        self.points.iter().map(|p| p.to_array()).collect()
    }
}

/// The paint of a body.
fn paint(cfg: &WhiteLight, b: Body) -> [f64; 3] {
    cfg.colours[b.index()].map(f64::from)
}

/// The pixels of a `cols` × `rows` grid within `reach` grid steps, along both axes, of a pixel
/// that sees the finger (a phalanx or the base): the operator's crop. Two passes of a running
/// count, so O(pixels) whatever the reach.
fn crop(first: &[Option<Hit>], cols: usize, rows: usize, reach: usize) -> Vec<bool> {
    let finger: Vec<bool> = first
        .iter()
        .map(|h| h.is_some_and(|h| h.body != Body::Table))
        .collect();
    // Whether any of `line(i)` for i in [k − reach, k + reach] is set, for each k < n.
    let dilate = |n: usize, line: &dyn Fn(usize) -> bool, out: &mut dyn FnMut(usize, bool)| {
        let mut count = 0usize;
        for i in 0..n.min(reach) {
            count += usize::from(line(i));
        }
        for k in 0..n {
            if k + reach < n {
                count += usize::from(line(k + reach));
            }
            out(k, count > 0);
            if k >= reach {
                count -= usize::from(line(k - reach));
            }
        }
    };
    let mut rowwise = vec![false; finger.len()];
    for r in 0..rows {
        dilate(cols, &|c| finger[r * cols + c], &mut |c, v| {
            rowwise[r * cols + c] = v
        });
    }
    let mut out = vec![false; finger.len()];
    for c in 0..cols {
        dilate(rows, &|r| rowwise[r * cols + c], &mut |r, v| {
            out[r * cols + c] = v
        });
    }
    out
}

/// The rig as set up for one sweep, its systematic errors, and the pose being scanned (the
/// per-pose draws of the systematics are keyed by it).
#[derive(Clone, Copy, Debug)]
pub struct WhiteLightSetup<'a> {
    pub rig: &'a WhiteLightRig,
    pub errors: &'a WhiteLightErrors,
    pub pose: usize,
}

/// Scans the posed finger from a rig free of systematic errors.
pub fn scan_white_light(
    cfg: &WhiteLight,
    scene: &Scene,
    rig: &WhiteLightRig,
    rng: &mut impl Rng,
) -> Result<ColourScan, InstrumentError> {
    let none = WhiteLightErrors::none();
    let setup = WhiteLightSetup {
        rig,
        errors: &none,
        pose: 0,
    };
    scan(cfg, scene, setup, rng, true)
}

/// Scans the posed finger with the rig of `setup`, its systematic errors included.
pub fn scan_white_light_with(
    cfg: &WhiteLight,
    scene: &Scene,
    setup: WhiteLightSetup,
    rng: &mut impl Rng,
) -> Result<ColourScan, InstrumentError> {
    scan(cfg, scene, setup, rng, true)
}

/// [`scan_white_light_with`] without the per-point truth (`truth` left empty), the same points
/// and colours from the same draws.
pub fn scan_white_light_points(
    cfg: &WhiteLight,
    scene: &Scene,
    setup: WhiteLightSetup,
    rng: &mut impl Rng,
) -> Result<ColourScan, InstrumentError> {
    scan(cfg, scene, setup, rng, false)
}

/// The measurement chain of every white-light point, shared by the finger's scan and the
/// acceptance test's (each mixes the depths over the matching window first, when modelled):
/// range noise along camera 1's ray (white, or shared over the matching
/// window), grown with the depth squared as the triangulation grows it, the range bias, the
/// rig's frame, the cameras' distortion carried through the triangulation, the scale errors,
/// quantisation.
pub(crate) struct WhiteLightChain<'a> {
    pub cfg: &'a WhiteLight,
    pub noise: RangeNoise,
    pub errors: &'a WhiteLightErrors,
    pub rig: &'a WhiteLightRig,
    /// The cameras in the rig's frame.
    cameras: [DVec3; 2],
}

impl WhiteLightChain<'_> {
    pub fn new<'a>(
        cfg: &'a WhiteLight,
        errors: &'a WhiteLightErrors,
        rig: &'a WhiteLightRig,
    ) -> WhiteLightChain<'a> {
        WhiteLightChain {
            cfg,
            noise: range_noise(cfg),
            errors,
            rig,
            cameras: rig.cameras.map(|c| rig.frame.to_instrument(c)),
        }
    }

    /// The declared 1σ off the surface of the point of camera 1's ray along `dir` that hit
    /// `hit` (the range noise on the normal, grown with the depth squared, and the
    /// quantisation), mm.
    pub fn normal_sigma_mm(&self, hit: &Hit, dir: DVec3) -> f64 {
        let scale = (hit.distance / self.cfg.working_distance_mm).powi(2);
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

    /// The point delivered for camera 1's ray along `dir` that hit `hit` on paint `paint`, in
    /// the rig's frame; None if it dropped out.
    pub fn measure(
        &self,
        hit: &Hit,
        dir: DVec3,
        paint: usize,
        mix: Mix,
        rng: &mut impl Rng,
    ) -> Option<DVec3> {
        let measured = self
            .noise
            .measure_mixed(hit.point, dir, hit.normal, mix, rng)?;
        // Triangulation error grows with the square of the depth.
        let depth_scale = (hit.distance / self.cfg.working_distance_mm).powi(2);
        let mut measured = hit.point + (measured - hit.point) * depth_scale;
        let e = self.errors;
        if e.biases_range() {
            measured += dir * e.range_bias_mm(paint);
        }
        let mut q = self.rig.frame.to_instrument(measured);
        if e.distorts() {
            q = e.triangulated(
                q,
                self.cameras,
                self.cfg.working_distance_mm,
                self.rig.pixel_mm,
            );
        }
        if e.scales() {
            q = e.scaled(q);
        }
        Some(quantise(q, self.cfg.resolution_mm))
    }
}

fn scan(
    cfg: &WhiteLight,
    scene: &Scene,
    setup: WhiteLightSetup,
    rng: &mut impl Rng,
    keep_truth: bool,
) -> Result<ColourScan, InstrumentError> {
    let mut scans = scan_each(cfg, scene, &[setup], std::slice::from_mut(rng), keep_truth)?;
    Ok(scans.remove(0))
}

/// [`scan_white_light_points`] with the rig's errors of each of `setups` (the same rig and
/// pose, each setup's white noise from its own stream in `rngs`): one scan each, the same
/// points, colours and draws as each scan made alone, from one casting of both cameras' rays
/// (they depend on the pose and the rig's placement, not on its errors).
pub fn scan_white_light_points_each<R: Rng>(
    cfg: &WhiteLight,
    scene: &Scene,
    setups: &[WhiteLightSetup],
    rngs: &mut [R],
) -> Result<Vec<ColourScan>, InstrumentError> {
    scan_each(cfg, scene, setups, rngs, false)
}

/// One row of camera 1's pixels that see a surface facing camera 2: each pixel's column and
/// hit, its distance to camera 2, and what camera 2 sees along the way back.
struct RowCast {
    seen: Vec<(usize, Hit)>,
    dist: Vec<f64>,
    second: Vec<Option<Hit>>,
}

fn scan_each<R: Rng>(
    cfg: &WhiteLight,
    scene: &Scene,
    setups: &[WhiteLightSetup],
    rngs: &mut [R],
    keep_truth: bool,
) -> Result<Vec<ColourScan>, InstrumentError> {
    assert_eq!(setups.len(), rngs.len(), "one stream a setup");
    let Some(first_setup) = setups.first() else {
        return Ok(Vec::new());
    };
    let rig = first_setup.rig;
    assert!(
        setups.iter().all(|u| u.rig == rig),
        "one rig for every setup"
    );
    if cfg.pixel_step == 0 || cfg.pixels[0] == 0 || cfg.pixels[1] == 0 {
        return Err(InstrumentError::NoRays {
            instrument: "white_light",
            message: format!(
                "pixels = {:?}, pixel_step = {}: expected both ≥ 1",
                cfg.pixels, cfg.pixel_step
            ),
        });
    }
    for (i, c) in rig.cameras.iter().enumerate() {
        if scene.contains(*c) {
            return Err(InstrumentError::Placement {
                instrument: "white_light",
                message: format!("camera {} is inside the finger", i + 1),
            });
        }
    }
    let wd = cfg.working_distance_mm;
    let f = &rig.frame;
    // Region of interest: the finger's bounding box projected on the image plane (z = wd in
    // the rig frame), plus a margin of background.
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let cam1 = f.to_instrument(rig.cameras[0]);
    let mut extend = |p: DVec3| {
        let q = f.to_instrument(p) - cam1;
        if q.z > 1e-6 {
            let s = (wd - cam1.z) / q.z;
            for (k, c) in [q.x * s + cam1.x, q.y * s + cam1.y].into_iter().enumerate() {
                lo[k] = lo[k].min(c);
                hi[k] = hi[k].max(c);
            }
        }
    };
    for a in &scene.axes {
        for end in [a.start, a.end] {
            for d in [
                DVec3::X,
                DVec3::Y,
                DVec3::Z,
                -DVec3::X,
                -DVec3::Y,
                -DVec3::Z,
            ] {
                extend(end + d * a.radius);
            }
        }
    }
    let margin = cfg.crop_margin_mm.max(0.0);
    let half_w = 0.5 * cfg.field_of_view_mm;
    let half_h = half_w * cfg.pixels[1] as f64 / cfg.pixels[0] as f64;
    let x0 = (lo[0] - margin).max(-half_w);
    let x1 = (hi[0] + margin).min(half_w);
    let y0 = (lo[1] - margin).max(-half_h);
    let y1 = (hi[1] + margin).min(half_h);
    let pitch = rig.pixel_mm * cfg.pixel_step as f64;
    let band = cfg.edge_band_px * rig.pixel_mm;
    let colour_noise = Normal::new(0.0, cfg.colour_noise.max(0.0)).unwrap();
    let (c1, c2) = (rig.cameras[0], rig.cameras[1]);
    let ray_through = |x: f64, y: f64| (f.to_base(DVec3::new(x, y, wd)) - c1).normalize();

    let empty = || ColourScan {
        points: Vec::new(),
        colours: Vec::new(),
        truth: Vec::new(),
        rays: 0,
    };
    if x1 <= x0 || y1 <= y0 {
        return Ok(setups.iter().map(|_| empty()).collect());
    }
    let nx = ((x1 - x0) / pitch).floor() as usize;
    let ny = ((y1 - y0) / pitch).floor() as usize;
    // Camera 1's rays first, so that each pixel knows what its neighbours on the grid see.
    let cols = nx + 1;
    // Cast four at a time (no random draw comes between these rays).
    let mut first: Vec<Option<Hit>> = Vec::with_capacity(cols * (ny + 1));
    let origins = vec![c1; cols];
    let mut dirs = Vec::with_capacity(cols);
    for iy in 0..=ny {
        dirs.clear();
        dirs.extend((0..=nx).map(|ix| ray_through(x0 + ix as f64 * pitch, y0 + iy as f64 * pitch)));
        scene.cast_all(&origins, &dirs, 3.0 * wd, &mut first);
    }
    let cropped = crop(&first, cols, ny + 1, (margin / pitch).floor() as usize);
    // The second camera's rays of each row, cast four at a time (they depend on no random
    // draw): the pixels that see a surface facing camera 2, their distance to it, and what
    // camera 2 sees along the way back.
    let mut rows = Vec::with_capacity(ny + 1);
    let mut back = Vec::new();
    for iy in 0..=ny {
        let mut row = RowCast {
            seen: Vec::new(),
            dist: Vec::new(),
            second: Vec::new(),
        };
        back.clear();
        for ix in 0..=nx {
            let Some(hit) = first[iy * cols + ix] else {
                continue;
            };
            if !cropped[iy * cols + ix] {
                continue;
            }
            // The second camera must see the same surface point from its side.
            let to2 = c2 - hit.point;
            if hit.normal.dot(to2) <= 0.0 {
                continue;
            }
            let d2 = to2.length();
            row.seen.push((ix, hit));
            back.push(-to2 / d2);
            row.dist.push(d2);
        }
        let origins2 = vec![c2; back.len()];
        // Each ray's own reach (d2 + 1): cast with the longest, the extra length can only
        // add hits beyond d2 + 1, which the test below rejects as `cast` would have missed them.
        let reach = row.dist.iter().copied().fold(0.0, f64::max) + 1.0;
        scene.cast_all(&origins2, &back, reach, &mut row.second);
        rows.push(row);
    }
    let mut scans = Vec::with_capacity(setups.len());
    for (setup, rng) in setups.iter().zip(rngs.iter_mut()) {
        let chain = WhiteLightChain::new(cfg, setup.errors, rig);
        let mut out = empty();
        out.rays += first.len();
        // At most one point a pixel: no reallocation as the cloud grows (capped).
        let most = first.len().min(1 << 22);
        out.points.reserve(most);
        out.colours.reserve(most);
        if keep_truth {
            out.truth.reserve(most);
        }
        let window = setup
            .errors
            .window_variates(setup.pose, cols, ny + 1, cfg.pixel_step);
        let depths: Vec<f64> = if setup.errors.terms.mixed_depth_window_px > 0.0 {
            first
                .iter()
                .map(|h| h.map_or(f64::NAN, |h| h.distance))
                .collect()
        } else {
            Vec::new()
        };
        let mixing = setup
            .errors
            .depth_window(&depths, cols, ny + 1, cfg.pixel_step);
        let mut edge_rng = setup.errors.depth_edge_stream(setup.pose);
        // A pixel whose eight grid neighbours see its own body lies farther than the colour band
        // from any edge (the band is narrower than the grid pitch): its mixed-colour rays would
        // all see that body, so they are not cast (their random draws still are, to keep the
        // stream). This took a white-light pose from 6 rays per point to about 2.
        let interior = |ix: usize, iy: usize, body: Body| {
            band <= pitch
                && ix > 0
                && iy > 0
                && ix < nx
                && iy < ny
                && (iy - 1..=iy + 1).all(|jy| {
                    (ix - 1..=ix + 1)
                        .all(|jx| first[jy * cols + jx].is_some_and(|h| h.body == body))
                })
        };
        for (iy, RowCast { seen, dist, second }) in rows.iter().enumerate() {
            let y = y0 + iy as f64 * pitch;
            out.rays += seen.len();
            for (k, &(ix, hit)) in seen.iter().enumerate() {
                let x = x0 + ix as f64 * pitch;
                let d2 = dist[k];
                let dir = ray_through(x, y);
                let inside = interior(ix, iy, hit.body);
                match second[k] {
                    Some(h2) if (h2.distance - d2).abs() < 1e-3 => {}
                    _ => continue,
                }
                let mix = Mix::at(window.as_deref(), iy * cols + ix);
                let (seen_at, at_edge) = mixed_hit(mixing.as_ref(), iy * cols + ix, hit, c1, dir);
                // The discontinuity filter's draw, for every edge point, before anything can skip
                // it: the stream does not depend on the noise's dropouts.
                let removed = at_edge && setup.errors.removes_at_edge(edge_rng.random::<f64>());
                let Some(delivered) = chain.measure(&seen_at, dir, hit.body.index(), mix, rng)
                else {
                    continue;
                };
                // Mixed pixels: the colour is the mean paint seen at four points scattered within a
                // band-width of the pixel on the image (blur, demosaicing and the sub-pixel offset
                // between the colour image and the triangulated point), so a point near an edge
                // can take the colour of the body across it.
                let mut sum = [0.0; 3];
                let mut n = 0.0;
                // The four points drawn first, then cast together (four rays from one camera
                // a band apart walk the hierarchy as one): the same draws in the same order.
                let draws: [(f64, f64); 4] = std::array::from_fn(|_| {
                    (
                        band * rng.random::<f64>().sqrt(),
                        std::f64::consts::TAU * rng.random::<f64>(),
                    )
                });
                let bodies = if inside || !(band > 0.0) {
                    [Some(hit.body); 4]
                } else {
                    out.rays += 4;
                    let dirs = draws.map(|(r, a)| ray_through(x + r * a.cos(), y + r * a.sin()));
                    scene
                        .cast4([c1; 4], dirs, 3.0 * wd)
                        .map(|h| h.map(|h| h.body))
                };
                for b in bodies.into_iter().flatten() {
                    let p = paint(cfg, b);
                    for k in 0..3 {
                        sum[k] += p[k];
                    }
                    n += 1.0;
                }
                if n == 0.0 {
                    sum = paint(cfg, hit.body);
                    n = 1.0;
                }
                let colour = std::array::from_fn(|k| {
                    super::noise::round(sum[k] / n + colour_noise.sample(rng)).clamp(0.0, 255.0)
                        as u8
                });
                // A removed edge point has made its draws (the colour's too), so that the main
                // stream is the same with the filter on or off.
                if removed {
                    continue;
                }
                out.points.push(delivered);
                out.colours.push(colour);
                if !keep_truth {
                    continue;
                }
                out.truth.push(PointTruth {
                    hit: hit.point,
                    normal: hit.normal,
                    body: hit.body,
                    viewpoint: c1,
                    pass: 0,
                });
            }
        }
        // Background clutter scattered through the cropped region at table depth.
        let kept: Vec<usize> = (0..cropped.len()).filter(|&i| cropped[i]).collect();
        let extra = (cfg.background_fraction.max(0.0) * out.points.len() as f64).round() as usize;
        for _ in 0..extra {
            if kept.is_empty() {
                break;
            }
            let i = kept[rng.random_range(0..kept.len())];
            let p = DVec3::new(
                x0 + ((i % cols) as f64 + rng.random_range(-0.5..0.5)) * pitch,
                y0 + ((i / cols) as f64 + rng.random_range(-0.5..0.5)) * pitch,
                wd + rng.random_range(-20.0..20.0),
            );
            out.points.push(quantise(p, cfg.resolution_mm));
            out.colours.push(cfg.colours[4]);
            if !keep_truth {
                continue;
            }
            out.truth.push(PointTruth {
                hit: f.to_base(p),
                normal: DVec3::Z,
                body: Body::Table,
                viewpoint: c1,
                pass: 0,
            });
        }
        scans.push(out);
    }
    Ok(scans)
}

fn range_noise(cfg: &WhiteLight) -> RangeNoise {
    RangeNoise::new(
        cfg.range_noise_mm,
        cfg.incidence_noise_gain,
        cfg.grazing_dropout_deg,
        cfg.outlier_fraction,
        cfg.outlier_range_mm,
    )
}

/// For the Cramér–Rao bound: each point of a scan kept with its truth, the phalanx it lies on
/// and how far off that surface the noise puts it (1σ, mm: the range noise along camera 1's
/// ray, grown with the depth squared as the triangulation grows it, on the normal, and the
/// quantisation); None for the other bodies, the background and the outliers.
pub fn white_light_point_sigmas(
    cfg: &WhiteLight,
    rig: &WhiteLightRig,
    scan: &ColourScan,
) -> Vec<Option<(crate::Phalanx, f64)>> {
    let noise = range_noise(cfg);
    scan.points
        .iter()
        .zip(&scan.truth)
        .map(|(p, t)| {
            let phalanx = *crate::Phalanx::ALL.get(t.body.index())?;
            let ray = t.hit - t.viewpoint;
            let scale = (ray.length() / cfg.working_distance_mm).powi(2);
            let measured = rig.frame.to_base(*p);
            noise
                .normal_sigma_mm(
                    t.hit,
                    ray.normalize(),
                    t.normal,
                    measured,
                    scale,
                    cfg.resolution_mm,
                )
                .map(|s| (phalanx, s))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn hit(body: Body) -> Option<Hit> {
        Some(Hit {
            point: DVec3::ZERO,
            normal: DVec3::Z,
            distance: 1.0,
            body,
        })
    }

    proptest! {
        #[test]
        fn the_crop_keeps_the_pixels_near_the_finger(
            cols in 1usize..12,
            rows in 1usize..12,
            reach in 0usize..6,
            seed in 0u64..1000,
        ) {
            use rand::{Rng, SeedableRng};
            let mut r = rand_chacha::ChaCha12Rng::seed_from_u64(seed);
            let first: Vec<Option<Hit>> = (0..cols * rows)
                .map(|_| match r.random_range(0..10) {
                    0 => hit(Body::Medial),
                    1 => hit(Body::Base),
                    2 => None,
                    _ => hit(Body::Table),
                })
                .collect();
            let kept = crop(&first, cols, rows, reach);
            for k in 0..cols * rows {
                let (c, rw) = ((k % cols) as i64, (k / cols) as i64);
                let near = (0..cols * rows).any(|j| {
                    let (cj, rj) = ((j % cols) as i64, (j / cols) as i64);
                    (cj - c).abs() <= reach as i64
                        && (rj - rw).abs() <= reach as i64
                        && first[j].is_some_and(|h| h.body != Body::Table)
                });
                prop_assert_eq!(kept[k], near, "pixel {}", k);
            }
        }
    }
}
