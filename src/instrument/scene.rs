//! The posed finger as the instruments see it: the three phalanges and the base (the
//! mechanism's lengths and radii, placed at the link poses the physics stage left) and the
//! table as a plane. A phalanx is its nominal cylinder, cast in closed form, or its as-built
//! mesh (`link.rs`), cast through a BVH in the link frame. The five bodies are tested one by
//! one: with so few, a BVH over the bodies would only add work.
//!
//! The ray–cylinder test is written out analytically rather than calling parry's
//! `cast_ray_and_get_normal`: measured on this machine, parry's general cylinder cast gave
//! 0.27 M rays/s through a laser scan, far from the 2 M rays/s per core the scans need; the
//! closed form (a quadratic for the side, two planes for the caps) is checked against parry
//! on random rays in the tests below.

#[cfg(test)]
use glam::DQuat;
use glam::DVec3;
#[cfg(test)]
use rapier3d_f64::math::Pose;
use wide::f64x4;

use std::sync::Arc;

use super::link::{LinkBody, LinkFrame, Links, Rays4, by_coordinate};
use crate::Phalanx;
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

/// How [`Scene::cast_line`] cast a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineCast {
    /// Its phalanx's mesh cut along the line's plane.
    Cut,
    /// Each ray walked (the phalanx a cylinder, or the line not flat across it).
    Walked,
}

/// The nearest hits of four rays so far: the distance to beat, and the body met with its
/// normal (lanes where `body` is None carry no normal).
struct Nearest4 {
    limit: f64x4,
    normal: [f64x4; 3],
    body: [Option<Body>; 4],
}

impl Nearest4 {
    fn none(limit: f64x4) -> Nearest4 {
        Nearest4 {
            limit,
            normal: [f64x4::ZERO; 3],
            body: [None; 4],
        }
    }
}

/// The lane mask `m` as a value that `!` inverts (a mask's lanes are all ones or all zeros).
#[inline(always)]
fn hit_bits(m: f64x4) -> Mask4 {
    Mask4(m)
}

#[derive(Clone, Copy)]
struct Mask4(f64x4);

impl std::ops::Not for Mask4 {
    type Output = f64x4;
    #[inline(always)]
    fn not(self) -> f64x4 {
        self.0 ^ f64x4::splat(f64::from_bits(u64::MAX))
    }
}

impl Capped {
    /// Whether the bounding sphere meets the box from `lo` to `hi` (1e-9 mm² of slack on the
    /// squared distance, far above its rounding).
    fn sphere_meets(&self, lo: DVec3, hi: DVec3) -> bool {
        (self.centre.clamp(lo, hi) - self.centre).length_squared() <= self.bound2 + 1e-9
    }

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

    /// [`Capped::cast`] for four rays at once, lane by lane and bit for bit (the same
    /// operations in the same order): whether each lane hits, and its distance and normal.
    #[inline(always)]
    fn cast4(&self, o: &Rays4, max: f64x4) -> (f64x4, f64x4, [f64x4; 3]) {
        let s = f64x4::splat;
        let (cx, cy, cz) = (s(self.centre.x), s(self.centre.y), s(self.centre.z));
        let (rx, ry, rz) = (o.ox - cx, o.oy - cy, o.oz - cz);
        let b = rx * o.dx + ry * o.dy + rz * o.dz;
        let c = (rx * rx + ry * ry + rz * rz) - s(self.bound2);
        let zero = f64x4::ZERO;
        let reject = c.simd_gt(zero)
            & (b.simd_gt(zero) | (b * b).simd_lt(c) | (-b - (b * b - c).sqrt()).simd_gt(max));
        let none = (zero, zero, [zero; 3]);
        if reject.all() {
            return none;
        }
        let (ax, ay, az) = (s(self.axis.x), s(self.axis.y), s(self.axis.z));
        let oa = rx * ax + ry * ay + rz * az;
        let da = o.dx * ax + o.dy * ay + o.dz * az;
        let (opx, opy, opz) = (rx - ax * oa, ry - ay * oa, rz - az * oa);
        let (dpx, dpy, dpz) = (o.dx - ax * da, o.dy - ay * da, o.dz - az * da);
        let r2 = s(self.radius * self.radius);
        let a = dpx * dpx + dpy * dpy + dpz * dpz;
        // The lateral surface.
        let bb = opx * dpx + opy * dpy + opz * dpz;
        let cc = (opx * opx + opy * opy + opz * opz) - r2;
        let disc = bb * bb - a * cc;
        let t = (-bb - disc.sqrt()) / a;
        let mut hit = a.simd_gt(s(1e-18))
            & disc.simd_ge(zero)
            & t.simd_ge(zero)
            & t.simd_le(max)
            & (oa + t * da).abs().simd_le(s(self.half));
        let radius = s(self.radius);
        let mut best_t = hit.select(t, zero);
        let mut normal = [
            hit.select((opx + dpx * t) / radius, zero),
            hit.select((opy + dpy * t) / radius, zero),
            hit.select((opz + dpz * t) / radius, zero),
        ];
        // The caps.
        let axial = da.abs().simd_gt(s(1e-18));
        for sign in [1.0, -1.0] {
            let t = (s(sign * self.half) - oa) / da;
            let (px, py, pz) = (opx + dpx * t, opy + dpy * t, opz + dpz * t);
            let cap = axial
                & t.simd_ge(zero)
                & t.simd_le(max)
                & (!hit_bits(hit) | t.simd_lt(best_t))
                & (px * px + py * py + pz * pz).simd_le(r2);
            best_t = cap.select(t, best_t);
            normal = [
                cap.select(ax * s(sign), normal[0]),
                cap.select(ay * s(sign), normal[1]),
                cap.select(az * s(sign), normal[2]),
            ];
            hit |= cap;
        }
        (hit & !hit_bits(reject), best_t, normal)
    }

    fn contains(&self, p: DVec3) -> bool {
        let rel = p - self.centre;
        let a = rel.dot(self.axis);
        a.abs() <= self.half && (rel - self.axis * a).length_squared() <= self.radius * self.radius
    }
}

/// A body's surface: a capped cylinder in closed form, or a link's mesh placed at its pose.
enum Shape {
    Cylinder(Capped),
    Mesh {
        body: Arc<LinkBody>,
        frame: LinkFrame,
        /// The nominal cylinder, for the containment test of a scanner head.
        nominal: Capped,
    },
}

impl Shape {
    /// Whether the body could meet anything inside the box from `lo` to `hi` (base frame, its
    /// sides finite): the cylinder's bounding sphere, or the mesh's bounds in its link frame
    /// (a nanometre's slack), meets the box.
    fn may_meet(&self, lo: DVec3, hi: DVec3) -> bool {
        match self {
            Shape::Cylinder(c) => c.sphere_meets(lo, hi),
            Shape::Mesh { body, frame, .. } => {
                let Some((blo, bhi)) = body.bounds() else {
                    return false;
                };
                let (l, h) = (0..8).fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), k| {
                    let corner = DVec3::new(
                        if k & 1 == 0 { lo.x } else { hi.x },
                        if k & 2 == 0 { lo.y } else { hi.y },
                        if k & 4 == 0 { lo.z } else { hi.z },
                    );
                    let p = frame.to_link(corner);
                    (l.min(p), h.max(p))
                });
                let slack = DVec3::splat(1e-9);
                l.cmple(bhi + slack).all() && h.cmpge(blo - slack).all()
            }
        }
    }

    /// Whether a point inside the box from `lo` to `hi` could be inside the body by
    /// [`Shape::contains`]: the box meets the cylinder's bounding sphere, or for a mesh its
    /// nominal cylinder's or its bounds.
    fn may_contain_within(&self, lo: DVec3, hi: DVec3) -> bool {
        match self {
            Shape::Cylinder(c) => c.sphere_meets(lo, hi),
            Shape::Mesh { nominal, .. } => nominal.sphere_meets(lo, hi) || self.may_meet(lo, hi),
        }
    }

    fn cast(&self, o: DVec3, d: DVec3, max: f64) -> Option<(f64, DVec3)> {
        match self {
            Shape::Cylinder(c) => c.cast(o, d, max),
            Shape::Mesh { body, frame, .. } => body
                .cast(frame.to_link(o), frame.dir_to_link(d), max)
                .map(|(t, n)| (t, frame.dir_to_base(n))),
        }
    }

    /// Whether `p` is inside: the cylinder exactly; a mesh's link by its bounds in the link
    /// frame or its nominal cylinder (conservative: a head there is taken to be inside).
    fn contains(&self, p: DVec3) -> bool {
        match self {
            Shape::Cylinder(c) => c.contains(p),
            Shape::Mesh {
                body,
                frame,
                nominal,
            } => nominal.contains(p) || body.bounds_contain(frame.to_link(p)),
        }
    }
}

/// The bodies of a scene near a box, for [`Scene::contains`] inside it
/// ([`Scene::containment_near`]).
pub struct Containment<'a> {
    shapes: Vec<&'a Shape>,
}

impl Containment<'_> {
    /// Whether `p` (inside the box the containment was made for) is inside any finger body.
    pub fn contains(&self, p: DVec3) -> bool {
        self.shapes.iter().any(|shape| shape.contains(p))
    }
}

pub struct Scene {
    shapes: Vec<(Body, Shape)>,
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
        Scene::with_links(mech, &Links::nominal(), pose, table_offset_mm)
    }

    /// [`Scene::new`] with the links as built: each mesh of `links` placed at its link's pose
    /// (origin on the proximal pin, x along the link), the others nominal cylinders.
    pub fn with_links(
        mech: &Mechanism,
        links: &Links,
        pose: &TruthPose,
        table_offset_mm: Option<f64>,
    ) -> Scene {
        let axes: [PhalanxAxis; 3] = std::array::from_fn(|j| {
            let start = pose.links[j].hinge * 1e3;
            let dir = pose.links[j].axis.normalize();
            PhalanxAxis {
                start,
                end: start + dir * mech.lengths[j] * 1e3,
                radius: mech.radii[j] * 1e3,
            }
        });
        let mut shapes = Vec::with_capacity(4);
        for (p, a) in Phalanx::ALL.iter().zip(&axes) {
            // The body sits off its pins by the pin offset; the pin line stays the axis.
            let mut frame = LinkFrame::new(a.start, a.end - a.start);
            let (mut start, mut end) = (a.start, a.end);
            let shift = links.body_origin[*p];
            if shift != DVec3::ZERO {
                frame.origin = frame.to_base(shift);
                let moved = frame.origin - a.start;
                (start, end) = (start + moved, end + moved);
            }
            let nominal = Capped::new(start, end, a.radius);
            let shape = match &links.bodies[*p] {
                None => Shape::Cylinder(nominal),
                Some(body) => Shape::Mesh {
                    body: body.clone(),
                    frame,
                    nominal,
                },
            };
            shapes.push((Body::phalanx(p.index()), shape));
        }
        let base_len = mech.base_length * 1e3;
        let base_axis = PhalanxAxis {
            start: DVec3::new(-base_len, 0.0, 0.0),
            end: DVec3::ZERO,
            radius: mech.base_radius * 1e3,
        };
        shapes.push((
            Body::Base,
            Shape::Cylinder(Capped::new(
                base_axis.start,
                base_axis.end,
                base_axis.radius,
            )),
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
        self.table_hit(origin, dir, limit).or(best)
    }

    /// The table plane's hit, if nearer than `limit` (what the finger's bodies left).
    fn table_hit(&self, origin: DVec3, dir: DVec3, limit: f64) -> Option<Hit> {
        let z = self.table_z?;
        if !(dir.z < 0.0 && origin.z > z) {
            return None;
        }
        let t = (z - origin.z) / dir.z;
        (t <= limit).then(|| Hit {
            point: origin + dir * t,
            normal: DVec3::Z,
            distance: t,
            body: Body::Table,
        })
    }

    /// [`Scene::cast`] for four rays at once, each lane bit for bit what `cast` gives it:
    /// the scanners' loops cast their rays in fours where no random draw comes between them.
    pub fn cast4(&self, origins: [DVec3; 4], dirs: [DVec3; 4], max_mm: f64) -> [Option<Hit>; 4] {
        self.cast4_over(
            self.shapes.iter(),
            origins,
            dirs,
            Nearest4::none(f64x4::splat(max_mm)),
        )
    }

    /// The nearest hits of four rays on the bodies of `shapes` and the table, starting from
    /// what `nearest` holds (a body already met, or none, and the distance to beat).
    fn cast4_over<'a>(
        &self,
        shapes: impl Iterator<Item = &'a (Body, Shape)>,
        origins: [DVec3; 4],
        dirs: [DVec3; 4],
        nearest: Nearest4,
    ) -> [Option<Hit>; 4] {
        let rays = Rays4::new(&origins, &dirs);
        let Nearest4 {
            mut limit,
            mut normal,
            mut body,
        } = nearest;
        for (b, shape) in shapes {
            let (hit, t, n) = match shape {
                Shape::Cylinder(c) => c.cast4(&rays, limit),
                Shape::Mesh { body, frame, .. } => {
                    let (hit, t, n) = body.cast4_lanes(&frame.rays_to_link(&rays), limit);
                    (hit, t, frame.dirs_to_base(n))
                }
            };
            if !hit.any() {
                continue;
            }
            limit = hit.select(t, limit);
            for a in 0..3 {
                normal[a] = hit.select(n[a], normal[a]);
            }
            let bits = hit.to_bitmask();
            for (k, slot) in body.iter_mut().enumerate() {
                if bits & (1 << k) != 0 {
                    *slot = Some(*b);
                }
            }
        }
        let (limit, normal) = (limit.to_array(), normal.map(|n| n.to_array()));
        std::array::from_fn(|k| {
            let (origin, dir) = (origins[k], dirs[k]);
            let best = body[k].map(|b| {
                let t = limit[k];
                Hit {
                    point: origin + dir * t,
                    normal: DVec3::new(normal[0][k], normal[1][k], normal[2][k]),
                    distance: t,
                    body: b,
                }
            });
            self.table_hit(origin, dir, limit[k]).or(best)
        })
    }

    /// [`Scene::cast_all`] for the rays of one laser line across `target`: parallel, along
    /// unit `dir`, their origins in order on one line perpendicular to the phalanx's axis and
    /// outside every body (as the scanners' containment test leaves them). Where `target` is a
    /// mesh, its surface is cut once along the line's plane (`LinkBody::cast_section`) rather
    /// than walked ray by ray, and the other bodies are then tested for what lies nearer. The
    /// same hits as `cast_all`, to rounding (and but for which body a ray meeting two at one
    /// distance reports); says which way it went.
    pub fn cast_line(
        &self,
        target: Body,
        origins: &[DVec3],
        dir: DVec3,
        max_mm: f64,
        out: &mut Vec<Option<Hit>>,
    ) -> LineCast {
        let section = self.shapes.iter().find_map(|(b, shape)| match shape {
            Shape::Mesh { body, frame, .. } if *b == target => {
                let d = frame.dir_to_link(dir);
                let o: Vec<DVec3> = origins.iter().map(|p| frame.to_link(*p)).collect();
                let x = o.first()?.x;
                // The line's plane across the link, to well below a nanometre.
                let flat = d.x.abs() <= 1e-12 && o.iter().all(|p| (p.x - x).abs() <= 1e-9);
                if !flat {
                    return None;
                }
                let mut best = vec![max_mm; o.len()];
                let normals = body.cast_section(x, d, &o, &mut best)?;
                let normals: Vec<Option<DVec3>> = normals
                    .into_iter()
                    .map(|n| n.map(|n| frame.dir_to_base(n)))
                    .collect();
                Some((best, normals))
            }
            _ => None,
        });
        // The other bodies that a ray of the line could meet short of its limit: those whose
        // bounds meet the box of the rays from their origins to their limits (most lines lie
        // far from the neighbouring links and the base); every other body where a limit is
        // infinite.
        let others: Vec<&(Body, Shape)> = match &section {
            Some((best, _)) => {
                let (lo, hi) = origins.iter().zip(best).fold(
                    (DVec3::INFINITY, DVec3::NEG_INFINITY),
                    |(lo, hi), (o, t)| {
                        let e = *o + dir * *t;
                        (lo.min(o.min(e)), hi.max(o.max(e)))
                    },
                );
                let bounded = lo.is_finite() && hi.is_finite();
                self.shapes
                    .iter()
                    .filter(|(b, shape)| *b != target && (!bounded || shape.may_meet(lo, hi)))
                    .collect()
            }
            None => Vec::new(),
        };
        for (k, o) in origins.chunks(4).enumerate() {
            // A short last chunk repeats its last ray in the spare lanes (each lane is cast on
            // its own).
            let at = |j: usize| 4 * k + j.min(o.len() - 1);
            let four = std::array::from_fn(|j| origins[at(j)]);
            let hits = match &section {
                Some((best, normals)) => {
                    let nearest = Nearest4 {
                        limit: f64x4::new(std::array::from_fn(|j| best[at(j)])),
                        normal: by_coordinate(&std::array::from_fn(|j| {
                            normals[at(j)].unwrap_or(DVec3::ZERO)
                        })),
                        body: std::array::from_fn(|j| normals[at(j)].map(|_| target)),
                    };
                    self.cast4_over(others.iter().copied(), four, [dir; 4], nearest)
                }
                None => self.cast4_over(
                    self.shapes.iter(),
                    four,
                    [dir; 4],
                    Nearest4::none(f64x4::splat(max_mm)),
                ),
            };
            out.extend(hits.into_iter().take(o.len()));
        }
        match section {
            Some(_) => LineCast::Cut,
            None => LineCast::Walked,
        }
    }

    /// [`Scene::cast`] for each ray of `origins` and `dirs` (the same length), in fours.
    pub fn cast_all(
        &self,
        origins: &[DVec3],
        dirs: &[DVec3],
        max_mm: f64,
        out: &mut Vec<Option<Hit>>,
    ) {
        debug_assert_eq!(origins.len(), dirs.len());
        let mut o = origins.chunks_exact(4);
        let mut d = dirs.chunks_exact(4);
        for (o4, d4) in (&mut o).zip(&mut d) {
            out.extend(self.cast4(
                [o4[0], o4[1], o4[2], o4[3]],
                [d4[0], d4[1], d4[2], d4[3]],
                max_mm,
            ));
        }
        for (o1, d1) in o.remainder().iter().zip(d.remainder()) {
            out.push(self.cast(*o1, *d1, max_mm));
        }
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

    /// [`Scene::contains`] for points inside the box from `lo` to `hi` (base frame): the
    /// same answers, from only the bodies whose bounds meet the box (a scanner's line of
    /// heads lies near one or two).
    pub fn containment_near(&self, lo: DVec3, hi: DVec3) -> Containment<'_> {
        Containment {
            shapes: self
                .shapes
                .iter()
                .map(|(_, shape)| shape)
                .filter(|shape| shape.may_contain_within(lo, hi))
                .collect(),
        }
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

    use std::f64::consts::{PI, TAU};

    use rand::Rng;
    use rapier3d_f64::parry::query::{Ray, RayCast};
    use rapier3d_f64::parry::shape::Cylinder;

    /// paper.toml, its mechanism and its nominal sweep of 11 poses.
    fn paper_finger() -> (
        crate::scenario::Scenario,
        Mechanism,
        crate::physics::TruthSweep,
    ) {
        use crate::physics::{RunConditions, simulate_sweep};
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
        let s = crate::scenario::load_file(&path).unwrap();
        let mech = Mechanism::from_scenario(&s);
        let sweep = simulate_sweep(&s, &RunConditions::nominal(11)).unwrap();
        (s, mech, sweep)
    }

    #[test]
    fn four_rays_at_once_are_four_single_casts_bit_for_bit() {
        // paper.toml's finger at three poses, rays from all around towards points near it
        // (hits on every body, the caps and the table, grazing rays and misses), four at a time
        // from a common origin (the white-light camera's case) and from four origins.
        let (_, mech, sweep) = paper_finger();
        let mut r = crate::rng::stream(4, "test/cast4", 0);
        let (mut hits, mut caps, mut tables) = (0, 0, 0);
        for pose in [0, 5, 10] {
            let scene = Scene::new(&mech, &sweep.poses[pose], Some(40.0));
            for _ in 0..4000 {
                let shared = r.random_bool(0.5);
                let origin = |r: &mut rand_chacha::ChaCha12Rng| {
                    DVec3::new(
                        r.random_range(-150.0..150.0),
                        r.random_range(-150.0..150.0),
                        r.random_range(-30.0..300.0),
                    )
                };
                let o0 = origin(&mut r);
                let origins: [DVec3; 4] =
                    std::array::from_fn(|_| if shared { o0 } else { origin(&mut r) });
                let dirs: [DVec3; 4] = std::array::from_fn(|k| {
                    let j = r.random_range(0..3);
                    let a = scene.axes[j];
                    let target = a.start
                        + (a.end - a.start) * r.random_range(-0.2..1.2)
                        + DVec3::new(
                            r.random_range(-12.0..12.0),
                            r.random_range(-12.0..12.0),
                            r.random_range(-12.0..12.0),
                        );
                    (target - origins[k]).normalize()
                });
                let max = r.random_range(50.0..800.0);
                let four = scene.cast4(origins, dirs, max);
                for k in 0..4 {
                    let one = scene.cast(origins[k], dirs[k], max);
                    assert_eq!(four[k], one, "pose {pose}, lane {k}");
                    if let Some(h) = one {
                        hits += 1;
                        let axis = match h.body {
                            Body::Table => DVec3::ZERO,
                            Body::Base => scene.base_axis.direction(),
                            b => scene.axes[b.index()].direction(),
                        };
                        caps += usize::from(h.normal.dot(axis).abs() > 0.999);
                        tables += usize::from(h.body == Body::Table);
                    }
                }
            }
        }
        // The rays must have met every kind of surface.
        assert!(
            hits > 10_000 && caps > 50 && tables > 500,
            "{hits} hits, {caps} on caps, {tables} on the table"
        );
    }

    #[test]
    fn a_pin_offset_moves_the_body_and_not_its_pin_line() {
        // The medial link's pins at (0.12, −0.07) mm from its body's axis: the body (closed
        // form, and as a mesh) is the same surface moved by minus that in the link frame, the
        // other links and the pin lines stay.
        use crate::physics::{RunConditions, simulate_sweep};
        use crate::scenario::AsBuilt;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ideal.toml");
        let base = crate::scenario::load_file(&path).unwrap();
        let mech = Mechanism::from_scenario(&base);
        let sweep = simulate_sweep(&base, &RunConditions::nominal(11)).unwrap();
        let pose = &sweep.poses[7];
        let mut r = crate::rng::stream(6, "test/pin_offset", 0);
        for meshed in [false, true] {
            let mut s = base.clone();
            if meshed {
                s.phalanges.medial.as_built = AsBuilt {
                    bow_mm: 0.3,
                    ..Default::default()
                };
            }
            let plain = Scene::with_links(&mech, &Links::from_scenario(&s, 1), pose, None);
            s.phalanges.medial.pin.offset_mm = [0.12, -0.07];
            let links = Links::from_scenario(&s, 1);
            let moved = Scene::with_links(&mech, &links, pose, None);
            let a = plain.axes[1];
            assert_eq!(moved.axes, plain.axes, "the pin lines stay");
            let frame = LinkFrame::new(a.start, a.end - a.start);
            let shift = frame.dir_to_base(DVec3::new(-0.12, 0.07, 0.0));
            let mut hits = 0;
            for _ in 0..2000 {
                let target = a.start
                    + (a.end - a.start) * r.random_range(0.05..0.95)
                    + DVec3::new(0.0, 0.0, r.random_range(-4.0..4.0));
                let o = target
                    + DVec3::new(
                        r.random_range(-1.0..1.0),
                        r.random_range(-1.0..1.0),
                        r.random_range(-1.0..1.0),
                    )
                    .normalize()
                        * 60.0;
                let d = (target - o).normalize();
                let here = moved.cast_body(o, d, 200.0, Body::Medial);
                let there = plain.cast_body(o - shift, d, 200.0, Body::Medial);
                match (here, there) {
                    (Some(h), Some(t)) => {
                        hits += 1;
                        assert!((h.point - (t.point + shift)).length() < 1e-9, "{meshed}");
                        assert!((h.normal - t.normal).length() < 1e-9);
                    }
                    (None, None) => {}
                    other => panic!("meshed {meshed}: one scene hit, the other not: {other:?}"),
                }
                for body in [Body::Proximal, Body::Distal] {
                    assert_eq!(
                        moved.cast_body(o, d, 200.0, body),
                        plain.cast_body(o, d, 200.0, body)
                    );
                }
            }
            assert!(hits > 1500, "{hits} hits");
        }
    }

    #[test]
    fn a_laser_line_cut_across_its_link_hits_where_its_rays_walk() {
        // paper.toml's as-built finger at three poses, its links as the run makes them
        // (outward shells: the cut skips faces turned away) and as a user's meshes would be
        // (any winding: every face cut). Laser lines like the arm's over each phalanx and its
        // hinge bands, from random directions round it, at the arm's line pitch and at random
        // offsets: every line is cut, and each ray's hit from the cut is the one its own walk
        // finds, body for body, to 1e-9 mm.
        let (s, mech, sweep) = paper_finger();
        let built = Links::from_scenario(&s, 7);
        let meshes = Links::meshes(&s, 7);
        let user = Links {
            bodies: crate::PerPhalanx::from_fn(|p| {
                let mut m = meshes[p].clone();
                // `meshes` places each in its link frame; a body is in its own.
                let o = built.body_origin[p];
                for v in &mut m.vertices {
                    *v = (DVec3::from_array(*v) - o).to_array();
                }
                Some(Arc::new(LinkBody::new(&m)))
            }),
            body_origin: built.body_origin,
        };
        let mut r = crate::rng::stream(5, "test/cast_line", 0);
        let (mut rays, mut hits, mut others) = (0, 0, 0);
        for links in [&built, &user] {
            for pose in [0, 5, 10] {
                let scene = Scene::with_links(&mech, links, &sweep.poses[pose], Some(40.0));
                for j in 0..3 {
                    let ax = scene.axes[j];
                    let a = ax.direction();
                    let e2 = a.cross(DVec3::Z).normalize();
                    for line in 0..40 {
                        let along = if line % 2 == 0 {
                            -2.5 + 0.5
                                * r.random_range(0..(2.0 * ax.length() + 10.0) as usize) as f64
                        } else {
                            r.random_range(-2.5..ax.length() + 2.5)
                        };
                        let phi = r.random_range(0.0..TAU);
                        let n = DVec3::Z * phi.cos() + e2 * phi.sin();
                        let t = a.cross(n);
                        let origins: Vec<DVec3> = (0..=100)
                            .map(|i| ax.start + a * along + n * 40.0 + t * ((i - 50) as f64 * 0.2))
                            .filter(|o| !scene.contains(*o))
                            .collect();
                        // Every fourth line without a limit (regression: a ray of infinite
                        // limit made the box of the line's rays NaN in a link's frame, and the
                        // neighbours were left out).
                        let reach = if line % 4 == 3 { f64::INFINITY } else { 80.0 };
                        let mut cut = Vec::new();
                        let how = scene.cast_line(Body::phalanx(j), &origins, -n, reach, &mut cut);
                        assert_eq!(how, LineCast::Cut);
                        let mut walked = Vec::new();
                        scene.cast_all(&origins, &vec![-n; origins.len()], reach, &mut walked);
                        assert_eq!(cut.len(), origins.len());
                        for (c, w) in cut.iter().zip(&walked) {
                            rays += 1;
                            match (c, w) {
                                (None, None) => {}
                                (Some(c), Some(w)) => {
                                    assert_eq!(c.body, w.body);
                                    assert!((c.distance - w.distance).abs() < 1e-9);
                                    assert!(c.normal.dot(w.normal) > 0.9);
                                    hits += 1;
                                    others += usize::from(c.body != Body::phalanx(j));
                                }
                                _ => panic!("pose {pose}, phalanx {j}: cut {c:?}, walk {w:?}"),
                            }
                        }
                    }
                }
            }
        }
        // The lines met their phalanges and, in the hinge bands, their neighbours.
        assert!(
            hits > rays / 2 && others > 100,
            "{rays} rays, {hits} hits, {others} others"
        );
    }

    #[test]
    fn containment_near_a_box_answers_as_the_whole_scene_inside_it() {
        // paper.toml's as-built finger at three poses: boxes of half-sizes from a hundredth of
        // a millimetre to 20 mm about random points over the finger, and points in each box
        // (its corners among them). Each point is inside a body for the box's bodies exactly
        // when it is for the whole scene; some boxes leave bodies out, some points are
        // inside, and some of those only by a mesh's bounds (outside its nominal cylinder).
        let (s, mech, sweep) = paper_finger();
        let links = Links::from_scenario(&s, 3);
        let mut r = crate::rng::stream(9, "test/containment_near", 0);
        let (mut points, mut inside, mut narrowed, mut by_bounds) = (0, 0, 0, 0);
        for pose in [0, 5, 10] {
            let scene = Scene::with_links(&mech, &links, &sweep.poses[pose], Some(40.0));
            let (flo, fhi) = scene
                .axes
                .iter()
                .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), a| {
                    (lo.min(a.start.min(a.end)), hi.max(a.start.max(a.end)))
                });
            for _ in 0..400 {
                let c = DVec3::new(
                    r.random_range(flo.x - 15.0..fhi.x + 15.0),
                    r.random_range(flo.y - 15.0..fhi.y + 15.0),
                    r.random_range(flo.z - 15.0..fhi.z + 15.0),
                );
                let half = DVec3::new(
                    10f64.powf(r.random_range(-2.0..1.3)),
                    10f64.powf(r.random_range(-2.0..1.3)),
                    10f64.powf(r.random_range(-2.0..1.3)),
                );
                let (lo, hi) = (c - half, c + half);
                let near = scene.containment_near(lo, hi);
                narrowed += usize::from(near.shapes.len() < scene.shapes.len());
                for k in 0..40 {
                    let p = if k < 8 {
                        DVec3::new(
                            if k & 1 == 0 { lo.x } else { hi.x },
                            if k & 2 == 0 { lo.y } else { hi.y },
                            if k & 4 == 0 { lo.z } else { hi.z },
                        )
                    } else {
                        DVec3::new(
                            r.random_range(lo.x..=hi.x),
                            r.random_range(lo.y..=hi.y),
                            r.random_range(lo.z..=hi.z),
                        )
                    };
                    let whole = scene.contains(p);
                    assert_eq!(near.contains(p), whole, "pose {pose}, {p} in {lo}–{hi}");
                    points += 1;
                    inside += usize::from(whole);
                    let nominal = scene.shapes.iter().any(|(_, shape)| match shape {
                        Shape::Cylinder(c) => c.contains(p),
                        Shape::Mesh { nominal, .. } => nominal.contains(p),
                    });
                    by_bounds += usize::from(whole && !nominal);
                }
            }
        }
        assert!(
            inside > points / 20 && narrowed > 600 && by_bounds > 20,
            "{points} points, {inside} inside ({by_bounds} by bounds alone), {narrowed} boxes \
             narrowed"
        );
    }

    #[test]
    fn a_tessellated_nominal_finger_casts_as_the_closed_form_within_the_chord_error() {
        // paper.toml's finger at three poses, every link the nominal cylinder tessellated at
        // 0.25 mm, against the closed-form scene: a hit at a distance that
        // differs by at most the chord's sagitta r·(1 − cos(π/n)) over the cosine of the
        // incidence on the facet, which is the incidence on the circle plus at most π/n (n
        // sides round a link); lanes of four and single rays agree.
        use crate::physics::{RunConditions, simulate_sweep};
        use crate::scenario::AsBuilt;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ideal.toml");
        let mut s = crate::scenario::load_file(&path).unwrap();
        for p in Phalanx::ALL {
            s.phalanges[p].as_built = AsBuilt {
                tessellation_mm: 0.25,
                ..Default::default()
            };
        }
        let mech = Mechanism::from_scenario(&s);
        let links = Links::from_scenario(&s, 1);
        let sweep = simulate_sweep(&s, &RunConditions::nominal(11)).unwrap();
        let mut r = crate::rng::stream(5, "test/tessellation", 0);
        let (mut hits, mut worst, mut switched) = (0, 0.0f64, 0);
        for pose in [0, 5, 10] {
            let closed = Scene::new(&mech, &sweep.poses[pose], Some(40.0));
            let meshed = Scene::with_links(&mech, &links, &sweep.poses[pose], Some(40.0));
            for _ in 0..3000 {
                let j = r.random_range(0..3);
                let a = closed.axes[j];
                let target = a.start
                    + (a.end - a.start) * r.random_range(0.05..0.95)
                    + DVec3::new(0.0, 0.0, r.random_range(-4.0..4.0));
                let origins: [DVec3; 4] = std::array::from_fn(|_| {
                    target
                        + DVec3::new(
                            r.random_range(-1.0..1.0),
                            r.random_range(-1.0..1.0),
                            r.random_range(-1.0..1.0),
                        )
                        .normalize()
                            * 60.0
                });
                let dirs = origins.map(|o| (target - o).normalize());
                let four = meshed.cast4(origins, dirs, 200.0);
                for k in 0..4 {
                    let one = meshed.cast(origins[k], dirs[k], 200.0);
                    assert_eq!(four[k], one, "pose {pose}, lane {k}");
                    // A scanner never stands inside the finger.
                    if closed.contains(origins[k]) {
                        continue;
                    }
                    let (Some(c), Some(m)) = (closed.cast(origins[k], dirs[k], 200.0), one) else {
                        continue;
                    };
                    let cos = -c.normal.dot(dirs[k]);
                    let (Body::Proximal | Body::Medial | Body::Distal) = c.body else {
                        continue;
                    };
                    // Side hits away from the ends and from grazing.
                    let ax = closed.axes[c.body.index()];
                    let along = (c.point - ax.start).dot(ax.direction());
                    if cos < 0.3
                        || along < 1.0
                        || along > ax.length() - 1.0
                        || c.normal.dot(ax.direction()).abs() > 1e-9
                    {
                        continue;
                    }
                    // Where two links nearly touch (the closed finger), the mesh of the other
                    // may come first within the bound.
                    switched += usize::from(m.body != c.body);
                    let n = ((TAU * ax.radius / 0.25) / 4.0).ceil() * 4.0;
                    let sagitta = ax.radius * (1.0 - (PI / n).cos());
                    let d = m.distance - c.distance;
                    let facet = (cos.acos() + PI / n).cos();
                    assert!(
                        d >= -1e-9 && d <= sagitta / facet + 1e-9,
                        "pose {pose}: mesh {} against closed form {} (sagitta {sagitta}, cos {cos})",
                        m.distance,
                        c.distance
                    );
                    worst = worst.max(d);
                    hits += 1;
                }
            }
        }
        assert!(hits > 10_000, "{hits} side hits compared");
        assert!(
            switched * 1000 < hits,
            "{switched} of {hits} hits on another link"
        );
        assert!(worst > 0.0, "the tessellation is not the closed form");
    }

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
