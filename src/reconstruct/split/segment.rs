//! Splitting a white-light cloud into phalanges by colour (paper §3.2): each point goes to the
//! class whose paint is nearest its RGB colour. The paints are the operator's knowledge of the
//! finger (as the paper's colour segmentation thresholds were), not truth.

/// The index of the nearest of `classes` to each colour (Euclidean in RGB).
pub fn nearest_colour(colours: &[[u8; 3]], classes: &[[u8; 3]]) -> Vec<usize> {
    colours
        .iter()
        .map(|c| {
            (0..classes.len())
                .min_by_key(|&i| {
                    (0..3)
                        .map(|k| (c[k] as i32 - classes[i][k] as i32).pow(2))
                        .sum::<i32>()
                })
                .unwrap_or(0)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assigns_the_nearest_paint() {
        let classes = [[220, 40, 40], [40, 180, 60], [40, 80, 220]];
        assert_eq!(
            nearest_colour(&[[200, 60, 50], [50, 90, 200], [100, 150, 70]], &classes),
            vec![0, 2, 1]
        );
    }
}
