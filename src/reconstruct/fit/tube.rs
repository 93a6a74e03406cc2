//! The residual of a point to a phalanx's tube (the lateral surface of a cylinder of finite
//! length), point by point and over whole clouds in lanes.
//!
//! The finger fit spends its time in two loops over the points: the normal-equation pass
//! (residual, gradient, weight, the weighted 6 × 6 outer product) and the cost pass. Both run
//! here on clouds laid out by coordinate ([`Lanes`]: x, y and z in their own arrays of
//! four-lane vectors, `wide::f64x4`), four points at a time: one branch-free residual per
//! lane (both sides of the hinges computed and one selected, and the rim's square root and
//! division skipped where all four lanes lie between the hinges), the loss picked once per
//! loop rather than per point, and per-lane sums folded together at the end: about twice as
//! fast through the normal equations, and three times through the cost, as a point-at-a-time
//! loop; `wide::f64x4` rather than arrays of four `f64`, which the compiler keeps on the stack
//! (docs/performance.md has the figures).
//!
//! Each lane sums its own points, so the sums are added in a different order than one
//! running sum would: the results differ from a point-at-a-time loop by rounding, and are
//! the same on every run and thread count (the lanes are fixed by the points' order).

use super::loss::RobustLoss;
use super::three_cylinders::V3;
use crate::scenario::LossKind;
use wide::f64x4;

/// Points per lane group.
pub(crate) const LANES: usize = 4;

pub(crate) type F = f64x4;

/// A cloud laid out by coordinate, in groups of [`LANES`] points; the last group's padding
/// lanes are masked out. A weighted cloud also holds each point's residual scale (σ_ref/σ of
/// that point: weighted least squares as the plain kind on scaled residuals).
#[derive(Clone, Debug, Default)]
pub(crate) struct Lanes {
    x: Vec<F>,
    y: Vec<F>,
    z: Vec<F>,
    /// Empty for an unweighted cloud.
    s: Vec<F>,
    len: usize,
}

impl Lanes {
    pub(crate) fn new(points: &[V3]) -> Lanes {
        let groups = points.len().div_ceil(LANES);
        let mut out = Lanes {
            x: Vec::with_capacity(groups),
            y: Vec::with_capacity(groups),
            z: Vec::with_capacity(groups),
            s: Vec::new(),
            len: points.len(),
        };
        for chunk in points.chunks(LANES) {
            let lane = |a: usize| {
                let mut v = [0.0; LANES];
                for (k, p) in chunk.iter().enumerate() {
                    v[k] = p[a];
                }
                F::new(v)
            };
            out.x.push(lane(0));
            out.y.push(lane(1));
            out.z.push(lane(2));
        }
        out
    }

    /// `points` with each residual multiplied by its `scale` (one per point, the padding lanes
    /// 0).
    pub(crate) fn weighted(points: &[V3], scale: &[f64]) -> Lanes {
        assert_eq!(points.len(), scale.len(), "one scale per point");
        let mut out = Lanes::new(points);
        out.s = scale
            .chunks(LANES)
            .map(|c| F::new(std::array::from_fn(|k| c.get(k).copied().unwrap_or(0.0))))
            .collect();
        out
    }

    pub(crate) fn len(&self) -> usize {
        self.len
    }

    fn is_weighted(&self) -> bool {
        !self.s.is_empty()
    }

    /// Calls `f(x, y, z, mask, scale)` for each group in order, as [`Lanes::for_each_group`];
    /// `scale` is the points' residual scales (a weighted cloud only).
    #[inline(always)]
    fn for_each_scaled_group(&self, mut f: impl FnMut(F, F, F, Option<F>, F)) {
        let mut g = 0;
        self.for_each_group(|x, y, z, mask| {
            f(x, y, z, mask, self.s[g]);
            g += 1;
        });
    }

    /// Calls `f(x, y, z, mask)` for each group in order; `mask` is None for a full group and
    /// the lanes that hold points for the last, partial one.
    #[inline(always)]
    pub(crate) fn for_each_group(&self, mut f: impl FnMut(F, F, F, Option<F>)) {
        let full = self.len / LANES;
        for g in 0..self.x.len() {
            let mask = (g >= full).then(|| {
                let valid = self.len - g * LANES;
                F::new(std::array::from_fn(|k| {
                    if k < valid {
                        f64::from_bits(u64::MAX)
                    } else {
                        0.0
                    }
                }))
            });
            f(self.x[g], self.y[g], self.z[g], mask);
        }
    }
}

/// What the residual and its gradient share, for one point: the offset from the hinge, the
/// position along the axis, the radial offset, its length (at least 1e-12), the residual
/// between the hinges, and which side of them the point lies on (NaN counting as between).
struct AxialPoint {
    // The gradient's parts: read by the tests' point-by-point reference only (and optimised
    // away from `tube_point_distance`).
    #[cfg_attr(not(test), allow(dead_code))]
    w: [f64; 3],
    t: f64,
    #[cfg_attr(not(test), allow(dead_code))]
    q: [f64; 3],
    #[cfg_attr(not(test), allow(dead_code))]
    rho: f64,
    e: f64,
    before: bool,
    after: bool,
}

#[inline(always)]
fn axial_point(px: f64, py: f64, pz: f64, h: &V3, d: &V3, l: f64, radius: f64) -> AxialPoint {
    let (wx, wy, wz) = (px - h.x, py - h.y, pz - h.z);
    let t = wx * d.x + wy * d.y + wz * d.z;
    let (qx, qy, qz) = (wx - d.x * t, wy - d.y * t, wz - d.z * t);
    let rho = (qx * qx + qy * qy + qz * qz).sqrt().max(1e-12);
    AxialPoint {
        w: [wx, wy, wz],
        t,
        q: [qx, qy, qz],
        rho,
        e: rho - radius,
        before: t < 0.0,
        after: t > l,
    }
}

/// Beyond a hinge: how far along the axis, the distance to the rim (at least 1e-300) and the
/// sign of the radial part, for one point.
#[inline(always)]
fn rim_point(a: &AxialPoint, l: f64) -> (f64, f64, f64) {
    let over = if a.before {
        a.t
    } else if a.after {
        a.t - l
    } else {
        0.0
    };
    let q = (a.e * a.e + over * over).sqrt().max(1e-300);
    let s = if a.e < 0.0 { -1.0 } else { 1.0 };
    (over, q, s)
}

/// The tube residual and its gradient with respect to the hinge `h` (first three) and to the
/// direction `d` taken as a free vector (last three); both sides of the hinges are computed
/// and one is selected, as the lanes do.
///
/// Between the hinges the residual is the distance to the axis minus the radius, and its
/// gradient −n (hinge) and −t·n (direction), n the unit radial direction and t the position
/// along the axis. Beyond a hinge it is the distance to the tube's rim, signed as the radial
/// part (a gauge: residual and gradient flip together, the least-squares model is the same).
/// The lane kernels are tested against it; the Cramér–Rao bound takes its gradients.
pub(crate) fn tube_point(
    px: f64,
    py: f64,
    pz: f64,
    h: &V3,
    d: &V3,
    l: f64,
    radius: f64,
) -> (f64, [f64; 6]) {
    let a = axial_point(px, py, pz, h, d, l, radius);
    let (t, e, [wx, wy, wz]) = (a.t, a.e, a.w);
    let inv = 1.0 / a.rho;
    let (nx, ny, nz) = (a.q[0] * inv, a.q[1] * inv, a.q[2] * inv);
    let inside = !a.before && !a.after;
    let (over, q, s) = rim_point(&a, l);
    let inv_q = s / q;
    // ∂t/∂h = −d, ∂t/∂d = w.
    let (de, dt) = (e * inv_q, over * inv_q);
    let pick = |a: f64, b: f64| if inside { a } else { b };
    (
        pick(e, s * q),
        [
            pick(-nx, -nx * de - d.x * dt),
            pick(-ny, -ny * de - d.y * dt),
            pick(-nz, -nz * de - d.z * dt),
            pick(-nx * t, -nx * (t * de) + wx * dt),
            pick(-ny * t, -ny * (t * de) + wy * dt),
            pick(-nz * t, -nz * (t * de) + wz * dt),
        ],
    )
}

/// [`tube_point`]'s residual alone.
#[inline(always)]
pub(crate) fn tube_point_distance(
    px: f64,
    py: f64,
    pz: f64,
    h: &V3,
    d: &V3,
    l: f64,
    radius: f64,
) -> f64 {
    let a = axial_point(px, py, pz, h, d, l, radius);
    if !a.before && !a.after {
        return a.e;
    }
    let (_, q, s) = rim_point(&a, l);
    s * q
}

/// Geometric residual of a point to the lateral surface of a tube (hinge `h`, unit direction
/// `d`, length `l`, radius `radius`), with its gradient with respect to `h` and to `d` (taken
/// as a free vector): the reference the lane kernels are tested against.
#[cfg(test)]
pub(crate) fn tube_residual(p: &V3, h: &V3, d: &V3, l: f64, radius: f64) -> (f64, V3, V3) {
    let (e, g) = tube_point(p.x, p.y, p.z, h, d, l, radius);
    (e, V3::new(g[0], g[1], g[2]), V3::new(g[3], g[4], g[5]))
}

/// The residual of [`tube_residual`] alone, for the cost passes and the diagnostics.
pub(crate) fn tube_distance(p: &V3, h: &V3, d: &V3, l: f64, radius: f64) -> f64 {
    tube_point_distance(p.x, p.y, p.z, h, d, l, radius)
}

/// One tube's axis and size, for the loops over its points.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tube {
    pub hinge: V3,
    pub dir: V3,
    pub length: f64,
    pub radius: f64,
}

/// What a normal-equation pass over one cloud gives: Σ w·g·gᵀ (upper triangle, row by row),
/// Σ w·g·r, and with the cost Σ 2ρ(r).
pub(crate) struct TubeSums {
    pub m: [f64; 21],
    pub v: [f64; 6],
    pub cost: f64,
}

/// Σ 2ρ(r) over lanes: per-lane sums, and for the Cauchy loss per-lane products of (1 + u)
/// folded into the sum before they can overflow (one logarithm per thousands of points, as
/// `CostSum` does point by point).
struct CostLanes {
    loss: RobustLoss,
    sum: F,
    product: F,
}

impl CostLanes {
    fn new(loss: RobustLoss) -> CostLanes {
        CostLanes {
            loss,
            sum: F::ZERO,
            product: F::ONE,
        }
    }

    /// Adds a group's residuals (the padding lanes hold zero residuals: they add nothing).
    #[inline(always)]
    fn add(&mut self, e: F) {
        let c = self.loss.scale;
        match self.loss.kind {
            LossKind::Squared => self.sum += e * e,
            LossKind::Huber => {
                let (cv, a) = (F::splat(c), e.abs());
                let inner = e * e;
                let outer = F::splat(2.0 * c) * a - F::splat(c * c);
                self.sum += a.simd_gt(cv).select(outer, inner);
            }
            LossKind::Cauchy => {
                let s = e * F::splat(1.0 / c);
                let u = s * s;
                // All four below 1e100 (NaN is not): the common case, in vector code.
                if u.simd_lt(F::splat(1e100)).all() {
                    self.product *= F::ONE + u;
                } else {
                    let (mut p, mut sum) = (self.product.to_array(), self.sum.to_array());
                    for (k, u) in u.to_array().into_iter().enumerate() {
                        if u < 1e100 {
                            p[k] *= 1.0 + u;
                        } else {
                            sum[k] += u.ln_1p(); // a far outlier (or NaN): on its own
                        }
                    }
                    (self.product, self.sum) = (F::new(p), F::new(sum));
                }
                if self.product.simd_gt(F::splat(1e150)).any() {
                    let (mut p, mut sum) = (self.product.to_array(), self.sum.to_array());
                    for k in 0..LANES {
                        if p[k] > 1e150 {
                            sum[k] += p[k].ln();
                            p[k] = 1.0;
                        }
                    }
                    (self.product, self.sum) = (F::new(p), F::new(sum));
                }
            }
        }
    }

    fn total(&self) -> f64 {
        let sum = self.sum.reduce_add();
        match self.loss.kind {
            LossKind::Cauchy => {
                let logs: f64 = self.product.to_array().iter().map(|p| p.ln()).sum();
                self.loss.scale.powi(2) * (sum + logs)
            }
            _ => sum,
        }
    }
}

/// `v` where `mask` is set, 0 elsewhere (None: every lane is set).
#[inline(always)]
pub(crate) fn masked(v: F, mask: Option<F>) -> F {
    match mask {
        Some(m) => m.select(v, F::ZERO),
        None => v,
    }
}

/// One tube's axis and size, splatted over the lanes.
struct TubeLanes {
    h: [F; 3],
    d: [F; 3],
    length: F,
    radius: F,
}

impl TubeLanes {
    fn new(tube: &Tube) -> TubeLanes {
        TubeLanes {
            h: [0, 1, 2].map(|a| F::splat(tube.hinge[a])),
            d: [0, 1, 2].map(|a| F::splat(tube.dir[a])),
            length: F::splat(tube.length),
            radius: F::splat(tube.radius),
        }
    }
}

/// The residuals of one group, with what the gradients need: [`tube_point`] lane by lane.
struct Group {
    e: F,
    /// The gradient, hinge then direction.
    g: [F; 6],
}

/// What the residual and its gradient share, for the four lanes of a group: the offset from
/// the hinge, the position along the axis, the radial offset, its length (at least 1e-12)
/// and the residual between the hinges.
struct Axial {
    w: [F; 3],
    t: F,
    q: [F; 3],
    rho: F,
    e: F,
    before: F,
    after: F,
}

#[inline(always)]
fn axial(x: F, y: F, z: F, tube: &TubeLanes) -> Axial {
    let [hx, hy, hz] = tube.h;
    let [dx, dy, dz] = tube.d;
    let (wx, wy, wz) = (x - hx, y - hy, z - hz);
    let t = wx * dx + wy * dy + wz * dz;
    let (qx, qy, qz) = (wx - dx * t, wy - dy * t, wz - dz * t);
    let r = (qx * qx + qy * qy + qz * qz).sqrt();
    // `max(1e-12)` as a comparison (1e-12 for NaN too, as `max` gives).
    let tiny = F::splat(1e-12);
    let rho = r.simd_gt(tiny).select(r, tiny);
    Axial {
        w: [wx, wy, wz],
        t,
        q: [qx, qy, qz],
        rho,
        e: rho - tube.radius,
        before: t.simd_lt(F::ZERO),
        after: t.simd_gt(tube.length),
    }
}

/// Beyond a hinge: the distance to the rim (at least 1e-300), signed as the radial part, and
/// that sign, for the four lanes.
#[inline(always)]
fn rim(a: &Axial, tube: &TubeLanes) -> (F, F, F) {
    let over = a
        .before
        .select(a.t, a.after.select(a.t - tube.length, F::ZERO));
    let q0 = (a.e * a.e + over * over).sqrt();
    let floor = F::splat(1e-300);
    let q = q0.simd_gt(floor).select(q0, floor);
    let s = a.e.simd_lt(F::ZERO).select(F::splat(-1.0), F::ONE);
    (over, q, s)
}

/// [`tube_point`] for the four lanes of a group.
#[inline(always)]
fn group(x: F, y: F, z: F, tube: &TubeLanes) -> Group {
    let a = axial(x, y, z, tube);
    let (e, t) = (a.e, a.t);
    let inv = F::ONE / a.rho;
    let (nx, ny, nz) = (a.q[0] * inv, a.q[1] * inv, a.q[2] * inv);
    let outside = a.before | a.after;
    if !outside.any() {
        // Most groups (a scan's points come in order along the surface): the rim's square
        // root and division are only paid where a lane lies beyond a hinge.
        return Group {
            e,
            g: [-nx, -ny, -nz, -nx * t, -ny * t, -nz * t],
        };
    }
    let (over, q, s) = rim(&a, tube);
    let inv_q = s / q;
    let (de, dt) = (e * inv_q, over * inv_q);
    let pick = |inside: F, beyond: F| outside.select(beyond, inside);
    let tde = t * de;
    let ([dx, dy, dz], [wx, wy, wz]) = (tube.d, a.w);
    Group {
        e: pick(e, s * q),
        g: [
            pick(-nx, -nx * de - dx * dt),
            pick(-ny, -ny * de - dy * dt),
            pick(-nz, -nz * de - dz * dt),
            pick(-nx * t, -nx * tde + wx * dt),
            pick(-ny * t, -ny * tde + wy * dt),
            pick(-nz * t, -nz * tde + wz * dt),
        ],
    }
}

/// [`group`]'s residuals alone: [`tube_point_distance`] lane by lane.
#[inline(always)]
fn group_distance(x: F, y: F, z: F, tube: &TubeLanes) -> F {
    let a = axial(x, y, z, tube);
    let outside = a.before | a.after;
    if !outside.any() {
        return a.e;
    }
    let (_, q, s) = rim(&a, tube);
    outside.select(s * q, a.e)
}

/// The normal-equation sums of a cloud against one tube, with the IRLS weight w(r) = ρ′(r)/r,
/// and with `COST` the cost of the same residuals (NaN without).
pub(crate) fn normal_sums<const COST: bool>(
    cloud: &Lanes,
    tube: &Tube,
    loss: RobustLoss,
) -> TubeSums {
    let c = loss.scale;
    // The loss picked once, outside the loop over the points.
    match loss.kind {
        LossKind::Squared => sums_with::<COST>(cloud, tube, loss, |_| F::ONE),
        LossKind::Huber => {
            let cv = F::splat(c);
            sums_with::<COST>(cloud, tube, loss, move |r: F| {
                let a = r.abs();
                a.simd_gt(cv).select(cv / a, F::ONE)
            })
        }
        LossKind::Cauchy => {
            let inv_c = F::splat(1.0 / c);
            sums_with::<COST>(cloud, tube, loss, move |r: F| {
                let s = r * inv_c;
                F::ONE / (F::ONE + s * s)
            })
        }
    }
}

#[inline(always)]
fn sums_with<const COST: bool>(
    cloud: &Lanes,
    tube: &Tube,
    loss: RobustLoss,
    weight: impl Fn(F) -> F,
) -> TubeSums {
    let lanes = TubeLanes::new(tube);
    let mut m = [F::ZERO; 21];
    let mut v = [F::ZERO; 6];
    let mut cost = CostLanes::new(loss);
    let mut add = |e: F, g: [F; 6]| {
        if COST {
            cost.add(e);
        }
        let w = weight(e);
        let mut idx = 0;
        for r in 0..6 {
            let wr = w * g[r];
            v[r] += wr * e;
            for col in r..6 {
                m[idx] += wr * g[col];
                idx += 1;
            }
        }
    };
    let masked_group = |x, y, z, mask: Option<F>| {
        let Group { e, g } = group(x, y, z, &lanes);
        match mask {
            None => (e, g),
            Some(_) => (masked(e, mask), g.map(|gq| masked(gq, mask))),
        }
    };
    if cloud.is_weighted() {
        // The padding lanes' scale is 0: they add nothing.
        cloud.for_each_scaled_group(|x, y, z, mask, s| {
            let (e, g) = masked_group(x, y, z, mask);
            add(e * s, g.map(|gq| gq * s));
        });
    } else {
        cloud.for_each_group(|x, y, z, mask| {
            let (e, g) = masked_group(x, y, z, mask);
            add(e, g);
        });
    }
    TubeSums {
        m: m.map(|s| s.reduce_add()),
        v: v.map(|s| s.reduce_add()),
        cost: if COST { cost.total() } else { f64::NAN },
    }
}

/// The cost Σ 2ρ(r) of a cloud against one tube: the residuals of [`normal_sums`], summed the
/// same way (its cost, bit for bit).
pub(crate) fn cost_sum(cloud: &Lanes, tube: &Tube, loss: RobustLoss) -> f64 {
    let lanes = TubeLanes::new(tube);
    let mut cost = CostLanes::new(loss);
    if cloud.is_weighted() {
        cloud.for_each_scaled_group(|x, y, z, mask, s| {
            cost.add(masked(group_distance(x, y, z, &lanes), mask) * s);
        });
    } else {
        cloud.for_each_group(|x, y, z, mask| {
            cost.add(masked(group_distance(x, y, z, &lanes), mask));
        });
    }
    cost.total()
}

#[cfg(test)]
mod tests {
    use super::super::loss::CostSum;
    use super::*;

    #[test]
    fn tube_gradients_match_finite_differences() {
        let h = V3::new(1.0, -2.0, 0.5);
        let d = V3::new(0.8, 0.5, -0.2).normalize();
        for p in [
            V3::new(5.0, 3.0, 2.0),   // inside the extent
            V3::new(-3.0, -4.0, 1.0), // before the hinge
            V3::new(30.0, 12.0, 1.0), // beyond the end
        ] {
            let (_, gh, gd) = tube_residual(&p, &h, &d, 20.0, 4.0);
            let eps = 1e-6;
            for k in 0..3 {
                let mut dp = V3::zeros();
                dp[k] = eps;
                let f = |h: V3, d: V3| tube_residual(&p, &h, &d, 20.0, 4.0).0;
                let nh = (f(h + dp, d) - f(h - dp, d)) / (2.0 * eps);
                let nd = (f(h, d + dp) - f(h, d - dp)) / (2.0 * eps);
                assert!(
                    (gh[k] - nh).abs() < 1e-6,
                    "∂/∂h{k} at {p:?}: {} vs {nh}",
                    gh[k]
                );
                assert!(
                    (gd[k] - nd).abs() < 1e-6,
                    "∂/∂d{k} at {p:?}: {} vs {nd}",
                    gd[k]
                );
            }
        }
    }

    #[test]
    fn tube_distance_is_the_residual() {
        let h = V3::new(1.0, -2.0, 0.5);
        let d = V3::new(0.8, 0.5, -0.2).normalize();
        for p in [
            V3::new(5.0, 3.0, 2.0),
            V3::new(-3.0, -4.0, 1.0),
            V3::new(30.0, 12.0, 1.0),
            V3::new(f64::NAN, 0.0, 0.0),
            // On the axis, and on the rim.
            h + d * 5.0,
            h + d * 20.0 + V3::new(0.0, 0.0, 4.0).cross(&d).normalize() * 4.0,
        ] {
            let (e, _, _) = tube_residual(&p, &h, &d, 20.0, 4.0);
            let r = tube_distance(&p, &h, &d, 20.0, 4.0);
            assert!(r == e || (r.is_nan() && e.is_nan()), "{p:?}: {r} vs {e}");
        }
    }

    /// Points about a tube: most near its surface, some beyond each hinge, some far off.
    fn scattered(n: usize, tube: &Tube) -> Vec<V3> {
        let [e1, e2] = super::super::three_cylinders::perpendiculars(tube.dir);
        let mut k = 0.377_f64;
        let mut next = || {
            k = (k * 7919.0 + 0.317).fract();
            k
        };
        (0..n)
            .map(|_| {
                let t = (next() * 1.4 - 0.2) * tube.length;
                let a = next() * std::f64::consts::TAU;
                let r = tube.radius + (next() - 0.5) * if next() < 0.05 { 8.0 } else { 0.1 };
                tube.hinge + tube.dir * t + (e1 * a.cos() + e2 * a.sin()) * r
            })
            .collect()
    }

    #[test]
    fn lane_sums_equal_point_by_point_sums_to_rounding() {
        // Every cloud size mod LANES (the padding must add nothing), every loss, unweighted and
        // weighted (each residual and gradient scaled by its point's scale).
        let tube = Tube {
            hinge: V3::new(1.0, -2.0, 0.5),
            dir: V3::new(0.8, 0.5, -0.2).normalize(),
            length: 20.0,
            radius: 4.0,
        };
        for n in [1, 2, 3, 4, 5, 7, 1001] {
            let pts = scattered(n, &tube);
            let scales: Vec<f64> = (0..n).map(|i| 0.3 + (i % 7) as f64 * 0.25).collect();
            for (lanes, scale) in [
                (Lanes::new(&pts), vec![1.0; n]),
                (Lanes::weighted(&pts, &scales), scales.clone()),
            ] {
                assert_eq!(lanes.len(), n);
                for kind in [LossKind::Squared, LossKind::Huber, LossKind::Cauchy] {
                    let loss = RobustLoss { kind, scale: 0.05 };
                    let mut m = [0.0; 21];
                    let mut v = [0.0; 6];
                    let mut cost = CostSum::new(loss);
                    for (p, s) in pts.iter().zip(&scale) {
                        let (e, gh, gd) = tube_residual(p, &tube.hinge, &tube.dir, 20.0, 4.0);
                        let (e, gh, gd) = (e * s, gh * *s, gd * *s);
                        cost.add(e);
                        let w = loss.weight(e);
                        let g = [gh.x, gh.y, gh.z, gd.x, gd.y, gd.z];
                        let mut idx = 0;
                        for r in 0..6 {
                            v[r] += w * g[r] * e;
                            for c in r..6 {
                                m[idx] += w * g[r] * g[c];
                                idx += 1;
                            }
                        }
                    }
                    let with = normal_sums::<true>(&lanes, &tube, loss);
                    let without = normal_sums::<false>(&lanes, &tube, loss);
                    let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale;
                    let big = m.iter().chain(&v).fold(1.0f64, |a, b| a.max(b.abs()));
                    for i in 0..21 {
                        assert!(close(with.m[i], m[i], big), "n {n} {kind:?} m{i}");
                        assert_eq!(with.m[i], without.m[i]);
                    }
                    for i in 0..6 {
                        assert!(close(with.v[i], v[i], big), "n {n} {kind:?} v{i}");
                        assert_eq!(with.v[i], without.v[i]);
                    }
                    assert!(without.cost.is_nan());
                    assert!(
                        close(with.cost, cost.total(), cost.total().abs().max(1e-300)),
                        "n {n} {kind:?}: cost {} vs {}",
                        with.cost,
                        cost.total()
                    );
                    // The cost pass sums exactly as the normal-equation pass does.
                    assert_eq!(cost_sum(&lanes, &tube, loss), with.cost, "n {n} {kind:?}");
                }
            }
        }
    }
}
