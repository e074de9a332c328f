//! Label volumes: [`LabelVolume`] (dimensions, voxel size in µm, background label, labels in
//! their native width), the readers (TIFF, INR / INR.GZ), import of a caller's buffer,
//! and the synthetic tissue generator.
//!
//! Geometry convention: voxel (i, j, k) has its centre at (i·vx, j·vy, k·vz) µm and
//! x varies fastest in memory (index = i + nx·(j + ny·k)).

use std::path::Path;

use rayon::prelude::*;

use crate::{Error, ErrorKind, Result};

pub mod derive;
pub mod file;
pub mod inr;
pub mod power_grid;
pub mod synth;
pub mod tiff;

/// Reads a label image, choosing the reader by the file's magic bytes: gzip (an INR image
/// inside, `.inr.gz`), `#INRIMAGE-4#{` (`.inr`) or TIFF (`II*\0` / `MM\0*`, `.tif`/`.tiff`).
/// Unknown content is [`ErrorKind::BadFormat`], whatever the extension. Then applies
/// `options` (voxel-size override, background label, label 0 merged into it).
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<LabelVolume> {
    let path = path.as_ref();
    let head = file::read_head(path, 16)?;
    match file::sniff(&head) {
        Some(file::Format::Gzip | file::Format::Inr) => inr::read_inr(path, options),
        Some(file::Format::Tiff) => tiff::read_tiff(path, options),
        None => Err(Error::new(
            ErrorKind::BadFormat,
            format!(
                "{}: unknown image format (neither INR, INR.GZ nor TIFF; first bytes {:02x?})",
                path.display(),
                &head[..head.len().min(8)]
            ),
        )),
    }
}

/// A borrowed label buffer (x fastest) handed in by a caller, in its native width.
#[derive(Debug, Clone, Copy)]
pub enum BufferRef<'a> {
    /// 8-bit labels.
    U8(&'a [u8]),
    /// 16-bit labels.
    U16(&'a [u16]),
    /// 32-bit labels.
    U32(&'a [u32]),
}

impl BufferRef<'_> {
    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            BufferRef::U8(v) => v.len(),
            BufferRef::U16(v) => v.len(),
            BufferRef::U32(v) => v.len(),
        }
    }

    /// Whether the buffer is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes per sample (1, 2 or 4).
    pub fn bytes_per_sample(&self) -> usize {
        match self {
            BufferRef::U8(_) => 1,
            BufferRef::U16(_) => 2,
            BufferRef::U32(_) => 4,
        }
    }
}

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

    /// The label of voxel `v`, the background outside the image box.
    pub fn label_or_background(&self, v: [i64; 3]) -> u32 {
        if (0..3).any(|a| v[a] < 0 || v[a] >= self.shape[a] as i64) {
            self.background
        } else {
            self.label(v[0] as usize, v[1] as usize, v[2] as usize)
        }
    }

    /// The voxel (i, j, k) of linear index `index`.
    pub fn voxel_of(&self, index: usize) -> [usize; 3] {
        let [nx, ny, _] = self.shape;
        [index % nx, (index / nx) % ny, index / (nx * ny)]
    }

    /// The (linear index, label) of every voxel whose label is one of `wanted` (sorted
    /// ascending), in index order: one parallel pass over the samples.
    pub fn voxels_labelled(&self, wanted: &[u32]) -> Vec<(usize, u32)> {
        match &self.data {
            LabelData::U8(v) => indices_labelled(v, wanted),
            LabelData::U16(v) => indices_labelled(v, wanted),
            LabelData::U32(v) => indices_labelled(v, wanted),
        }
    }

    /// Position (µm) of the centre of voxel (i, j, k).
    pub fn position(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        [
            i as f64 * self.voxel_size[0],
            j as f64 * self.voxel_size[1],
            k as f64 * self.voxel_size[2],
        ]
    }

    /// Builds a volume from a copy of the caller's `buffer` (x fastest) of `shape`
    /// [nx, ny, nz] with `voxel_size` (µm), then applies `options`. Checks, before copying,
    /// that the dimensions are non-zero and do not overflow (TooLarge), that the data fit
    /// `options.memory_limit` (TooLarge), that the buffer length equals nx·ny·nz and the voxel
    /// size is finite and positive (InvalidArgument).
    pub fn from_buffer(
        shape: [usize; 3],
        voxel_size: [f64; 3],
        buffer: BufferRef<'_>,
        options: &LoadOptions,
    ) -> Result<Self> {
        let count =
            file::checked_voxel_count(shape, buffer.bytes_per_sample(), options, "label buffer")?;
        if buffer.len() != count {
            return Err(Error::invalid(format!(
                "label buffer has {} samples but shape {}x{}x{} needs {count}",
                buffer.len(),
                shape[0],
                shape[1],
                shape[2]
            )));
        }
        let data = match buffer {
            BufferRef::U8(v) => LabelData::U8(v.to_vec()),
            BufferRef::U16(v) => LabelData::U16(v.to_vec()),
            BufferRef::U32(v) => LabelData::U32(v.to_vec()),
        };
        let mut volume = LabelVolume::new(shape, voxel_size, options.background, data)?;
        volume.apply_load_options(options)?;
        Ok(volume)
    }

    /// Applies the reader options: the voxel-size override (finite, positive), the
    /// background label (it must fit the sample width, else InvalidArgument), and label 0
    /// merged into a non-zero background.
    pub fn apply_load_options(&mut self, options: &LoadOptions) -> Result<()> {
        if let Some(size) = options.voxel_size_override {
            if size.iter().any(|v| !v.is_finite() || *v <= 0.0) {
                return Err(Error::invalid(format!(
                    "voxel size override must be finite and positive, got {size:?}"
                )));
            }
            self.voxel_size = size;
        }
        let max = self.max_representable_label();
        if options.background > max {
            return Err(Error::invalid(format!(
                "background label {} does not fit the {}-bit labels of the image (max {max})",
                options.background,
                self.data.bytes_per_sample() * 8
            )));
        }
        self.background = options.background;
        self.merge_zero_into_background();
        Ok(())
    }

    /// Largest label the sample width can hold.
    pub fn max_representable_label(&self) -> u32 {
        match self.data {
            LabelData::U8(_) => u8::MAX as u32,
            LabelData::U16(_) => u16::MAX as u32,
            LabelData::U32(_) => u32::MAX,
        }
    }

    /// The distinct labels present (background included), sorted increasingly.
    pub fn distinct_labels(&self) -> Vec<u32> {
        match &self.data {
            LabelData::U8(v) => present_in_table(v, 1 << 8),
            LabelData::U16(v) => present_in_table(v, 1 << 16),
            LabelData::U32(v) => distinct_by_sorting(v),
        }
    }

    /// Number of cells: the distinct labels other than the background.
    pub fn cell_count(&self) -> usize {
        let labels = self.distinct_labels();
        labels.len() - usize::from(labels.binary_search(&self.background).is_ok())
    }

    /// Returns the number of cells, or [`ErrorKind::NoCells`] when the volume holds only the
    /// background.
    pub fn require_cells(&self) -> Result<usize> {
        match self.cell_count() {
            0 => Err(Error::new(
                ErrorKind::NoCells,
                format!(
                    "the {}x{}x{} image holds no cell (only the background label {})",
                    self.shape[0], self.shape[1], self.shape[2], self.background
                ),
            )),
            n => Ok(n),
        }
    }

    /// Rewrites label 0 as the background label (no-op when the background is 0).
    pub fn merge_zero_into_background(&mut self) {
        let bg = self.background;
        if bg == 0 {
            return;
        }
        // Parallel chunks, each written only when it holds a 0 (counted first: a
        // vectorized pass without branches; most images have no 0 at all).
        fn merge<T: Copy + Default + PartialEq + Send + Sync>(v: &mut [T], bg: T) {
            v.par_chunks_mut(SCAN_CHUNK).for_each(|chunk| {
                if chunk.iter().filter(|&&x| x == T::default()).count() > 0 {
                    chunk
                        .iter_mut()
                        .filter(|x| **x == T::default())
                        .for_each(|x| *x = bg);
                }
            });
        }
        match &mut self.data {
            LabelData::U8(v) => merge(v, bg as u8),
            LabelData::U16(v) => merge(v, bg as u16),
            LabelData::U32(v) => merge(v, bg),
        }
    }
}

/// Samples per parallel chunk when scanning labels.
const SCAN_CHUNK: usize = 1 << 20;

/// Distinct values of small-width `samples` via per-chunk presence tables of `size` entries.
fn present_in_table<T: Copy + Into<u32> + Sync>(samples: &[T], size: usize) -> Vec<u32> {
    let present = samples
        .par_chunks(SCAN_CHUNK)
        .map(|chunk| {
            let mut seen = vec![false; size];
            chunk.iter().for_each(|&x| seen[x.into() as usize] = true);
            seen
        })
        .reduce(
            || vec![false; size],
            |mut a, b| {
                a.iter_mut().zip(b).for_each(|(x, y)| *x |= y);
                a
            },
        );
    (0..size as u32).filter(|&l| present[l as usize]).collect()
}

/// Distinct values of 32-bit `samples`: sorted, deduplicated chunks merged.
fn distinct_by_sorting(samples: &[u32]) -> Vec<u32> {
    let mut all: Vec<u32> = samples
        .par_chunks(SCAN_CHUNK)
        .flat_map_iter(|chunk| {
            let mut c = chunk.to_vec();
            c.sort_unstable();
            c.dedup();
            c
        })
        .collect();
    all.par_sort_unstable();
    all.dedup();
    all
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

/// The (index, label) of the samples of `data` whose label is one of `wanted` (sorted), in
/// index order; a table indexed by label answers the membership (wanted labels up to
/// 2^20), a binary search beyond.
fn indices_labelled<T: Copy + Into<u32> + Sync>(data: &[T], wanted: &[u32]) -> Vec<(usize, u32)> {
    const CHUNK: usize = 1 << 16;
    const TABLE_LIMIT: u32 = 1 << 20;
    let Some(&max) = wanted.last() else {
        return Vec::new();
    };
    let table: Vec<bool> = if max < TABLE_LIMIT {
        let mut t = vec![false; max as usize + 1];
        for &l in wanted {
            t[l as usize] = true;
        }
        t
    } else {
        Vec::new()
    };
    let is_wanted = |l: u32| {
        if table.is_empty() {
            wanted.binary_search(&l).is_ok()
        } else {
            table.get(l as usize).copied().unwrap_or(false)
        }
    };
    data.par_chunks(CHUNK)
        .enumerate()
        .flat_map_iter(|(c, chunk)| {
            chunk.iter().enumerate().filter_map(move |(i, &l)| {
                let l: u32 = l.into();
                is_wanted(l).then_some((c * CHUNK + i, l))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::file::test_util::TempFile;
    use super::*;

    #[test]
    fn from_buffer_copies_checks_and_merges_zero() {
        let labels: Vec<u16> = vec![0, 1, 2, 2, 3, 0];
        let v = LabelVolume::from_buffer(
            [3, 2, 1],
            [0.5, 0.5, 1.0],
            BufferRef::U16(&labels),
            &LoadOptions::default(),
        )
        .unwrap();
        assert_eq!(v.data(), &LabelData::U16(vec![1, 1, 2, 2, 3, 1]));
        assert_eq!(v.distinct_labels(), vec![1, 2, 3]);
        assert_eq!(v.cell_count(), 2);
        assert_eq!(v.require_cells().unwrap(), 2);
        let opts = LoadOptions::default();
        let err = |shape, size, buf| LabelVolume::from_buffer(shape, size, buf, &opts).unwrap_err();
        let short = [1u8; 5];
        assert_eq!(
            err([3, 2, 1], [1.0; 3], BufferRef::U8(&short)).kind,
            ErrorKind::InvalidArgument
        );
        assert_eq!(
            err([3, 2, 1], [1.0, f64::NAN, 1.0], BufferRef::U16(&labels)).kind,
            ErrorKind::InvalidArgument
        );
        assert_eq!(
            err([3, 2, 1], [1.0, 0.0, 1.0], BufferRef::U16(&labels)).kind,
            ErrorKind::InvalidArgument
        );
        assert_eq!(
            err([usize::MAX, 3, 1], [1.0; 3], BufferRef::U8(&short)).kind,
            ErrorKind::TooLarge
        );
        let tiny = LoadOptions {
            memory_limit: 11,
            ..LoadOptions::default()
        };
        let e = LabelVolume::from_buffer([3, 2, 1], [1.0; 3], BufferRef::U16(&labels), &tiny);
        assert_eq!(e.unwrap_err().kind, ErrorKind::TooLarge);
        let bg_too_big = LoadOptions {
            background: 300,
            ..LoadOptions::default()
        };
        let e = LabelVolume::from_buffer([5, 1, 1], [1.0; 3], BufferRef::U8(&short), &bg_too_big);
        assert_eq!(e.unwrap_err().kind, ErrorKind::InvalidArgument);
    }

    #[test]
    fn background_only_volume_has_no_cells() {
        let zeros = vec![0u32; 8];
        let v = LabelVolume::from_buffer(
            [2, 2, 2],
            [1.0; 3],
            BufferRef::U32(&zeros),
            &LoadOptions::default(),
        )
        .unwrap();
        assert_eq!(v.distinct_labels(), vec![1]);
        assert_eq!(v.cell_count(), 0);
        assert_eq!(v.require_cells().unwrap_err().kind, ErrorKind::NoCells);
        let keep = LoadOptions {
            background: 0,
            ..LoadOptions::default()
        };
        let v =
            LabelVolume::from_buffer([2, 2, 2], [1.0; 3], BufferRef::U32(&zeros), &keep).unwrap();
        assert_eq!(v.distinct_labels(), vec![0]);
        assert_eq!(v.require_cells().unwrap_err().kind, ErrorKind::NoCells);
    }

    #[test]
    fn distinct_labels_of_large_u32_volume_match_a_set() {
        let mut rng = crate::rng::Rng::new(11);
        let n = 3 * SCAN_CHUNK + 17;
        let labels: Vec<u32> = (0..n)
            .map(|_| 5 + rng.below(3000) as u32 * 1_000_003)
            .collect();
        let v = LabelVolume::from_buffer(
            [n, 1, 1],
            [1.0; 3],
            BufferRef::U32(&labels),
            &LoadOptions::default(),
        )
        .unwrap();
        let expected: std::collections::BTreeSet<u32> = labels.iter().copied().collect();
        assert_eq!(
            v.distinct_labels(),
            expected.into_iter().collect::<Vec<_>>()
        );
        assert_eq!(v.cell_count(), v.distinct_labels().len());
    }

    #[test]
    fn load_dispatches_by_magic_not_extension() {
        let vol = LabelVolume::new([2, 1, 1], [1.0; 3], 1, LabelData::U8(vec![1, 2])).unwrap();
        let gz = TempFile::new(".inr.gz");
        inr::write_inr(&vol, &gz.0).unwrap();
        let renamed = TempFile::new(".tif");
        std::fs::copy(&gz.0, &renamed.0).unwrap();
        assert_eq!(load(&renamed.0, &LoadOptions::default()).unwrap(), vol);
        let junk = TempFile::new(".inr");
        std::fs::write(&junk.0, b"hello world, not an image").unwrap();
        assert_eq!(
            load(&junk.0, &LoadOptions::default()).unwrap_err().kind,
            ErrorKind::BadFormat
        );
        let empty = TempFile::new(".inr");
        std::fs::write(&empty.0, b"").unwrap();
        assert_eq!(
            load(&empty.0, &LoadOptions::default()).unwrap_err().kind,
            ErrorKind::BadFormat
        );
        let missing = TempFile::new(".inr");
        assert_eq!(
            load(&missing.0, &LoadOptions::default()).unwrap_err().kind,
            ErrorKind::FileNotFound
        );
    }

    #[test]
    fn voxels_labelled_lists_the_wanted_labels_in_index_order() {
        let data: Vec<u32> = (0..200_000u32)
            .map(|i| [1, 7, 3, 2_000_000][i as usize % 4])
            .collect();
        let volume = LabelVolume::new([100, 100, 20], [1.0; 3], 1, LabelData::U32(data)).unwrap();
        // The table path (labels below 2^20) and the binary search (a label above).
        for wanted in [vec![3, 7], vec![3, 2_000_000]] {
            let found = volume.voxels_labelled(&wanted);
            assert_eq!(found.len(), 100_000);
            assert!(found.windows(2).all(|w| w[0].0 < w[1].0));
            assert!(
                found
                    .iter()
                    .all(|&(i, l)| volume.data().get(i) == l && wanted.contains(&l))
            );
        }
        assert!(volume.voxels_labelled(&[]).is_empty());
        assert_eq!(volume.voxel_of(volume.index(3, 4, 5)), [3, 4, 5]);
    }
}
