//! What the physics stage hands on: the true state of the finger at each pose of one run.

use glam::DVec3;
use serde::{Serialize, Serializer};

/// A body's pose in the base frame: planar, since every hinge turns about +z.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LinkPose {
    /// Proximal hinge point of the phalanx, m.
    #[serde(serialize_with = "as_array")]
    pub hinge: DVec3,
    /// Unit vector along the phalanx axis, from its proximal hinge towards the tip.
    #[serde(serialize_with = "as_array")]
    pub axis: DVec3,
    /// Rotation of the body about +z from the open finger, rad.
    pub angle: f64,
}

/// A vector as the three numbers `[x, y, z]` (glam is built without its serde feature).
fn as_array<S: Serializer>(v: &DVec3, s: S) -> Result<S::Ok, S::Error> {
    v.to_array().serialize(s)
}

/// The settled finger at one commanded motor angle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruthPose {
    /// Commanded shaft rotation, rad.
    pub motor_commanded: f64,
    /// Shaft rotation actually reached (servo error and encoder quantisation), rad.
    pub motor_actual: f64,
    /// Relative joint angles: proximal to base, medial to proximal, distal to medial, rad.
    pub joints: [f64; 3],
    /// Absolute inclination of each phalanx axis above the horizontal (perpendicular to
    /// gravity) in the flexion plane, rad; None when gravity has no component in that plane.
    pub inclinations: Option<[f64; 3]>,
    pub links: [LinkPose; 3],
    /// Actuator tendon tension, N.
    pub tension: f64,
    /// Antagonist tendon tension, N.
    pub antagonist_tension: f64,
    /// Steps spent settling at this pose.
    pub settle_steps: u32,
    /// Whether the joint speeds fell below the tolerance before the step limit.
    pub settled: bool,
}

/// One physical sweep: one acquisition run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruthSweep {
    pub poses: Vec<TruthPose>,
    /// Whether each pose was reached closing (true) or reopening (false).
    pub closing: Vec<bool>,
}
