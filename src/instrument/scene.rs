//! The posed finger as the instruments see it: the three phalanx cylinders and the base (the
//! mechanism's lengths and radii, placed at the link poses the physics stage left) and the
//! table as a plane. Rays are tested against the five shapes directly: with so few shapes a BVH would
//! only add work.
//!
//! The ray–cylinder test is written out analytically rather than calling parry's
//! `cast_ray_and_get_normal`: measured on this machine, parry's general cylinder cast gave
//! 0.27 M rays/s through a laser scan, far from the 2 M rays/s per core the scans need; the
//! closed form (a quadratic for the side, two planes for the caps) is checked against parry
//! on random rays in the tests below.

use rapier3d_f64::glamx::DVec3;
#[cfg(test)]
use rapier3d_f64::{glamx::DQuat, math::Pose};

use crate::physics::{Mechanism, TruthPose};

/// What a ray hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Body {
    Proximal,
    Medial,
    Distal,
    Base,
    Table,
}

impl Body {
    pub const PHALANGES: [Body; 3] = [Body::Proximal, Body::Medial, Body::Distal];

    /// 0, 1, 2 for the phalanges, 3 base, 4 table.
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn phalanx(i: usize) -> Body {
        Body::PHALANGES[i]
    }
}

/// A ray's first hit, base frame, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub point: DVec3,
    /// Outward surface normal (unit).
    pub normal: DVec3,
    /// Distance along the (unit) ray direction.
    pub distance: f64,
    pub body: Body,
}

/// One phalanx as a cylinder, base frame, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhalanxAxis {
    /// Proximal hinge point and distal end (the next hinge, or the fingertip).
    pub start: DVec3,
    pub end: DVec3,
    pub radius: f64,
}

impl PhalanxAxis {
    pub fn direction(&self) -> DVec3 {
        (self.end - self.start).normalize()
    }
    pub fn length(&self) -> f64 {
        (self.end - self.start).length()
    }
}

/// A capped cylinder: centre, unit axis, half-length, radius.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Capped {
    centre: DVec3,
    axis: DVec3,
    half: f64,
    radius: f64,
    /// Squared radius of the bounding sphere about `centre`.
    bound2: f64,
}

impl Capped {
    fn new(start: DVec3, end: DVec3, radius: f64) -> Capped {
        let d = end - start;
        let half = 0.5 * d.length();
        Capped {
            centre: 0.5 * (start + end),
            axis: d.normalize(),
            half,
            radius,
            bound2: half * half + radius * radius,
        }
    }

    /// Entry distance and outward normal of a ray starting outside the cylinder.
    fn cast(&self, o: DVec3, d: DVec3, max: f64) -> Option<(f64, DVec3)> {
        let rel = o - self.centre;
        // A ray that misses the bounding sphere, or meets it beyond `max`, misses the cylinder:
        // most rays of a scan pass the other bodies, and this test is a third of the full one.
        let b = rel.dot(d);
        let c = rel.length_squared() - self.bound2;
        if c > 0.0 && (b > 0.0 || b * b < c || -b - (b * b - c).sqrt() > max) {
            return None;
        }
        let oa = rel.dot(self.axis);
        let da = d.dot(self.axis);
        let op = rel - self.axis * oa;
        let dp = d - self.axis * da;
        let r2 = self.radius * self.radius;
        let mut best: Option<(f64, DVec3)> = None;
        // Side: |op + t·dp|² = r².
        let a = dp.length_squared();
        if a > 1e-18 {
            let b = op.dot(dp);
            let c = op.length_squared() - r2;
            let disc = b * b - a * c;
            if disc >= 0.0 {
                let t = (-b - disc.sqrt()) / a;
                if t >= 0.0 && t <= max && (oa + t * da).abs() <= self.half {
                    best = Some((t, (op + dp * t) / self.radius));
                }
            }
        }
        // Caps.
        if da.abs() > 1e-18 {
            for sign in [1.0, -1.0] {
                let t = (sign * self.half - oa) / da;
                if t >= 0.0
                    && t <= max
                    && best.is_none_or(|(bt, _)| t < bt)
                    && (op + dp * t).length_squared() <= r2
                {
                    best = Some((t, self.axis * sign));
                }
            }
        }
        best
    }

    fn contains(&self, p: DVec3) -> bool {
        let rel = p - self.centre;
        let a = rel.dot(self.axis);
        a.abs() <= self.half && (rel - self.axis * a).length_squared() <= self.radius * self.radius
    }
}

pub struct Scene {
    shapes: Vec<(Body, Capped)>,
    /// The table plane z = −offset, facing +z.
    table_z: Option<f64>,
    pub axes: [PhalanxAxis; 3],
    /// The base, from its far end to the proximal hinge.
    pub base_axis: PhalanxAxis,
}

/// The parry pose of a cylinder (local y axis) from `start` to `end`: for the tests that check
/// the analytic cast against parry.
#[cfg(test)]
fn cylinder_pose(start: DVec3, end: DVec3) -> Pose {
    let axis = (end - start).normalize();
    Pose::from_parts(
        0.5 * (start + end),
        DQuat::from_rotation_arc(DVec3::Y, axis),
    )
}

impl Scene {
    /// The finger of `mech` at `pose`, with the table plane `table_offset_mm` behind the
    /// flexion plane (at z = −offset in the base frame, facing +z); no table if `None`.
    pub fn new(mech: &Mechanism, pose: &TruthPose, table_offset_mm: Option<f64>) -> Scene {
        let mm = |v: [f64; 3]| DVec3::new(v[0], v[1], v[2]) * 1e3;
        let axes: [PhalanxAxis; 3] = std::array::from_fn(|j| {
            let start = mm(pose.links[j].hinge);
            let dir = DVec3::from_array(pose.links[j].axis).normalize();
            PhalanxAxis {
                start,
                end: start + dir * mech.lengths[j] * 1e3,
                radius: mech.radii[j] * 1e3,
            }
        });
        let mut shapes = Vec::with_capacity(4);
        for (j, a) in axes.iter().enumerate() {
            shapes.push((Body::phalanx(j), Capped::new(a.start, a.end, a.radius)));
        }
        let base_len = mech.base_length * 1e3;
        let base_axis = PhalanxAxis {
            start: DVec3::new(-base_len, 0.0, 0.0),
            end: DVec3::ZERO,
            radius: mech.base_radius * 1e3,
        };
        shapes.push((
            Body::Base,
            Capped::new(base_axis.start, base_axis.end, base_axis.radius),
        ));
        Scene {
            shapes,
            table_z: table_offset_mm.map(|d| -d),
            axes,
            base_axis,
        }
    }

    /// The first hit of the ray from `origin` along unit `dir`, within `max_mm`.
    pub fn cast(&self, origin: DVec3, dir: DVec3, max_mm: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut limit = max_mm;
        for (body, shape) in &self.shapes {
            if let Some((t, normal)) = shape.cast(origin, dir, limit) {
                limit = t;
                best = Some(Hit {
                    point: origin + dir * t,
                    normal,
                    distance: t,
                    body: *body,
                });
            }
        }
        if let Some(z) = self.table_z
            && dir.z < 0.0
            && origin.z > z
        {
            let t = (z - origin.z) / dir.z;
            if t <= limit {
                best = Some(Hit {
                    point: origin + dir * t,
                    normal: DVec3::Z,
                    distance: t,
                    body: Body::Table,
                });
            }
        }
        best
    }

    /// The hit of the ray on one finger body alone (None for the table or a miss).
    pub fn cast_body(&self, origin: DVec3, dir: DVec3, max_mm: f64, body: Body) -> Option<Hit> {
        let (_, shape) = self.shapes.iter().find(|(b, _)| *b == body)?;
        let (t, normal) = shape.cast(origin, dir, max_mm)?;
        Some(Hit {
            point: origin + dir * t,
            normal,
            distance: t,
            body,
        })
    }

    /// Whether `p` (base frame, mm) is inside any finger body.
    pub fn contains(&self, p: DVec3) -> bool {
        self.shapes.iter().any(|(_, shape)| shape.contains(p))
    }

    /// Whether `p` is inside a finger body other than `body`.
    pub fn inside_other(&self, p: DVec3, body: Body) -> bool {
        self.shapes
            .iter()
            .any(|(b, shape)| *b != body && shape.contains(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use rand::Rng;
    use rapier3d_f64::parry::query::{Ray, RayCast};
    use rapier3d_f64::parry::shape::Cylinder;

    #[test]
    fn analytic_cylinder_cast_agrees_with_parry() {
        let mut r = crate::rng::stream(3, "test/cylinder", 0);
        let mut hits = 0;
        for _ in 0..20_000 {
            let start = DVec3::new(
                r.random_range(-20.0..20.0),
                r.random_range(-20.0..20.0),
                r.random_range(-5.0..5.0),
            );
            let end = start
                + DVec3::new(
                    r.random_range(-30.0..30.0),
                    r.random_range(-30.0..30.0),
                    r.random_range(-10.0..10.0),
                );
            let radius = r.random_range(2.0..9.0);
            let c = Capped::new(start, end, radius);
            let origin = DVec3::new(
                r.random_range(-80.0..80.0),
                r.random_range(-80.0..80.0),
                r.random_range(-80.0..80.0),
            );
            if c.contains(origin) {
                continue;
            }
            let target = 0.5 * (start + end)
                + DVec3::new(
                    r.random_range(-12.0..12.0),
                    r.random_range(-12.0..12.0),
                    r.random_range(-12.0..12.0),
                );
            let dir = (target - origin).normalize();
            let ours = c.cast(origin, dir, 1e3);
            let shape = Cylinder::new(0.5 * (end - start).length(), radius);
            let theirs = shape.cast_ray_and_get_normal(
                &cylinder_pose(start, end),
                &Ray::new(origin, dir),
                1e3,
                false,
            );
            match (ours, theirs) {
                (Some((t, n)), Some(i)) => {
                    hits += 1;
                    // parry's iterative (GJK) cast resolves distances to ~1e-6 relative.
                    assert!(
                        (t - i.time_of_impact).abs() < 1e-4,
                        "distance {t} vs {}",
                        i.time_of_impact
                    );
                    // Ours lies on the surface exactly: on the side or on a cap.
                    let rel = origin + dir * t - c.centre;
                    let along = rel.dot(c.axis);
                    let radial = (rel - c.axis * along).length();
                    assert!((radial - radius).abs() < 1e-9 || (along.abs() - c.half).abs() < 1e-9);
                    // parry's iterative (GJK) cast resolves the normal to ~1e-4 only.
                    assert!(
                        (n - i.normal).length() < 1e-3,
                        "normal {n:?} vs {:?}",
                        i.normal
                    );
                    // Ours is exact: the side normal is perpendicular to the axis, unit length.
                    assert!((n.length() - 1.0).abs() < 1e-9);
                }
                (None, None) => {}
                // Rays that graze an edge may be called either way.
                (a, b) => {
                    let t = a.map(|x| x.0).or(b.map(|i| i.time_of_impact)).unwrap();
                    let p = origin + dir * t;
                    let rel = p - c.centre;
                    let along = rel.dot(c.axis).abs();
                    let radial = (rel - c.axis * rel.dot(c.axis)).length();
                    assert!(
                        (along - c.half).abs() < 1e-6 || (radial - radius).abs() < 1e-6,
                        "disagreement away from an edge"
                    );
                }
            }
        }
        assert!(hits > 5_000, "too few hits to compare: {hits}");
    }

    #[test]
    fn cylinder_pose_maps_local_y_to_the_axis() {
        let p = cylinder_pose(DVec3::new(1.0, 2.0, 3.0), DVec3::new(1.0, 12.0, 3.0));
        let y = p.rotation * DVec3::Y;
        assert!((y - DVec3::Y).length() < 1e-12);
        assert!((p.translation - DVec3::new(1.0, 7.0, 3.0)).length() < 1e-12);
    }
}
