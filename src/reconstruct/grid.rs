//! A hash grid of cubic cells one query radius wide: the fixed-radius neighbourhood queries of
//! the purge and the colour vote in O(n). Written here rather than pulling in a k-d tree
//! crate because the query radius is fixed and the grid is a few lines.

use std::collections::HashMap;

/// A fixed-seed fast hasher (foldhash, already in the tree through hashbrown): SipHash took a
/// tenth of a laser pose's reconstruction in the cell lookups.
type Cells = HashMap<u64, Vec<usize>, foldhash::fast::FixedState>;

pub(crate) struct Grid<'a> {
    points: &'a [[f64; 3]],
    radius: f64,
    cells: Cells,
}

impl<'a> Grid<'a> {
    pub(crate) fn new(points: &'a [[f64; 3]], radius: f64) -> Grid<'a> {
        let mut cells = Cells::default();
        for (i, p) in points.iter().enumerate() {
            cells.entry(pack(key(p, radius))).or_default().push(i);
        }
        Grid {
            points,
            radius,
            cells,
        }
    }

    /// Calls `visit` with the index of every other point within the radius of point `i`, until
    /// `visit` returns false.
    pub(crate) fn neighbours(&self, i: usize, mut visit: impl FnMut(usize) -> bool) {
        let p = self.points[i];
        let k = key(&p, self.radius);
        let r2 = self.radius * self.radius;
        // The point's own cell first: a search that stops early mostly ends there.
        for (dx, dy, dz) in std::iter::once((0, 0, 0)).chain(
            (-1..=1)
                .flat_map(|x| (-1..=1).flat_map(move |y| (-1..=1).map(move |z| (x, y, z))))
                .filter(|&o| o != (0, 0, 0)),
        ) {
            let Some(cell) = self.cells.get(&pack([k[0] + dx, k[1] + dy, k[2] + dz])) else {
                continue;
            };
            for &j in cell {
                let q = self.points[j];
                let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2);
                if j != i && d2 <= r2 && !visit(j) {
                    return;
                }
            }
        }
    }
}

pub(crate) fn key(p: &[f64; 3], radius: f64) -> [i64; 3] {
    p.map(|x| floor_i64(x / radius))
}

/// `t.floor() as i64` without the call: on the baseline x86-64 target `floor` is a libm call
/// (no SSE4.1 `roundsd`), 2 % of a Monte-Carlo trial through the grid keys. The conversion
/// truncates towards zero; one less below zero where it truncated a fraction. Equal to
/// `t.floor() as i64` for every t (the cast saturates, NaN gives 0, as there).
#[inline]
pub(crate) fn floor_i64(t: f64) -> i64 {
    let i = t as i64;
    if (i as f64) > t {
        i.saturating_sub(1)
    } else {
        i
    }
}

/// A cell key in one word, 21 bits per axis: cells 2²¹ apart (a kilometre at the radii used
/// here) share a word, which only merges their candidate lists; every candidate's distance is
/// still tested. Hashing one word instead of three took the lookups from a quarter of the
/// colour vote's time to a few per cent.
pub(crate) fn pack(k: [i64; 3]) -> u64 {
    const M: i64 = (1 << 21) - 1;
    (((k[0] & M) as u64) << 42) | (((k[1] & M) as u64) << 21) | ((k[2] & M) as u64)
}

#[cfg(test)]
mod tests {
    use super::floor_i64;

    #[test]
    fn floor_i64_is_floor_then_cast() {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.0 - f64::EPSILON,
            2.0_f64.powi(52) + 0.5,
            -(2.0_f64.powi(53)),
            9.3e18,
            -9.3e18,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
        ];
        let mut x = 0.123_456_789_f64;
        for _ in 0..10_000 {
            x = (x * 7919.0 + 0.317).fract() * 2000.0 - 1000.0;
            values.push(x);
            values.push(x.round());
        }
        for t in values {
            assert_eq!(floor_i64(t), t.floor() as i64, "{t}");
        }
    }
}
