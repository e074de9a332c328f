//! The 1→4 triangle split (reference §4, `'split'`: `topomesh_triangle_split`): every
//! triangle is cut into four by the midpoints of its edges.
//!
//! Decisions:
//! - One new vertex per mesh edge, at the midpoint, shared by every triangle of that edge
//!   (a junction edge's midpoint is shared by its three or more walls), so the result is
//!   conforming and every cell stays closed.
//! - Vertex order: the input vertices first, at their indices (fixed vertices, image
//!   corners... keep their index and exact position), then one midpoint per edge in the
//!   ascending order of [`crate::mesh::Topology::edges`].
//! - Triangle `t` becomes triangles `4t .. 4t + 4`: the three corner triangles (at corners
//!   0, 1, 2 of `t`) then the middle one, all with `t`'s two labels and orientation.
//! - The midpoint `fl((a + b) / 2)` lies in the bounding box of its edge; in exact
//!   arithmetic the four children tile their parent, so no crossing can appear, and with
//!   rounding a new one needs two triangles closer than the rounding error of the midpoint:
//!   in practice triangles that touch without crossing (a vertex exactly in another
//!   triangle's plane, which the exact check does not count), whose children may then
//!   cross. [`split_triangles_checked`] verifies the result with the exact check of
//!   [`crate::mesh::intersections`] for callers who need the proof.

use rayon::prelude::*;

use crate::geometry::vec::Vec3;
use crate::mesh::TissueMesh;
use crate::mesh::intersections::{crossing_triangle_pairs, triangles_intersect};
use crate::{Error, ErrorKind, Result};

/// 1→4 midpoint subdivision of every triangle; one new vertex per edge, shared by all the
/// triangles of that edge (junction edges included); labels and orientation kept. See the
/// module documentation for the vertex and triangle order.
pub fn split_triangles(mesh: &TissueMesh) -> TissueMesh {
    let topo = mesh.topology();
    let n = mesh.vertices.len() as u32;
    let mut vertices = Vec::with_capacity(mesh.vertices.len() + topo.edges.len());
    vertices.extend_from_slice(&mesh.vertices);
    vertices.par_extend(topo.edges.par_iter().map(|&[a, b]| {
        let (p, q) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
        midpoint(p, q)
    }));
    let triangles: Vec<[u32; 3]> = mesh
        .triangles
        .par_iter()
        .zip(topo.triangle_edges.par_iter())
        .flat_map_iter(|(&[a, b, c], &[e0, e1, e2])| {
            // Edge k joins corner k to corner k + 1.
            let (m0, m1, m2) = (n + e0, n + e1, n + e2);
            [[a, m0, m2], [m0, b, m1], [m2, m1, c], [m0, m1, m2]]
        })
        .collect();
    let triangle_cells = mesh
        .triangle_cells
        .iter()
        .flat_map(|&pair| [pair; 4])
        .collect();
    TissueMesh {
        vertices,
        triangles,
        triangle_cells,
        exterior: mesh.exterior,
    }
}

/// [`split_triangles`] followed by the proof that no crossing pair was added: every
/// crossing pair of the result (exact check of [`crate::mesh::intersections`]) must be two
/// children of an input pair that already crosses. Returns an [`ErrorKind::Algorithm`]
/// error naming the first pair that breaks this (impossible in exact arithmetic; see the
/// module documentation). Costs a full crossing check of the result.
pub fn split_triangles_checked(mesh: &TissueMesh) -> Result<TissueMesh> {
    let out = split_triangles(mesh);
    for [t, u] in crossing_triangle_pairs(&out) {
        let (pt, pu) = (t as usize / 4, u as usize / 4);
        let parents_cross = pt != pu
            && triangles_intersect(
                mesh.triangles[pt],
                mesh.triangle_points(pt),
                mesh.triangles[pu],
                mesh.triangle_points(pu),
            );
        if !parents_cross {
            return Err(Error::new(
                ErrorKind::Algorithm,
                format!(
                    "1→4 split: children {t} and {u} of triangles {pt} and {pu} cross \
                     although their parents do not"
                ),
            ));
        }
    }
    Ok(out)
}

/// The midpoint of `p` and `q`, rounded; within the bounding box of the two.
pub(crate) fn midpoint(p: Vec3, q: Vec3) -> Vec3 {
    [0, 1, 2].map(|k| 0.5 * (p[k] + q[k]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::intersections::crossing_triangle_pairs;
    use crate::mesh::invariants::{check, signed_cell_volumes};
    use crate::mesh::test_meshes::{icosphere, two_cubes};
    use crate::quality::blocks::{Blocks, block_mesh};
    use std::collections::BTreeSet;

    fn walls(mesh: &TissueMesh) -> Vec<[u32; 2]> {
        mesh.topology().walls
    }

    #[test]
    fn counts_follow_euler_and_every_edge_gets_one_shared_midpoint() {
        let mesh = two_cubes();
        let topo = mesh.topology();
        let out = split_triangles(&mesh);
        check(&out).unwrap();
        assert_eq!(out.triangles.len(), 4 * mesh.triangles.len());
        assert_eq!(
            out.vertices.len(),
            mesh.vertices.len() + topo.edges.len(),
            "one vertex per edge"
        );
        let out_topo = out.topology();
        // Every input edge becomes two edges, and each triangle adds three inner edges.
        assert_eq!(
            out_topo.edges.len(),
            2 * topo.edges.len() + 3 * mesh.triangles.len()
        );
        // Input vertices keep their index and exact position.
        assert_eq!(&out.vertices[..mesh.vertices.len()], &mesh.vertices[..]);
        // Junction edges: each of the 4 junction edges of the shared square is split in 2,
        // whose midpoint is shared by its three triangles.
        assert_eq!(out_topo.junction_edges.len(), 2 * topo.junction_edges.len());
        for &e in &out_topo.junction_edges {
            assert_eq!(out_topo.edge_triangles.row(e as usize).len(), 3);
        }
    }

    #[test]
    fn labels_walls_cells_and_volumes_are_kept() {
        let blocks = Blocks::grid([3, 2, 2], 0.0, 2.0);
        for mesh in [two_cubes(), block_mesh(&blocks)] {
            let out = split_triangles(&mesh);
            check(&out).unwrap();
            assert_eq!(walls(&out), walls(&mesh));
            let (labels, volumes) = signed_cell_volumes(&mesh);
            let (out_labels, out_volumes) = signed_cell_volumes(&out);
            assert_eq!(labels, out_labels);
            for (v, w) in volumes.iter().zip(&out_volumes) {
                // Flat walls, midpoints exact on the dyadic lattice: the same volume.
                assert!((v - w).abs() <= 1e-12 * v.abs(), "{v} vs {w}");
            }
            for (t, pair) in mesh.triangle_cells.iter().enumerate() {
                assert!(
                    out.triangle_cells[4 * t..4 * t + 4]
                        .iter()
                        .all(|p| p == pair)
                );
            }
        }
    }

    #[test]
    fn children_keep_the_parent_normal_and_tile_its_area() {
        use crate::geometry::vec::{dot, triangle_area, triangle_cross};
        let mesh = icosphere(3.0, [0.5, -1.0, 2.0], 1, 4);
        let out = split_triangles(&mesh);
        for t in 0..mesh.triangles.len() {
            let [a, b, c] = mesh.triangle_points(t);
            let parent = triangle_cross(a, b, c);
            let mut area = 0.0;
            for k in 0..4 {
                let [p, q, r] = out.triangle_points(4 * t + k);
                assert!(dot(triangle_cross(p, q, r), parent) > 0.0);
                area += triangle_area(p, q, r);
            }
            let expected = triangle_area(a, b, c);
            assert!((area - expected).abs() <= 1e-12 * expected);
        }
        // The sphere's vertex set grows by its edge count (30 edges ×4 + 30 at level 1).
        let topo = mesh.topology();
        assert_eq!(out.vertices.len(), mesh.vertices.len() + topo.edges.len());
    }

    #[test]
    fn no_crossing_is_added_and_the_checked_split_agrees() {
        let sphere = icosphere(2.0, [0.0; 3], 2, 2);
        let out = split_triangles_checked(&sphere).unwrap();
        assert!(crossing_triangle_pairs(&out).is_empty());
        assert_eq!(out, split_triangles(&sphere));
        // A tangled input (vertices pulled through the sphere, jittered so that no vertex
        // lies exactly in another triangle's plane): the crossings of the output are
        // children of crossing parents.
        let mut tangled = icosphere(2.0, [0.0; 3], 2, 2);
        let mut rng = crate::rng::Rng::new(3);
        for v in (0..tangled.vertices.len()).step_by(9) {
            let s = rng.uniform(-0.85, -0.75);
            tangled.vertices[v] = tangled.vertices[v].map(|x| s * x + rng.uniform(-0.01, 0.01));
        }
        let parents: BTreeSet<[u32; 2]> = crossing_triangle_pairs(&tangled).into_iter().collect();
        assert!(!parents.is_empty());
        let out = split_triangles_checked(&tangled).unwrap();
        for [t, u] in crossing_triangle_pairs(&out) {
            assert!(parents.contains(&[t / 4, u / 4]), "{t} {u}");
        }
    }

    #[test]
    fn result_does_not_depend_on_the_thread_count() {
        let mesh = icosphere(1.0, [0.0; 3], 3, 2);
        let run = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| split_triangles(&mesh))
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one, two);
    }
}
