//! Minimax lines (paper eqs. 1–9): the direction through the centroid that minimises the
//! largest distance of the points from the line, first in the instrument's xy-plane, then in
//! the plane spanned by that direction and z.
//!
//! Solved exactly: the largest distance from a line through the centroid c with unit normal n
//! is max |(pᵢ − c)·n|, half the width of Q = {pᵢ − c} ∪ {c − pᵢ} across n. conv(Q) is
//! symmetric about the origin, and the minimum width of a convex polygon is attained across
//! one of its edges. Hence: hull of Q (Andrew's monotone chain, O(n log n), after an O(n)
//! filter of the points that cannot be hull vertices), then each hull
//! edge's direction scored by the hull's support across it (O(h²) in the hull size). The brute
//! force over all candidate edges is kept as the tests' oracle.

use crate::reconstruct::error::ReconstructError;

type P2 = [f64; 2];

fn cross(o: P2, a: P2, b: P2) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Convex hull, counter-clockwise, without collinear points.
fn hull(mut pts: Vec<P2>) -> Vec<P2> {
    pts.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut lower: Vec<P2> = Vec::with_capacity(pts.len());
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<P2> = Vec::with_capacity(pts.len());
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The points that can be hull vertices: those not strictly inside the octagon of the extreme
/// points along eight directions (Akl–Toussaint). For a phalanx's projection, a dense filled
/// strip, this drops most points in O(n) before the O(n log n) sort.
fn hull_candidates(pts: &[P2]) -> Vec<P2> {
    // The extremes along all eight directions in one pass over the points: the projections
    // on (±1, 0), (±1, ±1), (0, ±1) are ±x, ±y, ±(x + y), ±(x − y) exactly, and only each
    // extreme's index is carried (carrying the point with its value through eight blends
    // per point was a tenth of a white-light pose's fit).
    let mut value = [f64::NEG_INFINITY; 8];
    let mut index = [0usize; 8];
    for (i, p) in pts.iter().enumerate() {
        let (x, y) = (p[0], p[1]);
        let s = [x, x + y, y, y - x, -x, -x - y, -y, x - y];
        for k in 0..8 {
            if s[k] > value[k] {
                value[k] = s[k];
                index[k] = i;
            }
        }
    }
    let mut poly: Vec<P2> = index.iter().map(|&i| pts[i]).collect();
    poly.dedup();
    while poly.len() > 1 && poly.first() == poly.last() {
        poly.pop();
    }
    if poly.len() < 3 {
        return pts.to_vec();
    }
    // Each edge as a line a·x + b·y + c, positive strictly inside (the cross product of
    // `cross`, expanded), padded to eight by repeating the first: every point is then tested
    // against eight lines without a branch or an index modulo (the `any` over `cross` with
    // `% m` took half of the minimax time).
    let m = poly.len();
    let mut lines = [[0.0f64; 3]; 8];
    for k in 0..8 {
        let (a, b) = (poly[k % m], poly[(k + 1) % m]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        // cross(a, b, p) = ex·(p_y − a_y) − ey·(p_x − a_x)
        lines[k] = [-ey, ex, ey * a[0] - ex * a[1]];
    }
    pts.iter()
        .copied()
        .filter(|p| {
            let mut inside = true;
            for l in &lines {
                inside &= l[0] * p[0] + l[1] * p[1] + l[2] > 0.0;
            }
            !inside
        })
        .collect()
}

/// The hull of {pᵢ} ∪ {−pᵢ}: the hull of the union of the two hulls, so the sort sees only the
/// candidates of one half.
fn symmetric_hull(pts: &[P2]) -> Vec<P2> {
    let half = hull(hull_candidates(pts));
    let mut both = half.clone();
    both.extend(half.iter().map(|p| [-p[0], -p[1]]));
    hull(both)
}

fn centroid(points: &[P2]) -> P2 {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
    [sx / n, sy / n]
}

fn check(points: &[P2]) -> Result<(), ReconstructError> {
    if points.len() < 2 {
        return Err(ReconstructError::TooFewPoints {
            found: points.len(),
            needed: 2,
        });
    }
    if let Some(index) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(ReconstructError::NonFinite { index });
    }
    Ok(())
}

/// The largest distance of `points` from the line through their centroid along unit `dir`.
pub fn width_2d(points: &[P2], dir: P2) -> f64 {
    let c = centroid(points);
    points
        .iter()
        .map(|p| ((p[0] - c[0]) * dir[1] - (p[1] - c[1]) * dir[0]).abs())
        .fold(0.0, f64::max)
}

/// The unit direction of the minimax line through the centroid (eqs. 1–4), exactly, and its
/// largest point distance. The sign is such that the first nonzero component is positive.
pub fn minimax_direction_2d(points: &[P2]) -> Result<(P2, f64), ReconstructError> {
    check(points)?;
    let c = centroid(points);
    // The centred points; Q is them and their reflections.
    let q: Vec<P2> = points.iter().map(|p| [p[0] - c[0], p[1] - c[1]]).collect();
    let scale = q
        .iter()
        .map(|d| d[0].abs().max(d[1].abs()))
        .fold(0.0, f64::max);
    if scale == 0.0 {
        return Err(ReconstructError::Degenerate);
    }
    let h = symmetric_hull(&q);
    if h.len() < 3 {
        // All points on one line through the centroid: that line, at distance zero.
        let far = h
            .iter()
            .copied()
            .max_by(|a, b| a[0].hypot(a[1]).total_cmp(&b[0].hypot(b[1])))
            .unwrap();
        let len = far[0].hypot(far[1]);
        return Ok((canonical([far[0] / len, far[1] / len]), 0.0));
    }
    // Each edge direction is scored by the hull's true support across it (its farthest vertex
    // along the edge's normal), not by the distance of the edge's own line: an edge between two
    // nearly coincident points has a direction ruled by rounding, and its line need not support
    // the hull. The farthest vertex is found by rotating calipers: going round the hull edge by
    // edge, the vertex farthest along the edge's normal only moves forward, so one pass finds
    // them all, O(h). (Scanning every vertex for every edge, O(h²), was a tenth of a
    // white-light pose's fit; the brute-force oracle still checks the result.)
    let m = h.len();
    let side = |v: &P2, d: &P2| v[0] * d[1] - v[1] * d[0];
    let mut best = (f64::INFINITY, [1.0, 0.0]);
    let mut k: Option<usize> = None;
    for i in 0..m {
        let (a, b) = (h[i], h[(i + 1) % m]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let len = e[0].hypot(e[1]);
        if len <= 1e-9 * scale {
            continue;
        }
        let d = [e[0] / len, e[1] / len];
        // The support across d is max |side| over the hull; by its central symmetry, the
        // maximum of −side, which a hill climb from the last edge's vertex reaches.
        let mut j = match k {
            Some(j) => j,
            None => (0..m)
                .max_by(|&x, &y| (-side(&h[x], &d)).total_cmp(&-side(&h[y], &d)))
                .unwrap_or(0),
        };
        for _ in 0..m {
            let next = (j + 1) % m;
            if -side(&h[next], &d) >= -side(&h[j], &d) {
                j = next;
            } else {
                break;
            }
        }
        k = Some(j);
        let support = side(&h[j], &d).abs();
        if support < best.0 {
            best = (support, d);
        }
    }
    // Report the width recomputed from the points (the edge distance equals it up to rounding).
    let dir = canonical(best.1);
    Ok((dir, width_2d(points, dir)))
}

fn canonical(d: P2) -> P2 {
    if d[0] < 0.0 || (d[0] == 0.0 && d[1] < 0.0) {
        [-d[0], -d[1]]
    } else {
        d
    }
}

/// The same minimum by brute force, O(n³): every edge of conv(Q) joins two of its points, so
/// the optimum is among the directions qᵢ − qⱼ and qᵢ + qⱼ. For tests only.
pub fn minimax_direction_2d_brute_force(points: &[P2]) -> Result<(P2, f64), ReconstructError> {
    check(points)?;
    let c = centroid(points);
    let q: Vec<P2> = points.iter().map(|p| [p[0] - c[0], p[1] - c[1]]).collect();
    let mut best = (f64::INFINITY, [1.0, 0.0]);
    for i in 0..q.len() {
        for j in 0..q.len() {
            for d in [
                [q[i][0] - q[j][0], q[i][1] - q[j][1]],
                [q[i][0] + q[j][0], q[i][1] + q[j][1]],
            ] {
                let len = d[0].hypot(d[1]);
                if len < 1e-300 {
                    continue;
                }
                let u = [d[0] / len, d[1] / len];
                let w = width_2d(points, u);
                if w < best.0 {
                    best = (w, u);
                }
            }
        }
    }
    if !best.0.is_finite() {
        return Err(ReconstructError::Degenerate);
    }
    Ok((canonical(best.1), best.0))
}

/// How eq. 9 combines the two in-plane directions into a 3-D unit vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Eq9 {
    /// As printed: [a_x, a_y, v_z] normalised. It equals the geometric direction only when
    /// v_a = 1; for a phalanx tilted out of the xy-plane it overstates the tilt's in-plane
    /// share. Kept as the default because it is the paper's method.
    #[default]
    AsPrinted,
    /// The direction whose projections the two fits found: v_a·â + v_z·ẑ.
    Geometric,
}

/// The phalanx direction of eqs. 1–9 from its points (instrument frame, z the observation
/// direction): the xy minimax direction â, then the minimax direction v in the (â, z) plane,
/// combined by eq. 9. Needs at least three points that are not all on one line.
pub fn phalanx_direction(points: &[[f64; 3]], eq9: Eq9) -> Result<[f64; 3], ReconstructError> {
    if points.len() < 3 {
        return Err(ReconstructError::TooFewPoints {
            found: points.len(),
            needed: 3,
        });
    }
    if let Some(index) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(ReconstructError::NonFinite { index });
    }
    let xy: Vec<P2> = points.iter().map(|p| [p[0], p[1]]).collect();
    let (a, _) = minimax_direction_2d(&xy)?;
    let az: Vec<P2> = points
        .iter()
        .map(|p| [p[0] * a[0] + p[1] * a[1], p[2]])
        .collect();
    let (v, _) = minimax_direction_2d(&az)?;
    let d = match eq9 {
        Eq9::AsPrinted => [a[0], a[1], v[1]],
        Eq9::Geometric => [v[0] * a[0], v[0] * a[1], v[1]],
    };
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if !(n > 0.0) {
        return Err(ReconstructError::Degenerate);
    }
    Ok([d[0] / n, d[1] / n, d[2] / n])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cloud() -> impl Strategy<Value = Vec<P2>> {
        prop::collection::vec(
            (-50.0..50.0f64, -50.0..50.0f64).prop_map(|(x, y)| [x, y]),
            3..30,
        )
    }

    proptest! {
        #[test]
        fn exact_solver_matches_the_brute_force_oracle(points in cloud()) {
            let (_, w) = minimax_direction_2d(&points).unwrap();
            let (_, wb) = minimax_direction_2d_brute_force(&points).unwrap();
            prop_assert!((w - wb).abs() <= 1e-9 * wb.max(1.0), "exact {w} vs brute force {wb}");
        }

        #[test]
        fn the_width_is_invariant_under_rigid_motion_and_order(points in cloud(), angle in 0.0..std::f64::consts::TAU, tx in -100.0..100.0f64, ty in -100.0..100.0f64) {
            let (c, s) = (angle.cos(), angle.sin());
            let mut moved: Vec<P2> = points.iter().map(|p| [c * p[0] - s * p[1] + tx, s * p[0] + c * p[1] + ty]).collect();
            moved.reverse();
            let (_, w0) = minimax_direction_2d(&points).unwrap();
            let (_, w1) = minimax_direction_2d(&moved).unwrap();
            prop_assert!((w0 - w1).abs() <= 1e-9 * w0.max(1.0));
        }
    }

    /// Also the regression test for scoring hull edges by their own line's distance: a dense
    /// cylinder left two nearly coincident hull points whose edge had a rounding-made
    /// direction, and the solver returned it (width 9.26 mm against the true 8 mm).
    #[test]
    fn a_noiseless_straight_cylinder_gives_its_axis() {
        // Points on a cylinder of radius 8 around a tilted axis: all eq-9 variants agree when
        // the axis lies in the xy-plane; the geometric one recovers a tilted axis exactly.
        let axis = [0.8f64, 0.6 * 0.8, 0.6];
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        let axis = axis.map(|x| x / n);
        let mut points = Vec::new();
        for i in 0..200 {
            let t = -20.0 + 0.2 * i as f64;
            for k in 0..36 {
                let phi = k as f64 * std::f64::consts::TAU / 36.0;
                // An orthonormal pair perpendicular to the axis.
                let u = [-axis[1], axis[0], 0.0];
                let un = (u[0] * u[0] + u[1] * u[1]).sqrt();
                let u = u.map(|x| x / un);
                let w = [
                    axis[1] * u[2] - axis[2] * u[1],
                    axis[2] * u[0] - axis[0] * u[2],
                    axis[0] * u[1] - axis[1] * u[0],
                ];
                points.push(std::array::from_fn(|d| {
                    t * axis[d] + 8.0 * (phi.cos() * u[d] + phi.sin() * w[d])
                }));
            }
        }
        let d = phalanx_direction(&points, Eq9::Geometric).unwrap();
        let dot = (d[0] * axis[0] + d[1] * axis[1] + d[2] * axis[2]).abs();
        assert!(
            dot > 1.0 - 1e-6,
            "geometric eq. 9 direction off the axis: {d:?}"
        );
        let printed = phalanx_direction(&points, Eq9::AsPrinted).unwrap();
        let dot = (printed[0] * axis[0] + printed[1] * axis[1] + printed[2] * axis[2]).abs();
        assert!(
            dot < 1.0 - 1e-3,
            "as printed, eq. 9 must differ for a tilted axis: {printed:?}"
        );
    }

    #[test]
    fn degenerate_input_gives_typed_errors() {
        assert_eq!(
            minimax_direction_2d(&[[1.0, 1.0]]),
            Err(ReconstructError::TooFewPoints {
                found: 1,
                needed: 2
            })
        );
        assert_eq!(
            minimax_direction_2d(&[[1.0, 1.0], [1.0, 1.0]]),
            Err(ReconstructError::Degenerate)
        );
        assert_eq!(
            minimax_direction_2d(&[[0.0, 0.0], [f64::NAN, 1.0]]),
            Err(ReconstructError::NonFinite { index: 1 })
        );
        // Collinear points: the line through them, at zero distance.
        let (d, w) = minimax_direction_2d(&[[0.0, 0.0], [1.0, 2.0], [2.0, 4.0]]).unwrap();
        assert!(w < 1e-12 && (d[1] / d[0] - 2.0).abs() < 1e-12);
        assert_eq!(
            phalanx_direction(&[[0.0; 3]; 2], Eq9::AsPrinted),
            Err(ReconstructError::TooFewPoints {
                found: 2,
                needed: 3
            })
        );
    }
}
