//! The prior-consistency estimators, which read the mesh alone: cell volumes, cell
//! convexity, epidermis cell angle and cell cliques.

use rayon::prelude::*;

use crate::geometry::hull::convex_hull_volume;
use crate::geometry::vec::{Vec3, add, cross, dot, norm, normalize, scale, sub};
use crate::mesh::TissueMesh;

use super::CellValues;
use super::intrinsic::{clamp01, pos};
use super::topology::MeshTopology;

/// Volume of every cell (in the order of `topology.cells`):
/// [`crate::mesh::properties::signed_cell_volume`], the divergence theorem over its
/// triangles oriented out of it (the mesh orientation convention).
///
/// The reference sums |det|/6 of the tetrahedra from the vertex centroid, which
/// over-counts any cell that is not star-shaped from that centroid; the signed sum is exact
/// for every closed surface.
pub(crate) fn cell_volumes(mesh: &TissueMesh, topology: &MeshTopology) -> Vec<f64> {
    (0..topology.cells().len())
        .into_par_iter()
        .map(|c| cell_volume(mesh, topology, c))
        .collect()
}

fn cell_volume(mesh: &TissueMesh, topology: &MeshTopology, c: usize) -> f64 {
    let label = topology.cells()[c];
    crate::mesh::properties::signed_cell_volume(mesh, label, topology.cell_triangles(c))
}

/// The vertices of cell `c` (sorted, unique).
fn cell_vertices(mesh: &TissueMesh, topology: &MeshTopology, c: usize) -> Vec<u32> {
    let mut v: Vec<u32> = topology
        .cell_triangles(c)
        .iter()
        .flat_map(|&t| mesh.triangles[t as usize])
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Cell convexity. Per cell: V / V_hull (the paper's ratio). Global (the reference
/// formula): 1 − Σ(V_hull − V) / ΣV = 1 − mean(V_hull − V)/mean(V), clamped to [0, 1].
/// V is the signed volume of [`cell_volumes`], V_hull the exact convex hull volume of the
/// cell's vertices.
///
/// The global figure is 2 − ΣV_hull/ΣV before clamping, so it is 0 as soon as the cells
/// fill on average less than half of their hulls (e.g. the 21-cell Voronoi-CDT mesh of the
/// badly carved tiled ovule: ΣV_hull/ΣV = 2.02, per-cell ratios 0.18–1); that is the
/// reference formula saturating, not a degenerate hull (a valid mesh has no flat cell).
pub(crate) fn cell_convexity(
    mesh: &TissueMesh,
    topology: &MeshTopology,
    volumes: &[f64],
) -> (f64, CellValues) {
    let hulls: Vec<f64> = (0..topology.cells().len())
        .into_par_iter()
        .map(|c| {
            let points: Vec<Vec3> = cell_vertices(mesh, topology, c)
                .into_iter()
                .map(|v| pos(mesh, v))
                .collect();
            convex_hull_volume(&points)
        })
        .collect();
    let per_cell = volumes
        .iter()
        .zip(&hulls)
        .map(|(&v, &h)| if h > 0.0 { clamp01(v / h) } else { 0.0 })
        .collect();
    let total_v: f64 = volumes.iter().sum();
    let total_gap: f64 = volumes.iter().zip(&hulls).map(|(v, h)| h - v).sum();
    let global = if total_v > 0.0 {
        clamp01(1.0 - total_gap / total_v)
    } else {
        0.0
    };
    (
        global,
        CellValues {
            labels: topology.cells().to_vec(),
            values: per_cell,
        },
    )
}

/// Cell cliques: 1 − cliques / valid corners, where valid corners are the vertices in at
/// least 4 cells (3 for an epidermal vertex) and cliques those in strictly more. 1 when
/// the mesh has no valid corner.
pub(crate) fn cell_cliques(topology: &MeshTopology) -> f64 {
    let mut valid = 0usize;
    let mut cliques = 0usize;
    for v in 0..topology.vertex_count() {
        let cells = topology.cell_count(v);
        let needed = if topology.epidermal(v) { 3 } else { 4 };
        if cells >= needed {
            valid += 1;
            if cells > needed {
                cliques += 1;
            }
        }
    }
    if valid == 0 {
        1.0
    } else {
        1.0 - cliques as f64 / valid as f64
    }
}

/// Tolerance (degrees) on the sum of the cell angles around a surface corner.
pub const ANGLE_SUM_TOLERANCE_DEG: f64 = 10.0;

/// Penalty of one epidermis cell angle (degrees): angles in [100°, 170°] cost 0, others
/// 1 − exp(−(excess/20°)²) on each side (the reference formula).
pub fn angle_penalty(alpha: f64) -> f64 {
    let low = (100.0 - alpha).max(0.0) / 20.0;
    let high = (alpha - 170.0).max(0.0) / 20.0;
    (1.0 - (-low * low).exp()) + (1.0 - (-high * high).exp())
}

/// Epidermis cell angle. At each epidermal vertex in at least 3 cells (a surface
/// junction), the epidermis triangles' outward normals are averaged into n; the triangle
/// edges at the vertex are projected onto the plane orthogonal to n and the angles summed
/// per cell. When the sum is within 10° of 360° every angle is kept. Score =
/// 1 − mean penalty ([`angle_penalty`]); per cell, 1 − the mean penalty of its angles.
/// 1 when no angle is kept.
///
/// The reference orients the normals away from the cell barycenters; here the mesh
/// orientation convention already gives the outward normal, which is exact for non-convex
/// cells too.
pub(crate) fn epidermis_cell_angle(
    mesh: &TissueMesh,
    topology: &MeshTopology,
) -> (f64, CellValues) {
    let per_vertex: Vec<Vec<(u32, f64)>> = (0..topology.vertex_count())
        .into_par_iter()
        .map(|v| vertex_cell_angles(mesh, topology, v))
        .collect();
    let mut sums = vec![(0.0, 0usize); topology.cells().len()];
    let (mut total, mut count) = (0.0, 0usize);
    for (label, alpha) in per_vertex.into_iter().flatten() {
        let p = angle_penalty(alpha);
        total += p;
        count += 1;
        let c = topology.cell_index(label).expect("cell of the mesh");
        sums[c].0 += p;
        sums[c].1 += 1;
    }
    let global = if count == 0 {
        1.0
    } else {
        clamp01(1.0 - total / count as f64)
    };
    let mut values = CellValues::default();
    for (c, &(s, n)) in sums.iter().enumerate() {
        if n > 0 {
            values.labels.push(topology.cells()[c]);
            values.values.push(clamp01(1.0 - s / n as f64));
        }
    }
    (global, values)
}

/// The (cell, angle in degrees) pairs kept at vertex `v`, empty unless `v` is a valid
/// surface corner whose angles sum to 360° within the tolerance.
fn vertex_cell_angles(mesh: &TissueMesh, topology: &MeshTopology, v: usize) -> Vec<(u32, f64)> {
    if !topology.epidermal(v) || topology.cell_count(v) < 3 {
        return Vec::new();
    }
    let epidermis: Vec<usize> = topology
        .vertex_triangles(v)
        .iter()
        .map(|&t| t as usize)
        .filter(|&t| mesh.triangle_cells[t][1] == mesh.exterior)
        .collect();
    let x = mesh.vertices[v];
    let mut n = [0.0; 3];
    for &t in &epidermis {
        let tri = mesh.triangles[t];
        let tn = cross(
            sub(pos(mesh, tri[1]), pos(mesh, tri[0])),
            sub(pos(mesh, tri[2]), pos(mesh, tri[0])),
        );
        if norm(tn) > 0.0 {
            n = add(n, normalize(tn));
        }
    }
    if norm(n) == 0.0 {
        return Vec::new();
    }
    let n = normalize(n);
    let project = |p: Vec3| {
        let d = sub(p, x);
        sub(d, scale(n, dot(d, n)))
    };
    let mut angles: Vec<(u32, f64)> = Vec::new();
    for &t in &epidermis {
        let tri = mesh.triangles[t];
        let k = tri.iter().position(|&w| w as usize == v).expect("incident");
        let p1 = project(pos(mesh, tri[(k + 1) % 3]));
        let p2 = project(pos(mesh, tri[(k + 2) % 3]));
        let (n1, n2) = (norm(p1), norm(p2));
        if n1 == 0.0 || n2 == 0.0 {
            continue;
        }
        let alpha = (dot(p1, p2) / (n1 * n2))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        let cell = mesh.triangle_cells[t][0];
        match angles.iter_mut().find(|(c, _)| *c == cell) {
            Some(entry) => entry.1 += alpha,
            None => angles.push((cell, alpha)),
        }
    }
    let sum: f64 = angles.iter().map(|a| a.1).sum();
    if (sum - 360.0).abs() > ANGLE_SUM_TOLERANCE_DEG {
        return Vec::new();
    }
    angles.sort_by_key(|a| a.0);
    angles
}
