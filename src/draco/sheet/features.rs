//! Extreme image features of label sets: for a query (labels S, direction d), the mean
//! centre of the 2×2×2 voxel cubes whose labels include all of S and that lie furthest
//! along d (within a quarter voxel of the furthest). The sheet dualization anchors its dual
//! vertices there: the outer and inner ends of a junction line (S = 3 cells and the
//! background, d = ± the sheet normal), the rim corners of a wall (2 cells and the
//! background) or of a cell (1 cell and the background).
//!
//! Voxels outside the image count as background, so that a cell cut by the image box is
//! closed along the box. One parallel pass over z-slabs; the cube lists are merged in slab
//! order, so the result does not depend on the thread count.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::geometry::vec::{Vec3, dot};
use crate::image::{LabelData, LabelVolume};

/// A label set of 2 to 4 labels, sorted, padded with `u32::MAX`.
pub(crate) type LabelSet = [u32; 4];

/// The [`LabelSet`] of `labels` (2 to 4 distinct labels, any order).
pub(crate) fn label_set(labels: &[u32]) -> LabelSet {
    let mut set = [u32::MAX; 4];
    set[..labels.len()].copy_from_slice(labels);
    set.sort_unstable();
    set
}

/// The cube bases (voxel indices, −1 allowed: the cube straddles the image box) of every
/// cube containing each of the label `sets`, in a deterministic order.
fn cubes_containing(volume: &LabelVolume, sets: &[LabelSet]) -> Vec<Vec<[i32; 3]>> {
    let index: HashMap<LabelSet, usize> = sets.iter().enumerate().map(|(i, s)| (*s, i)).collect();
    let mut labels_of_interest: Vec<u32> = sets.iter().flatten().copied().collect();
    labels_of_interest.retain(|&l| l != u32::MAX);
    labels_of_interest.sort_unstable();
    labels_of_interest.dedup();
    let per_slab: Vec<Vec<(usize, [i32; 3])>> = match volume.data() {
        LabelData::U8(v) => scan(v, volume, &index, &labels_of_interest),
        LabelData::U16(v) => scan(v, volume, &index, &labels_of_interest),
        LabelData::U32(v) => scan(v, volume, &index, &labels_of_interest),
    };
    let mut out = vec![Vec::new(); sets.len()];
    for slab in per_slab {
        for (set, base) in slab {
            out[set].push(base);
        }
    }
    out
}

fn scan<T: Copy + Into<u32> + Sync>(
    data: &[T],
    volume: &LabelVolume,
    index: &HashMap<LabelSet, usize>,
    interesting: &[u32],
) -> Vec<Vec<(usize, [i32; 3])>> {
    let [nx, ny, nz] = volume.shape().map(|n| n as i64);
    let bg = volume.background();
    let at = |i: i64, j: i64, k: i64| -> u32 {
        if i < 0 || j < 0 || k < 0 || i >= nx || j >= ny || k >= nz {
            bg
        } else {
            data[(i + nx * (j + ny * k)) as usize].into()
        }
    };
    let (sx, sy) = (nx as usize, (nx * ny) as usize);
    (-1..nz)
        .into_par_iter()
        .map(|k| {
            let mut found = Vec::new();
            let mut labels = [0u32; 8];
            let examine = |i: i64, j: i64, labels: &mut [u32; 8], found: &mut Vec<_>| {
                let distinct = sorted_distinct(labels);
                if !distinct
                    .iter()
                    .any(|l| interesting.binary_search(l).is_ok())
                {
                    return;
                }
                for_each_subset(distinct, |set| {
                    if let Some(&s) = index.get(&set) {
                        found.push((s, [i as i32, j as i32, k as i32]));
                    }
                });
            };
            let inner_k = k >= 0 && k + 1 < nz;
            for j in -1..ny {
                let inner = inner_k && j >= 0 && j + 1 < ny;
                for i in -1..nx {
                    if inner && i >= 0 && i + 1 < nx {
                        // Inside the image: direct reads, uniform cubes skipped first.
                        let base = (i + nx * (j + ny * k)) as usize;
                        let first = data[base];
                        let offsets = [1, sx, sx + 1, sy, sy + 1, sy + sx, sy + sx + 1];
                        if offsets
                            .iter()
                            .all(|&o| data[base + o].into() == first.into())
                        {
                            continue;
                        }
                        labels[0] = first.into();
                        for (slot, &o) in labels[1..].iter_mut().zip(&offsets) {
                            *slot = data[base + o].into();
                        }
                    } else {
                        let first = at(i, j, k);
                        let mut mixed = false;
                        for (c, slot) in labels.iter_mut().enumerate() {
                            let l = at(
                                i + (c & 1) as i64,
                                j + ((c >> 1) & 1) as i64,
                                k + ((c >> 2) & 1) as i64,
                            );
                            *slot = l;
                            mixed |= l != first;
                        }
                        if !mixed {
                            continue;
                        }
                    }
                    examine(i, j, &mut labels, &mut found);
                }
            }
            found
        })
        .collect()
}

/// Sorts `labels` and moves its distinct values to the front; returns them.
fn sorted_distinct(labels: &mut [u32]) -> &[u32] {
    labels.sort_unstable();
    let mut n = 0;
    for i in 0..labels.len() {
        if i == 0 || labels[i] != labels[n - 1] {
            labels[n] = labels[i];
            n += 1;
        }
    }
    &labels[..n]
}

/// Calls `f` with every subset of 2 to 4 of the sorted `labels`, as a [`LabelSet`].
fn for_each_subset(labels: &[u32], mut f: impl FnMut(LabelSet)) {
    let m = labels.len();
    for a in 0..m {
        for b in a + 1..m {
            f(label_set(&[labels[a], labels[b]]));
            for c in b + 1..m {
                f(label_set(&[labels[a], labels[b], labels[c]]));
                for d in c + 1..m {
                    f(label_set(&[labels[a], labels[b], labels[c], labels[d]]));
                }
            }
        }
    }
}

/// One feature query: the label set and the unit direction to go furthest along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FeatureQuery {
    /// The labels the cubes must all contain.
    pub labels: LabelSet,
    /// Unit direction.
    pub direction: Vec3,
}

/// Answers every query (see the module comment): the position (µm) of its extreme cubes,
/// `None` when no cube contains its labels.
pub(crate) fn extreme_features(
    volume: &LabelVolume,
    queries: &[FeatureQuery],
) -> Vec<Option<Vec3>> {
    let mut sets: Vec<LabelSet> = queries.iter().map(|q| q.labels).collect();
    sets.sort_unstable();
    sets.dedup();
    let cubes = cubes_containing(volume, &sets);
    let vs = volume.voxel_size();
    let tolerance = 0.25 * vs.iter().copied().fold(f64::INFINITY, f64::min);
    let centre = |b: [i32; 3]| -> Vec3 { std::array::from_fn(|a| (b[a] as f64 + 0.5) * vs[a]) };
    queries
        .par_iter()
        .map(|q| {
            let set = sets.binary_search(&q.labels).expect("queried set");
            let list = &cubes[set];
            let best = list
                .iter()
                .map(|&b| dot(centre(b), q.direction))
                .fold(f64::NEG_INFINITY, f64::max);
            if !best.is_finite() {
                return None;
            }
            let (mut sum, mut n) = ([0.0; 3], 0usize);
            for &b in list {
                let p = centre(b);
                if dot(p, q.direction) >= best - tolerance {
                    for a in 0..3 {
                        sum[a] += p[a];
                    }
                    n += 1;
                }
            }
            Some(sum.map(|s| s / n as f64))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_cell_has_its_corners_at_the_extremes() {
        // Cell 2 fills voxels 1..=3 × 1..=2 × 1..=1 of a 5×4×3 image, the box cut by the
        // image at nothing; cell 3 fills x = 4 at y = 1..=2, z = 1 (beside 2, touching the
        // image face x = 4).
        let (nx, ny, nz) = (5usize, 4usize, 3usize);
        let mut data = vec![1u16; nx * ny * nz];
        for j in 1..=2 {
            for i in 1..=3 {
                data[i + nx * (j + ny)] = 2;
            }
            data[4 + nx * (j + ny)] = 3;
        }
        let volume =
            LabelVolume::new([nx, ny, nz], [1.0, 2.0, 1.0], 1, LabelData::U16(data)).unwrap();
        let q = |labels: &[u32], d: Vec3| FeatureQuery {
            labels: label_set(labels),
            direction: crate::geometry::vec::normalize(d),
        };
        let found = extreme_features(
            &volume,
            &[
                q(&[1, 2], [-1.0, -1.0, -1.0]),
                q(&[1, 2, 3], [0.0, 1.0, 1.0]),
                q(&[1, 3], [1.0, 1.0, 1.0]),
                q(&[2, 5], [1.0, 0.0, 0.0]),
            ],
        );
        // The box of cell 2 spans x 0.5..3.5, y (0.5..2.5)·2, z 0.5..1.5.
        assert_eq!(found[0], Some([0.5, 1.0, 0.5]));
        // The wall between 2 and 3 (x = 3.5) meets the background at y = 5, z = 1.5 on top.
        assert_eq!(found[1], Some([3.5, 5.0, 1.5]));
        // Cell 3 touches the image face x = 4: the box counts as background beyond it.
        assert_eq!(found[2], Some([4.5, 5.0, 1.5]));
        assert_eq!(found[3], None);
    }
}
