//! The Voronoi-Star, DRACO-Star and layer pipelines: Delaunay of the cell barycenters →
//! carving → (DRACO: adjacency-complex optimization) → dualization → interface
//! triangulation, or (layers) the L1–L2 tetrahedra complex grown from the image adjacencies
//! → dualization → triangulation; with per-step timings and progress reporting.
//!
//! Two reconstructions ([`Reconstruction`], chosen by [`reconstruction_for`]): the volume
//! one above, and the sheet one ([`crate::draco::sheet`]) for one-cell-thick tissues
//! (epidermis-only images, flat sheets, 1 to 3 cells): a triangle complex over the cells
//! closed by the exterior on both sides, with the same three methods (Voronoi: geometric
//! triangles; DRACO: grown from the walls and optimized against the L1 corners; layers:
//! grown from the walls).
//!
//! Each step is a public function ([`carved_delaunay`], [`optimize_step`],
//! [`layered_complex`], [`dual_mesh`], [`sheet_step`], [`sheet_mesh`]) so that callers (the
//! C API) can run them one by one; [`reconstruct`] chains them.
//!
//! The cells are placed at their barycenters, except a connected cell whose barycenter
//! lies in another label, placed at its voxel nearest to it ([`cells_placed_inside`]).
//!
//! The reference shrinks z by 0.7 before the Delaunay step ("extension"), so its complex is
//! not Delaunay in µm; here the factor is [`DracoOptions::delaunay_z_scale`], default 1
//! (plain Delaunay in µm); positions always stay in µm.

use std::collections::HashSet;
use std::time::{Duration, Instant};

use super::AdjacencyComplex;
use super::attach::{attach_missing_cells, unattached_reason};
use super::carve::{CarveOptions, CarveReport, carve, clean_boundary, no_tetrahedra_error};
use super::dual::{DualComplex, DualOptions, dualize};
use super::layers::{LayerOptions, layered_tetrahedra_complex_from};
use super::optimize::{OptimizeOptions, OptimizeReport, PairTargets, optimize_with_targets};
use super::position::cells_placed_inside;
use super::sheet::{
    SheetComplex, SheetGrowth, SheetOptimizeReport, SheetReport, attach_cells, dualize_sheet,
    grow_sheet, is_sheet, optimize_sheet,
};
use super::triangulate::{InterfaceTriangulation, triangulate};
use crate::analysis::{
    CellStats, Corner, ImageAdjacency, Wall, box_corners, near_corners, walled_labels,
};
use crate::complex::orient3d;
use crate::geometry::delaunay::delaunay_3d;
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
    /// The L1–L2 tetrahedra complex grown from the image adjacencies (layer
    /// reconstruction): only L1 and L2 cells are meshed; the walls between L2 and the
    /// inner cells face the exterior label.
    Layers,
}

/// How the tissue is reconstructed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reconstruction {
    /// A tetrahedral adjacency complex of the cells (the tissue has an inside).
    #[default]
    Volume,
    /// A triangle complex over a one-cell-thick layer of cells, closed by the exterior on
    /// both sides (epidermis-only images, sheets, 1 to 3 cells; [`crate::draco::sheet`]).
    Sheet,
}

impl Reconstruction {
    /// The name used in reports: `volume` or `sheet`.
    pub fn name(self) -> &'static str {
        match self {
            Reconstruction::Volume => "volume",
            Reconstruction::Sheet => "sheet",
        }
    }
}

/// A cell of the image that is not in the mesh, with the reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnmeshedCell {
    /// The cell label.
    pub label: u32,
    /// Why it could not be meshed.
    pub reason: String,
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
    /// DRACO optimization parameters (its seed is replaced by [`DracoOptions::seed`]).
    pub optimize: OptimizeOptions,
    /// Layer aggregation parameters ([`Method::Layers`]).
    pub layers: LayerOptions,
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
            optimize: OptimizeOptions::default(),
            layers: LayerOptions::default(),
            dual: DualOptions::default(),
            triangulation: InterfaceTriangulation::Star,
            seed: 0,
        }
    }
}

/// Wall-clock time of each step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTimings {
    /// Delaunay tetrahedrization (layers: the aggregation).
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
    /// Image walls (label pairs with areas), read by the layer reconstruction.
    pub walls: &'a [Wall],
}

impl DracoInput<'_> {
    /// The layer of cell `label` (`None` when it is not a cell).
    pub fn cell_layer(&self, label: u32) -> Option<u8> {
        self.cells
            .binary_search_by_key(&label, |c| c.label)
            .ok()
            .map(|i| self.cells[i].layer)
    }
}

impl<'a> DracoInput<'a> {
    /// The input from a label volume and its analysis.
    pub fn new(volume: &'a LabelVolume, adjacency: &'a ImageAdjacency) -> Self {
        DracoInput {
            volume,
            cells: &adjacency.cells,
            corners: &adjacency.corners,
            walls: &adjacency.walls,
        }
    }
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
    /// Carving counts (zero for layers).
    pub carve_report: CarveReport,
    /// Optimization figures (DRACO only).
    pub optimize_report: Option<OptimizeReport>,
    /// Boundary cleaning after the optimization (DRACO) or the layer aggregation (layers).
    pub clean_report: Option<CarveReport>,
    /// Time per step.
    pub timings: StepTimings,
    /// The reconstruction used.
    pub reconstruction: Reconstruction,
    /// The sheet complex ([`Reconstruction::Sheet`]; `complex` then holds its cells and no
    /// tetrahedron).
    pub sheet: Option<SheetComplex>,
    /// Counts of the sheet complex's construction.
    pub sheet_report: Option<SheetReport>,
    /// Figures of the sheet optimization (DRACO on a sheet).
    pub sheet_optimize_report: Option<SheetOptimizeReport>,
    /// The image cells with at least one wall that are not in the mesh, with the reason
    /// (sorted by label).
    pub unmeshed: Vec<UnmeshedCell>,
    /// Cells the volume complex could not reach (a lobe of cells joined to the rest by
    /// too few corners), meshed apart by the sheet reconstruction; their walls with the
    /// other cells face the exterior (sorted).
    pub separate_cells: Vec<u32>,
}

/// The Delaunay adjacency complex of the cell barycenters (background skipped), with z
/// scaled by `z_scale` for the tetrahedrization only. Fails with `NoCells` below 4 cells or
/// when no tetrahedron exists (all cells coplanar). Cells sharing a barycenter with another
/// are in no tetrahedron (carving drops them).
pub fn delaunay_complex(
    cells: &[CellStats],
    background: u32,
    z_scale: f64,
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
    let mut tetrahedra = delaunay_3d(&scaled)?.tetrahedra;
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
pub fn spans_3d(points: &[Vec3]) -> bool {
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

/// Carving of the Delaunay complex `delaunay` against the tissue and corners of `input`
/// (fails with `NoCells` when no tetrahedron is left), then the cells left out attached
/// back onto its boundary ([`attach_cells_of`]).
pub fn carve_step(
    delaunay: &AdjacencyComplex,
    input: DracoInput,
    options: &DracoOptions,
) -> Result<(AdjacencyComplex, CarveReport)> {
    let (carved, mut report) = carve(delaunay, input.volume, input.corners, &options.carve)?;
    if carved.tetrahedra.is_empty() {
        return Err(no_tetrahedra_error("carving removed every tetrahedron"));
    }
    let (attached, count) = attach_cells_of(&carved, input, input.cells, &|_, _| true)?;
    report.attached_cells = count;
    Ok((attached, report))
}

/// Attaches the cells of `cells` with a wall that are missing from `complex` onto its
/// boundary (`draco::attach`) with the tetrahedra `accept` allows; returns the complex and
/// the number attached.
pub fn attach_cells_of(
    complex: &AdjacencyComplex,
    input: DracoInput,
    cells: &[CellStats],
    accept: &dyn Fn(u32, [u32; 3]) -> bool,
) -> Result<(AdjacencyComplex, usize)> {
    let anchors = anchor_corners(input);
    let cells = cells_placed_inside(input.volume, cells);
    let (attached, report) = attach_missing_cells(
        complex,
        &cells,
        input.walls,
        &anchors,
        input.volume.background(),
        accept,
    )?;
    Ok((attached, report.attached))
}

/// The corners that anchor the cells left out of a complex (`draco::attach`) and the dual
/// vertices (the cell-corner constraint of `draco::dual`): the image corners of `input` and
/// its box corners ([`box_corners`]: 3 cells meeting where the image box cuts the tissue,
/// the outside standing for the exterior), so that a cell cut by the box with no inner
/// corner is attached at the box, and the cut cells are closed on the box face; and for
/// the cells with walls and still no corner, their near corners ([`near_corners`]: four
/// labels within a few voxels).
pub fn anchor_corners(input: DracoInput) -> Vec<Corner> {
    let mut anchors = input.corners.to_vec();
    anchors.extend(box_corners(input.volume, input.corners));
    let background = input.volume.background();
    let anchored: HashSet<u32> = anchors.iter().flat_map(|c| c.labels).collect();
    let unanchored: Vec<u32> = walled_labels(input.walls, background)
        .into_iter()
        .filter(|l| !anchored.contains(l))
        .collect();
    anchors.extend(near_corners(input.volume, &unanchored));
    anchors
}

/// The carved Delaunay complex of the cells (the Voronoi-Star complex and the starting
/// point of DRACO): [`placed_delaunay`] then [`carve_step`].
pub fn carved_delaunay(
    input: DracoInput,
    options: &DracoOptions,
) -> Result<(AdjacencyComplex, CarveReport)> {
    let delaunay = placed_delaunay(input, options)?;
    carve_step(&delaunay, input, options)
}

/// [`delaunay_complex`] of the cells of `input` at their positions in the complex
/// ([`cells_placed_inside`]: the barycenters, or for a connected cell whose barycenter lies
/// in another label its voxel nearest to it).
pub fn placed_delaunay(input: DracoInput, options: &DracoOptions) -> Result<AdjacencyComplex> {
    delaunay_complex(
        &cells_placed_inside(input.volume, input.cells),
        input.volume.background(),
        options.delaunay_z_scale,
    )
}

/// DRACO: optimizes `complex` against the image corners of `input` (seed
/// [`DracoOptions::seed`]), then cleans its boundary so that it can be dualized. Returns the
/// optimized complex, the optimization figures and the cleaning counts. Cancellable
/// through `progress`; `complex` is not modified.
pub fn optimize_step(
    complex: &AdjacencyComplex,
    input: DracoInput,
    options: &DracoOptions,
    progress: &Progress,
) -> Result<(AdjacencyComplex, OptimizeReport, CarveReport)> {
    let corners: Vec<[u32; 4]> = input.corners.iter().map(|c| c.labels).collect();
    let optimize_options = OptimizeOptions {
        seed: options.seed,
        ..options.optimize.clone()
    };
    let pairs = image_pairs(input, optimize_options.pair_wall_area);
    let background = input.volume.background();
    let (optimized, report) = optimize_with_targets(
        complex,
        &corners,
        &pairs,
        background,
        &optimize_options,
        progress,
    )?;
    let (cleaned, mut clean) = clean_boundary(&optimized)?;
    if cleaned.tetrahedra.is_empty() {
        return Err(no_tetrahedra_error("the optimization left no tetrahedron"));
    }
    let (attached, count) = attach_cells_of(&cleaned, input, input.cells, &|_, _| true)?;
    clean.attached_cells = count;
    Ok((attached, report, clean))
}

/// The image pairs of the pair term ([`OptimizeOptions::omega_pairs`]) besides the corner
/// pairs: adjacent, the walls of `input` of at least `min_area` µm²; neutral, each cell of
/// its box corners ([`box_corners`]) with the background: a cell cut by the image box is
/// closed by the exterior there, which the image cannot see. Rewarding those (as adjacent)
/// puts more cells of the tiled crops on the hull (ovule cell 2-adjacency 0.76 → 0.69);
/// penalising them (as for other cells) pushes cells off it until cleaning drops them.
pub fn image_pairs(input: DracoInput, min_area: f64) -> PairTargets {
    let adjacent: Vec<[u32; 2]> = input
        .walls
        .iter()
        .filter(|w| w.area >= min_area)
        .map(|w| w.labels)
        .collect();
    let background = input.volume.background();
    let mut neutral = Vec::new();
    for c in box_corners(input.volume, input.corners) {
        for l in c.labels.into_iter().filter(|&l| l != background) {
            neutral.push([background.min(l), background.max(l)]);
        }
    }
    neutral.sort_unstable();
    neutral.dedup();
    PairTargets { adjacent, neutral }
}

/// The L1–L2 tetrahedra complex of the layer reconstruction
/// ([`layered_tetrahedra_complex_from`] over the cells, walls and corners of `input`,
/// weights [`DracoOptions::layers`]), its boundary cleaned so that it can be dualized.
/// Fails with `NoCells` when L1 or L2 is empty or no tetrahedron is grown.
pub fn layered_complex(
    input: DracoInput,
    options: &DracoOptions,
) -> Result<(AdjacencyComplex, CarveReport)> {
    let grown =
        layered_tetrahedra_complex_from(input.cells, input.walls, input.corners, &options.layers)?;
    if grown.tetrahedra.is_empty() {
        return Err(no_tetrahedra_error(
            "the layer aggregation grew no tetrahedron",
        ));
    }
    let (cleaned, mut report) = clean_boundary(&grown)?;
    if cleaned.tetrahedra.is_empty() {
        return Err(no_tetrahedra_error(
            "cleaning the layer complex left no tetrahedron",
        ));
    }
    let layered: Vec<CellStats> = input
        .cells
        .iter()
        .filter(|c| c.layer == 1 || c.layer == 2)
        .cloned()
        .collect();
    let layer = |l: u32| input.cell_layer(l).unwrap_or(0);
    let spans_both = |c: u32, t: [u32; 3]| t.iter().any(|&x| layer(x) != layer(c));
    let (attached, count) = attach_cells_of(&cleaned, input, &layered, &spans_both)?;
    report.attached_cells = count;
    Ok((attached, report))
}

/// Dualizes `complex` (against the tissue and corners of `input`) and triangulates its
/// interfaces; the mesh is checked against `mesh::invariants` before it is returned.
pub fn dual_mesh(
    complex: &AdjacencyComplex,
    input: DracoInput,
    options: &DracoOptions,
) -> Result<(DualComplex, TissueMesh)> {
    let mut timings = StepTimings::default();
    dual_mesh_timed(complex, input, options, &Progress::none(), &mut timings)
}

/// [`dual_mesh`] reporting its steps to `progress` and timing them into `timings`.
fn dual_mesh_timed(
    complex: &AdjacencyComplex,
    input: DracoInput,
    options: &DracoOptions,
    progress: &Progress,
    timings: &mut StepTimings,
) -> Result<(DualComplex, TissueMesh)> {
    progress.report("dualize", 0.0)?;
    let dual = timed(&mut timings.dual, || {
        dualize(complex, input.volume, &anchor_corners(input), &options.dual)
    })?;
    let mesh = triangulated(&dual, options, progress, timings)?;
    Ok((dual, mesh))
}

/// The triangle mesh of the interfaces of `dual`, checked against `mesh::invariants`
/// (the "triangulate" step of both reconstructions).
fn triangulated(
    dual: &DualComplex,
    options: &DracoOptions,
    progress: &Progress,
    timings: &mut StepTimings,
) -> Result<TissueMesh> {
    progress.report("triangulate", 0.0)?;
    timed(&mut timings.triangulate, || {
        let mesh = triangulate(dual, options.triangulation)?;
        crate::mesh::invariants::check(&mesh)?;
        Ok(mesh)
    })
}

/// Runs `f`, adding its wall-clock time to `slot`.
fn timed<T>(slot: &mut Duration, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let value = f();
    *slot += start.elapsed();
    value
}

/// The adjacency complex to dualize, with its reports.
type ComplexSteps = (
    AdjacencyComplex,
    CarveReport,
    Option<OptimizeReport>,
    Option<CarveReport>,
);

/// The complex steps of `options.method`, timed into `timings`.
fn complex_steps(
    input: DracoInput,
    options: &DracoOptions,
    progress: &Progress,
    timings: &mut StepTimings,
) -> Result<ComplexSteps> {
    if options.method == Method::Layers {
        progress.report("layers", 0.0)?;
        let (complex, clean) = timed(&mut timings.delaunay, || layered_complex(input, options))?;
        return Ok((complex, CarveReport::default(), None, Some(clean)));
    }
    progress.report("delaunay", 0.0)?;
    let delaunay = timed(&mut timings.delaunay, || placed_delaunay(input, options))?;
    progress.report("carve", 0.0)?;
    let (carved, carve_report) =
        timed(&mut timings.carve, || carve_step(&delaunay, input, options))?;
    progress.report("optimize", 0.0)?;
    if options.method == Method::Voronoi {
        return Ok((carved, carve_report, None, None));
    }
    let (complex, report, clean) = timed(&mut timings.optimize, || {
        optimize_step(&carved, input, options, progress)
    })?;
    Ok((complex, carve_report, Some(report), Some(clean)))
}

/// The reconstruction of the tissue of `input` with `method`: [`Reconstruction::Sheet`]
/// when [`is_sheet`] says it is one cell thick (or has fewer than 4 cells, or coplanar
/// barycenters), and for [`Method::Layers`] when the image has L1 cells but no L2;
/// [`Reconstruction::Volume`] otherwise.
pub fn reconstruction_for(input: DracoInput, method: Method) -> Reconstruction {
    let background = input.volume.background();
    if is_sheet(input.cells, input.walls, input.corners, background) {
        return Reconstruction::Sheet;
    }
    let has = |layer: u8| {
        input
            .cells
            .iter()
            .any(|c| c.label != background && c.layer == layer)
    };
    if method == Method::Layers && has(1) && !has(2) {
        return Reconstruction::Sheet;
    }
    Reconstruction::Volume
}

/// The sheet complex of the tissue of `input` ([`crate::draco::sheet`]): triangles grown
/// geometrically (Voronoi) or from the walls (DRACO, layers), for DRACO optimized against
/// the L1 corners (seed [`DracoOptions::seed`]), then the cells in no triangle attached.
pub fn sheet_step(
    input: DracoInput,
    options: &DracoOptions,
) -> Result<(SheetComplex, SheetReport, Option<SheetOptimizeReport>)> {
    let mut timings = StepTimings::default();
    sheet_step_timed(input, options, &Progress::none(), &mut timings)
}

/// [`sheet_step`] timed into `timings` (growth and attachment as `delaunay`, the flips as
/// `optimize`).
fn sheet_step_timed(
    input: DracoInput,
    options: &DracoOptions,
    progress: &Progress,
    timings: &mut StepTimings,
) -> Result<(SheetComplex, SheetReport, Option<SheetOptimizeReport>)> {
    let background = input.volume.background();
    let growth = if options.method == Method::Voronoi {
        SheetGrowth::Geometry
    } else {
        SheetGrowth::Walls
    };
    progress.report("sheet", 0.0)?;
    let (mut sheet, mut report) = timed(&mut timings.delaunay, || {
        let maximal_distance = options.carve.maximal_distance.unwrap_or_else(|| {
            let cells: Vec<&CellStats> = input
                .cells
                .iter()
                .filter(|c| c.label != background)
                .collect();
            let complex = AdjacencyComplex {
                labels: cells.iter().map(|c| c.label).collect(),
                positions: cells.iter().map(|c| c.barycenter).collect(),
                tetrahedra: Vec::new(),
            };
            super::carve::corner_pair_distance_percentile(&complex, input.corners, background)
        });
        grow_sheet(
            input.cells,
            input.walls,
            input.corners,
            input.volume,
            growth,
            &options.layers,
            maximal_distance,
        )
    })?;
    let optimize_report = if options.method == Method::Draco {
        progress.report("optimize", 0.0)?;
        let optimize = OptimizeOptions {
            seed: options.seed,
            ..options.optimize.clone()
        };
        Some(timed(&mut timings.optimize, || {
            optimize_sheet(
                &mut sheet,
                input.walls,
                input.corners,
                background,
                &optimize,
            )
        }))
    } else {
        None
    };
    timed(&mut timings.delaunay, || {
        attach_cells(
            &mut sheet,
            input.walls,
            input.corners,
            background,
            &mut report,
        )
    });
    Ok((sheet, report, optimize_report))
}

/// Dualizes the sheet complex `sheet` against `input` ([`dualize_sheet`]) and triangulates
/// its interfaces; the mesh is checked against `mesh::invariants` before it is returned.
pub fn sheet_mesh(
    sheet: &SheetComplex,
    input: DracoInput,
    options: &DracoOptions,
) -> Result<(DualComplex, TissueMesh)> {
    let mut timings = StepTimings::default();
    sheet_mesh_timed(sheet, input, options, &Progress::none(), &mut timings)
}

fn sheet_mesh_timed(
    sheet: &SheetComplex,
    input: DracoInput,
    options: &DracoOptions,
    progress: &Progress,
    timings: &mut StepTimings,
) -> Result<(DualComplex, TissueMesh)> {
    progress.report("dualize", 0.0)?;
    let dual = timed(&mut timings.dual, || {
        dualize_sheet(sheet, input.cells, input.walls, input.volume, &options.dual)
    })?;
    let mesh = triangulated(&dual, options, progress, timings)?;
    Ok((dual, mesh))
}

/// The image cells (with at least one wall to another label) missing from `mesh`, each
/// with the reason: outside L1 and L2 for the layer reconstruction (`layers_only`), else
/// why `draco::attach` could not attach it to `complex`.
pub fn unmeshed_cells(
    input: DracoInput,
    mesh: &TissueMesh,
    complex: &AdjacencyComplex,
    layers_only: bool,
) -> Vec<UnmeshedCell> {
    let background = input.volume.background();
    let anchors = anchor_corners(input);
    let meshed = mesh.topology().cell_labels;
    let mut in_complex: Vec<u32> = complex.labels.clone();
    in_complex.sort_unstable();
    walled_labels(input.walls, background)
        .into_iter()
        .filter(|l| meshed.binary_search(l).is_err())
        .map(|label| UnmeshedCell {
            label,
            reason: if in_complex.binary_search(&label).is_ok() {
                "in the adjacency complex but not in its dual".to_string()
            } else if layers_only && input.cell_layer(label).is_none_or(|l| l == 0) {
                "not in L1 or L2 (the layer reconstruction meshes the two outer layers)".to_string()
            } else {
                unattached_reason(label, complex, input.walls, &anchors, background).to_string()
            },
        })
        .collect()
}

/// Runs the pipeline: Delaunay → carve → (DRACO: optimize, clean) → dualize → triangulate,
/// or for [`Method::Layers`] layer aggregation → dualize → triangulate; or, for a sheet
/// ([`reconstruction_for`]; also when the volume reconstruction is left with no
/// tetrahedron), the sheet complex → dualize → triangulate. The mesh is checked against
/// `mesh::invariants` before it is returned.
pub fn reconstruct(
    input: DracoInput,
    options: &DracoOptions,
    progress: &Progress,
) -> Result<DracoOutput> {
    let mut timings = StepTimings::default();
    if reconstruction_for(input, options.method) == Reconstruction::Volume {
        match complex_steps(input, options, progress, &mut timings) {
            Ok((complex, carve_report, optimize_report, clean_report)) => {
                let (dual, mesh) =
                    dual_mesh_timed(&complex, input, options, progress, &mut timings)?;
                let mut mesh = mesh;
                let mut unmeshed =
                    unmeshed_cells(input, &mesh, &complex, options.method == Method::Layers);
                let separate_cells = if options.method == Method::Layers {
                    Vec::new()
                } else {
                    mesh_apart(
                        input,
                        options,
                        progress,
                        &mut timings,
                        &mut mesh,
                        &mut unmeshed,
                    )?
                };
                progress.report("done", 1.0)?;
                return Ok(DracoOutput {
                    complex,
                    dual,
                    mesh,
                    carve_report,
                    optimize_report,
                    clean_report,
                    timings,
                    reconstruction: Reconstruction::Volume,
                    sheet: None,
                    sheet_report: None,
                    sheet_optimize_report: None,
                    unmeshed,
                    separate_cells,
                });
            }
            Err(e) if e.kind == ErrorKind::NoCells && options.method != Method::Layers => {
                timings = StepTimings::default();
            }
            Err(e) => return Err(e),
        }
    }
    let (sheet, sheet_report, sheet_optimize_report) =
        sheet_step_timed(input, options, progress, &mut timings)?;
    let (dual, mesh) = sheet_mesh_timed(&sheet, input, options, progress, &mut timings)?;
    progress.report("done", 1.0)?;
    let complex = AdjacencyComplex {
        labels: sheet.labels.clone(),
        positions: sheet.positions.clone(),
        tetrahedra: Vec::new(),
    };
    let unmeshed = unmeshed_cells(input, &mesh, &complex, false);
    Ok(DracoOutput {
        complex,
        dual,
        mesh,
        carve_report: CarveReport::default(),
        optimize_report: None,
        clean_report: None,
        timings,
        reconstruction: Reconstruction::Sheet,
        sheet: Some(sheet),
        sheet_report: Some(sheet_report),
        sheet_optimize_report,
        unmeshed,
        separate_cells: Vec::new(),
    })
}

/// Meshes apart, with the sheet reconstruction, the clusters of `unmeshed` cells
/// (connected by walls) that have at least one image corner: a lobe of cells the volume
/// complex could not reach. Their meshes are added to `mesh` (their walls with the rest
/// of the tissue face the exterior) when the union passes the mesh invariants, and they
/// leave `unmeshed`. Returns their labels.
fn mesh_apart(
    input: DracoInput,
    options: &DracoOptions,
    progress: &Progress,
    timings: &mut StepTimings,
    mesh: &mut TissueMesh,
    unmeshed: &mut Vec<UnmeshedCell>,
) -> Result<Vec<u32>> {
    let background = input.volume.background();
    let left: Vec<u32> = unmeshed.iter().map(|u| u.label).collect();
    if left.is_empty() {
        return Ok(Vec::new());
    }
    let index = |l: u32| left.binary_search(&l).ok();
    let mut parent: Vec<usize> = (0..left.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for w in input.walls {
        if let (Some(a), Some(b)) = (index(w.labels[0]), index(w.labels[1])) {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let mut anchored = vec![false; left.len()];
    for c in input.corners {
        for &l in &c.labels {
            if let Some(i) = index(l) {
                let r = root(&mut parent, i);
                anchored[r] = true;
            }
        }
    }
    let chosen: Vec<u32> = (0..left.len())
        .filter(|&i| anchored[root(&mut parent, i)])
        .map(|i| left[i])
        .collect();
    if chosen.is_empty() {
        return Ok(Vec::new());
    }
    let keep = |l: u32| l == background || chosen.binary_search(&l).is_ok();
    let cells: Vec<CellStats> = input
        .cells
        .iter()
        .filter(|c| chosen.binary_search(&c.label).is_ok())
        .cloned()
        .collect();
    let walls: Vec<Wall> = input
        .walls
        .iter()
        .filter(|w| w.labels.iter().all(|&l| keep(l)))
        .cloned()
        .collect();
    let corners: Vec<Corner> = input
        .corners
        .iter()
        .filter(|c| c.labels.iter().all(|&l| keep(l)))
        .cloned()
        .collect();
    let part = DracoInput {
        volume: input.volume,
        cells: &cells,
        corners: &corners,
        walls: &walls,
    };
    let (sheet, _, _) = sheet_step_timed(part, options, progress, timings)?;
    let (_, apart) = sheet_mesh_timed(&sheet, part, options, progress, timings)?;
    let mut union = mesh.clone();
    let offset = union.vertices.len() as u32;
    union.vertices.extend(&apart.vertices);
    union
        .triangles
        .extend(apart.triangles.iter().map(|t| t.map(|v| v + offset)));
    union.triangle_cells.extend(&apart.triangle_cells);
    if crate::mesh::invariants::check(&union).is_err() {
        return Ok(Vec::new());
    }
    *mesh = union;
    unmeshed.retain(|u| chosen.binary_search(&u.label).is_err());
    Ok(chosen)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{AnalysisOptions, analyze};
    use crate::image::synth::{SphereParams, SynthParams, dome_tissue, sphere_tissue};

    fn layer_options() -> DracoOptions {
        DracoOptions {
            method: Method::Layers,
            ..DracoOptions::default()
        }
    }

    /// Runs the layer method on `volume` and checks the result: every meshed cell is L1 or
    /// L2, every tetrahedron spans both layers, the mesh cells are the complex's cells.
    /// Returns (cells with a layer, cells meshed).
    fn check_layer_method(volume: &LabelVolume) -> (usize, usize) {
        let adjacency = analyze(volume, &AnalysisOptions::default(), &Progress::none()).unwrap();
        let input = DracoInput::new(volume, &adjacency);
        let options = layer_options();
        let out = reconstruct(input, &options, &Progress::none())
            .expect("the dual of the layer complex is a valid mesh");
        let layer = |v: u32| {
            adjacency
                .cell(out.complex.labels[v as usize])
                .unwrap()
                .layer
        };
        assert!(out.complex.labels.iter().all(|&l| {
            let layer = adjacency.cell(l).unwrap().layer;
            layer == 1 || layer == 2
        }));
        for t in &out.complex.tetrahedra {
            let l1 = t.iter().filter(|&&v| layer(v) == 1).count();
            assert!((1..=3).contains(&l1), "tetrahedron {t:?} within one layer");
        }
        let mut mesh_cells: Vec<u32> = out.mesh.topology().cell_labels.clone();
        mesh_cells.sort_unstable();
        let mut complex_cells = out.complex.labels.clone();
        complex_cells.sort_unstable();
        assert_eq!(mesh_cells, complex_cells);
        let layered = adjacency.cells.iter().filter(|c| c.layer > 0).count();
        (layered, out.complex.labels.len())
    }

    #[test]
    fn layer_method_meshes_the_two_shells_of_a_layered_sphere() {
        let volume = sphere_tissue(&SphereParams {
            n_layers: 2,
            ..SphereParams::default()
        })
        .unwrap()
        .volume;
        let (layered, meshed) = check_layer_method(&volume);
        assert_eq!(meshed, layered, "every L1 and L2 cell is meshed");
    }

    #[test]
    fn layer_method_is_valid_on_a_dome_with_an_epidermis() {
        let params = SynthParams {
            l1_thickness: 0.6 * SynthParams::default().cell_size,
            ..SynthParams::default()
        };
        let volume = dome_tissue(&params).unwrap().volume;
        let (layered, meshed) = check_layer_method(&volume);
        // Every L1 and L2 cell (46 of 46 when this check was tightened from 75 %).
        assert_eq!(meshed, layered, "{meshed} of {layered} layer cells meshed");
    }
}
