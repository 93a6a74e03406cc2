//! Geometric invariants of the whole reconstruction (proptest), on analytic fingers (points on
//! the three cylinders' lateral surfaces, no simulation): a noiseless finger's joint angles
//! come back within 1e-6°, in both formulations; a rigid motion of the clouds and a shuffle of
//! the points leave the angles unchanged.

use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

use digitus::reconstruct::{NominalFinger, Pipeline, PoseCloud, View};
use digitus::scenario::{FitMethod, Reconstruction};

const FINGER: NominalFinger = NominalFinger {
    radius_mm: [9.0, 8.0, 7.0],
    length_mm: [45.0, 28.0, 24.0],
};

/// Points every ~0.8 mm on the lateral surface of each phalanx of a planar finger with the
/// given absolute proximal angle and relative medial and distal angles (degrees), in the
/// finger's own frame (plane z = 0).
fn finger_cloud(angles_deg: [f64; 3]) -> [Vec<[f64; 3]>; 3] {
    let mut hinge = Vector3::zeros();
    let mut phi = 0.0f64;
    std::array::from_fn(|j| {
        phi += angles_deg[j].to_radians();
        let d = Vector3::new(phi.cos(), phi.sin(), 0.0);
        let (e1, e2) = (Vector3::new(-phi.sin(), phi.cos(), 0.0), Vector3::z());
        let (r, l) = (FINGER.radius_mm[j], FINGER.length_mm[j]);
        let around = (std::f64::consts::TAU * r / 0.8).ceil() as usize;
        let along = (l / 0.8).ceil() as usize;
        let mut pts = Vec::with_capacity(around * along);
        for a in 0..along {
            // Stay clear of the two end circles (no points beyond the hinges).
            let t = (a as f64 + 0.5) / along as f64 * l;
            for k in 0..around {
                let th = k as f64 / around as f64 * std::f64::consts::TAU;
                let p = hinge + d * t + (e1 * th.cos() + e2 * th.sin()) * r;
                pts.push([p.x, p.y, p.z]);
            }
        }
        hinge += d * l;
        pts
    })
}

fn settings(method: FitMethod) -> Reconstruction {
    Reconstruction {
        method,
        purge_radius_mm: 1.5,
        ..Reconstruction::default()
    }
}

/// Joint angles of a two-pose sweep (reference pose, then the pose), degrees.
fn angles(clouds: [[Vec<[f64; 3]>; 3]; 2], method: FitMethod) -> [f64; 3] {
    let s = settings(method);
    let pipeline = Pipeline {
        finger: FINGER,
        settings: (&s).into(),
        view: View::Complete,
        paints: &[],
        weighting: digitus::reconstruct::Weighting::Equal,
    };
    let poses = clouds.map(PoseCloud::Labelled);
    let sweep = pipeline.sweep(&poses);
    for p in &sweep.poses {
        p.fit.as_ref().expect("the pose reconstructs");
    }
    sweep.angles.unwrap().joint_deg[1].unwrap()
}

fn moved(c: &[Vec<[f64; 3]>; 3], rot: &Rotation3<f64>, shift: Vector3<f64>) -> [Vec<[f64; 3]>; 3] {
    c.clone().map(|pts| {
        pts.iter()
            .map(|p| {
                let q = rot * Vector3::from(*p) + shift;
                [q.x, q.y, q.z]
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, .. ProptestConfig::default() })]

    #[test]
    fn a_noiseless_finger_is_recovered_within_a_microdegree(
        p0 in 0.0f64..20.0,
        p in 5.0f64..60.0,
        m in 5.0f64..90.0,
        d in 5.0f64..98.0,
        chain in any::<bool>(),
    ) {
        let method = if chain { FitMethod::Chain } else { FitMethod::Paper };
        let got = angles([finger_cloud([p0, 10.0, 10.0]), finger_cloud([p0 + p, m, d])], method);
        for (g, t) in got.iter().zip([p, m, d]) {
            prop_assert!((g - t).abs() < 1e-6, "{method:?}: {got:?} against {:?}", [p, m, d]);
        }
    }

    #[test]
    fn angles_do_not_change_under_a_rigid_motion_or_a_shuffle(
        p in 5.0f64..60.0,
        m in 5.0f64..90.0,
        d in 5.0f64..98.0,
        axis in prop::array::uniform3(-1.0f64..1.0),
        turn in -3.1f64..3.1,
        shift in prop::array::uniform3(-300.0f64..300.0),
        seed in any::<u64>(),
    ) {
        let open = finger_cloud([0.0, 12.0, 12.0]);
        let closed = finger_cloud([p, m, d]);
        let base = angles([open.clone(), closed.clone()], FitMethod::Paper);
        let axis = Vector3::from(axis);
        prop_assume!(axis.norm() > 0.1);
        let rot = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), turn);
        let shift = Vector3::from(shift);
        let after = angles([moved(&open, &rot, shift), moved(&closed, &rot, shift)], FitMethod::Paper);
        for (a, b) in base.iter().zip(after) {
            prop_assert!((a - b).abs() < 1e-6, "rigid motion: {base:?} → {after:?}");
        }
        // A shuffle of each cloud (a fixed permutation drawn from the seed).
        use rand::seq::SliceRandom;
        let mut r = digitus::rng::stream(seed, "test/shuffle", 0);
        let shuffle = |c: &[Vec<[f64; 3]>; 3], r: &mut rand_chacha::ChaCha12Rng| {
            c.clone().map(|mut pts| { pts.shuffle(r); pts })
        };
        let (o, c) = (shuffle(&open, &mut r), shuffle(&closed, &mut r));
        let shuffled = angles([o, c], FitMethod::Paper);
        for (a, b) in base.iter().zip(shuffled) {
            prop_assert!((a - b).abs() < 1e-6, "shuffle: {base:?} → {shuffled:?}");
        }
    }
}
