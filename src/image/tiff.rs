//! Multi-page TIFF label stacks through the `tiff` crate: one page per z slice, 8/16/32-bit
//! unsigned grayscale, uncompressed, LZW, Deflate or PackBits.
//!
//! Voxel size, ImageJ convention: when the first page's ImageDescription starts with
//! `ImageJ=`, x and y come from XResolution / YResolution (pixels per unit, so the size is
//! 1 / resolution) and z from the `spacing=` line; `unit=` converts nm / mm / cm / m to µm
//! (micron, um and µm are taken as is). Without ImageJ metadata the voxel size is 1 µm.
//! [`write_tiff`] writes the same metadata, so Fiji and this reader get the voxel size back.
//! ImageJ's "virtual" big stacks (one IFD followed by raw slices) are not supported: their
//! `images=` disagrees with the page count, which is an error.

use std::collections::BTreeMap;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::Path;

use ::tiff::decoder::{Decoder, DecodingResult, Limits};
use ::tiff::encoder::colortype::{ColorType as EncColorType, Gray8, Gray16, Gray32};
use ::tiff::encoder::compression::DeflateLevel;
use ::tiff::encoder::{Compression, Rational, TiffEncoder, TiffKind, TiffValue};
use ::tiff::tags::Tag;
use ::tiff::{ColorType, TiffError};

use super::file;
use super::{LabelData, LabelVolume, LoadOptions};
use crate::{Error, ErrorKind, Result};

/// Compression of the pages written by [`write_tiff_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TiffCompression {
    /// No compression.
    None,
    /// LZW.
    Lzw,
    /// Deflate ("ZIP" in ImageJ), the default: label images compress very well.
    #[default]
    Deflate,
    /// PackBits run-length encoding.
    PackBits,
}

impl TiffCompression {
    fn to_encoder(self) -> Compression {
        match self {
            TiffCompression::None => Compression::Uncompressed,
            TiffCompression::Lzw => Compression::Lzw,
            TiffCompression::Deflate => Compression::Deflate(DeflateLevel::Fast),
            TiffCompression::PackBits => Compression::Packbits,
        }
    }
}

/// Reads a multi-page TIFF label stack (one page per z slice) and applies `options`.
///
/// Before the decoder reads the file, its IFD chain is checked against the file's size
/// ([`check_ifd_chain`]). Before the label buffer is allocated, every page is checked: same size and sample
/// type as the first, a supported compression, strips (or tiles) inside the file that
/// can hold the page's samples at that compression's largest expansion ratio, and, with
/// ImageJ metadata, as many pages as its `images=` announces. So a small file cannot make
/// the reader allocate more than a bounded multiple of its own size.
pub fn read_tiff(path: &Path, options: &LoadOptions) -> Result<LabelVolume> {
    let file_len = std::fs::metadata(path)
        .map_err(|e| file::io_error(path, "reading metadata", e))?
        .len();
    let mut reader = BufReader::with_capacity(1 << 20, file::open(path)?);
    check_ifd_chain(&mut reader, path, file_len)?;
    let mut decoder = Decoder::new(reader)
        .map_err(|e| tiff_error(path, e))?
        .with_limits(decoder_limits(options));
    let (nx, ny, bits) = page_format(&mut decoder, path, 0)?;
    let imagej = imagej_description(&mut decoder, path)?;
    let voxel_size = voxel_size_from_metadata(&mut decoder, imagej.as_ref(), path)?;
    let nz = check_pages(&mut decoder, path, (nx, ny, bits), file_len)?;
    if let Some(ij) = &imagej {
        ij.check_page_count(nz, path)?;
    }
    let shape = [nx, ny, nz];
    let count = file::checked_voxel_count(
        shape,
        bits / 8,
        options,
        &format!("{} (TIFF)", path.display()),
    )?;
    let data = read_pages(&mut decoder, path, shape, bits, count)?;
    let mut volume = LabelVolume::new(shape, voxel_size, options.background, data)
        .map_err(|e| Error::new(e.kind, format!("{}: {}", path.display(), e.message)))?;
    volume.apply_load_options(options)?;
    Ok(volume)
}

/// Walks the IFD chain in the file's bytes before the `tiff` decoder reads it (the decoder
/// reserves room for an entry's announced number of values before reading them): every
/// IFD and every entry's out-of-line values must lie inside the file
/// ([`ErrorKind::Truncated`]), and IFDs may neither overlap nor loop
/// ([`ErrorKind::BadFormat`]), so the decoder's work and allocations are bounded by the
/// file's size. Leaves the reader at the start of the file.
fn check_ifd_chain<R: Read + Seek>(reader: &mut R, path: &Path, file_len: u64) -> Result<()> {
    let p = path.display();
    let io = |e| file::io_error(path, "reading TIFF", e);
    let mut head = [0u8; 16];
    let n = read_up_to(reader, &mut head).map_err(io)?;
    let big_endian = head.starts_with(b"MM");
    let word = |b: &[u8]| read_uint(b, big_endian);
    let magic = word(&head[2..4]);
    if n < 4 || !(head.starts_with(b"II") || big_endian) || !(magic == 42 || magic == 43) {
        // Not a TIFF: the decoder says so.
        reader.seek(SeekFrom::Start(0)).map_err(io)?;
        return Ok(());
    }
    let big = magic == 43;
    let (offset_len, count_len, entry_len) = if big { (8, 8, 20) } else { (4, 2, 12) };
    if n < 4 + offset_len + if big { 4 } else { 0 } {
        return Err(Error::new(
            ErrorKind::Truncated,
            format!("{p}: TIFF header cut short"),
        ));
    }
    let first_at = if big { 8 } else { 4 };
    let mut next = word(&head[first_at..first_at + offset_len]);
    let mut ifds: BTreeMap<u64, u64> = BTreeMap::new();
    while next != 0 {
        let start = next;
        let past_end = |what: &str| {
            Error::new(
                ErrorKind::Truncated,
                format!(
                    "{p}: TIFF {what} at offset {start} runs past the end of the {file_len}-byte file"
                ),
            )
        };
        let mut count_bytes = [0u8; 8];
        if start
            .checked_add(count_len as u64)
            .is_none_or(|e| e > file_len)
        {
            return Err(past_end("IFD"));
        }
        reader.seek(SeekFrom::Start(start)).map_err(io)?;
        reader
            .read_exact(&mut count_bytes[..count_len])
            .map_err(io)?;
        let entries = word(&count_bytes[..count_len]);
        let end = entries
            .checked_mul(entry_len as u64)
            .and_then(|b| b.checked_add(start + (count_len + offset_len) as u64))
            .filter(|&e| e <= file_len)
            .ok_or_else(|| past_end("IFD"))?;
        let overlaps = ifds
            .range(..end)
            .next_back()
            .is_some_and(|(_, &e)| e > start);
        if overlaps {
            return Err(Error::new(
                ErrorKind::BadFormat,
                format!(
                    "{p}: TIFF IFD at offset {start} overlaps another IFD (or the chain loops)"
                ),
            ));
        }
        ifds.insert(start, end);
        let mut table = vec![0u8; (end - start) as usize - count_len];
        reader.read_exact(&mut table).map_err(io)?;
        let (rows, link) = table.split_at(table.len() - offset_len);
        for entry in rows.chunks_exact(entry_len) {
            check_entry(entry, big, big_endian, file_len, path)?;
        }
        next = word(link);
    }
    reader.seek(SeekFrom::Start(0)).map_err(io)?;
    Ok(())
}

/// Checks that one IFD entry's values lie inside the file.
fn check_entry(
    entry: &[u8],
    big: bool,
    big_endian: bool,
    file_len: u64,
    path: &Path,
) -> Result<()> {
    let word = |b: &[u8]| read_uint(b, big_endian);
    let (tag, kind) = (word(&entry[0..2]), word(&entry[2..4]));
    let (count, value) = if big {
        (word(&entry[4..12]), &entry[12..20])
    } else {
        (word(&entry[4..8]), &entry[8..12])
    };
    let size = match kind {
        1 | 2 | 6 | 7 => 1,
        3 | 8 => 2,
        4 | 9 | 11 | 13 => 4,
        5 | 10 | 12 | 16 | 17 | 18 => 8,
        _ => return Ok(()), // unknown types are skipped by the decoder
    };
    let bytes = count.checked_mul(size);
    if bytes.is_some_and(|b| b <= value.len() as u64) {
        return Ok(());
    }
    let offset = word(value);
    if bytes
        .and_then(|b| b.checked_add(offset))
        .is_none_or(|e| e > file_len)
    {
        return Err(Error::new(
            ErrorKind::Truncated,
            format!(
                "{}: TIFF tag {tag} announces {count} values of {size} bytes at offset {offset}, \
                 past the end of the {file_len}-byte file",
                path.display()
            ),
        ));
    }
    Ok(())
}

/// An unsigned integer of 1 to 8 bytes in the file's byte order.
fn read_uint(bytes: &[u8], big_endian: bool) -> u64 {
    let fold = |acc: u64, &b: &u8| (acc << 8) | u64::from(b);
    if big_endian {
        bytes.iter().fold(0, fold)
    } else {
        bytes.iter().rev().fold(0, fold)
    }
}

/// Reads as many bytes as `buf` holds or the stream has; returns how many.
fn read_up_to<R: Read>(reader: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match reader.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

/// The `tiff` decoder's limits: one decoded page (or one IFD entry's values) may take up
/// to the memory limit; the entries and pages are checked against the file's size before
/// that ([`check_ifd_chain`], [`check_page_data`]).
fn decoder_limits(options: &LoadOptions) -> Limits {
    let mut limits = Limits::default();
    limits.decoding_buffer_size = usize::try_from(options.memory_limit)
        .unwrap_or(usize::MAX)
        .min(isize::MAX as usize);
    limits
}

/// Width, height and bits per sample of the current page, which must be single-sample
/// unsigned grayscale of 8, 16 or 32 bits.
fn page_format<R: std::io::Read + Seek>(
    decoder: &mut Decoder<R>,
    path: &Path,
    page: usize,
) -> Result<(usize, usize, usize)> {
    let (w, h) = decoder.dimensions().map_err(|e| tiff_error(path, e))?;
    let color = decoder.colortype().map_err(|e| tiff_error(path, e))?;
    let bits = match color {
        ColorType::Gray(b @ (8 | 16 | 32)) => b as usize,
        other => {
            return Err(Error::new(
                ErrorKind::UnsupportedSampleType,
                format!(
                    "{}: TIFF page {page} is {other:?}; label stacks must be single-sample \
                     8, 16 or 32-bit grayscale",
                    path.display()
                ),
            ));
        }
    };
    Ok((w as usize, h as usize, bits))
}

/// Walks every page (IFD): each must have the first page's format and data its strips can
/// hold ([`check_page_data`]). Returns the number of pages and leaves the decoder on the
/// first page.
fn check_pages<R: std::io::Read + Seek>(
    decoder: &mut Decoder<R>,
    path: &Path,
    format: (usize, usize, usize),
    file_len: u64,
) -> Result<usize> {
    let mut pages = 1;
    check_page_data(decoder, path, 0, format, file_len)?;
    while decoder.more_images() {
        decoder.next_image().map_err(|e| tiff_error(path, e))?;
        let page = pages;
        let this = page_format(decoder, path, page)?;
        if this != format {
            return Err(Error::new(
                ErrorKind::BadFormat,
                format!(
                    "{}: TIFF page {page} is {}x{} with {} bits, page 0 is {}x{} with {} bits",
                    path.display(),
                    this.0,
                    this.1,
                    this.2,
                    format.0,
                    format.1,
                    format.2
                ),
            ));
        }
        check_page_data(decoder, path, page, format, file_len)?;
        pages += 1;
    }
    decoder.seek_to_image(0).map_err(|e| tiff_error(path, e))?;
    Ok(pages)
}

/// The largest number of bytes one stored byte can decode to, per supported compression
/// (TIFF tag values): none 1, PackBits 64 (2 bytes for a run of 128), Deflate 1032 (its
/// format's limit), LZW 4096 (a 9-bit or longer code stands for at most 4096 bytes);
/// `None` for a compression the reader does not take.
fn expansion_ratio(compression: u32) -> Option<u64> {
    match compression {
        1 => Some(1),
        32773 => Some(64),
        8 | 0x80B2 => Some(1032),
        5 => Some(4096),
        _ => None,
    }
}

/// Checks the current page's data against the file before anything is decoded: a
/// supported compression, every strip (or tile) inside the file, and strips that can hold
/// the page's `width · height · bits / 8` bytes.
fn check_page_data<R: std::io::Read + Seek>(
    decoder: &mut Decoder<R>,
    path: &Path,
    page: usize,
    (w, h, bits): (usize, usize, usize),
    file_len: u64,
) -> Result<()> {
    let p = path.display();
    let compression = decoder
        .find_tag_unsigned::<u32>(Tag::Compression)
        .map_err(|e| tiff_error(path, e))?
        .unwrap_or(1);
    let ratio = expansion_ratio(compression).ok_or_else(|| {
        Error::new(
            ErrorKind::UnsupportedSampleType,
            format!(
                "{p}: TIFF page {page} uses compression {compression}; label stacks must be \
                 uncompressed, LZW, Deflate or PackBits"
            ),
        )
    })?;
    let (offsets, counts) = chunk_table(decoder, path, page)?;
    let mut stored = 0u64;
    for (i, (&offset, &count)) in offsets.iter().zip(&counts).enumerate() {
        if offset.checked_add(count).is_none_or(|end| end > file_len) {
            return Err(Error::new(
                ErrorKind::Truncated,
                format!(
                    "{p}: TIFF page {page}: strip {i} ({count} bytes at offset {offset}) ends \
                     past the end of the {file_len}-byte file"
                ),
            ));
        }
        stored += count;
    }
    let needed = (w as u64) * (h as u64) * (bits as u64 / 8);
    if stored.saturating_mul(ratio) < needed {
        return Err(Error::new(
            ErrorKind::Truncated,
            format!(
                "{p}: TIFF page {page} announces {w}x{h} samples of {bits} bits ({needed} \
                 bytes) but its strips hold {stored} bytes, too few at compression {compression}"
            ),
        ));
    }
    Ok(())
}

/// The offsets and byte counts of the current page's strips, or of its tiles.
fn chunk_table<R: std::io::Read + Seek>(
    decoder: &mut Decoder<R>,
    path: &Path,
    page: usize,
) -> Result<(Vec<u64>, Vec<u64>)> {
    let err = |e| tiff_error(path, e);
    for (offsets, counts) in [
        (Tag::StripOffsets, Tag::StripByteCounts),
        (Tag::TileOffsets, Tag::TileByteCounts),
    ] {
        if let Some(c) = decoder.find_tag(counts).map_err(err)? {
            let counts = c.into_u64_vec().map_err(err)?;
            let offsets = match decoder.find_tag(offsets).map_err(err)? {
                Some(o) => o.into_u64_vec().map_err(err)?,
                None => Vec::new(),
            };
            if offsets.len() != counts.len() {
                return Err(Error::new(
                    ErrorKind::BadFormat,
                    format!(
                        "{}: TIFF page {page} has {} {offsets:?} but {} {counts:?}",
                        path.display(),
                        offsets.len(),
                        counts.len()
                    ),
                ));
            }
            return Ok((offsets, counts));
        }
    }
    Err(Error::new(
        ErrorKind::BadFormat,
        format!(
            "{}: TIFF page {page} has no StripByteCounts nor TileByteCounts",
            path.display()
        ),
    ))
}

/// Decodes every page (checked by [`check_pages`]) into one buffer of `count` samples (x
/// fastest, one page per z).
fn read_pages<R: std::io::Read + Seek>(
    decoder: &mut Decoder<R>,
    path: &Path,
    shape: [usize; 3],
    bits: usize,
    count: usize,
) -> Result<LabelData> {
    let mut data = match bits {
        8 => LabelData::U8(Vec::with_capacity(count)),
        16 => LabelData::U16(Vec::with_capacity(count)),
        _ => LabelData::U32(Vec::with_capacity(count)),
    };
    let mut page_buf = DecodingResult::U8(Vec::new());
    for page in 0..shape[2] {
        if page > 0 {
            // The formats were checked by `check_pages`.
            decoder.next_image().map_err(|e| tiff_error(path, e))?;
        }
        decoder
            .read_image_to_buffer(&mut page_buf)
            .map_err(|e| tiff_error(path, e))?;
        append_page(&mut data, &page_buf, shape[0] * shape[1], path, page)?;
    }
    Ok(data)
}

/// Appends one decoded page to `data`, refusing signed or floating-point samples.
fn append_page(
    data: &mut LabelData,
    page: &DecodingResult,
    page_len: usize,
    path: &Path,
    index: usize,
) -> Result<()> {
    let appended = match (data, page) {
        (LabelData::U8(d), DecodingResult::U8(p)) => extend_exact(d, p, page_len),
        (LabelData::U16(d), DecodingResult::U16(p)) => extend_exact(d, p, page_len),
        (LabelData::U32(d), DecodingResult::U32(p)) => extend_exact(d, p, page_len),
        _ => {
            return Err(Error::new(
                ErrorKind::UnsupportedSampleType,
                format!(
                    "{}: TIFF page {index} holds signed or floating-point samples; \
                     labels must be unsigned integers",
                    path.display()
                ),
            ));
        }
    };
    if appended {
        Ok(())
    } else {
        Err(Error::new(
            ErrorKind::Truncated,
            format!(
                "{}: TIFF page {index} decoded to too few samples",
                path.display()
            ),
        ))
    }
}

/// Appends the first `len` samples of `page` to `out`; false when the page is shorter.
fn extend_exact<T: Copy>(out: &mut Vec<T>, page: &[T], len: usize) -> bool {
    match page.get(..len) {
        Some(p) => {
            out.extend_from_slice(p);
            true
        }
        None => false,
    }
}

/// The ImageJ metadata of the first page's ImageDescription, `None` when there is none.
fn imagej_description<R: std::io::Read + Seek>(
    decoder: &mut Decoder<R>,
    path: &Path,
) -> Result<Option<ImageJDescription>> {
    match decoder.find_tag(Tag::ImageDescription) {
        Ok(Some(::tiff::decoder::ifd::Value::Ascii(s))) => Ok(ImageJDescription::parse(&s)),
        Ok(_) => Ok(None),
        Err(e) => Err(tiff_error(path, e)),
    }
}

/// Voxel size (µm) from the ImageJ metadata of the first page, 1 µm when there is none.
fn voxel_size_from_metadata<R: std::io::Read + Seek>(
    decoder: &mut Decoder<R>,
    imagej: Option<&ImageJDescription>,
    path: &Path,
) -> Result<[f64; 3]> {
    let Some(imagej) = imagej else {
        return Ok([1.0; 3]);
    };
    let scale = imagej.unit_to_micron();
    let x = resolution_to_size(decoder, Tag::XResolution, path)?;
    let y = resolution_to_size(decoder, Tag::YResolution, path)?;
    let z = imagej.spacing.unwrap_or(1.0);
    let size = [x * scale, y * scale, z * scale];
    if size.iter().any(|v| !v.is_finite() || *v <= 0.0) {
        return Err(Error::new(
            ErrorKind::BadFormat,
            format!(
                "{}: ImageJ metadata give a non-positive voxel size {size:?}",
                path.display()
            ),
        ));
    }
    Ok(size)
}

/// 1 / resolution for the X or Y resolution tag (1 when absent).
fn resolution_to_size<R: std::io::Read + Seek>(
    decoder: &mut Decoder<R>,
    tag: Tag,
    path: &Path,
) -> Result<f64> {
    use ::tiff::decoder::ifd::Value;
    let resolution = match decoder.find_tag(tag).map_err(|e| tiff_error(path, e))? {
        None => return Ok(1.0),
        Some(Value::Rational(n, d)) if d != 0 => n as f64 / d as f64,
        Some(Value::Float(f)) => f as f64,
        Some(Value::Double(f)) => f,
        Some(other) => {
            return Err(Error::new(
                ErrorKind::BadFormat,
                format!("{}: TIFF {tag:?} is {other:?}", path.display()),
            ));
        }
    };
    if resolution.is_finite() && resolution > 0.0 {
        Ok(1.0 / resolution)
    } else {
        Err(Error::new(
            ErrorKind::BadFormat,
            format!(
                "{}: TIFF {tag:?} = {resolution} is not positive",
                path.display()
            ),
        ))
    }
}

/// The fields of an ImageJ ImageDescription that give the voxel size and the stack's
/// extent.
#[derive(Debug, Clone, PartialEq)]
struct ImageJDescription {
    spacing: Option<f64>,
    unit: Option<String>,
    /// `images=`: the number of pages of the stack (`None` when absent or not a number).
    images: Option<u64>,
    /// `channels=` and `frames=` (1 when absent).
    channels: u64,
    frames: u64,
}

impl ImageJDescription {
    /// Parses `ImageJ=…\nkey=value…`; `None` when the text is not ImageJ metadata.
    fn parse(text: &str) -> Option<Self> {
        if !text.starts_with("ImageJ=") {
            return None;
        }
        let mut d = ImageJDescription {
            spacing: None,
            unit: None,
            images: None,
            channels: 1,
            frames: 1,
        };
        for line in text.lines() {
            match line.split_once('=') {
                Some(("spacing", v)) => d.spacing = v.trim().parse::<f64>().ok(),
                Some(("unit", v)) => d.unit = Some(v.trim().to_string()),
                Some(("images", v)) => d.images = v.trim().parse().ok(),
                Some(("channels", v)) => d.channels = v.trim().parse().unwrap_or(1),
                Some(("frames", v)) => d.frames = v.trim().parse().unwrap_or(1),
                _ => {}
            }
        }
        Some(d)
    }

    /// Checks the file's page count against the stack the metadata announce: one channel
    /// and one frame (else [`ErrorKind::UnsupportedSampleType`]), `images=` pages (else
    /// [`ErrorKind::BadFormat`]: missing or extra pages, or an ImageJ "virtual" stack whose
    /// slices follow one IFD as raw data).
    fn check_page_count(&self, pages: usize, path: &Path) -> Result<()> {
        if self.channels > 1 || self.frames > 1 {
            return Err(Error::new(
                ErrorKind::UnsupportedSampleType,
                format!(
                    "{}: ImageJ hyperstack with {} channels and {} frames; label stacks have \
                     one of each",
                    path.display(),
                    self.channels,
                    self.frames
                ),
            ));
        }
        match self.images {
            Some(images) if images != pages as u64 => Err(Error::new(
                ErrorKind::BadFormat,
                format!(
                    "{}: the ImageJ metadata announce images={images} but the file has {pages} \
                     pages (IFDs)",
                    path.display()
                ),
            )),
            _ => Ok(()),
        }
    }

    /// Factor converting the ImageJ unit to µm (1 for micron or an unknown unit).
    fn unit_to_micron(&self) -> f64 {
        match self.unit.as_deref() {
            Some("nm") => 1e-3,
            Some("mm") => 1e3,
            Some("cm") => 1e4,
            Some("m") => 1e6,
            _ => 1.0,
        }
    }
}

/// Maps a `tiff` crate error to the library's error kinds.
fn tiff_error(path: &Path, e: TiffError) -> Error {
    let p = path.display();
    match e {
        TiffError::IoError(io) => file::io_error(path, "reading TIFF", io),
        TiffError::FormatError(f) => {
            Error::new(ErrorKind::BadFormat, format!("{p}: malformed TIFF: {f}"))
        }
        TiffError::UnsupportedError(u) => Error::new(
            ErrorKind::UnsupportedSampleType,
            format!("{p}: unsupported TIFF feature: {u}"),
        ),
        TiffError::LimitsExceeded | TiffError::IntSizeError => {
            Error::new(ErrorKind::TooLarge, format!("{p}: TIFF too large: {e}"))
        }
        other => Error::new(ErrorKind::BadFormat, format!("{p}: TIFF error: {other}")),
    }
}

/// Writes `volume` as a Deflate-compressed multi-page TIFF with ImageJ metadata.
pub fn write_tiff(volume: &LabelVolume, path: &Path) -> Result<()> {
    write_tiff_with(volume, path, TiffCompression::default())
}

/// Data above this size go to a BigTIFF file (classic TIFF offsets are 32-bit).
const BIGTIFF_THRESHOLD: u64 = 0xF000_0000;

/// Writes `volume` as a multi-page TIFF (one page per z slice) with `compression` and the
/// ImageJ metadata giving the voxel size (resolution = 1 / voxel size, `spacing`, `unit=micron`).
pub fn write_tiff_with(
    volume: &LabelVolume,
    path: &Path,
    compression: TiffCompression,
) -> Result<()> {
    let [nx, ny, _] = volume.shape();
    if u32::try_from(nx).is_err() || u32::try_from(ny).is_err() {
        return Err(Error::new(
            ErrorKind::TooLarge,
            format!(
                "{}: slices {nx}x{ny} are too large for TIFF",
                path.display()
            ),
        ));
    }
    let mut out = BufWriter::with_capacity(1 << 20, file::create(path)?);
    let bytes = (volume.len() * volume.data().bytes_per_sample()) as u64;
    let err = |e| tiff_error(path, e);
    if bytes > BIGTIFF_THRESHOLD {
        let mut enc = TiffEncoder::new_big(&mut out)
            .map_err(err)?
            .with_compression(compression.to_encoder());
        write_volume(&mut enc, volume).map_err(err)?;
    } else {
        let mut enc = TiffEncoder::new(&mut out)
            .map_err(err)?
            .with_compression(compression.to_encoder());
        write_volume(&mut enc, volume).map_err(err)?;
    }
    out.flush()
        .map_err(|e| file::io_error(path, "writing TIFF", e))
}

/// Writes all the slices of `volume` in its native sample width.
fn write_volume<W: Write + Seek, K: TiffKind>(
    enc: &mut TiffEncoder<W, K>,
    volume: &LabelVolume,
) -> ::tiff::TiffResult<()> {
    match volume.data() {
        LabelData::U8(v) => write_slices::<_, K, Gray8>(enc, volume, v),
        LabelData::U16(v) => write_slices::<_, K, Gray16>(enc, volume, v),
        LabelData::U32(v) => write_slices::<_, K, Gray32>(enc, volume, v),
    }
}

/// Writes the z slices of `samples` as pages of colour type `C`, with the ImageJ metadata.
fn write_slices<W: Write + Seek, K: TiffKind, C: EncColorType>(
    enc: &mut TiffEncoder<W, K>,
    volume: &LabelVolume,
    samples: &[C::Inner],
) -> ::tiff::TiffResult<()>
where
    [C::Inner]: TiffValue,
{
    let [nx, ny, nz] = volume.shape();
    let [vx, vy, vz] = volume.voxel_size();
    let description =
        format!("ImageJ=1.54f\nimages={nz}\nslices={nz}\nunit=micron\nspacing={vz}\nloop=false\n");
    for (z, slice) in samples.chunks(nx * ny).enumerate() {
        let mut image = enc.new_image::<C>(nx as u32, ny as u32)?;
        if z == 0 {
            image
                .encoder()
                .write_tag(Tag::ImageDescription, description.as_str())?;
        }
        image.x_resolution(size_to_resolution(vx));
        image.y_resolution(size_to_resolution(vy));
        image.write_data(slice)?;
    }
    Ok(())
}

/// The resolution (pixels per µm) of a voxel size `size` as a rational n/d, as exact as
/// 32-bit numerators and denominators allow.
fn size_to_resolution(size: f64) -> Rational {
    // resolution = 1 / size = scale / (size * scale); pick the largest power-of-ten scale
    // keeping both terms in u32.
    let mut scale = 1e9f64;
    while scale > 1.0 && size * scale > u32::MAX as f64 {
        scale /= 10.0;
    }
    let d = (size * scale).round().clamp(1.0, u32::MAX as f64) as u32;
    Rational { n: scale as u32, d }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::file::test_util::TempFile;

    fn sample_volume(bits: usize) -> LabelVolume {
        let shape = [7, 5, 4];
        let n = 7 * 5 * 4;
        let data = match bits {
            8 => LabelData::U8((0..n).map(|i| (i % 9 + 1) as u8).collect()),
            16 => LabelData::U16((0..n).map(|i| (i * 613 % 65535 + 1) as u16).collect()),
            _ => LabelData::U32((0..n).map(|i| (i as u32) * 1_000_003 + 1).collect()),
        };
        LabelVolume::new(shape, [0.194704, 0.25, 0.8], 1, data).unwrap()
    }

    #[test]
    fn round_trips_every_width_and_compression_with_voxel_size() {
        for bits in [8, 16, 32] {
            let vol = sample_volume(bits);
            for c in [
                TiffCompression::None,
                TiffCompression::Lzw,
                TiffCompression::Deflate,
                TiffCompression::PackBits,
            ] {
                let f = TempFile::new(".tif");
                write_tiff_with(&vol, &f.0, c).unwrap();
                let back = read_tiff(&f.0, &LoadOptions::default()).unwrap();
                assert_eq!(back.shape(), vol.shape(), "{bits} {c:?}");
                assert_eq!(back.data(), vol.data(), "{bits} {c:?}");
                for (a, b) in back.voxel_size().iter().zip(vol.voxel_size()) {
                    assert!((a - b).abs() < 1e-9 * b, "{bits} {c:?}: {a} vs {b}");
                }
                let loaded = crate::image::load(&f.0, &LoadOptions::default()).unwrap();
                assert_eq!(loaded, back);
            }
        }
    }

    #[test]
    fn the_compression_tag_is_the_requested_one() {
        let vol = sample_volume(16);
        for (c, tag) in [
            (TiffCompression::None, 1u16),
            (TiffCompression::Lzw, 5),
            (TiffCompression::Deflate, 8),
            (TiffCompression::PackBits, 32773),
        ] {
            let f = TempFile::new(".tif");
            write_tiff_with(&vol, &f.0, c).unwrap();
            let mut d = Decoder::new(std::fs::File::open(&f.0).unwrap()).unwrap();
            assert_eq!(
                d.get_tag_u32(Tag::Compression).unwrap(),
                tag as u32,
                "{c:?}"
            );
        }
    }

    #[test]
    fn plain_tiff_without_imagej_metadata_has_unit_voxels() {
        let f = TempFile::new(".tif");
        {
            let mut enc = TiffEncoder::new(std::fs::File::create(&f.0).unwrap()).unwrap();
            for z in 0..3u16 {
                enc.write_image::<Gray16>(2, 2, &[z, z + 1, z + 2, 0])
                    .unwrap();
            }
        }
        let v = read_tiff(&f.0, &LoadOptions::default()).unwrap();
        assert_eq!(v.shape(), [2, 2, 3]);
        assert_eq!(v.voxel_size(), [1.0; 3]);
        assert_eq!(v.label(1, 0, 2), 3);
        assert_eq!(v.label(1, 1, 2), 1, "label 0 merged into background 1");
    }

    #[test]
    fn parses_imagej_units() {
        let d = ImageJDescription::parse("ImageJ=1.53t\nimages=4\nunit=nm\nspacing=250\n").unwrap();
        assert_eq!(d.spacing, Some(250.0));
        assert_eq!(d.unit_to_micron(), 1e-3);
        assert!(ImageJDescription::parse("made by a scanner").is_none());
    }

    #[test]
    fn rejects_float_signed_and_rgb() {
        use ::tiff::encoder::colortype::{Gray32Float, GrayI16, RGB8};
        let float = TempFile::new(".tif");
        TiffEncoder::new(std::fs::File::create(&float.0).unwrap())
            .unwrap()
            .write_image::<Gray32Float>(2, 1, &[1.0, 2.0])
            .unwrap();
        let signed = TempFile::new(".tif");
        TiffEncoder::new(std::fs::File::create(&signed.0).unwrap())
            .unwrap()
            .write_image::<GrayI16>(2, 1, &[1, -2])
            .unwrap();
        let rgb = TempFile::new(".tif");
        TiffEncoder::new(std::fs::File::create(&rgb.0).unwrap())
            .unwrap()
            .write_image::<RGB8>(1, 1, &[1, 2, 3])
            .unwrap();
        for f in [&float, &signed, &rgb] {
            let e = read_tiff(&f.0, &LoadOptions::default()).unwrap_err();
            assert_eq!(e.kind, ErrorKind::UnsupportedSampleType, "{}", e.message);
        }
    }

    #[test]
    fn pages_of_different_sizes_are_bad_format() {
        let f = TempFile::new(".tif");
        {
            let mut enc = TiffEncoder::new(std::fs::File::create(&f.0).unwrap()).unwrap();
            enc.write_image::<Gray8>(2, 2, &[1, 2, 3, 4]).unwrap();
            enc.write_image::<Gray8>(3, 1, &[1, 2, 3]).unwrap();
        }
        let e = read_tiff(&f.0, &LoadOptions::default()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::BadFormat, "{}", e.message);
        let mixed = TempFile::new(".tif");
        {
            let mut enc = TiffEncoder::new(std::fs::File::create(&mixed.0).unwrap()).unwrap();
            enc.write_image::<Gray8>(1, 1, &[1]).unwrap();
            enc.write_image::<Gray16>(1, 1, &[1]).unwrap();
        }
        let e = read_tiff(&mixed.0, &LoadOptions::default()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::BadFormat, "{}", e.message);
    }

    #[test]
    fn truncated_and_garbage_tiffs_fail_cleanly() {
        let vol = sample_volume(16);
        let f = TempFile::new(".tif");
        write_tiff_with(&vol, &f.0, TiffCompression::None).unwrap();
        let bytes = std::fs::read(&f.0).unwrap();
        let cut = TempFile::new(".tif");
        std::fs::write(&cut.0, &bytes[..bytes.len() / 3]).unwrap();
        let e = read_tiff(&cut.0, &LoadOptions::default()).unwrap_err();
        assert!(
            matches!(e.kind, ErrorKind::Truncated | ErrorKind::BadFormat),
            "{:?} {}",
            e.kind,
            e.message
        );
        let garbage = TempFile::new(".tif");
        std::fs::write(&garbage.0, b"II*\0\xff\xff\xff\x7f junk").unwrap();
        let e = read_tiff(&garbage.0, &LoadOptions::default()).unwrap_err();
        assert!(
            matches!(e.kind, ErrorKind::Truncated | ErrorKind::BadFormat),
            "{:?} {}",
            e.kind,
            e.message
        );
        let missing = TempFile::new(".tif");
        let e = read_tiff(&missing.0, &LoadOptions::default()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::FileNotFound);
    }

    #[test]
    fn memory_limit_applies_to_tiff() {
        let vol = sample_volume(32);
        let f = TempFile::new(".tif");
        write_tiff(&vol, &f.0).unwrap();
        let opts = LoadOptions {
            memory_limit: 100,
            ..LoadOptions::default()
        };
        assert_eq!(
            read_tiff(&f.0, &opts).unwrap_err().kind,
            ErrorKind::TooLarge
        );
    }

    #[test]
    fn resolution_rationals_are_precise() {
        for size in [0.194704, 0.40049, 1.0, 100.0, 1.33333, 3000.0, 1e-4] {
            let r = size_to_resolution(size);
            let back = r.d as f64 / r.n as f64;
            assert!((back - size).abs() <= 1e-6 * size, "{size} -> {back}");
        }
    }
}
