//! An instrument's reference frame: where its coordinates are measured from. Fixed for a whole
//! sweep (paper Figs. 4–5: every pose of one instrument overlaps in one frame).

use glam::{DMat3, DQuat, DVec3};
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// The rigid transform from the instrument frame to the finger's base frame, mm. The
/// instrument frame's z axis is its observation direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InstrumentFrame {
    /// Rotation taking instrument axes to base axes.
    pub rotation: DQuat,
    /// Origin of the instrument frame in the base frame, mm.
    pub origin: DVec3,
    /// `rotation` as a matrix, and its transpose (the inverse): the transforms below run once
    /// or twice per ray, and a matrix product is half the arithmetic of a quaternion's (the
    /// quaternion products were 8 % of a white-light scan).
    to_base: DMat3,
    to_instrument: DMat3,
}

impl InstrumentFrame {
    /// A frame at `origin` whose z axis is `observation` (unit, base frame) and whose x axis
    /// is as close as possible to `x_hint`.
    pub fn looking(origin: DVec3, observation: DVec3, x_hint: DVec3) -> Self {
        let z = observation.normalize();
        let mut x = (x_hint - z * x_hint.dot(z)).normalize_or_zero();
        if x.length_squared() < 0.5 {
            x = z.any_orthonormal_vector();
        }
        let y = z.cross(x);
        let m = DMat3::from_cols(x, y, z);
        InstrumentFrame::new(DQuat::from_mat3(&m).normalize(), origin)
    }

    /// The frame of `rotation` (unit) and `origin`.
    pub fn new(rotation: DQuat, origin: DVec3) -> Self {
        let to_base = DMat3::from_quat(rotation);
        InstrumentFrame {
            rotation,
            origin,
            to_base,
            to_instrument: to_base.transpose(),
        }
    }

    /// Perturbs the frame by a random rotation (1σ `deg` about a random axis) and offset (1σ
    /// `mm` per axis): where the instrument happened to be set up.
    pub fn jittered(self, deg: f64, mm: f64, rng: &mut impl Rng) -> Self {
        let (mut rotation, mut origin) = (self.rotation, self.origin);
        if deg > 0.0 {
            let n = Normal::new(0.0, 1.0).unwrap();
            let axis = DVec3::new(n.sample(rng), n.sample(rng), n.sample(rng)).normalize_or_zero();
            let angle = Normal::new(0.0, deg.to_radians()).unwrap().sample(rng);
            if axis.length_squared() > 0.5 {
                rotation = (DQuat::from_axis_angle(axis, angle) * rotation).normalize();
            }
        }
        if mm > 0.0 {
            let n = Normal::new(0.0, mm).unwrap();
            origin += DVec3::new(n.sample(rng), n.sample(rng), n.sample(rng));
        }
        InstrumentFrame::new(rotation, origin)
    }

    /// Base-frame point to instrument frame.
    pub fn to_instrument(&self, p: DVec3) -> DVec3 {
        self.to_instrument * (p - self.origin)
    }

    /// Base-frame direction to instrument frame.
    pub fn dir_to_instrument(&self, v: DVec3) -> DVec3 {
        self.to_instrument * v
    }

    /// Instrument-frame point to base frame.
    pub fn to_base(&self, p: DVec3) -> DVec3 {
        self.to_base * p + self.origin
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looking_puts_z_along_the_observation_direction_and_round_trips() {
        let f = InstrumentFrame::looking(
            DVec3::new(10.0, 20.0, 300.0),
            DVec3::new(0.0, 0.1, -1.0),
            DVec3::X,
        );
        let z_in_base = f.rotation * DVec3::Z;
        assert!((z_in_base - DVec3::new(0.0, 0.1, -1.0).normalize()).length() < 1e-12);
        let p = DVec3::new(3.0, -4.0, 5.0);
        assert!((f.to_base(f.to_instrument(p)) - p).length() < 1e-12);
    }
}
