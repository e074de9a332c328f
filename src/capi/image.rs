//! `dracostem_image`: a label volume loaded from a file or copied from a caller's buffer.

use super::ffi::{self, CallResult, Failure, HandleType};
use super::options::{self, OptionValues, dracostem_options};
use super::status::dracostem_status;
use crate::image::{LabelData, LabelVolume, LoadOptions, voxel_count};
use std::collections::BTreeSet;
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
    fn from_code(code: u32) -> CallResult<Self> {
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

fn count_cells(volume: &LabelVolume) -> u64 {
    fn distinct<T: Copy + Ord + Into<u32>>(samples: &[T], background: u32) -> u64 {
        let mut seen = BTreeSet::new();
        let mut previous = None;
        for &s in samples {
            if previous != Some(s) {
                seen.insert(s);
                previous = Some(s);
            }
        }
        seen.iter().filter(|s| (**s).into() != background).count() as u64
    }
    let bg = volume.background();
    match volume.data() {
        LabelData::U8(v) => distinct(v, bg),
        LabelData::U16(v) => distinct(v, bg),
        LabelData::U32(v) => distinct(v, bg),
    }
}

/// Wraps a finished volume into a new image handle.
pub(crate) fn image_handle(volume: LabelVolume) -> *mut dracostem_image {
    let cell_count = count_cells(&volume);
    ffi::new_handle::<dracostem_image>(ImageValue {
        volume: Arc::new(volume),
        cell_count,
    })
}

fn check_buffer_size(
    shape: [usize; 3],
    sample: dracostem_sample_type,
    load: &LoadOptions,
) -> CallResult<usize> {
    let count = voxel_count(shape)?;
    let bytes = (count as u64).checked_mul(sample.bytes());
    match bytes {
        Some(b) if b <= load.memory_limit && b <= isize::MAX as u64 => Ok(count),
        _ => Err(Failure::new(
            dracostem_status::TooLarge,
            format!(
                "image {}x{}x{} of {}-byte labels exceeds the memory limit of {} bytes",
                shape[0],
                shape[1],
                shape[2],
                sample.bytes(),
                load.memory_limit
            ),
        )),
    }
}

fn copy_labels(
    data: *const c_void,
    sample: dracostem_sample_type,
    count: usize,
) -> CallResult<LabelData> {
    Ok(match sample {
        dracostem_sample_type::U8 => {
            LabelData::U8(ffi::c_slice(data.cast::<u8>(), count, "data")?.to_vec())
        }
        dracostem_sample_type::U16 => {
            LabelData::U16(ffi::c_slice(data.cast::<u16>(), count, "data")?.to_vec())
        }
        dracostem_sample_type::U32 => {
            LabelData::U32(ffi::c_slice(data.cast::<u32>(), count, "data")?.to_vec())
        }
    })
}

fn volume_from_buffer(
    data: *const c_void,
    sample_type: u32,
    shape: [usize; 3],
    voxel_size: [f64; 3],
    values: &OptionValues,
) -> CallResult<LabelVolume> {
    let sample = dracostem_sample_type::from_code(sample_type)?;
    if shape.contains(&0) {
        return Err(Failure::invalid(format!(
            "dimensions {}x{}x{} must all be at least 1",
            shape[0], shape[1], shape[2]
        )));
    }
    let voxel_size = values.load.voxel_size_override.unwrap_or(voxel_size);
    options::check_voxel_size(voxel_size)?;
    let count = check_buffer_size(shape, sample, &values.load)?;
    if data.is_null() {
        return Err(Failure::new(
            dracostem_status::NullArgument,
            "argument `data` is NULL",
        ));
    }
    let labels = copy_labels(data, sample, count)?;
    let mut volume = LabelVolume::new(shape, voxel_size, values.load.background, labels)?;
    volume.merge_zero_into_background();
    Ok(volume)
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
        let volume = volume_from_buffer(data, sample_type, [nx, ny, nz], [vx, vy, vz], &values)?;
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
