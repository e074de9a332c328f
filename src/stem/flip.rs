//! The greedy edge flips of STEM (reference §5, `property_topomesh_edge_flip_optimization`
//! without simulated annealing): wall-interior edges (two triangles of one wall, not a
//! junction, not a non-manifold edge) are flipped when that lowers the flip energy.
//!
//! Energy of a flip (x, y) → (c, d) in wall w, with the reference's STEM weights as the
//! default ([`FlipEnergy::default`]: ω_neighborhood = 0.65, ω_regularization at its
//! maximum 0.01 times the reference's inner factors 8 and 0.02):
//!
//! ```text
//! ΔE = valence · Σ_{x, y, c, d} [(edges_w − target)²_after − (edges_w − target)²_before]
//!    + eccentricity · (Σ ecc_new − Σ ecc_old)
//!    + area · (Σ (A_new − Ā)² − Σ (A_old − Ā)²) / (4Ā)²,
//! ```
//!
//! where edges_w counts the edges of wall w at the vertex and the target generalises the
//! reference's 6 to junctions: 6 inside the wall, round(θ / 60°) + 1 at its boundary (θ the
//! wall's angle at the vertex: 4 on a straight junction line). The reference's area term
//! compares max(A_new − Ā, 0)² with (A_old − Ā)²; that asymmetry is taken as a bug and the
//! symmetric form is used.
//!
//! A flip is admissible when (c, d) is not an edge yet, the two old triangles are within
//! [`FlipEnergy::max_dihedral_deg`] of flat, the pair's area changes by at most
//! [`FlipEnergy::area_change`] (the reference's planarity test, which also refuses the
//! folds of non-convex quads), neither new triangle turns by more than
//! [`FlipEnergy::max_normal_change_deg`], and the new triangles intersect nothing
//! (exact check, see [`crate::stem::remesh`]).
//!
//! One pass ranks every candidate by ΔE and flips in rank order; flips that touch a
//! neighbourhood another flip of the pass changed are re-evaluated in the next pass
//! (the reference freezes them for the pass). Passes run in parallel by claimed grid
//! cells and give the same result at any thread count.

use std::time::Instant;

use crate::geometry::vec::{norm, triangle_cross};
use crate::mesh::TissueMesh;
use crate::stem::remesh::StageTally;
use crate::stem::remesh::work::Work;
use crate::{Error, Result};

/// Weights and admissibility limits of the flip energy (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct FlipEnergy {
    /// Weight of the squared valence deviation (default 0.65, the reference's
    /// `neighborhood`).
    pub valence: f64,
    /// Weight of the sum of sine eccentricities (default 0.08 = 0.01 · 8).
    pub eccentricity: f64,
    /// Weight of the normalised squared area deviation (default 2e-4 = 0.01 · 0.02).
    pub area: f64,
    /// Largest angle between the normals of the two triangles of a flipped edge (degrees,
    /// default 20°).
    pub max_dihedral_deg: f64,
    /// Largest relative change of the pair's total area (default 0.05, about the
    /// reference's Ā/10 for a pair of mean triangles).
    pub area_change: f64,
    /// Largest normal change of a new triangle from the pair's mean normal (degrees,
    /// default 30°).
    pub max_normal_change_deg: f64,
}

impl Default for FlipEnergy {
    fn default() -> Self {
        FlipEnergy {
            valence: 0.65,
            eccentricity: 0.08,
            area: 2e-4,
            max_dihedral_deg: 20.0,
            area_change: 0.05,
            max_normal_change_deg: 30.0,
        }
    }
}

/// What [`flip_edges`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlipReport {
    /// Edges flipped.
    pub flips: usize,
    /// Flips refused because the new triangles would intersect another triangle.
    pub rejected_crossing: usize,
    /// Flips refused by the planarity / dihedral rules.
    pub rejected_shape: usize,
    /// Flips refused because a new triangle would fold or degenerate.
    pub rejected_fold: usize,
    /// Passes run.
    pub passes: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Why nothing was done, when the mesh was not valid (index out of range...).
    pub error: Option<String>,
}

/// Greedy flips of wall-interior edges (2 triangles of the same wall) that lower the
/// energy, `passes` passes at most; no flip may fold a triangle, change the surface beyond
/// a planarity tolerance, create an existing edge, or make two triangles intersect
/// (checked with the exact predicates of [`crate::mesh::intersections`]). Vertices never
/// move and the triangle count and labels stay; `fixed` (empty or one flag per vertex)
/// is accepted for symmetry with the other steps and changes nothing. On an invalid mesh
/// nothing is done and [`FlipReport::error`] says why.
pub fn flip_edges(
    mesh: &mut TissueMesh,
    fixed: &[bool],
    energy: &FlipEnergy,
    passes: usize,
) -> FlipReport {
    match try_flip_edges(mesh, fixed, energy, passes) {
        Ok(report) => report,
        Err(e) => FlipReport {
            error: Some(e.message),
            ..FlipReport::default()
        },
    }
}

/// [`flip_edges`] returning an error on an invalid mesh instead.
pub fn try_flip_edges(
    mesh: &mut TissueMesh,
    fixed: &[bool],
    energy: &FlipEnergy,
    passes: usize,
) -> Result<FlipReport> {
    let start = Instant::now();
    validate(mesh, fixed)?;
    let mut report = FlipReport::default();
    if mesh.triangles.is_empty() || passes == 0 {
        return Ok(report);
    }
    let mut work = Work::new(mesh, fixed, std::f64::consts::PI);
    let (mean_area, mean_edge) = mean_sizes(mesh);
    let mut grid = crate::stem::remesh::new_grid(&work, mean_edge);
    let params = crate::stem::remesh::flip_params(energy, mean_area);
    let candidates = work.edges();
    let tally = crate::stem::remesh::flip_stage(&mut work, &mut grid, &params, candidates, passes);
    for t in 0..mesh.triangles.len() {
        mesh.triangles[t] = work.tris[t];
        mesh.triangle_cells[t] = work.cells[t];
    }
    fill(&mut report, &tally);
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

fn fill(report: &mut FlipReport, tally: &StageTally) {
    let [degenerate, fold, crossing, topology, shape] = tally.refused;
    report.flips = tally.applied;
    report.passes = tally.rounds;
    report.rejected_crossing = crossing;
    report.rejected_fold = degenerate + fold;
    report.rejected_shape = topology + shape;
}

/// Index ranges, array lengths and distinct corners: what the flips need to run.
fn validate(mesh: &TissueMesh, fixed: &[bool]) -> Result<()> {
    if mesh.triangles.len() != mesh.triangle_cells.len() {
        return Err(Error::invalid(format!(
            "flip: {} triangles but {} cell pairs",
            mesh.triangles.len(),
            mesh.triangle_cells.len()
        )));
    }
    if !fixed.is_empty() && fixed.len() != mesh.vertices.len() {
        return Err(Error::invalid(format!(
            "flip: {} fixed flags for {} vertices",
            fixed.len(),
            mesh.vertices.len()
        )));
    }
    let n = mesh.vertices.len() as u64;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if tri.iter().any(|&v| u64::from(v) >= n)
            || tri[0] == tri[1]
            || tri[1] == tri[2]
            || tri[0] == tri[2]
        {
            return Err(Error::invalid(format!(
                "flip: triangle {t} {tri:?} is not valid"
            )));
        }
        let [a, b] = mesh.triangle_cells[t];
        if a == b || a == mesh.exterior {
            return Err(Error::invalid(format!(
                "flip: triangle {t} has labels {a}, {b}"
            )));
        }
    }
    if mesh.vertices.iter().flatten().any(|c| !c.is_finite()) {
        return Err(Error::invalid("flip: a vertex is not finite".to_string()));
    }
    Ok(())
}

/// Mean triangle area and mean edge length (over the triangles' first edges).
fn mean_sizes(mesh: &TissueMesh) -> (f64, f64) {
    let n = mesh.triangles.len().max(1) as f64;
    let (mut area, mut edge) = (0.0, 0.0);
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.triangle_points(t);
        area += 0.5 * norm(triangle_cross(a, b, c));
        edge += crate::geometry::vec::distance(a, b);
    }
    (area / n, (edge / n).max(f64::MIN_POSITIVE))
}
