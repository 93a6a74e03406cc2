//! The colour clean-up that plays the role of the paper's morphology operations (§3.2): each
//! point takes the class held by the majority of the points within a radius (itself
//! included). Mixed-colour pixels along the image edges come out of the nearest-paint split
//! with a neighbour's class, scattered among points of the right one; the vote returns them.
//! Every point votes with the classes of the first pass (a Jacobi update), so the result does
//! not depend on point order.

use super::grid::Grid;

/// The majority class of each point's neighbourhood within `radius`; ties keep the point's own
/// class. `classes[i] < n_classes` for every point.
pub fn majority_vote(
    points: &[[f64; 3]],
    classes: &[usize],
    n_classes: usize,
    radius: f64,
) -> Vec<usize> {
    if radius <= 0.0 {
        return classes.to_vec();
    }
    let grid = Grid::new(points, radius);
    let mut counts = vec![0usize; n_classes];
    (0..points.len())
        .map(|i| {
            counts.iter_mut().for_each(|c| *c = 0);
            counts[classes[i]] += 1;
            grid.neighbours(i, |j| {
                counts[classes[j]] += 1;
                true
            });
            let own = classes[i];
            let (best, n) = counts
                .iter()
                .enumerate()
                .fold(
                    (own, counts[own]),
                    |b, (k, &c)| if c > b.1 { (k, c) } else { b },
                );
            if n > counts[own] { best } else { own }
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
    fn zero_radius_leaves_the_classes_alone() {
        let pts = [[0.0; 3], [0.1, 0.0, 0.0]];
        assert_eq!(majority_vote(&pts, &[0, 1], 2, 0.0), vec![0, 1]);
    }
}
