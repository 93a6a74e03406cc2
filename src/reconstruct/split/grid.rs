//! Points binned into cubic cells of one size: the fixed-radius neighbourhood queries of the
//! purge, the colour vote and the cluster purge in O(n). Written here rather than pulling in a
//! k-d tree crate because the query radius is fixed and the cells are a few lines.
//!
//! The points are sorted by their cell (x, then y, then z; a radix sort of the cell's
//! coordinates packed into one word), so each cell's points are contiguous, and the 27 cells
//! around a cell are found by nine pointers that only move forward as the cells are walked in
//! order: the cells of row (x + dx, y + dy) from z − 1 to z + 1 are consecutive. Measured on
//! paper.toml's clouds (one thread), the hash grid this replaces took about 100 ns per point
//! through the purge and through the colour vote: one hash look-up per point to bin it, 27
//! per cell to find its block, and a `Vec` per cell.

/// The occupied cells of a cloud, sorted, with their points.
pub(crate) struct Cells {
    keys: Keys,
    /// `members[start[c]..start[c + 1]]` are cell c's points, ascending.
    start: Vec<usize>,
    members: Vec<usize>,
    /// Each point's cell.
    cell_of: Vec<usize>,
}

/// The sorted cells' coordinates: packed into one word where the cloud's extent allows
/// (always, for clouds of a finger in millimetres), three words otherwise.
enum Keys {
    /// z in the low `shift_y` bits, then y, then x from bit `shift_x`; each offset so that it is
    /// at least 1 and one less than its field's maximum, so that ±1 never leaves the field.
    Packed {
        codes: Vec<u64>,
        shift_y: u32,
        shift_x: u32,
    },
    Wide(Vec<[i64; 3]>),
}

/// Bits that hold every value in 0..=v.
fn bits(v: u128) -> u32 {
    128 - v.leading_zeros()
}

impl Cells {
    /// Bins `points` into cells `size` wide (`size` > 0).
    pub(crate) fn new(points: &[[f64; 3]], size: f64) -> Cells {
        Cells::binned(points, size, false)
    }

    /// `new`, with the three-word keys forced when `wide` (for the tests).
    fn binned(points: &[[f64; 3]], size: f64, wide: bool) -> Cells {
        // The key's floor is monotonic: the extreme cells are the extreme points' cells. A NaN
        // coordinate has key 0, as 0.0 has (the pipeline rejects NaN first; the functions
        // built on these cells still give every point a cell).
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for a in 0..3 {
                let x = if p[a].is_nan() { 0.0 } else { p[a] };
                lo[a] = lo[a].min(x);
                hi[a] = hi[a].max(x);
            }
        }
        let (lo, hi) = (key(&lo, size), key(&hi, size));
        // Each field holds 1..=span + 1, and span + 2 for a neighbour.
        let width = |a: usize| bits((hi[a] as i128 - lo[a] as i128 + 2).max(0) as u128);
        let (bz, by, bx) = (width(2), width(1), width(0));
        let mut members = Vec::with_capacity(points.len());
        let mut cell_of = vec![0; points.len()];
        let mut start = Vec::new();
        let keys = if !wide && bx + by + bz <= 64 {
            let (shift_y, shift_x) = (bz, bz + by);
            // Runs of consecutive points in one cell (a scan's points come in scan order, so
            // a run holds a few points): the runs are sorted, not the points.
            let mut runs: Vec<(u64, usize, usize)> = Vec::new();
            for (i, p) in points.iter().enumerate() {
                let k = key(p, size);
                // k − lo + 1 ≤ span + 1 fits its field (wrapping: the span may exceed i64).
                let f = |a: usize| (k[a].wrapping_sub(lo[a]) as u64).wrapping_add(1);
                let code = (f(0) << shift_x) | (f(1) << shift_y) | f(2);
                match runs.last_mut() {
                    Some(r) if r.0 == code => r.2 += 1,
                    _ => runs.push((code, i, 1)),
                }
            }
            // Stable: each cell's runs, so its points, stay in ascending order.
            radsort::sort_by_key(&mut runs, |r| r.0);
            let mut codes = Vec::new();
            for (n, &(code, first, len)) in runs.iter().enumerate() {
                if n == 0 || code != runs[n - 1].0 {
                    start.push(members.len());
                    codes.push(code);
                }
                members.extend(first..first + len);
                cell_of[first..first + len].fill(codes.len() - 1);
            }
            Keys::Packed {
                codes,
                shift_y,
                shift_x,
            }
        } else {
            let mut sorted: Vec<([i64; 3], usize)> = points
                .iter()
                .enumerate()
                .map(|(i, p)| (key(p, size), i))
                .collect();
            sorted.sort_unstable();
            let mut keys = Vec::new();
            for (n, &(k, i)) in sorted.iter().enumerate() {
                if n == 0 || k != sorted[n - 1].0 {
                    start.push(n);
                    keys.push(k);
                }
                members.push(i);
                cell_of[i] = keys.len() - 1;
            }
            Keys::Wide(keys)
        };
        start.push(members.len());
        Cells {
            keys,
            start,
            members,
            cell_of,
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// Point `i`'s cell.
    pub(crate) fn cell_of(&self, i: usize) -> usize {
        self.cell_of[i]
    }

    /// Cell `c`'s points, ascending.
    pub(crate) fn members(&self, c: usize) -> &[usize] {
        &self.members[self.start[c]..self.start[c + 1]]
    }

    /// Calls `visit(c, around)` for every occupied cell c in sorted order, `around` holding the
    /// occupied cells of its 3 × 3 × 3 block, c itself first.
    pub(crate) fn for_each_block(&self, visit: impl FnMut(usize, &[usize])) {
        match &self.keys {
            Keys::Packed {
                codes,
                shift_y,
                shift_x,
            } => {
                let (sy, sx) = (*shift_y, *shift_x);
                walk(
                    codes,
                    |c, dx, dy| {
                        // No field leaves its range (see `Keys::Packed`): plain arithmetic.
                        let lo = (c as i64)
                            .wrapping_add(dx << sx)
                            .wrapping_add(dy << sy)
                            .wrapping_sub(1) as u64;
                        Some((lo, lo + 2))
                    },
                    visit,
                )
            }
            Keys::Wide(keys) => walk(
                keys,
                |k, dx, dy| {
                    // Coordinates beyond i64 hold no cell (they saturate in `key`).
                    let (x, y) = (k[0].checked_add(dx)?, k[1].checked_add(dy)?);
                    Some((
                        [x, y, k[2].saturating_sub(1)],
                        [x, y, k[2].saturating_add(1)],
                    ))
                },
                visit,
            ),
        }
    }
}

/// The block walk over sorted cell keys; `row(k, dx, dy)` gives the first and last key of
/// row (dx, dy) of k's block, None if the row cannot exist.
#[inline]
fn walk<K: Copy + Ord>(
    keys: &[K],
    row: impl Fn(K, i64, i64) -> Option<(K, K)>,
    mut visit: impl FnMut(usize, &[usize]),
) {
    const ROWS: [(i64, i64); 9] = [
        (-1, -1),
        (-1, 0),
        (-1, 1),
        (0, -1),
        (0, 0),
        (0, 1),
        (1, -1),
        (1, 0),
        (1, 1),
    ];
    let n = keys.len();
    let mut next = [0usize; 9];
    let mut around = [0usize; 27];
    for (c, &k) in keys.iter().enumerate() {
        around[0] = c;
        let mut m = 1;
        for (r, &(dx, dy)) in ROWS.iter().enumerate() {
            let Some((lo, hi)) = row(k, dx, dy) else {
                continue;
            };
            // The row's first cell at or after `lo` only moves forward: the cells are walked in
            // sorted order and the row offset preserves it.
            let mut q = next[r];
            while q < n && keys[q] < lo {
                q += 1;
            }
            next[r] = q;
            while q < n && keys[q] <= hi {
                if q != c {
                    around[m] = q;
                    m += 1;
                }
                q += 1;
            }
        }
        visit(c, &around[..m]);
    }
}

/// The cell of `p`, by multiplication with the reciprocal of the size (loop-invariant where
/// this is inlined: three divisions a point). Monotonic in each coordinate; two points within
/// one size of each other share a block but for the rounding of the product at a cell
/// boundary, as with the division it replaces. paper.toml's outputs did not change.
#[inline]
pub(crate) fn key(p: &[f64; 3], size: f64) -> [i64; 3] {
    let inv = 1.0 / size;
    p.map(|x| floor_i64(x * inv))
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

#[cfg(test)]
mod tests {
    use super::{Cells, floor_i64, key};
    use proptest::prelude::*;

    /// The blocks by brute force: for each cell (named by its first point), the cells within
    /// one step on every axis.
    fn brute_blocks(points: &[[f64; 3]], size: f64) -> Vec<(usize, Vec<usize>)> {
        let keys: Vec<[i64; 3]> = points.iter().map(|p| key(p, size)).collect();
        let mut firsts: Vec<usize> = (0..points.len())
            .filter(|&i| keys[..i].iter().all(|k| *k != keys[i]))
            .collect();
        firsts.sort_by_key(|&i| keys[i]);
        firsts
            .iter()
            .map(|&i| {
                let near = firsts
                    .iter()
                    .copied()
                    .filter(|&j| {
                        (0..3).all(|a| (keys[i][a] as i128 - keys[j][a] as i128).abs() <= 1)
                    })
                    .collect();
                (i, near)
            })
            .collect()
    }

    fn blocks(c: &Cells) -> Vec<(usize, Vec<usize>)> {
        let mut out = Vec::new();
        c.for_each_block(|cell, around| {
            assert_eq!(around[0], cell, "the cell itself comes first");
            let mut near: Vec<usize> = around.iter().map(|&o| c.members(o)[0]).collect();
            near.sort_by_key(|&i| c.cell_of(i));
            out.push((c.members(cell)[0], near));
        });
        out
    }

    proptest! {
        #[test]
        fn packed_and_wide_cells_agree_with_brute_force(
            pts in prop::collection::vec(prop::array::uniform3(-6.0f64..6.0), 1..200),
            size in 0.3f64..3.0,
        ) {
            let brute = brute_blocks(&pts, size);
            for wide in [false, true] {
                let c = Cells::binned(&pts, size, wide);
                prop_assert_eq!(blocks(&c), brute.clone());
                for cell in 0..c.len() {
                    let m = c.members(cell);
                    prop_assert!(m.windows(2).all(|w| w[0] < w[1]));
                    prop_assert!(m.iter().all(|&i| c.cell_of(i) == cell && key(&pts[i], size) == key(&pts[m[0]], size)));
                }
                prop_assert_eq!((0..c.len()).map(|k| c.members(k).len()).sum::<usize>(), pts.len());
            }
        }
    }

    #[test]
    fn nan_coordinates_fall_in_the_cell_of_zero() {
        let pts = [
            [f64::NAN, 5.0, 5.0],
            [5.2, 5.1, 5.0],
            [5.0, 5.0, 5.0],
            [5.1, f64::NAN, 5.2],
        ];
        let c = Cells::new(&pts, 0.5);
        assert_eq!(blocks(&c), brute_blocks(&pts, 0.5));
    }

    #[test]
    fn cells_at_the_ends_of_the_i64_range_do_not_overflow() {
        // Saturated keys: far beyond any packing; the wide keys take them.
        let pts = [
            [1e300, -1e300, 0.0],
            [1e300, -1e300, 0.1],
            [0.0, 0.0, 0.0],
            [f64::MAX, 0.0, f64::MIN],
        ];
        let c = Cells::new(&pts, 0.5);
        assert_eq!(blocks(&c), brute_blocks(&pts, 0.5));
    }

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
