//! Self-intersections of a tissue mesh: pairs of triangles without a common vertex that
//! cross each other, found with a uniform grid of triangle bounding boxes and decided with
//! exact orientation predicates.
//!
//! A mesh can pass every topological invariant (`mesh::invariants`) and still not be
//! embedded: cells that interpenetrate where dual vertices were moved. FEM meshers
//! (TetGen, Gmsh) refuse intersecting facets, so this is the embedding check that goes with
//! the invariants. What counts: two triangles with no vertex in common such that an edge of
//! one crosses the other (the segment's ends strictly on both sides of the triangle's plane
//! and the crossing point in the closed triangle). Touching (an end on the plane), coplanar
//! overlaps and overlaps between triangles that share a vertex are not counted.
//! The result is sorted, so it does not depend on the thread count.

use crate::complex::orient3d;
use crate::geometry::vec::{Vec3, distance};
use crate::mesh::TissueMesh;
use rayon::prelude::*;

/// Whether segment pq crosses triangle abc (exact): p and q strictly on either side of
/// the triangle's plane, and the crossing point in the closed triangle (through an edge or
/// a vertex counts, so that symmetric configurations are not missed).
pub fn segment_crosses_triangle(p: Vec3, q: Vec3, [a, b, c]: [Vec3; 3]) -> bool {
    let sp = orient3d(a, b, c, p);
    let sq = orient3d(a, b, c, q);
    if sp == 0.0 || sq == 0.0 || (sp > 0.0) == (sq > 0.0) {
        return false;
    }
    let s = [
        orient3d(p, q, a, b),
        orient3d(p, q, b, c),
        orient3d(p, q, c, a),
    ];
    s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0)
}

/// Whether two triangles properly cross: an edge of one crosses the other.
pub fn triangles_cross(t: [Vec3; 3], u: [Vec3; 3]) -> bool {
    let edges = |x: [Vec3; 3]| [(x[0], x[1]), (x[1], x[2]), (x[2], x[0])];
    edges(t)
        .into_iter()
        .any(|(p, q)| segment_crosses_triangle(p, q, u))
        || edges(u)
            .into_iter()
            .any(|(p, q)| segment_crosses_triangle(p, q, t))
}

/// A uniform grid over the mesh's bounding box with cells about the mean edge length.
struct Grid {
    origin: Vec3,
    cell: f64,
    dims: [usize; 3],
}

impl Grid {
    fn of(mesh: &TissueMesh) -> Option<Grid> {
        let first = *mesh.vertices.first()?;
        let (mut lo, mut hi) = (first, first);
        for v in &mesh.vertices {
            for a in 0..3 {
                lo[a] = lo[a].min(v[a]);
                hi[a] = hi[a].max(v[a]);
            }
        }
        let edges: f64 = mesh
            .triangles
            .iter()
            .map(|t| distance(mesh.vertices[t[0] as usize], mesh.vertices[t[1] as usize]))
            .sum();
        let mean = edges / mesh.triangles.len().max(1) as f64;
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        // At least the mean edge, and at most ~2^21 cells along the longest axis.
        let cell = mean.max(extent / 2e6).max(f64::MIN_POSITIVE);
        let dims = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / cell) as usize + 1);
        Some(Grid {
            origin: lo,
            cell,
            dims,
        })
    }

    /// The cell index along axis `a` of coordinate `x`.
    fn index(&self, x: f64, a: usize) -> usize {
        (((x - self.origin[a]) / self.cell) as usize).min(self.dims[a] - 1)
    }

    /// Keys of the grid cells overlapped by the box `[lo, hi]`.
    fn cells_of(&self, [lo, hi]: [Vec3; 2]) -> Vec<u64> {
        let range = |a: usize| self.index(lo[a], a)..=self.index(hi[a], a);
        let mut keys = Vec::new();
        for k in range(2) {
            for j in range(1) {
                for i in range(0) {
                    keys.push((i + self.dims[0] * (j + self.dims[1] * k)) as u64);
                }
            }
        }
        keys
    }
}

/// The pairs (t, u), t < u, of triangles of `mesh` without a common vertex that properly
/// cross each other, sorted.
pub fn crossing_triangle_pairs(mesh: &TissueMesh) -> Vec<[u32; 2]> {
    let Some(grid) = Grid::of(mesh) else {
        return Vec::new();
    };
    let corners = |t: u32| mesh.triangles[t as usize].map(|v| mesh.vertices[v as usize]);
    let boxes: Vec<[Vec3; 2]> = (0..mesh.triangles.len() as u32)
        .into_par_iter()
        .map(|t| bounding_box(corners(t)))
        .collect();
    // (grid cell, triangle) for every cell a triangle's box overlaps, grouped by cell.
    let mut keyed: Vec<(u64, u32)> = (0..mesh.triangles.len() as u32)
        .into_par_iter()
        .flat_map_iter(|t| {
            grid.cells_of(boxes[t as usize])
                .into_iter()
                .map(move |k| (k, t))
        })
        .collect();
    keyed.par_sort_unstable();
    let buckets: Vec<&[(u64, u32)]> = keyed
        .chunk_by(|x, y| x.0 == y.0)
        .filter(|b| b.len() > 1)
        .collect();
    let mut pairs: Vec<[u32; 2]> = buckets
        .par_iter()
        .flat_map_iter(|bucket| {
            let mut found = Vec::new();
            for (i, &(_, t)) in bucket.iter().enumerate() {
                let tv = mesh.triangles[t as usize];
                for &(_, u) in &bucket[i + 1..] {
                    let uv = mesh.triangles[u as usize];
                    if !boxes_overlap(boxes[t as usize], boxes[u as usize])
                        || tv.iter().any(|v| uv.contains(v))
                    {
                        continue;
                    }
                    if triangles_cross(corners(t), corners(u)) {
                        found.push([t.min(u), t.max(u)]);
                    }
                }
            }
            found
        })
        .collect();
    pairs.par_sort_unstable();
    pairs.dedup();
    pairs
}

/// The axis-aligned bounding box [min, max] of a triangle.
fn bounding_box(t: [Vec3; 3]) -> [Vec3; 2] {
    let lo = [0, 1, 2].map(|a| t[0][a].min(t[1][a]).min(t[2][a]));
    let hi = [0, 1, 2].map(|a| t[0][a].max(t[1][a]).max(t[2][a]));
    [lo, hi]
}

/// Whether two closed boxes intersect.
fn boxes_overlap(a: [Vec3; 2], b: [Vec3; 2]) -> bool {
    (0..3).all(|k| a[0][k] <= b[1][k] && b[0][k] <= a[1][k])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> TissueMesh {
        let n = triangles.len();
        TissueMesh {
            vertices,
            triangles,
            triangle_cells: vec![[2, 1]; n],
            exterior: 1,
        }
    }

    #[test]
    fn a_segment_through_a_triangle_crosses_it_and_one_beside_it_does_not() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(segment_crosses_triangle(
            [0.2, 0.2, -1.0],
            [0.2, 0.2, 1.0],
            t
        ));
        assert!(!segment_crosses_triangle(
            [0.8, 0.8, -1.0],
            [0.8, 0.8, 1.0],
            t
        ));
        // Ending on the plane: touching, not crossing; through an edge: crossing.
        assert!(!segment_crosses_triangle(
            [0.2, 0.2, 0.0],
            [0.2, 0.2, 1.0],
            t
        ));
        assert!(segment_crosses_triangle(
            [0.5, 0.0, -1.0],
            [0.5, 0.0, 1.0],
            t
        ));
    }

    #[test]
    fn interlocked_triangles_are_found_once_and_disjoint_ones_not() {
        let vertices = vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            // Pierces the first triangle.
            [0.5, 0.5, -1.0],
            [0.5, 0.5, 1.0],
            [3.0, 3.0, 0.5],
            // Far away.
            [10.0, 10.0, 10.0],
            [11.0, 10.0, 10.0],
            [10.0, 11.0, 10.0],
        ];
        let m = mesh(vertices, vec![[0, 1, 2], [3, 4, 5], [6, 7, 8]]);
        assert_eq!(crossing_triangle_pairs(&m), vec![[0, 1]]);
    }

    #[test]
    fn overlapping_spheres_cross() {
        use crate::mesh::test_meshes::icosphere;
        let a = icosphere(2.0, [0.0; 3], 2, 2);
        let b = icosphere(2.0, [3.0, 0.0, 0.0], 2, 3);
        let mut m = a.clone();
        let offset = a.vertices.len() as u32;
        m.vertices.extend(&b.vertices);
        m.triangles
            .extend(b.triangles.iter().map(|t| t.map(|v| v + offset)));
        m.triangle_cells.extend(&b.triangle_cells);
        assert!(!crossing_triangle_pairs(&m).is_empty());
    }

    #[test]
    fn valid_surfaces_have_no_crossing_and_a_moved_vertex_makes_some() {
        use crate::mesh::test_meshes::{icosphere, two_cubes};
        assert!(crossing_triangle_pairs(&two_cubes()).is_empty());
        let mut sphere = icosphere(2.0, [0.0; 3], 2, 2);
        assert!(crossing_triangle_pairs(&sphere).is_empty());
        // Pull one vertex through the opposite side of the sphere.
        sphere.vertices[0] = sphere.vertices[0].map(|x| -2.0 * x);
        assert!(!crossing_triangle_pairs(&sphere).is_empty());
    }
}
