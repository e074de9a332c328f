//! `dracostem_complex`: the adjacency complex of a tissue (cells as vertices at their
//! barycenters, tetrahedra as label 4-tuples), so that the pipeline can be run step by
//! step: Delaunay + carving or layer aggregation → (DRACO optimization) → dualization.
//!
//! Ownership: a complex owns a copy of its complex; it does not keep its tissue, but
//! records the tissue's id, and the steps that need the image (optimize, dualize) take the
//! tissue again and refuse any other one.

use super::ffi::{self, CallResult, Failure, HandleType};
use super::mesh::{PipelineReport, dracostem_mesh, pipeline_mesh_handle};
use super::options::{self, dracostem_options};
use super::progress::{CProgress, dracostem_progress_fn};
use super::status::dracostem_status;
use super::tissue::{TissueValue, dracostem_tissue};
use crate::draco::AdjacencyComplex;
use crate::draco::carve::CarveReport;
use crate::draco::layers::layer_triangle_complex_from;
use crate::draco::optimize::OptimizeReport;
use crate::draco::pipeline::{
    Reconstruction, carved_delaunay, dual_mesh, layered_complex, optimize_step, unmeshed_cells,
};
use crate::progress::Progress;
use std::ffi::{c_char, c_void};

/// An adjacency complex of the cells of one tissue. Created by `dracostem_tissue_delaunay`
/// or `dracostem_tissue_layer_complex`, changed by `dracostem_complex_optimize`, freed by
/// `dracostem_complex_free`.
pub struct dracostem_complex {
    _private: [u8; 0],
}

/// How a complex was built, in `dracostem_complex_summary::kind`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dracostem_complex_kind {
    /// The carved Delaunay complex of the cell barycenters (`dracostem_tissue_delaunay`).
    Delaunay = 0,
    /// The L1–L2 tetrahedra complex (`dracostem_tissue_layer_complex`).
    Layers = 1,
}

/// The value behind a `dracostem_complex` handle.
pub(crate) struct ComplexValue {
    /// Id of the tissue the complex was built from.
    tissue_id: u64,
    kind: dracostem_complex_kind,
    complex: AdjacencyComplex,
    /// Sorted cell labels of each tetrahedron (the borrowed view).
    label_tetrahedra: Vec<[u32; 4]>,
    /// Counts of the carving (Delaunay) or of the boundary cleaning (layers).
    build_report: CarveReport,
    /// Figures of the optimizations run so far: summed over runs except the matched
    /// corners (first before, last after).
    optimize_report: Option<OptimizeReport>,
    optimize_runs: u32,
    /// Boundary cleaning after the optimizations, summed.
    clean_report: CarveReport,
}

impl ComplexValue {
    fn new(
        tissue: &TissueValue,
        kind: dracostem_complex_kind,
        complex: AdjacencyComplex,
        build_report: CarveReport,
    ) -> Self {
        ComplexValue {
            tissue_id: tissue.id,
            kind,
            label_tetrahedra: label_tetrahedra(&complex),
            complex,
            build_report,
            optimize_report: None,
            optimize_runs: 0,
            clean_report: CarveReport::default(),
        }
    }

    /// Fails unless `tissue` is the tissue this complex was built from.
    fn check_tissue(&self, tissue: &TissueValue) -> CallResult<()> {
        if tissue.id == self.tissue_id {
            Ok(())
        } else {
            Err(Failure::invalid(
                "argument `tissue` is not the tissue the complex was built from",
            ))
        }
    }

    /// Replaces the complex by its optimization.
    fn set_optimized(
        &mut self,
        complex: AdjacencyComplex,
        report: OptimizeReport,
        clean: CarveReport,
    ) {
        self.label_tetrahedra = label_tetrahedra(&complex);
        self.complex = complex;
        self.optimize_report = Some(match self.optimize_report.take() {
            None => report,
            Some(previous) => OptimizeReport {
                steps: previous.steps + report.steps,
                edge_removals: previous.edge_removals + report.edge_removals,
                triangle_flips: previous.triangle_flips + report.triangle_flips,
                matched_corners: (previous.matched_corners.0, report.matched_corners.1),
                corners: report.corners,
            },
        });
        self.optimize_runs += 1;
        self.clean_report.carved_tetrahedra += clean.carved_tetrahedra;
        self.clean_report.cleaned_tetrahedra += clean.cleaned_tetrahedra;
        self.clean_report.dropped_cells += clean.dropped_cells;
    }
}

/// The cell labels of each tetrahedron, ascending.
fn label_tetrahedra(complex: &AdjacencyComplex) -> Vec<[u32; 4]> {
    complex
        .tetrahedra
        .iter()
        .map(|t| {
            let mut labels = t.map(|v| complex.labels[v as usize]);
            labels.sort_unstable();
            labels
        })
        .collect()
}

impl HandleType for dracostem_complex {
    type Inner = ComplexValue;
    const TAG: u64 = 0x4452_4143_4350_5831; // "DRACCPX1"
    const NAME: &'static str = "dracostem_complex";
}

/// Counts and step figures of a complex, filled by `dracostem_complex_info`. The
/// optimization figures are 0 until `dracostem_complex_optimize` succeeds; after several
/// runs they are summed (the matched corners: before the first, after the last).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct dracostem_complex_summary {
    /// Number of cells (vertices) of the complex.
    pub cell_count: u64,
    /// Number of tetrahedra.
    pub tetrahedron_count: u64,
    /// A `dracostem_complex_kind` value.
    pub kind: u32,
    /// Number of successful `dracostem_complex_optimize` calls.
    pub optimize_runs: u32,
    /// Tetrahedra removed by the carving criteria (Delaunay complexes).
    pub carved_tetrahedra: u64,
    /// Tetrahedra removed to make the boundary manifold when the complex was built.
    pub cleaned_tetrahedra: u64,
    /// Cells left in no tetrahedron when the complex was built (not in the complex).
    pub dropped_cells: u64,
    /// Temperature steps of the annealing.
    pub optimize_steps: u64,
    /// Accepted edge removals.
    pub edge_removals: u64,
    /// Accepted 2→3 triangle flips.
    pub triangle_flips: u64,
    /// Image corner 4-tuples matched by a tetrahedron before the optimization.
    pub matched_corners_before: u64,
    /// Image corner 4-tuples matched after the annealing (before the final cleaning).
    pub matched_corners_after: u64,
    /// Image corner 4-tuples whose labels are all in the complex.
    pub corner_count: u64,
    /// Tetrahedra removed by the boundary cleaning after the optimization.
    pub optimize_cleaned_tetrahedra: u64,
    /// Cells dropped by the boundary cleaning after the optimization.
    pub optimize_dropped_cells: u64,
}

fn summary(value: &ComplexValue) -> dracostem_complex_summary {
    let optimize = value.optimize_report.clone().unwrap_or_default();
    dracostem_complex_summary {
        cell_count: value.complex.labels.len() as u64,
        tetrahedron_count: value.complex.tetrahedra.len() as u64,
        kind: value.kind as u32,
        optimize_runs: value.optimize_runs,
        carved_tetrahedra: value.build_report.carved_tetrahedra as u64,
        cleaned_tetrahedra: value.build_report.cleaned_tetrahedra as u64,
        dropped_cells: value.build_report.dropped_cells as u64,
        optimize_steps: optimize.steps as u64,
        edge_removals: optimize.edge_removals as u64,
        triangle_flips: optimize.triangle_flips as u64,
        matched_corners_before: optimize.matched_corners.0 as u64,
        matched_corners_after: optimize.matched_corners.1 as u64,
        corner_count: optimize.corners as u64,
        optimize_cleaned_tetrahedra: value.clean_report.cleaned_tetrahedra as u64,
        optimize_dropped_cells: value.clean_report.dropped_cells as u64,
    }
}

/// Builds the carved Delaunay complex of the tissue's cell barycenters (the Voronoi-Star
/// complex, and the starting point of DRACO) into a new complex in `*out`. `options` may
/// be NULL (its `method` is ignored) and receives the error message (fewer than 4 cells,
/// or nothing left after carving: `DRACOSTEM_STATUS_NO_CELLS`). Free the complex with
/// `dracostem_complex_free`; the tissue must outlive the steps that take it again.
///
/// # Safety
/// `tissue` must be a live tissue; `options` NULL or live; `out` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_delaunay(
    tissue: *const dracostem_tissue,
    options: *const dracostem_options,
    out: *mut *mut dracostem_complex,
) -> dracostem_status {
    ffi::call("dracostem_tissue_delaunay", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        let out = ffi::Out::new(out, "out")?;
        let (complex, report) = carved_delaunay(t.input(), &values.draco_options())?;
        let value = ComplexValue::new(t, dracostem_complex_kind::Delaunay, complex, report);
        out.write(ffi::new_handle::<dracostem_complex>(value));
        Ok(())
    })
}

/// The 2D triangle complex of one cell layer (`layer` 1 = L1, 2 = L2), grown from the
/// image walls between that layer's cells (reference `layer_triangle_topomesh_construction`,
/// weights from the options): each triangle is 3 cell labels, sorted ascending, triangles
/// sorted. Copied into the caller's buffer `triangles`, which holds `capacity` triangles
/// (3·`capacity` labels); `*count` receives the number of triangles. A NULL `triangles`
/// with capacity 0 is a size query; a smaller buffer gives `DRACOSTEM_STATUS_BUFFER_TOO_SMALL`
/// with `*count` set (the size-query exception to "out-params only on success") and the
/// buffer untouched. `layer` other than 1 or 2: `DRACOSTEM_STATUS_INVALID_ARGUMENT` (the
/// message names the value given); fewer than 3 cells in the layer:
/// `DRACOSTEM_STATUS_NO_CELLS`. `options` may be NULL and receives the error message.
///
/// # Safety
/// `tissue` must be a live tissue; `options` NULL or live; `triangles` NULL or writable for
/// 3·`capacity` labels; `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_layer_triangles(
    tissue: *const dracostem_tissue,
    layer: u32,
    options: *const dracostem_options,
    triangles: *mut u32,
    capacity: usize,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_tissue_layer_triangles", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        let count = ffi::Out::new(count, "count")?;
        let layer = match layer {
            1 | 2 => layer as u8,
            _ => {
                return Err(Failure::invalid(format!(
                    "layer must be 1 or 2, got {layer}"
                )));
            }
        };
        let draco = values.draco_options();
        let input = t.input();
        let complex = layer_triangle_complex_from(input.cells, input.walls, layer, &draco.layers)?;
        let flat: Vec<u32> = complex
            .triangles
            .iter()
            .flat_map(|tri| tri.map(|v| complex.labels[v as usize]))
            .collect();
        let elements = capacity.checked_mul(3).ok_or_else(|| {
            Failure::new(
                dracostem_status::InvalidArgument,
                format!("capacity {capacity} overflows"),
            )
        })?;
        let copied = ffi::copy_to_caller(
            &flat,
            triangles,
            elements,
            std::ptr::null_mut(),
            "triangles",
        );
        let sized = match &copied {
            Ok(()) => true,
            Err(failure) => failure.status == dracostem_status::BufferTooSmall,
        };
        if sized {
            count.write(complex.triangles.len());
        }
        copied
    })
}

/// Builds the L1–L2 tetrahedra complex of the layer reconstruction (tetrahedra over the L1
/// and L2 cells, each spanning both layers, grown from the image walls and corners; its
/// boundary cleaned) into a new complex in `*out`. Its dual (`dracostem_complex_dualize`)
/// meshes the L1 and L2 cells only; their walls towards the inner cells face the exterior
/// label. L1 or L2 empty (e.g. every cell at the stack margin): `DRACOSTEM_STATUS_NO_CELLS`.
/// `options` may be NULL and receives the error message.
///
/// # Safety
/// `tissue` must be a live tissue; `options` NULL or live; `out` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_layer_complex(
    tissue: *const dracostem_tissue,
    options: *const dracostem_options,
    out: *mut *mut dracostem_complex,
) -> dracostem_status {
    ffi::call("dracostem_tissue_layer_complex", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        let out = ffi::Out::new(out, "out")?;
        let (complex, report) = layered_complex(t.input(), &values.draco_options())?;
        let value = ComplexValue::new(t, dracostem_complex_kind::Layers, complex, report);
        out.write(ffi::new_handle::<dracostem_complex>(value));
        Ok(())
    })
}

/// DRACO: optimizes the complex in place against the image corners of `tissue` (the tissue
/// it was built from, else `DRACOSTEM_STATUS_INVALID_ARGUMENT`), then cleans its boundary.
/// `options` (may be NULL) gives the `seed` and `optimize_cycles`, and receives the error
/// message. `progress` may be NULL; returning 0 cancels (`DRACOSTEM_STATUS_CANCELLED`). On
/// any failure or cancellation the complex is left unchanged. Only Delaunay complexes can be
/// optimized (a layer complex: `DRACOSTEM_STATUS_INVALID_ARGUMENT`); optimizing again runs
/// more cycles. Invalidates the borrowed views of the complex.
///
/// # Safety
/// `complex` and `tissue` must be live; `options` NULL or live; `progress` NULL or a valid
/// function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_complex_optimize(
    complex: *mut dracostem_complex,
    tissue: *const dracostem_tissue,
    options: *const dracostem_options,
    progress: dracostem_progress_fn,
    userdata: *mut c_void,
) -> dracostem_status {
    ffi::call("dracostem_complex_optimize", |sinks| {
        let value = sinks.subject_mut(ffi::handle_mut(complex, "complex")?);
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        value.check_tissue(t)?;
        if value.kind != dracostem_complex_kind::Delaunay {
            return Err(Failure::invalid(
                "only a Delaunay complex (dracostem_tissue_delaunay) can be optimized",
            ));
        }
        let reporter = CProgress::new(progress, userdata);
        let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
        let progress = Progress::new(&callback);
        let draco = values.draco_options();
        let (optimized, report, clean) =
            optimize_step(&value.complex, t.input(), &draco, &progress)?;
        value.set_optimized(optimized, report, clean);
        Ok(())
    })
}

/// Fills `*info` with the counts of the complex and the figures of its steps.
///
/// # Safety
/// `complex` must be a live complex; `info` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_complex_info(
    complex: *const dracostem_complex,
    info: *mut dracostem_complex_summary,
) -> dracostem_status {
    ffi::call("dracostem_complex_info", |sinks| {
        let value = sinks.subject(ffi::handle_ref(complex, "complex")?);
        let out = ffi::Out::new(info, "info")?;
        out.write(summary(value));
        Ok(())
    })
}

/// Borrowed view of the tetrahedra as cell-label 4-tuples: `*labels` receives
/// 4·`*count` labels, each tuple ascending. Valid until the complex is changed
/// (`dracostem_complex_optimize`) or freed.
///
/// # Safety
/// `complex` must be a live complex; `labels` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_complex_tetrahedra(
    complex: *const dracostem_complex,
    labels: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_complex_tetrahedra", |sinks| {
        let value = sinks.subject(ffi::handle_ref(complex, "complex")?);
        let tets = &value.label_tetrahedra;
        ffi::view(tets.as_flattened(), tets.len(), labels, count)
    })
}

/// Borrowed views of the cells of the complex: `*labels` receives `*count` labels
/// (ascending), `*positions` (may be NULL if not wanted) 3·`*count` doubles, the position
/// of each cell's vertex (its image barycenter, µm). Valid until the complex is changed
/// (`dracostem_complex_optimize`) or freed.
///
/// # Safety
/// `complex` must be a live complex; `labels` and `count` writable; `positions` NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_complex_cells(
    complex: *const dracostem_complex,
    labels: *mut *const u32,
    positions: *mut *const f64,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_complex_cells", |sinks| {
        let value = sinks.subject(ffi::handle_ref(complex, "complex")?);
        let c = &value.complex;
        ffi::view(&c.labels, c.labels.len(), labels, count)?;
        ffi::write_optional(positions, c.positions.as_flattened().as_ptr());
        Ok(())
    })
}

/// Dualizes the complex against `tissue` (the tissue it was built from, else
/// `DRACOSTEM_STATUS_INVALID_ARGUMENT`) and triangulates the interfaces (`options`, may be
/// NULL: `triangulation` star or cdt; receives the error message), then checks every mesh
/// invariant (`DRACOSTEM_STATUS_ALGORITHM` if one fails). `*out` receives a new mesh, as
/// from `dracostem_tissue_mesh` (free it with `dracostem_mesh_free`); the complex is not
/// changed.
///
/// # Safety
/// `complex` and `tissue` must be live; `options` NULL or live; `out` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_complex_dualize(
    complex: *const dracostem_complex,
    tissue: *const dracostem_tissue,
    options: *const dracostem_options,
    out: *mut *mut dracostem_mesh,
) -> dracostem_status {
    ffi::call("dracostem_complex_dualize", |sinks| {
        let value = sinks.subject(ffi::handle_ref(complex, "complex")?);
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        let out = ffi::Out::new(out, "out")?;
        value.check_tissue(t)?;
        let (_, mesh) = dual_mesh(&value.complex, t.input(), &values.draco_options())?;
        let unmeshed = unmeshed_cells(
            t.input(),
            &mesh,
            &value.complex,
            value.kind == dracostem_complex_kind::Layers,
        );
        let report = PipelineReport::new(
            Reconstruction::Volume,
            t.adjacency.cells.len(),
            &unmeshed,
            0,
        );
        out.write(pipeline_mesh_handle(mesh, report));
        Ok(())
    })
}

/// Frees a complex. NULL is a no-op; a freed or foreign pointer gives
/// `DRACOSTEM_STATUS_INVALID_HANDLE`.
///
/// # Safety
/// `complex` must be NULL or a pointer obtained from dracostem.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_complex_free(
    complex: *mut dracostem_complex,
) -> dracostem_status {
    ffi::free_handle(complex)
}

/// The message of the last failed call on `complex` ("" if none); owned by the handle,
/// valid until the next failing call on it or until it is freed. Never NULL.
///
/// # Safety
/// `complex` may be anything; only live handles are dereferenced.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_complex_last_error(
    complex: *const dracostem_complex,
) -> *const c_char {
    ffi::last_error(complex)
}
