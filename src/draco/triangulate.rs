//! Triangulation of the dual interfaces into a [`TissueMesh`]: 'star' (a centre vertex at
//! the interface's star centre — the mean of the polygon vertices as the reference, or the
//! apex of a bent outer wall, see [`super::dual`] — one triangle per polygon edge) or
//! 'delaunay' (a constrained Delaunay triangulation with spade of the polygon projected on
//! its best-fit plane; interfaces whose projection is not a simple polygon fall back to the
//! star).
//!
//! Orientation: an interface's vertex cycle turns counter-clockwise about the normal from
//! its first cell into its second, so the triangles keep that order and
//! `triangle_cells = face_cells` (see [`TissueMesh`]).

use rayon::prelude::*;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::dual::{DualComplex, check_distinct_positions};
use crate::geometry::vec::{
    Vec3, add, centroid, cross, distance, dot, norm, normalize, scale, sub, triangle_area,
    triangle_cross,
};
use crate::mesh::TissueMesh;
use crate::mesh::invariants::signed_cell_volumes;
use crate::{Error, ErrorKind, Result};

/// How interfaces are triangulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InterfaceTriangulation {
    /// A centre vertex and one triangle per polygon edge (reference 'star').
    #[default]
    Star,
    /// Constrained Delaunay of the polygon in its best-fit plane, no added vertex.
    Delaunay,
}

/// Smallest triangle area (µm²) accepted in the output; below, the triangle counts as
/// degenerate.
pub const MIN_TRIANGLE_AREA: f64 = 1e-12;

/// Triangulates every interface of `dual`. Fails when a triangle would be degenerate or two
/// vertices coincide (never returns such a mesh).
///
/// With [`InterfaceTriangulation::Delaunay`], an interface falls back to the star (about
/// [`DualComplex::face_centres`]) when it is an apex-centred outer wall, when its
/// projection is not a simple polygon, when a Delaunay triangle is nearly flat (collinear
/// vertices, e.g. dual vertices on collinear image corners), and when a cell bounded by
/// it comes out inside out: a strongly non-planar polygon triangulated in its best-fit
/// plane can fold its cell, which the star (checked by the dualization) does not.
pub fn triangulate(dual: &DualComplex, method: InterfaceTriangulation) -> Result<TissueMesh> {
    let face_count = dual.complex.count(2);
    let mut star: Vec<bool> = (0..face_count)
        .map(|f| method == InterfaceTriangulation::Star || dual.apex_centred[f])
        .collect();
    loop {
        let (mesh, used_star) = build_mesh(dual, &star);
        let folded = faces_of_inverted_cells(dual, &mesh, &used_star);
        if folded.is_empty() {
            check_triangles(&mesh)?;
            check_distinct_positions(&mesh.vertices)?;
            return Ok(mesh);
        }
        for f in folded {
            star[f] = true;
        }
    }
}

/// The mesh with interface f star-triangulated where `star[f]`, else by constrained
/// Delaunay when that succeeds; also returns which interfaces ended up as stars. The
/// interfaces are triangulated in parallel, then appended in interface order.
fn build_mesh(dual: &DualComplex, star: &[bool]) -> (TissueMesh, Vec<bool>) {
    let planar: Vec<Option<Vec<[u32; 3]>>> = (0..star.len())
        .into_par_iter()
        .map(|f| {
            // The cycles hold dual vertices only, so the dual positions are the mesh's.
            (!star[f])
                .then(|| polygon_cdt(&dual.positions, &dual.face_cycle(f as u32)))
                .flatten()
        })
        .collect();
    let mut mesh = TissueMesh {
        vertices: dual.positions.clone(),
        triangles: Vec::new(),
        triangle_cells: Vec::new(),
        exterior: dual.exterior,
    };
    let mut used_star = star.to_vec();
    for (f, planar) in planar.into_iter().enumerate() {
        let cells = dual.face_cells[f];
        match planar {
            Some(triangles) => {
                for t in triangles {
                    mesh.triangles.push(t);
                    mesh.triangle_cells.push(cells);
                }
            }
            None => {
                used_star[f] = true;
                add_star(
                    &mut mesh,
                    &dual.face_cycle(f as u32),
                    cells,
                    dual.face_centres[f],
                );
            }
        }
    }
    (mesh, used_star)
}

/// The Delaunay-triangulated interfaces (not in `used_star`) of the cells of `mesh` with a
/// non-positive volume.
fn faces_of_inverted_cells(
    dual: &DualComplex,
    mesh: &TissueMesh,
    used_star: &[bool],
) -> Vec<usize> {
    let (labels, volumes) = signed_cell_volumes(mesh);
    let inverted = |c: u32| labels.binary_search(&c).is_ok_and(|i| volumes[i] <= 0.0);
    (0..used_star.len())
        .filter(|&f| !used_star[f] && dual.face_cells[f].iter().any(|&c| inverted(c)))
        .collect()
}

/// Appends the star triangulation of polygon `cycle` about a new vertex at `centre`, every
/// triangle between `cells`.
pub(crate) fn add_star(mesh: &mut TissueMesh, cycle: &[u32], cells: [u32; 2], centre: Vec3) {
    let c = mesh.vertices.len() as u32;
    mesh.vertices.push(centre);
    for k in 0..cycle.len() {
        mesh.triangles
            .push([c, cycle[k], cycle[(k + 1) % cycle.len()]]);
        mesh.triangle_cells.push(cells);
    }
}

fn check_triangles(mesh: &TissueMesh) -> Result<()> {
    let area = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
        triangle_area(a, b, c)
    };
    // The first degenerate triangle, found in parallel.
    match mesh
        .triangles
        .par_iter()
        .position_first(|t| area(t) < MIN_TRIANGLE_AREA)
    {
        None => Ok(()),
        Some(i) => {
            let t = mesh.triangles[i];
            Err(Error::new(
                ErrorKind::Algorithm,
                format!(
                    "triangle {i} {t:?} of cells {:?} is degenerate: {:?}",
                    mesh.triangle_cells[i],
                    t.map(|v| mesh.vertices[v as usize])
                ),
            ))
        }
    }
}

/// Newell's normal of a closed polygon (robust for non-planar and non-convex polygons).
fn newell_normal(points: &[Vec3]) -> Vec3 {
    let mut n = [0.0; 3];
    for k in 0..points.len() {
        let (p, q) = (points[k], points[(k + 1) % points.len()]);
        n = add(n, cross(p, q));
    }
    normalize(n)
}

/// An orthonormal basis (u, v) of the plane orthogonal to unit `n` with u × v = n, built
/// from the axis least aligned with n (never degenerate).
fn plane_basis(n: Vec3) -> (Vec3, Vec3) {
    let axis = (0..3)
        .min_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap_or(0);
    let mut e = [0.0; 3];
    e[axis] = 1.0;
    let u = normalize(sub(e, scale(n, dot(e, n))));
    (u, cross(n, u))
}

/// Constrained Delaunay triangles of the polygon `cycle`, oriented like the cycle, or
/// `None` when its projection is not a simple counter-clockwise polygon.
fn polygon_cdt(vertices: &[Vec3], cycle: &[u32]) -> Option<Vec<[u32; 3]>> {
    let points: Vec<Vec3> = cycle.iter().map(|&v| vertices[v as usize]).collect();
    let n = newell_normal(&points);
    if norm(n) == 0.0 {
        return None;
    }
    let (u, v) = plane_basis(n);
    let origin = centroid(points.iter().copied());
    let flat: Vec<Point2<f64>> = points
        .iter()
        .map(|&p| {
            let d = sub(p, origin);
            Point2::new(dot(d, u), dot(d, v))
        })
        .collect();
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut handles = Vec::with_capacity(flat.len());
    for &p in &flat {
        handles.push(cdt.insert(p).ok()?);
    }
    if cdt.num_vertices() != flat.len() {
        return None;
    }
    for k in 0..handles.len() {
        let (a, b) = (handles[k], handles[(k + 1) % handles.len()]);
        if !cdt.can_add_constraint(a, b) {
            return None;
        }
        cdt.add_constraint(a, b);
    }
    let index_of = |h: spade::handles::FixedVertexHandle| handles.iter().position(|&x| x == h);
    let mut triangles = Vec::new();
    for face in cdt.inner_faces() {
        let vs = face.vertices().map(|h| h.fix());
        let ids: Vec<usize> = vs.iter().filter_map(|&h| index_of(h)).collect();
        if ids.len() != 3 {
            return None;
        }
        let c = face.center();
        if !inside_polygon(&flat, c) {
            continue;
        }
        // spade faces are counter-clockwise in (u, v), i.e. about n: the cycle's orientation.
        let triangle = [cycle[ids[0]], cycle[ids[1]], cycle[ids[2]]];
        if is_nearly_flat(triangle.map(|v| vertices[v as usize])) {
            return None;
        }
        triangles.push(triangle);
    }
    (triangles.len() == cycle.len() - 2).then_some(triangles)
}

/// Whether 2·area ≤ 1e-10·(longest edge)² (the dualization's degeneracy threshold).
fn is_nearly_flat([a, b, c]: [Vec3; 3]) -> bool {
    let longest = [distance(a, b), distance(b, c), distance(c, a)]
        .into_iter()
        .fold(0.0, f64::max);
    norm(triangle_cross(a, b, c)) <= 1e-10 * longest * longest
}

/// Even-odd point-in-polygon test in 2D.
fn inside_polygon(polygon: &[Point2<f64>], p: Point2<f64>) -> bool {
    let mut inside = false;
    for k in 0..polygon.len() {
        let (a, b) = (polygon[k], polygon[(k + 1) % polygon.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
            inside = !inside;
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_basis_is_orthonormal_for_axis_normals() {
        for n in [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, -1.0],
            normalize([1.0, 1.0, 1.0]),
        ] {
            let (u, v) = plane_basis(n);
            assert!((norm(u) - 1.0).abs() < 1e-12 && (norm(v) - 1.0).abs() < 1e-12);
            assert!(dot(u, n).abs() < 1e-12 && dot(v, n).abs() < 1e-12 && dot(u, v).abs() < 1e-12);
            let w = cross(u, v);
            assert!((dot(w, n) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn cdt_of_a_concave_polygon_keeps_its_orientation() {
        // An L-shaped hexagon in the plane x = 1 (normal along +x), counter-clockwise about +x.
        let pts: Vec<Vec3> = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ]
        .iter()
        .map(|&[y, z]| [1.0, y, z])
        .collect();
        let cycle: Vec<u32> = (0..6).collect();
        let triangles = polygon_cdt(&pts, &cycle).unwrap();
        assert_eq!(triangles.len(), 4);
        let mut area = 0.0;
        for t in &triangles {
            let [a, b, c] = t.map(|v| pts[v as usize]);
            let n = crate::geometry::vec::triangle_cross(a, b, c);
            assert!(n[0] > 0.0, "triangle {t:?} flipped");
            area += 0.5 * n[0];
        }
        assert!((area - 3.0).abs() < 1e-12);
    }

    #[test]
    fn cdt_rejects_nearly_flat_triangles_of_collinear_vertices() {
        // A quadrilateral whose vertices 0, 1, 2 are collinear up to rounding: the only
        // triangle on them would be flat, so the CDT gives up (the star is used instead).
        let pts: Vec<Vec3> = vec![
            [40.5, 159.5, 31.5],
            [50.0, 154.75, 31.5],
            [51.166666666666664, 154.16666666666666, 31.5],
            [45.0, 170.0, 31.5],
        ];
        let cycle: Vec<u32> = (0..4).collect();
        let flat = is_nearly_flat([pts[0], pts[1], pts[2]]);
        assert!(flat);
        if let Some(triangles) = polygon_cdt(&pts, &cycle) {
            for t in triangles {
                assert!(!is_nearly_flat(t.map(|v| pts[v as usize])), "{t:?}");
            }
        }
    }
}
