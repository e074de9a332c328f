//! The topological and geometric invariants of a [`TissueMesh`], checked by
//! [`check`] after every stage (and by every helper's tests).
//!
//! Decisions:
//! - A cell is *closed* when every edge of its surface is used by an even number of its
//!   triangles, and *consistently oriented* when, with its triangles oriented outward (see
//!   the convention on [`TissueMesh`]), every directed edge appears exactly as often as its
//!   reverse. Non-manifold cells (an edge used by 4, 6... triangles of the same cell, e.g.
//!   two components touching along an edge) pass [`check`]; [`non_manifold_cells`] lists
//!   them separately.
//! - Each cell must enclose a positive volume (outward orientation).
//! - The sorts run in parallel (rayon); their keys are unique, so the result does not
//!   depend on the thread count.
//! - Degenerate triangles: twice the area ≤ [`ZERO_AREA_TOLERANCE`] × (longest edge)².
//! - Duplicate vertices: two vertices with bit-identical positions; duplicate triangles: two
//!   triangles on the same three vertices (a wall listed twice).

use crate::complex::Csr;
use crate::geometry::vec::{dot, norm, sub, triangle_cross};
use crate::mesh::TissueMesh;
use crate::mesh::properties::signed_cell_volume;
use crate::{Error, ErrorKind, Result};
use rayon::slice::ParallelSliceMut;

/// Relative tolerance of the zero-area test: a triangle is degenerate when
/// `|(b − a) × (c − a)| ≤ ZERO_AREA_TOLERANCE · ℓ_max²`.
pub const ZERO_AREA_TOLERANCE: f64 = 1e-12;

fn violation(message: String) -> Error {
    Error::new(
        ErrorKind::Algorithm,
        format!("mesh invariant violated: {message}"),
    )
}

/// Checks every invariant of `mesh`; the first violation is returned as an
/// [`ErrorKind::Algorithm`] error naming the triangle, vertex, cell or edge at fault.
pub fn check(mesh: &TissueMesh) -> Result<()> {
    check_arrays(mesh)?;
    check_labels(mesh)?;
    check_triangle_areas(mesh)?;
    check_duplicate_vertices(mesh)?;
    check_duplicate_triangles(mesh)?;
    check_closed_and_oriented(mesh)?;
    check_outward(mesh)
}

/// Sizes, index ranges, repeated vertices in a triangle, finite coordinates.
fn check_arrays(mesh: &TissueMesh) -> Result<()> {
    if mesh.triangles.len() != mesh.triangle_cells.len() {
        return Err(violation(format!(
            "{} triangles but {} cell pairs",
            mesh.triangles.len(),
            mesh.triangle_cells.len()
        )));
    }
    if let Some((v, p)) = mesh
        .vertices
        .iter()
        .enumerate()
        .find(|(_, p)| p.iter().any(|c| !c.is_finite()))
    {
        return Err(violation(format!("vertex {v} is not finite: {p:?}")));
    }
    let n = mesh.vertices.len() as u64;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| u64::from(v) >= n) {
            return Err(violation(format!(
                "triangle {t} uses vertex {v} but there are {n} vertices"
            )));
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(violation(format!("triangle {t} repeats a vertex: {tri:?}")));
        }
    }
    Ok(())
}

/// Two distinct labels per triangle, the first one a cell.
fn check_labels(mesh: &TissueMesh) -> Result<()> {
    for (t, &[a, b]) in mesh.triangle_cells.iter().enumerate() {
        if a == b {
            return Err(violation(format!(
                "triangle {t} has the same label {a} on both sides"
            )));
        }
        if a == mesh.exterior {
            return Err(violation(format!(
                "triangle {t} has the exterior {a} as its first label (must be a cell)"
            )));
        }
    }
    Ok(())
}

fn check_triangle_areas(mesh: &TissueMesh) -> Result<()> {
    for t in 0..mesh.triangles.len() {
        let [p, q, r] = mesh.triangle_points(t);
        let longest = [sub(q, p), sub(r, q), sub(p, r)]
            .iter()
            .map(|e| dot(*e, *e))
            .fold(0.0, f64::max);
        let twice_area = norm(triangle_cross(p, q, r));
        if twice_area <= ZERO_AREA_TOLERANCE * longest {
            return Err(violation(format!(
                "triangle {t} {:?} has zero area ({:.3e} µm², longest edge {:.3e} µm)",
                mesh.triangles[t],
                0.5 * twice_area,
                longest.sqrt()
            )));
        }
    }
    Ok(())
}

/// The identity of a position for the duplicate-vertex test: its coordinates' bits, with
/// −0.0 and 0.0 one position.
pub(crate) fn position_key(p: [f64; 3]) -> [u64; 3] {
    p.map(|c| (c + 0.0).to_bits())
}

fn check_duplicate_vertices(mesh: &TissueMesh) -> Result<()> {
    let mut order: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    let key = |v: u32| position_key(mesh.vertices[v as usize]);
    order.par_sort_unstable_by_key(|&v| (key(v), v));
    if let Some(w) = order.windows(2).find(|w| key(w[0]) == key(w[1])) {
        let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
        return Err(violation(format!(
            "vertices {a} and {b} are at the same position {:?}",
            mesh.vertices[a as usize]
        )));
    }
    Ok(())
}

fn check_duplicate_triangles(mesh: &TissueMesh) -> Result<()> {
    let mut keyed: Vec<([u32; 3], u32)> = mesh
        .triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let mut key = *tri;
            key.sort_unstable();
            (key, t as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    if let Some(w) = keyed.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(violation(format!(
            "triangles {} and {} use the same vertices {:?}",
            w[0].1, w[1].1, w[0].0
        )));
    }
    Ok(())
}

/// One record per (cell, directed edge of its outward-oriented triangles), packed as
/// `cell << 65 | lo << 33 | hi << 1 | reversed` so that a single sort groups them.
fn directed_cell_edges(mesh: &TissueMesh) -> Vec<u128> {
    let mut records = Vec::with_capacity(mesh.triangles.len() * 6);
    for (t, &[a, b]) in mesh.triangle_cells.iter().enumerate() {
        for cell in [a, b] {
            if cell == mesh.exterior {
                continue;
            }
            let tri = mesh.triangle_outward_from(t, cell);
            for k in 0..3 {
                let (u, v) = (tri[k], tri[(k + 1) % 3]);
                let reversed = u128::from(u > v);
                let (lo, hi) = (u.min(v), u.max(v));
                records.push(
                    (u128::from(cell) << 65)
                        | (u128::from(lo) << 33)
                        | (u128::from(hi) << 1)
                        | reversed,
                );
            }
        }
    }
    records.par_sort_unstable();
    records
}

/// A group of records for one (cell, undirected edge): its key and direction counts.
struct EdgeUse {
    cell: u32,
    edge: [u32; 2],
    forward: usize,
    backward: usize,
}

fn edge_uses(records: &[u128]) -> impl Iterator<Item = EdgeUse> + '_ {
    records.chunk_by(|x, y| x >> 1 == y >> 1).map(|group| {
        let key = group[0] >> 1;
        let backward = group.iter().filter(|r| *r & 1 == 1).count();
        EdgeUse {
            cell: (key >> 64) as u32,
            edge: [(key >> 32) as u32, key as u32],
            forward: group.len() - backward,
            backward,
        }
    })
}

fn check_closed_and_oriented(mesh: &TissueMesh) -> Result<()> {
    let records = directed_cell_edges(mesh);
    for used in edge_uses(&records) {
        let total = used.forward + used.backward;
        if total % 2 == 1 {
            return Err(violation(format!(
                "cell {} is not closed: its edge {:?} is used by {total} of its triangles",
                used.cell, used.edge
            )));
        }
        if used.forward != used.backward {
            return Err(violation(format!(
                "cell {} is not consistently oriented: its edge {:?} is traversed {} times \
                 from {} to {} and {} times back",
                used.cell, used.edge, used.forward, used.edge[0], used.edge[1], used.backward
            )));
        }
    }
    Ok(())
}

/// Cells whose surface has an edge used by more than two of their triangles.
pub fn non_manifold_cells(mesh: &TissueMesh) -> Vec<u32> {
    let records = directed_cell_edges(mesh);
    let mut cells: Vec<u32> = edge_uses(&records)
        .filter(|u| u.forward + u.backward > 2)
        .map(|u| u.cell)
        .collect();
    cells.dedup();
    cells
}

/// Signed volume enclosed by each cell (labels sorted ascending):
/// [`crate::mesh::properties::signed_cell_volume`] over its triangles.
pub(crate) fn signed_cell_volumes(mesh: &TissueMesh) -> (Vec<u32>, Vec<f64>) {
    let labels = mesh.cell_labels();
    let index = |c: u32| labels.binary_search(&c).ok().map(|i| i as u32);
    let sides = mesh
        .triangle_cells
        .iter()
        .enumerate()
        .flat_map(|(t, cells)| {
            cells
                .iter()
                .filter_map(move |&c| index(c).map(|i| (i, t as u32)))
        });
    let rows = Csr::from_pairs(labels.len(), sides);
    let volumes = rows
        .rows()
        .zip(&labels)
        .map(|(triangles, &label)| signed_cell_volume(mesh, label, triangles))
        .collect();
    (labels, volumes)
}

/// Centre of the axis-aligned bounding box of `points` (the origin when empty).
pub(crate) fn bounding_box_centre(points: &[[f64; 3]]) -> [f64; 3] {
    if points.is_empty() {
        return [0.0; 3];
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]))
}

fn check_outward(mesh: &TissueMesh) -> Result<()> {
    let (labels, volumes) = signed_cell_volumes(mesh);
    for (label, volume) in labels.iter().zip(&volumes) {
        if *volume <= 0.0 {
            return Err(violation(format!(
                "cell {label} is oriented inward: its signed volume is {volume:.6e} µm³"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit tetrahedron as cell 5 against exterior 1, outward oriented.
    fn tetra() -> TissueMesh {
        TissueMesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            triangle_cells: vec![[5, 1]; 4],
            exterior: 1,
        }
    }

    /// Two tetrahedra (cells 2 and 3) sharing the face (1, 2, 3).
    fn two_tetra() -> TissueMesh {
        let mut m = tetra();
        m.vertices.push([1.0, 1.0, 1.0]);
        m.triangle_cells = vec![[2, 1], [2, 1], [2, 3], [2, 1]];
        m.triangles.extend([[1, 2, 4], [2, 3, 4], [3, 1, 4]]);
        m.triangle_cells.extend([[3, 1]; 3]);
        m
    }

    fn message(m: &TissueMesh) -> String {
        let e = check(m).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Algorithm);
        e.message
    }

    #[test]
    fn valid_meshes_pass() {
        check(&tetra()).unwrap();
        check(&two_tetra()).unwrap();
        assert!(non_manifold_cells(&two_tetra()).is_empty());
    }

    #[test]
    fn open_cell_is_reported() {
        let mut m = tetra();
        m.triangles.pop();
        m.triangle_cells.pop();
        assert!(message(&m).contains("cell 5 is not closed"));
    }

    #[test]
    fn flipped_triangle_is_reported() {
        let mut m = two_tetra();
        m.triangles[5].swap(0, 1);
        assert!(message(&m).contains("cell 3 is not consistently oriented"));
    }

    #[test]
    fn inward_cell_is_reported() {
        let mut m = tetra();
        for t in &mut m.triangles {
            t.swap(0, 1);
        }
        assert!(message(&m).contains("cell 5 is oriented inward"));
    }

    #[test]
    fn bad_labels_are_reported() {
        let mut m = two_tetra();
        m.triangle_cells[2] = [1, 3];
        assert!(message(&m).contains("triangle 2 has the exterior"));
        m.triangle_cells[2] = [3, 3];
        assert!(message(&m).contains("triangle 2 has the same label"));
    }

    #[test]
    fn degenerate_and_duplicate_geometry_is_reported() {
        let mut m = tetra();
        m.vertices[3] = [0.5, 0.5, 0.0];
        assert!(message(&m).contains("zero area"));
        let mut m = tetra();
        m.vertices.push([1.0, 0.0, 0.0]);
        assert!(message(&m).contains("vertices 1 and 4 are at the same position"));
        let mut m = tetra();
        m.triangles[0][2] = 7;
        assert!(message(&m).contains("triangle 0 uses vertex 7"));
    }

    #[test]
    fn duplicate_triangle_is_reported() {
        // Cell 5 gets one face twice, with both orientations: closed and consistent
        // edge-wise, but a wall listed twice.
        let mut m = tetra();
        m.triangles.push([0, 1, 2]);
        m.triangles.push([0, 2, 1]);
        m.triangle_cells.extend([[5, 1]; 2]);
        assert!(message(&m).contains("use the same vertices [0, 1, 2]"));
    }

    #[test]
    fn non_manifold_cell_passes_but_is_listed() {
        // Two tetrahedra of the same cell 4 touching along the edge (0, 1).
        let mut m = tetra();
        m.triangle_cells = vec![[4, 1]; 4];
        let base = m.vertices.len() as u32;
        m.vertices.extend([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
        // Tetrahedron (0, 1, base, base+1) mirrored through y and z, outward oriented.
        let (c, d) = (base, base + 1);
        m.triangles
            .extend([[0, c, 1], [0, 1, d], [1, c, d], [0, d, c]]);
        m.triangle_cells.extend([[4, 1]; 4]);
        check(&m).unwrap();
        assert_eq!(non_manifold_cells(&m), vec![4]);
    }
}
