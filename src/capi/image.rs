//! `dracostem_image`: a label volume loaded from a file or copied from a caller's buffer.

use super::ffi::{self, CallResult, Failure, HandleType};
use super::options::{self, dracostem_options};
use super::status::dracostem_status;
use crate::image::file::checked_voxel_count;
use crate::image::{BufferRef, LabelVolume, LoadOptions};
use std::ffi::{c_char, c_void};
use std::sync::Arc;

/// A 3D cell-label image (dimensions, voxel size in µm, background label, labels in their
/// native width). Created by `dracostem_image_from_buffer` (or `dracostem_image_load`),
/// freed by `dracostem_image_free`. Immutable once created; a tissue made from it keeps
/// its own reference, so the image may be freed before the tissue.
pub struct dracostem_image {
    _private: [u8; 0],
}

/// The value behind a `dracostem_image` handle.
pub(crate) struct ImageValue {
    /// The label volume, shared with tissues made from it.
    pub volume: Arc<LabelVolume>,
    /// Number of distinct labels other than the background.
    pub cell_count: u64,
}

impl HandleType for dracostem_image {
    type Inner = ImageValue;
    const TAG: u64 = 0x4452_4143_494d_4731; // "DRACIMG1"
    const NAME: &'static str = "dracostem_image";
}

/// Width of the label samples of a caller buffer or of an image.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(non_camel_case_types)]
pub enum dracostem_sample_type {
    /// `uint8_t` labels.
    U8 = 1,
    /// `uint16_t` labels.
    U16 = 2,
    /// `uint32_t` labels.
    U32 = 4,
}

impl dracostem_sample_type {
    pub(crate) fn from_code(code: u32) -> CallResult<Self> {
        match code {
            1 => Ok(Self::U8),
            2 => Ok(Self::U16),
            4 => Ok(Self::U32),
            _ => Err(Failure::new(
                dracostem_status::UnsupportedSampleType,
                format!("sample type {code} is not one of DRACOSTEM_SAMPLE_TYPE_U8/U16/U32"),
            )),
        }
    }

    fn bytes(self) -> u64 {
        self as u64
    }
}

/// A summary of an image, filled by `dracostem_image_info`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct dracostem_image_summary {
    /// Dimensions in voxels: nx, ny, nz (x varies fastest in memory).
    pub shape: [u64; 3],
    /// Voxel size in µm: vx, vy, vz. Voxel (i, j, k) is centred at (i·vx, j·vy, k·vz).
    pub voxel_size: [f64; 3],
    /// The background (exterior) label.
    pub background: u32,
    /// Bytes per label sample: 1, 2 or 4 (a `dracostem_sample_type` value).
    pub sample_type: u32,
    /// nx·ny·nz.
    pub voxel_count: u64,
    /// Number of distinct labels other than the background.
    pub cell_count: u64,
}

/// Wraps a finished volume into a new image handle.
pub(crate) fn image_handle(volume: LabelVolume) -> *mut dracostem_image {
    let cell_count = volume.cell_count() as u64;
    ffi::new_handle::<dracostem_image>(ImageValue {
        volume: Arc::new(volume),
        cell_count,
    })
}

fn volume_from_buffer(
    data: *const c_void,
    sample_type: u32,
    shape: [usize; 3],
    voxel_size: [f64; 3],
    load: &LoadOptions,
) -> CallResult<LabelVolume> {
    let sample = dracostem_sample_type::from_code(sample_type)?;
    // Sizes are checked before the caller's buffer is touched.
    let count = checked_voxel_count(shape, sample.bytes() as usize, load, "label buffer")?;
    if data.is_null() {
        return Err(Failure::new(
            dracostem_status::NullArgument,
            "argument `data` is NULL",
        ));
    }
    let buffer = match sample {
        dracostem_sample_type::U8 => BufferRef::U8(ffi::c_slice(data.cast(), count, "data")?),
        dracostem_sample_type::U16 => BufferRef::U16(ffi::c_slice(data.cast(), count, "data")?),
        dracostem_sample_type::U32 => BufferRef::U32(ffi::c_slice(data.cast(), count, "data")?),
    };
    Ok(LabelVolume::from_buffer(shape, voxel_size, buffer, load)?)
}

/// Loads a label image from `path` (NUL-terminated UTF-8), recognised by its content:
/// INR, INR.GZ or TIFF. `options` (may be NULL: defaults) gives the background label,
/// the memory limit (checked from the header, before allocating) and an optional
/// voxel-size override; it also receives the error message (missing file:
/// `DRACOSTEM_STATUS_FILE_NOT_FOUND`, wrong magic or header: `DRACOSTEM_STATUS_BAD_FORMAT`,
/// short data: `DRACOSTEM_STATUS_TRUNCATED`, float/signed samples:
/// `DRACOSTEM_STATUS_UNSUPPORTED_SAMPLE_TYPE`, too big: `DRACOSTEM_STATUS_TOO_LARGE`).
/// `*out` is written only on success; free it with `dracostem_image_free`.
///
/// # Safety
/// `path` must be a NUL-terminated string; `options` NULL or live; `out` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_image_load(
    path: *const c_char,
    options: *const dracostem_options,
    out: *mut *mut dracostem_image,
) -> dracostem_status {
    ffi::call("dracostem_image_load", |sinks| {
        let values = sinks.optional(ffi::optional_handle(options, "options")?);
        let values = options::values_or_default(values);
        let path = ffi::c_str(path, "path")?;
        let out = ffi::Out::new(out, "out")?;
        let volume = crate::image::load(path, &values.load)?;
        out.write(image_handle(volume));
        Ok(())
    })
}

/// Creates an image by copying the caller's labels `data` (nx·ny·nz samples of
/// `sample_type`, a `dracostem_sample_type` value: 1 = uint8_t, 2 = uint16_t,
/// 4 = uint32_t; x fastest, index = i + nx·(j + ny·k)) with voxel size (vx, vy, vz) µm.
/// `options` (may be NULL: defaults) gives the background label (0 merged into a non-zero
/// background), the memory limit (checked before copying: `DRACOSTEM_STATUS_TOO_LARGE`)
/// and an optional voxel-size override; it also receives the error message. The caller
/// keeps ownership of `data`, which is not used after the call. `*out` is written only on
/// success; free it with `dracostem_image_free`.
///
/// # Safety
/// `data` must point to nx·ny·nz readable, aligned samples; `options` NULL or live;
/// `out` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_image_from_buffer(
    data: *const c_void,
    sample_type: u32,
    nx: usize,
    ny: usize,
    nz: usize,
    vx: f64,
    vy: f64,
    vz: f64,
    options: *const dracostem_options,
    out: *mut *mut dracostem_image,
) -> dracostem_status {
    ffi::call("dracostem_image_from_buffer", |sinks| {
        let values = sinks.optional(ffi::optional_handle(options, "options")?);
        let values = options::values_or_default(values);
        let out = ffi::Out::new(out, "out")?;
        let volume =
            volume_from_buffer(data, sample_type, [nx, ny, nz], [vx, vy, vz], &values.load)?;
        out.write(image_handle(volume));
        Ok(())
    })
}

/// Fills `*info` with the image's dimensions, voxel size, background, sample type, voxel
/// count and number of cells (distinct non-background labels).
///
/// # Safety
/// `image` must be a live image handle; `info` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_image_info(
    image: *const dracostem_image,
    info: *mut dracostem_image_summary,
) -> dracostem_status {
    ffi::call("dracostem_image_info", |sinks| {
        let image = sinks.subject(ffi::handle_ref(image, "image")?);
        let out = ffi::Out::new(info, "info")?;
        out.write(summary(image));
        Ok(())
    })
}

pub(crate) fn summary(image: &ImageValue) -> dracostem_image_summary {
    let v = &image.volume;
    let shape = v.shape();
    dracostem_image_summary {
        shape: [shape[0] as u64, shape[1] as u64, shape[2] as u64],
        voxel_size: v.voxel_size(),
        background: v.background(),
        sample_type: v.data().bytes_per_sample() as u32,
        voxel_count: v.len() as u64,
        cell_count: image.cell_count,
    }
}

/// Frees an image. NULL is a no-op; a freed or foreign pointer gives
/// `DRACOSTEM_STATUS_INVALID_HANDLE`. Tissues made from the image stay valid.
///
/// # Safety
/// `image` must be NULL or a pointer obtained from dracostem.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_image_free(image: *mut dracostem_image) -> dracostem_status {
    ffi::free_handle(image)
}

/// The message of the last failed call on `image` ("" if none); owned by the handle,
/// valid until the next failing call on it or until it is freed. Never NULL.
///
/// # Safety
/// `image` may be anything; only live handles are dereferenced.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_image_last_error(
    image: *const dracostem_image,
) -> *const c_char {
    ffi::last_error(image)
}
