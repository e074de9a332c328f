//! Label volumes: [`LabelVolume`] (dimensions, voxel size in µm, background label, labels in
//! their native width), the readers (TIFF, INR / INR.GZ), import of a caller's buffer,
//! and the synthetic tissue generator.
//!
//! Geometry convention: voxel (i, j, k) has its centre at (i·vx, j·vy, k·vz) µm and
//! x varies fastest in memory (index = i + nx·(j + ny·k)).

use crate::{Error, Result};

/// Label samples in their native width (never widened for the whole volume).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LabelData {
    /// 8-bit labels.
    U8(Vec<u8>),
    /// 16-bit labels.
    U16(Vec<u16>),
    /// 32-bit labels.
    U32(Vec<u32>),
}

impl LabelData {
    /// Number of voxels.
    pub fn len(&self) -> usize {
        match self {
            LabelData::U8(v) => v.len(),
            LabelData::U16(v) => v.len(),
            LabelData::U32(v) => v.len(),
        }
    }

    /// Whether there are no voxels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes per sample (1, 2 or 4).
    pub fn bytes_per_sample(&self) -> usize {
        match self {
            LabelData::U8(_) => 1,
            LabelData::U16(_) => 2,
            LabelData::U32(_) => 4,
        }
    }

    /// The label at linear index `index`, widened to u32.
    pub fn get(&self, index: usize) -> u32 {
        match self {
            LabelData::U8(v) => v[index] as u32,
            LabelData::U16(v) => v[index] as u32,
            LabelData::U32(v) => v[index],
        }
    }
}

/// Default background label: 1, the MARS-ALT convention (label 0 is merged into it).
pub const DEFAULT_BACKGROUND: u32 = 1;

/// Default memory limit for one label volume: 8 GiB.
pub const DEFAULT_MEMORY_LIMIT: u64 = 8 << 30;

/// How to read a label volume.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadOptions {
    /// The background (exterior) label. With a non-zero background, voxels labelled 0 are
    /// merged into it (as the reference does for MARS-ALT images); with 0, label 0 alone is
    /// the background and 1 is an ordinary cell.
    pub background: u32,
    /// Refuse volumes whose label data would take more bytes than this, before allocating.
    pub memory_limit: u64,
    /// Voxel size (µm) to use instead of the one in the file, if any.
    pub voxel_size_override: Option<[f64; 3]>,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            background: DEFAULT_BACKGROUND,
            memory_limit: DEFAULT_MEMORY_LIMIT,
            voxel_size_override: None,
        }
    }
}

/// A 3D cell-label image.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelVolume {
    shape: [usize; 3],
    voxel_size: [f64; 3],
    background: u32,
    data: LabelData,
}

impl LabelVolume {
    /// Wraps `data` (x fastest) of `shape` [nx, ny, nz] with `voxel_size` (µm) and the
    /// `background` label. Checks that the sizes agree and the voxel size is positive.
    /// Does not merge 0 into the background (see [`LabelVolume::merge_zero_into_background`]).
    pub fn new(
        shape: [usize; 3],
        voxel_size: [f64; 3],
        background: u32,
        data: LabelData,
    ) -> Result<Self> {
        let expected = voxel_count(shape)?;
        if data.len() != expected {
            return Err(Error::invalid(format!(
                "label data has {} samples but shape {}x{}x{} needs {}",
                data.len(),
                shape[0],
                shape[1],
                shape[2],
                expected
            )));
        }
        if voxel_size.iter().any(|v| !v.is_finite() || *v <= 0.0) {
            return Err(Error::invalid(format!(
                "voxel size must be finite and positive, got {voxel_size:?}"
            )));
        }
        Ok(LabelVolume {
            shape,
            voxel_size,
            background,
            data,
        })
    }

    /// Dimensions [nx, ny, nz] in voxels.
    pub fn shape(&self) -> [usize; 3] {
        self.shape
    }

    /// Voxel size [vx, vy, vz] in µm.
    pub fn voxel_size(&self) -> [f64; 3] {
        self.voxel_size
    }

    /// The background (exterior) label.
    pub fn background(&self) -> u32 {
        self.background
    }

    /// The label samples, x fastest.
    pub fn data(&self) -> &LabelData {
        &self.data
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether the volume has no voxel.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Linear index of voxel (i, j, k).
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.shape[0] * (j + self.shape[1] * k)
    }

    /// The label of voxel (i, j, k).
    pub fn label(&self, i: usize, j: usize, k: usize) -> u32 {
        self.data.get(self.index(i, j, k))
    }

    /// Position (µm) of the centre of voxel (i, j, k).
    pub fn position(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        [
            i as f64 * self.voxel_size[0],
            j as f64 * self.voxel_size[1],
            k as f64 * self.voxel_size[2],
        ]
    }

    /// Rewrites label 0 as the background label (no-op when the background is 0).
    pub fn merge_zero_into_background(&mut self) {
        let bg = self.background;
        if bg == 0 {
            return;
        }
        match &mut self.data {
            LabelData::U8(v) => v
                .iter_mut()
                .filter(|x| **x == 0)
                .for_each(|x| *x = bg as u8),
            LabelData::U16(v) => v
                .iter_mut()
                .filter(|x| **x == 0)
                .for_each(|x| *x = bg as u16),
            LabelData::U32(v) => v.iter_mut().filter(|x| **x == 0).for_each(|x| *x = bg),
        }
    }
}

/// nx·ny·nz, or an error when the product overflows.
pub fn voxel_count(shape: [usize; 3]) -> Result<usize> {
    shape[0]
        .checked_mul(shape[1])
        .and_then(|v| v.checked_mul(shape[2]))
        .ok_or_else(|| {
            Error::new(
                crate::ErrorKind::TooLarge,
                format!(
                    "dimensions {}x{}x{} overflow the voxel count",
                    shape[0], shape[1], shape[2]
                ),
            )
        })
}
