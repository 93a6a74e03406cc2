//! Purge (paper §3.2, first step): drop the points that do not belong to the surface. Here the
//! isolated ones: a point with fewer than `min_neighbours` others within `radius` mm is an
//! outlier (the radius-outlier filter of point-cloud libraries). A hash grid of cells one
//! radius wide makes it O(n); written here rather than pulling in a k-d tree crate because the
//! neighbourhood query is fixed-radius and the grid is twenty lines.

use std::collections::HashMap;

/// For each point, whether it has at least `min_neighbours` other points within `radius`.
pub fn radius_inliers(points: &[[f64; 3]], radius: f64, min_neighbours: usize) -> Vec<bool> {
    let key = |p: &[f64; 3]| p.map(|x| (x / radius).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i);
    }
    let r2 = radius * radius;
    points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let k = key(p);
            let mut count = 0usize;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(cell) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            count += cell
                                .iter()
                                .filter(|&&j| {
                                    j != i
                                        && (0..3)
                                            .map(|d| (points[j][d] - p[d]).powi(2))
                                            .sum::<f64>()
                                            <= r2
                                })
                                .count();
                        }
                    }
                }
                if count >= min_neighbours {
                    break;
                }
            }
            count >= min_neighbours
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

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
