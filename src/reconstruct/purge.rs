//! Purge (paper §3.2, first step): drop the points that do not belong to the surface. Here the
//! isolated ones: a point with fewer than `min_neighbours` others within `radius` mm is an
//! outlier (the radius-outlier filter of point-cloud libraries). The table and the base leave
//! white-light clouds by their colour class, before this.

use super::grid::Grid;

/// For each point, whether it has at least `min_neighbours` other points within `radius`.
pub fn radius_inliers(points: &[[f64; 3]], radius: f64, min_neighbours: usize) -> Vec<bool> {
    let grid = Grid::new(points, radius);
    (0..points.len())
        .map(|i| {
            let mut count = 0usize;
            grid.neighbours(i, |_| {
                count += 1;
                count < min_neighbours
            });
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
