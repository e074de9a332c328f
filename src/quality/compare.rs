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
    let image_voxels: Vec<u64> = topology
        .cells()
        .iter()
        .map(|&l| find_cell(cells, l).map_or(0, |s| s.voxel_count))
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

fn find_cell(cells: &[CellStats], label: u32) -> Option<&CellStats> {
    cells.iter().find(|c| c.label == label)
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
    let nearest: Vec<f64> = image_corners
        .par_iter()
        .map(|c| {
            points
                .iter()
                .map(|&p| distance(p, c.position))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let mean = nearest.iter().sum::<f64>() / nearest.len() as f64;
    (scale / scale.max(mean), mean)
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
    let errors: Vec<f64> = topology
        .cells()
        .iter()
        .zip(volumes)
        .map(|(&l, &v)| match find_cell(cells, l) {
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
