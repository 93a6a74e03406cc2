//! An injected as-built feature has the effect an independent calculation predicts. The points
//! of the medial phalanx's palmar half moved outwards by a ramp growing from 0 at its proximal
//! pin to h at its distal one tilt its fitted axis (squared loss, nominal radius) by what the
//! linearised least-squares problem of the same cloud gives, written here from first
//! principles: to first order a point at (x, ρ cos φ, ρ sin φ) of the link frame lies
//! ρ − cos φ·(y₀ + a_y·x) − sin φ·(z₀ + a_z·x) from the axis (x, y₀ + a_y·x, z₀ + a_z·x), so
//! the fit's (y₀, z₀, a_y, a_z) is the least-squares solution of
//! [cos φ, sin φ, x·cos φ, x·sin φ]·θ = ρ − R over the points, and the axis turns towards the
//! palm by atan(a_y).

use std::sync::Arc;

use digitus::exchange::TriangleMesh;
use digitus::instrument::{Body, LinkFrame, acquire_laser, as_built_mesh};
use digitus::reconstruct::{
    NominalFinger, PhalanxClouds, ReconstructSettings, View, fit_cylinder, fit_finger,
};
use digitus::scenario::{AsBuilt, FitMethod, LinkMesh, LossKind, Scenario};
use digitus::{Phalanx, rng};
use glam::{DQuat, DVec3};
use nalgebra::{Matrix4, SMatrix, SVector, Vector4};

use crate::common;

/// ci/ideal.toml with the medial link a tessellated cylinder whose palmar half (y > 0) is moved
/// outwards by `h`·x/L, and the laser without noise or outliers.
fn ramped(h: f64) -> Scenario {
    let mut s =
        digitus::scenario::load_file(&common::root().join("scenarios/ci/ideal.toml")).unwrap();
    let mut g = s.phalanges.medial.clone();
    g.as_built = AsBuilt {
        tessellation_mm: 0.25,
        ..Default::default()
    };
    let l = g.length_mm;
    let mut m: TriangleMesh =
        as_built_mesh(Phalanx::Medial, &g, &mut rng::stream(1, "test/ramp", 0));
    for v in &mut m.vertices {
        let rho = v[1].hypot(v[2]);
        if v[1] > 0.0 && rho > 1.0 {
            let k = 1.0 + h * (v[0] / l).clamp(0.0, 1.0) / rho;
            v[1] *= k;
            v[2] *= k;
        }
    }
    s.phalanges.medial.mesh = Some(LinkMesh {
        path: "ramp.stl".into(),
        triangles: Some(Arc::new(m)),
    });
    let laser = &mut s.instruments.laser;
    laser.range_noise_mm = 0.0;
    laser.outlier_fraction = 0.0;
    s
}

/// Over every pose: the fitted medial axis's tilt towards the palm, and the linearised
/// prediction from the same points, degrees.
fn tilts(h: f64) -> Vec<(f64, f64)> {
    let s = ramped(h);
    let r = s.phalanges.medial.radius_mm;
    let run = acquire_laser(&s, 7, None).unwrap();
    let j = Phalanx::Medial.index();
    run.scans
        .iter()
        .enumerate()
        .map(|(k, scan)| {
            let link = &run.truth.poses[k].links[j];
            let frame = LinkFrame::new(link.hinge * 1e3, link.axis);
            // The medial link's own points (the truth says which), in its frame.
            let mut measured = Vec::new();
            let mut a = Matrix4::<f64>::zeros();
            let mut b = Vector4::<f64>::zeros();
            for (p, t) in scan.clouds[j].iter().zip(&scan.truth[j]) {
                if t.body != Body::Medial {
                    continue;
                }
                measured.push(frame.to_link(run.frame.to_base(*p)).to_array());
                let q = frame.to_link(t.hit);
                let rho = q.y.hypot(q.z);
                let (c, sn) = (q.y / rho, q.z / rho);
                let row = Vector4::new(c, sn, q.x * c, q.x * sn);
                a += row * row.transpose();
                b += row * (rho - r);
            }
            let theta = a
                .lu()
                .solve(&b)
                .expect("the points span the axis's freedoms");
            let predicted = theta[2].atan().to_degrees();
            let l = s.phalanges.medial.length_mm;
            let fit = fit_cylinder(&measured, r, [0.5 * l, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
            let d = fit.direction;
            let fitted = d[1].atan2(d[0]).to_degrees();
            (fitted, predicted)
        })
        .collect()
}

#[test]
fn a_palmar_ramp_tilts_the_axis_as_the_linearised_fit_predicts() {
    let flat = tilts(0.0);
    let floor = flat.iter().map(|(f, _)| f.abs()).fold(0.0, f64::max);
    let mut last = 0.0;
    for h in [0.05, 0.1, 0.2] {
        let t = tilts(h);
        let mean = t.iter().map(|(_, p)| p).sum::<f64>() / t.len() as f64;
        for (k, (fitted, predicted)) in t.iter().enumerate() {
            // The linearisation leaves terms of second order in h (measured: 0.00013°,
            // 0.00045° and 0.0019° at 0.05, 0.1 and 0.2 mm, a quarter of the tilt's 1–1.7 %).
            let tolerance = 0.02 * predicted.abs() + 1e-4;
            assert!(
                (fitted - predicted).abs() <= tolerance,
                "h = {h} mm, pose {k}: fitted {fitted:.5}°, predicted {predicted:.5}°"
            );
            assert!(
                predicted.abs() > 20.0 * floor,
                "h = {h} mm, pose {k}: {predicted}° against the flat link's {floor}°"
            );
        }
        // The tilt grows with h, in proportion.
        if last != 0.0 {
            let ratio = mean / last;
            assert!((ratio - 2.0).abs() < 0.1, "h doubled, the tilt × {ratio}");
        }
        last = mean;
        let worst = t.iter().map(|(f, p)| (f - p).abs()).fold(0.0, f64::max);
        eprintln!(
            "h = {h} mm: mean tilt {mean:.4}°, fit − prediction ≤ {worst:.5}° (flat link: ≤ {floor:.5}°)"
        );
    }
}

/// ci/ideal.toml with the medial link's pins at `offset` (mm, link frame) from its body's axis,
/// the laser without noise or outliers, and the chain fit with the squared loss.
fn pinned(offset: [f64; 2], links: &[Phalanx]) -> Scenario {
    let mut s =
        digitus::scenario::load_file(&common::root().join("scenarios/ci/ideal.toml")).unwrap();
    for &p in links {
        s.phalanges[p].pin.offset_mm = offset;
    }
    let laser = &mut s.instruments.laser;
    laser.range_noise_mm = 0.0;
    laser.outlier_fraction = 0.0;
    s.reconstruct.method = FitMethod::Chain;
    s.reconstruct.loss = LossKind::Squared;
    s
}

/// The distance of `p` from the lateral surface of the tube of radius `r` from `h` along unit
/// `d` for `l`: radial between the ends, to the nearer rim beyond them.
fn tube(p: DVec3, h: DVec3, d: DVec3, l: f64, r: f64) -> f64 {
    let s = (p - h).dot(d);
    let rho = ((p - h) - d * s).length();
    let beyond = s - s.clamp(0.0, l);
    if beyond == 0.0 {
        rho - r
    } else {
        (rho - r).hypot(beyond)
    }
}

/// A planar chain of three axes about the truth's: the base hinge moved by x[0..3], the plane
/// tilted by the small rotation (x[3], x[4], 0) about that hinge, each link's in-plane angle
/// moved by x[5 + j]; the nominal lengths.
fn chain(h0: DVec3, phi: [f64; 3], l: [f64; 3], x: &[f64; 8]) -> [(DVec3, DVec3); 3] {
    let tilt = DQuat::from_scaled_axis(DVec3::new(x[3], x[4], 0.0));
    let origin = h0 + DVec3::new(x[0], x[1], x[2]);
    let mut at = DVec3::ZERO;
    std::array::from_fn(|j| {
        let a = phi[j] + x[5 + j];
        let u = DVec3::new(a.cos(), a.sin(), 0.0);
        let axis = (origin + tilt * at, tilt * u);
        at += u * l[j];
        axis
    })
}

/// The least-squares chain of the same points, from first principles: Gauss–Newton on the tube
/// distances with central-difference derivatives, started at the truth's pin lines (the step
/// halved while it does not lower the cost). Returns the in-plane angle changes, rad.
fn least_squares_chain(
    points: &[Vec<DVec3>; 3],
    h0: DVec3,
    phi: [f64; 3],
    l: [f64; 3],
    r: [f64; 3],
) -> [f64; 3] {
    let residuals = |x: &[f64; 8]| -> Vec<f64> {
        let axes = chain(h0, phi, l, x);
        (0..3)
            .flat_map(|j| points[j].iter().map(move |p| (j, *p)))
            .map(|(j, p)| tube(p, axes[j].0, axes[j].1, l[j], r[j]))
            .collect()
    };
    let cost = |x: &[f64; 8]| residuals(x).iter().map(|e| e * e).sum::<f64>();
    let mut x = [0.0; 8];
    for _ in 0..20 {
        let e = residuals(&x);
        let columns: Vec<Vec<f64>> = (0..8)
            .map(|k| {
                let h = 1e-6;
                let (mut a, mut b) = (x, x);
                a[k] += h;
                b[k] -= h;
                residuals(&a)
                    .iter()
                    .zip(residuals(&b))
                    .map(|(p, m)| (p - m) / (2.0 * h))
                    .collect()
            })
            .collect();
        let mut jtj = SMatrix::<f64, 8, 8>::zeros();
        let mut jte = SVector::<f64, 8>::zeros();
        for a in 0..8 {
            jte[a] = columns[a].iter().zip(&e).map(|(c, e)| c * e).sum();
            for b in 0..8 {
                jtj[(a, b)] = columns[a].iter().zip(&columns[b]).map(|(p, q)| p * q).sum();
            }
        }
        let step = jtj.lu().solve(&(-jte)).expect("the chain is observed");
        let before = cost(&x);
        let mut scale = 1.0;
        loop {
            let trial: [f64; 8] = std::array::from_fn(|k| x[k] + scale * step[k]);
            if cost(&trial) <= before || scale < 1e-6 {
                x = trial;
                break;
            }
            scale *= 0.5;
        }
        if step.norm() * scale < 1e-12 {
            break;
        }
    }
    [x[5], x[6], x[7]]
}

/// Over every pose: the medial and distal joints' angles (truth, degrees) and their errors as
/// the pipeline's chain fit makes them and as the least-squares chain predicts, degrees.
fn pin_errors(offset: [f64; 2], links: &[Phalanx]) -> Vec<([f64; 2], [f64; 2], [f64; 2])> {
    let s = pinned(offset, links);
    let finger = NominalFinger::from_scenario(&s);
    let settings = ReconstructSettings::from(&s.reconstruct).fit;
    let run = acquire_laser(&s, 7, None).unwrap();
    run.scans
        .iter()
        .zip(&run.truth.poses)
        .map(|(scan, pose)| {
            // Each link's own points (the truth says which), in the base frame.
            let points: [Vec<DVec3>; 3] = std::array::from_fn(|j| {
                scan.clouds[j]
                    .iter()
                    .zip(&scan.truth[j])
                    .filter(|(_, t)| t.body == Body::phalanx(j))
                    .map(|(p, _)| run.frame.to_base(*p))
                    .collect()
            });
            let clouds = PhalanxClouds {
                clouds: points
                    .each_ref()
                    .map(|c| c.iter().map(|p| p.to_array()).collect()),
                purged: 0,
                detached: 0,
                relabelled: 0,
                other: 0,
            };
            let fit = fit_finger(
                &clouds,
                &finger,
                &settings,
                View::Complete,
                &digitus::reconstruct::Weighting::Equal,
            )
            .unwrap();
            assert_eq!(fit.diagnostics.band_points_removed, 0);
            let d = fit.directions().map(DVec3::from_array);
            let inplane = |a: DVec3, b: DVec3| a.cross(b).z.atan2(a.dot(b));
            let truth = [pose.joints[1], pose.joints[2]];
            let fitted = [
                inplane(d[0], d[1]) - truth[0],
                inplane(d[1], d[2]) - truth[1],
            ];
            let phi = pose.links.map(|k| k.axis.y.atan2(k.axis.x));
            let dphi = least_squares_chain(
                &points,
                pose.links[0].hinge * 1e3,
                phi,
                finger.length_mm,
                finger.radius_mm,
            );
            let predicted = [dphi[1] - dphi[0], dphi[2] - dphi[1]];
            (
                truth.map(f64::to_degrees),
                fitted.map(f64::to_degrees),
                predicted.map(f64::to_degrees),
            )
        })
        .collect()
}

/// Every pose's fitted joint errors (from [`pin_errors`]) are the least-squares chain's within
/// 1 % and 2e-5° (measured: within 0.0001°, 0.07 %).
fn fitted_as_the_chain_predicts(label: &str, errors: &[([f64; 2], [f64; 2], [f64; 2])]) {
    for (k, (truth, fitted, predicted)) in errors.iter().enumerate() {
        eprintln!(
            "{label}, pose {k}: joints {:.1}/{:.1}°, fitted error {:.5}/{:.5}°, predicted {:.5}/{:.5}°",
            truth[0], truth[1], fitted[0], fitted[1], predicted[0], predicted[1]
        );
        for j in 0..2 {
            assert!(
                (fitted[j] - predicted[j]).abs() <= 0.01 * predicted[j].abs() + 2e-5,
                "{label}, pose {k}, joint {j}: fitted {}°, predicted {}°",
                fitted[j],
                predicted[j]
            );
        }
    }
}

/// A pin offset leaves each body's axis parallel to its pin line, so only the chain's
/// continuity (each cylinder starts where the last ends) turns it into joint-angle errors: the
/// fit makes them what the least-squares chain of the same points makes them. Across the link
/// the mismatch at the next pin is e·cos θ of that joint, largest at the open finger and
/// falling as it closes; along the link it is e·sin θ, but against the tube's length alone,
/// which the few points at its ends locate, so it moves the joints by about a thousandth as
/// much.
#[test]
fn a_pin_offset_biases_the_joints_as_the_least_squares_chain_of_the_same_points_predicts() {
    let across = pin_errors([0.0, 0.1], &[Phalanx::Medial]);
    let along = pin_errors([0.1, 0.0], &[Phalanx::Medial]);
    let largest = |e: &[([f64; 2], [f64; 2], [f64; 2])]| {
        e.iter()
            .flat_map(|(_, f, _)| f.iter().map(|x| x.abs()))
            .fold(0.0, f64::max)
    };
    for (offset, errors) in [([0.0, 0.1], &across), ([0.1, 0.0], &along)] {
        fitted_as_the_chain_predicts(&format!("offset {offset:?} mm"), errors);
    }
    // Across: the distal joint's error falls from the open finger to the most flexed pose.
    let open = across[0].1[1];
    let (_, flexed) = across
        .iter()
        .map(|(t, f, _)| (t[1], f[1]))
        .fold((f64::MIN, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    assert!(
        open > 0.2,
        "0.1 mm across moves the open distal joint by {open}°"
    );
    assert!(
        flexed.abs() < 0.3 * open,
        "open {open}°, most flexed {flexed}°"
    );
    // Along: a thousandth of that.
    assert!(
        largest(&along) < 0.01 * largest(&across),
        "along {}°, across {}°",
        largest(&along),
        largest(&across)
    );
}

/// Every link's holes off its axis alike (a print whose bores all land e towards the palm):
/// the links' axes stay parallel to their pin lines, and two neighbours' axes, each e off its
/// own pin line, miss each other at their common pin by e·|y_i − y_(i+1)| = 2e·sin(θ/2) of that
/// joint. Zero for a straight finger, the mismatch, and so what the chain's continuity makes of
/// it, grows with the joint angle; the least-squares chain of the same points says by how much.
#[test]
fn pin_offsets_on_every_link_give_joint_errors_that_grow_with_the_joint_angle() {
    let e = 0.1;
    let errors = pin_errors([0.0, e], &Phalanx::ALL);
    fitted_as_the_chain_predicts(&format!("every link {e} mm across"), &errors);
    // The mismatch grows as 2e·sin(θ/2); its part across the neighbour, which only turning it
    // can take up (the part along it slides the tube), as e·(1 − cos θ), faster still. So each
    // joint's error at its most flexed pose exceeds its error at its least flexed by at least
    // the ratio of the mismatches (measured: 35 and 56 times, against 5.8 and 6.3).
    for j in 0..2 {
        let by_angle = |pick: fn(f64, f64) -> bool| {
            errors
                .iter()
                .map(|(t, f, _)| (t[j], f[j].abs()))
                .reduce(|a, b| if pick(b.0, a.0) { b } else { a })
                .unwrap()
        };
        let (open_angle, open) = by_angle(|a, b| a < b);
        let (flexed_angle, flexed) = by_angle(|a, b| a > b);
        let grows = (flexed_angle / 2.0).to_radians().sin() / (open_angle / 2.0).to_radians().sin();
        assert!(
            grows > 3.0,
            "joint {j}: poses from {open_angle}° to {flexed_angle}° only"
        );
        assert!(
            flexed > grows * open,
            "joint {j}: {open}° at {open_angle:.1}°, {flexed}° at {flexed_angle:.1}° (mismatch ×{grows:.1})"
        );
    }
}
