//! `dracostem_quality`: the paper's quality estimators of a mesh, against an image and its
//! analysis when given.

use super::ffi::{self, Failure, HandleType};
use super::image::dracostem_image;
use super::mesh::dracostem_mesh;
use super::options::{self, dracostem_options};
use super::status::dracostem_status;
use super::tissue::dracostem_tissue;
use crate::analysis::analyze;
use crate::progress::Progress;
use crate::quality::{
    Estimator, ImageReference, Quality, QualityOptions, compute_intrinsic, compute_with_reference,
};
use std::ffi::c_char;
use std::sync::Arc;

/// The quality measures of one mesh. Created by `dracostem_quality_compute`, freed by
/// `dracostem_quality_free`. Independent of the handles it was computed from.
pub struct dracostem_quality {
    _private: [u8; 0],
}

impl HandleType for dracostem_quality {
    type Inner = Quality;
    const TAG: u64 = 0x4452_4143_5155_4131; // "DRACQUA1"
    const NAME: &'static str = "dracostem_quality";
}

/// The quality estimators; the first ten are the paper's (spider plot, mean, min).
/// Every score is in [0, 1], 1 best.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dracostem_estimator {
    /// Cell volume over convex hull volume.
    CellConvexity = 0,
    /// Cell angles at surface junctions.
    EpidermisCellAngle = 1,
    /// Share of cell corners where too many cells meet.
    CellCliques = 2,
    /// Voxel overlap of the voxelized mesh with the image (needs the image).
    ImageAccuracy = 3,
    /// Distance of image corners to mesh corners (needs the image).
    VertexDistance = 4,
    /// Jaccard index of the cell adjacency pairs (needs the image).
    Cell2Adjacency = 5,
    /// Spread of the triangle areas.
    TriangleAreaDeviation = 6,
    /// Sine eccentricity of the triangles.
    TriangleEccentricity = 7,
    /// Valence of the wall-interior vertices versus 6.
    VertexValence = 8,
    /// Triangles per cell versus 152.
    MeshComplexity = 9,
    /// Relative cell volume error versus the image (needs the image).
    CellVolumeError = 10,
    /// Jaccard index of the corner 4-tuples (needs the image).
    Cell4Adjacency = 11,
}

fn estimator(code: u32) -> Result<Estimator, Failure> {
    Estimator::ALL.get(code as usize).copied().ok_or_else(|| {
        Failure::invalid(format!(
            "estimator {code} is not a dracostem_estimator value"
        ))
    })
}

/// Overall figures of a quality computation, filled by `dracostem_quality_info`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct dracostem_quality_summary {
    /// Mean of the computed estimators among the paper's ten.
    pub mean: f64,
    /// Minimum of the computed estimators among the paper's ten.
    pub min: f64,
    /// Wall-clock seconds of the computation.
    pub seconds: f64,
    /// Number of triangles of the mesh.
    pub triangles: u64,
    /// Number of cells of the mesh.
    pub cells: u64,
    /// Voxels claimed by more than one cell when voxelizing the mesh (0 for a valid mesh).
    pub overlap_voxels: u64,
    /// 1 when all ten estimators were computed (an image was given), else 0.
    pub complete: u32,
    /// Padding, always 0.
    pub reserved: u32,
}

/// Computes the quality estimators of `mesh`. With a `tissue` (or an `image`, which is
/// then analysed with the analysis settings of `options`: `margin_voxels`, `components`),
/// all twelve are computed against the image (its background must be the mesh exterior
/// label); with both NULL only the seven image-free ones are. Both may be given only when
/// `image` is the image `tissue` was made from (else `DRACOSTEM_STATUS_INVALID_ARGUMENT`):
/// the tissue's analysis is then used. `options` may be NULL and receives the error
/// message. `*out` is written only on success.
///
/// # Safety
/// `mesh` must be live; `image`, `tissue`, `options` NULL or live; `out` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_quality_compute(
    mesh: *const dracostem_mesh,
    image: *const dracostem_image,
    tissue: *const dracostem_tissue,
    options: *const dracostem_options,
    out: *mut *mut dracostem_quality,
) -> dracostem_status {
    ffi::call("dracostem_quality_compute", |sinks| {
        let mesh = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let image = sinks.optional(ffi::optional_handle(image, "image")?);
        let tissue = sinks.optional(ffi::optional_handle(tissue, "tissue")?);
        let values =
            options::values_or_default(sinks.optional(ffi::optional_handle(options, "options")?));
        let out = ffi::Out::new(out, "out")?;
        let q_options = QualityOptions::default();
        let quality = match (tissue, image) {
            (Some(t), Some(i)) if !Arc::ptr_eq(&t.volume, &i.volume) => {
                return Err(Failure::invalid(
                    "arguments `image` and `tissue`: the tissue was not made from this image \
                     (pass one of them)",
                ));
            }
            (Some(t), _) => {
                let reference = ImageReference {
                    cells: &t.adjacency.cells,
                    corners: &t.adjacency.corners,
                };
                compute_with_reference(&mesh.mesh, &t.volume, reference, &q_options)?
            }
            (None, Some(i)) => {
                let adjacency = analyze(&i.volume, &values.analysis, &Progress::none())?;
                let reference = ImageReference {
                    cells: &adjacency.cells,
                    corners: &adjacency.corners,
                };
                compute_with_reference(&mesh.mesh, &i.volume, reference, &q_options)?
            }
            (None, None) => compute_intrinsic(&mesh.mesh, &q_options)?,
        };
        out.write(ffi::new_handle::<dracostem_quality>(quality));
        Ok(())
    })
}

/// The score of `estimator` (a `dracostem_estimator` value) in `*value`;
/// `DRACOSTEM_STATUS_NOT_AVAILABLE` when it was not computed (image estimators without
/// an image).
///
/// # Safety
/// `quality` must be live; `value` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_quality_get(
    quality: *const dracostem_quality,
    estimator_code: u32,
    value: *mut f64,
) -> dracostem_status {
    ffi::call("dracostem_quality_get", |sinks| {
        let q = sinks.subject(ffi::handle_ref(quality, "quality")?);
        let out = ffi::Out::new(value, "value")?;
        let e = estimator(estimator_code)?;
        let v = q.get(e).ok_or_else(|| {
            Failure::new(
                dracostem_status::NotAvailable,
                format!("{} was not computed (it needs an image)", e.key()),
            )
        })?;
        out.write(v);
        Ok(())
    })
}

/// Fills `*info` with the mean and minimum over the ten, counts and time.
///
/// # Safety
/// `quality` must be live; `info` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_quality_info(
    quality: *const dracostem_quality,
    info: *mut dracostem_quality_summary,
) -> dracostem_status {
    ffi::call("dracostem_quality_info", |sinks| {
        let q = sinks.subject(ffi::handle_ref(quality, "quality")?);
        let out = ffi::Out::new(info, "info")?;
        out.write(dracostem_quality_summary {
            mean: q.mean,
            min: q.min,
            seconds: q.seconds,
            triangles: q.triangles as u64,
            cells: q.cells as u64,
            overlap_voxels: q.overlap_voxels,
            complete: u32::from(q.complete()),
            reserved: 0,
        });
        Ok(())
    })
}

/// Borrowed views of the per-cell values of `estimator`: `*labels` and `*values` receive
/// `*count` cell labels (ascending) and scores. `DRACOSTEM_STATUS_NOT_AVAILABLE` when the
/// estimator is not per cell or was not computed. Valid until the quality is freed.
///
/// # Safety
/// `quality` must be live; `labels`, `values`, `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_quality_cell_values(
    quality: *const dracostem_quality,
    estimator_code: u32,
    labels: *mut *const u32,
    values: *mut *const f64,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_quality_cell_values", |sinks| {
        let q = sinks.subject(ffi::handle_ref(quality, "quality")?);
        let labels = ffi::Out::new(labels, "labels")?;
        let e = estimator(estimator_code)?;
        let cv = q.cell_values(e).ok_or_else(|| {
            Failure::new(
                dracostem_status::NotAvailable,
                format!("{} has no per-cell values here", e.key()),
            )
        })?;
        ffi::view(&cv.values, cv.values.len(), values, count)?;
        labels.write(cv.labels.as_ptr());
        Ok(())
    })
}

/// The snake-case key of `estimator` ("cell_convexity", ...), a static string; NULL for
/// a value that is not an estimator.
#[unsafe(no_mangle)]
pub extern "C" fn dracostem_estimator_key(estimator_code: u32) -> *const c_char {
    match estimator_code {
        0 => c"cell_convexity",
        1 => c"epidermis_cell_angle",
        2 => c"cell_cliques",
        3 => c"image_accuracy",
        4 => c"vertex_distance",
        5 => c"cell_2_adjacency",
        6 => c"triangle_area_deviation",
        7 => c"triangle_eccentricity",
        8 => c"vertex_valence",
        9 => c"mesh_complexity",
        10 => c"cell_volume_error",
        11 => c"cell_4_adjacency",
        _ => return std::ptr::null(),
    }
    .as_ptr()
}

/// Frees a quality handle. NULL is a no-op; a freed or foreign pointer gives
/// `DRACOSTEM_STATUS_INVALID_HANDLE`.
///
/// # Safety
/// `quality` must be NULL or a pointer obtained from dracostem.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_quality_free(
    quality: *mut dracostem_quality,
) -> dracostem_status {
    ffi::free_handle(quality)
}

/// The message of the last failed call on `quality` ("" if none). Never NULL.
///
/// # Safety
/// `quality` may be anything; only live handles are dereferenced.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_quality_last_error(
    quality: *const dracostem_quality,
) -> *const c_char {
    ffi::last_error(quality)
}
