//! The image-consistency estimators, which compare the mesh with the label image and its
//! analysis: image accuracy, vertex distance, cell 2- and 4-adjacency, cell volume error.

use std::collections::BTreeSet;

use rayon::prelude::*;

use crate::analysis::{CellStats, Corner};
use crate::geometry::vec::{Vec3, distance};
use crate::image::{LabelData, LabelVolume};
use crate::mesh::TissueMesh;

use super::CellValues;
use super::intrinsic::clamp01;
use super::topology::MeshTopology;
use super::voxelize::VoxelizedMesh;

/// Voxel tallies of the image accuracy.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AccuracyCounts {
    /// Voxels with the same cell label in the image and the voxelized mesh.
    pub true_positive: u64,
    /// Σ over mesh cells of (image voxels + mesh voxels) = 2TP + FP + FN.
    pub total: u64,
}

/// Image accuracy: the Dice index over voxels of the reference formula,
/// 2TP / (2TP + FP + FN), where image labels absent from the mesh count as background
/// (so a mesh of a sub-tissue, e.g. L1 only, is judged on its own cells). Equivalently
/// 2·ΣTP_c / Σ(|I_c| + |M_c|) over the mesh cells c. Per cell: the Dice index
/// 2TP_c / (|I_c| + |M_c|).
///
/// The paper speaks of a Jaccard index averaged per cell; the reference code computes the
/// global Dice above, which is kept (per-cell Dice values are exposed beside it; Jaccard
/// follows as J = D / (2 − D) per cell).
pub(crate) fn image_accuracy(
    topology: &MeshTopology,
    image: &LabelVolume,
    cells: &[CellStats],
    voxels: &VoxelizedMesh,
) -> (f64, CellValues, AccuracyCounts) {
    let n = topology.cells().len();
    let tp_per_run: Vec<u64> = voxels
        .runs
        .par_iter()
        .map(|r| {
            let base = r.row as usize * image.shape()[0];
            count_equal(
                image.data(),
                base + r.start as usize,
                base + r.end as usize,
                r.label,
            )
        })
        .collect();
    let mut tp = vec![0u64; n];
    let mut mesh_voxels = vec![0u64; n];
    for (r, t) in voxels.runs.iter().zip(&tp_per_run) {
        let c = topology
            .cell_index(r.label)
            .expect("runs carry mesh labels");
        tp[c] += t;
        mesh_voxels[c] += (r.end - r.start) as u64;
    }
    let by_label = sorted_cells(cells);
    let image_voxels: Vec<u64> = topology
        .cells()
        .iter()
        .map(|&l| find_cell(&by_label, l).map_or(0, |s| s.voxel_count))
        .collect();
    let mut counts = AccuracyCounts::default();
    let mut values = Vec::with_capacity(n);
    for c in 0..n {
        let denom = image_voxels[c] + mesh_voxels[c];
        counts.true_positive += tp[c];
        counts.total += denom;
        values.push(if denom == 0 {
            0.0
        } else {
            2.0 * tp[c] as f64 / denom as f64
        });
    }
    let global = if counts.total == 0 {
        0.0
    } else {
        2.0 * counts.true_positive as f64 / counts.total as f64
    };
    (
        global,
        CellValues {
            labels: topology.cells().to_vec(),
            values,
        },
        counts,
    )
}

fn count_equal(data: &LabelData, start: usize, end: usize, label: u32) -> u64 {
    match data {
        LabelData::U8(v) => v[start..end].iter().filter(|&&x| x as u32 == label).count() as u64,
        LabelData::U16(v) => v[start..end].iter().filter(|&&x| x as u32 == label).count() as u64,
        LabelData::U32(v) => v[start..end].iter().filter(|&&x| x == label).count() as u64,
    }
}

/// The image cells sorted by label, for [`find_cell`].
fn sorted_cells(cells: &[CellStats]) -> Vec<&CellStats> {
    let mut v: Vec<&CellStats> = cells.iter().collect();
    v.sort_by_key(|c| c.label);
    v
}

fn find_cell<'a>(sorted: &[&'a CellStats], label: u32) -> Option<&'a CellStats> {
    sorted
        .binary_search_by_key(&label, |c| c.label)
        .ok()
        .map(|i| sorted[i])
}

/// Vertex distance: (√3/4) / max(√3/4, d̄), d̄ the mean distance from every image corner
/// to the nearest mesh corner, labels ignored (the reference formula; the paper's
/// "corresponding point" is not defined for unmatched corners). `scale` is √3/4 µm by
/// default. Returns the score and d̄; 0 when the mesh has no corner but the image has.
/// 1 when the image has no corner.
pub(crate) fn vertex_distance(
    mesh: &TissueMesh,
    mesh_corners: &[(u32, Vec<[u32; 4]>)],
    image_corners: &[Corner],
    scale: f64,
) -> (f64, f64) {
    if image_corners.is_empty() {
        return (1.0, 0.0);
    }
    let points: Vec<Vec3> = mesh_corners
        .iter()
        .map(|(v, _)| mesh.vertices[*v as usize])
        .collect();
    if points.is_empty() {
        return (0.0, f64::INFINITY);
    }
    let grid = PointGrid::new(&points);
    let nearest: Vec<f64> = image_corners
        .par_iter()
        .map(|c| grid.nearest_distance(c.position))
        .collect();
    let mean = nearest.iter().sum::<f64>() / nearest.len() as f64;
    (scale / scale.max(mean), mean)
}

/// Points bucketed on a uniform grid (about one point per bucket, at most
/// [`PointGrid::MAX_DIM`] per axis) for exact nearest-distance queries: the distance found
/// is the minimum of `distance(p, q)` over all the points, the brute-force value bit for
/// bit, searched ring by ring around the query's bucket.
struct PointGrid<'a> {
    points: &'a [Vec3],
    lo: Vec3,
    step: f64,
    dims: [usize; 3],
    /// Points of bucket b: `order[start[b]..start[b + 1]]`.
    start: Vec<usize>,
    order: Vec<u32>,
}

impl<'a> PointGrid<'a> {
    const MAX_DIM: usize = 128;

    fn new(points: &'a [Vec3]) -> Self {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let extent: Vec3 = std::array::from_fn(|a| (hi[a] - lo[a]).max(1e-9));
        let volume = extent[0] * extent[1] * extent[2];
        let step = (0..3)
            .map(|a| extent[a] / Self::MAX_DIM as f64)
            .fold((volume / points.len() as f64).cbrt(), f64::max);
        let dims = extent.map(|e| ((e / step).ceil() as usize).clamp(1, Self::MAX_DIM));
        let mut grid = PointGrid {
            points,
            lo,
            step,
            dims,
            start: Vec::new(),
            order: Vec::new(),
        };
        let buckets: Vec<usize> = points.iter().map(|&p| grid.flat(grid.bucket(p))).collect();
        let mut start = vec![0usize; dims[0] * dims[1] * dims[2] + 1];
        for &b in &buckets {
            start[b + 1] += 1;
        }
        for b in 1..start.len() {
            start[b] += start[b - 1];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; points.len()];
        for (i, &b) in buckets.iter().enumerate() {
            order[fill[b]] = i as u32;
            fill[b] += 1;
        }
        grid.start = start;
        grid.order = order;
        grid
    }

    /// The bucket of `q`, clamped to the grid.
    fn bucket(&self, q: Vec3) -> [usize; 3] {
        std::array::from_fn(|a| {
            let t = ((q[a] - self.lo[a]) / self.step).floor();
            (t.max(0.0) as usize).min(self.dims[a] - 1)
        })
    }

    fn flat(&self, b: [usize; 3]) -> usize {
        b[0] + self.dims[0] * (b[1] + self.dims[1] * b[2])
    }

    /// The smallest distance from `q` to a point. After the buckets at Chebyshev index
    /// distance ≤ k from q's (clamped) bucket, every other point is at least k·step away.
    fn nearest_distance(&self, q: Vec3) -> f64 {
        let b = self.bucket(q);
        let mut best = f64::INFINITY;
        let max_ring = self.dims.iter().copied().max().unwrap_or(1);
        for k in 0..=max_ring {
            self.for_ring(b, k, |bucket| {
                for &i in &self.order[self.start[bucket]..self.start[bucket + 1]] {
                    best = best.min(distance(self.points[i as usize], q));
                }
            });
            if best <= k as f64 * self.step {
                break;
            }
        }
        best
    }

    /// Calls `f` on the flat index of every bucket at Chebyshev index distance `k` of `b`.
    fn for_ring(&self, b: [usize; 3], k: usize, mut f: impl FnMut(usize)) {
        let range = |a: usize| b[a].saturating_sub(k)..=(b[a] + k).min(self.dims[a] - 1);
        for z in range(2) {
            for y in range(1) {
                let shell_yz = z.abs_diff(b[2]) == k || y.abs_diff(b[1]) == k;
                for x in range(0) {
                    if shell_yz || x.abs_diff(b[0]) == k {
                        f(self.flat([x, y, z]));
                    }
                }
            }
        }
    }
}

/// The label pairs of a set of 4-tuples.
fn pairs_of<'a>(tuples: impl Iterator<Item = &'a [u32; 4]>) -> BTreeSet<[u32; 2]> {
    let mut pairs = BTreeSet::new();
    for t in tuples {
        for a in 0..4 {
            for b in a + 1..4 {
                pairs.insert([t[a], t[b]]);
            }
        }
    }
    pairs
}

fn jaccard<T: Ord>(a: &BTreeSet<T>, b: &BTreeSet<T>) -> f64 {
    let union = a.union(b).count();
    if union == 0 {
        return 1.0;
    }
    a.intersection(b).count() as f64 / union as f64
}

/// Cell 2-adjacency and cell 4-adjacency: Jaccard indices between the label pairs (resp.
/// the 4-tuples themselves) of the image corners and of the mesh corners (pairs with the
/// background included), as in the reference code. Both are 1 when both sets are empty.
pub(crate) fn cell_adjacency(
    mesh_corners: &[(u32, Vec<[u32; 4]>)],
    image_corners: &[Corner],
) -> (f64, f64) {
    let mesh_tuples: BTreeSet<[u32; 4]> = mesh_corners
        .iter()
        .flat_map(|(_, t)| t.iter().copied())
        .collect();
    let image_tuples: BTreeSet<[u32; 4]> = image_corners.iter().map(|c| sorted(c.labels)).collect();
    let two = jaccard(
        &pairs_of(mesh_tuples.iter()),
        &pairs_of(image_tuples.iter()),
    );
    let four = jaccard(&mesh_tuples, &image_tuples);
    (two, four)
}

fn sorted(mut t: [u32; 4]) -> [u32; 4] {
    t.sort_unstable();
    t
}

/// Cell volume error: max(0, 1 − mean_c |V_mesh − V_img| / V_img) over the mesh cells
/// (the reference formula); a mesh cell absent from the image counts as a relative error
/// of 1. Per cell: max(0, 1 − |V_mesh − V_img| / V_img).
pub(crate) fn cell_volume_error(
    topology: &MeshTopology,
    volumes: &[f64],
    cells: &[CellStats],
) -> (f64, CellValues) {
    let by_label = sorted_cells(cells);
    let errors: Vec<f64> = topology
        .cells()
        .iter()
        .zip(volumes)
        .map(|(&l, &v)| match find_cell(&by_label, l) {
            Some(s) if s.volume > 0.0 => (v - s.volume).abs() / s.volume,
            _ => 1.0,
        })
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len().max(1) as f64;
    (
        clamp01(1.0 - mean),
        CellValues {
            labels: topology.cells().to_vec(),
            values: errors.iter().map(|e| clamp01(1.0 - e)).collect(),
        },
    )
}

#[cfg(test)]
mod grid_tests {
    use super::*;

    #[test]
    fn point_grid_finds_the_brute_force_nearest_distance() {
        let mut state = 11u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        // Clustered points (most of the box empty) and queries inside and outside the box.
        let points: Vec<Vec3> = (0..500)
            .map(|i| {
                let c = (i % 3) as f64 * 20.0;
                [c + next(), c + 2.0 * next(), next() * 0.1]
            })
            .collect();
        let grid = PointGrid::new(&points);
        for _ in 0..300 {
            let q = [
                next() * 80.0 - 10.0,
                next() * 80.0 - 10.0,
                next() * 10.0 - 5.0,
            ];
            let brute = points
                .iter()
                .map(|&p| distance(p, q))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(grid.nearest_distance(q), brute, "query {q:?}");
        }
    }
}
