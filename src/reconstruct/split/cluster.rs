//! Detached clusters (paper §3.2, the purge of what does not belong to the phalanx): after the
//! radius purge, a phalanx's points may still hold a clump of mislabelled points far from the
//! phalanx — mixed colours along the table's or another body's edge, a hand-cropping leftover.
//! The minimax line of eqs. 1–9 is a Chebyshev fit: one such clump 70 mm away turned a medial
//! start by 60° and left its central band empty (regression test in `cylinder.rs`). Points are
//! grouped into clusters of grid cells `gap` wide that touch (26-neighbourhood); clusters with
//! fewer than `min_share` of the largest cluster's points are dropped, so a phalanx split in
//! two by an occluding neighbour keeps both halves.

use super::grid::Cells;

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// For each point, whether it belongs to a main cluster (see the module text).
pub fn main_clusters(points: &[[f64; 3]], gap: f64, min_share: f64) -> Vec<bool> {
    if points.is_empty() {
        return Vec::new();
    }
    let cells = Cells::new(points, gap);
    let mut parent: Vec<usize> = (0..cells.len()).collect();
    cells.for_each_block(|c, around| {
        for &o in &around[1..] {
            let (a, b) = (find(&mut parent, c), find(&mut parent, o));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    });
    let mut size = vec![0usize; cells.len()];
    for c in 0..cells.len() {
        let r = find(&mut parent, c);
        size[r] += cells.members(c).len();
    }
    let largest = size.iter().copied().max().unwrap_or(0) as f64;
    let keep_root: Vec<bool> = size
        .iter()
        .map(|&s| s > 0 && s as f64 >= min_share * largest)
        .collect();
    (0..points.len())
        .map(|i| keep_root[find(&mut parent, cells.cell_of(i))])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn patch(origin: [f64; 3], n: usize, pitch: f64) -> Vec<[f64; 3]> {
        (0..n)
            .flat_map(|i| {
                (0..n).map(move |j| {
                    [
                        origin[0] + i as f64 * pitch,
                        origin[1] + j as f64 * pitch,
                        origin[2],
                    ]
                })
            })
            .collect()
    }

    #[test]
    fn a_small_far_clump_goes_and_two_large_halves_stay() {
        let mut pts = patch([0.0; 3], 40, 0.25); // 1600 points, 10 mm square
        pts.extend(patch([30.0, 0.0, 0.0], 30, 0.25)); // 900, 20 mm beyond a gap
        pts.extend(patch([-70.0, 5.0, 2.0], 5, 0.25)); // 25 stray points
        let keep = main_clusters(&pts, 2.0, 0.1);
        assert!(keep[..2500].iter().all(|k| *k), "both halves kept");
        assert!(keep[2500..].iter().all(|k| !*k), "the clump dropped");
    }

    #[test]
    fn one_cluster_keeps_everything_and_none_is_empty() {
        let pts = patch([1.0, 2.0, 3.0], 10, 0.5);
        assert!(main_clusters(&pts, 2.0, 0.1).iter().all(|k| *k));
        assert!(main_clusters(&[], 2.0, 0.1).is_empty());
    }
}
