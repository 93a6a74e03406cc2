//! A laser line cut across its own link: the line's rays are parallel and lie in one plane
//! across the link's axis (x = const in the link frame), so the link's triangles that the plane
//! cuts are cut once into segments of the section, and each segment lies over the rays whose
//! offset along the line it spans. Casting each ray down the hierarchy instead meets the same
//! surface point to rounding, at several times the cost (docs/performance.md).
//!
//! The triangles are found by an index of the link's length in bins (each bin lists the
//! triangles whose x extent overlaps it), not by the hierarchy: its boxes are split along y and
//! z as well, and a walk by x alone opened about a thousand nodes a line.

use glam::DVec3;

use crate::exchange::TriangleMesh;

/// Which of a mesh's faces can be a ray's first hit from outside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Facing {
    /// Any: nothing is known of the mesh's winding beyond its total volume (a user's mesh).
    Both,
    /// Only those turned towards the ray: the mesh is closed shells each wound outwards (the
    /// procedural links, whose test pins it), and a ray from outside enters a shell where it
    /// first meets it.
    Outward,
}

/// One triangle's entry in a bin: its x extent, rounded outwards to single precision (the cut
/// checks the corners themselves; 12 bytes an entry), and its index in the mesh.
#[derive(Clone, Copy, Debug)]
struct Entry {
    lo: f32,
    hi: f32,
    triangle: u32,
}

/// The greatest single-precision value at or below `x`.
fn f32_below(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 > x { f.next_down() } else { f }
}

/// The least single-precision value at or above `x`.
fn f32_above(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x { f.next_up() } else { f }
}

/// A mesh's triangles binned along x, with what a cut needs of the mesh.
pub(crate) struct Sections {
    x0: f64,
    /// Bins per millimetre.
    scale: f64,
    /// Where each bin's entries start in `entries` (one more than the bins).
    starts: Vec<u32>,
    entries: Vec<Entry>,
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    facing: Facing,
}

/// At most this many bins (a mesh's triangles of zero x extent, or a few very long ones, make
/// no finer bins than its length over this).
const MOST_BINS: usize = 1 << 16;

impl Sections {
    /// The index of `m`. A bin is as long as the median x extent of the triangles, so that a
    /// triangle is listed in about two bins.
    pub fn new(m: &TriangleMesh, facing: Facing) -> Sections {
        let vertices: Vec<DVec3> = m.vertices.iter().map(|v| DVec3::from_array(*v)).collect();
        let extents: Vec<(f64, f64)> = m
            .triangles
            .iter()
            .map(|t| {
                let x = t.map(|i| vertices[i as usize].x);
                (x[0].min(x[1]).min(x[2]), x[0].max(x[1]).max(x[2]))
            })
            .collect();
        let x0 = extents.iter().map(|e| e.0).fold(f64::INFINITY, f64::min);
        let x1 = extents
            .iter()
            .map(|e| e.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let length = x1 - x0;
        let mut sizes: Vec<f64> = extents
            .iter()
            .map(|(lo, hi)| hi - lo)
            .filter(|d| *d > 0.0)
            .collect();
        let mut bins = if sizes.is_empty() || !(length > 0.0) {
            1
        } else {
            let mid = sizes.len() / 2;
            let (_, median, _) = sizes.select_nth_unstable_by(mid, f64::total_cmp);
            ((length / *median).ceil() as usize).clamp(1, MOST_BINS)
        };
        let scale_of = |bins: usize| {
            if length > 0.0 {
                bins as f64 / length
            } else {
                0.0
            }
        };
        let bin_of = |x: f64, bins: usize| (((x - x0) * scale_of(bins)) as usize).min(bins - 1);
        // A mesh of many long triangles and more short ones would list each long one in
        // thousands of bins: fewer bins, until the entries are at most a few a triangle.
        let budget = 4 * extents.len() as u64 + 64;
        while bins > 1 {
            let listed: u64 = extents
                .iter()
                .map(|&(lo, hi)| (bin_of(hi, bins) - bin_of(lo, bins) + 1) as u64)
                .sum();
            if listed <= budget {
                break;
            }
            bins /= 2;
        }
        let scale = scale_of(bins);
        let bin = |x: f64| bin_of(x, bins);
        // Counting sort of the entries by bin (at most `budget` of them, or one a triangle).
        let mut starts = vec![0u32; bins + 1];
        for &(lo, hi) in &extents {
            for at in bin(lo)..=bin(hi) {
                starts[at + 1] += 1;
            }
        }
        for at in 0..bins {
            starts[at + 1] += starts[at];
        }
        let mut fill = starts.clone();
        let mut entries = vec![
            Entry {
                lo: 0.0,
                hi: 0.0,
                triangle: 0,
            };
            starts[bins] as usize
        ];
        for (t, &(lo, hi)) in extents.iter().enumerate() {
            for at in bin(lo)..=bin(hi) {
                entries[fill[at] as usize] = Entry {
                    lo: f32_below(lo),
                    hi: f32_above(hi),
                    triangle: t as u32,
                };
                fill[at] += 1;
            }
        }
        Sections {
            x0,
            scale,
            starts,
            entries,
            vertices,
            triangles: m.triangles.clone(),
            facing,
        }
    }

    /// The nearest hits within `best` (each ray's limit, lowered to its hit) of parallel rays
    /// along unit `dir` (no x component) whose origins lie in order on one line in the plane
    /// x = `x`: `hit` gets the triangle each ray meets. False, with nothing cast, where the
    /// origins do not run along the line in order.
    ///
    /// A vertex is above the plane or not (on it or below); a triangle is cut where its corners
    /// differ, each such edge at one point computed from its two vertices in one order, so two
    /// triangles sharing an edge cut it at the same point and the section is watertight: no
    /// ray passes between two segments (a walk's edge tests need a tolerance for that). A face
    /// lying in the plane itself (a flat end at exactly x) is not cut: a ray along it grazes
    /// it, and the walk's tolerance may report that graze where the cut reports what lies
    /// beyond (a set of lines of measure zero).
    pub fn cut(
        &self,
        x: f64,
        dir: DVec3,
        origins: &[DVec3],
        best: &mut [f64],
        hit: &mut [u32],
    ) -> bool {
        debug_assert!(origins.len() == best.len() && origins.len() == hit.len());
        let (Some(&o0), Some(&last)) = (origins.first(), origins.last()) else {
            return true;
        };
        // Offsets along the line (increasing from the first origin to the last) and depths
        // along the rays, from the first origin.
        let mut along = DVec3::X.cross(dir).normalize();
        if (last - o0).dot(along) < 0.0 {
            along = -along;
        }
        let u: Vec<f64> = origins.iter().map(|o| (*o - o0).dot(along)).collect();
        if !u.iter().all(|u| u.is_finite()) || !u.is_sorted() {
            return false;
        }
        let w: Vec<f64> = origins.iter().map(|o| (*o - o0).dot(dir)).collect();
        // Where to start looking for the first ray at or past an offset: the rays' offsets in
        // cells of their mean spacing, each cell's first ray (in place of a binary search a
        // segment, which measured a quarter of the cut).
        let n = u.len();
        let span = u[n - 1];
        let per = if n > 1 && span > 0.0 {
            (n - 1) as f64 / span
        } else {
            0.0
        };
        let mut cells = vec![0u32; n + 1];
        {
            let mut i = 0;
            for (c, first) in cells.iter_mut().enumerate() {
                while i < n && u[i] * per < c as f64 {
                    i += 1;
                }
                *first = i as u32;
            }
        }
        let start = |u1: f64| {
            // One cell back, so that rounding of the cell never skips a ray.
            let c = (u1 * per).floor() - 1.0;
            let mut i = if c > 0.0 {
                cells[(c as usize).min(n)] as usize
            } else {
                0
            };
            while i < n && u[i] < u1 {
                i += 1;
            }
            i
        };
        let bins = self.starts.len() - 1;
        let at = (x - self.x0) * self.scale;
        if !(at >= 0.0) || self.entries.is_empty() {
            return true;
        }
        let bin = (at as usize).min(bins - 1);
        let v = &self.vertices;
        // Where the plane crosses the edge between vertices `a` and `b`, in the section's
        // offset and depth.
        let crossing = |a: u32, b: u32| {
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            let (p, q) = (v[a as usize], v[b as usize]);
            let c = p + (q - p) * ((x - p.x) / (q.x - p.x));
            ((c - o0).dot(along), (c - o0).dot(dir))
        };
        let entries = &self.entries[self.starts[bin] as usize..self.starts[bin + 1] as usize];
        for e in entries {
            if !(e.lo as f64 <= x && x <= e.hi as f64) {
                continue;
            }
            let c = self.triangles[e.triangle as usize];
            let [a, b, cc] = c.map(|i| v[i as usize]);
            let above = [a.x > x, b.x > x, cc.x > x];
            if above[0] == above[1] && above[1] == above[2] {
                continue;
            }
            if self.facing == Facing::Outward && (b - a).cross(cc - a).dot(dir) >= 0.0 {
                continue;
            }
            // The two edges whose ends lie either side.
            let mut ends = [(0.0, 0.0); 2];
            let mut m = 0;
            for k in 0..3 {
                let l = (k + 1) % 3;
                if above[k] != above[l] {
                    ends[m] = crossing(c[k], c[l]);
                    m += 1;
                }
            }
            debug_assert_eq!(m, 2);
            let [(u1, w1), (u2, w2)] = if ends[0].0 <= ends[1].0 {
                ends
            } else {
                [ends[1], ends[0]]
            };
            // A segment along the rays: its ends are other segments' ends too.
            if !(u2 > u1) {
                continue;
            }
            let slope = (w2 - w1) / (u2 - u1);
            for i in start(u1)..n {
                if u[i] > u2 {
                    break;
                }
                let t = w1 + slope * (u[i] - u1) - w[i];
                if t > 0.0 && t < best[i] {
                    best[i] = t;
                    hit[i] = e.triangle;
                }
            }
        }
        true
    }

    /// Triangle `k`'s unit normal turned against `dir`: as the hierarchy's cast gives it.
    pub fn normal_against(&self, k: u32, dir: DVec3) -> DVec3 {
        let [a, b, c] = self.triangles[k as usize].map(|i| self.vertices[i as usize]);
        let n = (b - a).cross(c - a).normalize();
        if n.dot(dir) > 0.0 { -n } else { n }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use std::f64::consts::{PI, TAU};

    use rand::Rng;

    use crate::instrument::as_built_mesh;
    use crate::scenario::{AsBuilt, PhalanxGeometry};
    use crate::{Phalanx, rng};

    /// A link drawn as the nominal cylinder (radius 8 mm, 30 mm long), tessellated every
    /// 0.25 mm, and its azimuths.
    fn nominal_tube() -> (TriangleMesh, f64) {
        let g = PhalanxGeometry {
            length_mm: 30.0,
            radius_mm: 8.0,
            mass_g: 7.0,
            as_built: AsBuilt {
                tessellation_mm: 0.25,
                ..Default::default()
            },
            mesh: None,
            pin: Default::default(),
        };
        let m = as_built_mesh(Phalanx::Medial, &g, &mut rng::stream(1, "test/section", 0));
        let n_phi = ((TAU * 8.0 / 0.25) / 4.0).ceil() * 4.0;
        (m, n_phi)
    }

    #[test]
    fn a_line_in_the_plane_of_a_ring_meets_the_tube_without_a_gap() {
        // The plane through a ring of vertices (the cut's degenerate case: every corner of
        // that ring on the plane) and planes between rings; rays down y from 40 mm, across the
        // whole section. Every ray within the inscribed circle's radius hits, between the
        // depths of the circle and of the inscribed circle; every ray beyond the radius misses.
        let (m, n_phi) = nominal_tube();
        let ring_x = m.vertices[(n_phi as usize) * 7][0];
        let mut r = rng::stream(2, "test/section/lines", 0);
        for facing in [Facing::Outward, Facing::Both] {
            let sections = Sections::new(&m, facing);
            for x in [ring_x, ring_x + 0.1, r.random_range(1.0..29.0)] {
                let origins: Vec<DVec3> = (0..=2000)
                    .map(|i| DVec3::new(x, 40.0, -10.0 + i as f64 * 0.01))
                    .collect();
                let mut best = vec![100.0; origins.len()];
                let mut hit = vec![u32::MAX; origins.len()];
                let dir = DVec3::NEG_Y;
                assert!(sections.cut(x, dir, &origins, &mut best, &mut hit));
                let inscribed = 8.0 * (PI / n_phi).cos();
                for (o, (t, k)) in origins.iter().zip(best.iter().zip(&hit)) {
                    let z = o.z;
                    if z.abs() < inscribed - 1e-9 {
                        assert_ne!(*k, u32::MAX, "a gap at z = {z} in the plane x = {x}");
                        // The polygon lies between its inscribed circle and the circle.
                        let outer = 40.0 - (64.0 - z * z).sqrt();
                        let inner = 40.0 - (inscribed * inscribed - z * z).sqrt();
                        assert!(
                            *t >= outer - 1e-9 && *t <= inner + 1e-9,
                            "z = {z}: {t} against {outer}–{inner}"
                        );
                        let n = sections.normal_against(*k, dir);
                        assert!(n.dot(-dir) >= 0.0);
                    } else if z.abs() > 8.0 + 1e-9 {
                        assert_eq!(*k, u32::MAX, "z = {z}");
                    }
                }
            }
        }
    }

    #[test]
    fn long_slivers_among_short_triangles_keep_the_index_a_few_entries_a_triangle() {
        // Regression: the bins were as long as the median triangle, so a mesh whose short
        // triangles outnumber its long slivers (near-flat caps beside sides one triangle long)
        // listed every sliver in up to 65 536 bins: 2 000 slivers made 131 M entries.
        let mut m = TriangleMesh::default();
        let mut push = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
            let i = m.vertices.len() as u32;
            m.vertices.extend([a, b, c]);
            m.triangles.push([i, i + 1, i + 2]);
        };
        for k in 0..3000 {
            let y = k as f64 * 0.01;
            push([0.0, y, 0.0], [1e-4, y, 1.0], [0.0, y + 0.01, 0.0]);
        }
        for k in 0..2000 {
            let z = k as f64 * 0.01;
            push([0.0, 5.0, z], [40.0, 5.0, z], [40.0, 5.0, z + 0.01]);
        }
        let sections = Sections::new(&m, Facing::Both);
        let n = m.triangles.len();
        assert!(
            sections.entries.len() <= 4 * n + 64,
            "{} entries",
            sections.entries.len()
        );
        // Still an index: a line at x = 20 finds the slivers, as each ray's own test does.
        let origins: Vec<DVec3> = (0..50)
            .map(|i| DVec3::new(20.0, 10.0, i as f64 * 0.4 + 0.002))
            .collect();
        let (mut best, mut hit) = (vec![100.0; 50], vec![u32::MAX; 50]);
        assert!(sections.cut(20.0, DVec3::NEG_Y, &origins, &mut best, &mut hit));
        // At x = 20 the sliver from z = k/100 covers z to z + 0.005, in the plane y = 5.
        for (o, t) in origins.iter().zip(&best) {
            assert!((t - 5.0).abs() < 1e-9, "z = {}: {t}", o.z);
        }
    }

    #[test]
    fn origins_out_of_order_are_refused() {
        let (m, _) = nominal_tube();
        let sections = Sections::new(&m, Facing::Outward);
        let origins = [
            DVec3::new(5.0, 40.0, 0.0),
            DVec3::new(5.0, 40.0, 1.0),
            DVec3::new(5.0, 40.0, 0.5),
        ];
        let (mut best, mut hit) = ([100.0; 3], [u32::MAX; 3]);
        assert!(!sections.cut(5.0, DVec3::NEG_Y, &origins, &mut best, &mut hit));
        assert_eq!(best, [100.0; 3]);
    }
}
