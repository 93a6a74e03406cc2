//! The colour clean-up that plays the role of the paper's morphology operations (§3.2): each
//! point takes the class held by the majority of the points in its neighbourhood, the 3 × 3 × 3
//! block of voxels around its own (voxels of 2/3 of the vote radius, so the block reaches about
//! one radius either side: a cubic structuring element, as image morphology uses square ones).
//! Mixed-colour pixels along the image edges come out of the nearest-paint split with a
//! neighbour's class, scattered among points of the right one; the vote returns them. Counts
//! are per voxel and the vote reads the first pass's classes (a Jacobi update), so the result
//! does not depend on point order.
//!
//! Voxel blocks rather than a ball around each point: measured on a white-light pose, the ball
//! query (some 300 distance tests per point at 0.8 mm) took half the pose's reconstruction
//! time; the block sums are computed once per voxel.

use super::grid::Cells;

/// The majority class of each point's voxel block; ties keep the point's own class.
/// `classes[i] < n_classes` for every point; a `radius` of 0 turns the vote off.
pub fn majority_vote(
    points: &[[f64; 3]],
    classes: &[usize],
    n_classes: usize,
    radius: f64,
) -> Vec<usize> {
    if radius <= 0.0 || points.is_empty() {
        return classes.to_vec();
    }
    let nc = n_classes;
    let cells = Cells::new(points, radius * 2.0 / 3.0);
    // Per cell the class counts, then the block sums.
    let mut counts = vec![0u32; cells.len() * nc];
    for (i, &c) in classes.iter().enumerate() {
        counts[cells.cell_of(i) * nc + c] += 1;
    }
    let mut block = vec![0u32; counts.len()];
    cells.for_each_block(|s, around| {
        let sum = &mut block[s * nc..(s + 1) * nc];
        for &o in around {
            for (b, &n) in sum.iter_mut().zip(&counts[o * nc..(o + 1) * nc]) {
                *b += n;
            }
        }
    });
    classes
        .iter()
        .enumerate()
        .map(|(i, &own)| {
            let s = cells.cell_of(i);
            let sum = &block[s * nc..(s + 1) * nc];
            let (best, n) =
                sum.iter().enumerate().fold(
                    (own, sum[own]),
                    |b, (k, &c)| if c > b.1 { (k, c) } else { b },
                );
            if n > sum[own] { best } else { own }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stray_label_inside_a_patch_takes_the_patch_class() {
        let pts: Vec<[f64; 3]> = (0..10)
            .flat_map(|i| (0..10).map(move |j| [i as f64 * 0.2, j as f64 * 0.2, 0.0]))
            .collect();
        let mut classes = vec![1; 100];
        classes[55] = 2;
        // A second patch of class 0 far away keeps its class.
        let mut all = pts.clone();
        all.extend(pts.iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
        classes.extend(std::iter::repeat_n(0, 100));
        let voted = majority_vote(&all, &classes, 3, 0.5);
        assert_eq!(voted[55], 1);
        assert!(voted[..100].iter().all(|&c| c == 1));
        assert!(voted[100..].iter().all(|&c| c == 0));
    }

    #[test]
    fn the_boundary_between_two_patches_stays_put() {
        // Two classes meeting along x = 1: no point changes class.
        let pts: Vec<[f64; 3]> = (0..20)
            .flat_map(|i| (0..10).map(move |j| [i as f64 * 0.1, j as f64 * 0.1, 0.0]))
            .collect();
        let classes: Vec<usize> = pts.iter().map(|p| usize::from(p[0] >= 1.0)).collect();
        let voted = majority_vote(&pts, &classes, 2, 0.3);
        let changed = voted.iter().zip(&classes).filter(|(a, b)| a != b).count();
        assert!(
            changed <= 10,
            "{changed} points changed class at a clean boundary"
        );
    }

    #[test]
    fn zero_radius_leaves_the_classes_alone() {
        let pts = [[0.0; 3], [0.1, 0.0, 0.0]];
        assert_eq!(majority_vote(&pts, &[0, 1], 2, 0.0), vec![0, 1]);
    }
}
