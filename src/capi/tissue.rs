//! `dracostem_tissue`: the analysed tissue of an image (cells, walls, junctions, corners,
//! layers) and, as the pipeline steps run, its adjacency complex and mesh.

use super::ffi::{self, Failure, HandleType};
use super::image::dracostem_image;
use super::mesh::{MeshValue, PipelineReport, dracostem_mesh, pipeline_value_handle};
use super::options::{self, dracostem_options};
use super::progress::{CProgress, dracostem_progress_fn};
use super::status::dracostem_status;
use crate::analysis::{ImageAdjacency, analyze};
use crate::draco::pipeline::{DracoInput, reconstruct};
use crate::image::LabelVolume;
use crate::progress::Progress;
use crate::stem::{StemImage, enhance};
use std::ffi::{c_char, c_void};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// Source of [`TissueValue::id`].
static NEXT_TISSUE_ID: AtomicU64 = AtomicU64::new(1);

/// An analysed tissue: the image it came from (shared, so the image handle may be freed)
/// and what the voxel pass measured. Created by `dracostem_tissue_new`, freed by
/// `dracostem_tissue_free`.
pub struct dracostem_tissue {
    _private: [u8; 0],
}

/// The value behind a `dracostem_tissue` handle.
pub(crate) struct TissueValue {
    /// Identifies this tissue among all tissues created by the process (never reused), so
    /// that a complex can check it is given back the tissue it was built from.
    pub id: u64,
    /// The label volume.
    pub volume: Arc<LabelVolume>,
    /// The voxel-pass results.
    pub adjacency: ImageAdjacency,
    cell_labels: Vec<u32>,
    adjacent_pairs: Vec<[u32; 2]>,
    cell_pairs: Vec<[u32; 2]>,
    corners: Vec<[u32; 4]>,
    corner_positions: Vec<[f64; 3]>,
}

impl TissueValue {
    fn new(volume: Arc<LabelVolume>, adjacency: ImageAdjacency) -> Self {
        TissueValue {
            id: NEXT_TISSUE_ID.fetch_add(1, Ordering::Relaxed),
            cell_labels: adjacency.cells.iter().map(|c| c.label).collect(),
            adjacent_pairs: adjacency.walls.iter().map(|w| w.labels).collect(),
            cell_pairs: adjacency.cell_pairs(),
            corners: adjacency.corners.iter().map(|c| c.labels).collect(),
            corner_positions: adjacency.corners.iter().map(|c| c.position).collect(),
            volume,
            adjacency,
        }
    }

    /// What the pipeline steps read from this tissue.
    pub fn input(&self) -> DracoInput<'_> {
        DracoInput::new(&self.volume, &self.adjacency)
    }
}

impl HandleType for dracostem_tissue {
    type Inner = TissueValue;
    const TAG: u64 = 0x4452_4143_5453_5531; // "DRACTSU1"
    const NAME: &'static str = "dracostem_tissue";
}

/// Counts of an analysed tissue, filled by `dracostem_tissue_info`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct dracostem_tissue_summary {
    /// Number of cells (background excluded).
    pub cell_count: u64,
    /// Number of 6-adjacent label pairs, background pairs included.
    pub adjacent_pair_count: u64,
    /// Number of 6-adjacent pairs of cells (background excluded).
    pub cell_pair_count: u64,
    /// Number of label triples of 2×2×2 voxel cubes (junction samples).
    pub junction_count: u64,
    /// Number of label 4-tuples of 2×2×2 voxel cubes (corners).
    pub corner_count: u64,
    /// Number of L1 cells (touching the background).
    pub l1_count: u64,
    /// Number of L2 cells (neighbours of L1).
    pub l2_count: u64,
    /// Number of labels made of more than one 6-connected component.
    pub multi_component_count: u64,
    /// The background label.
    pub background: u32,
    /// Padding, always 0.
    pub reserved: u32,
}

/// One cell as measured on the image, filled by `dracostem_tissue_cell`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct dracostem_cell_info {
    /// The label.
    pub label: u32,
    /// 1 for L1, 2 for L2, 0 otherwise.
    pub layer: u32,
    /// Number of voxels.
    pub voxel_count: u64,
    /// Volume, µm³.
    pub volume: f64,
    /// Barycenter of the voxel centres, µm.
    pub barycenter: [f64; 3],
    /// 1 when the cell comes within the margin distance of an image face.
    pub at_margin: u32,
    /// Number of 6-connected components (1 for a well-formed cell; 0 if not counted).
    pub components: u32,
}

/// Analyses `image` (cells, walls, junctions, corners, layers; one parallel,
/// deterministic voxel pass) into a new tissue in `*out`. `options` may be NULL
/// (defaults) and receives the error message (an image with only background:
/// `DRACOSTEM_STATUS_NO_CELLS`). `progress` may be NULL; returning 0 from it cancels
/// (`DRACOSTEM_STATUS_CANCELLED`, no tissue). Free the tissue with `dracostem_tissue_free`.
///
/// # Safety
/// `image` must be a live image; `options` NULL or live; `out` writable; `progress` NULL
/// or a valid function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_new(
    image: *const dracostem_image,
    options: *const dracostem_options,
    progress: dracostem_progress_fn,
    userdata: *mut c_void,
    out: *mut *mut dracostem_tissue,
) -> dracostem_status {
    ffi::call("dracostem_tissue_new", |sinks| {
        let image = sinks.subject(ffi::handle_ref(image, "image")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        let out = ffi::Out::new(out, "out")?;
        let reporter = CProgress::new(progress, userdata);
        let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
        let progress = Progress::new(&callback);
        let adjacency = analyze(&image.volume, &values.analysis, &progress)?;
        let value = TissueValue::new(Arc::clone(&image.volume), adjacency);
        out.write(ffi::new_handle::<dracostem_tissue>(value));
        Ok(())
    })
}

fn layer_count(adjacency: &ImageAdjacency, layer: u8) -> u64 {
    adjacency.cells.iter().filter(|c| c.layer == layer).count() as u64
}

/// Fills `*info` with the counts of the analysed tissue.
///
/// # Safety
/// `tissue` must be a live tissue; `info` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_info(
    tissue: *const dracostem_tissue,
    info: *mut dracostem_tissue_summary,
) -> dracostem_status {
    ffi::call("dracostem_tissue_info", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let out = ffi::Out::new(info, "info")?;
        let a = &t.adjacency;
        out.write(dracostem_tissue_summary {
            cell_count: a.cells.len() as u64,
            adjacent_pair_count: a.walls.len() as u64,
            cell_pair_count: t.cell_pairs.len() as u64,
            junction_count: a.junctions.len() as u64,
            corner_count: a.corners.len() as u64,
            l1_count: layer_count(a, 1),
            l2_count: layer_count(a, 2),
            multi_component_count: a.multi_component_labels.len() as u64,
            background: a.background,
            reserved: 0,
        });
        Ok(())
    })
}

/// Borrowed view of the cell labels (background excluded), ascending; valid until the
/// tissue is freed.
///
/// # Safety
/// `tissue` must be a live tissue; `labels` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_cells(
    tissue: *const dracostem_tissue,
    labels: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_tissue_cells", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        ffi::view(&t.cell_labels, t.cell_labels.len(), labels, count)
    })
}

/// Fills `*info` with the measurements of cell `label` (not a cell:
/// `DRACOSTEM_STATUS_INVALID_ARGUMENT`).
///
/// # Safety
/// `tissue` must be a live tissue; `info` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_cell(
    tissue: *const dracostem_tissue,
    label: u32,
    info: *mut dracostem_cell_info,
) -> dracostem_status {
    ffi::call("dracostem_tissue_cell", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let out = ffi::Out::new(info, "info")?;
        let cell = t
            .adjacency
            .cell(label)
            .ok_or_else(|| Failure::invalid(format!("label {label} is not a cell of the image")))?;
        out.write(dracostem_cell_info {
            label: cell.label,
            layer: u32::from(cell.layer),
            voxel_count: cell.voxel_count,
            volume: cell.volume,
            barycenter: cell.barycenter,
            at_margin: u32::from(cell.at_margin),
            components: cell.components,
        });
        Ok(())
    })
}

/// Borrowed view of every 6-adjacent label pair, background included: `*pairs` receives
/// 2·`*count` labels (each pair ascending, pairs sorted). Valid until the tissue is freed.
///
/// # Safety
/// `tissue` must be a live tissue; `pairs` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_adjacent_pairs(
    tissue: *const dracostem_tissue,
    pairs: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_tissue_adjacent_pairs", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        ffi::view(
            t.adjacent_pairs.as_flattened(),
            t.adjacent_pairs.len(),
            pairs,
            count,
        )
    })
}

/// Borrowed view of the 6-adjacent pairs of cells (background excluded), as
/// `dracostem_tissue_adjacent_pairs`.
///
/// # Safety
/// `tissue` must be a live tissue; `pairs` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_cell_pairs(
    tissue: *const dracostem_tissue,
    pairs: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_tissue_cell_pairs", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        ffi::view(
            t.cell_pairs.as_flattened(),
            t.cell_pairs.len(),
            pairs,
            count,
        )
    })
}

/// Borrowed views of the corners (label 4-tuples of 2×2×2 voxel cubes, background
/// included): `*labels` receives 4·`*count` labels, `*positions` (may be NULL if not
/// wanted) 3·`*count` doubles, the mean cube centre of each corner in µm. Valid until the
/// tissue is freed.
///
/// # Safety
/// `tissue` must be a live tissue; `labels` and `count` writable; `positions` NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_corners(
    tissue: *const dracostem_tissue,
    labels: *mut *const u32,
    positions: *mut *const f64,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_tissue_corners", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        ffi::view(t.corners.as_flattened(), t.corners.len(), labels, count)?;
        ffi::write_optional(positions, t.corner_positions.as_flattened().as_ptr());
        Ok(())
    })
}

/// The area (µm², voxel faces times their sizes) of the wall between labels `a` and `b`
/// (either may be the background) in `*area`; not adjacent:
/// `DRACOSTEM_STATUS_INVALID_ARGUMENT`.
///
/// # Safety
/// `tissue` must be a live tissue; `area` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_wall_area(
    tissue: *const dracostem_tissue,
    a: u32,
    b: u32,
    area: *mut f64,
) -> dracostem_status {
    ffi::call("dracostem_tissue_wall_area", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let out = ffi::Out::new(area, "area")?;
        let wall = t
            .adjacency
            .wall(a, b)
            .ok_or_else(|| Failure::invalid(format!("labels {a} and {b} are not adjacent")))?;
        out.write(wall.area);
        Ok(())
    })
}

/// Meshes the tissue's cell walls: Delaunay of the cell barycenters, carving, (DRACO:
/// optimization against the image adjacencies,) dualization and interface triangulation,
/// then checks every mesh invariant; with method `layers`, the L1–L2 tetrahedra complex
/// (see `dracostem_tissue_layer_complex`) is dualized instead. A one-cell-thick tissue
/// (an epidermis-only image, a flat sheet, 1 to 3 cells; for `layers`, an image without
/// L2) is reconstructed as a sheet: a triangle complex over the cells closed by the
/// exterior on both sides. `dracostem_mesh_report` says which reconstruction was used and
/// `dracostem_mesh_unmeshed_cells` lists the image cells that could not be meshed, with
/// the reasons. The same steps are
/// available one by one through `dracostem_tissue_delaunay`, `dracostem_complex_optimize`
/// and `dracostem_complex_dualize`. `options` (may be NULL) gives the method (`method`:
/// voronoi, draco or layers; with the suffix `-stem`, e.g. `draco-stem`, the mesh is then
/// enhanced by STEM as `dracostem_mesh_enhance` does, and its report is readable with
/// `dracostem_mesh_stem_report`), the seed, `optimize_cycles`, `triangulation` and the
/// `stem_*` parameters, and receives the error message. `progress` may be
/// NULL; returning 0 cancels (`DRACOSTEM_STATUS_CANCELLED`, no mesh). `*out` receives a
/// new mesh (free it with `dracostem_mesh_free`), written only on success.
///
/// # Safety
/// `tissue` must be live; `options` NULL or live; `out` writable; `progress` NULL or a
/// valid function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_mesh(
    tissue: *const dracostem_tissue,
    options: *const dracostem_options,
    progress: dracostem_progress_fn,
    userdata: *mut c_void,
    out: *mut *mut dracostem_mesh,
) -> dracostem_status {
    ffi::call("dracostem_tissue_mesh", |sinks| {
        let t = sinks.subject(ffi::handle_ref(tissue, "tissue")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        let out = ffi::Out::new(out, "out")?;
        let reporter = CProgress::new(progress, userdata);
        let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
        let progress = Progress::new(&callback);
        let output = reconstruct(t.input(), &values.draco_options(), &progress)?;
        let report = PipelineReport::new(
            output.reconstruction,
            t.adjacency.cells.len(),
            &output.unmeshed,
            output.separate_cells.len(),
        );
        let value = if values.stem_after {
            let input = t.input();
            let image = StemImage {
                volume: input.volume,
                corners: input.corners,
            };
            let (mesh, stem_report) = enhance(&output.mesh, Some(image), &values.stem, &progress)?;
            MeshValue::enhanced(mesh, stem_report)
        } else {
            MeshValue::new(output.mesh)
        };
        out.write(pipeline_value_handle(value, report));
        Ok(())
    })
}

/// Frees a tissue. NULL is a no-op; a freed or foreign pointer gives
/// `DRACOSTEM_STATUS_INVALID_HANDLE`.
///
/// # Safety
/// `tissue` must be NULL or a pointer obtained from dracostem.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_free(tissue: *mut dracostem_tissue) -> dracostem_status {
    ffi::free_handle(tissue)
}

/// The message of the last failed call on `tissue` ("" if none); owned by the handle,
/// valid until the next failing call on it or until it is freed. Never NULL.
///
/// # Safety
/// `tissue` may be anything; only live handles are dereferenced.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_tissue_last_error(
    tissue: *const dracostem_tissue,
) -> *const c_char {
    ffi::last_error(tissue)
}
