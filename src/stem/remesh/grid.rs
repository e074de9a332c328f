//! The spatial grid of the remeshing operations: triangle bounding boxes bucketed in
//! uniform cells (for the local crossing checks), and the claims that make a batch of
//! operations independent.
//!
//! - Every live triangle has one entry — its index and its current bounding box, rounded
//!   outwards to `f32` — in every cell that box overlaps; editing a triangle updates its
//!   entries, removing it removes them, so a query reads cell lists only (no random access
//!   to per-triangle arrays). A query reports each triangle once: in the cell of the lower
//!   corner of the intersection of the query box and the triangle's box.
//! - Claims ([`Grid::color`]): each candidate operation claims the cells of a box that
//!   holds everything it reads or writes (its old and new triangles, the vertices whose
//!   neighbourhood it uses); candidates taken in priority order get the lowest colour not
//!   claimed in any of their cells (128 colours, two 64-bit masks per cell). Operations of
//!   one colour have disjoint boxes, so they can be checked in parallel against the same
//!   mesh and applied in any order: the new triangles of one cannot meet the old or new
//!   ones of another.
//! - Cells hold lists in a compact slot array; the dense cell → slot map is capped at
//!   [`MAX_CELLS`] cells by enlarging the cell size.

use crate::geometry::vec::Vec3;

/// An axis-aligned box `[min, max]`.
pub(crate) type Box3 = [Vec3; 2];

/// A box with `f32` corners rounded outwards (it contains the `f64` box it stands for).
pub(crate) type BoxF = [[f32; 3]; 2];

/// The largest number of cells of the dense cell → slot map (keys fit in `u32`).
pub(crate) const MAX_CELLS: usize = 1 << 23;

/// "Not coloured in this round" (overflow).
pub(crate) const NO_COLOR: u8 = u8::MAX;

const NO_SLOT: u32 = u32::MAX;

/// One triangle in one cell.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Entry {
    /// The triangle.
    pub t: u32,
    /// Its current box.
    pub b: BoxF,
}

/// The grid (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    origin: Vec3,
    inv_cell: f64,
    dims: [usize; 3],
    slot_of: Vec<u32>,
    slot_keys: Vec<u32>,
    slots: Vec<Vec<Entry>>,
    claims: Vec<[u64; 2]>,
    /// The current box of every triangle registered so far (all-NaN when not registered).
    boxes: Vec<BoxF>,
}

impl Grid {
    /// An empty grid over `bounds` with cells of about `cell` (enlarged to stay within
    /// [`MAX_CELLS`]).
    pub fn new(bounds: Box3, cell: f64) -> Grid {
        let extent = [0, 1, 2].map(|a| (bounds[1][a] - bounds[0][a]).max(0.0));
        let mut cell = cell.max(f64::MIN_POSITIVE);
        let count = |c: f64| extent.map(|e| (e / c) as usize + 1);
        while count(cell).iter().product::<usize>() > MAX_CELLS {
            cell *= 1.25;
        }
        let dims = count(cell);
        Grid {
            origin: bounds[0],
            inv_cell: 1.0 / cell,
            dims,
            slot_of: vec![NO_SLOT; dims.iter().product()],
            slot_keys: Vec::new(),
            slots: Vec::new(),
            claims: Vec::new(),
            boxes: Vec::new(),
        }
    }

    fn index(&self, x: f64, a: usize) -> usize {
        (((x - self.origin[a]) * self.inv_cell).max(0.0) as usize).min(self.dims[a] - 1)
    }

    /// The cell index on axis `a` of the lower corner of entry `e`'s box.
    fn lower(&self, e: &Entry, a: usize) -> usize {
        self.index(f64::from(e.b[0][a]), a)
    }

    fn range(&self, b: &Box3) -> [[usize; 3]; 2] {
        [
            [0, 1, 2].map(|a| self.index(b[0][a], a)),
            [0, 1, 2].map(|a| self.index(b[1][a], a)),
        ]
    }

    fn range_f(&self, b: &BoxF) -> [[usize; 3]; 2] {
        self.range(&widen(b))
    }

    fn key(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    fn slot_mut(&mut self, key: usize) -> usize {
        if self.slot_of[key] == NO_SLOT {
            self.slot_of[key] = self.slots.len() as u32;
            self.slot_keys.push(key as u32);
            self.slots.push(Vec::new());
            self.claims.push([0; 2]);
        }
        self.slot_of[key] as usize
    }

    /// Registers exactly the triangles with a box in `boxes` (index = triangle), forgetting
    /// every other registration; each cell's entries in triangle order, the slots in
    /// ascending cell order (a counting sort by cell: two passes over the triangles).
    pub fn rebuild(&mut self, boxes: &[Option<Box3>]) {
        use rayon::prelude::*;
        let narrow_boxes: Vec<BoxF> = boxes
            .par_iter()
            .map(|b| b.map_or([[f32::NAN; 3]; 2], |b| narrow(&b)))
            .collect();
        let ranges: Vec<Option<[[usize; 3]; 2]>> = boxes
            .par_iter()
            .zip(&narrow_boxes)
            .map(|(b, bf)| b.map(|_| self.range_f(bf)))
            .collect();
        for &s in &self.slot_keys {
            self.slot_of[s as usize] = NO_SLOT;
        }
        self.slot_keys.clear();
        self.slots.clear();
        self.claims.clear();
        // The occupied cells, ascending, and their entry counts.
        for [lo, hi] in ranges.iter().flatten() {
            for_cells(*lo, *hi, None, |c| {
                let key = self.key(c);
                if self.slot_of[key] == NO_SLOT {
                    self.slot_of[key] = 0;
                    self.slot_keys.push(key as u32);
                }
            });
        }
        self.slot_keys.par_sort_unstable();
        let mut counts = vec![0usize; self.slot_keys.len()];
        for (s, &key) in self.slot_keys.iter().enumerate() {
            self.slot_of[key as usize] = s as u32;
        }
        for [lo, hi] in ranges.iter().flatten() {
            for_cells(*lo, *hi, None, |c| {
                counts[self.slot_of[self.key(c)] as usize] += 1;
            });
        }
        self.slots = counts.into_iter().map(Vec::with_capacity).collect();
        self.claims = vec![[0; 2]; self.slots.len()];
        for (t, range) in ranges.iter().enumerate() {
            let Some([lo, hi]) = range else {
                continue;
            };
            let b = narrow_boxes[t];
            for_cells(*lo, *hi, None, |c| {
                let s = self.slot_of[self.key(c)] as usize;
                self.slots[s].push(Entry { t: t as u32, b });
            });
        }
        self.boxes = narrow_boxes;
    }

    /// Registers new triangle `t` with box `b`.
    pub fn insert(&mut self, t: u32, b: Box3) {
        if self.boxes.len() <= t as usize {
            self.boxes.resize(t as usize + 1, [[f32::NAN; 3]; 2]);
        }
        let bf = narrow(&b);
        self.boxes[t as usize] = bf;
        let [lo, hi] = self.range_f(&bf);
        for_cells(lo, hi, None, |c| {
            let s = self.slot_mut(self.key(c));
            self.slots[s].push(Entry { t, b: bf });
        });
    }

    /// Gives registered triangle `t` its new box `b`.
    pub fn update(&mut self, t: u32, b: Box3) {
        let bf = narrow(&b);
        let old = self.range_f(&self.boxes[t as usize]);
        let new = self.range_f(&bf);
        self.boxes[t as usize] = bf;
        for_cells(old[0], old[1], None, |c| {
            let s = self.slot_of[self.key(c)] as usize;
            let list = &mut self.slots[s];
            if let Some(i) = list.iter().position(|e| e.t == t) {
                if inside(c, new) {
                    list[i].b = bf;
                } else {
                    list.swap_remove(i);
                }
            }
        });
        for_cells(new[0], new[1], Some(old), |c| {
            let s = self.slot_mut(self.key(c));
            self.slots[s].push(Entry { t, b: bf });
        });
    }

    /// Unregisters triangle `t`.
    pub fn remove(&mut self, t: u32) {
        let [lo, hi] = self.range_f(&self.boxes[t as usize]);
        for_cells(lo, hi, None, |c| {
            let s = self.slot_of[self.key(c)] as usize;
            let list = &mut self.slots[s];
            if let Some(i) = list.iter().position(|e| e.t == t) {
                list.swap_remove(i);
            }
        });
        self.boxes[t as usize] = [[f32::NAN; 3]; 2];
    }

    /// Appends to `out` every registered triangle whose box overlaps `q`, once, with
    /// its box.
    pub fn query(&self, q: &Box3, out: &mut Vec<Entry>) {
        let [lo, hi] = self.range(q);
        let qf = narrow(q);
        for_cells(lo, hi, None, |c| {
            let slot = self.slot_of[self.key(c)];
            if slot == NO_SLOT {
                return;
            }
            for e in &self.slots[slot as usize] {
                // The lower corner of the intersection is max(the entry's lower cell, the
                // query's) per axis (`index` is monotone), and both are at most `c`.
                if overlap_f(&e.b, &qf) && (0..3).all(|a| c[a] == lo[a] || self.lower(e, a) == c[a])
                {
                    out.push(*e);
                }
            }
        });
    }

    /// Every pair [t, u], t < u, of registered triangles whose boxes overlap and for which
    /// `keep(t, u)` holds, once each (in the cell of the lower corner of the intersection
    /// of their boxes), sorted: the bulk form of [`Grid::query`], one pass over the cells
    /// instead of one query per triangle.
    pub fn overlapping_pairs<F>(&self, keep: F) -> Vec<[u32; 2]>
    where
        F: Fn(u32, u32) -> bool + Sync,
    {
        use rayon::prelude::*;
        let mut pairs: Vec<[u32; 2]> = (0..self.slots.len())
            .into_par_iter()
            .flat_map_iter(|s| {
                let key = self.slot_keys[s] as usize;
                let c = [
                    key % self.dims[0],
                    (key / self.dims[0]) % self.dims[1],
                    key / (self.dims[0] * self.dims[1]),
                ];
                let list = &self.slots[s];
                // Bit a: the entry's lower cell on axis a is `c`'s; the pair's lower corner
                // (the max of the two lower cells, both at most `c`) is `c` when every axis
                // has the bit in one of the two.
                let lower: Vec<u8> = list
                    .iter()
                    .map(|e| {
                        (0..3)
                            .map(|a| u8::from(self.lower(e, a) == c[a]) << a)
                            .sum()
                    })
                    .collect();
                let mut out = Vec::new();
                for (i, e) in list.iter().enumerate() {
                    for (f, &fl) in list[i + 1..].iter().zip(&lower[i + 1..]) {
                        if !overlap_f(&e.b, &f.b) || lower[i] | fl != 7 {
                            continue;
                        }
                        let (t, u) = (e.t.min(f.t), e.t.max(f.t));
                        if keep(t, u) {
                            out.push([t, u]);
                        }
                    }
                }
                out
            })
            .collect();
        pairs.par_sort_unstable();
        pairs
    }

    /// The registered box of triangle `t`.
    pub fn box_of(&self, t: u32) -> BoxF {
        self.boxes[t as usize]
    }

    /// Colours candidate boxes in order (see the module documentation): the colour of
    /// each, or [`NO_COLOR`] for a missing box or when all 128 colours are taken. Returns
    /// the colours and the number of colours used.
    pub fn color(&mut self, boxes: &[Option<Box3>]) -> (Vec<u8>, usize) {
        let mut touched: Vec<u32> = Vec::new();
        let mut colors = Vec::with_capacity(boxes.len());
        let mut used = 0;
        for b in boxes {
            let Some(b) = b else {
                colors.push(NO_COLOR);
                continue;
            };
            let [lo, hi] = self.range(b);
            let mut taken = [0u64; 2];
            for_cells(lo, hi, None, |c| {
                let slot = self.slot_of[self.key(c)];
                if slot != NO_SLOT {
                    let m = self.claims[slot as usize];
                    taken = [taken[0] | m[0], taken[1] | m[1]];
                }
            });
            let color = if taken[0] != u64::MAX {
                (!taken[0]).trailing_zeros() as usize
            } else if taken[1] != u64::MAX {
                64 + (!taken[1]).trailing_zeros() as usize
            } else {
                colors.push(NO_COLOR);
                continue;
            };
            for_cells(lo, hi, None, |c| {
                let s = self.slot_mut(self.key(c));
                if self.claims[s] == [0; 2] {
                    touched.push(s as u32);
                }
                self.claims[s][color / 64] |= 1 << (color % 64);
            });
            colors.push(color as u8);
            used = used.max(color + 1);
        }
        for s in touched {
            self.claims[s as usize] = [0; 2];
        }
        (colors, used)
    }
}

/// Whether cell `c` is in the cell range `r`.
fn inside(c: [usize; 3], r: [[usize; 3]; 2]) -> bool {
    (0..3).all(|a| r[0][a] <= c[a] && c[a] <= r[1][a])
}

/// The smallest `f32` box containing `b`.
pub(crate) fn narrow(b: &Box3) -> BoxF {
    [b[0].map(down), b[1].map(up)]
}

/// `b` in `f64`.
pub(crate) fn widen(b: &BoxF) -> Box3 {
    [b[0].map(f64::from), b[1].map(f64::from)]
}

/// The largest `f32` not above `x`.
fn down(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) > x { -next_up(-f) } else { f }
}

/// The smallest `f32` not below `x`.
fn up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x { next_up(f) } else { f }
}

/// The next `f32` towards +∞ (for finite values).
fn next_up(f: f32) -> f32 {
    if !f.is_finite() {
        f
    } else if f == 0.0 {
        f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f32::from_bits(f.to_bits() - 1)
    }
}

/// Whether two closed `f32` boxes intersect.
pub(crate) fn overlap_f(a: &BoxF, b: &BoxF) -> bool {
    // Branch-free: this runs for every entry of every queried cell.
    (a[0][0] <= b[1][0])
        & (b[0][0] <= a[1][0])
        & (a[0][1] <= b[1][1])
        & (b[0][1] <= a[1][1])
        & (a[0][2] <= b[1][2])
        & (b[0][2] <= a[1][2])
}

/// Calls `f` on every cell of `[lo, hi]` not in `skip`.
fn for_cells(
    lo: [usize; 3],
    hi: [usize; 3],
    skip: Option<[[usize; 3]; 2]>,
    mut f: impl FnMut([usize; 3]),
) {
    for k in lo[2]..=hi[2] {
        for j in lo[1]..=hi[1] {
            for i in lo[0]..=hi[0] {
                let c = [i, j, k];
                if let Some([slo, shi]) = skip {
                    if (0..3).all(|a| slo[a] <= c[a] && c[a] <= shi[a]) {
                        continue;
                    }
                }
                f(c);
            }
        }
    }
}

/// Whether two closed boxes intersect.
#[allow(dead_code)]
pub(crate) fn overlap(a: &Box3, b: &Box3) -> bool {
    (0..3).all(|k| a[0][k] <= b[1][k] && b[0][k] <= a[1][k])
}

/// Whether box `inner` lies in box `outer`.
pub(crate) fn contains(outer: &Box3, inner: &Box3) -> bool {
    (0..3).all(|k| outer[0][k] <= inner[0][k] && inner[1][k] <= outer[1][k])
}

/// The bounding box of `points` (an empty box for none).
pub(crate) fn bounding_box(points: impl IntoIterator<Item = Vec3>) -> Box3 {
    let mut b = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
    for p in points {
        for a in 0..3 {
            b[0][a] = b[0][a].min(p[a]);
            b[1][a] = b[1][a].max(p[a]);
        }
    }
    b
}

/// The smallest box holding `a` and `b`.
pub(crate) fn union(a: &Box3, b: &Box3) -> Box3 {
    [
        [0, 1, 2].map(|k| a[0][k].min(b[0][k])),
        [0, 1, 2].map(|k| a[1][k].max(b[1][k])),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn found(g: &Grid, q: Box3) -> Vec<u32> {
        let mut out = Vec::new();
        g.query(&q, &mut out);
        let mut ts: Vec<u32> = out.iter().map(|e| e.t).collect();
        ts.sort_unstable();
        ts
    }

    #[test]
    fn queries_report_each_overlapping_triangle_once() {
        let mut g = Grid::new([[0.0; 3], [10.0; 3]], 1.0);
        g.insert(0, [[0.5; 3], [3.5; 3]]);
        g.insert(1, [[6.0; 3], [7.0; 3]]);
        assert_eq!(found(&g, [[1.0; 3], [6.5; 3]]), vec![0, 1]);
        assert!(found(&g, [[4.0; 3], [5.0; 3]]).is_empty());
        // Moving triangle 0 away: found at its new place only, once.
        g.update(0, [[8.0; 3], [9.5; 3]]);
        assert_eq!(found(&g, [[0.0; 3], [10.0; 3]]), vec![0, 1]);
        assert!(found(&g, [[0.0; 3], [2.0; 3]]).is_empty());
        // Shrinking in place, then removing.
        g.update(0, [[8.0; 3], [8.2; 3]]);
        assert!(found(&g, [[9.0; 3], [9.5; 3]]).is_empty());
        assert_eq!(found(&g, [[8.1; 3], [8.15; 3]]), vec![0]);
        g.remove(0);
        assert_eq!(found(&g, [[0.0; 3], [10.0; 3]]), vec![1]);
    }

    #[test]
    fn a_rebuilt_grid_answers_like_an_incremental_one() {
        let boxes: Vec<Option<Box3>> = (0..40)
            .map(|i| {
                let x = f64::from(i) * 0.23;
                (i % 7 != 3).then_some([[x, 0.5 * x, 1.0], [x + 1.1, 0.5 * x + 0.4, 1.3]])
            })
            .collect();
        let mut a = Grid::new([[0.0; 3], [12.0; 3]], 0.8);
        for (t, b) in boxes.iter().enumerate() {
            if let Some(b) = b {
                a.insert(t as u32, *b);
            }
        }
        let mut b = Grid::new([[0.0; 3], [12.0; 3]], 0.8);
        b.insert(99, [[5.0; 3], [6.0; 3]]);
        b.rebuild(&boxes);
        for q in [
            [[0.0; 3], [12.0; 3]],
            [[2.0, 1.0, 0.0], [3.0, 1.5, 2.0]],
            [[5.0; 3], [6.0; 3]],
        ] {
            assert_eq!(found(&a, q), found(&b, q));
        }
        let mut by_query = Vec::new();
        for t in 0..boxes.len() as u32 {
            if let Some(q) = boxes[t as usize] {
                for u in found(&b, q) {
                    if t < u {
                        by_query.push([t, u]);
                    }
                }
            }
        }
        by_query.sort_unstable();
        assert_eq!(b.overlapping_pairs(|_, _| true), by_query);
        b.update(4, [[10.0; 3], [10.5; 3]]);
        assert_eq!(found(&b, [[10.1; 3], [10.2; 3]]), vec![4]);
    }

    #[test]
    fn f32_boxes_contain_their_f64_boxes() {
        for x in [0.1, -0.1, 1e-30, -3.3e5, 7.0, 1.0 / 3.0] {
            let b = narrow(&[[x; 3], [x; 3]]);
            assert!(f64::from(b[0][0]) <= x && x <= f64::from(b[1][0]), "{x}");
        }
    }

    #[test]
    fn colours_separate_overlapping_claims() {
        let mut g = Grid::new([[0.0; 3], [10.0; 3]], 1.0);
        let boxes = vec![
            Some([[0.0; 3], [1.5; 3]]),
            Some([[1.2; 3], [2.0; 3]]),
            Some([[5.0; 3], [6.0; 3]]),
            None,
            Some([[0.1; 3], [0.2; 3]]),
        ];
        let (colors, used) = g.color(&boxes);
        assert_eq!(colors, vec![0, 1, 0, NO_COLOR, 1]);
        assert_eq!(used, 2);
        // The claims are reset after each round.
        let (colors, _) = g.color(&boxes[1..2]);
        assert_eq!(colors, vec![0]);
    }
}
