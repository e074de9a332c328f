//! Tissues made of axis-aligned blocks (boxes, L-shaped cells, brick walls...) with their
//! exact label image, exact mesh and corner records, built independently of the
//! estimators: known-answer tests and benchmarks of the quality module (and of anything
//! that consumes a mesh with its image).
//!
//! **Test and benchmark fixtures, not API.** The module is public (and `#[doc(hidden)]`)
//! only because the integration tests (`tests/`) and the examples (`examples/`) can reach
//! nothing else; it is not part of the documented interface and may change or go away in
//! any release, semver notwithstanding. It is compiled into the library (a few hundred
//! lines) rather than behind a cargo feature so that `cargo test` / `cargo clippy
//! --all-targets` need no extra flags and the library is built once with the same
//! features by the tests and by `cargo build`.

use std::collections::HashMap;

use crate::analysis::{CellStats, Corner};
use crate::image::{LabelData, LabelVolume};
use crate::mesh::TissueMesh;

/// A coarse grid of blocks, each with a cell label (several blocks may share a label).
pub struct Blocks {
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

    /// Block index along `axis` containing coordinate `x` (half-open), −1 if none.
    fn block_of(&self, axis: usize, x: f64) -> isize {
        let e = &self.edges[axis];
        if x < e[0] || x >= e[e.len() - 1] {
            return -1;
        }
        e.iter().filter(|&&b| b <= x).count() as isize - 1
    }

    /// Position along `axis` of fine lattice index `m` when every block is split in `n`.
    fn fine(&self, axis: usize, m: usize, n: usize) -> f64 {
        let e = &self.edges[axis];
        let (b, r) = (m / n, m % n);
        if r == 0 {
            return e[b];
        }
        e[b] + (e[b + 1] - e[b]) * r as f64 / n as f64
    }
}

/// A block face between two different labels: normal to axis `a` (with `u`, `v` the other
/// two axes), at block boundary `f` along `a`, block (`p`, `q`) along (`u`, `v`).
struct BlockFace {
    a: usize,
    u: usize,
    v: usize,
    f: usize,
    p: usize,
    q: usize,
    /// The two labels, the first never the exterior.
    cells: [u32; 2],
    /// Whether the face normal from `cells[0]` into `cells[1]` points along +a.
    positive: bool,
}

/// Every block face between two different labels, axis by axis.
fn block_faces(b: &Blocks) -> Vec<BlockFace> {
    let mut faces = Vec::new();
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
                    faces.push(BlockFace {
                        a,
                        u,
                        v,
                        f,
                        p,
                        q,
                        cells,
                        positive,
                    });
                }
            }
        }
    }
    faces
}

/// The exact mesh of the blocks: every block face between two different labels is a quad
/// split into 4 triangles around its centre, oriented by the mesh convention.
pub fn block_mesh(b: &Blocks) -> TissueMesh {
    let mut mesh = TissueMesh {
        exterior: b.exterior,
        ..TissueMesh::default()
    };
    let mut lattice: HashMap<[usize; 3], u32> = HashMap::new();
    for face in block_faces(b) {
        let BlockFace {
            a, u, v, f, p, q, ..
        } = face;
        let mut corners: Vec<[usize; 3]> = [(p, q), (p + 1, q), (p + 1, q + 1), (p, q + 1)]
            .iter()
            .map(|&(pp, qq)| {
                let mut c = [0usize; 3];
                c[a] = f;
                c[u] = pp;
                c[v] = qq;
                c
            })
            .collect();
        if !face.positive {
            corners.reverse();
        }
        let ids: Vec<u32> = corners
            .iter()
            .map(|c| {
                *lattice.entry(*c).or_insert_with(|| {
                    mesh.vertices
                        .push([b.edges[0][c[0]], b.edges[1][c[1]], b.edges[2][c[2]]]);
                    mesh.vertices.len() as u32 - 1
                })
            })
            .collect();
        let centre = crate::geometry::vec::centroid(ids.iter().map(|&i| mesh.vertices[i as usize]));
        mesh.vertices.push(centre);
        let m = mesh.vertices.len() as u32 - 1;
        for i in 0..4 {
            mesh.triangles.push([m, ids[i], ids[(i + 1) % 4]]);
            mesh.triangle_cells.push(face.cells);
        }
    }
    mesh
}

/// The exact mesh of the blocks with every block face split into `n` × `n` squares of 2
/// triangles each (diagonals alternating), vertices shared across faces.
pub fn block_mesh_subdivided(b: &Blocks, n: usize) -> TissueMesh {
    let n = n.max(1);
    let mut mesh = TissueMesh {
        exterior: b.exterior,
        ..TissueMesh::default()
    };
    let mut lattice: HashMap<[usize; 3], u32> = HashMap::new();
    let mut vertex = |mesh: &mut TissueMesh, c: [usize; 3]| -> u32 {
        *lattice.entry(c).or_insert_with(|| {
            mesh.vertices
                .push([b.fine(0, c[0], n), b.fine(1, c[1], n), b.fine(2, c[2], n)]);
            mesh.vertices.len() as u32 - 1
        })
    };
    for face in block_faces(b) {
        let BlockFace {
            a, u, v, f, p, q, ..
        } = face;
        for s in 0..n {
            for t in 0..n {
                let corner = |ds: usize, dt: usize| {
                    let mut c = [0usize; 3];
                    c[a] = f * n;
                    c[u] = p * n + s + ds;
                    c[v] = q * n + t + dt;
                    c
                };
                let quad = [
                    vertex(&mut mesh, corner(0, 0)),
                    vertex(&mut mesh, corner(1, 0)),
                    vertex(&mut mesh, corner(1, 1)),
                    vertex(&mut mesh, corner(0, 1)),
                ];
                let tris = if (s + t) % 2 == 0 {
                    [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
                } else {
                    [[quad[0], quad[1], quad[3]], [quad[1], quad[2], quad[3]]]
                };
                for mut tri in tris {
                    if !face.positive {
                        tri.swap(1, 2);
                    }
                    mesh.triangles.push(tri);
                    mesh.triangle_cells.push(face.cells);
                }
            }
        }
    }
    mesh
}

/// The label image of the blocks on a grid of `shape` voxels of size `voxel` (µm),
/// 16-bit when the labels fit.
pub fn block_image(b: &Blocks, shape: [usize; 3], voxel: f64) -> LabelVolume {
    let tables: Vec<Vec<isize>> = (0..3)
        .map(|a| {
            (0..shape[a])
                .map(|i| b.block_of(a, i as f64 * voxel))
                .collect()
        })
        .collect();
    let label = |i: usize, j: usize, k: usize| {
        let blk = [tables[0][i], tables[1][j], tables[2][k]];
        if blk.iter().any(|&x| x < 0) {
            b.exterior
        } else {
            b.label(blk)
        }
    };
    let n = shape[0] * shape[1] * shape[2];
    let max = b
        .labels
        .iter()
        .copied()
        .chain([b.exterior])
        .max()
        .unwrap_or(0);
    let data = if max <= u16::MAX as u32 {
        let mut v = Vec::with_capacity(n);
        for k in 0..shape[2] {
            for j in 0..shape[1] {
                v.extend((0..shape[0]).map(|i| label(i, j, k) as u16));
            }
        }
        LabelData::U16(v)
    } else {
        let mut v = Vec::with_capacity(n);
        for k in 0..shape[2] {
            for j in 0..shape[1] {
                v.extend((0..shape[0]).map(|i| label(i, j, k)));
            }
        }
        LabelData::U32(v)
    };
    LabelVolume::new(shape, [voxel; 3], b.exterior, data).expect("valid volume")
}

/// Per-label voxel counts and volumes of an image (barycenters are not needed here).
pub fn image_cells(image: &LabelVolume) -> Vec<CellStats> {
    let mut counts: HashMap<u32, u64> = HashMap::new();
    let mut dense = vec![0u64; 1 << 16];
    match image.data() {
        LabelData::U8(v) => v.iter().for_each(|&l| dense[l as usize] += 1),
        LabelData::U16(v) => v.iter().for_each(|&l| dense[l as usize] += 1),
        LabelData::U32(v) => v.iter().for_each(|&l| *counts.entry(l).or_default() += 1),
    }
    for (l, &n) in dense.iter().enumerate().filter(|(_, n)| **n > 0) {
        counts.insert(l as u32, n);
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
pub fn lattice_corners(b: &Blocks, offset: [f64; 3]) -> Vec<Corner> {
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
