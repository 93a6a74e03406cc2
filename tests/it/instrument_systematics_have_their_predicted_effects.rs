//! The instruments' systematic errors (issue 19) do what their geometry says, each checked
//! against a prediction written here from first principles, not by the pipeline: an isotropic
//! scale error moves no joint angle; a depth-only scale error of the white light tilts each
//! axis as the linear map predicts; a bias on one inclinometer axis gives, pose by pose, the
//! angle error of asin (one axis) or atan2 (two axes); a registration error of one laser pass
//! moves only that pass's points, rigidly.

use glam::{DMat3, DVec3};

use crate::common;
use digitus::Scanner;
use digitus::instrument::{
    LaserErrors, LaserSetup, Rigid, Scene, acquire_laser, acquire_white_light, laser_frame,
    read_inclinometer, scan_laser_with,
};
use digitus::physics::{Mechanism, RunConditions, simulate_sweep};
use digitus::reconstruct::{Pipeline, PoseCloud, fit_phalanx};
use digitus::scenario::{Accelerometer, Scenario, SensingAxes};
use digitus::{Phalanx, rng};

/// ci/ideal.toml with no random error in the scanners (no noise, outliers, quantisation).
fn clean() -> Scenario {
    let mut s = digitus::scenario::load_file(&common::root().join("scenarios/ci/ideal.toml"))
        .expect("ci/ideal.toml is valid");
    for (noise, outliers, resolution) in [
        (
            &mut s.instruments.laser.range_noise_mm,
            &mut s.instruments.laser.outlier_fraction,
            &mut s.instruments.laser.resolution_mm,
        ),
        (
            &mut s.instruments.white_light.range_noise_mm,
            &mut s.instruments.white_light.outlier_fraction,
            &mut s.instruments.white_light.resolution_mm,
        ),
    ] {
        *noise = 0.0;
        *outliers = 0.0;
        *resolution = 0.0;
    }
    s.instruments.white_light.colour_noise = 0.0;
    s
}

const POSES: [usize; 3] = [0, 2, 5];

/// The laser's joint angles of `POSES`, degrees, reconstructed with the nominal sizes times
/// `size`.
fn laser_angles(s: &Scenario, size: f64) -> Vec<[f64; 3]> {
    let run = acquire_laser(s, 7, Some(&POSES)).unwrap();
    let clouds: Vec<PoseCloud> = run
        .scans
        .iter()
        .map(|scan| PoseCloud::Labelled(scan.clouds_mm()))
        .collect();
    let mut pipeline = Pipeline::for_scanner(s, Scanner::Laser);
    for j in 0..3 {
        pipeline.finger.radius_mm[j] *= size;
        pipeline.finger.length_mm[j] *= size;
    }
    let rec = pipeline.sweep(&clouds);
    rec.angles
        .expect("every pose reconstructs")
        .joint_deg
        .into_iter()
        .map(|a| a.expect("the pose reconstructed"))
        .collect()
}

#[test]
fn an_isotropic_scale_error_changes_no_joint_angle() {
    // A similarity of the cloud: the fit of a scaled cloud with the finger's nominal sizes
    // scaled alike is the scaled fit, so every angle between axes is unchanged. The nominal
    // sizes are scaled with the error, as a user would calibrate them with the same
    // instrument; on a noise-free finger both fits are exact.
    let s = clean();
    let ppm = 2000.0;
    let mut scaled = s.clone();
    scaled.instruments.laser.systematics.scale_error_ppm = ppm;
    let k = 1.0 + 1e-6 * ppm;
    // The clouds are the plain clouds scaled about the arm's origin, point by point.
    let a = acquire_laser(&s, 7, Some(&[2])).unwrap();
    let b = acquire_laser(&scaled, 7, Some(&[2])).unwrap();
    for j in 0..3 {
        assert_eq!(a.scans[0].clouds[j].len(), b.scans[0].clouds[j].len());
        for (p, q) in a.scans[0].clouds[j].iter().zip(&b.scans[0].clouds[j]) {
            assert!((*p * k - *q).length() < 1e-12 * p.length().max(1.0));
        }
    }
    let plain = laser_angles(&s, 1.0);
    let with = laser_angles(&scaled, k);
    let unscaled_fit = laser_angles(&scaled, 1.0);
    let mut moved: f64 = 0.0;
    for (p, q) in plain.iter().zip(&unscaled_fit) {
        for j in 0..3 {
            moved = moved.max((p[j] - q[j]).abs());
        }
    }
    eprintln!("the same clouds fitted with the unscaled nominal sizes: {moved:e}°");
    let mut worst: f64 = 0.0;
    for (p, q) in plain.iter().zip(&with) {
        for j in 0..3 {
            worst = worst.max((p[j] - q[j]).abs());
        }
    }
    eprintln!("isotropic scale {ppm} ppm: largest joint-angle change {worst:e}°");
    assert!(
        worst < 1e-9,
        "an isotropic scale moved a joint angle by {worst:e}°"
    );
}

/// Each phalanx of each of `POSES` as the white light's pipeline splits it: the split cloud
/// (rig frame, mm) and the cylinder fitted to it alone (its direction, a point on its axis,
/// the points it kept), with the finger fit's directions.
struct Phalanges {
    clouds: [Vec<DVec3>; 3],
    fits: [(DVec3, DVec3, Vec<bool>); 3],
    finger: [DVec3; 3],
}

fn white_light_phalanges(s: &Scenario) -> Vec<Phalanges> {
    let run = acquire_white_light(s, 7, Some(&POSES)).unwrap();
    let pipeline = Pipeline::for_scanner(s, Scanner::WhiteLight);
    run.scans
        .iter()
        .map(|scan| {
            let cloud = PoseCloud::Coloured {
                points: scan.points_mm(),
                colours: scan.colours.clone(),
            };
            let split = pipeline.split(&cloud).expect("the cloud splits");
            let fits = std::array::from_fn(|j| {
                let r = pipeline.finger.radius_mm[j];
                let (fit, kept) = fit_phalanx(&split.clouds[j], r, 2.0 * r / std::f64::consts::PI)
                    .expect("the phalanx fits");
                (
                    DVec3::from_array(fit.direction),
                    DVec3::from_array(fit.point),
                    kept,
                )
            });
            Phalanges {
                clouds: split
                    .clouds
                    .each_ref()
                    .map(|c| c.iter().map(|p| DVec3::from_array(*p)).collect()),
                fits,
                finger: pipeline
                    .pose(&cloud)
                    .fit
                    .expect("the pose reconstructs")
                    .directions()
                    .map(DVec3::from_array),
            }
        })
        .collect()
}

/// The first-order change of a least-squares cylinder of fixed radius (direction `d`, axis
/// through `c`) when each of `points` moves by `moved(p) − p`: the residual of a point is its
/// distance to the axis minus the radius; with the axis moved by a in the plane normal to d
/// and turned by b (d → d + b₁e₁ + b₂e₂), its gradient is −n·eₖ for aₖ and −t·n·eₖ for bₖ (n
/// the point's radial unit vector, t its position along the axis); a point's move δp changes
/// its residual by n·δp. The Gauss–Newton step −(JᵀJ)⁻¹Jᵀδr is the change; the new
/// direction is returned.
fn linearised_direction(
    points: &[DVec3],
    d: DVec3,
    c: DVec3,
    moved: impl Fn(DVec3) -> DVec3,
) -> DVec3 {
    let e1 = d.any_orthonormal_vector();
    let e2 = d.cross(e1);
    let mut jtj = nalgebra::Matrix4::<f64>::zeros();
    let mut jtr = nalgebra::Vector4::<f64>::zeros();
    for &p in points {
        let v = p - c;
        let t = v.dot(d);
        let n = (v - d * t).normalize();
        let row = nalgebra::Vector4::new(-n.dot(e1), -n.dot(e2), -t * n.dot(e1), -t * n.dot(e2));
        jtj += row * row.transpose();
        jtr += row * n.dot(moved(p) - p);
    }
    let step = -jtj.lu().solve(&jtr).expect("the cylinder is determined");
    (d + e1 * step[2] + e2 * step[3]).normalize()
}

fn angle_deg(a: DVec3, b: DVec3) -> f64 {
    a.normalize()
        .dot(b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn a_depth_scale_error_tilts_the_white_light_axes_as_the_view_geometry_predicts() {
    // z → (1 + s)·z in the rig frame. The view's geometry: each point moves by s·z along the
    // depth axis, and the fixed-radius cylinder fitted to the phalanx's points answers as the
    // linearised least-squares calculation over the same points says (the stretch turns each
    // direction d into diag(1, 1, 1 + s)·d, and it also stretches each visible arc in depth,
    // which a fit of the nominal radius turns into a further tilt where the arc's extent
    // changes along the phalanx). Each phalanx is fitted on its own: the finger fit adds the
    // chain's response (its nominal lengths and hinges), printed beside.
    let s = clean();
    let k = 1e-6 * 1000.0;
    let mut scaled = s.clone();
    scaled
        .instruments
        .white_light
        .systematics
        .depth_scale_error_ppm = 1000.0;
    let map = DMat3::from_diagonal(DVec3::new(1.0, 1.0, 1.0 + k));
    let plain = white_light_phalanges(&s);
    let with = white_light_phalanges(&scaled);
    let (mut worst, mut tested) = (0.0f64, 0);
    for (p, q) in plain.iter().zip(&with) {
        for j in 0..3 {
            let (d, c, kept) = &p.fits[j];
            let points: Vec<DVec3> = p.clouds[j]
                .iter()
                .zip(kept)
                .filter(|(_, k)| **k)
                .map(|(p, _)| *p)
                .collect();
            let predicted = linearised_direction(&points, *d, *c, |p| map * p);
            let fitted = q.fits[j].0;
            let tilt = angle_deg(*d, predicted);
            let miss = angle_deg(fitted, predicted);
            eprintln!(
                "phalanx {j}: predicted tilt {tilt:.5}° (the direction map alone {:.5}°), fit off the prediction by {miss:.2e}°, the finger fit off the map by {:.2e}°",
                angle_deg(*d, map * *d),
                angle_deg(q.finger[j], map * p.finger[j]),
            );
            if tilt > 0.002 {
                worst = worst.max(miss / tilt);
                tested += 1;
            }
        }
    }
    assert!(tested >= 4, "only {tested} axes tilt enough to test");
    // Measured: within 1.2 % of the tilt (the robust loss's weights and the second order).
    assert!(
        worst < 0.03,
        "a fitted axis misses its predicted tilt by {:.1} % of it",
        100.0 * worst
    );
}

/// The inclinometer of `s` as an accelerometer of `axes` with only a zero-g bias (1 mg, 1σ
/// per axis): every other error off.
fn biased_inclinometer(mut s: Scenario, axes: SensingAxes) -> Scenario {
    let c = &mut s.instruments.inclinometer;
    c.noise_deg = 0.0;
    c.bias_deg = 0.0;
    c.misalignment_deg = 0.0;
    c.resolution_deg = 0.0;
    c.accelerometer = Accelerometer {
        axes,
        bias_mg: 1.0,
        ..Accelerometer::default()
    };
    s
}

#[test]
fn a_bias_on_an_inclinometer_axis_gives_the_error_its_axis_geometry_predicts() {
    // One axis, θ = asin(a_x/g): a bias b (in g) gives δθ = b/cos θ to first order; two axes,
    // θ = atan2(a_x, a_y): δθ = b_x·cos θ − b_y·sin θ. Both with a remainder of order b²
    // (bounded here by 2b²/cos³θ, and 2b² for atan2), pose by pose on each mounting's sweep.
    let s = clean();
    let mut checked = 0;
    for axes in [SensingAxes::One, SensingAxes::Two] {
        let sc = biased_inclinometer(s.clone(), axes);
        for p in Phalanx::ALL {
            let run = read_inclinometer(&sc, 11, p).unwrap();
            let unit = run.accelerometer.expect("the accelerometer is modelled");
            let [bx, by] = unit.bias_g;
            assert!(bx != 0.0 && by != 0.0);
            for (pose, reading) in run.sweep.poses.iter().zip(&run.readings_deg) {
                let theta = pose.inclinations.unwrap()[p.index()];
                let read = reading.unwrap().to_radians();
                let (predicted, remainder) = match axes {
                    SensingAxes::One => {
                        if theta.cos() < 0.25 {
                            continue;
                        }
                        (bx / theta.cos(), 2.0 * bx * bx / theta.cos().powi(3))
                    }
                    _ => (
                        bx * theta.cos() - by * theta.sin(),
                        2.0 * (bx * bx + by * by),
                    ),
                };
                let error = read - theta;
                assert!(
                    (error - predicted).abs() <= remainder + 1e-12,
                    "{axes:?} axes, {p} at θ = {:.2}°: error {:.6}° against {:.6}° predicted",
                    theta.to_degrees(),
                    error.to_degrees(),
                    predicted.to_degrees()
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 24, "only {checked} readings checked");
}

#[test]
fn a_registration_error_of_one_laser_pass_moves_only_that_pass_rigidly() {
    // Each pass's points move by that pass's own draw, about the pass's head: the moved
    // points of a pass are one rigid motion of its plain points, the rotation the one drawn
    // for that pass, and the passes move differently.
    let s = clean();
    let m = Mechanism::from_scenario(&s);
    let cfg = &s.instruments.laser;
    let frame = laser_frame(&s, 3);
    let sweep = simulate_sweep(&s, &RunConditions::draw(&s, 3, "laser")).unwrap();
    let pose = 4;
    let scene = Scene::new(&m, &sweep.poses[pose], Some(s.instruments.table.offset_mm));
    let scan = |errors: &LaserErrors| {
        let setup = LaserSetup {
            frame: &frame,
            errors,
            pose,
        };
        let mut r = rng::stream(3, "test/registration", 0);
        scan_laser_with(cfg, &scene, setup, &mut r).unwrap()
    };
    let plain = scan(&LaserErrors::none());
    let mut terms = cfg.systematics.clone();
    terms.registration_mm = 0.05;
    terms.registration_deg = 0.05;
    let errors = LaserErrors::draw(&terms, 3);
    let moved = scan(&errors);
    let passes = 3 * cfg.passes as usize;
    let drawn = errors.registrations(pose, passes);
    let mut rotations: Vec<DMat3> = Vec::new();
    for k in 0..passes {
        let j = k / cfg.passes as usize;
        let pairs: Vec<(DVec3, DVec3)> = plain.truth[j]
            .iter()
            .zip(plain.clouds[j].iter().zip(&moved.clouds[j]))
            .filter(|(t, _)| t.pass as usize == k)
            .map(|(_, (a, b))| (frame.to_base(*a), frame.to_base(*b)))
            .collect();
        assert!(pairs.len() > 100, "pass {k}: {} points", pairs.len());
        let motion = kabsch(&pairs);
        let worst = pairs
            .iter()
            .map(|(a, b)| (motion.apply(*a) - *b).length())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "pass {k}: not one rigid motion ({worst:e} mm off)"
        );
        let off = (motion.m - drawn[k].m)
            .to_cols_array()
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        assert!(
            off < 1e-9,
            "pass {k}: its rotation is not the one drawn for it ({off:e})"
        );
        rotations.push(motion.m);
    }
    for k in 1..passes {
        assert!(
            (rotations[k] - rotations[0])
                .to_cols_array()
                .iter()
                .any(|v| v.abs() > 1e-6)
        );
    }
}

/// The rigid motion taking each pair's first point to its second, least squares (Kabsch).
fn kabsch(pairs: &[(DVec3, DVec3)]) -> Rigid {
    let n = pairs.len() as f64;
    let ca = pairs.iter().map(|p| p.0).sum::<DVec3>() / n;
    let cb = pairs.iter().map(|p| p.1).sum::<DVec3>() / n;
    let mut h = nalgebra::Matrix3::<f64>::zeros();
    for (a, b) in pairs {
        let (a, b) = (*a - ca, *b - cb);
        h += nalgebra::Vector3::new(b.x, b.y, b.z)
            * nalgebra::Vector3::new(a.x, a.y, a.z).transpose();
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let mut d = nalgebra::Matrix3::<f64>::identity();
    d[(2, 2)] = (u * vt).determinant().signum();
    let r = u * d * vt;
    let m = DMat3::from_cols_array(&[
        r[(0, 0)],
        r[(1, 0)],
        r[(2, 0)],
        r[(0, 1)],
        r[(1, 1)],
        r[(2, 1)],
        r[(0, 2)],
        r[(1, 2)],
        r[(2, 2)],
    ]);
    Rigid { m, t: cb - m * ca }
}

/// The white light's delivered points against their truth: each one's displacement along
/// camera 1's ray (mm, positive away from the camera), the truth, and the pose's links.
fn white_light_displacements(
    s: &Scenario,
    pose: usize,
) -> Vec<(f64, digitus::instrument::PointTruth)> {
    let run = acquire_white_light(s, 7, Some(&[pose])).unwrap();
    let scan = &run.scans[0];
    scan.points
        .iter()
        .zip(&scan.truth)
        .map(|(p, t)| {
            let dir = (t.hit - t.viewpoint).normalize();
            ((run.rig.frame.to_base(*p) - t.hit).dot(dir), *t)
        })
        .collect()
}

#[test]
fn mixed_depths_bias_a_cylinder_by_its_curvature_over_the_window() {
    // A window-based matcher delivers the mean depth over its window. Camera 1's ray makes
    // an angle γ with the plane normal to a cylinder's axis (radius R), and meets the
    // surface β round its cross-section from the point seen square-on (−n·ray = cos γ·cos β).
    // Along the axis the depth is linear; across it, in the image's direction u normal to
    // the axis, the cut is an ellipse whose depth has second derivative 1/(R·cos γ·cos³β).
    // The grid samples u = p·(kx·cos ψ + ky·sin ψ), p the grid pitch on the surface and ψ
    // the axis's angle in the image, so over a square window of (2h + 1)² equal weights the
    // mean of u² is p²·h(h + 1)/3 whatever ψ (the cross term cancels; the linear term
    // cancels by symmetry), and the point moves away from the camera by
    // p²·h(h + 1)/(6R·cos γ·cos³β).
    let mut s = clean();
    let w = &mut s.instruments.white_light;
    let h = 2usize;
    let step = w.pixel_step as f64;
    w.systematics.mixed_depth_window_px = (2 * h + 1) as f64 * step;
    w.systematics.depth_edge_mm = 1000.0; // no depth edge: the mixing alone
    let (wd, pitch) = (
        w.working_distance_mm,
        w.field_of_view_mm / w.pixels[0] as f64 * step,
    );
    let plain = white_light_displacements(&clean(), 2);
    assert!(
        plain.iter().all(|(d, _)| d.abs() < 1e-9),
        "the clean scan is exact"
    );
    let m = Mechanism::from_scenario(&s);
    let sweep = simulate_sweep(&s, &RunConditions::draw(&s, 7, "white_light")).unwrap();
    let links = sweep.poses[2].links;
    let (mut measured, mut predicted, mut n) = (0.0, 0.0, 0usize);
    for (d, t) in white_light_displacements(&s, 2) {
        let Some(&p) = Phalanx::ALL.get(t.body.index()) else {
            continue;
        };
        let ray = t.hit - t.viewpoint;
        let link = links[p.index()];
        let cos_gamma = (1.0 - link.axis.dot(ray.normalize()).powi(2)).sqrt();
        let cos_beta = -t.normal.dot(ray.normalize()) / cos_gamma;
        // Near the point seen square-on and along the middle of the phalanx, where the
        // window sees nothing but its cylinder.
        let along = (t.hit - link.hinge * 1e3).dot(link.axis) / (m.lengths[p.index()] * 1e3);
        if cos_beta < 0.99 || !(0.25..0.75).contains(&along) {
            continue;
        }
        let r = s.phalanges.get(p).radius_mm;
        let p_surface = pitch * ray.length() / wd;
        measured += d;
        predicted +=
            p_surface * p_surface * (h * (h + 1)) as f64 / (6.0 * r * cos_gamma * cos_beta.powi(3));
        n += 1;
    }
    assert!(n > 50, "only {n} points seen square-on");
    let (measured, predicted) = (measured / n as f64, predicted / n as f64);
    eprintln!("curvature bias over {n} points: {measured:.5} mm, predicted {predicted:.5} mm");
    assert!(
        (measured - predicted).abs() < 0.02 * predicted,
        "mean bias {measured:.5} mm against {predicted:.5} mm predicted"
    );
}

#[test]
fn flying_points_lie_between_the_surfaces_of_a_depth_edge_and_the_filter_removes_its_share() {
    // A mixed depth is a weighted mean of the window's depths, so no point moves by more than
    // the farthest depth in its window. An 18-pixel window at ci/ideal.toml's pixel step of
    // 6 holds the 3 × 3 samples about the point (the box reaches ±9 px; the next samples
    // stand for pixels 9–15 px out, outside it), each at most two neighbour steps from the
    // centre: with every edge point (a neighbour step above the threshold t) removed, none
    // moves by more than 2t. With none removed, the silhouettes against the table (40 mm
    // behind) deliver flying points far off every surface. Each edge point is removed by its
    // own draw: of E edge points, a filter of share f removes Binomial(E, f) of them.
    let mut s = clean();
    let sys = &mut s.instruments.white_light.systematics;
    sys.mixed_depth_window_px = 18.0;
    sys.depth_edge_mm = 1.0;
    let with = |removed: f64| {
        let mut s = s.clone();
        s.instruments
            .white_light
            .systematics
            .depth_edge_removed_fraction = removed;
        white_light_displacements(&s, 4)
    };
    let (kept, none, half) = (with(0.0), with(1.0), with(0.5));
    let far = |v: &[(f64, digitus::instrument::PointTruth)]| {
        v.iter().filter(|(d, _)| d.abs() > 2.0 + 1e-9).count()
    };
    assert_eq!(far(&none), 0, "with the filter removing every edge point");
    assert!(far(&kept) > 20, "only {} flying points", far(&kept));
    let edge = (kept.len() - none.len()) as f64;
    let removed = (kept.len() - half.len()) as f64;
    let sd = (edge * 0.25).sqrt();
    eprintln!("{edge} edge points, half filter removed {removed}");
    assert!(edge > 100.0);
    assert!(
        (removed - 0.5 * edge).abs() < 4.0 * sd,
        "removed {removed} of {edge}"
    );
}

#[test]
fn a_stripe_across_an_edge_reads_the_centroid_a_brute_force_stripe_predicts() {
    // The laser stripe is a box of width w across the line; the camera reads a part of the
    // stripe at range r and offset x across the line at r + x·cot α, and the return is the
    // reflectance-weighted centroid of the peak; two parts on surfaces whose ranges differ
    // by more than the stripe's reading width w·cot α are two peaks, and the stronger is
    // returned alone (the model's stated rule). Here the stripe is integrated by brute force:
    // 2000 parallel rays across each return's stripe, each read at its own range and offset,
    // weighted by its paint's reflectance (nothing where it misses) — against the scan's
    // model, which finds one edge by bisection and reads each part's range at its middle.
    // Where the stripe crosses one edge the two agree to the brute force's resolution and
    // the curvature of a part's range (measured here); where it stays on its own body the return does not
    // move (a fold within one body, such as a flat end meeting the cylinder, is no edge in
    // the model).
    let mut s = clean();
    let sys = &mut s.instruments.laser.systematics;
    sys.stripe_width_mm = 0.3;
    sys.triangulation_angle_deg = 30.0;
    sys.paint_reflectance = [1.0, 0.3, 0.6, 0.8, 0.2];
    let (refl, half) = (sys.paint_reflectance, 0.5 * sys.stripe_width_mm);
    let cot = 1.0 / 30f64.to_radians().tan();
    let m = Mechanism::from_scenario(&s);
    let cfg = &s.instruments.laser;
    let frame = laser_frame(&s, 3);
    let sweep = simulate_sweep(&s, &RunConditions::draw(&s, 3, "laser")).unwrap();
    let pose = 3;
    let scene = Scene::new(&m, &sweep.poses[pose], Some(s.instruments.table.offset_mm));
    let scan = |errors: &LaserErrors| {
        let setup = LaserSetup {
            frame: &frame,
            errors,
            pose,
        };
        let mut r = rng::stream(3, "test/stripe", 0);
        scan_laser_with(cfg, &scene, setup, &mut r).unwrap()
    };
    let plain = scan(&LaserErrors::none());
    let edged = scan(&LaserErrors::draw(&cfg.systematics, 3));
    let (mut crossed, mut untouched, mut worst) = (0usize, 0usize, 0.0f64);
    let k = 2000;
    for j in 0..3 {
        let a = scene.axes[j].direction();
        assert_eq!(plain.clouds[j].len(), edged.clouds[j].len());
        for ((p0, p1), t) in plain.clouds[j]
            .iter()
            .zip(&edged.clouds[j])
            .zip(&plain.truth[j])
        {
            // The pass's own direction, as the head casts it (not re-derived from the hit,
            // whose rounding can move a grazing ray across the table's reach).
            let n = (t.viewpoint - t.hit).normalize();
            let dir = -n;
            let measured = (frame.to_base(*p1) - frame.to_base(*p0)).dot(dir);
            let r0 = (t.hit - t.viewpoint).length();
            // The stripe's parts: runs of samples on one body (or none).
            let mut parts: Vec<(Option<usize>, f64, f64, f64)> = Vec::new(); // body, ΣR, ΣR·reading, Σrange
            let mut counts: Vec<usize> = Vec::new();
            let mut ranges: Vec<f64> = Vec::with_capacity(k);
            for i in 0..k {
                let x = -half + (i as f64 + 0.5) * 2.0 * half / k as f64;
                let h = scene.cast(t.viewpoint + a * x, dir, 2.0 * cfg.standoff_mm);
                let body = h.map(|h| h.body.index());
                if parts.last().is_none_or(|p| p.0 != body) {
                    parts.push((body, 0.0, 0.0, 0.0));
                    counts.push(0);
                }
                let p = parts.last_mut().unwrap();
                *counts.last_mut().unwrap() += 1;
                ranges.push(h.map_or(f64::NAN, |h| h.distance));
                if let Some(h) = h {
                    let r = refl[h.body.index()];
                    p.1 += r;
                    p.2 += r * (h.distance + x * cot);
                    p.3 += h.distance;
                }
            }
            match parts.len() {
                1 => {
                    assert!(
                        measured.abs() < 1e-12,
                        "cloud {j}: a return off every edge moved {measured:e} mm"
                    );
                    untouched += 1;
                }
                2 => {
                    let range = |i: usize| parts[i].3 / counts[i] as f64;
                    let reading = |i: usize| parts[i].2 / parts[i].1;
                    let (own, other) = if parts[0].0 == Some(t.body.index()) {
                        (0, 1)
                    } else {
                        (1, 0)
                    };
                    let predicted = if parts[other].0.is_none() {
                        reading(own)
                    } else if (range(other) - range(own)).abs() > 2.0 * half * cot {
                        if parts[other].1 > parts[own].1 {
                            reading(other)
                        } else {
                            reading(own)
                        }
                    } else {
                        (parts[0].2 + parts[1].2) / (parts[0].1 + parts[1].1)
                    } - r0;
                    // The brute force's resolution: one sample of 2000 on the wrong side of
                    // the edge moves the centroid by at most its share of the offset and of a
                    // range step of a few millimetres.
                    let resolution = 2.0 / k as f64 * (cot * half + 5.0);
                    // The model reads each part's range at its middle: exact for a linear
                    // profile, off by the part's mean minus its middle where the profile
                    // curves (a surface seen near grazing).
                    let first = [0, counts[0]];
                    let curvature: f64 = (0..2)
                        .filter(|&i| parts[i].0.is_some())
                        .map(|i| (range(i) - ranges[first[i] + counts[i] / 2]).abs())
                        .sum();
                    let off = (measured - predicted).abs();
                    assert!(
                        off < resolution + curvature,
                        "cloud {j}: edge error {measured:.5} mm, the brute-force stripe {predicted:.5} mm"
                    );
                    worst = worst.max(off);
                    crossed += 1;
                }
                _ => {}
            }
        }
    }
    eprintln!(
        "stripe edges: {crossed} returns across one edge (worst disagreement {worst:.2e} mm), {untouched} on their own body"
    );
    assert!(crossed > 20, "only {crossed} returns across an edge");
}
