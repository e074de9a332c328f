//! Repair of tissue meshes from elsewhere ([`repair`]): the defects that exporters of
//! per-cell surfaces commonly leave and that have a single right fix — coincident vertices
//! that were not shared, walls listed once per cell, the triangles this makes degenerate,
//! vertices no triangle uses. Anything else (open cells, a triangle claimed by two
//! different cell pairs, inconsistent orientation) is left alone for the invariant check
//! (`mesh::invariants`) to report: there is no single right fix for it.

use crate::mesh::TissueMesh;
use crate::mesh::invariants::position_key;

/// What [`repair`] changed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RepairReport {
    /// Vertices merged into another at the same position (bit-identical coordinates).
    pub welded_vertices: usize,
    /// Triangles removed because welding made them repeat a vertex.
    pub degenerate_triangles: usize,
    /// Triangles removed as copies of another on the same vertices between the same two
    /// cells, oriented the same way for the same cell (a wall listed once per cell).
    pub duplicate_triangles: usize,
    /// Vertices removed because no triangle uses them.
    pub unused_vertices: usize,
}

impl RepairReport {
    /// Whether anything was changed.
    pub fn changed(&self) -> bool {
        *self != RepairReport::default()
    }
}

/// `mesh` with coincident vertices welded, the triangles that welding degenerates removed,
/// duplicated walls kept once and unused vertices dropped (see the module documentation);
/// the order of what is kept is preserved, so the result is deterministic.
pub fn repair(mesh: &TissueMesh) -> (TissueMesh, RepairReport) {
    let mut report = RepairReport::default();
    let weld = welded(mesh, &mut report);
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    let mut cells = Vec::with_capacity(mesh.triangles.len());
    let mut seen: Vec<([u32; 3], usize)> = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let tri = tri.map(|v| weld[v as usize]);
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            report.degenerate_triangles += 1;
            continue;
        }
        triangles.push(tri);
        cells.push(mesh.triangle_cells[t]);
        let mut key = tri;
        key.sort_unstable();
        seen.push((key, triangles.len() - 1));
    }
    // Copies: same vertex set, and the same wall seen from the same side (same labels,
    // same cyclic order) or from the other side (labels swapped, order reversed).
    seen.sort_unstable();
    let mut dropped = vec![false; triangles.len()];
    for group in seen.chunk_by(|a, b| a.0 == b.0) {
        let first = group[0].1;
        for &(_, other) in &group[1..] {
            if same_wall(
                triangles[first],
                cells[first],
                triangles[other],
                cells[other],
            ) {
                dropped[other] = true;
                report.duplicate_triangles += 1;
            }
        }
    }
    let mut kept = 0;
    for t in 0..triangles.len() {
        if !dropped[t] {
            triangles[kept] = triangles[t];
            cells[kept] = cells[t];
            kept += 1;
        }
    }
    triangles.truncate(kept);
    cells.truncate(kept);
    let (vertices, triangles) = compacted(mesh, triangles, &mut report);
    let repaired = TissueMesh {
        vertices,
        triangles,
        triangle_cells: cells,
        exterior: mesh.exterior,
    };
    (repaired, report)
}

/// For each vertex, the first vertex at the same position (itself when none before it).
fn welded(mesh: &TissueMesh, report: &mut RepairReport) -> Vec<u32> {
    // The same identity as the invariants' duplicate-vertex test.
    let key = |v: usize| position_key(mesh.vertices[v]);
    let mut order: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    order.sort_unstable_by_key(|&v| (key(v as usize), v));
    let mut weld: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    for group in order.chunk_by(|&a, &b| key(a as usize) == key(b as usize)) {
        for &v in &group[1..] {
            weld[v as usize] = group[0];
            report.welded_vertices += 1;
        }
    }
    weld
}

/// Whether triangle `u` (labels `cu`) is triangle `t` (labels `ct`) again: the same
/// vertices with the same labels in the same cyclic order, or with the labels swapped in
/// the reverse order (the same wall, listed by its other cell).
fn same_wall(t: [u32; 3], ct: [u32; 2], u: [u32; 3], cu: [u32; 2]) -> bool {
    let rotations = |x: [u32; 3]| [x, [x[1], x[2], x[0]], [x[2], x[0], x[1]]];
    let reversed = [u[0], u[2], u[1]];
    (ct == cu && rotations(t).contains(&u))
        || (ct == [cu[1], cu[0]] && rotations(t).contains(&reversed))
}

/// The vertices `triangles` use, renumbered in their original order.
fn compacted(
    mesh: &TissueMesh,
    mut triangles: Vec<[u32; 3]>,
    report: &mut RepairReport,
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut used = vec![false; mesh.vertices.len()];
    for t in &triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut new_index = vec![u32::MAX; mesh.vertices.len()];
    let mut vertices = Vec::with_capacity(mesh.vertices.len());
    for (v, &u) in used.iter().enumerate() {
        if u {
            new_index[v] = vertices.len() as u32;
            vertices.push(mesh.vertices[v]);
        }
    }
    // Welded-away vertices are unused by construction; count only the others.
    let welded_away = report.welded_vertices;
    report.unused_vertices = mesh.vertices.len() - vertices.len() - welded_away;
    for t in &mut triangles {
        *t = t.map(|v| new_index[v as usize]);
    }
    (vertices, triangles)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::invariants;
    use crate::quality::blocks::{Blocks, block_mesh};

    /// Every cell's surface on vertices of its own: the inner walls listed once per cell,
    /// coincident vertices not shared — what per-cell exports look like.
    fn exploded(mesh: &TissueMesh) -> TissueMesh {
        let mut out = TissueMesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
            triangle_cells: Vec::new(),
            exterior: mesh.exterior,
        };
        for (t, &[a, b]) in mesh.triangle_cells.iter().enumerate() {
            let p = mesh.triangles[t].map(|v| mesh.vertices[v as usize]);
            let base = out.vertices.len() as u32;
            out.vertices.extend(p);
            out.triangles.push([base, base + 1, base + 2]);
            out.triangle_cells.push([a, b]);
            if b != mesh.exterior {
                // The copy of cell b: reversed, labels swapped.
                let base = out.vertices.len() as u32;
                out.vertices.extend(p);
                out.triangles.push([base, base + 2, base + 1]);
                out.triangle_cells.push([b, a]);
            }
        }
        out
    }

    #[test]
    fn an_exploded_mesh_is_welded_back_into_the_same_tissue() {
        let mesh = block_mesh(&Blocks::grid([2, 2, 1], 0.0, 3.0));
        invariants::check(&mesh).unwrap();
        let broken = exploded(&mesh);
        assert!(invariants::check(&broken).is_err());
        let (fixed, report) = repair(&broken);
        invariants::check(&fixed).unwrap();
        let inner = mesh
            .triangle_cells
            .iter()
            .filter(|p| p[1] != mesh.exterior)
            .count();
        assert_eq!(report.duplicate_triangles, inner);
        assert_eq!(report.degenerate_triangles, 0);
        assert_eq!(fixed.triangles.len(), mesh.triangles.len());
        assert_eq!(fixed.vertices.len(), mesh.vertices.len());
        assert_eq!(
            report.welded_vertices,
            broken.vertices.len() - mesh.vertices.len()
        );
        assert_eq!(fixed.topology().cell_labels, mesh.topology().cell_labels);
    }

    #[test]
    fn a_valid_mesh_is_unchanged_and_conflicts_are_left_for_the_check() {
        let mesh = block_mesh(&Blocks::grid([2, 1, 1], 0.0, 3.0));
        let (same, report) = repair(&mesh);
        assert!(!report.changed());
        assert_eq!(same, mesh);
        // The same vertices claimed by another cell pair: not a copy, kept.
        let mut conflict = mesh.clone();
        conflict.triangles.push(mesh.triangles[0]);
        conflict
            .triangle_cells
            .push([mesh.triangle_cells[0][0], 99]);
        let (kept, report) = repair(&conflict);
        assert_eq!(report.duplicate_triangles, 0);
        assert!(invariants::check(&kept).is_err());
    }

    #[test]
    fn unused_vertices_are_dropped_and_triangles_renumbered() {
        let mut mesh = block_mesh(&Blocks::grid([1, 1, 1], 0.0, 3.0));
        mesh.vertices.insert(0, [100.0, 100.0, 100.0]);
        for t in &mut mesh.triangles {
            *t = t.map(|v| v + 1);
        }
        let (fixed, report) = repair(&mesh);
        assert_eq!(report.unused_vertices, 1);
        assert_eq!(fixed, block_mesh(&Blocks::grid([1, 1, 1], 0.0, 3.0)));
    }
}
