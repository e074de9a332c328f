//! The single voxel pass over one z-slab: per-label sums (voxels, index sums, margin and
//! border flags), wall face counts per axis, and the label sets of the 2×2×2 cubes whose
//! base voxel lies in the slab. All accumulators are integers, so merging slabs in any
//! order gives the same result.
//!
//! Fast path: along a row, a branch-free (vectorized) pass marks the mixed cubes (2 labels
//! or more); chunks of 16 uniform cubes (the common case inside cells and the background)
//! are skipped at once and only the mixed cubes are examined.

use super::components::SlabRuns;
use super::hash::LabelMap;
use super::sample::{LabelTable, RowRun, Sample};

/// Cube positions tested at once by the uniform fast path.
const CHUNK: usize = 16;

/// Sums over the cubes where one label tuple occurs.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CubeSums {
    /// Number of cubes.
    pub cubes: u64,
    /// Sums of the cube base voxel indices i, j, k.
    pub index_sums: [u64; 3],
}

impl CubeSums {
    fn add(&mut self, base: [u64; 3]) {
        self.cubes += 1;
        for (s, b) in self.index_sums.iter_mut().zip(base) {
            *s += b;
        }
    }

    /// Adds `other` into `self`.
    pub fn merge(&mut self, other: &CubeSums) {
        self.cubes += other.cubes;
        for (s, o) in self.index_sums.iter_mut().zip(other.index_sums) {
            *s += o;
        }
    }
}

/// Packs a sorted pair into a key.
pub(crate) fn pair_key(a: u32, b: u32) -> u64 {
    (a as u64) << 32 | b as u64
}

/// Unpacks [`pair_key`].
pub(crate) fn unpack_pair(key: u64) -> [u32; 2] {
    [(key >> 32) as u32, key as u32]
}

/// Packs up to 4 sorted labels into a key (first label in the highest word).
pub(crate) fn tuple_key(labels: &[u32]) -> u128 {
    labels.iter().fold(0u128, |k, &l| k << 32 | l as u128)
}

/// Unpacks [`tuple_key`] of `N` labels.
pub(crate) fn unpack_tuple<const N: usize>(key: u128) -> [u32; N] {
    std::array::from_fn(|i| (key >> (32 * (N - 1 - i))) as u32)
}

/// What one slab (or the whole image, after merging) accumulates.
#[derive(Debug, Clone)]
pub(crate) struct SlabSums {
    /// Per-label sums.
    pub labels: LabelTable,
    /// Face counts per axis, keyed by [`pair_key`] of the sorted label pair.
    pub walls: LabelMap<u64, [u64; 3]>,
    /// Label triples of cubes, keyed by [`tuple_key`].
    pub junctions: LabelMap<u128, CubeSums>,
    /// Label 4-tuples of cubes, keyed by [`tuple_key`].
    pub corners: LabelMap<u128, CubeSums>,
    /// Number of cubes by number of distinct labels (index 2..=8; index 0 counts all the
    /// cubes with 2 labels or more, so uniform = total − `[0]`).
    pub cube_label_counts: [u64; 9],
}

impl SlabSums {
    /// Empty sums for sample type `T`.
    pub fn new<T: Sample>() -> Self {
        SlabSums {
            labels: LabelTable::for_sample::<T>(),
            walls: LabelMap::default(),
            junctions: LabelMap::default(),
            corners: LabelMap::default(),
            cube_label_counts: [0; 9],
        }
    }

    /// Adds `other` into `self`.
    pub fn merge(&mut self, other: &SlabSums) {
        self.labels.merge(&other.labels);
        for (key, counts) in &other.walls {
            let e = self.walls.entry(*key).or_default();
            for (a, b) in e.iter_mut().zip(counts) {
                *a += b;
            }
        }
        for (mine, theirs) in [
            (&mut self.junctions, &other.junctions),
            (&mut self.corners, &other.corners),
        ] {
            for (key, sums) in theirs {
                mine.entry(*key).or_default().merge(sums);
            }
        }
        for (a, b) in self
            .cube_label_counts
            .iter_mut()
            .zip(other.cube_label_counts)
        {
            *a += b;
        }
    }
}

/// The geometry a slab scan needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grid {
    /// [nx, ny, nz].
    pub shape: [usize; 3],
    /// Margin distance in voxels (0: no cell is at the margin).
    pub margin: usize,
}

/// Consecutive faces between the same label pair along one axis, counted before hashing.
#[derive(Debug, Clone, Copy, Default)]
struct FaceRun {
    key: u64,
    count: u64,
}

/// Scans the rows of planes `z0..z1` (cubes based in those planes) of `data`; with
/// `runs`, also returns the label runs of every row (for the component count).
pub(crate) fn scan_slab<T: Sample>(
    data: &[T],
    grid: Grid,
    z0: usize,
    z1: usize,
    runs: bool,
) -> (SlabSums, Option<SlabRuns>) {
    let mut scanner = Scanner {
        sums: SlabSums::new::<T>(),
        face_runs: [FaceRun::default(); 3],
        grid,
        runs: runs.then(SlabRuns::new),
        row_flags: (false, false),
    };
    let [nx, ny, nz] = grid.shape;
    let mut mixed = vec![T::default(); nx - 1];
    let row = |j: usize, k: usize| &data[nx * (j + ny * k)..nx * (j + ny * k + 1)];
    for k in z0..z1 {
        for j in 0..ny {
            let a = row(j, k);
            let b = (j + 1 < ny).then(|| row(j + 1, k));
            let c = (k + 1 < nz).then(|| row(j, k + 1));
            let d = (j + 1 < ny && k + 1 < nz).then(|| row(j + 1, k + 1));
            scanner.start_row(j, k);
            match (b, c, d) {
                (Some(b), Some(c), Some(d)) => scanner.interior_row(a, b, c, d, j, k, &mut mixed),
                _ => scanner.boundary_row(a, b, c, j, k),
            }
            if let Some(r) = &mut scanner.runs {
                r.end_row();
            }
        }
    }
    scanner.flush_faces();
    (scanner.sums, scanner.runs)
}

struct Scanner {
    sums: SlabSums,
    face_runs: [FaceRun; 3],
    grid: Grid,
    /// The row runs, when the components are counted.
    runs: Option<SlabRuns>,
    /// Whether the current row is within the margin / on an image face (y or z).
    row_flags: (bool, bool),
}

impl Scanner {
    /// A row with rows above in y and z: walls, cubes and runs, with the fast path.
    ///
    /// First, branch-free (vectorized), `mixed[p]` = the xor-or of cube p's samples with its
    /// base sample (0 for a uniform cube); then chunks of [`CHUNK`] zeros are skipped and
    /// only the mixed cubes are examined. Row runs change label only between voxels p and
    /// p + 1 with `a[p] != a[p + 1]`, which makes cube p mixed, so the mixed cubes see every
    /// run boundary.
    #[allow(clippy::too_many_arguments)]
    fn interior_row<T: Sample>(
        &mut self,
        a: &[T],
        b: &[T],
        c: &[T],
        d: &[T],
        j: usize,
        k: usize,
        mixed: &mut [T],
    ) {
        let nx = a.len();
        let cubes = nx - 1;
        mixed_cubes(a, b, c, d, mixed);
        let uniform = [T::default(); CHUNK];
        let mut run = self.start_run(a[0].to_u32(), 0, j, k);
        for (n, chunk) in mixed.chunks(CHUNK).enumerate() {
            // Slice equality of integers is a memcmp: no per-sample branch.
            if chunk != &uniform[..chunk.len()] {
                for (q, &m) in chunk.iter().enumerate() {
                    if m != T::default() {
                        self.mixed_cube(a, b, c, d, n * CHUNK + q, j, k, &mut run);
                    }
                }
            }
        }
        self.edge_voxel(a, Some(b), Some(c), cubes, j, k, &mut run);
        self.end_run(&mut run, nx);
    }

    /// The mixed cube based at voxel `p` of an interior row (`p + 1 < nx`), found by
    /// [`mixed_mask`]: its 3 faces, the cube, and the run boundary between p and p + 1.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn mixed_cube<T: Sample>(
        &mut self,
        a: &[T],
        b: &[T],
        c: &[T],
        d: &[T],
        p: usize,
        j: usize,
        k: usize,
        run: &mut RowRun,
    ) {
        let v = a[p];
        let (ax, by, bx, cz) = (a[p + 1], b[p], b[p + 1], c[p]);
        let (cx, dd, dx) = (c[p + 1], d[p], d[p + 1]);
        if ax != v {
            self.face(0, v.to_u32(), ax.to_u32());
        }
        if by != v {
            self.face(1, v.to_u32(), by.to_u32());
        }
        if cz != v {
            self.face(2, v.to_u32(), cz.to_u32());
        }
        let cube = [v, ax, by, bx, cz, cx, dd, dx].map(Sample::to_u32);
        self.cube(cube, [p as u64, j as u64, k as u64]);
        if ax != v {
            self.end_run(run, p + 1);
            *run = self.start_run(ax.to_u32(), p + 1, j, k);
        }
    }

    /// A row on the last y row or the last z plane: faces toward existing rows, no cubes.
    fn boundary_row<T: Sample>(
        &mut self,
        a: &[T],
        b: Option<&[T]>,
        c: Option<&[T]>,
        j: usize,
        k: usize,
    ) {
        let nx = a.len();
        let mut run = self.start_run(a[0].to_u32(), 0, j, k);
        for p in 0..nx {
            self.edge_voxel(a, b, c, p, j, k, &mut run);
        }
        self.end_run(&mut run, nx);
    }

    /// Voxel `p` with possibly missing neighbours: run and the faces that exist.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn edge_voxel<T: Sample>(
        &mut self,
        a: &[T],
        b: Option<&[T]>,
        c: Option<&[T]>,
        p: usize,
        j: usize,
        k: usize,
        run: &mut RowRun,
    ) {
        let v = a[p].to_u32();
        if v != run.label {
            self.end_run(run, p);
            *run = self.start_run(v, p, j, k);
        }
        let neighbours = [a.get(p + 1), b.map(|r| &r[p]), c.map(|r| &r[p])];
        for (axis, n) in neighbours.into_iter().enumerate() {
            if let Some(n) = n {
                if n.to_u32() != v {
                    self.face(axis, v, n.to_u32());
                }
            }
        }
    }

    fn start_run(&self, label: u32, start: usize, j: usize, k: usize) -> RowRun {
        RowRun {
            label,
            start,
            end: start,
            j,
            k,
            at_margin: self.row_flags.0,
            at_border: self.row_flags.1,
        }
    }

    /// Sets the margin and border flags of row (j, k) for its runs.
    fn start_row(&mut self, j: usize, k: usize) {
        let [_, ny, nz] = self.grid.shape;
        let m = self.grid.margin;
        self.row_flags = (
            j < m || j + m >= ny || k < m || k + m >= nz,
            j == 0 || j + 1 == ny || k == 0 || k + 1 == nz,
        );
    }

    fn end_run(&mut self, run: &mut RowRun, end: usize) {
        let nx = self.grid.shape[0];
        let m = self.grid.margin;
        run.end = end;
        run.at_margin |= run.start < m || end + m > nx;
        run.at_border |= run.start == 0 || end == nx;
        self.sums.labels.add_run(run);
        if let Some(r) = &mut self.runs {
            r.push_run(run.label, run.start);
        }
    }

    /// One voxel face between labels `u != v`, normal to `axis`.
    #[inline(always)]
    fn face(&mut self, axis: usize, u: u32, v: u32) {
        let key = pair_key(u.min(v), u.max(v));
        let fr = &mut self.face_runs[axis];
        if fr.key == key {
            fr.count += 1;
        } else {
            let old = std::mem::replace(fr, FaceRun { key, count: 1 });
            if old.count > 0 {
                self.sums.walls.entry(old.key).or_default()[axis] += old.count;
            }
        }
    }

    fn flush_faces(&mut self) {
        for axis in 0..3 {
            let fr = std::mem::take(&mut self.face_runs[axis]);
            if fr.count > 0 {
                self.sums.walls.entry(fr.key).or_default()[axis] += fr.count;
            }
        }
    }

    /// A cube with at least 2 distinct labels, based at voxel `base`.
    fn cube(&mut self, mut cube: [u32; 8], base: [u64; 3]) {
        if two_labels(&cube) {
            self.sums.cube_label_counts[0] += 1;
            self.sums.cube_label_counts[2] += 1;
            return;
        }
        cube.sort_unstable();
        let mut labels = [0u32; 8];
        let mut n = 0;
        for (idx, &l) in cube.iter().enumerate() {
            if idx == 0 || l != cube[idx - 1] {
                labels[n] = l;
                n += 1;
            }
        }
        self.sums.cube_label_counts[0] += 1;
        self.sums.cube_label_counts[n] += 1;
        record_subsets(&labels[..n], base, &mut self.sums);
    }
}

/// `out[p]` (p < nx − 1 = `out.len()`) = the xor-or of the 7 other samples of the cube
/// based at voxel p with `a[p]`, over rows `a` (its row), `b` (y + 1), `c` (z + 1), `d`
/// (y + 1, z + 1): 0 exactly for a uniform cube. Equal-length slices and no branch, so it
/// vectorizes.
#[inline(always)]
fn mixed_cubes<T: Sample>(a: &[T], b: &[T], c: &[T], d: &[T], out: &mut [T]) {
    let n = out.len();
    let (a0, a1) = (&a[..n], &a[1..=n]);
    let (b0, b1) = (&b[..n], &b[1..=n]);
    let (c0, c1) = (&c[..n], &c[1..=n]);
    let (d0, d1) = (&d[..n], &d[1..=n]);
    for p in 0..n {
        let v = a0[p];
        out[p] = (a1[p] ^ v)
            | (b0[p] ^ v)
            | (b1[p] ^ v)
            | (c0[p] ^ v)
            | (c1[p] ^ v)
            | (d0[p] ^ v)
            | (d1[p] ^ v);
    }
}

/// Whether the 8 labels (not all equal) take exactly 2 values.
#[inline]
fn two_labels(cube: &[u32; 8]) -> bool {
    let v = cube[0];
    let mut w = v;
    for &x in &cube[1..] {
        if x != v {
            if w == v {
                w = x;
            } else if x != w {
                return false;
            }
        }
    }
    true
}

/// Records every 3-subset of the sorted distinct `labels` (3 or more) as a junction and
/// every 4-subset as a corner. With 5+ labels (an ambiguous junction) every choice of
/// 4 cells is consistent with the image (paper §2.3.1, Fig. 9), so all are kept.
pub(crate) fn record_subsets(labels: &[u32], base: [u64; 3], sums: &mut SlabSums) {
    let n = labels.len();
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                let triple = [labels[a], labels[b], labels[c]];
                sums.junctions
                    .entry(tuple_key(&triple))
                    .or_default()
                    .add(base);
                for d in c + 1..n {
                    let quad = [labels[a], labels[b], labels[c], labels[d]];
                    sums.corners.entry(tuple_key(&quad)).or_default().add(base);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip() {
        assert_eq!(unpack_pair(pair_key(3, 70000)), [3, 70000]);
        assert_eq!(
            unpack_tuple::<4>(tuple_key(&[1, 2, u32::MAX, 9])),
            [1, 2, u32::MAX, 9]
        );
        assert_eq!(unpack_tuple::<3>(tuple_key(&[5, 6, 7])), [5, 6, 7]);
    }

    #[test]
    fn two_label_test() {
        assert!(two_labels(&[1, 1, 2, 2, 1, 2, 1, 1]));
        assert!(!two_labels(&[1, 1, 2, 2, 1, 3, 1, 1]));
    }

    #[test]
    fn five_labels_give_all_subsets() {
        let mut sums = SlabSums::new::<u8>();
        record_subsets(&[1, 2, 3, 4, 5], [0, 0, 0], &mut sums);
        assert_eq!(sums.corners.len(), 5);
        assert_eq!(sums.junctions.len(), 10);
    }
}
