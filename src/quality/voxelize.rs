//! Voxelization of the closed cell surfaces of a [`TissueMesh`] into an image grid, with an
//! exact inside test at the voxel centres.
//!
//! Each cell is scanned independently (in parallel): every triangle of the cell (oriented
//! out of it) is projected along x and, for each row (j, k) of voxel centres its
//! projection contains, gives one crossing of the row's ray. A voxel centre q is treated
//! as the point q + (η, ε, ε²) with 1 ≫ η ≫ ε > 0 infinitesimal (simulation of
//! simplicity): the 2D point-in-triangle tests (exact `orient2d` plus the ε, ε² terms)
//! then never tie, so the ray meets a closed surface a consistent number of times even
//! through edges and vertices, and the side of the crossing plane is decided by the exact
//! `orient3d` (the η term breaks ties towards +x). A voxel is inside when the winding
//! number of the crossings before it is non-zero. Centres exactly on a wall shared by two
//! cells therefore go to exactly one of them.
//!
//! Cells are merged row by row in a fixed order; where (non-closed or intersecting) cells
//! overlap, the lowest label wins and the overlapping voxels are counted.

use rayon::prelude::*;
use robust::{Coord, Coord3D, orient2d, orient3d};

use crate::geometry::vec::Vec3;
use crate::mesh::TissueMesh;
use crate::{Error, Result};

use super::topology::MeshTopology;

/// A run of voxels of one label on one image row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct VoxelRun {
    /// Row index j + ny·k.
    pub row: u64,
    /// First voxel index i along x.
    pub start: u32,
    /// One past the last voxel index along x.
    pub end: u32,
    /// The cell label.
    pub label: u32,
}

/// The voxelized mesh: disjoint runs sorted by (row, start).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VoxelizedMesh {
    /// The image grid [nx, ny, nz].
    pub shape: [usize; 3],
    /// Disjoint label runs, sorted by (row, start).
    pub runs: Vec<VoxelRun>,
    /// Voxels claimed by more than one cell (resolved to the lowest label).
    pub overlap_voxels: u64,
}

impl VoxelizedMesh {
    /// Number of voxels of each label, as (label, count) sorted by label.
    pub fn label_counts(&self) -> Vec<(u32, u64)> {
        let mut counts: Vec<(u32, u64)> = self
            .runs
            .iter()
            .map(|r| (r.label, (r.end - r.start) as u64))
            .collect();
        counts.sort_unstable_by_key(|c| c.0);
        let mut merged: Vec<(u32, u64)> = Vec::new();
        for (l, n) in counts {
            match merged.last_mut() {
                Some(last) if last.0 == l => last.1 += n,
                _ => merged.push((l, n)),
            }
        }
        merged
    }

    /// The dense label image (x fastest), `background` outside every cell. Meant for
    /// tests and export; the estimators work on the runs.
    pub fn to_labels(&self, background: u32) -> Vec<u32> {
        let [nx, ny, nz] = self.shape;
        let mut out = vec![background; nx * ny * nz];
        for r in &self.runs {
            let base = r.row as usize * nx;
            out[base + r.start as usize..base + r.end as usize].fill(r.label);
        }
        out
    }
}

/// Voxelizes every cell of `mesh` into the grid of `shape` voxels of `voxel_size` µm
/// (voxel (i, j, k) centred at (i·vx, j·vy, k·vz)). Parts outside the grid are dropped.
pub fn voxelize(
    mesh: &TissueMesh,
    shape: [usize; 3],
    voxel_size: [f64; 3],
) -> Result<VoxelizedMesh> {
    let topology = MeshTopology::new(mesh)?;
    voxelize_with(mesh, &topology, shape, voxel_size)
}

pub(crate) fn voxelize_with(
    mesh: &TissueMesh,
    topology: &MeshTopology,
    shape: [usize; 3],
    voxel_size: [f64; 3],
) -> Result<VoxelizedMesh> {
    if shape.iter().any(|&n| n == 0 || n > u32::MAX as usize) {
        return Err(Error::invalid(format!(
            "cannot voxelize into a grid of {shape:?}"
        )));
    }
    if voxel_size.iter().any(|v| !v.is_finite() || *v <= 0.0) {
        return Err(Error::invalid(format!(
            "voxel size must be positive, got {voxel_size:?}"
        )));
    }
    let grid = Grid { shape, voxel_size };
    let per_cell: Vec<Vec<VoxelRun>> = (0..topology.cells().len())
        .into_par_iter()
        .map(|c| cell_runs(mesh, topology, c, &grid))
        .collect();
    let mut all: Vec<VoxelRun> = per_cell.into_iter().flatten().collect();
    all.par_sort_unstable();
    let (runs, overlap_voxels) = resolve_overlaps(&all);
    Ok(VoxelizedMesh {
        shape,
        runs,
        overlap_voxels,
    })
}

struct Grid {
    shape: [usize; 3],
    voxel_size: [f64; 3],
}

impl Grid {
    /// Index range (inclusive) of voxel centres along `axis` that may fall in [lo, hi].
    fn range(&self, axis: usize, lo: f64, hi: f64) -> Option<(usize, usize)> {
        let v = self.voxel_size[axis];
        let n = self.shape[axis] as f64;
        let a = (lo / v).floor().max(0.0);
        let b = (hi / v).ceil().min(n - 1.0);
        (a <= b).then_some((a as usize, b as usize))
    }
}

/// One crossing of a row's ray: the first voxel beyond it and the winding change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Crossing {
    row: u64,
    first_beyond: u32,
    winding: i32,
}

fn cell_runs(mesh: &TissueMesh, topology: &MeshTopology, c: usize, grid: &Grid) -> Vec<VoxelRun> {
    let label = topology.cells()[c];
    let mut crossings = Vec::new();
    for &t in topology.cell_triangles(c) {
        let tri = mesh.triangles[t as usize];
        let p = tri.map(|v| mesh.vertices[v as usize]);
        let outward = if mesh.triangle_cells[t as usize][0] == label {
            p
        } else {
            [p[0], p[2], p[1]]
        };
        triangle_crossings(outward, grid, &mut crossings);
    }
    crossings.sort_unstable();
    let mut runs = Vec::new();
    let mut i = 0;
    while i < crossings.len() {
        let row = crossings[i].row;
        let mut winding = 0;
        let mut start = 0;
        while i < crossings.len() && crossings[i].row == row {
            let x = crossings[i].first_beyond;
            let before = winding;
            while i < crossings.len() && crossings[i].row == row && crossings[i].first_beyond == x {
                winding += crossings[i].winding;
                i += 1;
            }
            if before == 0 && winding != 0 {
                start = x;
            } else if before != 0 && winding == 0 && x > start {
                runs.push(VoxelRun {
                    row,
                    start,
                    end: x,
                    label,
                });
            }
        }
        if winding != 0 && (grid.shape[0] as u32) > start {
            // An open or clipped surface: close the run at the grid end.
            runs.push(VoxelRun {
                row,
                start,
                end: grid.shape[0] as u32,
                label,
            });
        }
    }
    runs
}

fn c2(u: f64, v: f64) -> Coord<f64> {
    Coord { x: u, y: v }
}

fn c3(p: Vec3) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Sign of orient2d(a, b, q + (ε, ε²)) in the (y, z) plane; never 0 when a ≠ b.
fn orient2d_sos(a: (f64, f64), b: (f64, f64), q: (f64, f64)) -> f64 {
    let d = orient2d(c2(a.0, a.1), c2(b.0, b.1), c2(q.0, q.1));
    if d != 0.0 {
        return d.signum();
    }
    if b.1 != a.1 {
        (a.1 - b.1).signum()
    } else {
        (b.0 - a.0).signum()
    }
}

/// Pushes the crossings of the outward triangle `p` with the rows of `grid`.
fn triangle_crossings(p: [Vec3; 3], grid: &Grid, out: &mut Vec<Crossing>) {
    let yz = |v: Vec3| (v[1], v[2]);
    let (a, b, c) = (yz(p[0]), yz(p[1]), yz(p[2]));
    let nx = orient2d(c2(a.0, a.1), c2(b.0, b.1), c2(c.0, c.1));
    if nx == 0.0 {
        return;
    }
    let s = nx.signum();
    let (ylo, yhi) = (a.0.min(b.0).min(c.0), a.0.max(b.0).max(c.0));
    let (zlo, zhi) = (a.1.min(b.1).min(c.1), a.1.max(b.1).max(c.1));
    let (Some((j0, j1)), Some((k0, k1))) = (grid.range(1, ylo, yhi), grid.range(2, zlo, zhi))
    else {
        return;
    };
    let [vx, vy, vz] = grid.voxel_size;
    let [nxv, ny, _] = grid.shape;
    let n = crate::geometry::vec::triangle_cross(p[0], p[1], p[2]);
    for k in k0..=k1 {
        let z = k as f64 * vz;
        for j in j0..=j1 {
            let y = j as f64 * vy;
            let q = (y, z);
            if orient2d_sos(a, b, q) != s
                || orient2d_sos(b, c, q) != s
                || orient2d_sos(c, a, q) != s
            {
                continue;
            }
            // Side of the plane: beyond(i) ⇔ centre (i·vx, y, z) + η·x̂ is on the +x side.
            let beyond = |i: usize| {
                let side = -orient3d(c3(p[0]), c3(p[1]), c3(p[2]), c3([i as f64 * vx, y, z]));
                side == 0.0 || side.signum() == s
            };
            let x = p[0][0] - (n[1] * (y - p[0][1]) + n[2] * (z - p[0][2])) / n[0];
            let mut i = if x.is_finite() {
                (x / vx).ceil().clamp(0.0, nxv as f64) as usize
            } else {
                0
            };
            while i > 0 && beyond(i - 1) {
                i -= 1;
            }
            while i < nxv && !beyond(i) {
                i += 1;
            }
            out.push(Crossing {
                row: (j + ny * k) as u64,
                first_beyond: i as u32,
                winding: -(s as i32),
            });
        }
    }
}

/// Turns sorted, possibly overlapping runs into disjoint ones (lowest label wins) and
/// counts the voxels covered more than once.
fn resolve_overlaps(sorted: &[VoxelRun]) -> (Vec<VoxelRun>, u64) {
    let mut out = Vec::with_capacity(sorted.len());
    let mut overlap = 0u64;
    let mut i = 0;
    while i < sorted.len() {
        let row = sorted[i].row;
        let mut j = i;
        while j < sorted.len() && sorted[j].row == row {
            j += 1;
        }
        let group = &sorted[i..j];
        let disjoint = group.windows(2).all(|w| w[1].start >= w[0].end);
        if disjoint {
            out.extend_from_slice(group);
        } else {
            overlap += resolve_row(group, &mut out);
        }
        i = j;
    }
    (out, overlap)
}

/// Splits one row's runs at every run boundary; each piece goes to its lowest label.
fn resolve_row(group: &[VoxelRun], out: &mut Vec<VoxelRun>) -> u64 {
    let mut bounds: Vec<u32> = group.iter().flat_map(|r| [r.start, r.end]).collect();
    bounds.sort_unstable();
    bounds.dedup();
    let mut overlap = 0u64;
    for w in bounds.windows(2) {
        let (s, e) = (w[0], w[1]);
        let covering = group.iter().filter(|r| r.start <= s && r.end >= e);
        let (count, label) = covering.fold((0u32, u32::MAX), |(n, l), r| (n + 1, l.min(r.label)));
        if count == 0 {
            continue;
        }
        if count > 1 {
            overlap += (e - s) as u64;
        }
        match out.last_mut() {
            Some(last) if last.row == group[0].row && last.label == label && last.end == s => {
                last.end = e
            }
            _ => out.push(VoxelRun {
                row: group[0].row,
                start: s,
                end: e,
                label,
            }),
        }
    }
    overlap
}
