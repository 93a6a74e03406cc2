//! Joint angles from the fitted axes (paper §3.3: "the relative rotations between the cylinder
//! axes"), signed in the finger's plane.
//!
//! - Medial and distal: the rotation from the previous phalanx's axis to this one's.
//! - Proximal: the instrument stays in place for a whole sweep, so the proximal axis of the
//!   sweep's reference pose (the first pose that reconstructed, normally the first) is the
//!   reference; the proximal angle is the rotation from it. The base is not used, though the
//!   white-light cloud holds it: the laser clouds do not, and one reference for both keeps
//!   their angles comparable. Truth is scored the same way (relative to its own reference
//!   pose).
//! - The plane: the finger closes in one plane fixed in the instrument frame, so its normal is
//!   taken from all the sweep's axes together (the direction they least extend along), which
//!   stays defined at the straight, open pose where one pose's axes alone do not define it.
//!   Its sign makes flexion positive: the sweep's summed rotations come out ≥ 0.

use serde::Serialize;

use super::fit::FingerFit;
use super::fit::{V3, plane_normal};

/// The joint angles of a sweep's poses, degrees, proximal/medial/distal; None where the pose
/// did not reconstruct.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepAngles {
    /// Unit normal of the finger plane, instrument frame.
    pub plane_normal: [f64; 3],
    /// Index of the pose whose proximal axis is the proximal reference.
    pub reference_pose: usize,
    pub joint_deg: Vec<Option<[f64; 3]>>,
}

fn signed_deg(a: V3, b: V3, n: V3) -> f64 {
    n.dot(&a.cross(&b)).atan2(a.dot(&b)).to_degrees()
}

/// Joint angles for a sweep's fits, in sweep order; None if no pose reconstructed.
pub fn sweep_angles(fits: &[Option<&FingerFit>]) -> Option<SweepAngles> {
    let dirs: Vec<Option<[[f64; 3]; 3]>> = fits.iter().map(|f| f.map(|f| f.directions())).collect();
    sweep_angles_of(&dirs)
}

/// [`sweep_angles`] from the three axis directions (base to tip, instrument frame) of each pose
/// that has them: what an external reconstructor's `axes` are scored with.
pub fn sweep_angles_of(directions: &[Option<[[f64; 3]; 3]>]) -> Option<SweepAngles> {
    let dirs: Vec<Option<[V3; 3]>> = directions
        .iter()
        .map(|d| d.map(|d| d.map(V3::from)))
        .collect();
    let reference_pose = dirs.iter().position(Option::is_some)?;
    let all: Vec<V3> = dirs.iter().flatten().flatten().copied().collect();
    let mut n = plane_normal(&all);
    let reference = dirs[reference_pose].expect("the reference pose reconstructed")[0];
    let angles = |n: V3| -> Vec<Option<[f64; 3]>> {
        dirs.iter()
            .map(|d| {
                d.map(|d| {
                    [
                        signed_deg(reference, d[0], n),
                        signed_deg(d[0], d[1], n),
                        signed_deg(d[1], d[2], n),
                    ]
                })
            })
            .collect()
    };
    let total: f64 = angles(n).iter().flatten().flatten().sum();
    if total < 0.0 {
        n = -n;
    }
    Some(SweepAngles {
        plane_normal: n.into(),
        reference_pose,
        joint_deg: angles(n),
    })
}
