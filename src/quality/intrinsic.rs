//! The intrinsic estimators, which read the mesh alone: triangle area deviation, triangle
//! eccentricity, vertex valence and mesh complexity.

use crate::geometry::vec::{distance, triangle_area};
use crate::mesh::TissueMesh;

use super::topology::MeshTopology;

/// Triangle area deviation: 1 − σ_A / (√2·μ_A), clamped to [0, 1], with σ the population
/// standard deviation of the triangle areas.
///
/// The paper normalises σ by √2 times the mean area "measured negatively from 1". The
/// reference code computes √2 − σ/(√2·μ) (then min 1), which saturates at 1 for every
/// coefficient of variation below 2 − √2 ≈ 0.59; that offset is taken as a bug and the
/// paper's form is used.
pub fn triangle_area_deviation(mesh: &TissueMesh) -> f64 {
    let areas: Vec<f64> = mesh
        .triangles
        .iter()
        .map(|t| triangle_area(pos(mesh, t[0]), pos(mesh, t[1]), pos(mesh, t[2])))
        .collect();
    let n = areas.len() as f64;
    let mean = areas.iter().sum::<f64>() / n;
    if mean <= 0.0 {
        return 0.0;
    }
    let var = areas.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n;
    clamp01(1.0 - var.sqrt() / (std::f64::consts::SQRT_2 * mean))
}

/// Sine eccentricity of a triangle: 1 − 2(sin α₀ + sin α₁ + sin α₂)/(3√3); 0 for an
/// equilateral triangle, 1 for a degenerate one.
pub fn sine_eccentricity(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let (la, lb, lc) = (distance(b, c), distance(c, a), distance(a, b));
    let area2 = 2.0 * triangle_area(a, b, c);
    if la == 0.0 || lb == 0.0 || lc == 0.0 {
        return 1.0;
    }
    // sin α at a vertex = 2·area / (product of the two adjacent edge lengths).
    let sines = area2 / (lb * lc) + area2 / (lc * la) + area2 / (la * lb);
    1.0 - 2.0 * sines / (3.0 * 3f64.sqrt())
}

/// Triangle eccentricity: 1 − 2·mean(sine eccentricity) (the paper's normalisation by
/// 0.5, as in the reference code), clamped to [0, 1].
pub fn triangle_eccentricity(mesh: &TissueMesh) -> f64 {
    let total: f64 = mesh
        .triangles
        .iter()
        .map(|t| sine_eccentricity(pos(mesh, t[0]), pos(mesh, t[1]), pos(mesh, t[2])))
        .sum();
    clamp01(1.0 - 2.0 * total / mesh.triangles.len() as f64)
}

/// Vertex valence: 1 − mean|6 − valence|/6 over the vertices whose target valence is 6,
/// i.e. 3·(cells + [epidermal]) = 6: vertices inside an inner wall (2 cells) or inside an
/// epidermis wall (1 cell + the exterior). Valence is the number of distinct neighbouring
/// vertices. Clamped to [0, 1]; 1 when no vertex qualifies (as the reference's mean over an
/// empty set is undefined, nothing is then wrong).
pub(crate) fn vertex_valence(topology: &MeshTopology) -> f64 {
    let mut sum = 0.0;
    let mut count = 0usize;
    for v in 0..topology.vertex_count() {
        let cells = topology.cell_count(v) + usize::from(topology.epidermal(v));
        if cells != 2 {
            continue;
        }
        sum += (6.0 - topology.valence(v) as f64).abs();
        count += 1;
    }
    if count == 0 {
        return 1.0;
    }
    clamp01(1.0 - sum / count as f64 / 6.0)
}

/// Mean number of triangles bounding one cell (an inner wall triangle counts for both its
/// cells, an epidermis triangle for its one cell).
pub(crate) fn triangles_per_cell(topology: &MeshTopology) -> f64 {
    topology.total_cell_triangles() as f64 / topology.cells().len() as f64
}

/// Mesh complexity: min(1, target / mean triangles per cell), target 152 (a good
/// triangulation of the truncated octahedron).
///
/// The paper defines it from "the average number of triangles necessary to represent one
/// cell"; the reference code counts only inner-wall triangles per cell (its
/// `border_neighbors` skips the epidermis), which rewards meshes whose outer walls are
/// dense. Here every triangle of the cell counts, as the paper says.
pub(crate) fn mesh_complexity(topology: &MeshTopology, target: f64) -> f64 {
    let mean = triangles_per_cell(topology);
    if mean <= 0.0 {
        return 0.0;
    }
    (target / mean).min(1.0)
}

pub(crate) fn pos(mesh: &TissueMesh, v: u32) -> [f64; 3] {
    mesh.vertices[v as usize]
}

pub(crate) fn clamp01(x: f64) -> f64 {
    if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) }
}
