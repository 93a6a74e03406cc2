//! An injected as-built feature has the effect an independent calculation predicts: the points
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
use digitus::reconstruct::fit_cylinder;
use digitus::scenario::{AsBuilt, LinkMesh, Scenario};
use digitus::{Phalanx, rng};
use nalgebra::{Matrix4, Vector4};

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
