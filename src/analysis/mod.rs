//! The voxel pass over a [`LabelVolume`](crate::image::LabelVolume): per-cell statistics,
//! walls (label pairs with areas), junction triples and corner 4-tuples from 2×2×2 voxel
//! cubes, layers L1 / L2, stack-margin cells and multi-component labels
//! ([`ImageAdjacency`]). One parallel, deterministic pass.

/// Per-cell statistics measured on the image.
#[derive(Debug, Clone, PartialEq)]
pub struct CellStats {
    /// The cell label.
    pub label: u32,
    /// Number of voxels.
    pub voxel_count: u64,
    /// Volume in µm³ (voxel count × voxel volume).
    pub volume: f64,
    /// Barycenter of the voxel centres, µm.
    pub barycenter: [f64; 3],
    /// 1 for L1 (touches the background), 2 for L2 (neighbour of L1), 0 otherwise.
    pub layer: u8,
    /// Whether the cell comes within the margin distance of an image face.
    pub at_margin: bool,
    /// Number of 6-connected components of the label (1 for a well-formed cell).
    pub components: u32,
}

/// A wall between two labels (one of them may be the background).
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    /// The two labels, sorted ascending.
    pub labels: [u32; 2],
    /// Voxel faces between the two labels, counted per axis of the face normal (x, y, z).
    pub face_counts: [u64; 3],
    /// Wall area in µm²: face counts times vy·vz, vz·vx, vx·vy.
    pub area: f64,
}

/// The cells (labels other than `background`) with a wall to another label in `walls`,
/// sorted ascending, each once.
pub fn walled_labels(walls: &[Wall], background: u32) -> Vec<u32> {
    let mut walled: Vec<u32> = walls
        .iter()
        .filter(|w| w.labels[0] != w.labels[1])
        .flat_map(|w| w.labels)
        .filter(|&l| l != background)
        .collect();
    walled.sort_unstable();
    walled.dedup();
    walled
}

/// A junction line sample: 3 labels meeting in 2×2×2 voxel cubes.
#[derive(Debug, Clone, PartialEq)]
pub struct Junction {
    /// The three labels, sorted ascending (may include the background).
    pub labels: [u32; 3],
    /// Mean position (µm) of the cube centres where the triple occurs.
    pub position: [f64; 3],
    /// Number of cubes in which the triple occurs.
    pub cubes: u32,
}

/// A cell corner: 4 labels meeting in 2×2×2 voxel cubes.
#[derive(Debug, Clone, PartialEq)]
pub struct Corner {
    /// The four labels, sorted ascending (may include the background).
    pub labels: [u32; 4],
    /// Mean position (µm) of the cube centres where the 4-tuple occurs.
    pub position: [f64; 3],
    /// Number of cubes in which the 4-tuple occurs.
    pub cubes: u32,
}

mod box_corners;
mod components;
pub(crate) mod hash;
mod layers;
mod near_corners;
mod sample;
mod scan;

#[cfg(test)]
mod tests;

pub use box_corners::box_corners;
pub use near_corners::near_corners;

use crate::image::{LabelData, LabelVolume};
use crate::progress::Progress;
use crate::{Error, ErrorKind, Result};
use components::SlabRuns;
use rayon::prelude::*;
use sample::Sample;
use scan::{CubeSums, Grid, SlabSums};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The reference's stack-margin distance (`labels_at_stack_margins(voxel_distance_from_margin=5)`).
pub const DEFAULT_MARGIN_VOXELS: usize = 5;

/// Options of [`analyze`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AnalysisOptions {
    /// A cell is "at the margins" when its label occurs at a voxel index `< margin_voxels`
    /// or `>= n − margin_voxels` on some axis (reference default 5; 0 puts no cell there).
    pub margin_voxels: usize,
    /// Count the 6-connected components of every label (a separate, timed step). When
    /// false, [`CellStats::components`] and [`ImageAdjacency::background_components`] are 0
    /// ("not counted") and [`ImageAdjacency::multi_component_labels`] is empty.
    pub components: bool,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            margin_voxels: DEFAULT_MARGIN_VOXELS,
            components: true,
        }
    }
}

/// Everything the voxel pass measures on a label image.
///
/// Cube rules: every 2×2×2 voxel cube (base voxel p, centre p + 0.5 in index units) with
/// 3 or more distinct labels (the background counts as a label: the exterior is a virtual
/// cell) contributes each 3-subset of its labels as a [`Junction`] and each 4-subset as a
/// [`Corner`]. A 4-label cube is one corner and its 4 triples; a cube with 5 or more labels
/// is an ambiguous junction where any choice of 4 cells is consistent with the image
/// (paper §2.3.1, Fig. 9), so all its 4-subsets are recorded (the reference code drops
/// them by mistake).
#[derive(Debug, Clone, PartialEq)]
pub struct ImageAdjacency {
    /// Image dimensions [nx, ny, nz].
    pub shape: [usize; 3],
    /// Voxel size [vx, vy, vz], µm.
    pub voxel_size: [f64; 3],
    /// The background (exterior) label.
    pub background: u32,
    /// Number of background voxels.
    pub background_voxels: u64,
    /// The cells, sorted by label, background excluded.
    pub cells: Vec<CellStats>,
    /// Every 6-adjacent label pair, background pairs included, sorted by labels.
    pub walls: Vec<Wall>,
    /// Label triples of the 2×2×2 cubes, sorted by labels.
    pub junctions: Vec<Junction>,
    /// Label 4-tuples of the 2×2×2 cubes, sorted by labels.
    pub corners: Vec<Corner>,
    /// Cell labels made of more than one 6-connected component, sorted.
    pub multi_component_labels: Vec<u32>,
    /// Number of 6-connected components of the background (0 if not counted or absent).
    pub background_components: u32,
    /// Cells with a voxel on an outer face of the image (distance 0, unlike the margin).
    pub border_labels: Vec<u32>,
    /// Number of 2×2×2 cubes by number of distinct labels (index 1..=8; 0 unused).
    pub cube_label_counts: [u64; 9],
    /// Wall-clock seconds of each step, in order ("scan", "merge", "components").
    pub timings: Vec<(&'static str, f64)>,
}

impl ImageAdjacency {
    /// Index of `label` in [`ImageAdjacency::cells`] (binary search).
    pub fn cell_index(&self, label: u32) -> Option<usize> {
        self.cells.binary_search_by_key(&label, |c| c.label).ok()
    }

    /// The statistics of cell `label`.
    pub fn cell(&self, label: u32) -> Option<&CellStats> {
        self.cell_index(label).map(|i| &self.cells[i])
    }

    /// Whether `label` is the background.
    pub fn is_background(&self, label: u32) -> bool {
        label == self.background
    }

    /// The wall of the label pair (any order).
    pub fn wall(&self, a: u32, b: u32) -> Option<&Wall> {
        let key = [a.min(b), a.max(b)];
        self.walls
            .binary_search_by_key(&key, |w| w.labels)
            .ok()
            .map(|i| &self.walls[i])
    }

    /// The walls between two cells (background walls excluded).
    pub fn cell_walls(&self) -> impl Iterator<Item = &Wall> + '_ {
        self.walls
            .iter()
            .filter(|w| !w.labels.iter().any(|&l| self.is_background(l)))
    }

    /// The sorted cell-cell label pairs (walls without the background).
    pub fn cell_pairs(&self) -> Vec<[u32; 2]> {
        self.cell_walls().map(|w| w.labels).collect()
    }

    /// Number of 6-adjacent label pairs, background pairs included.
    pub fn adjacent_pair_count(&self) -> usize {
        self.walls.len()
    }

    /// The sorted set of label pairs occurring in the 4-label corners, background included:
    /// the paper's reference set for the "cell 2-adjacency" Jaccard index.
    pub fn corner_cell_pairs(&self) -> Vec<[u32; 2]> {
        let mut pairs: Vec<[u32; 2]> = self
            .corners
            .iter()
            .flat_map(|c| {
                let l = c.labels;
                [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(a, b)| [l[a], l[b]])
            })
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        pairs
    }

    /// Labels of the L1 cells, sorted.
    pub fn l1_cells(&self) -> Vec<u32> {
        self.layer_cells(1)
    }

    /// Labels of the L2 cells, sorted.
    pub fn l2_cells(&self) -> Vec<u32> {
        self.layer_cells(2)
    }

    fn layer_cells(&self, layer: u8) -> Vec<u32> {
        self.cells
            .iter()
            .filter(|c| c.layer == layer)
            .map(|c| c.label)
            .collect()
    }

    /// Labels of the cells at the stack margins, sorted.
    pub fn margin_cells(&self) -> Vec<u32> {
        self.cells
            .iter()
            .filter(|c| c.at_margin)
            .map(|c| c.label)
            .collect()
    }

    /// Total number of 6-connected components over the cell labels (0 if not counted).
    pub fn cell_component_count(&self) -> u64 {
        self.cells.iter().map(|c| c.components as u64).sum()
    }

    /// Seconds spent in step `name`, if it ran.
    pub fn timing(&self, name: &str) -> Option<f64> {
        self.timings.iter().find(|(n, _)| *n == name).map(|t| t.1)
    }
}

/// Measures cells, walls, junctions, corners, layers and (optionally) label components of
/// `volume` in one parallel pass over z-slabs (deterministic at any thread count: every
/// accumulator is an integer sum). Fails with [`ErrorKind::NoCells`] when the image has
/// no voxel or only background, and with `Cancelled` when `progress` asks to stop.
pub fn analyze(
    volume: &LabelVolume,
    options: &AnalysisOptions,
    progress: &Progress,
) -> Result<ImageAdjacency> {
    match volume.data() {
        LabelData::U8(v) => analyze_samples(v.as_slice(), volume, options, progress),
        LabelData::U16(v) => analyze_samples(v.as_slice(), volume, options, progress),
        LabelData::U32(v) => analyze_samples(v.as_slice(), volume, options, progress),
    }
}

fn analyze_samples<T: Sample>(
    data: &[T],
    volume: &LabelVolume,
    options: &AnalysisOptions,
    progress: &Progress,
) -> Result<ImageAdjacency> {
    let shape = volume.shape();
    if data.is_empty() {
        return Err(Error::new(
            ErrorKind::NoCells,
            format!(
                "the label image {}x{}x{} has no voxel",
                shape[0], shape[1], shape[2]
            ),
        ));
    }
    let mut timings = Vec::new();
    let slabs = slab_ranges(shape[2]);
    let grid = Grid {
        shape,
        margin: options.margin_voxels,
    };

    let start = Instant::now();
    let done = AtomicUsize::new(0);
    let parts: Vec<(SlabSums, Option<SlabRuns>)> = slabs
        .par_iter()
        .map(|&(z0, z1)| {
            let part = scan::scan_slab(data, grid, z0, z1, options.components);
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress.report("image analysis", n as f64 / slabs.len() as f64)?;
            Ok(part)
        })
        .collect::<Result<_>>()?;
    let (parts, runs): (Vec<SlabSums>, Vec<Option<SlabRuns>>) = parts.into_iter().unzip();
    timings.push(("scan", start.elapsed().as_secs_f64()));

    let start = Instant::now();
    let total = merge_in_order(parts);
    let mut adjacency = assemble(total, volume)?;
    layers::assign_layers(&mut adjacency.cells, &adjacency.walls, adjacency.background);
    timings.push(("merge", start.elapsed().as_secs_f64()));

    if options.components {
        let start = Instant::now();
        let runs: Vec<SlabRuns> = runs.into_iter().flatten().collect();
        let counts = components::count_components_of_runs(runs, shape, progress)?;
        apply_components(&mut adjacency, &counts);
        timings.push(("components", start.elapsed().as_secs_f64()));
    }
    adjacency.timings = timings;
    Ok(adjacency)
}

/// Plane ranges of the slabs: a fixed partition (about 4 per thread, at least 2 planes
/// each); results do not depend on it.
fn slab_ranges(nz: usize) -> Vec<(usize, usize)> {
    let wanted = (rayon::current_num_threads() * 4).max(1);
    let planes = nz.div_ceil(wanted).max(2);
    (0..nz)
        .step_by(planes)
        .map(|z0| (z0, (z0 + planes).min(nz)))
        .collect()
}

/// Merges the slab sums pairwise in slab order.
fn merge_in_order(mut parts: Vec<SlabSums>) -> SlabSums {
    while parts.len() > 1 {
        let mut next = Vec::with_capacity(parts.len().div_ceil(2));
        let mut iter = parts.into_iter();
        while let Some(mut a) = iter.next() {
            if let Some(b) = iter.next() {
                a.merge(&b);
            }
            next.push(a);
        }
        parts = next;
    }
    parts.pop().unwrap_or_else(SlabSums::new::<u32>)
}

/// Turns the integer sums into the sorted records (µm units).
fn assemble(total: SlabSums, volume: &LabelVolume) -> Result<ImageAdjacency> {
    let shape = volume.shape();
    let vs = volume.voxel_size();
    let background = volume.background();
    let voxel_volume = vs[0] * vs[1] * vs[2];
    let mut cells = Vec::new();
    let mut border_labels = Vec::new();
    let mut background_voxels = 0;
    for (label, sums) in total.labels.sorted() {
        if label == background {
            background_voxels = sums.voxels;
            continue;
        }
        let n = sums.voxels as f64;
        cells.push(CellStats {
            label,
            voxel_count: sums.voxels,
            volume: n * voxel_volume,
            barycenter: std::array::from_fn(|a| sums.index_sums[a] as f64 / n * vs[a]),
            layer: 0,
            at_margin: sums.at_margin,
            components: 0,
        });
        if sums.at_border {
            border_labels.push(label);
        }
    }
    if cells.is_empty() {
        return Err(Error::new(
            ErrorKind::NoCells,
            format!(
                "the label image {}x{}x{} holds only the background label {background}",
                shape[0], shape[1], shape[2]
            ),
        ));
    }
    let face_area = [vs[1] * vs[2], vs[2] * vs[0], vs[0] * vs[1]];
    let mut walls: Vec<Wall> = total
        .walls
        .iter()
        .map(|(&key, &face_counts)| Wall {
            labels: scan::unpack_pair(key),
            face_counts,
            area: (0..3).map(|a| face_counts[a] as f64 * face_area[a]).sum(),
        })
        .collect();
    walls.sort_unstable_by_key(|w| w.labels);
    let mut junctions: Vec<Junction> = total
        .junctions
        .iter()
        .map(|(&key, sums)| Junction {
            labels: scan::unpack_tuple(key),
            position: cube_position(sums, vs),
            cubes: saturating_u32(sums.cubes),
        })
        .collect();
    junctions.sort_unstable_by_key(|j| j.labels);
    let mut corners: Vec<Corner> = total
        .corners
        .iter()
        .map(|(&key, sums)| Corner {
            labels: scan::unpack_tuple(key),
            position: cube_position(sums, vs),
            cubes: saturating_u32(sums.cubes),
        })
        .collect();
    corners.sort_unstable_by_key(|c| c.labels);
    let mut cube_label_counts = total.cube_label_counts;
    let all_cubes: u64 = shape.iter().map(|&n| n.saturating_sub(1) as u64).product();
    cube_label_counts[1] = all_cubes - cube_label_counts[0];
    cube_label_counts[0] = 0;
    Ok(ImageAdjacency {
        shape,
        voxel_size: vs,
        background,
        background_voxels,
        cells,
        walls,
        junctions,
        corners,
        multi_component_labels: Vec::new(),
        background_components: 0,
        border_labels,
        cube_label_counts,
        timings: Vec::new(),
    })
}

/// Mean cube centre (base + 0.5, in index units) times the voxel size.
fn cube_position(sums: &CubeSums, vs: [f64; 3]) -> [f64; 3] {
    let n = sums.cubes as f64;
    std::array::from_fn(|a| (sums.index_sums[a] as f64 / n + 0.5) * vs[a])
}

fn saturating_u32(n: u64) -> u32 {
    n.min(u32::MAX as u64) as u32
}

/// Stores the per-label component counts (sorted by label) in the records.
fn apply_components(adjacency: &mut ImageAdjacency, counts: &[(u32, u32)]) {
    for &(label, n) in counts {
        if label == adjacency.background {
            adjacency.background_components = n;
        } else if let Some(i) = adjacency.cell_index(label) {
            adjacency.cells[i].components = n;
            if n > 1 {
                adjacency.multi_component_labels.push(label);
            }
        }
    }
}
