//! Purge (paper §3.2, first step): drop the points that do not belong to the surface. Here the
//! isolated ones: a point with fewer than `min_neighbours` others within `radius` mm is an
//! outlier (the radius-outlier filter of point-cloud libraries). The table and the base leave
//! white-light clouds by their colour class, before this.

use super::grid::Cells;

/// For each point, whether it has at least `min_neighbours` other points within `radius`.
///
/// Cells one radius wide: a point's neighbours lie in its cell's 3 × 3 × 3 block. Its own cell
/// is searched first, and the search stops at the `min_neighbours`-th neighbour: in a dense
/// cloud most points are settled within their own cell.
pub fn radius_inliers(points: &[[f64; 3]], radius: f64, min_neighbours: usize) -> Vec<bool> {
    if min_neighbours == 0 || points.is_empty() {
        return vec![true; points.len()];
    }
    let cells = Cells::new(points, radius);
    let r2 = radius * radius;
    let mut keep = vec![false; points.len()];
    cells.for_each_block(|c, around| {
        for &i in cells.members(c) {
            let p = points[i];
            let mut count = 0usize;
            'search: for &o in around {
                for &j in cells.members(o) {
                    let q = points[j];
                    let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2);
                    if j != i && d2 <= r2 {
                        count += 1;
                        if count >= min_neighbours {
                            break 'search;
                        }
                    }
                }
            }
            keep[i] = count >= min_neighbours;
        }
    });
    keep
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radius_inliers_agree_with_brute_force() {
        use rand::{Rng, SeedableRng};
        for (seed, n, extent) in [(1u64, 3000, 5.0), (2, 3000, 20.0), (3, 500, 2.0)] {
            let mut r = rand_chacha::ChaCha12Rng::seed_from_u64(seed);
            let pts: Vec<[f64; 3]> = (0..n)
                .map(|_| std::array::from_fn(|_| r.random_range(0.0..extent)))
                .collect();
            for k in [1, 3, 8] {
                let fast = radius_inliers(&pts, 0.6, k);
                for (i, p) in pts.iter().enumerate() {
                    let near = pts
                        .iter()
                        .enumerate()
                        .filter(|(j, q)| {
                            *j != i && (0..3).map(|a| (p[a] - q[a]).powi(2)).sum::<f64>() <= 0.36
                        })
                        .count();
                    assert_eq!(fast[i], near >= k, "seed {seed}, k {k}, point {i}");
                }
            }
        }
    }

    #[test]
    fn isolated_points_are_purged_and_a_dense_patch_kept() {
        let mut pts: Vec<[f64; 3]> = (0..20)
            .flat_map(|i| (0..20).map(move |j| [i as f64 * 0.2, j as f64 * 0.2, 0.0]))
            .collect();
        pts.push([1.0, 1.0, 3.0]);
        pts.push([10.0, 0.0, 0.0]);
        let keep = radius_inliers(&pts, 0.5, 4);
        assert!(keep[..400].iter().all(|k| *k));
        assert!(!keep[400] && !keep[401]);
    }
}
