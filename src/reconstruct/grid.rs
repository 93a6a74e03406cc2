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
    p.map(|x| (x / radius).floor() as i64)
}

/// A cell key in one word, 21 bits per axis: cells 2²¹ apart (a kilometre at the radii used
/// here) share a word, which only merges their candidate lists; every candidate's distance is
/// still tested. Hashing one word instead of three took the lookups from a quarter of the
/// colour vote's time to a few per cent.
pub(crate) fn pack(k: [i64; 3]) -> u64 {
    const M: i64 = (1 << 21) - 1;
    (((k[0] & M) as u64) << 42) | (((k[1] & M) as u64) << 21) | ((k[2] & M) as u64)
}
