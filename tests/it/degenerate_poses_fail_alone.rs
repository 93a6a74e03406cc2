//! Degenerate input — a phalanx with too few points, collinear points, a NaN coordinate, an
//! empty colour class — fails its own pose with a typed error, never a panic, and the other
//! poses of the sweep still reconstruct (their angles are reported).

use crate::common;

use digitus::Phalanx;
use digitus::instrument::{acquire_laser, acquire_white_light};
use digitus::reconstruct::{NominalFinger, Pipeline, PoseCloud, ReconstructError, View};

fn laser_clouds() -> Vec<[Vec<[f64; 3]>; 3]> {
    let s = common::paper();
    let run = acquire_laser(&s, 1, Some(&[0, 3, 6, 9, 10])).unwrap();
    run.scans.iter().map(|scan| scan.clouds_mm()).collect()
}

fn phalanx_error(e: &ReconstructError) -> (Phalanx, &ReconstructError) {
    match e {
        ReconstructError::InPhalanx { phalanx, error } => (*phalanx, error),
        other => panic!("expected an error naming the phalanx, found {other:?}"),
    }
}

#[test]
fn a_bad_laser_pose_fails_alone() {
    let s = common::paper();
    let mut clouds = laser_clouds();
    // Pose 1: the medial cloud cut to 3 points.
    clouds[1][1].truncate(3);
    // Pose 2: a NaN in the distal cloud.
    clouds[2][2][100][0] = f64::NAN;
    // Pose 3: the proximal cloud replaced by points on one line (dense enough to pass the
    // purge).
    clouds[3][0] = (0..2000)
        .map(|i| [i as f64 * 0.01, 0.5 * i as f64 * 0.01, 3.0])
        .collect();
    let pipeline = Pipeline {
        finger: NominalFinger::from_scenario(&s),
        settings: (&s.reconstruct).into(),
        view: View::Complete,
        paints: &[],
        weighting: digitus::reconstruct::Weighting::Equal,
    };
    let poses: Vec<PoseCloud> = clouds.into_iter().map(PoseCloud::Labelled).collect();
    let sweep = pipeline.sweep(&poses);

    let e1 = sweep.poses[1].fit.as_ref().unwrap_err();
    let (p, inner) = phalanx_error(e1);
    assert_eq!(p, Phalanx::Medial);
    assert!(
        matches!(inner, ReconstructError::TooFewPoints { .. }),
        "{e1}"
    );

    let e2 = sweep.poses[2].fit.as_ref().unwrap_err();
    let (p, inner) = phalanx_error(e2);
    assert_eq!(p, Phalanx::Distal);
    assert!(
        matches!(inner, ReconstructError::NonFinite { index: 100 }),
        "{e2}"
    );

    let e3 = sweep.poses[3].fit.as_ref().unwrap_err();
    let (p, inner) = phalanx_error(e3);
    assert_eq!(p, Phalanx::Proximal);
    // Collinear points: no cylinder of the phalanx's radius passes through a line of points.
    assert_eq!(inner, &ReconstructError::Degenerate, "{e3}");
    for e in [e1, e2, e3] {
        assert!(!e.to_string().is_empty());
    }

    // Regression: a fit that ends far from the points was once returned as a success (with a
    // residual spread of 250 mm). Pose 4's medial cloud blown up to twice its size about its
    // centroid is no cylinder of the medial radius: the pose fails, naming the phalanx.
    let mut blown = poses.clone();
    if let PoseCloud::Labelled(c) = &mut blown[4] {
        let n = c[1].len() as f64;
        let m = c[1]
            .iter()
            .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]);
        let m = m.map(|x| x / n);
        for p in c[1].iter_mut() {
            *p = [0, 1, 2].map(|k| m[k] + 2.0 * (p[k] - m[k]));
        }
    }
    let e = pipeline.pose(&blown[4]).fit.unwrap_err();
    assert!(
        matches!(
            e,
            ReconstructError::PoorFit {
                phalanx: Phalanx::Medial,
                ..
            } | ReconstructError::NotConverged { .. }
        ),
        "{e}"
    );

    // Poses 0 and 4 still reconstruct, pose 0 is the reference, and their angles are there.
    let angles = sweep.angles.expect("two poses reconstructed");
    assert_eq!(angles.reference_pose, 0);
    for k in [0, 4] {
        assert!(
            sweep.poses[k].fit.is_ok(),
            "pose {k}: {:?}",
            sweep.poses[k].fit
        );
        assert!(angles.joint_deg[k].is_some());
    }
    for k in [1, 2, 3] {
        assert!(angles.joint_deg[k].is_none());
    }
    // The closed pose's distal angle is large: the good poses' angles are real.
    assert!(angles.joint_deg[4].unwrap()[2] > 60.0);
}

#[test]
fn an_empty_colour_class_fails_its_white_light_pose_alone() {
    let s = common::paper();
    let run = acquire_white_light(&s, 1, Some(&[0, 5])).unwrap();
    let paints = s.instruments.white_light.colours;
    let mut poses: Vec<PoseCloud> = run
        .scans
        .iter()
        .map(|scan| PoseCloud::Coloured {
            points: scan.points_mm(),
            colours: scan.colours.clone(),
        })
        .collect();
    // Pose 0: every distal-blue point repainted table-black.
    if let PoseCloud::Coloured { colours, .. } = &mut poses[0] {
        let blue = paints[2];
        for c in colours.iter_mut() {
            let d: i32 = (0..3).map(|k| (c[k] as i32 - blue[k] as i32).pow(2)).sum();
            if d < 60 * 60 {
                *c = paints[4];
            }
        }
    }
    let pipeline = Pipeline {
        finger: NominalFinger::from_scenario(&s),
        settings: (&s.reconstruct).into(),
        view: View::Partial,
        paints: &paints,
        weighting: digitus::reconstruct::Weighting::Equal,
    };
    let sweep = pipeline.sweep(&poses);
    assert_eq!(
        sweep.poses[0].fit,
        Err(ReconstructError::EmptyClass {
            phalanx: Phalanx::Distal
        })
    );
    assert!(sweep.poses[1].fit.is_ok());
    let angles = sweep.angles.unwrap();
    assert_eq!(
        angles.reference_pose, 1,
        "the first pose that reconstructed"
    );
    assert!(angles.joint_deg[0].is_none() && angles.joint_deg[1].is_some());
}
