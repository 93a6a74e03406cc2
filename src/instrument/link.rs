//! The links as built: the surface each scanner sees, in the link frame (origin on the
//! proximal pin axis, x towards the next pin, z along the pin axis, y to the palm; mm).
//!
//! A link is the nominal cylinder (cast in closed form, `scene.rs`), a procedural as-built
//! surface tessellated from `[phalanges.<name>.as_built]`, or the user's mesh. Meshes are cast
//! through the hierarchy of boxes below, four rays at a time, after a test against the mesh's
//! bounding box in the link frame, which most rays of a scan miss; a laser line across its own
//! link is cut along its plane instead (`section.rs`).
//!
//! The procedural body is r(x, azimuth) about a centre line, azimuth measured about x from +y
//! (palmar) towards +z, sampled on a grid of about `tessellation_mm` and closed by two fans; a
//! tongue is that body cut to its width. A fork's prongs and the pin bosses are closed shells of
//! their own, overlapping the body: the link is the union, and a ray's nearest hit on any shell
//! is where it enters it. The pins' offsets and clearance place the body in its link frame
//! (`Links::body_origin`, `physics::mechanism`), not here. What it does not model: fillets at
//! the bosses' feet, the pin holes (a link shows none: as if capped by its boss or hidden in the
//! fork), and a chamfer or round on any outside edge.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use glam::DVec3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use wide::f64x4;

use super::section::{Facing, Sections};
use crate::exchange::TriangleMesh;
use crate::rng;
use crate::scenario::{AsBuilt, LinkAxis, PhalanxGeometry, Scenario};
use crate::{PerPhalanx, Phalanx};

/// A link's mesh ready to be cast against, in the link frame: its triangles under a bounding
/// volume hierarchy.
pub struct LinkBody {
    bvh: Bvh,
    /// Its triangles binned along the link, for a laser line's cut (`section.rs`).
    sections: Sections,
}

/// The finger's links as the scanners see them: `None` where a phalanx is the nominal
/// cylinder.
#[derive(Clone, Default)]
pub struct Links {
    pub bodies: PerPhalanx<Option<Arc<LinkBody>>>,
    /// Where each body's own frame (its drawing's origin on the nominal axis) sits in its link
    /// frame, mm: minus the pin's offset (`[phalanges.<name>.pin] offset_mm`), zero nominally.
    pub body_origin: PerPhalanx<DVec3>,
}

/// The hierarchies of a scenario's links, built once and refitted for each seed
/// ([`Links::from_templates`]): each user mesh as loaded; each as-built link drawn without its
/// random form error, whose hundredths of a millimetre move the vertices of a mesh of the same
/// triangles. Every seed's links are made from these, so the tree does not depend on the
/// seed, and a study's trials share it (a build is most of making paper.toml's links, a refit
/// a tenth of it: docs/performance.md).
#[derive(Clone, Default)]
pub struct LinkTemplates {
    /// Per phalanx, the geometry the template was made for ([`template_key`]) and its body.
    bodies: PerPhalanx<Option<(PhalanxGeometry, Arc<LinkBody>)>>,
}

impl std::fmt::Debug for LinkTemplates {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let triangles = self
            .bodies
            .values()
            .map(|b| b.as_ref().map(|(_, b)| b.triangles()))
            .collect::<Vec<_>>();
        f.debug_struct("LinkTemplates")
            .field("triangles", &triangles)
            .finish()
    }
}

impl LinkTemplates {
    pub fn from_scenario(s: &Scenario) -> LinkTemplates {
        LinkTemplates {
            bodies: per_phalanx_in_parallel(|p| template(p, &s.phalanges[p])),
        }
    }
}

/// `f` of each phalanx, the three side by side (each link is made from its own drawing and
/// stream alone, so the order changes nothing).
fn per_phalanx_in_parallel<T: Send>(f: impl Fn(Phalanx) -> T + Sync) -> PerPhalanx<T> {
    let [a, b, c] = Phalanx::ALL;
    let (x, (y, z)) = rayon::join(|| f(a), || rayon::join(|| f(b), || f(c)));
    PerPhalanx::from_array([x, y, z])
}

/// What a link's template depends on: its drawing without the random form error's size, and
/// without what does not shape the mesh (its mass, its pins).
fn template_key(g: &PhalanxGeometry) -> PhalanxGeometry {
    let mut key = g.clone();
    key.as_built.form_error_rms_mm = 0.0;
    key.mass_g = 0.0;
    key.pin = Default::default();
    key
}

/// Phalanx `p`'s template: its user mesh, or its as-built mesh without the form error; None
/// for the nominal cylinder.
fn template(p: Phalanx, g: &PhalanxGeometry) -> Option<(PhalanxGeometry, Arc<LinkBody>)> {
    let key = template_key(g);
    if let Some(m) = g.mesh.as_ref().and_then(|m| m.triangles.as_ref()) {
        return Some((key, Arc::new(LinkBody::new(m))));
    }
    if g.as_built.is_nominal() {
        return None;
    }
    // No form error: the field draws nothing from the stream.
    let body = LinkBody::outward(&procedural(p, &key, 0));
    Some((key, Arc::new(body)))
}

impl Links {
    /// Every link the nominal cylinder.
    pub fn nominal() -> Links {
        Links::default()
    }

    /// The links of `s` for the acquisitions of `seed`: each user mesh as loaded, each as-built
    /// link tessellated with its random form error drawn from `instrument/as_built/<phalanx>`
    /// (so every instrument of one seed sees the same finger, and each Monte-Carlo trial a
    /// new one made to the same drawing). [`Links::from_templates`] of the scenario's own
    /// templates.
    pub fn from_scenario(s: &Scenario, seed: u64) -> Links {
        Links::from_templates(s, &LinkTemplates::from_scenario(s), seed)
    }

    /// [`Links::from_scenario`] from hierarchies already built for `s`: each as-built link's
    /// template refitted to this seed's mesh (the same tree, its boxes made anew about the
    /// moved vertices). A template made for another drawing of a link is not used: that link
    /// is built from its own mesh, with the result [`Links::from_scenario`] gives.
    pub fn from_templates(s: &Scenario, templates: &LinkTemplates, seed: u64) -> Links {
        let bodies = per_phalanx_in_parallel(|p| {
            let g = &s.phalanges[p];
            let own;
            let template = match &templates.bodies[p] {
                Some((key, body)) if *key == template_key(g) => body,
                _ => {
                    own = template(p, g)?;
                    &own.1
                }
            };
            let user_mesh = g.mesh.as_ref().and_then(|m| m.triangles.as_ref()).is_some();
            if user_mesh || g.as_built.form_error_rms_mm == 0.0 {
                // The link is the template's: no draw makes it differ from seed to seed.
                return Some(template.clone());
            }
            let mesh = procedural(p, g, seed);
            Some(Arc::new(LinkBody {
                bvh: template.bvh.refit(&mesh).unwrap_or_else(|| Bvh::new(&mesh)),
                sections: Sections::new(&mesh, Facing::Outward),
            }))
        });
        Links {
            bodies,
            body_origin: PerPhalanx::from_fn(|p| body_origin(&s.phalanges[p])),
        }
    }

    /// Every link as a mesh (the nominal ones tessellated at the default edge): what
    /// `digitus mesh` writes and the recording shows.
    /// Each in its link frame: displaced from its pins by the pin offset.
    pub fn meshes(s: &Scenario, seed: u64) -> PerPhalanx<TriangleMesh> {
        PerPhalanx::from_fn(|p: Phalanx| {
            let g = &s.phalanges[p];
            let mut m = match g.mesh.as_ref().and_then(|m| m.triangles.as_ref()) {
                Some(m) => (**m).clone(),
                None => procedural(p, g, seed),
            };
            let o = body_origin(g);
            if o != DVec3::ZERO {
                for v in &mut m.vertices {
                    *v = (DVec3::from_array(*v) + o).to_array();
                }
            }
            m
        })
    }
}

/// Where the body's own frame sits in the link frame, mm: the pins are at `offset_mm` from the
/// body's axis, so the body is at minus that from the pins.
fn body_origin(g: &PhalanxGeometry) -> DVec3 {
    let [x, y] = g.pin.offset_mm;
    -DVec3::new(x, y, 0.0)
}

/// Phalanx `p`'s as-built surface for `seed`, its form error drawn from the stream keyed
/// `instrument/as_built/<phalanx>`.
fn procedural(p: Phalanx, g: &PhalanxGeometry, seed: u64) -> TriangleMesh {
    let mut r = rng::stream(seed, &format!("instrument/as_built/{p}"), 0);
    as_built_mesh(p, g, &mut r)
}

impl Links {
    /// [`Links::meshes`] for a person to look at: the procedural links tessellated no finer
    /// than 1 mm (a sixteenth of the triangles at the default 0.25 mm; the features keep their
    /// shape, the layer waviness blurs), a user's mesh as read.
    pub fn display_meshes(s: &Scenario, seed: u64) -> PerPhalanx<TriangleMesh> {
        let mut coarse = s.clone();
        for p in Phalanx::ALL {
            let a = &mut coarse.phalanges[p].as_built;
            a.tessellation_mm = a.edge_mm().max(1.0);
        }
        Links::meshes(&coarse, seed)
    }
}

impl LinkBody {
    /// The link of any closed mesh (a user's: its winding is known only to enclose a positive
    /// volume).
    pub fn new(m: &TriangleMesh) -> LinkBody {
        LinkBody::facing(m, Facing::Both)
    }

    /// The link of a mesh of closed shells each wound outwards (the procedural links): a laser
    /// line's cut skips the faces turned away from its rays, which no ray from outside meets
    /// first.
    pub fn outward(m: &TriangleMesh) -> LinkBody {
        LinkBody::facing(m, Facing::Outward)
    }

    fn facing(m: &TriangleMesh, facing: Facing) -> LinkBody {
        LinkBody {
            bvh: Bvh::new(m),
            sections: Sections::new(m, facing),
        }
    }

    /// Entry distance and outward normal of the ray from `o` along unit `d` (starting outside
    /// the link), link frame; within `max`.
    pub fn cast(&self, o: DVec3, d: DVec3, max: f64) -> Option<(f64, DVec3)> {
        self.bvh.cast(o, d, max)
    }

    /// [`LinkBody::cast`] for four rays at once, each its own `max`, rays (link frame) and
    /// answers in lanes: where each ray hits (all bits set), its distance there (its `max`
    /// where it misses), and the normal facing it (zero where it misses).
    pub(crate) fn cast4_lanes(&self, rays: &Rays4, max: f64x4) -> (f64x4, f64x4, [f64x4; 3]) {
        self.bvh.cast4_lanes(rays, max)
    }

    /// The nearest hits of parallel rays along unit `dir` whose origins lie in order on one
    /// line in the plane x = `x`, link frame (a laser line across this link): each ray's
    /// normal facing it where it hits, its distance in `max` (each ray's limit, lowered to its
    /// hit). None where the rays are not so (then nothing is cast).
    pub(crate) fn cast_section(
        &self,
        x: f64,
        dir: DVec3,
        origins: &[DVec3],
        max: &mut [f64],
    ) -> Option<Vec<Option<DVec3>>> {
        let mut hit = vec![u32::MAX; origins.len()];
        if !self.sections.cut(x, dir, origins, max, &mut hit) {
            return None;
        }
        Some(
            hit.iter()
                .map(|&k| (k != u32::MAX).then(|| self.sections.normal_against(k, dir)))
                .collect(),
        )
    }

    /// The link's bounds, link frame (its hierarchy's root box): None for a mesh without
    /// triangles.
    pub(crate) fn bounds(&self) -> Option<(DVec3, DVec3)> {
        if self.bvh.triangles.is_empty() {
            return None;
        }
        self.bvh.nodes.first().map(|n| (n.lo, n.hi))
    }

    /// Whether `p` is inside the link's bounds (the scanners' test for a head inside a body).
    pub fn bounds_contain(&self, p: DVec3) -> bool {
        self.bounds()
            .is_some_and(|(lo, hi)| p.cmpge(lo).all() && p.cmple(hi).all())
    }

    pub fn triangles(&self) -> usize {
        self.bvh.triangles.len()
    }
}

/// One node of the hierarchy: its bounds, and either two children (`first`, `first + 1`; the
/// nodes are stored so; split along `axis`, the lower half first) or, for a leaf, `count`
/// triangles from `first`.
#[derive(Clone, Copy, Debug)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    first: u32,
    count: u16,
    axis: u16,
}

/// A triangle as its corner and two edges (Möller–Trumbore's form).
#[derive(Clone, Copy, Debug)]
struct Tri {
    a: DVec3,
    e1: DVec3,
    e2: DVec3,
}

/// Four rays by coordinate, a ray a lane: how the four-ray casts take them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rays4 {
    pub(crate) ox: f64x4,
    pub(crate) oy: f64x4,
    pub(crate) oz: f64x4,
    pub(crate) dx: f64x4,
    pub(crate) dy: f64x4,
    pub(crate) dz: f64x4,
}

/// Four vectors by coordinate: x, y and z each in a lane a vector.
pub(crate) fn by_coordinate(v: &[DVec3; 4]) -> [f64x4; 3] {
    std::array::from_fn(|c| f64x4::new(v.map(|p| p[c])))
}

impl Rays4 {
    pub(crate) fn new(o: &[DVec3; 4], d: &[DVec3; 4]) -> Rays4 {
        let ([ox, oy, oz], [dx, dy, dz]) = (by_coordinate(o), by_coordinate(d));
        Rays4 {
            ox,
            oy,
            oz,
            dx,
            dy,
            dz,
        }
    }

    /// Ray `k`'s direction.
    fn dir(&self, k: usize) -> DVec3 {
        DVec3::new(
            self.dx.to_array()[k],
            self.dy.to_array()[k],
            self.dz.to_array()[k],
        )
    }
}

/// The triangles of a mesh under a binary hierarchy of boxes, split by the surface-area
/// heuristic ([`split`]) down to [`LEAF`] triangles.
///
/// Its own rather than parry's `TriMesh`: on paper.toml's as-built finger (233 000 triangles)
/// parry's general BVH walk (a generic box cast at every node) was half of a run, which took
/// 2.36 s against 2.02 s with this one walking one ray at a time; walking four rays together
/// in `f64x4` and eight triangles a leaf gain another 1.2× each (docs/performance.md). It is
/// checked against parry's cast on random rays in the tests below.
struct Bvh {
    nodes: Vec<Node>,
    triangles: Vec<Tri>,
    /// Each stored triangle's index in the mesh it was built from, and that mesh's triangles
    /// (corner indices): what [`Bvh::refit`] needs.
    source: Vec<u32>,
    mesh_triangles: Vec<[u32; 3]>,
}

/// Triangles per leaf: measured on paper.toml's scans, 8 beats 2, 4, 16 and 32 (laser 1.44, 1.60,
/// 1.70, 1.67 M rays/s against 1.72 at 8).
const LEAF: usize = 8;

/// How far past its edges, as a share of its barycentric extent, a ray still meets a triangle:
/// a nanometre of a millimetre-sized facet, far below any instrument's resolution, and far
/// above the rounding of the edge tests (1e-16).
const EDGE: f64 = 1e-9;

/// Bins per axis of the surface-area heuristic.
const BINS: usize = 16;

/// Below this depth the hierarchy splits at the median: the heuristic may peel a few triangles
/// off at a time, the median halves, so a walk's stack of [`STACK`] entries always suffices
/// (at most 5 M triangles: 32 + 20 levels).
const SAH_DEPTH: usize = 32;

/// Entries of a walk's stack: a walk pops one node and pushes at most two, so it holds at most
/// one more than the hierarchy's depth.
const STACK: usize = 64;

// The depth: SAH_DEPTH levels of the heuristic, then halving down to LEAF triangles from at most
// MAX_MESH_TRIANGLES (the bosses' few hundred are far inside the margin).
const _: () =
    assert!(SAH_DEPTH + (crate::scenario::MAX_MESH_TRIANGLES / LEAF).ilog2() as usize + 2 <= STACK);

/// A triangle while the hierarchy is built: its centroid, bounds and index in the mesh (the
/// building moves these 80 bytes, not the triangle itself: with the whole triangle, 168 bytes
/// a move, the build was memory-bound at 1.2 M triangles/s; docs/performance.md).
#[derive(Clone, Copy)]
struct Building {
    centroid: DVec3,
    lo: DVec3,
    hi: DVec3,
    index: u32,
}

/// Half the surface area of the box `lo`–`hi`.
fn half_area(lo: DVec3, hi: DVec3) -> f64 {
    let d = hi - lo;
    d.x * d.y + d.y * d.z + d.z * d.x
}

/// Splits `part` (centroids within `clo`–`chi`) in two, reordering it so the lower part comes
/// first: the split axis and the lower part's length. The split is the binned surface-area
/// heuristic's ([`BINS`] bins of the centroids a axis, the plane between two bins that least
/// makes area × triangles summed over both sides), or the median along the longest axis where
/// every centroid falls in one bin or below [`SAH_DEPTH`] (so that no mesh, however uneven, makes
/// the hierarchy deeper than a walk's stack). On paper.toml's links it casts faster than the
/// median split in most pairings and costs more to build (docs/performance.md). The three
/// axes are binned in one pass over the triangles.
fn split(part: &mut [Building], clo: DVec3, chi: DVec3, depth: usize) -> (usize, usize) {
    let n = part.len();
    let ext = chi - clo;
    let scale = DVec3::new(
        BINS as f64 / ext.x,
        BINS as f64 / ext.y,
        BINS as f64 / ext.z,
    );
    let bin =
        |c: DVec3, axis: usize| (((c[axis] - clo[axis]) * scale[axis]) as usize).min(BINS - 1);
    let binned: [bool; 3] = std::array::from_fn(|axis| ext[axis] > 0.0 && depth < SAH_DEPTH);
    let mut count = [[0usize; BINS]; 3];
    let mut blo = [[DVec3::INFINITY; BINS]; 3];
    let mut bhi = [[DVec3::NEG_INFINITY; BINS]; 3];
    if binned.iter().any(|&b| b) {
        for t in part.iter() {
            for axis in 0..3 {
                if !binned[axis] {
                    continue;
                }
                let b = bin(t.centroid, axis);
                count[axis][b] += 1;
                blo[axis][b] = blo[axis][b].min(t.lo);
                bhi[axis][b] = bhi[axis][b].max(t.hi);
            }
        }
    }
    let mut best: Option<(f64, usize, usize)> = None;
    for axis in 0..3 {
        if !binned[axis] {
            continue;
        }
        let (count, blo, bhi) = (&count[axis], &blo[axis], &bhi[axis]);
        // The cost of bins k.. as one side, from the top down.
        let mut upper = [0.0; BINS];
        let (mut lo, mut hi, mut m) = (DVec3::INFINITY, DVec3::NEG_INFINITY, 0usize);
        for k in (1..BINS).rev() {
            m += count[k];
            lo = lo.min(blo[k]);
            hi = hi.max(bhi[k]);
            upper[k] = if m > 0 {
                half_area(lo, hi) * m as f64
            } else {
                0.0
            };
        }
        let (mut lo, mut hi, mut m) = (DVec3::INFINITY, DVec3::NEG_INFINITY, 0usize);
        for k in 0..BINS - 1 {
            m += count[k];
            lo = lo.min(blo[k]);
            hi = hi.max(bhi[k]);
            if m == 0 || m == n {
                continue;
            }
            let cost = half_area(lo, hi) * m as f64 + upper[k + 1];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, k + 1));
            }
        }
    }
    let Some((_, axis, first_upper)) = best else {
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = n / 2;
        // Ties broken by the triangle's index, so the halves do not depend on how the standard
        // library's selection orders equal keys.
        part.select_nth_unstable_by(mid, |p, q| {
            p.centroid[axis]
                .total_cmp(&q.centroid[axis])
                .then(p.index.cmp(&q.index))
        });
        return (axis, mid);
    };
    let mut mid = 0;
    for j in 0..n {
        if bin(part[j].centroid, axis) < first_upper {
            part.swap(mid, j);
            mid += 1;
        }
    }
    (axis, mid)
}

/// The triangles of `m` in the order `source` gives, as corner and edges.
fn stored_triangles(m: &TriangleMesh, source: &[u32]) -> Vec<Tri> {
    let v = |i: u32| DVec3::from_array(m.vertices[i as usize]);
    source
        .iter()
        .map(|&t| {
            let [i, j, k] = m.triangles[t as usize];
            let (a, b, c) = (v(i), v(j), v(k));
            Tri {
                a,
                e1: b - a,
                e2: c - a,
            }
        })
        .collect()
}

impl Bvh {
    fn new(m: &TriangleMesh) -> Bvh {
        let v = |i: u32| DVec3::from_array(m.vertices[i as usize]);
        let mut order: Vec<Building> = m
            .triangles
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let (a, b, c) = (v(t[0]), v(t[1]), v(t[2]));
                Building {
                    centroid: (a + b + c) / 3.0,
                    lo: a.min(b).min(c),
                    hi: a.max(b).max(c),
                    index: i as u32,
                }
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * order.len() / LEAF + 1);
        nodes.push(Node {
            lo: DVec3::ZERO,
            hi: DVec3::ZERO,
            first: 0,
            count: 0,
            axis: 0,
        });
        let mut work = vec![(0usize, 0usize, order.len(), 0usize)];
        while let Some((at, start, end, depth)) = work.pop() {
            let part = &mut order[start..end];
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            let (mut clo, mut chi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            for t in part.iter() {
                lo = lo.min(t.lo);
                hi = hi.max(t.hi);
                clo = clo.min(t.centroid);
                chi = chi.max(t.centroid);
            }
            // A hair larger than the triangles, so a ray along a face's plane is not lost to
            // rounding in the slab test.
            let pad = DVec3::splat(1e-9 * (hi - lo).max_element().max(1.0));
            nodes[at].lo = lo - pad;
            nodes[at].hi = hi + pad;
            if part.len() <= LEAF {
                nodes[at].first = start as u32;
                nodes[at].count = part.len() as u16;
                continue;
            }
            let (axis, mid) = split(part, clo, chi, depth);
            let left = nodes.len();
            for _ in 0..2 {
                nodes.push(Node {
                    lo: DVec3::ZERO,
                    hi: DVec3::ZERO,
                    first: 0,
                    count: 0,
                    axis: 0,
                });
            }
            nodes[at].first = left as u32;
            nodes[at].axis = axis as u16;
            work.push((left + 1, start + mid, end, depth + 1));
            work.push((left, start, start + mid, depth + 1));
        }
        let source: Vec<u32> = order.iter().map(|t| t.index).collect();
        Bvh {
            nodes,
            triangles: stored_triangles(m, &source),
            source,
            mesh_triangles: m.triangles.clone(),
        }
    }

    /// This tree over `m`, a mesh of the same triangles as the one it was built from with its
    /// vertices moved: the triangles' order and the nodes kept, every box made anew from the
    /// leaves up, as a build of this tree would make it (the same padding). Casts give the
    /// nearest hit on `m` whatever the move; a large one only makes the tree slower. None if
    /// `m`'s triangles differ.
    fn refit(&self, m: &TriangleMesh) -> Option<Bvh> {
        if self.triangles.is_empty()
            || m.triangles != self.mesh_triangles
            || m.vertices.len() <= m.triangles.iter().flatten().copied().max().unwrap_or(0) as usize
        {
            return None;
        }
        let v = |i: u32| DVec3::from_array(m.vertices[i as usize]);
        let mut nodes = self.nodes.clone();
        // Unpadded bounds; every child is stored after its parent.
        let mut bounds = vec![(DVec3::INFINITY, DVec3::NEG_INFINITY); nodes.len()];
        for at in (0..nodes.len()).rev() {
            let n = nodes[at];
            let (lo, hi) = if n.count > 0 {
                let start = n.first as usize;
                self.source[start..start + n.count as usize].iter().fold(
                    (DVec3::INFINITY, DVec3::NEG_INFINITY),
                    |(lo, hi), &t| {
                        let [i, j, k] = m.triangles[t as usize];
                        let (a, b, c) = (v(i), v(j), v(k));
                        (lo.min(a.min(b).min(c)), hi.max(a.max(b).max(c)))
                    },
                )
            } else {
                let (l, r) = (bounds[n.first as usize], bounds[n.first as usize + 1]);
                (l.0.min(r.0), l.1.max(r.1))
            };
            bounds[at] = (lo, hi);
            let pad = DVec3::splat(1e-9 * (hi - lo).max_element().max(1.0));
            nodes[at].lo = lo - pad;
            nodes[at].hi = hi + pad;
        }
        Some(Bvh {
            nodes,
            triangles: stored_triangles(m, &self.source),
            source: self.source.clone(),
            mesh_triangles: self.mesh_triangles.clone(),
        })
    }

    /// The nearest hit of the ray within `max`: distance and the normal facing the ray. The
    /// ray in all four lanes of [`Bvh::cast4`], so one ray and four give the same answer.
    fn cast(&self, o: DVec3, d: DVec3, max: f64) -> Option<(f64, DVec3)> {
        self.cast4(&[o; 4], &[d; 4], [max; 4])[0]
    }

    /// The nearest hits of four rays, each within its `max`, walked down the hierarchy
    /// together: a node is opened when any ray meets its box, nearer child first (for the
    /// nearest ray). The rays of a laser line or of neighbouring pixels meet the same boxes,
    /// so one walk serves four rays. Each lane's answer is the nearest triangle it meets,
    /// whatever the others do (a tie between two triangles at one distance, on a shared edge,
    /// goes to the one walked first).
    fn cast4(&self, o: &[DVec3; 4], d: &[DVec3; 4], max: [f64; 4]) -> [Option<(f64, DVec3)>; 4] {
        let (hit, best, normal) = self.cast4_lanes(&Rays4::new(o, d), f64x4::new(max));
        let hit = hit.to_bitmask();
        let (best, normal) = (best.to_array(), normal.map(|n| n.to_array()));
        std::array::from_fn(|k| {
            (hit & (1 << k) != 0).then(|| {
                (
                    best[k],
                    DVec3::new(normal[0][k], normal[1][k], normal[2][k]),
                )
            })
        })
    }

    /// [`Bvh::cast4`] with the rays and answers in lanes: where each ray hits (all bits set),
    /// its distance there (its `max` where it misses), and the normal facing it (zero where it
    /// misses).
    fn cast4_lanes(&self, rays: &Rays4, max: f64x4) -> (f64x4, f64x4, [f64x4; 3]) {
        let Rays4 {
            ox,
            oy,
            oz,
            dx,
            dy,
            dz,
        } = *rays;
        let one = f64x4::ONE;
        let (ix, iy, iz) = (one / dx, one / dy, one / dz);
        let zero = f64x4::ZERO;
        let inf = f64x4::splat(f64::INFINITY);
        let mut best = max;
        let mut hit = f64x4::splat(-1.0);
        // The distance at which each ray enters `n`'s box, or infinity where it misses.
        // (lo − o)·(1/d), not lo·(1/d) − o·(1/d): a ray with no component along an axis (every
        // laser ray has none along its link) gets ±∞ there, where the fused form gives
        // ∞ − ∞; and one with a component of rounding size (1e-17) gets o/d of 1e19, whose
        // rounding alone is a thousand millimetres in the fused form.
        let slab = |n: &Node, best: f64x4| {
            let s = f64x4::splat;
            let (ax, bx) = ((s(n.lo.x) - ox) * ix, (s(n.hi.x) - ox) * ix);
            let (ay, by) = ((s(n.lo.y) - oy) * iy, (s(n.hi.y) - oy) * iy);
            let (az, bz) = ((s(n.lo.z) - oz) * iz, (s(n.hi.z) - oz) * iz);
            let near = ax
                .fast_min(bx)
                .fast_max(ay.fast_min(by))
                .fast_max(az.fast_min(bz))
                .fast_max(zero);
            let far = ax
                .fast_max(bx)
                .fast_min(ay.fast_max(by))
                .fast_min(az.fast_max(bz))
                .fast_min(best);
            // A NaN (a ray in a box face's plane along an axis it has no component on, a set
            // of measure zero) makes the test fail.
            near.simd_le(far).select(near, inf)
        };
        // The children in the order the rays meet them: the lower half first where the first
        // ray runs up the split axis.
        let first = rays.dir(0);
        let ascending = [first.x >= 0.0, first.y >= 0.0, first.z >= 0.0];
        let meets = |t: f64x4| t.simd_lt(inf).any();
        // Each entry keeps the distances at which its rays enter its box: by the time it is
        // popped the rays may all have hit something nearer, and then it is skipped.
        let mut stack = [(0u32, inf); STACK];
        let mut top = 0;
        let root = slab(&self.nodes[0], best);
        if meets(root) {
            stack[0] = (0, root);
            top = 1;
        }
        while top > 0 {
            top -= 1;
            let (at, entry) = stack[top];
            if !entry.simd_lt(best).any() {
                continue;
            }
            let n = &self.nodes[at as usize];
            if n.count > 0 {
                let start = n.first as usize;
                for k in start..start + n.count as usize {
                    let t = &self.triangles[k];
                    let s = f64x4::splat;
                    let (e1x, e1y, e1z) = (s(t.e1.x), s(t.e1.y), s(t.e1.z));
                    let (e2x, e2y, e2z) = (s(t.e2.x), s(t.e2.y), s(t.e2.z));
                    // Möller–Trumbore: p = d × e2, det = e1 · p, s = o − a, q = s × e1.
                    let px = dy * e2z - e2y * dz;
                    let py = dz * e2x - e2z * dx;
                    let pz = dx * e2y - e2x * dy;
                    let det = e1x * px + e1y * py + e1z * pz;
                    // Tested before dividing by the determinant, against its magnitude (a
                    // division a triangle was most of the test, and few triangles are hit),
                    // and with the edges widened by `EDGE` of the triangle: a ray through a
                    // shared edge would otherwise be refused by both triangles' rounding, and
                    // the laser's rays, parallel to the rings of a link's tessellation, run
                    // along its edges (4 in 10 000 hits went through to the far side).
                    let sign = det & f64x4::splat(-0.0);
                    let size = det ^ sign;
                    let slack = size * f64x4::splat(EDGE);
                    let (sx, sy, sz) = (ox - s(t.a.x), oy - s(t.a.y), oz - s(t.a.z));
                    let u = (sx * px + sy * py + sz * pz) ^ sign;
                    let qx = sy * e1z - e1y * sz;
                    let qy = sz * e1x - e1z * sx;
                    let qz = sx * e1y - e1x * sy;
                    let v = (dx * qx + dy * qy + dz * qz) ^ sign;
                    let along = e2x * qx + e2y * qy + e2z * qz;
                    let ok = size.simd_gt(zero)
                        & (u + slack).simd_ge(zero)
                        & (v + slack).simd_ge(zero)
                        & (u + v).simd_le(size + slack)
                        & (along ^ sign).simd_gt(zero);
                    if ok.any() {
                        let dist = along * (one / det);
                        let ok = ok & dist.simd_lt(best);
                        best = ok.select(dist, best);
                        hit = ok.select(f64x4::splat(k as f64), hit);
                    }
                }
                continue;
            }
            let (lower, upper) = (n.first, n.first + 1);
            let (near, far) = if ascending[n.axis as usize] {
                (lower, upper)
            } else {
                (upper, lower)
            };
            let (en, ef) = (
                slab(&self.nodes[near as usize], best),
                slab(&self.nodes[far as usize], best),
            );
            // Push the farther first, so the nearer is walked first.
            if meets(ef) {
                stack[top] = (far, ef);
                top += 1;
            }
            if meets(en) {
                stack[top] = (near, en);
                top += 1;
            }
        }
        let found = hit.simd_ge(zero);
        let hit = hit.to_array();
        let normals: [DVec3; 4] = std::array::from_fn(|k| {
            if hit[k] < 0.0 {
                return DVec3::ZERO;
            }
            let t = &self.triangles[hit[k] as usize];
            let n = t.e1.cross(t.e2).normalize();
            if n.dot(rays.dir(k)) > 0.0 { -n } else { n }
        });
        (found, best, by_coordinate(&normals))
    }
}

/// Terms of the random form error: r += Σ a·cos(kx·x + m·φ + phase).
struct FormField {
    terms: Vec<(f64, f64, f64, f64)>,
}

/// Modes of the random form error: with 48, the field's RMS over a link is within a few
/// per cent of the figure asked for.
const FORM_MODES: usize = 48;

impl FormField {
    /// A Gaussian-correlated field of RMS `rms` and correlation length `ell` along the surface
    /// of a cylinder of radius `r` (random Fourier features; the azimuthal wavenumbers rounded
    /// to whole waves round the link, so the field closes on itself).
    fn draw(rms: f64, ell: f64, r: f64, rng: &mut impl Rng) -> FormField {
        if rms == 0.0 {
            return FormField { terms: Vec::new() };
        }
        let a = rms * (2.0 / FORM_MODES as f64).sqrt();
        let terms = (0..FORM_MODES)
            .map(|_| {
                let kx: f64 = StandardNormal.sample(rng);
                let ks: f64 = StandardNormal.sample(rng);
                let phase = rng.random_range(0.0..TAU);
                (a, kx / ell, (ks / ell * r).round(), phase)
            })
            .collect();
        FormField { terms }
    }

    /// The field at (`x`, `phi`): what [`FormField::ring`] gives at its azimuths, anywhere.
    fn at(&self, x: f64, phi: f64) -> f64 {
        self.terms
            .iter()
            .map(|&(a, kx, m, phase)| a * (kx * x + m * phi + phase).cos())
            .sum()
    }

    /// The field round the ring at `x`, at azimuths 2π·j/n for j < n, into `out`: each mode
    /// turned from one azimuth to the next by a rotation (a cosine a mode and ring, not a
    /// vertex; the ring's 216 steps drift by under 1e-13 of the amplitude).
    fn ring(&self, x: f64, n: usize, out: &mut Vec<f64>) {
        out.clear();
        out.resize(n, 0.0);
        for &(a, kx, m, phase) in &self.terms {
            let (mut s, mut c) = (kx * x + phase).sin_cos();
            let (ds, dc) = (m * TAU / n as f64).sin_cos();
            for v in out.iter_mut() {
                *v += a * c;
                (c, s) = (c * dc - s * ds, s * dc + c * ds);
            }
        }
    }
}

/// The distance from the centre line to the surface at `x` along the link and azimuth `phi`,
/// mm (see [`AsBuilt`]).
struct Profile<'a> {
    /// Whether a pin (and so a knuckle) is at the far end: not at the fingertip.
    far_pin: bool,
    g: &'a PhalanxGeometry,
    a: &'a AsBuilt,
    field: FormField,
}

impl Profile<'_> {
    /// Where the link starts and ends along x: its knuckles' reach past the pins (just short of
    /// it, where the section is a line), or the square ends at the pins and the fingertip.
    fn extent(&self) -> (f64, f64) {
        let (l, k) = (self.g.length_mm, self.a.knuckle_radius_mm);
        let reach = k * (1.0 - 1e-3);
        let start = if k > 0.0 { -reach } else { 0.0 };
        let end = if k > 0.0 && self.far_pin {
            l + reach
        } else {
            l
        };
        (start, end)
    }

    /// The centre line's offset in (y, z) at `x`: the bow, zero at both pins.
    fn centre(&self, x: f64) -> (f64, f64) {
        let l = self.g.length_mm;
        let u = (x / l).clamp(0.0, 1.0);
        let b = self.a.bow_mm * 4.0 * u * (1.0 - u);
        let az = self.a.bow_azimuth_deg.to_radians();
        (b * az.cos(), b * az.sin())
    }

    /// The radius at (`x`, `phi`), with the form error there already evaluated (`form`).
    fn radius(&self, x: f64, phi: f64, form: f64) -> f64 {
        let (g, a) = (self.g, self.a);
        let (l, r0) = (g.length_mm, g.radius_mm);
        let u = (x / l).clamp(0.0, 1.0);
        let mut r = r0 + a.radius_error_mm + a.taper_mm * u;
        r += 0.5 * a.ovality_mm * (2.0 * (phi - a.ovality_azimuth_deg.to_radians())).cos();
        if a.waviness_mm > 0.0 {
            let (cy, cz) = self.centre(x);
            let along = match a.waviness_axis {
                LinkAxis::X => x,
                LinkAxis::Y => cy + r0 * phi.cos(),
                LinkAxis::Z => cz + r0 * phi.sin(),
            };
            r += a.waviness_mm * (TAU * along / a.waviness_pitch_mm).sin();
        }
        r += form;
        // The palmar channel, round-bottomed, between its entry and exit.
        if a.groove_width_mm > 0.0 && x >= a.groove_inset_mm && x <= l - a.groove_inset_mm {
            let s = r0 * wrap(phi);
            let h = 0.5 * a.groove_width_mm;
            if s.abs() < h {
                r -= a.groove_depth_mm * (1.0 - (s / h).powi(2)).sqrt();
            }
        }
        // A flat's face rises into a fillet over the last fillet radius before each end.
        // Only an end inside the link has a shoulder: one at or past the knuckle's reach runs
        // off the link.
        let fillet = a.fillet_radius_mm;
        let (start, end) = self.extent();
        for f in &a.flats {
            let off = wrap(phi - f.azimuth_deg.to_radians());
            if x >= f.from_mm && x <= f.to_mm && off.cos() > 0.0 {
                let wall = |at: f64, d: f64| {
                    if at > start && at < end {
                        d
                    } else {
                        f64::INFINITY
                    }
                };
                let d = wall(f.from_mm, x - f.from_mm).min(wall(f.to_mm, f.to_mm - x));
                let rise = fillet_rise(d, fillet);
                let depth = (f.depth_mm - rise).max(0.0);
                r = r.min((r0 - depth) / off.cos());
            }
        }
        // The tongue: both faces along the pin cut to its half-width, into a fillet at its
        // shoulder.
        if a.tongue_width_mm > 0.0 && x <= a.tongue_length_mm {
            let half = 0.5 * a.tongue_width_mm + fillet_rise(a.tongue_length_mm - x, fillet);
            let s = phi.sin().abs();
            if s > 1e-12 {
                r = r.min(half / s);
            }
        }
        // The knuckles: past each pin the link is rounded about the pin axis, its palmar–
        // dorsal half-width sqrt(k² − d²) at a distance d past the pin.
        let k = a.knuckle_radius_mm;
        let past = if x < 0.0 { -x } else { x - l };
        if k > 0.0 && past > 0.0 && (x < 0.0 || self.far_pin) {
            let half = (k * k - past * past).max(0.0).sqrt();
            let c = phi.cos().abs();
            if c > 1e-12 {
                r = r.min(half / c);
            }
        }
        r.max(0.0)
    }
}

/// How far an inside corner's fillet of radius `f` lifts a face at `d` from the corner's
/// wall: a quarter circle tangent to the face at `d = f` and reaching `f` up the wall at
/// `d = 0`; nothing for `d ≥ f`.
fn fillet_rise(d: f64, f: f64) -> f64 {
    if f <= 0.0 || d >= f {
        return 0.0;
    }
    let u = f - d.max(0.0);
    f - (f * f - u * u).max(0.0).sqrt()
}

/// `phi` wrapped into (−π, π].
fn wrap(phi: f64) -> f64 {
    let w = phi.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// The as-built link `p` of geometry `g` as closed triangle meshes in the link frame, its
/// random form error drawn from `rng`. With every feature zero it is the nominal cylinder,
/// tessellated. The distal phalanx has a knuckle at its pin only: its far end, the fingertip,
/// ends square at the nominal length.
///
/// A fork and the bosses are shells of their own beside the body's (a prong overlaps the body
/// by an edge, a boss sinks into its face): a closed surface each, so the link is their union
/// and a ray's nearest hit on any of them is where it enters the link.
pub fn as_built_mesh(p: Phalanx, g: &PhalanxGeometry, rng: &mut impl Rng) -> TriangleMesh {
    let a = &g.as_built;
    let edge = a.edge_mm();
    let (l, r0) = (g.length_mm, g.radius_mm);
    let field = FormField::draw(a.form_error_rms_mm, a.form_error_correlation_mm, r0, rng);
    let far_pin = p != Phalanx::Distal;
    let profile = Profile {
        far_pin,
        g,
        a,
        field,
    };
    // Whole quarters round, so the palmar line (the groove's centre) and the pin-axis lines
    // (the knuckles' edges) are sampled.
    let n_phi = (((TAU * r0 / edge) / 4.0).ceil() as usize).max(2) * 4;
    let (x0, tip) = profile.extent();
    let fork = far_pin && a.fork_slot_width_mm > 0.0;
    // With a fork the body ends at the slot's bottom; the prongs go on to the tip.
    let x1 = if fork { l - a.fork_slot_depth_mm } else { tip };
    let mut mesh = TriangleMesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    let n_x = (((x1 - x0) / edge).ceil() as usize).max(1);
    let mut rings = Vec::with_capacity((n_x + 1) * n_phi);
    let mut form = Vec::with_capacity(n_phi);
    for i in 0..=n_x {
        let x = x0 + (x1 - x0) * i as f64 / n_x as f64;
        let (cy, cz) = profile.centre(x);
        profile.field.ring(x, n_phi, &mut form);
        for (j, f) in form.iter().enumerate() {
            let phi = TAU * j as f64 / n_phi as f64;
            let r = profile.radius(x, phi, *f);
            rings.push(DVec3::new(x, cy + r * phi.cos(), cz + r * phi.sin()));
        }
    }
    let (cy0, cz0) = profile.centre(x0);
    let (cy1, cz1) = profile.centre(x1);
    push_tube(
        &mut mesh,
        &rings,
        n_phi,
        [DVec3::new(x0, cy0, cz0), DVec3::new(x1, cy1, cz1)],
    );
    if fork {
        for side in [1.0, -1.0] {
            push_prong(&mut mesh, &profile, side, x1 - edge, tip, edge);
        }
    }
    if a.pin_boss_radius_mm > 0.0 && a.pin_boss_height_mm > 0.0 {
        let pins = [
            (a.tongue_width_mm == 0.0).then_some(0.0),
            far_pin.then_some(l),
        ];
        for x in pins.into_iter().flatten() {
            for side in [1.0, -1.0] {
                push_boss(&mut mesh, &profile, x, side, fork && x == l, edge);
            }
        }
    }
    mesh
}

/// Appends to `mesh` the closed tube through `rings` (contours of `m` vertices each, one
/// after the other, each running anticlockwise about the direction from one to the next),
/// closed by fans to `caps` at its two ends.
fn push_tube(mesh: &mut TriangleMesh, rings: &[DVec3], m: usize, caps: [DVec3; 2]) {
    let base = mesh.vertices.len();
    let n = rings.len() / m - 1;
    mesh.vertices.extend(rings.iter().map(|v| v.to_array()));
    let ring = |i: usize, j: usize| (base + i * m + j % m) as u32;
    // (i, j), (i, j+1), (i+1, j+1) winds with its normal along ∂j × ∂i: outwards for a
    // contour anticlockwise about the tube's run.
    for i in 0..n {
        for j in 0..m {
            let (a0, a1, b0, b1) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            mesh.triangles.push([a0, a1, b1]);
            mesh.triangles.push([a0, b1, b0]);
        }
    }
    let start = mesh.vertices.len() as u32;
    mesh.vertices.push(caps[0].to_array());
    let end = mesh.vertices.len() as u32;
    mesh.vertices.push(caps[1].to_array());
    for j in 0..m {
        mesh.triangles.push([start, ring(0, j + 1), ring(0, j)]);
        mesh.triangles.push([end, ring(n, j), ring(n, j + 1)]);
    }
}

/// The azimuth in `lo`–`hi` where `g` changes sign (negative at `lo`), by bisection to a
/// ten-millionth of a radian (a micrometre at these radii).
fn crossing(g: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let (mut neg, mut pos) = (lo, hi);
    for _ in 0..24 {
        let mid = 0.5 * (neg + pos);
        if g(mid) < 0.0 {
            neg = mid;
        } else {
            pos = mid;
        }
    }
    0.5 * (neg + pos)
}

/// Appends the fork's prong on `side` (+1: +z, −1: −z) from `from` to `to` along x: the
/// link's as-built section beyond the slot's face (|z| at least half the slot's width, rising
/// into the fillet at the slot's bottom). Each section is the arc of the link's surface
/// beyond the slot's face and the face itself, closed by fans to its centroid (the section is
/// convex for a round link; validation keeps the slot's face inside the prong's outer one).
fn push_prong(
    mesh: &mut TriangleMesh,
    profile: &Profile,
    side: f64,
    from: f64,
    to: f64,
    edge: f64,
) {
    let a = profile.a;
    let (l, r0) = (profile.g.length_mm, profile.g.radius_mm);
    let bottom = l - a.fork_slot_depth_mm;
    let half = 0.5 * a.fork_slot_width_mm;
    let n_x = (((to - from) / edge).ceil() as usize).max(1);
    let n_arc = ((PI * r0 / edge).ceil() as usize).max(4);
    let n_face = ((2.0 * r0 / edge).ceil() as usize).max(2);
    let m = n_arc + n_face;
    let mid = side * 0.5 * PI;
    let mut rings = Vec::with_capacity((n_x + 1) * m);
    let mut caps = [DVec3::ZERO; 2];
    // The form error round each ring at the body's azimuths, interpolated between them: the
    // field varies over millimetres (its correlation length), the azimuths are a tessellation
    // edge apart, so the interpolation is within a thousandth of the field, and the search for
    // the slot's face costs no cosine a step.
    let n_phi = (((TAU * r0 / edge) / 4.0).ceil() as usize).max(2) * 4;
    let mut form = Vec::with_capacity(n_phi + 1);
    for i in 0..=n_x {
        let x = from + (to - from) * i as f64 / n_x as f64;
        let (cy, cz) = profile.centre(x);
        profile.field.ring(x, n_phi, &mut form);
        form.push(form[0]);
        let form_at = |phi: f64| {
            let u = phi.rem_euclid(TAU) / TAU * n_phi as f64;
            let j = (u as usize).min(n_phi - 1);
            let w = u - j as f64;
            form[j] * (1.0 - w) + form[j + 1] * w
        };
        let radius = |phi: f64| profile.radius(x, phi, form_at(phi));
        let outer = side * cz + radius(mid);
        // The slot's face, kept a fiftieth of the radius inside the prong's outer face.
        let face = (half - fillet_rise(x - bottom, a.fillet_radius_mm))
            .min(outer - 0.02 * r0)
            .max(0.0);
        let beyond = |phi: f64| side * (cz + radius(phi) * phi.sin()) - face;
        let first = crossing(beyond, mid - 0.5 * PI, mid);
        let last = crossing(|phi| beyond(2.0 * mid - phi), mid - 0.5 * PI, mid);
        let last = 2.0 * mid - last;
        let start = rings.len();
        for j in 0..=n_arc {
            let phi = first + (last - first) * j as f64 / n_arc as f64;
            let r = radius(phi);
            rings.push(DVec3::new(x, cy + r * phi.cos(), cz + r * phi.sin()));
        }
        rings[start].z = side * face;
        rings[start + n_arc].z = side * face;
        let (ya, yb) = (rings[start].y, rings[start + n_arc].y);
        for q in 1..n_face {
            let y = yb + (ya - yb) * q as f64 / n_face as f64;
            rings.push(DVec3::new(x, y, side * face));
        }
        let centroid = rings[start..].iter().copied().sum::<DVec3>() / m as f64;
        if i == 0 {
            caps[0] = centroid;
        }
        caps[1] = centroid;
    }
    push_tube(mesh, &rings, m, caps);
}

/// Appends the boss round the pin at `x` on `side` (+1: +z, −1: −z): a cylinder about the pin
/// axis from inside the link's face there to `pin_boss_height_mm` beyond it. Its inner end is
/// sunk to where the face's curvature leaves the boss's rim, or, on a prong, just short of the
/// slot.
fn push_boss(
    mesh: &mut TriangleMesh,
    profile: &Profile,
    x: f64,
    side: f64,
    prong: bool,
    edge: f64,
) {
    let a = profile.a;
    let (b, h) = (a.pin_boss_radius_mm, a.pin_boss_height_mm);
    let r0 = profile.g.radius_mm;
    let (cy, cz) = profile.centre(x);
    let mid = side * 0.5 * PI;
    let face = side * cz + profile.radius(x, mid, profile.field.at(x, mid));
    let floor = if prong {
        (0.5 * a.fork_slot_width_mm + 0.02 * r0).min(face - 0.02 * r0)
    } else {
        0.5 * face
    };
    let inner = ((face * face - b * b).max(0.0).sqrt() - 0.02 * r0).max(floor);
    let (z0, z1) = if side > 0.0 {
        (inner, face + h)
    } else {
        (-(face + h), -inner)
    };
    let n = (((TAU * b / edge) / 4.0).ceil() as usize).max(2) * 4;
    let mut rings = Vec::with_capacity(2 * n);
    for z in [z0, z1] {
        for j in 0..n {
            let alpha = TAU * j as f64 / n as f64;
            rings.push(DVec3::new(x + b * alpha.cos(), cy + b * alpha.sin(), z));
        }
    }
    push_tube(
        mesh,
        &rings,
        n,
        [DVec3::new(x, cy, z0), DVec3::new(x, cy, z1)],
    );
}

/// The rotation and translation from the link frame to the base frame (mm) of a link whose
/// proximal pin is at `hinge` and whose x axis is `axis` (in the flexion plane, z the pin).
#[derive(Clone, Copy, Debug)]
pub struct LinkFrame {
    pub origin: DVec3,
    pub x: DVec3,
    pub y: DVec3,
}

impl LinkFrame {
    pub fn new(hinge: DVec3, axis: DVec3) -> LinkFrame {
        let x = axis.normalize();
        LinkFrame {
            origin: hinge,
            x,
            y: DVec3::Z.cross(x),
        }
    }

    pub fn to_link(&self, p: DVec3) -> DVec3 {
        let d = p - self.origin;
        DVec3::new(d.dot(self.x), d.dot(self.y), d.z)
    }

    pub fn dir_to_link(&self, d: DVec3) -> DVec3 {
        DVec3::new(d.dot(self.x), d.dot(self.y), d.z)
    }

    pub fn to_base(&self, p: DVec3) -> DVec3 {
        self.origin + self.x * p.x + self.y * p.y + DVec3::Z * p.z
    }

    pub fn dir_to_base(&self, d: DVec3) -> DVec3 {
        self.x * d.x + self.y * d.y + DVec3::Z * d.z
    }

    /// [`LinkFrame::to_link`] of each ray's origin and [`LinkFrame::dir_to_link`] of its
    /// direction, operation for operation (the same bits).
    pub(crate) fn rays_to_link(&self, r: &Rays4) -> Rays4 {
        let s = f64x4::splat;
        let dot = |x: f64x4, y: f64x4, z: f64x4, v: DVec3| x * s(v.x) + y * s(v.y) + z * s(v.z);
        let (px, py, pz) = (
            r.ox - s(self.origin.x),
            r.oy - s(self.origin.y),
            r.oz - s(self.origin.z),
        );
        Rays4 {
            ox: dot(px, py, pz, self.x),
            oy: dot(px, py, pz, self.y),
            oz: pz,
            dx: dot(r.dx, r.dy, r.dz, self.x),
            dy: dot(r.dx, r.dy, r.dz, self.y),
            dz: r.dz,
        }
    }

    /// [`LinkFrame::dir_to_base`] of each lane of `d`, operation for operation.
    pub(crate) fn dirs_to_base(&self, d: [f64x4; 3]) -> [f64x4; 3] {
        let s = f64x4::splat;
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), DVec3::Z.to_array());
        std::array::from_fn(|c| d[0] * s(x[c]) + d[1] * s(y[c]) + d[2] * s(z[c]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #[test]
        fn the_lane_transforms_give_the_scalar_ones_bits(
            hinge in proptest::array::uniform3(-200.0f64..200.0),
            axis in proptest::array::uniform3(-1.0f64..1.0),
            o in proptest::array::uniform4(proptest::array::uniform3(-500.0f64..500.0)),
            d in proptest::array::uniform4(proptest::array::uniform3(-1.0f64..1.0)),
        ) {
            let axis = DVec3::from_array(axis);
            proptest::prop_assume!(axis.length() > 1e-3);
            let frame = LinkFrame::new(DVec3::from_array(hinge), axis);
            let (o, d) = (o.map(DVec3::from_array), d.map(DVec3::from_array));
            let lanes = frame.rays_to_link(&Rays4::new(&o, &d));
            let scalar = Rays4::new(&o.map(|p| frame.to_link(p)), &d.map(|v| frame.dir_to_link(v)));
            for (a, b) in [
                (lanes.ox, scalar.ox),
                (lanes.oy, scalar.oy),
                (lanes.oz, scalar.oz),
                (lanes.dx, scalar.dx),
                (lanes.dy, scalar.dy),
                (lanes.dz, scalar.dz),
            ] {
                proptest::prop_assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits));
            }
            let based = frame.dirs_to_base([lanes.dx, lanes.dy, lanes.dz]);
            for k in 0..4 {
                let one = frame.dir_to_base(lanes.dir(k));
                let lane = DVec3::new(based[0].to_array()[k], based[1].to_array()[k], based[2].to_array()[k]);
                proptest::prop_assert_eq!(lane.to_array().map(f64::to_bits), one.to_array().map(f64::to_bits));
            }
        }
    }

    fn geometry(a: AsBuilt) -> PhalanxGeometry {
        PhalanxGeometry {
            length_mm: 30.0,
            radius_mm: 8.0,
            mass_g: 7.0,
            as_built: a,
            mesh: None,
            pin: Default::default(),
        }
    }

    #[test]
    fn rays_along_the_tessellation_edges_meet_the_near_side() {
        // Regression: the laser's lines are perpendicular to the link, so its rays run
        // parallel to the tessellation's rings, and where a line falls within rounding of a
        // ring (paper.toml: at 14.999999999999995 mm, the ring at 15) both triangles of the
        // shared edge refused its rays: 4 in 10 000 laser hits were on the far side.
        let g = geometry(AsBuilt {
            tessellation_mm: 0.25,
            ..Default::default()
        });
        let m = as_built_mesh(Phalanx::Proximal, &g, &mut rng::stream(1, "test/link", 0));
        let body = LinkBody::new(&m);
        let mut rings: Vec<f64> = m.vertices.iter().map(|v| v[0]).collect();
        rings.sort_by(f64::total_cmp);
        rings.dedup();
        let rings: Vec<f64> = rings
            .into_iter()
            .filter(|x| (1.0..29.0).contains(x))
            .collect();
        assert!(rings.len() > 100, "{} rings", rings.len());
        let r = g.radius_mm;
        let (mut rays, mut far) = (0, 0);
        let shifts = [-2e-14, -5e-15, 0.0, 5e-15, 2e-14];
        for x in rings.iter().flat_map(|x| shifts.map(|e| x + e)) {
            for k in 0..360 {
                let phi = (k as f64).to_radians();
                let out = DVec3::new(0.0, phi.cos(), phi.sin());
                let across = DVec3::new(0.0, -phi.sin(), phi.cos());
                for offset in [-0.5 * r, -0.1, 0.0, 0.3 * r] {
                    let origin = DVec3::new(x, 0.0, 0.0) + out * (r + 20.0) + across * offset;
                    let Some((t, n)) = body.cast(origin, -out, 100.0) else {
                        panic!("x = {x}, {k}°, {offset}: missed the link");
                    };
                    rays += 1;
                    // The near side is within 20 mm and the chord's depth of the start.
                    let near = 20.0 + r - (r * r - offset * offset).sqrt();
                    if t > near + 0.01 || n.dot(-out) > 0.0 {
                        far += 1;
                    }
                }
            }
        }
        assert_eq!(far, 0, "{far} of {rays} rays met the far side");
    }

    #[test]
    fn the_tessellated_surfaces_are_closed_and_outward() {
        let features = [
            AsBuilt {
                tessellation_mm: 0.5,
                ..Default::default()
            },
            AsBuilt {
                radius_error_mm: 0.05,
                taper_mm: -0.1,
                ovality_mm: 0.1,
                bow_mm: 0.1,
                groove_width_mm: 3.0,
                groove_depth_mm: 1.0,
                groove_inset_mm: 4.0,
                knuckle_radius_mm: 8.0,
                waviness_mm: 0.01,
                waviness_pitch_mm: 1.0,
                form_error_rms_mm: 0.03,
                form_error_correlation_mm: 5.0,
                flats: vec![crate::scenario::Flat {
                    azimuth_deg: 90.0,
                    depth_mm: 1.0,
                    from_mm: -8.0,
                    to_mm: 6.0,
                }],
                tessellation_mm: 0.5,
                ..Default::default()
            },
            AsBuilt {
                ovality_mm: 0.1,
                bow_mm: 0.1,
                bow_azimuth_deg: 90.0,
                form_error_rms_mm: 0.03,
                form_error_correlation_mm: 5.0,
                flats: vec![crate::scenario::Flat {
                    azimuth_deg: 90.0,
                    depth_mm: 1.0,
                    from_mm: 25.0,
                    to_mm: 38.0,
                }],
                tessellation_mm: 0.5,
                ..clevis()
            },
        ];
        let cylinder = PI * 64.0 * 30.0;
        for (k, a) in features.into_iter().enumerate() {
            let g = geometry(a);
            let m = as_built_mesh(Phalanx::Medial, &g, &mut rng::stream(1, "test/link", 0));
            crate::exchange::check_mesh(&m).unwrap();
            // Each closed shell (body, prongs, bosses) encloses a positive volume: wound outwards.
            let shells = shell_volumes(&m);
            assert_eq!(shells.len(), [1, 1, 5][k], "shells {shells:?}");
            assert!(shells.iter().all(|v| *v > 0.0), "shells {shells:?}");
            let v = m.volume();
            if k == 0 {
                // The nominal tessellation is a prism on a regular polygon of n sides.
                let n = ((TAU * 8.0 / 0.5) / 4.0).ceil() * 4.0;
                let prism = 0.5 * n * 64.0 * (TAU / n).sin() * 30.0;
                assert!((v - prism).abs() < 1e-9 * prism, "volume {v} vs {prism}");
            } else {
                // Two knuckles of up to half a disc of radius 8 mm by the link's width each way.
                let knuckles = 2.0 * (0.5 * PI * 64.0) * 16.0;
                assert!(v > 0.8 * cylinder && v < cylinder + knuckles, "volume {v}");
            }
        }
    }

    #[test]
    fn the_hierarchy_casts_as_parry_does() {
        use rapier3d_f64::parry::query::{Ray, RayCast};
        use rapier3d_f64::parry::shape::TriMesh;
        let g = geometry(AsBuilt {
            knuckle_radius_mm: 8.0,
            groove_width_mm: 3.0,
            groove_depth_mm: 1.0,
            form_error_rms_mm: 0.05,
            form_error_correlation_mm: 4.0,
            tessellation_mm: 0.5,
            ..Default::default()
        });
        let m = as_built_mesh(Phalanx::Proximal, &g, &mut rng::stream(1, "test/link", 0));
        let ours = LinkBody::new(&m);
        let vertices = m.vertices.iter().map(|v| DVec3::from_array(*v)).collect();
        let theirs = TriMesh::new(vertices, m.triangles.clone()).unwrap();
        let mut r = rng::stream(4, "test/link/rays", 0);
        let (mut hits, mut misses, mut edges) = (0, 0, 0);
        for _ in 0..20_000 {
            let origin = DVec3::new(
                r.random_range(-40.0..70.0),
                r.random_range(-40.0..40.0),
                r.random_range(-40.0..40.0),
            );
            let target = DVec3::new(
                r.random_range(-10.0..40.0),
                r.random_range(-10.0..10.0),
                r.random_range(-10.0..10.0),
            );
            if origin.y.abs() < 12.0 && origin.z.abs() < 12.0 {
                continue;
            }
            let d = (target - origin).normalize();
            let a = ours.cast(origin, d, 200.0);
            let b = theirs.cast_local_ray_and_get_normal(&Ray::new(origin, d), 200.0, false);
            match (a, b) {
                (Some((t, n)), Some(h)) => {
                    hits += 1;
                    assert!(
                        (t - h.time_of_impact).abs() < 1e-9,
                        "{t} vs {}",
                        h.time_of_impact
                    );
                    // The same triangle's normal, facing the ray; a ray through an edge
                    // may be given either triangle of it (rare).
                    assert!(
                        n.dot(d) < 0.0 && h.normal.dot(d) <= 0.0,
                        "{n:?}, {:?}",
                        h.normal
                    );
                    edges += usize::from(n.dot(h.normal) < 1.0 - 1e-9);
                }
                (None, None) => misses += 1,
                (a, b) => panic!("disagree: ours {a:?}, parry {b:?}"),
            }
        }
        assert!(hits > 3000 && misses > 3000, "{hits} hits, {misses} misses");
        assert!(
            edges * 200 < hits,
            "{edges} of {hits} hits on another triangle than parry's"
        );
    }

    #[test]
    fn a_template_refitted_to_a_seeds_mesh_casts_as_that_mesh_built_afresh() {
        // A large form error (0.3 mm, fifteen times paper.toml's) so that the template's tree,
        // built on the link without it, is far from the one the seed's mesh would get.
        let mut s = crate::scenario::load_file(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml"),
        )
        .unwrap();
        let p = Phalanx::Medial;
        s.phalanges[p].as_built.form_error_rms_mm = 0.3;
        let templates = LinkTemplates::from_scenario(&s);
        let (_, template) = templates.bodies[p].as_ref().unwrap();
        // Refitted to the mesh it was built from, the tree is itself, box for box.
        let formless = procedural(p, &template_key(&s.phalanges[p]), 0);
        let same = template.bvh.refit(&formless).unwrap();
        for (a, b) in same.nodes.iter().zip(&template.bvh.nodes) {
            assert_eq!(
                (a.lo, a.hi, a.first, a.count),
                (b.lo, b.hi, b.first, b.count)
            );
        }
        // A seed's links from the templates hit where its mesh built afresh does, to the bit.
        let seed = 9;
        let links = Links::from_templates(&s, &templates, seed);
        let refitted = links.bodies[p].as_ref().unwrap();
        let fresh = LinkBody::new(&procedural(p, &s.phalanges[p], seed));
        assert!(
            refitted.bvh.source != fresh.bvh.source,
            "the trees should differ for the test to mean anything"
        );
        let mut r = rng::stream(4, "test/link/refit", 0);
        let mut hits = 0;
        for _ in 0..20_000 {
            let origin = DVec3::new(
                r.random_range(-30.0..60.0),
                r.random_range(-30.0..30.0),
                r.random_range(-30.0..30.0),
            );
            if origin.y.abs() < 12.0 && origin.z.abs() < 12.0 {
                continue;
            }
            let target = DVec3::new(
                r.random_range(-8.0..38.0),
                r.random_range(-9.0..9.0),
                r.random_range(-9.0..9.0),
            );
            let d = (target - origin).normalize();
            let (a, b) = (
                refitted.cast(origin, d, 200.0),
                fresh.cast(origin, d, 200.0),
            );
            assert_eq!(
                a.map(|h| h.0),
                b.map(|h| h.0),
                "from {origin:?} along {d:?}"
            );
            hits += usize::from(a.is_some());
        }
        assert!(hits > 5000, "{hits} hits");
        // Another drawing of the link (a deeper groove) does not use the template: it gets its
        // own, as if made from its scenario alone.
        let mut other = s.clone();
        other.phalanges[p].as_built.groove_depth_mm = 0.8;
        let from_other = Links::from_templates(&other, &templates, seed);
        let alone = Links::from_scenario(&other, seed);
        let source = |l: &Links| l.bodies[p].as_ref().unwrap().bvh.source.clone();
        assert_eq!(source(&from_other), source(&alone));
        assert_ne!(source(&from_other), source(&links));
    }

    #[test]
    fn the_nominal_tessellation_lies_on_the_cylinder_within_its_chord_error() {
        let g = geometry(AsBuilt {
            tessellation_mm: 0.25,
            ..Default::default()
        });
        let m = as_built_mesh(Phalanx::Medial, &g, &mut rng::stream(1, "test/link", 0));
        let body = LinkBody::new(&m);
        let n_phi = ((TAU * 8.0 / 0.25) / 4.0).ceil() * 4.0;
        // A chord of the polygon sits at most r·(1 − cos(π/n)) inside the circle.
        let sagitta = 8.0 * (1.0 - (PI / n_phi).cos());
        let mut r = rng::stream(2, "test/link/rays", 0);
        let mut hits = 0;
        for _ in 0..5000 {
            let x = r.random_range(0.5..29.5);
            let phi = r.random_range(0.0..TAU);
            let toward = DVec3::new(x, 0.0, 0.0);
            let origin = toward + DVec3::new(0.0, phi.cos(), phi.sin()) * 40.0;
            let d = (toward - origin).normalize();
            let (t, n) = body.cast(origin, d, 100.0).expect("a ray at the axis hits");
            hits += 1;
            // Radially inward ray: the closed form meets the cylinder at 32 mm.
            assert!(t >= 32.0 - 1e-9 && t <= 32.0 + sagitta + 1e-9, "t = {t}");
            assert!(n.dot(-d) > (PI / n_phi).cos() - 1e-9);
        }
        assert_eq!(hits, 5000);
    }

    /// The signed volume of each closed shell of `m` (its triangles that share vertices).
    fn shell_volumes(m: &TriangleMesh) -> Vec<f64> {
        let mut parent: Vec<usize> = (0..m.vertices.len()).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for t in &m.triangles {
            for e in [t[1], t[2]] {
                let (a, b) = (
                    root(&mut parent, t[0] as usize),
                    root(&mut parent, e as usize),
                );
                parent[a] = b;
            }
        }
        let mut volumes = std::collections::BTreeMap::new();
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| DVec3::from_array(m.vertices[i as usize]));
            *volumes
                .entry(root(&mut parent, t[0] as usize))
                .or_insert(0.0) += a.dot(b.cross(c)) / 6.0;
        }
        volumes.into_values().collect()
    }

    /// A clevis of a 30 mm link of 8 mm radius: a 7 mm tongue running 9 mm past the proximal
    /// pin, a 7.4 mm slot 9 mm deep at the far pin, 3 mm bosses standing 0.5 mm proud, 0.5 mm
    /// fillets, knuckles of 8 mm, a 0.2 mm tessellation.
    fn clevis() -> AsBuilt {
        AsBuilt {
            knuckle_radius_mm: 8.0,
            tongue_width_mm: 7.0,
            tongue_length_mm: 9.0,
            fork_slot_width_mm: 7.4,
            fork_slot_depth_mm: 9.0,
            pin_boss_radius_mm: 3.0,
            pin_boss_height_mm: 0.5,
            fillet_radius_mm: 0.5,
            tessellation_mm: 0.2,
            ..Default::default()
        }
    }

    /// Where a ray from `o` along `d` first meets `body`, or None.
    fn first_hit(body: &LinkBody, o: [f64; 3], d: [f64; 3]) -> Option<DVec3> {
        let (o, d) = (DVec3::from_array(o), DVec3::from_array(d).normalize());
        body.cast(o, d, 200.0).map(|(t, _)| o + d * t)
    }

    #[test]
    fn a_fork_is_two_prongs_round_an_open_slot_with_filleted_corners() {
        let g = geometry(clevis());
        let m = as_built_mesh(Phalanx::Medial, &g, &mut rng::stream(1, "test/link", 0));
        crate::exchange::check_mesh(&m).unwrap();
        let body = LinkBody::new(&m);
        let (l, r) = (30.0, 8.0);
        let bottom = l - 9.0;
        let half = 3.7;
        // Palmar rays through the slot, between its bottom and the pin, meet nothing.
        for x in [bottom + 0.6, 25.0, l - 0.5, l + 3.0] {
            for z in [-3.0, 0.0, 3.0] {
                assert_eq!(
                    first_hit(&body, [x, 30.0, z], [0.0, -1.0, 0.0]),
                    None,
                    "x {x}, z {z}"
                );
            }
        }
        // Beside it, the prongs: the link's surface (the cylinder, within its chord error).
        let chord = r * (1.0 - (PI / 252.0).cos()) + 1e-6;
        for z in [-6.0, -4.5, 4.5, 6.0f64] {
            let p = first_hit(&body, [25.0, 30.0, z], [0.0, -1.0, 0.0]).expect("a prong");
            let y = (r * r - z * z).sqrt();
            assert!(
                (p.y - y).abs() <= chord / (1.0 - (z / r).powi(2)).sqrt(),
                "z {z}: {p}"
            );
        }
        // Along the link down the slot: its bottom, flat in the middle.
        let p = first_hit(&body, [l + 20.0, 0.0, 0.0], [-1.0, 0.0, 0.0]).unwrap();
        assert!((p.x - bottom).abs() < 1e-9, "{p}");
        // Near a prong the bottom rises into the fillet: at z = 3.45 the quarter circle of
        // 0.5 mm tangent to the slot's face at 3.7 and to the bottom stands at
        // x = bottom + 0.5 − sqrt(0.5² − 0.25²), sampled every ring (0.2 mm) along x.
        for side in [1.0, -1.0] {
            let p = first_hit(&body, [l + 20.0, 0.0, side * 3.45], [-1.0, 0.0, 0.0]).unwrap();
            let x = bottom + 0.5 - (0.25f64 - 0.0625).sqrt();
            // The chords between rings lie outside the quarter circle, by under 0.06 mm here.
            assert!(
                p.x > bottom + 0.03 && (p.x - x).abs() < 0.07,
                "side {side}: {p} against x = {x}"
            );
        }
        // Without the fillet the ray reaches the bottom.
        let sharp = geometry(AsBuilt {
            fillet_radius_mm: 0.0,
            ..clevis()
        });
        let m = as_built_mesh(Phalanx::Medial, &sharp, &mut rng::stream(1, "test/link", 0));
        let p = first_hit(&LinkBody::new(&m), [l + 20.0, 0.0, 3.45], [-1.0, 0.0, 0.0]).unwrap();
        assert!((p.x - bottom).abs() < 1e-9, "{p}");
        // The slot's faces stand at half its width.
        let p = first_hit(&body, [25.0, 0.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
        assert!((p.z - half).abs() < 1e-9, "{p}");
    }

    #[test]
    fn a_tongue_is_narrowed_to_its_width_into_a_filleted_shoulder() {
        let g = geometry(clevis());
        let m = as_built_mesh(Phalanx::Medial, &g, &mut rng::stream(1, "test/link", 0));
        let body = LinkBody::new(&m);
        for (x, side) in [(-4.0, 1.0), (0.0, -1.0), (4.0, 1.0), (8.0, -1.0)] {
            let p = first_hit(&body, [x, 0.0, side * 30.0], [0.0, 0.0, -side]).unwrap();
            assert!((p.z - side * 3.5).abs() < 1e-9, "x {x}: {p}");
        }
        // Past its shoulder, the full section; at the shoulder, the fillet (sampled every 0.2 mm).
        let p = first_hit(&body, [10.0, 0.0, 30.0], [0.0, 0.0, -1.0]).unwrap();
        assert!((p.z - 8.0).abs() < 1e-6, "{p}");
        let p = first_hit(&body, [8.75, 0.0, 30.0], [0.0, 0.0, -1.0]).unwrap();
        let z = 3.5 + 0.5 - (0.25f64 - 0.0625).sqrt();
        assert!((p.z - z).abs() < 0.05, "{p} against z = {z}");
    }

    #[test]
    fn bosses_stand_proud_round_every_pin_but_a_tongues() {
        let g = geometry(clevis());
        let m = as_built_mesh(Phalanx::Medial, &g, &mut rng::stream(1, "test/link", 0));
        let medial = LinkBody::new(&m);
        let g = geometry(AsBuilt {
            tongue_width_mm: 0.0,
            tongue_length_mm: 0.0,
            ..clevis()
        });
        let m = as_built_mesh(Phalanx::Proximal, &g, &mut rng::stream(1, "test/link", 0));
        crate::exchange::check_mesh(&m).unwrap();
        let proximal = LinkBody::new(&m);
        let top = |body: &LinkBody, x: f64, y: f64, side: f64| {
            first_hit(body, [x, y, side * 30.0], [0.0, 0.0, -side])
                .unwrap()
                .z
                * side
        };
        for side in [1.0, -1.0] {
            // The boss's face, 0.5 mm beyond the link's 8 mm, over its 3 mm radius.
            for (x, y) in [(0.0, 0.0), (2.0, 1.5), (-1.0, -2.5)] {
                assert!(
                    (top(&proximal, x, y, side) - 8.5).abs() < 1e-9,
                    "({x}, {y})"
                );
                assert!(
                    (top(&proximal, 30.0 + x, y, side) - 8.5).abs() < 1e-9,
                    "({x}, {y})"
                );
                assert!(
                    (top(&medial, 30.0 + x, y, side) - 8.5).abs() < 1e-9,
                    "({x}, {y})"
                );
            }
            // Beyond its rim, the link.
            let z = top(&proximal, 0.0, 3.5, side);
            assert!((z - (64.0f64 - 12.25).sqrt()).abs() < 0.01, "{z}");
            // None on the tongue.
            assert!((top(&medial, 0.0, 0.0, side) - 3.5).abs() < 1e-9);
        }
    }
}
