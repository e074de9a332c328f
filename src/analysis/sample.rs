//! Label sample types (u8, u16, u32, scanned in their native width) and the per-label
//! accumulator table of the voxel pass: dense (indexed by label) for 8/16-bit samples,
//! hashed for 32-bit ones.

use super::hash::LabelMap;
use std::ops::{BitOr, BitXor};

/// A label sample type the voxel pass is generic over.
pub(crate) trait Sample:
    Copy + Eq + Default + Send + Sync + BitXor<Output = Self> + BitOr<Output = Self> + 'static
{
    /// Size of a table indexed by every value of the type, or 0 when too wide for one.
    const DENSE_SIZE: usize;

    /// The label as u32.
    fn to_u32(self) -> u32;
}

impl Sample for u8 {
    const DENSE_SIZE: usize = 1 << 8;
    fn to_u32(self) -> u32 {
        self as u32
    }
}

impl Sample for u16 {
    const DENSE_SIZE: usize = 1 << 16;
    fn to_u32(self) -> u32 {
        self as u32
    }
}

impl Sample for u32 {
    const DENSE_SIZE: usize = 0;
    fn to_u32(self) -> u32 {
        self
    }
}

/// Whether every sample of `samples` equals `value` (branch-free, vectorizable).
#[cfg(test)]
#[inline(always)]
pub(crate) fn all_equal<T: Sample>(samples: &[T], value: T) -> bool {
    samples
        .iter()
        .fold(T::default(), |acc, &x| acc | (x ^ value))
        == T::default()
}

/// Integer sums over the voxels of one label (exact, so merging is order-independent).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LabelSums {
    /// Number of voxels.
    pub voxels: u64,
    /// Sums of the voxel indices i, j, k.
    pub index_sums: [u64; 3],
    /// Some voxel lies within the margin distance of an image face.
    pub at_margin: bool,
    /// Some voxel lies on an image face.
    pub at_border: bool,
}

impl LabelSums {
    /// Adds `other` into `self`.
    pub fn merge(&mut self, other: &LabelSums) {
        self.voxels += other.voxels;
        for (s, o) in self.index_sums.iter_mut().zip(other.index_sums) {
            *s += o;
        }
        self.at_margin |= other.at_margin;
        self.at_border |= other.at_border;
    }
}

/// A run of voxels `start..end` of one row (j, k), with its margin / border flags.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowRun {
    pub label: u32,
    pub start: usize,
    pub end: usize,
    pub j: usize,
    pub k: usize,
    pub at_margin: bool,
    pub at_border: bool,
}

/// Per-label sums: a dense vector for narrow samples, a hash map for u32.
#[derive(Debug, Clone)]
pub(crate) enum LabelTable {
    /// Indexed by label.
    Dense(Vec<LabelSums>),
    /// Keyed by label.
    Sparse(LabelMap<u32, LabelSums>),
}

impl LabelTable {
    /// An empty table suited to sample type `T`.
    pub fn for_sample<T: Sample>() -> Self {
        if T::DENSE_SIZE > 0 {
            LabelTable::Dense(vec![LabelSums::default(); T::DENSE_SIZE])
        } else {
            LabelTable::Sparse(LabelMap::default())
        }
    }

    fn entry(&mut self, label: u32) -> &mut LabelSums {
        match self {
            LabelTable::Dense(v) => &mut v[label as usize],
            LabelTable::Sparse(m) => m.entry(label).or_default(),
        }
    }

    /// Adds the voxels of `run`.
    #[inline]
    pub fn add_run(&mut self, run: &RowRun) {
        let len = (run.end - run.start) as u64;
        let sum_i = (run.start + run.end - 1) as u64 * len / 2;
        let e = self.entry(run.label);
        e.voxels += len;
        e.index_sums[0] += sum_i;
        e.index_sums[1] += run.j as u64 * len;
        e.index_sums[2] += run.k as u64 * len;
        e.at_margin |= run.at_margin;
        e.at_border |= run.at_border;
    }

    /// Adds every entry of `other`.
    pub fn merge(&mut self, other: &LabelTable) {
        match (self, other) {
            (LabelTable::Dense(a), LabelTable::Dense(b)) => {
                for (x, y) in a.iter_mut().zip(b) {
                    if y.voxels > 0 {
                        x.merge(y);
                    }
                }
            }
            (me, other) => {
                for (label, sums) in other.iter() {
                    me.entry(label).merge(&sums);
                }
            }
        }
    }

    /// The labels present, with their sums, sorted by label.
    pub fn sorted(&self) -> Vec<(u32, LabelSums)> {
        let mut out: Vec<(u32, LabelSums)> = self.iter().collect();
        out.sort_unstable_by_key(|(label, _)| *label);
        out
    }

    fn iter(&self) -> Box<dyn Iterator<Item = (u32, LabelSums)> + '_> {
        match self {
            LabelTable::Dense(v) => Box::new(
                v.iter()
                    .enumerate()
                    .filter(|(_, s)| s.voxels > 0)
                    .map(|(l, s)| (l as u32, *s)),
            ),
            LabelTable::Sparse(m) => Box::new(m.iter().map(|(l, s)| (*l, *s))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(label: u32, start: usize, end: usize, j: usize, k: usize) -> RowRun {
        RowRun {
            label,
            start,
            end,
            j,
            k,
            at_margin: false,
            at_border: start == 0,
        }
    }

    #[test]
    fn run_sums_match_voxel_sums() {
        for mut table in [
            LabelTable::for_sample::<u16>(),
            LabelTable::for_sample::<u32>(),
        ] {
            table.add_run(&run(7, 3, 9, 2, 5));
            table.add_run(&run(7, 0, 1, 1, 1));
            let sorted = table.sorted();
            assert_eq!(sorted.len(), 1);
            let (label, sums) = sorted[0];
            assert_eq!(label, 7);
            assert_eq!(sums.voxels, 7);
            assert_eq!(
                sums.index_sums,
                [3 + 4 + 5 + 6 + 7 + 8, 6 * 2 + 1, 6 * 5 + 1]
            );
            assert!(sums.at_border && !sums.at_margin);
        }
    }

    #[test]
    fn merge_dense_and_sparse_agree() {
        let mut dense = LabelTable::for_sample::<u8>();
        let mut sparse = LabelTable::for_sample::<u32>();
        let mut other = LabelTable::for_sample::<u32>();
        other.add_run(&run(3, 0, 4, 0, 0));
        other.add_run(&run(9, 1, 2, 0, 0));
        dense.merge(&other);
        sparse.merge(&other);
        sparse.merge(&other);
        dense.merge(&other);
        assert_eq!(dense.sorted(), sparse.sorted());
        assert_eq!(dense.sorted()[0].1.voxels, 8);
    }

    #[test]
    fn all_equal_detects_one_difference() {
        let mut v = [5u16; 16];
        assert!(all_equal(&v, 5));
        v[13] = 4;
        assert!(!all_equal(&v, 5));
    }
}
