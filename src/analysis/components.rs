//! 6-connected components per label, by run-based union-find: each row is cut into runs of
//! equal labels (by the voxel pass itself, [`SlabRuns::push_run`], so the image is read
//! once); a run is united with the overlapping runs of the same label in the row
//! before it (y − 1) and the plane before it (z − 1). Slabs of planes are processed in
//! parallel, then joined across slab boundaries; roots are counted per label.

use super::hash::LabelMap;
#[cfg(test)]
use super::sample::{Sample, all_equal};
use crate::progress::Progress;
use crate::{Error, ErrorKind, Result};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs of one slab of planes, row after row.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct SlabRuns {
    /// Label of each run.
    labels: Vec<u32>,
    /// First x of each run (the run ends where the next run of the row starts, or at nx).
    starts: Vec<u32>,
    /// Run index range of each row: row r has runs `row_offsets[r]..row_offsets[r + 1]`.
    row_offsets: Vec<usize>,
}

impl SlabRuns {
    /// No run yet (the first row starts at offset 0).
    pub fn new() -> Self {
        SlabRuns {
            labels: Vec::new(),
            starts: Vec::new(),
            row_offsets: vec![0],
        }
    }

    /// Appends the next run of the current row.
    #[inline]
    pub fn push_run(&mut self, label: u32, start: usize) {
        self.labels.push(label);
        self.starts.push(start as u32);
    }

    /// Ends the current row.
    pub fn end_row(&mut self) {
        self.row_offsets.push(self.labels.len());
    }
}

/// Number of 6-connected components of every label present, sorted by label.
/// `slabs` are consecutive plane ranges covering the volume.
#[cfg(test)]
pub(crate) fn count_components<T: Sample>(
    data: &[T],
    shape: [usize; 3],
    slabs: &[(usize, usize)],
    progress: &Progress,
) -> Result<Vec<(u32, u32)>> {
    let runs: Vec<SlabRuns> = slabs
        .iter()
        .map(|&(z0, z1)| slab_runs(data, shape, z0, z1))
        .collect();
    count_components_of_runs(runs, shape, progress)
}

/// The component counts from the runs of each slab (consecutive plane ranges covering
/// the volume, in order), as the voxel pass collected them.
pub(crate) fn count_components_of_runs(
    slab_runs: Vec<SlabRuns>,
    shape: [usize; 3],
    progress: &Progress,
) -> Result<Vec<(u32, u32)>> {
    let done = AtomicUsize::new(0);
    let slabs = slab_runs.len();
    let local: Vec<(SlabRuns, Vec<u32>)> = slab_runs
        .into_par_iter()
        .map(|runs| {
            let parent = unite_slab(&runs, shape);
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress.report("components", 0.9 * n as f64 / slabs as f64)?;
            Ok((runs, parent))
        })
        .collect::<Result<_>>()?;
    let total: usize = local.iter().map(|(r, _)| r.labels.len()).sum();
    if total >= u32::MAX as usize {
        return Err(Error::new(
            ErrorKind::TooLarge,
            format!("{total} label runs exceed the component counter's 2^32 limit"),
        ));
    }
    let mut offsets = Vec::with_capacity(local.len());
    let mut parent = Vec::with_capacity(total);
    for (runs, local_parent) in &local {
        let base = parent.len() as u32;
        offsets.push(base);
        parent.extend(local_parent.iter().map(|p| p + base));
        debug_assert_eq!(runs.labels.len(), local_parent.len());
    }
    let [nx, ny, _] = shape;
    for s in 1..local.len() {
        let (below, above) = (&local[s - 1].0, &local[s].0);
        let last_plane_row = below.row_offsets.len() - 1 - ny;
        for j in 0..ny {
            let a = RowRef::new(below, last_plane_row + j, offsets[s - 1]);
            let b = RowRef::new(above, j, offsets[s]);
            unite_rows(a, b, nx, &mut parent);
        }
    }
    let mut counts: LabelMap<u32, u32> = LabelMap::default();
    let mut index = 0u32;
    for (runs, _) in &local {
        for &label in &runs.labels {
            if find(&mut parent, index) == index {
                *counts.entry(label).or_default() += 1;
            }
            index += 1;
        }
    }
    progress.report("components", 1.0)?;
    let mut out: Vec<(u32, u32)> = counts.into_iter().collect();
    out.sort_unstable();
    Ok(out)
}

/// Cuts the rows of planes `z0..z1` into runs (the reference the voxel pass's runs are
/// tested against).
#[cfg(test)]
fn slab_runs<T: Sample>(data: &[T], shape: [usize; 3], z0: usize, z1: usize) -> SlabRuns {
    let [nx, ny, _] = shape;
    let rows = (z1 - z0) * ny;
    let mut runs = SlabRuns {
        labels: Vec::new(),
        starts: Vec::new(),
        row_offsets: Vec::with_capacity(rows + 1),
    };
    runs.row_offsets.push(0);
    let first = nx * ny * z0;
    for row in data[first..first + rows * nx].chunks_exact(nx) {
        push_row_runs(row, &mut runs);
        runs.row_offsets.push(runs.labels.len());
    }
    runs
}

/// Appends the runs of one row (fast path: 16 samples equal to the current label).
#[cfg(test)]
fn push_row_runs<T: Sample>(row: &[T], runs: &mut SlabRuns) {
    const W: usize = 16;
    let mut current = row[0];
    runs.labels.push(current.to_u32());
    runs.starts.push(0);
    let mut i = 1;
    while i < row.len() {
        if i + W <= row.len() && all_equal(&row[i..i + W], current) {
            i += W;
            continue;
        }
        let end = (i + W).min(row.len());
        for (p, &v) in row[i..end].iter().enumerate() {
            if v != current {
                current = v;
                runs.labels.push(v.to_u32());
                runs.starts.push((i + p) as u32);
            }
        }
        i = end;
    }
}

/// Slab-local union-find parents: rows united with the row before in y and in z.
fn unite_slab(runs: &SlabRuns, shape: [usize; 3]) -> Vec<u32> {
    let [nx, ny, _] = shape;
    let mut parent: Vec<u32> = (0..runs.labels.len() as u32).collect();
    let rows = runs.row_offsets.len() - 1;
    for r in 0..rows {
        if r % ny > 0 {
            unite_rows(
                RowRef::new(runs, r - 1, 0),
                RowRef::new(runs, r, 0),
                nx,
                &mut parent,
            );
        }
        if r >= ny {
            unite_rows(
                RowRef::new(runs, r - ny, 0),
                RowRef::new(runs, r, 0),
                nx,
                &mut parent,
            );
        }
    }
    parent
}

/// The runs of one row, with the offset of the slab's runs in the parent array.
#[derive(Clone, Copy)]
struct RowRef<'a> {
    labels: &'a [u32],
    starts: &'a [u32],
    base: u32,
}

impl<'a> RowRef<'a> {
    fn new(runs: &'a SlabRuns, row: usize, slab_base: u32) -> Self {
        let (s, e) = (runs.row_offsets[row], runs.row_offsets[row + 1]);
        RowRef {
            labels: &runs.labels[s..e],
            starts: &runs.starts[s..e],
            base: slab_base + s as u32,
        }
    }

    fn end(&self, run: usize, nx: usize) -> u32 {
        self.starts.get(run + 1).copied().unwrap_or(nx as u32)
    }
}

/// Unites the overlapping runs of equal labels of two adjacent rows.
fn unite_rows(a: RowRef, b: RowRef, nx: usize, parent: &mut [u32]) {
    let (mut p, mut q) = (0, 0);
    while p < a.labels.len() && q < b.labels.len() {
        if a.labels[p] == b.labels[q] {
            union(parent, a.base + p as u32, b.base + q as u32);
        }
        let (ea, eb) = (a.end(p, nx), b.end(q, nx));
        if ea <= eb {
            p += 1;
        }
        if eb <= ea {
            q += 1;
        }
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let grand = parent[parent[x as usize] as usize];
        parent[x as usize] = grand;
        x = grand;
    }
    x
}

/// Links the larger root under the smaller (deterministic).
fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb) as usize] = ra.min(rb);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn components(data: &[u16], shape: [usize; 3], slabs: &[(usize, usize)]) -> Vec<(u32, u32)> {
        count_components(data, shape, slabs, &Progress::none()).unwrap()
    }

    #[test]
    fn u_shape_is_one_component_split_across_slabs() {
        // 3x1x3, label 2 forms a U through z: (0,0,*), (*,0,0), (2,0,*) ... label 3 in the hole.
        let shape = [3, 1, 3];
        let data = [2, 2, 2, 2, 3, 2, 2, 3, 2u16];
        for slabs in [
            vec![(0, 3)],
            vec![(0, 1), (1, 3)],
            vec![(0, 1), (1, 2), (2, 3)],
        ] {
            assert_eq!(components(&data, shape, &slabs), vec![(2, 1), (3, 1)]);
        }
    }

    #[test]
    fn the_voxel_pass_cuts_the_same_runs() {
        use crate::analysis::scan::{Grid, scan_slab};
        let shape = [37, 5, 6];
        let mut state = 7u64;
        let data: Vec<u16> = (0..shape.iter().product::<usize>())
            .map(|i| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                // Long stretches of one label with random breaks.
                if (state >> 60) < 3 {
                    (state >> 33) as u16 % 4
                } else {
                    (i / 9 % 3) as u16
                }
            })
            .collect();
        let grid = Grid { shape, margin: 1 };
        for (z0, z1) in [(0, 6), (0, 2), (2, 5), (5, 6)] {
            let (_, runs) = scan_slab(&data, grid, z0, z1, true);
            assert_eq!(
                runs.unwrap(),
                slab_runs(&data, shape, z0, z1),
                "slab {z0}..{z1}"
            );
        }
    }

    #[test]
    fn diagonal_voxels_are_separate() {
        // 2x2x1: label 5 on the diagonal is two 6-components, label 6 likewise.
        let data = [5, 6, 6, 5u16];
        assert_eq!(
            components(&data, [2, 2, 1], &[(0, 1)]),
            vec![(5, 2), (6, 2)]
        );
    }

    #[test]
    fn long_rows_use_the_fast_path_correctly() {
        // 40x2x1: row 0 all 1 except x=33 (label 2); row 1 all 2 except x=5 (label 1).
        // Label 1 is cut in two by x=33 (its halves meet only through (5,1)); label 2 has
        // (33,0) joined to row 1 beyond x=5, and row 1 before x=5 apart.
        let mut data = vec![1u16; 80];
        data[33] = 2;
        for v in &mut data[40..] {
            *v = 2;
        }
        data[45] = 1;
        assert_eq!(
            components(&data, [40, 2, 1], &[(0, 1)]),
            vec![(1, 2), (2, 2)]
        );
    }
}
