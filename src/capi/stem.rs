//! STEM in the C API: `dracostem_mesh_enhance` (in place, cancellable, the mesh unchanged
//! on failure), its per-stage report `dracostem_mesh_stem_report`, `dracostem_mesh_read`
//! (meshes from files, e.g. IDRA baselines, to enhance), and the `stem_*` option keys.

use super::ffi::{self, CallResult, Failure};
use super::mesh::{dracostem_mesh, mesh_handle};
use super::options::{self, dracostem_options};
use super::progress::{CProgress, dracostem_progress_fn};
use super::status::dracostem_status;
use super::tissue::dracostem_tissue;
use crate::io;
use crate::progress::Progress;
use crate::stem::{StemImage, StemOptions, StemReport, enhance};
use std::ffi::{c_char, c_void};
use std::path::Path;

/// The `stem_*` keys of `dracostem_options_set`, with their value syntax.
pub(crate) const STEM_OPTION_KEYS: &[(&str, &str)] = &[
    (
        "stem_edge_length",
        "target edge length in µm, or \"auto\": about stem_triangles_per_cell triangles per cell (default auto)",
    ),
    (
        "stem_triangles_per_cell",
        "triangles per cell aimed at by the automatic edge length (default 150)",
    ),
    (
        "stem_split",
        "1→4 split of coarse inputs (mean edge above 1.5 target lengths) before remeshing: true or false (default true)",
    ),
    (
        "stem_remesh_iterations",
        "isotropic remeshing iterations, 0 for none (default 2)",
    ),
    (
        "stem_project_surface",
        "project the outer walls onto the image's tissue surface first: true or false (default true)",
    ),
    (
        "stem_project_ray_distance",
        "longest ray along its outward normal that takes an outer-wall vertex to its cell's surface in the projection, µm, 0 for nearest points only (default 10)",
    ),
    ("stem_iterations", "optimization iterations (default 20)"),
    (
        "stem_sigma",
        "initial step limit per iteration, µm (default 0.433)",
    ),
    (
        "stem_sigma_decay",
        "factor of the step limit per iteration, in (0, 1] (default 0.95)",
    ),
    (
        "stem_taubin_sigma",
        "Gaussian width of the Taubin weights, µm (default 10)",
    ),
    (
        "stem_weight_taubin",
        "weight of Taubin smoothing (default 0.65)",
    ),
    (
        "stem_weight_laplacian",
        "weight of the Laplacian along junction lines (default 0.7)",
    ),
    (
        "stem_weight_planarization",
        "weight of the planarization of walls between cells (default 0.27)",
    ),
    (
        "stem_weight_epidermis_planarization",
        "weight of the planarization of outer walls (default 0.05)",
    ),
    (
        "stem_weight_convexity",
        "weight of the outer-surface convexity (default 0.06)",
    ),
    (
        "stem_weight_regularization",
        "largest weight of the triangle regularization, ramped up from 0 (default 0.01)",
    ),
    (
        "stem_weight_image",
        "weight of the attachment to the image boundaries (default 1)",
    ),
    (
        "stem_attach_max_distance",
        "largest distance at which an image boundary attracts a vertex, µm (default 2)",
    ),
    (
        "stem_attach_ray_distance",
        "longest ray along its outward normal that gives an outer-wall vertex its image target in the optimization, µm, 0 for nearest points only (default 4)",
    ),
    (
        "stem_guard_every",
        "optimization passes whose moves the embedding guard checks together, at least 1 (default 7)",
    ),
    (
        "stem_attach_every",
        "optimization passes between fresh queries of the image targets, at least 1 (default 2; in between the wall targets slide with their vertices)",
    ),
    (
        "stem_flip_passes",
        "greedy edge-flip passes after each optimization pass, 0 for none (default 0: the polish remeshing flips)",
    ),
    (
        "stem_flip_valence_weight",
        "weight of the valence term of the flip energy (default 0.65)",
    ),
    (
        "stem_polish_iterations",
        "remeshing iterations after the optimization, corners kept (default 2)",
    ),
    (
        "stem_smoothing_iterations",
        "iterations of the final Taubin smoothing with fixed corners (default 0)",
    ),
    (
        "stem_untangle_rounds",
        "rounds of local untangling of intersecting walls (default 20)",
    ),
    (
        "stem_untangle_reach",
        "distance within which the untangling pulls a vertex to its image target, µm (default 8)",
    ),
    (
        "stem_untangle_free_corners",
        "when no relaxation with the corners at their image corners removes a crossing, free the corners (default true)",
    ),
    (
        "stem_repair",
        "repair the input mesh first: weld coincident vertices, keep a wall listed once per cell once (default false)",
    ),
    (
        "stem_require_embedded",
        "fail with DRACOSTEM_STATUS_ALGORITHM rather than return a mesh whose walls still intersect (default true)",
    ),
];

fn real(key: &str, value: &str, lo: f64, hi: f64) -> CallResult<f64> {
    match value.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= lo && v <= hi => Ok(v),
        _ => Err(Failure::invalid(format!(
            "option `{key}`: `{value}` is not a number in [{lo}, {hi}]"
        ))),
    }
}

fn positive(key: &str, value: &str) -> CallResult<f64> {
    real(key, value, f64::MIN_POSITIVE, f64::MAX)
}

fn count(key: &str, value: &str, max: usize) -> CallResult<usize> {
    match value.trim().parse::<usize>() {
        Ok(v) if v <= max => Ok(v),
        _ => Err(Failure::invalid(format!(
            "option `{key}`: `{value}` is not an unsigned integer ≤ {max}"
        ))),
    }
}

fn boolean(key: &str, value: &str) -> CallResult<bool> {
    match value.trim() {
        "true" | "1" | "yes" => Ok(true),
        "false" | "0" | "no" => Ok(false),
        _ => Err(Failure::invalid(format!(
            "option `{key}`: `{value}` is not true or false"
        ))),
    }
}

/// Sets the STEM option `key` (one of [`STEM_OPTION_KEYS`]); `Ok(false)` when `key` is
/// not a STEM key.
pub(crate) fn set_stem_option(stem: &mut StemOptions, key: &str, value: &str) -> CallResult<bool> {
    let w = &mut stem.optimize.weights;
    let weight = |v: &str| real(key, v, 0.0, 1e6);
    match key {
        "stem_edge_length" => {
            stem.edge_length = match value.trim() {
                "auto" => None,
                _ => Some(positive(key, value)?),
            }
        }
        "stem_triangles_per_cell" => stem.triangles_per_cell = real(key, value, 1.0, 1e7)?,
        "stem_split" => stem.split = boolean(key, value)?,
        "stem_remesh_iterations" => stem.remesh_iterations = count(key, value, 1000)?,
        "stem_project_surface" => stem.project_surface = boolean(key, value)?,
        "stem_project_ray_distance" => stem.project_ray_distance = real(key, value, 0.0, 1e6)?,
        "stem_iterations" => stem.optimize.iterations = count(key, value, 100_000)?,
        "stem_sigma" => stem.optimize.sigma = positive(key, value)?,
        "stem_sigma_decay" => stem.optimize.sigma_decay = real(key, value, f64::MIN_POSITIVE, 1.0)?,
        "stem_taubin_sigma" => stem.optimize.taubin_sigma = positive(key, value)?,
        "stem_weight_taubin" => w.taubin = weight(value)?,
        "stem_weight_laplacian" => w.laplacian = weight(value)?,
        "stem_weight_planarization" => w.planarization = weight(value)?,
        "stem_weight_epidermis_planarization" => w.epidermis_planarization = weight(value)?,
        "stem_weight_convexity" => w.convexity = weight(value)?,
        "stem_weight_regularization" => w.regularization = weight(value)?,
        "stem_weight_image" => w.image = weight(value)?,
        "stem_attach_max_distance" => stem.optimize.attach_max_distance = positive(key, value)?,
        "stem_attach_ray_distance" => {
            stem.optimize.attach_ray_distance = real(key, value, 0.0, 1e6)?
        }
        "stem_guard_every" => {
            stem.optimize.guard_every = count(key, value, 100_000)?;
            if stem.optimize.guard_every == 0 {
                return Err(Failure::invalid(format!(
                    "option `{key}`: 0 passes per guarded batch (use 1 to check every pass)"
                )));
            }
        }
        "stem_attach_every" => {
            stem.optimize.attach_every = count(key, value, 100_000)?;
            if stem.optimize.attach_every == 0 {
                return Err(Failure::invalid(format!(
                    "option `{key}`: 0 passes between image queries (use 1 to query every pass)"
                )));
            }
        }
        "stem_flip_passes" => stem.flip_passes = count(key, value, 1000)?,
        "stem_flip_valence_weight" => stem.flip_valence_weight = real(key, value, 0.0, 1e6)?,
        "stem_polish_iterations" => stem.polish_iterations = count(key, value, 1000)?,
        "stem_smoothing_iterations" => stem.smoothing_iterations = count(key, value, 100_000)?,
        "stem_untangle_rounds" => stem.untangle_rounds = count(key, value, 100_000)?,
        "stem_untangle_reach" => stem.untangle_reach = positive(key, value)?,
        "stem_untangle_free_corners" => stem.untangle_free_corners = boolean(key, value)?,
        "stem_require_embedded" => stem.require_embedded = boolean(key, value)?,
        "stem_repair" => stem.repair = boolean(key, value)?,
        _ => return Ok(false),
    }
    Ok(true)
}

/// Figures of the last STEM run on a mesh, stage by stage (counts and wall-clock seconds),
/// filled by `dracostem_mesh_stem_report`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct dracostem_stem_report {
    /// Target edge length used, µm.
    pub edge_length: f64,
    /// Intersecting triangle pairs of the input mesh.
    pub input_crossings: u64,
    /// Triangles after the 1→4 split (0 when skipped).
    pub split_triangles: u64,
    /// Seconds of the split.
    pub split_seconds: f64,
    /// Remeshing: edges split.
    pub remesh_splits: u64,
    /// Remeshing: edges collapsed.
    pub remesh_collapses: u64,
    /// Remeshing: edges flipped.
    pub remesh_flips: u64,
    /// Seconds of the remeshing.
    pub remesh_seconds: f64,
    /// Image boundary samples indexed for the attachment (0 without an image).
    pub attach_samples: u64,
    /// Seconds to build the image boundary index.
    pub attach_seconds: f64,
    /// Projection onto the tissue surface: moves undone by the embedding guard.
    pub project_rejected: u64,
    /// Seconds of the projection.
    pub project_seconds: f64,
    /// Optimization passes run.
    pub optimize_passes: u64,
    /// Optimization: vertex moves shortened by the embedding guard.
    pub optimize_shortened: u64,
    /// Optimization: vertex moves undone by the embedding guard.
    pub optimize_rejected: u64,
    /// Optimization: edge flips.
    pub optimize_flips: u64,
    /// Seconds of the optimization.
    pub optimize_seconds: f64,
    /// Seconds of the untangling stages.
    pub untangle_seconds: f64,
    /// Seconds of the remeshing after the optimization (the polish).
    pub polish_seconds: f64,
    /// Triangles of the result.
    pub triangles: u64,
    /// Vertices of the result.
    pub vertices: u64,
    /// Cells of the result.
    pub cells: u64,
    /// Intersecting triangle pairs of the result.
    pub crossing_triangle_pairs: u64,
    /// Seconds of the whole step.
    pub seconds: f64,
    /// Repair (option `stem_repair`): vertices welded into another at the same position.
    pub repair_welded_vertices: u64,
    /// Repair: triangles removed (degenerated by the welding, or copies of a wall listed
    /// once per cell).
    pub repair_removed_triangles: u64,
}

impl From<&StemReport> for dracostem_stem_report {
    fn from(r: &StemReport) -> Self {
        let n = |x: usize| x as u64;
        dracostem_stem_report {
            edge_length: r.edge_length,
            input_crossings: n(r.input_crossings),
            split_triangles: n(r.split.0),
            split_seconds: r.split.1,
            remesh_splits: n(r.remesh.splits),
            remesh_collapses: n(r.remesh.collapses),
            remesh_flips: n(r.remesh.flips),
            remesh_seconds: r.remesh.seconds,
            attach_samples: n(r.attach.0),
            attach_seconds: r.attach.1,
            project_rejected: n(r.project.0.rejected),
            project_seconds: r.project.1,
            optimize_passes: n(r.optimize.passes),
            optimize_shortened: n(r.optimize.guard.shortened),
            optimize_rejected: n(r.optimize.guard.rejected),
            optimize_flips: n(r.optimize.flips),
            optimize_seconds: r.optimize.seconds,
            untangle_seconds: r.untangle_input.seconds + r.untangle.seconds,
            polish_seconds: r.polish.seconds,
            triangles: n(r.triangles),
            vertices: n(r.vertices),
            cells: n(r.cells),
            crossing_triangle_pairs: n(r.crossing_triangle_pairs),
            repair_welded_vertices: n(r.repair.welded_vertices),
            repair_removed_triangles: n(
                r.repair.degenerate_triangles + r.repair.duplicate_triangles
            ),
            seconds: r.seconds,
        }
    }
}

/// Enhances `mesh` in place with STEM (remeshing to the target edge length, forces, image
/// attachment, flips, with every move checked so that no two triangles come to
/// intersect), against the image of `tissue` (NULL: without the image terms — no
/// attachment, no surface projection, no corner targets). Options: the `stem_*` keys of
/// `dracostem_options_set` (NULL: defaults). On success the mesh is replaced and its STEM
/// report is readable with `dracostem_mesh_stem_report`; on failure or cancellation the
/// mesh is unchanged. A mesh that is not a valid tissue complex (open or inside-out cells,
/// a triangle with the same label on both sides...) fails with
/// `DRACOSTEM_STATUS_INVALID_ARGUMENT` and a message naming what is wrong where, unless the
/// option `stem_repair` is true and repairing fixes it (a mesh exported cell by cell:
/// coincident vertices not shared, each inner wall listed by both its cells; the report
/// counts the repairs). When walls
/// still intersect after the untangling, the call fails with `DRACOSTEM_STATUS_ALGORITHM`
/// and a message naming the crossing walls, unless the option `stem_require_embedded` is
/// false (then the mesh is returned and the report counts the intersecting pairs).
///
/// # Safety
/// `mesh` must be a live mesh; `tissue` and `options` NULL or live; `progress` NULL or a
/// valid function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_enhance(
    mesh: *mut dracostem_mesh,
    tissue: *const dracostem_tissue,
    options: *const dracostem_options,
    progress: dracostem_progress_fn,
    userdata: *mut c_void,
) -> dracostem_status {
    ffi::call("dracostem_mesh_enhance", |sinks| {
        let value = sinks.subject_mut(ffi::handle_mut(mesh, "mesh")?);
        let t = sinks.optional(ffi::optional_handle(tissue, "tissue")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        let reporter = CProgress::new(progress, userdata);
        let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
        let progress = Progress::new(&callback);
        let image = t.map(|t| {
            let input = t.input();
            StemImage {
                volume: input.volume,
                corners: input.corners,
            }
        });
        let (enhanced, report) = enhance(&value.mesh, image, &values.stem, &progress)?;
        value.set_enhanced(enhanced, report);
        Ok(())
    })
}

/// Fills `*report` with the figures of the last STEM run that produced `mesh`
/// (`dracostem_mesh_enhance`, or `dracostem_tissue_mesh` with method draco-stem).
/// `DRACOSTEM_STATUS_NOT_AVAILABLE` when the mesh was not made by STEM.
///
/// # Safety
/// `mesh` must be a live mesh; `report` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_stem_report(
    mesh: *const dracostem_mesh,
    report: *mut dracostem_stem_report,
) -> dracostem_status {
    ffi::call("dracostem_mesh_stem_report", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let out = ffi::Out::new(report, "report")?;
        let Some(r) = value.stem_report.as_ref() else {
            return Err(Failure::new(
                dracostem_status::NotAvailable,
                "this mesh was not made by STEM (dracostem_mesh_enhance)",
            ));
        };
        out.write(dracostem_stem_report::from(r));
        Ok(())
    })
}

/// Reads a mesh file into a new mesh handle in `*out`: a PLY in the cell-complex
/// convention (the format `dracostem_mesh_write` writes, ASCII or binary; faces with two
/// cell labels). The mesh is checked: a file that is not a valid tissue complex fails with
/// `DRACOSTEM_STATUS_INVALID_ARGUMENT` (or `DRACOSTEM_STATUS_BAD_FORMAT` when it cannot be
/// parsed) and a message saying what is wrong where; the error message goes to `options`
/// (may be NULL).
///
/// # Safety
/// `path` must be a NUL-terminated string; `options` NULL or live; `out` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_read(
    path: *const c_char,
    options: *const dracostem_options,
    out: *mut *mut dracostem_mesh,
) -> dracostem_status {
    ffi::call("dracostem_mesh_read", |sinks| {
        let _ = sinks.optional(ffi::optional_handle(options, "options")?);
        let path = ffi::c_str(path, "path")?;
        let out = ffi::Out::new(out, "out")?;
        let mesh = io::read(Path::new(path))?;
        crate::mesh::invariants::check(&mesh).map_err(|e| {
            Failure::invalid(format!("{path}: not a valid tissue mesh: {}", e.message))
        })?;
        out.write(mesh_handle(mesh));
        Ok(())
    })
}
