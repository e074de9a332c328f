//! The Voronoi-Star and DRACO-Star pipelines: Delaunay of the cell barycenters → carving →
//! (DRACO: adjacency-complex optimization) → dualization → interface triangulation, with
//! per-step timings and progress reporting.
//!
//! The reference shrinks z by 0.7 before the Delaunay step ("extension"), so its complex is
//! not Delaunay in µm; here the factor is [`DracoOptions::delaunay_z_scale`], default 1
//! (plain Delaunay in µm); positions always stay in µm.

use std::time::{Duration, Instant};

use super::AdjacencyComplex;
use super::carve::{CarveOptions, CarveReport, carve, no_tetrahedra_error};
use super::dual::{DualComplex, DualOptions, dualize};
use super::triangulate::{InterfaceTriangulation, triangulate};
use crate::analysis::{CellStats, Corner};
use crate::complex::orient3d;
use crate::geometry::vec::{Vec3, norm, triangle_cross};
use crate::image::LabelVolume;
use crate::mesh::TissueMesh;
use crate::progress::Progress;
use crate::{Error, ErrorKind, Result};

/// Which adjacency complex is dualized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The carved Delaunay complex (Voronoi-like cells).
    Voronoi,
    /// The carved complex optimized against the image adjacencies (DRACO).
    #[default]
    Draco,
}

/// Every parameter of the pipeline, with the reference defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct DracoOptions {
    /// Voronoi or DRACO.
    pub method: Method,
    /// Factor applied to z before the Delaunay step (reference 0.7; default 1).
    pub delaunay_z_scale: f64,
    /// Carving parameters.
    pub carve: CarveOptions,
    /// Dualization parameters.
    pub dual: DualOptions,
    /// Interface triangulation.
    pub triangulation: InterfaceTriangulation,
    /// Seed of the randomized steps (DRACO annealing).
    pub seed: u64,
}

impl Default for DracoOptions {
    fn default() -> Self {
        DracoOptions {
            method: Method::Draco,
            delaunay_z_scale: 1.0,
            carve: CarveOptions::default(),
            dual: DualOptions::default(),
            triangulation: InterfaceTriangulation::Star,
            seed: 0,
        }
    }
}

/// Wall-clock time of each step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTimings {
    /// Delaunay tetrahedrization.
    pub delaunay: Duration,
    /// Carving.
    pub carve: Duration,
    /// Adjacency-complex optimization (zero for Voronoi).
    pub optimize: Duration,
    /// Dualization.
    pub dual: Duration,
    /// Interface triangulation.
    pub triangulate: Duration,
}

/// What the pipeline reads from the image analysis.
#[derive(Debug, Clone, Copy)]
pub struct DracoInput<'a> {
    /// The label volume (its tissue is used by carving and the exterior push).
    pub volume: &'a LabelVolume,
    /// Per-cell statistics (barycenters); the background label is skipped.
    pub cells: &'a [CellStats],
    /// Image corner 4-tuples (background included) with positions, µm.
    pub corners: &'a [Corner],
}

/// Everything the pipeline produces.
#[derive(Debug, Clone, PartialEq)]
pub struct DracoOutput {
    /// The dualized adjacency complex (inner tetrahedra).
    pub complex: AdjacencyComplex,
    /// The polyhedral dual.
    pub dual: DualComplex,
    /// The triangulated walls.
    pub mesh: TissueMesh,
    /// Carving counts.
    pub carve_report: CarveReport,
    /// Time per step.
    pub timings: StepTimings,
}

/// A tetrahedrizer: points → tetrahedra (indices into the points).
pub type Tetrahedrizer<'a> = &'a dyn Fn(&[Vec3]) -> Result<Vec<[u32; 4]>>;

/// The Delaunay adjacency complex of the cell barycenters (background skipped), with z
/// scaled by `z_scale` for the tetrahedrization only. Fails with `NoCells` below 4 cells or
/// when no tetrahedron exists (all cells coplanar).
pub fn delaunay_complex(
    cells: &[CellStats],
    background: u32,
    z_scale: f64,
    tetrahedrize: Tetrahedrizer,
) -> Result<AdjacencyComplex> {
    if !(z_scale.is_finite() && z_scale > 0.0) {
        return Err(Error::invalid(format!(
            "Delaunay z scale must be positive, got {z_scale}"
        )));
    }
    let mut cells: Vec<&CellStats> = cells.iter().filter(|c| c.label != background).collect();
    cells.sort_by_key(|c| c.label);
    if cells.len() < 4 {
        return Err(Error::new(
            ErrorKind::NoCells,
            format!(
                "{} cells: the adjacency complex needs at least 4",
                cells.len()
            ),
        ));
    }
    let labels: Vec<u32> = cells.iter().map(|c| c.label).collect();
    let positions: Vec<Vec3> = cells.iter().map(|c| c.barycenter).collect();
    if !spans_3d(&positions) {
        return Err(no_tetrahedra_error("the cell barycenters are coplanar"));
    }
    let scaled: Vec<Vec3> = positions
        .iter()
        .map(|p| [p[0], p[1], p[2] * z_scale])
        .collect();
    let mut tetrahedra = tetrahedrize(&scaled)?;
    if tetrahedra.is_empty() {
        return Err(no_tetrahedra_error("the cell barycenters are coplanar"));
    }
    for t in &mut tetrahedra {
        t.sort_unstable();
    }
    Ok(AdjacencyComplex {
        labels,
        positions,
        tetrahedra,
    })
}

/// Whether the points are not all coplanar (exact test).
fn spans_3d(points: &[Vec3]) -> bool {
    let a = points[0];
    let Some(&b) = points.iter().find(|&&p| p != a) else {
        return false;
    };
    let Some(&c) = points
        .iter()
        .find(|&&p| norm(triangle_cross(a, b, p)) > 0.0)
    else {
        return false;
    };
    points.iter().any(|&d| orient3d(a, b, c, d) != 0.0)
}

/// Runs the pipeline with `tetrahedrize` as the Delaunay step.
pub fn reconstruct_with(
    input: DracoInput,
    options: &DracoOptions,
    tetrahedrize: Tetrahedrizer,
    progress: &Progress,
) -> Result<DracoOutput> {
    let mut timings = StepTimings::default();
    let background = input.volume.background();
    progress.report("delaunay", 0.0)?;
    let start = Instant::now();
    let delaunay = delaunay_complex(
        input.cells,
        background,
        options.delaunay_z_scale,
        tetrahedrize,
    )?;
    timings.delaunay = start.elapsed();
    progress.report("carve", 0.2)?;
    let start = Instant::now();
    let (carved, carve_report) = carve(&delaunay, input.volume, input.corners, &options.carve)?;
    if carved.tetrahedra.is_empty() {
        return Err(no_tetrahedra_error("carving removed every tetrahedron"));
    }
    timings.carve = start.elapsed();
    progress.report("optimize", 0.4)?;
    let start = Instant::now();
    let complex = match options.method {
        Method::Voronoi => carved,
        Method::Draco => {
            return Err(Error::new(
                ErrorKind::Algorithm,
                "the DRACO optimization is not available in this build yet",
            ));
        }
    };
    timings.optimize = start.elapsed();
    progress.report("dualize", 0.7)?;
    let start = Instant::now();
    let dual = dualize(&complex, input.volume, input.corners, &options.dual)?;
    timings.dual = start.elapsed();
    progress.report("triangulate", 0.85)?;
    let start = Instant::now();
    let mesh = triangulate(&dual, options.triangulation)?;
    crate::mesh::invariants::check(&mesh)?;
    timings.triangulate = start.elapsed();
    progress.report("done", 1.0)?;
    Ok(DracoOutput {
        complex,
        dual,
        mesh,
        carve_report,
        timings,
    })
}
