//! Test meshes built from tiny label grids: every unit voxel face between two different
//! labels (the outside of the grid is the exterior) becomes two triangles oriented by the
//! TissueMesh convention. Independent of the library's own mesh code.

#![allow(dead_code)] // each test file uses a different subset

use dracostem::mesh::TissueMesh;
use std::collections::HashMap;

/// Exterior label of the generated meshes.
pub const EXTERIOR: u32 = 1;

/// `labels[z][y][x]`; voxel (x, y, z) spans [x, x+1] × [y, y+1] × [z, z+1] (µm, scaled).
pub fn voxel_mesh(labels: &[Vec<Vec<u32>>], scale: f64) -> TissueMesh {
    let nz = labels.len() as i64;
    let ny = labels[0].len() as i64;
    let nx = labels[0][0].len() as i64;
    let at = |x: i64, y: i64, z: i64| -> u32 {
        if x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz {
            EXTERIOR
        } else {
            labels[z as usize][y as usize][x as usize]
        }
    };
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut mesh = TissueMesh {
        exterior: EXTERIOR,
        ..TissueMesh::default()
    };
    let mut vertex = |mesh: &mut TissueMesh, p: [i64; 3]| -> u32 {
        *index.entry(p).or_insert_with(|| {
            mesh.vertices.push([
                p[0] as f64 * scale,
                p[1] as f64 * scale,
                p[2] as f64 * scale,
            ]);
            mesh.vertices.len() as u32 - 1
        })
    };
    for axis in 0..3usize {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for z in 0..=nz {
            for y in 0..=ny {
                for x in 0..=nx {
                    let c = [x, y, z];
                    // The face at the low side of voxel c along `axis`.
                    let mut lower = c;
                    lower[axis] -= 1;
                    let (a, b) = (at(lower[0], lower[1], lower[2]), at(c[0], c[1], c[2]));
                    if a == b || (c[u] >= [nx, ny, nz][u]) || (c[v] >= [nx, ny, nz][v]) {
                        continue;
                    }
                    // Square corners counter-clockwise around +axis.
                    let mut q = [c; 4];
                    q[1][u] += 1;
                    q[2][u] += 1;
                    q[2][v] += 1;
                    q[3][v] += 1;
                    let ids = q.map(|p| vertex(&mut mesh, p));
                    // Normal +axis points from `a` (lower) into `b`.
                    let (cells, tris) = if a == EXTERIOR {
                        ([b, a], [[ids[0], ids[2], ids[1]], [ids[0], ids[3], ids[2]]])
                    } else {
                        ([a, b], [[ids[0], ids[1], ids[2]], [ids[0], ids[2], ids[3]]])
                    };
                    for t in tris {
                        mesh.triangles.push(t);
                        mesh.triangle_cells.push(cells);
                    }
                }
            }
        }
    }
    mesh
}

/// Two unit cubes (cells 2 and 3) side by side along x.
pub fn two_cubes() -> TissueMesh {
    voxel_mesh(&[vec![vec![2, 3]]], 1.0)
}

/// Four cubes 2, 3, 4, 5 in a 2 × 2 × 1 block: a 4-cell junction along the central
/// vertical edge, 3-label junctions on the top and bottom and on the sides.
pub fn four_cubes() -> TissueMesh {
    voxel_mesh(&[vec![vec![2, 3], vec![4, 5]]], 2.5)
}

/// A 3 × 2 × 2 block of six cells with an elongated cell 2 (two voxels) and cell 7 inside
/// nothing (all cells touch the exterior).
pub fn six_cells() -> TissueMesh {
    voxel_mesh(
        &[
            vec![vec![2, 2, 3], vec![4, 5, 3]],
            vec![vec![6, 7, 8], vec![6, 9, 8]],
        ],
        1.5,
    )
}

/// Signed volume of each group of outward triangles (for independent checks).
pub fn signed_volume(points: &[[f64; 3]], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| points[v as usize]);
            (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
                / 6.0
        })
        .sum()
}
