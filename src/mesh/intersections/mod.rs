//! Self-intersections of a tissue mesh: pairs of triangles whose interiors intersect, found
//! with a uniform grid of triangle bounding boxes and decided with exact orientation
//! predicates.
//!
//! A mesh can pass every topological invariant (`mesh::invariants`) and still not be
//! embedded: cells that interpenetrate where dual vertices were moved. FEM meshers
//! (TetGen, Gmsh) refuse intersecting facets, so this is the embedding check that goes with
//! the invariants. What counts as an intersection of two triangles ([`triangles_intersect`]),
//! by the number of vertices they share:
//! - none: an edge of one crosses the other (the segment's ends strictly on both sides of
//!   the triangle's plane and the crossing point in the closed triangle), or the two are
//!   coplanar and their interiors overlap;
//! - one: the edge of one opposite the shared vertex crosses the other, or the two are
//!   coplanar and their interiors overlap (a fold around the shared vertex);
//! - two (a common edge): the two are coplanar and on the same side of the common edge (a
//!   fold onto each other);
//! - three: the same triangle twice.
//!
//! Touching without crossing (a vertex or an edge lying in the other triangle's plane with
//! the rest on one side) is not counted. All decisions are exact (Shewchuk's predicates on
//! the stored coordinates). The results are sorted, so they do not depend on the thread
//! count.
//!
//! [`crossing_triangle_pairs`] checks a whole mesh; [`crossings_involving`] checks a few
//! triangles against all the others (the local check behind every move of STEM).

mod near_pairs;

pub use near_pairs::{NearPairs, triangle_boxes, update_boxes};

use crate::complex::orient3d;
use crate::geometry::predicates::orient2d;
use crate::geometry::vec::Vec3;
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

/// Whether two triangles without a common vertex properly cross: an edge of one crosses
/// the other (coplanar overlaps are not seen here: see [`triangles_intersect`]).
pub fn triangles_cross(t: [Vec3; 3], u: [Vec3; 3]) -> bool {
    let edges = |x: [Vec3; 3]| [(x[0], x[1]), (x[1], x[2]), (x[2], x[0])];
    edges(t)
        .into_iter()
        .any(|(p, q)| segment_crosses_triangle(p, q, u))
        || edges(u)
            .into_iter()
            .any(|(p, q)| segment_crosses_triangle(p, q, t))
}

/// Whether the interiors of two triangles intersect, given their vertex indices (shared
/// indices are shared vertices) and positions; see the module documentation for what
/// counts.
pub fn triangles_intersect(tv: [u32; 3], t: [Vec3; 3], uv: [u32; 3], u: [Vec3; 3]) -> bool {
    let (t_shared, u_shared) = (tv.map(|v| uv.contains(&v)), uv.map(|v| tv.contains(&v)));
    if one_side(t, u, u_shared) || one_side(u, t, t_shared) {
        return false;
    }
    let shared = t_shared.iter().filter(|&&s| s).count();
    match shared {
        0 => triangles_cross(t, u) || coplanar_overlap(t, u),
        1 => {
            let opposite = |v: [u32; 3], x: [Vec3; 3], other: [u32; 3]| {
                let k = (0..3).find(|&k| other.contains(&v[k])).unwrap_or(0);
                (x[(k + 1) % 3], x[(k + 2) % 3])
            };
            let (p, q) = opposite(tv, t, uv);
            let (r, s) = opposite(uv, u, tv);
            segment_crosses_triangle(p, q, u)
                || segment_crosses_triangle(r, s, t)
                || coplanar_overlap(t, u)
        }
        2 => {
            // Common edge: intersecting only when folded flat onto each other.
            let apex_u = (0..3).find(|&k| !tv.contains(&uv[k])).unwrap_or(0);
            orient3d(t[0], t[1], t[2], u[apex_u]) == 0.0 && coplanar_overlap(t, u)
        }
        _ => true,
    }
}

/// A floating-point certificate that the two triangles do not intersect: the vertices of
/// `u` that are not vertices of `t` (`shared[k]`: `u[k]` is one) lie strictly on one side
/// of the plane of `t`, by a margin far above the rounding error of the computation
/// (relative 1e-10, where the error is below 1e-14), so that `u` meets that plane at most
/// in shared vertices.
/// `false` means "not certain", never "intersecting": the exact tests decide then.
fn one_side(t: [Vec3; 3], u: [Vec3; 3], shared: [bool; 3]) -> bool {
    let e1 = [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]];
    let e2 = [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]];
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    let l1 = e1[0].abs() + e1[1].abs() + e1[2].abs();
    let l2 = e2[0].abs() + e2[1].abs() + e2[2].abs();
    let mut side = 0.0f64;
    for k in 0..3 {
        if shared[k] {
            continue;
        }
        let d = [u[k][0] - t[0][0], u[k][1] - t[0][1], u[k][2] - t[0][2]];
        let h = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
        let bound = 1e-10 * l1 * l2 * (d[0].abs() + d[1].abs() + d[2].abs());
        // (NaN fails `h.abs() > bound`, as it must.)
        let certain = h.abs() > bound;
        if !certain || (side != 0.0 && (h > 0.0) != (side > 0.0)) {
            return false;
        }
        side = h;
    }
    side != 0.0
}

/// Whether `u` lies in the plane of `t` (exactly) and their interiors overlap: an edge of
/// one properly crosses an edge of the other, or a vertex or the centroid of one lies
/// strictly inside the other. Decided in the coordinate plane most parallel to `t`, where
/// the orientations of coplanar points are those of the 3D plane.
fn coplanar_overlap(t: [Vec3; 3], u: [Vec3; 3]) -> bool {
    // A vertex of `u` at a vertex of `t` lies in its plane: no predicate to evaluate
    // (a degenerate one costs the most, in exact arithmetic).
    if u.iter()
        .any(|&p| !t.contains(&p) && orient3d(t[0], t[1], t[2], p) != 0.0)
    {
        return false;
    }
    let n = crate::geometry::vec::triangle_cross(t[0], t[1], t[2]);
    let drop = (0..3)
        .max_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
        .unwrap_or(2);
    if n[drop] == 0.0 {
        return false; // degenerate triangle: no interior
    }
    let flat = |p: Vec3| match drop {
        0 => [p[1], p[2], 0.0],
        1 => [p[2], p[0], 0.0],
        _ => [p[0], p[1], 0.0],
    };
    let (t2, u2) = (t.map(flat), u.map(flat));
    let proper = |a: Vec3, b: Vec3, c: Vec3, d: Vec3| {
        let (s1, s2) = (orient2d(a, b, c), orient2d(a, b, d));
        let (s3, s4) = (orient2d(c, d, a), orient2d(c, d, b));
        s1 * s2 < 0.0 && s3 * s4 < 0.0
    };
    for i in 0..3 {
        for j in 0..3 {
            if proper(t2[i], t2[(i + 1) % 3], u2[j], u2[(j + 1) % 3]) {
                return true;
            }
        }
    }
    let centroid = |x: [Vec3; 3]| [0, 1, 2].map(|a| (x[0][a] + x[1][a] + x[2][a]) / 3.0);
    let inside = |x: [Vec3; 3], p: Vec3| {
        let s = [
            orient2d(x[0], x[1], p),
            orient2d(x[1], x[2], p),
            orient2d(x[2], x[0], p),
        ];
        s.iter().all(|&v| v > 0.0) || s.iter().all(|&v| v < 0.0)
    };
    u2.iter()
        .chain([centroid(u2)].iter())
        .any(|&p| inside(t2, p))
        || t2
            .iter()
            .chain([centroid(t2)].iter())
            .any(|&p| inside(u2, p))
}

/// A uniform grid over a bounding box with cells about the mean edge length.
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
        // The mean of the triangles' longest box sides (robust to degenerate edges).
        let sides: f64 = mesh
            .triangles
            .iter()
            .map(|t| {
                let p = t.map(|v| mesh.vertices[v as usize]);
                (0..3)
                    .map(|a| {
                        let (l, h) = (
                            p[0][a].min(p[1][a]).min(p[2][a]),
                            p[0][a].max(p[1][a]).max(p[2][a]),
                        );
                        h - l
                    })
                    .fold(0.0, f64::max)
            })
            .sum();
        let n = mesh.triangles.len().max(1) as f64;
        let mean = sides / n;
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        // At least the mean box side, and at most 4·∛n cells along the longest axis (so
        // at most 64·n cells in all, whatever the triangles: a mesh of zero-length edges
        // or one huge triangle among tiny ones does not explode the grid).
        let cell = mean.max(extent / (4.0 * n.cbrt())).max(f64::MIN_POSITIVE);
        let dims = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / cell) as usize + 1);
        Some(Grid {
            origin: lo,
            cell,
            dims,
        })
    }

    /// A grid over `boxes` (not empty) with cells the mean of their longest sides, bounded
    /// as in [`Grid::of`].
    fn of_boxes(boxes: &[[Vec3; 2]]) -> Option<Grid> {
        let all = boxes.iter().copied().reduce(union_box)?;
        let n = boxes.len() as f64;
        let side = |b: &[Vec3; 2]| (0..3).map(|a| b[1][a] - b[0][a]).fold(0.0, f64::max);
        let mean = boxes.iter().map(side).sum::<f64>() / n;
        let cell = mean
            .max(side(&all) / (4.0 * n.cbrt()))
            .max(f64::MIN_POSITIVE);
        let dims = [0, 1, 2].map(|a| ((all[1][a] - all[0][a]) / cell) as usize + 1);
        Some(Grid {
            origin: all[0],
            cell,
            dims,
        })
    }

    /// The cell index along axis `a` of coordinate `x` (clamped to the grid).
    fn index(&self, x: f64, a: usize) -> usize {
        (((x - self.origin[a]) / self.cell).max(0.0) as usize).min(self.dims[a] - 1)
    }

    /// The key of the grid cell holding point `p` (clamped to the grid).
    fn key_of(&self, p: Vec3) -> u64 {
        let [i, j, k] = [0, 1, 2].map(|a| self.index(p[a], a));
        (i + self.dims[0] * (j + self.dims[1] * k)) as u64
    }

    /// Whether the pair of boxes `a`, `b` is decided in cell `key`: they overlap, and the
    /// low corner of their intersection lies in that cell (so that a pair met in several
    /// cells is decided once).
    fn decides_pair(&self, key: u64, a: [Vec3; 2], b: [Vec3; 2]) -> bool {
        boxes_overlap(a, b) && self.key_of([0, 1, 2].map(|k| a[0][k].max(b[0][k]))) == key
    }

    /// Keys of the grid cells overlapped by the box `[lo, hi]`.
    fn cells_of(&self, [lo, hi]: [Vec3; 2]) -> impl Iterator<Item = u64> + '_ {
        let range = |a: usize| self.index(lo[a], a)..=self.index(hi[a], a);
        let (ri, rj, rk) = (range(0), range(1), range(2));
        rk.flat_map(move |k| {
            let ri = ri.clone();
            rj.clone().flat_map(move |j| {
                ri.clone()
                    .map(move |i| (i + self.dims[0] * (j + self.dims[1] * k)) as u64)
            })
        })
    }
}

/// The triangles of a mesh bucketed by the cells of a uniform grid, at their current
/// positions: the spatial index of the whole-mesh and the local checks.
pub struct TriangleIndex {
    grid: Grid,
    boxes: Vec<[Vec3; 2]>,
    keyed: Vec<(u64, u32)>,
}

impl TriangleIndex {
    /// The index of the triangles of `mesh` at their current positions (None for a mesh
    /// without vertices).
    pub fn new(mesh: &TissueMesh) -> Option<TriangleIndex> {
        let grid = Grid::of(mesh)?;
        let boxes = triangle_boxes(mesh);
        let mut keyed: Vec<(u64, u32)> = (0..mesh.triangles.len() as u32)
            .into_par_iter()
            .flat_map_iter(|t| grid.cells_of(boxes[t as usize]).map(move |k| (k, t)))
            .collect();
        keyed.par_sort_unstable();
        Some(TriangleIndex { grid, boxes, keyed })
    }

    /// Whether triangles `t` and `u` of `mesh` (at its current positions, within the
    /// indexed boxes) intersect, tested only in the grid cell `key` holding the low corner
    /// of the intersection of their boxes, so that a pair met in several cells is decided
    /// once.
    fn pair_intersects(&self, mesh: &TissueMesh, key: u64, t: u32, u: u32) -> bool {
        let (a, b) = (self.boxes[t as usize], self.boxes[u as usize]);
        self.grid.decides_pair(key, a, b) && mesh_triangles_intersect(mesh, t, u)
    }

    /// The triangles in grid cell `key`.
    fn bucket(&self, key: u64) -> &[(u64, u32)] {
        sorted_bucket(&self.keyed, key)
    }

    /// Every intersecting pair (t, u), t < u, of `mesh` (the mesh indexed, its vertices
    /// anywhere within the indexed boxes), sorted.
    pub fn all_crossings(&self, mesh: &TissueMesh) -> Vec<[u32; 2]> {
        self.bucket_crossings(mesh, None)
    }

    /// The intersecting pairs found by enumerating the pairs of every grid cell (each pair
    /// decided once, in the cell of its boxes' low corner), restricted to the pairs with a
    /// marked triangle when `marked` is given; sorted.
    fn bucket_crossings(&self, mesh: &TissueMesh, marked: Option<&[bool]>) -> Vec<[u32; 2]> {
        let groups: Vec<&[(u64, u32)]> = self
            .keyed
            .chunk_by(|x, y| x.0 == y.0)
            .filter(|b| b.len() > 1)
            .collect();
        let wanted = |t: u32, u: u32| marked.is_none_or(|m| m[t as usize] || m[u as usize]);
        let mut pairs: Vec<[u32; 2]> = groups
            .par_iter()
            .flat_map_iter(|bucket| {
                let mut found = Vec::new();
                for (i, &(key, t)) in bucket.iter().enumerate() {
                    for &(_, u) in &bucket[i + 1..] {
                        if wanted(t, u) && self.pair_intersects(mesh, key, t, u) {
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

    /// The intersecting pairs (t, u), t < u, of `mesh` where t or u is one of `triangles`,
    /// sorted (same conditions as [`TriangleIndex::all_crossings`]).
    pub fn crossings_involving(&self, mesh: &TissueMesh, triangles: &[u32]) -> Vec<[u32; 2]> {
        // Many triangles: one enumeration of the grid cells beats a search per triangle.
        if 4 * triangles.len() > mesh.triangles.len() {
            let mut marked = vec![false; mesh.triangles.len()];
            for &t in triangles {
                marked[t as usize] = true;
            }
            return self.bucket_crossings(mesh, Some(&marked));
        }
        let mut pairs: Vec<[u32; 2]> = triangles
            .par_iter()
            .flat_map_iter(|&t| {
                let mut found = Vec::new();
                for key in self.grid.cells_of(self.boxes[t as usize]) {
                    for &(_, u) in self.bucket(key) {
                        if u != t && self.pair_intersects(mesh, key, t, u) {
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
}

/// The pairs (t, u), t < u, of triangles of `mesh` whose interiors intersect (see the
/// module documentation), sorted.
pub fn crossing_triangle_pairs(mesh: &TissueMesh) -> Vec<[u32; 2]> {
    TriangleIndex::new(mesh).map_or_else(Vec::new, |index| index.all_crossings(mesh))
}

/// Largest grid of the local check indexed by a dense table of cell starts (1 MB).
const DENSE_CELLS: usize = 1 << 18;

/// The pairs (t, u), t < u, of intersecting triangles of `mesh` where t or u is one of
/// `triangles`, sorted: the local check of a change that touched only these triangles.
/// For a few triangles (at most a quarter of the mesh) the grid indexes only them and every
/// triangle of the mesh is looked up in it — one pass over the mesh, no index of it to
/// build and sort; for more, one [`TriangleIndex`] of the whole mesh.
pub fn crossings_involving(mesh: &TissueMesh, triangles: &[u32]) -> Vec<[u32; 2]> {
    if triangles.is_empty() || mesh.vertices.is_empty() {
        return Vec::new();
    }
    if 4 * triangles.len() > mesh.triangles.len() {
        return TriangleIndex::new(mesh)
            .map_or_else(Vec::new, |index| index.crossings_involving(mesh, triangles));
    }
    let boxes: Vec<[Vec3; 2]> = triangles
        .iter()
        .map(|&t| bounding_box(mesh.triangle_points(t as usize)))
        .collect();
    let all = boxes.iter().copied().reduce(union_box).expect("not empty");
    let extent = (0..3).map(|a| all[1][a] - all[0][a]).fold(0.0, f64::max);
    let largest = boxes
        .iter()
        .map(|b| (0..3).map(|a| b[1][a] - b[0][a]).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    // Cells the size of the largest box side, at most 1024 along an axis.
    let cell = largest.max(extent / 1024.0).max(f64::MIN_POSITIVE);
    let grid = Grid {
        origin: all[0],
        cell,
        dims: [0, 1, 2].map(|a| ((all[1][a] - all[0][a]) / cell) as usize + 1),
    };
    let mut keyed: Vec<(u64, u32)> = (0..triangles.len() as u32)
        .flat_map(|i| grid.cells_of(boxes[i as usize]).map(move |k| (k, i)))
        .collect();
    keyed.sort_unstable();
    // Most lookups land in empty cells: a dense table of cell starts finds them in O(1)
    // when the grid is small enough, else a binary search.
    let cells = grid.dims.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    let dense: Option<Vec<u32>> = cells.filter(|&n| n <= DENSE_CELLS).map(|n| {
        let mut starts = vec![0u32; n + 1];
        for &(k, _) in &keyed {
            starts[k as usize + 1] += 1;
        }
        for c in 0..n {
            starts[c + 1] += starts[c];
        }
        starts
    });
    let bucket = |key: u64| match &dense {
        Some(starts) => &keyed[starts[key as usize] as usize..starts[key as usize + 1] as usize],
        None => sorted_bucket(&keyed, key),
    };
    let mut pairs: Vec<[u32; 2]> = (0..mesh.triangles.len() as u32)
        .into_par_iter()
        .flat_map_iter(|u| {
            let mut found = Vec::new();
            let bu = bounding_box(mesh.triangle_points(u as usize));
            if boxes_overlap(bu, all) {
                for key in grid.cells_of(bu) {
                    for &(_, i) in bucket(key) {
                        let (t, bt) = (triangles[i as usize], boxes[i as usize]);
                        if t != u
                            && grid.decides_pair(key, bt, bu)
                            && mesh_triangles_intersect(mesh, t, u)
                        {
                            found.push([t.min(u), t.max(u)]);
                        }
                    }
                }
            }
            found
        })
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// The entries of sorted `keyed` with key `key`.
fn sorted_bucket(keyed: &[(u64, u32)], key: u64) -> &[(u64, u32)] {
    let start = keyed.partition_point(|x| x.0 < key);
    let end = start + keyed[start..].partition_point(|x| x.0 == key);
    &keyed[start..end]
}

/// [`triangles_intersect`] of triangles `t` and `u` of `mesh`.
fn mesh_triangles_intersect(mesh: &TissueMesh, t: u32, u: u32) -> bool {
    triangles_intersect(
        mesh.triangles[t as usize],
        mesh.triangle_points(t as usize),
        mesh.triangles[u as usize],
        mesh.triangle_points(u as usize),
    )
}

/// The smallest box containing boxes `a` and `b`.
fn union_box(a: [Vec3; 2], b: [Vec3; 2]) -> [Vec3; 2] {
    [
        [0, 1, 2].map(|k| a[0][k].min(b[0][k])),
        [0, 1, 2].map(|k| a[1][k].max(b[1][k])),
    ]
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

    #[test]
    fn coplanar_overlaps_are_intersections_and_coplanar_neighbours_are_not() {
        let o = [0.0, 0.0, 0.0];
        let t = [o, [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        // Overlapping in the same plane, no common vertex.
        let u = [[0.5, 0.5, 0.0], [3.0, 0.5, 0.0], [0.5, 3.0, 0.0]];
        assert!(triangles_intersect([0, 1, 2], t, [3, 4, 5], u));
        // One inside the other.
        let inner = [[0.2, 0.2, 0.0], [0.6, 0.2, 0.0], [0.2, 0.6, 0.0]];
        assert!(triangles_intersect([0, 1, 2], t, [3, 4, 5], inner));
        // Side by side in the plane, touching along an edge line: no overlap.
        let beside = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [2.0, 2.0, 0.0]];
        assert!(!triangles_intersect([0, 1, 2], t, [3, 4, 5], beside));
        // The same, sharing the edge: a flat wall, no intersection.
        assert!(!triangles_intersect([0, 1, 2], t, [1, 2, 6], beside));
        // Sharing the edge and folded onto the first: an intersection.
        let folded = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.5, 0.5, 0.0]];
        assert!(triangles_intersect([0, 1, 2], t, [1, 2, 6], folded));
        // Sharing the edge, bent out of the plane: no intersection.
        let bent = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.5, 0.5, 0.1]];
        assert!(!triangles_intersect([0, 1, 2], t, [1, 2, 6], bent));
    }

    #[test]
    fn triangles_sharing_a_vertex_can_cross() {
        let o = [0.0, 0.0, 0.0];
        let t = [o, [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        // Shares o; its far edge pierces t.
        let piercing = [o, [1.0, 0.5, -1.0], [0.5, 1.0, 1.0]];
        assert!(triangles_intersect([0, 1, 2], t, [0, 3, 4], piercing));
        // The same triangle without the shared index: the old test missed nothing here,
        // but a fan around o turned over onto t in its plane was missed.
        let flat_fold = [o, [1.0, 0.2, 0.0], [0.2, 1.0, 0.0]];
        assert!(triangles_intersect([0, 1, 2], t, [0, 3, 4], flat_fold));
        // Shares o and stands outside t: touching at o only.
        let outside = [o, [-1.0, 0.0, 1.0], [0.0, -1.0, 1.0]];
        assert!(!triangles_intersect([0, 1, 2], t, [0, 3, 4], outside));
        // Same triangle twice.
        assert!(triangles_intersect([0, 1, 2], t, [2, 0, 1], t));
    }

    #[test]
    fn a_fan_folded_in_its_plane_is_found_by_both_checks() {
        // A flat square of 4 triangles around a centre; then the centre is moved outside
        // the square in its plane, so that triangles of the fan overlap.
        let mut m = mesh(
            vec![
                [0.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [2.0, 2.0, 0.0],
                [0.0, 2.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
            vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
        );
        assert!(crossing_triangle_pairs(&m).is_empty());
        m.vertices[4] = [3.0, 1.0, 0.0];
        let all = crossing_triangle_pairs(&m);
        assert!(!all.is_empty());
        let local = crossings_involving(&m, &[0, 1, 2, 3]);
        assert_eq!(local, all);
        // Only the pairs involving triangle 3.
        let with_3: Vec<[u32; 2]> = all.iter().copied().filter(|p| p.contains(&3)).collect();
        assert_eq!(crossings_involving(&m, &[3]), with_3);
    }

    #[test]
    fn local_check_agrees_with_the_full_check_on_a_tangled_sphere() {
        use crate::mesh::test_meshes::icosphere;
        let mut sphere = icosphere(2.0, [0.0; 3], 3, 2);
        for v in (0..sphere.vertices.len()).step_by(7) {
            sphere.vertices[v] = sphere.vertices[v].map(|x| -0.9 * x);
        }
        let all = crossing_triangle_pairs(&sphere);
        assert!(!all.is_empty());
        let every: Vec<u32> = (0..sphere.triangles.len() as u32).collect();
        assert_eq!(crossings_involving(&sphere, &every), all);
        let some: Vec<u32> = (0..sphere.triangles.len() as u32).step_by(5).collect();
        let expected: Vec<[u32; 2]> = all
            .iter()
            .copied()
            .filter(|p| some.contains(&p[0]) || some.contains(&p[1]))
            .collect();
        assert_eq!(crossings_involving(&sphere, &some), expected);
        // A few triangles (the grid of the touched triangles only), some of them far apart.
        let few: Vec<u32> = (0..sphere.triangles.len() as u32).step_by(97).collect();
        assert!(4 * few.len() <= sphere.triangles.len());
        let expected: Vec<[u32; 2]> = all
            .iter()
            .copied()
            .filter(|p| few.contains(&p[0]) || few.contains(&p[1]))
            .collect();
        assert!(!expected.is_empty());
        assert_eq!(crossings_involving(&sphere, &few), expected);
    }
}
