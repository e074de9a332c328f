//! Test support: exact meshes and label images of tissues made of axis-aligned blocks
//! (boxes, L-shaped cells...), built independently of the estimators.

use std::collections::HashMap;

use crate::analysis::{CellStats, Corner};
use crate::image::{LabelData, LabelVolume};
use crate::mesh::TissueMesh;

/// A coarse grid of blocks, each with a cell label (several blocks may share a label).
pub(crate) struct Blocks {
    /// Number of blocks per axis.
    pub dims: [usize; 3],
    /// Block labels, x fastest.
    pub labels: Vec<u32>,
    /// Block boundaries per axis (dims[a] + 1 ascending values, µm).
    pub edges: [Vec<f64>; 3],
    /// The exterior label.
    pub exterior: u32,
}

impl Blocks {
    /// A grid of `dims` blocks with distinct labels 2, 3, ... and uniform `size` from `origin`.
    pub fn grid(dims: [usize; 3], origin: f64, size: f64) -> Blocks {
        let n = dims[0] * dims[1] * dims[2];
        Blocks {
            dims,
            labels: (0..n as u32).map(|l| l + 2).collect(),
            edges: dims.map(|d| (0..=d).map(|i| origin + size * i as f64).collect()),
            exterior: 1,
        }
    }

    /// Label of block (i, j, k), the exterior outside the grid.
    pub fn label(&self, b: [isize; 3]) -> u32 {
        if (0..3).any(|a| b[a] < 0 || b[a] >= self.dims[a] as isize) {
            return self.exterior;
        }
        let [i, j, k] = b.map(|x| x as usize);
        self.labels[i + self.dims[0] * (j + self.dims[1] * k)]
    }

    /// Block index along `axis` containing coordinate `x` (half-open), if any.
    fn block_of(&self, axis: usize, x: f64) -> isize {
        let e = &self.edges[axis];
        if x < e[0] || x >= e[e.len() - 1] {
            return -1;
        }
        e.iter().filter(|&&b| b <= x).count() as isize - 1
    }
}

/// The exact mesh of the blocks: every block face between two different labels is a quad
/// split into 4 triangles around its centre, oriented by the mesh convention.
pub(crate) fn block_mesh(b: &Blocks) -> TissueMesh {
    let mut mesh = TissueMesh {
        exterior: b.exterior,
        ..TissueMesh::default()
    };
    let mut lattice: HashMap<[usize; 3], u32> = HashMap::new();
    for a in 0..3 {
        let (u, v) = ((a + 1) % 3, (a + 2) % 3);
        for f in 0..=b.dims[a] {
            for p in 0..b.dims[u] {
                for q in 0..b.dims[v] {
                    let mut lo = [0isize; 3];
                    lo[a] = f as isize - 1;
                    lo[u] = p as isize;
                    lo[v] = q as isize;
                    let mut hi = lo;
                    hi[a] += 1;
                    let (la, lb) = (b.label(lo), b.label(hi));
                    if la == lb {
                        continue;
                    }
                    let (cells, positive) = if la != b.exterior {
                        ([la, lb], true)
                    } else {
                        ([lb, la], false)
                    };
                    let mut corners: Vec<[usize; 3]> =
                        [(p, q), (p + 1, q), (p + 1, q + 1), (p, q + 1)]
                            .iter()
                            .map(|&(pp, qq)| {
                                let mut c = [0usize; 3];
                                c[a] = f;
                                c[u] = pp;
                                c[v] = qq;
                                c
                            })
                            .collect();
                    if !positive {
                        corners.reverse();
                    }
                    let ids: Vec<u32> = corners
                        .iter()
                        .map(|c| {
                            *lattice.entry(*c).or_insert_with(|| {
                                mesh.vertices.push([
                                    b.edges[0][c[0]],
                                    b.edges[1][c[1]],
                                    b.edges[2][c[2]],
                                ]);
                                mesh.vertices.len() as u32 - 1
                            })
                        })
                        .collect();
                    let centre = crate::geometry::vec::centroid(
                        ids.iter().map(|&i| mesh.vertices[i as usize]),
                    );
                    mesh.vertices.push(centre);
                    let m = mesh.vertices.len() as u32 - 1;
                    for i in 0..4 {
                        mesh.triangles.push([m, ids[i], ids[(i + 1) % 4]]);
                        mesh.triangle_cells.push(cells);
                    }
                }
            }
        }
    }
    mesh
}

/// The label image of the blocks on a grid of `shape` voxels of size `voxel`.
pub(crate) fn block_image(b: &Blocks, shape: [usize; 3], voxel: f64) -> LabelVolume {
    let mut data = Vec::with_capacity(shape[0] * shape[1] * shape[2]);
    for k in 0..shape[2] {
        for j in 0..shape[1] {
            for i in 0..shape[0] {
                let p = [i, j, k].map(|x| x as f64 * voxel);
                let blk = [0, 1, 2].map(|a| b.block_of(a, p[a]));
                let label = if blk.iter().any(|&x| x < 0) {
                    b.exterior
                } else {
                    b.label(blk)
                };
                data.push(label);
            }
        }
    }
    LabelVolume::new(shape, [voxel; 3], b.exterior, LabelData::U32(data)).expect("valid volume")
}

/// Per-label voxel counts and volumes of an image (barycenters are not needed here).
pub(crate) fn image_cells(image: &LabelVolume) -> Vec<CellStats> {
    let mut counts: HashMap<u32, u64> = HashMap::new();
    for i in 0..image.len() {
        *counts.entry(image.data().get(i)).or_default() += 1;
    }
    let vv: f64 = image.voxel_size().iter().product();
    let mut cells: Vec<CellStats> = counts
        .into_iter()
        .filter(|(l, _)| *l != image.background())
        .map(|(label, n)| CellStats {
            label,
            voxel_count: n,
            volume: n as f64 * vv,
            barycenter: [0.0; 3],
            layer: 0,
            at_margin: false,
            components: 1,
        })
        .collect();
    cells.sort_by_key(|c| c.label);
    cells
}

/// The corners of the block grid from the lattice, by the reference rules (§5): with n
/// cells around a lattice point (the exterior excluded), n = 4 gives the 4 cells and, on
/// the surface, the exterior with every 3-subset; n = 3 on the surface gives the exterior
/// with the 3 cells; n = 5 every 4-subset; others nothing. Positions: lattice + `offset`.
pub(crate) fn lattice_corners(b: &Blocks, offset: [f64; 3]) -> Vec<Corner> {
    let mut out = Vec::new();
    for k in 0..=b.dims[2] {
        for j in 0..=b.dims[1] {
            for i in 0..=b.dims[0] {
                let mut labels: Vec<u32> = Vec::new();
                for d in 0..8isize {
                    let blk = [
                        i as isize - (d & 1),
                        j as isize - ((d >> 1) & 1),
                        k as isize - (d >> 2),
                    ];
                    labels.push(b.label(blk));
                }
                labels.sort_unstable();
                labels.dedup();
                let surface = labels.contains(&b.exterior);
                let cells: Vec<u32> = labels.into_iter().filter(|&l| l != b.exterior).collect();
                let position = [
                    b.edges[0][i] + offset[0],
                    b.edges[1][j] + offset[1],
                    b.edges[2][k] + offset[2],
                ];
                let mut push = |mut t: [u32; 4]| {
                    t.sort_unstable();
                    out.push(Corner {
                        labels: t,
                        position,
                        cubes: 1,
                    });
                };
                let without = |skip: usize| -> Vec<u32> {
                    cells
                        .iter()
                        .enumerate()
                        .filter(|(n, _)| *n != skip)
                        .map(|(_, &c)| c)
                        .collect()
                };
                match (cells.len(), surface) {
                    (4, _) => {
                        push([cells[0], cells[1], cells[2], cells[3]]);
                        if surface {
                            for skip in 0..4 {
                                let t = without(skip);
                                push([b.exterior, t[0], t[1], t[2]]);
                            }
                        }
                    }
                    (3, true) => push([b.exterior, cells[0], cells[1], cells[2]]),
                    (5, _) => {
                        for skip in 0..5 {
                            let t = without(skip);
                            push([t[0], t[1], t[2], t[3]]);
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    out
}
