//! INRIMAGE-4 (`.inr`) and gzip-compressed (`.inr.gz`) label images, the MARS-ALT /
//! timagetk format: a text header (a multiple of 256 bytes, `#INRIMAGE-4#{` … `##}\n`)
//! followed by the raw samples, x fastest. Reading streams the (possibly gzip-compressed)
//! file: the header is parsed and the size checked against the memory limit (and, for a
//! plain file, against the file's length) before the label buffer is allocated, then the
//! samples are decoded in 1 MiB chunks into a buffer that grows with the data read (so a
//! small compressed file that lies about its size allocates little). Data beyond the
//! announced samples is an error: the header's dimensions or sample width are wrong.

use std::io::{BufReader, BufWriter, Read, Write};
use std::path::Path;

use super::file::{self, Format, INR_MAGIC};
use super::{LabelData, LabelVolume, LoadOptions};
use crate::{Error, ErrorKind, Result};

/// Header blocks are multiples of this many bytes.
const BLOCK: usize = 256;
/// The last bytes of a header block.
const HEADER_END: &[u8] = b"##}\n";
/// Longest header accepted (a corrupt file could otherwise make us read it all).
const MAX_HEADER_BYTES: usize = 64 * BLOCK;
/// Size of the buffered file reader and of the decoding chunks.
const CHUNK_BYTES: usize = 1 << 20;

/// The fields of an INR header that matter for a label image.
#[derive(Debug, Clone, PartialEq)]
pub struct InrHeader {
    /// [XDIM, YDIM, ZDIM].
    pub shape: [usize; 3],
    /// Bytes per sample (1, 2 or 4).
    pub bytes_per_sample: usize,
    /// Whether the samples are big-endian (`CPU=sun|sgi`).
    pub big_endian: bool,
    /// [VX, VY, VZ] (1 when missing).
    pub voxel_size: [f64; 3],
    /// Length of the header in bytes (a multiple of 256).
    pub header_len: usize,
}

/// Reads an INR or INR.GZ label image (gzip recognised by its magic bytes, whatever the
/// extension) and applies `options` (voxel-size override, background, label 0 merged into a
/// non-zero background).
pub fn read_inr(path: &Path, options: &LoadOptions) -> Result<LabelVolume> {
    let head = file::read_head(path, 2)?;
    let reader = BufReader::with_capacity(CHUNK_BYTES, file::open(path)?);
    let (header, data) = if file::sniff(&head) == Some(Format::Gzip) {
        let mut stream = flate2::bufread::MultiGzDecoder::new(reader);
        let header = read_header(&mut stream, path)?;
        let count = checked_count(&header, options, path)?;
        let data = read_samples(&mut stream, &header, count, path)?;
        check_stream_end(&mut stream, &header, count, path)?;
        (header, data)
    } else {
        let file_len = std::fs::metadata(path)
            .map_err(|e| file::io_error(path, "reading metadata", e))?
            .len();
        let mut stream = reader;
        let header = read_header(&mut stream, path)?;
        let count = checked_count(&header, options, path)?;
        check_raw_length(&header, count, file_len, path)?;
        let data = read_samples(&mut stream, &header, count, path)?;
        (header, data)
    };
    let mut volume = LabelVolume::new(header.shape, header.voxel_size, options.background, data)
        .map_err(|e| Error::new(e.kind, format!("{}: {}", path.display(), e.message)))?;
    volume.apply_load_options(options)?;
    Ok(volume)
}

/// Reads and parses the header blocks from the start of `stream`.
pub fn read_header<R: Read>(stream: &mut R, path: &Path) -> Result<InrHeader> {
    let mut text = Vec::with_capacity(BLOCK);
    loop {
        let start = text.len();
        text.resize(start + BLOCK, 0);
        stream.read_exact(&mut text[start..]).map_err(|e| {
            let e = file::io_error(path, "reading the INR header", e);
            if e.kind == ErrorKind::Truncated {
                Error::new(
                    ErrorKind::BadFormat,
                    format!(
                        "{}: not an INR image (the file ends inside the header)",
                        path.display()
                    ),
                )
            } else {
                e
            }
        })?;
        if start == 0 && !text.starts_with(INR_MAGIC) {
            return Err(Error::new(
                ErrorKind::BadFormat,
                format!(
                    "{}: not an INR image (no #INRIMAGE-4#{{ magic)",
                    path.display()
                ),
            ));
        }
        if text.ends_with(HEADER_END) {
            break;
        }
        if text.len() >= MAX_HEADER_BYTES {
            return Err(Error::new(
                ErrorKind::BadFormat,
                format!(
                    "{}: INR header has no ##}} terminator in its first {} bytes",
                    path.display(),
                    MAX_HEADER_BYTES
                ),
            ));
        }
    }
    parse_header(&text, path)
}

/// Parses a complete header block (`text` starts with the magic and ends with `##}\n`).
pub fn parse_header(text: &[u8], path: &Path) -> Result<InrHeader> {
    let bad =
        |what: String| Error::new(ErrorKind::BadFormat, format!("{}: {what}", path.display()));
    let text =
        std::str::from_utf8(text).map_err(|_| bad("INR header is not ASCII text".to_string()))?;
    let body = &text[INR_MAGIC.len()..text.len() - HEADER_END.len()];
    let mut fields = RawFields::default();
    for line in body.lines().map(str::trim) {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (key, value) = line
            .split_once('=')
            .ok_or_else(|| bad(format!("malformed INR header line {line:?}")))?;
        fields.set(key.trim(), value.trim());
    }
    fields.into_header(text.len(), path)
}

/// The header's key/value strings before validation.
#[derive(Debug, Default)]
struct RawFields<'a> {
    dims: [Option<&'a str>; 3],
    vdim: Option<&'a str>,
    sample_type: Option<&'a str>,
    pixsize: Option<&'a str>,
    cpu: Option<&'a str>,
    voxel: [Option<&'a str>; 3],
}

impl<'a> RawFields<'a> {
    fn set(&mut self, key: &str, value: &'a str) {
        let slot = match key {
            "XDIM" => &mut self.dims[0],
            "YDIM" => &mut self.dims[1],
            "ZDIM" => &mut self.dims[2],
            "VDIM" => &mut self.vdim,
            "TYPE" => &mut self.sample_type,
            "PIXSIZE" => &mut self.pixsize,
            "CPU" => &mut self.cpu,
            "VX" => &mut self.voxel[0],
            "VY" => &mut self.voxel[1],
            "VZ" => &mut self.voxel[2],
            _ => return,
        };
        *slot = Some(value);
    }

    fn into_header(self, header_len: usize, path: &Path) -> Result<InrHeader> {
        let p = path.display();
        let bad = |what: String| Error::new(ErrorKind::BadFormat, format!("{p}: {what}"));
        let unsupported =
            |what: String| Error::new(ErrorKind::UnsupportedSampleType, format!("{p}: {what}"));
        let mut shape = [0usize; 3];
        for (axis, (slot, name)) in self.dims.iter().zip(["XDIM", "YDIM", "ZDIM"]).enumerate() {
            // ZDIM defaults to 1 (a 2D image), XDIM and YDIM are required.
            let value = match (slot, axis) {
                (Some(v), _) => *v,
                (None, 2) => "1",
                (None, _) => return Err(bad(format!("INR header has no {name}"))),
            };
            shape[axis] = value
                .parse::<usize>()
                .map_err(|_| bad(format!("INR header {name}={value:?} is not an integer")))?;
            if shape[axis] == 0 {
                return Err(bad(format!("INR header {name}={value:?} is zero")));
            }
        }
        let vdim = self.vdim.unwrap_or("1");
        if vdim.parse::<u64>().ok() != Some(1) {
            return Err(unsupported(format!(
                "INR VDIM={vdim:?}: only one value per voxel (VDIM=1) is supported"
            )));
        }
        let sample_type = self
            .sample_type
            .ok_or_else(|| bad("INR header has no TYPE".to_string()))?;
        if sample_type != "unsigned fixed" {
            return Err(unsupported(format!(
                "INR TYPE={sample_type:?}: label images must be \"unsigned fixed\""
            )));
        }
        let pixsize = self
            .pixsize
            .ok_or_else(|| bad("INR header has no PIXSIZE".to_string()))?;
        let bits = pixsize
            .split_whitespace()
            .next()
            .and_then(|b| b.parse::<u32>().ok())
            .ok_or_else(|| bad(format!("INR header PIXSIZE={pixsize:?} is malformed")))?;
        let bytes_per_sample = match bits {
            8 => 1,
            16 => 2,
            32 => 4,
            _ => {
                return Err(unsupported(format!(
                    "INR PIXSIZE={pixsize:?}: only 8, 16 and 32 bits are supported"
                )));
            }
        };
        let big_endian = match self.cpu.unwrap_or("decm") {
            "decm" | "pc" | "alpha" => false,
            "sun" | "sgi" => true,
            other => return Err(bad(format!("INR header CPU={other:?} is unknown"))),
        };
        let mut voxel_size = [1.0f64; 3];
        for (axis, (slot, name)) in self.voxel.iter().zip(["VX", "VY", "VZ"]).enumerate() {
            if let Some(value) = slot {
                let v = value
                    .parse::<f64>()
                    .map_err(|_| bad(format!("INR header {name}={value:?} is not a number")))?;
                if !v.is_finite() || v <= 0.0 {
                    return Err(bad(format!("INR header {name}={value:?} is not positive")));
                }
                voxel_size[axis] = v;
            }
        }
        Ok(InrHeader {
            shape,
            bytes_per_sample,
            big_endian,
            voxel_size,
            header_len,
        })
    }
}

/// The voxel count of the image, checked against overflow and the memory limit.
fn checked_count(header: &InrHeader, options: &LoadOptions, path: &Path) -> Result<usize> {
    let what = format!("{} (INR)", path.display());
    file::checked_voxel_count(header.shape, header.bytes_per_sample, options, &what)
}

/// For an uncompressed file, checks that the file holds the whole payload before allocating.
fn check_raw_length(header: &InrHeader, count: usize, file_len: u64, path: &Path) -> Result<()> {
    // `count * bytes_per_sample` was checked against overflow by `checked_count`.
    let payload = (count * header.bytes_per_sample) as u64;
    let available = file_len.saturating_sub(header.header_len as u64);
    if available < payload {
        return Err(Error::new(
            ErrorKind::Truncated,
            format!(
                "{}: INR data truncated: the header announces {payload} bytes, the file holds {available}",
                path.display()
            ),
        ));
    }
    if available > payload {
        return Err(trailing_data(header, count, path, "file"));
    }
    Ok(())
}

/// For a gzip-compressed image, checks that the decompressed stream ends with the samples
/// the header announces (a longer stream means the header's dimensions or sample width are
/// wrong).
fn check_stream_end<R: Read>(
    stream: &mut R,
    header: &InrHeader,
    count: usize,
    path: &Path,
) -> Result<()> {
    let mut byte = [0u8; 1];
    match stream.read(&mut byte) {
        Ok(0) => Ok(()),
        Ok(_) => Err(trailing_data(header, count, path, "decompressed stream")),
        Err(e) => Err(file::io_error(path, "reading the INR data", e)),
    }
}

/// The error for data beyond the payload the header announces.
fn trailing_data(header: &InrHeader, count: usize, path: &Path, what: &str) -> Error {
    let [nx, ny, nz] = header.shape;
    Error::new(
        ErrorKind::BadFormat,
        format!(
            "{}: INR {what} holds more data than the header announces \
             ({nx}x{ny}x{nz} samples of {} bytes = {} bytes after the {}-byte header)",
            path.display(),
            header.bytes_per_sample,
            count * header.bytes_per_sample,
            header.header_len
        ),
    )
}

/// Allocates the label buffer of `count` samples and fills it from `stream`.
fn read_samples<R: Read>(
    stream: &mut R,
    header: &InrHeader,
    count: usize,
    path: &Path,
) -> Result<LabelData> {
    let total = count * header.bytes_per_sample;
    let truncated = |e: std::io::Error, done: usize| {
        let e = file::io_error(path, "reading the INR data", e);
        if e.kind == ErrorKind::Truncated {
            Error::new(
                ErrorKind::Truncated,
                format!(
                    "{}: INR data truncated: the header announces {total} bytes, \
                     the stream ends before byte {done}",
                    path.display()
                ),
            )
        } else {
            e
        }
    };
    let be = header.big_endian;
    let data = match header.bytes_per_sample {
        1 => LabelData::U8(
            fill_converted(stream, count, |b: [u8; 1]| b[0]).map_err(|(e, d)| truncated(e, d))?,
        ),
        2 => {
            // One call per byte order, so each conversion is inlined (a fn pointer is not).
            let v = if be {
                fill_converted(stream, count, u16::from_be_bytes)
            } else {
                fill_converted(stream, count, u16::from_le_bytes)
            };
            LabelData::U16(v.map_err(|(e, d)| truncated(e, d))?)
        }
        _ => {
            let v = if be {
                fill_converted(stream, count, u32::from_be_bytes)
            } else {
                fill_converted(stream, count, u32::from_le_bytes)
            };
            LabelData::U32(v.map_err(|(e, d)| truncated(e, d))?)
        }
    };
    Ok(data)
}

/// Reads `count` samples of `N` bytes decoded by `convert` from `stream`, in chunks of at
/// most [`CHUNK_BYTES`]. The buffer grows with the data actually read (doubling, never past
/// `count`), so a compressed stream shorter than its header announces allocates no more
/// than about twice what it holds. On error, returns it with the byte offset reached.
fn fill_converted<R: Read, T, const N: usize>(
    stream: &mut R,
    count: usize,
    convert: impl Fn([u8; N]) -> T,
) -> std::result::Result<Vec<T>, (std::io::Error, usize)> {
    let per_chunk = CHUNK_BYTES / N;
    let mut out: Vec<T> = Vec::with_capacity(count.min(per_chunk));
    let mut buf = vec![0u8; per_chunk.min(count) * N];
    while out.len() < count {
        let n = per_chunk.min(count - out.len());
        let bytes = &mut buf[..n * N];
        let done = out.len() * N;
        stream
            .read_exact(bytes)
            .map_err(|e| (e, done + bytes.len()))?;
        if out.capacity() - out.len() < n {
            out.reserve_exact(out.len().max(n).min(count - out.len()));
        }
        out.extend(bytes.chunks_exact(N).map(|s| {
            let mut sample = [0u8; N];
            sample.copy_from_slice(s);
            convert(sample)
        }));
    }
    Ok(out)
}

/// The header text of `volume` (little-endian, `unsigned fixed`), padded to 256 bytes.
pub fn header_text(volume: &LabelVolume) -> Vec<u8> {
    let [nx, ny, nz] = volume.shape();
    let [vx, vy, vz] = volume.voxel_size();
    let bits = volume.data().bytes_per_sample() * 8;
    let mut text = format!(
        "#INRIMAGE-4#{{\nXDIM={nx}\nYDIM={ny}\nZDIM={nz}\nVDIM=1\nTYPE=unsigned fixed\n\
         PIXSIZE={bits} bits\nSCALE=2**0\nCPU=decm\nVX={vx}\nVY={vy}\nVZ={vz}\n\
         #GEOMETRY=CARTESIAN\n"
    )
    .into_bytes();
    let len = (text.len() + HEADER_END.len()).div_ceil(BLOCK) * BLOCK;
    text.resize(len - HEADER_END.len(), b'\n');
    text.extend_from_slice(HEADER_END);
    text
}

/// Writes `volume` as an INR image, gzip-compressed when `path` ends with `.gz`.
pub fn write_inr(volume: &LabelVolume, path: &Path) -> Result<()> {
    let out = BufWriter::with_capacity(CHUNK_BYTES, file::create(path)?);
    let gz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    let err = |e| file::io_error(path, "writing", e);
    if gz {
        let mut enc = flate2::write::GzEncoder::new(out, flate2::Compression::new(6));
        write_body(volume, &mut enc).map_err(err)?;
        enc.finish().map_err(err)?.flush().map_err(err)
    } else {
        let mut out = out;
        write_body(volume, &mut out).map_err(err)?;
        out.flush().map_err(err)
    }
}

/// Writes the header and the little-endian samples of `volume` to `out`.
fn write_body<W: Write>(volume: &LabelVolume, out: &mut W) -> std::io::Result<()> {
    out.write_all(&header_text(volume))?;
    match volume.data() {
        LabelData::U8(v) => out.write_all(v),
        LabelData::U16(v) => write_chunked(out, v, |x| x.to_le_bytes()),
        LabelData::U32(v) => write_chunked(out, v, |x| x.to_le_bytes()),
    }
}

/// Encodes `values` with `encode` into a chunk buffer and writes it.
fn write_chunked<W: Write, T: Copy, const N: usize>(
    out: &mut W,
    values: &[T],
    encode: impl Fn(T) -> [u8; N],
) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(CHUNK_BYTES);
    for chunk in values.chunks(CHUNK_BYTES / N) {
        buf.clear();
        chunk
            .iter()
            .for_each(|&x| buf.extend_from_slice(&encode(x)));
        out.write_all(&buf)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::file::test_util::TempFile;

    fn header_with(fields: &str) -> Vec<u8> {
        let mut text = format!("#INRIMAGE-4#{{\n{fields}").into_bytes();
        let len = (text.len() + 4).div_ceil(256) * 256;
        text.resize(len - 4, b'\n');
        text.extend_from_slice(b"##}\n");
        text
    }

    fn write_raw(suffix: &str, bytes: &[u8]) -> TempFile {
        let f = TempFile::new(suffix);
        std::fs::write(&f.0, bytes).unwrap();
        f
    }

    fn gzip(bytes: &[u8]) -> Vec<u8> {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(bytes).unwrap();
        enc.finish().unwrap()
    }

    const FIELDS_2X2X2_U8: &str = "XDIM=002\nYDIM=002\nZDIM=02\nVDIM=1\nTYPE=unsigned fixed\n\
        PIXSIZE=8 bits\nSCALE=2**0\nCPU=decm\nVX=100\nVY=100\nVZ=100\n#GEOMETRY=CARTESIAN\n";

    fn read_err(bytes: &[u8], suffix: &str) -> Error {
        let f = write_raw(suffix, bytes);
        read_inr(&f.0, &LoadOptions::default()).unwrap_err()
    }

    #[test]
    fn reads_zero_padded_8bit_header_and_merges_zero() {
        let mut bytes = header_with(FIELDS_2X2X2_U8);
        bytes.extend_from_slice(&[4, 4, 4, 4, 2, 2, 0, 0]);
        let f = write_raw(".inr", &bytes);
        let v = read_inr(&f.0, &LoadOptions::default()).unwrap();
        assert_eq!(v.shape(), [2, 2, 2]);
        assert_eq!(v.voxel_size(), [100.0, 100.0, 100.0]);
        assert_eq!(v.data(), &LabelData::U8(vec![4, 4, 4, 4, 2, 2, 1, 1]));
        let keep_zero = LoadOptions {
            background: 0,
            ..LoadOptions::default()
        };
        let v = read_inr(&f.0, &keep_zero).unwrap();
        assert_eq!(v.label(0, 1, 1), 0);
        assert_eq!(v.background(), 0);
    }

    #[test]
    fn reads_big_endian_16bit_gzip_without_extension_and_defaults_voxel_size() {
        let fields = "XDIM=3\nYDIM=1\nZDIM=1\nTYPE=unsigned fixed\nPIXSIZE=16 bits\nCPU=sun\n";
        let mut bytes = header_with(fields);
        bytes.extend_from_slice(&[0x01, 0x02, 0, 1, 0xff, 0xfe]);
        let f = write_raw(".data", &gzip(&bytes));
        let v = read_inr(&f.0, &LoadOptions::default()).unwrap();
        assert_eq!(v.data(), &LabelData::U16(vec![0x0102, 1, 0xfffe]));
        assert_eq!(v.voxel_size(), [1.0; 3]);
    }

    #[test]
    fn round_trips_32bit_plain_and_gz() {
        let data: Vec<u32> = (0..4 * 3 * 5).map(|i| i * 70_001 + 1).collect();
        let vol = LabelVolume::new([4, 3, 5], [0.25, 0.5, 1.5], 1, LabelData::U32(data)).unwrap();
        for suffix in [".inr", ".inr.gz"] {
            let f = TempFile::new(suffix);
            write_inr(&vol, &f.0).unwrap();
            let back = read_inr(&f.0, &LoadOptions::default()).unwrap();
            assert_eq!(back, vol, "{suffix}");
        }
    }

    #[test]
    fn header_longer_than_one_block_is_read() {
        let comments = "#COMMENT=padding padding padding padding padding padding\n".repeat(6);
        let fields =
            format!("{comments}XDIM=1\nYDIM=1\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n");
        let mut bytes = header_with(&fields);
        assert_eq!(bytes.len(), 512);
        bytes.extend_from_slice(&[7, 9]);
        let f = write_raw(".inr", &bytes);
        let v = read_inr(&f.0, &LoadOptions::default()).unwrap();
        assert_eq!(v.data(), &LabelData::U8(vec![7, 9]));
    }

    #[test]
    fn missing_file_is_file_not_found() {
        let f = TempFile::new(".inr");
        let e = read_inr(&f.0, &LoadOptions::default()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::FileNotFound);
        assert!(e.message.contains(&f.0.display().to_string()));
    }

    #[test]
    fn wrong_magic_and_malformed_headers_are_bad_format() {
        let mut not_inr = b"P5\n2 2\n255\n".to_vec();
        not_inr.resize(300, 0);
        assert_eq!(read_err(&not_inr, ".inr").kind, ErrorKind::BadFormat);
        assert_eq!(
            read_err(b"#INRIMAGE-4#{\nXDIM=2", ".inr").kind,
            ErrorKind::BadFormat
        );
        let bad_dim = header_with("XDIM=two\nYDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n");
        let e = read_err(&bad_dim, ".inr");
        assert_eq!(e.kind, ErrorKind::BadFormat);
        assert!(e.message.contains("XDIM=\"two\""), "{}", e.message);
        let no_terminator = {
            let mut b = b"#INRIMAGE-4#{\nXDIM=1\n".to_vec();
            b.resize(MAX_HEADER_BYTES + 512, b'\n');
            b
        };
        assert_eq!(read_err(&no_terminator, ".inr").kind, ErrorKind::BadFormat);
        let bad_cpu = header_with("XDIM=1\nYDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=vax\n");
        assert_eq!(read_err(&bad_cpu, ".inr").kind, ErrorKind::BadFormat);
        let no_eq = header_with("XDIM=1\nYDIM 1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n");
        assert_eq!(read_err(&no_eq, ".inr").kind, ErrorKind::BadFormat);
        let bad_vx = header_with("XDIM=1\nYDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nVX=-1\n");
        assert_eq!(read_err(&bad_vx, ".inr").kind, ErrorKind::BadFormat);
    }

    #[test]
    fn zero_dimension_is_bad_format() {
        let h = header_with("XDIM=0\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n");
        let e = read_err(&h, ".inr");
        assert_eq!(e.kind, ErrorKind::BadFormat);
        assert!(e.message.contains("XDIM"), "{}", e.message);
    }

    #[test]
    fn truncated_data_is_truncated_plain_and_gz() {
        let mut bytes = header_with(FIELDS_2X2X2_U8);
        bytes.extend_from_slice(&[1, 2, 3]);
        assert_eq!(read_err(&bytes, ".inr").kind, ErrorKind::Truncated);
        let e = read_err(&gzip(&bytes), ".inr.gz");
        assert_eq!(e.kind, ErrorKind::Truncated, "{}", e.message);
        // A gzip stream cut in the middle.
        let mut big =
            header_with("XDIM=100\nYDIM=100\nZDIM=10\nTYPE=unsigned fixed\nPIXSIZE=16 bits\n");
        let mut rng = crate::rng::Rng::new(3);
        big.extend((0..200_000).map(|_| rng.below(256) as u8));
        let gz = gzip(&big);
        let e = read_err(&gz[..gz.len() / 2], ".inr.gz");
        assert_eq!(e.kind, ErrorKind::Truncated, "{}", e.message);
    }

    #[test]
    fn unsupported_sample_types() {
        for fields in [
            "XDIM=1\nYDIM=1\nTYPE=float\nPIXSIZE=32 bits\n",
            "XDIM=1\nYDIM=1\nTYPE=signed fixed\nPIXSIZE=16 bits\n",
            "XDIM=1\nYDIM=1\nVDIM=3\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n",
            "XDIM=1\nYDIM=1\nTYPE=unsigned fixed\nPIXSIZE=64 bits\n",
            "XDIM=1\nYDIM=1\nTYPE=unsigned fixed\nPIXSIZE=12 bits\n",
        ] {
            let mut bytes = header_with(fields);
            bytes.extend_from_slice(&[0; 64]);
            let e = read_err(&bytes, ".inr");
            assert_eq!(e.kind, ErrorKind::UnsupportedSampleType, "{fields}");
        }
    }

    #[test]
    fn huge_or_overflowing_dimensions_are_too_large_before_allocation() {
        let huge = header_with(
            "XDIM=100000\nYDIM=100000\nZDIM=100000\nTYPE=unsigned fixed\nPIXSIZE=32 bits\n",
        );
        assert_eq!(read_err(&gzip(&huge), ".inr.gz").kind, ErrorKind::TooLarge);
        assert_eq!(read_err(&huge, ".inr").kind, ErrorKind::TooLarge);
        let overflow = header_with(&format!(
            "XDIM={}\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n",
            usize::MAX / 2
        ));
        assert_eq!(
            read_err(&gzip(&overflow), ".inr.gz").kind,
            ErrorKind::TooLarge
        );
        assert_eq!(read_err(&overflow, ".inr").kind, ErrorKind::TooLarge);
        let mut limited = header_with(FIELDS_2X2X2_U8);
        limited.extend_from_slice(&[0; 8]);
        let f = write_raw(".inr", &limited);
        let opts = LoadOptions {
            memory_limit: 7,
            ..LoadOptions::default()
        };
        assert_eq!(read_inr(&f.0, &opts).unwrap_err().kind, ErrorKind::TooLarge);
    }

    #[test]
    fn background_must_fit_sample_width() {
        let mut bytes = header_with(FIELDS_2X2X2_U8);
        bytes.extend_from_slice(&[0; 8]);
        let f = write_raw(".inr", &bytes);
        let opts = LoadOptions {
            background: 256,
            ..LoadOptions::default()
        };
        assert_eq!(
            read_inr(&f.0, &opts).unwrap_err().kind,
            ErrorKind::InvalidArgument
        );
        let opts = LoadOptions {
            voxel_size_override: Some([0.5, 0.5, 2.0]),
            ..LoadOptions::default()
        };
        assert_eq!(read_inr(&f.0, &opts).unwrap().voxel_size(), [0.5, 0.5, 2.0]);
    }

    #[test]
    fn corrupt_gzip_is_bad_format() {
        let mut bytes = header_with(FIELDS_2X2X2_U8);
        bytes.extend_from_slice(&[1; 8]);
        let mut gz = gzip(&bytes);
        for b in gz.iter_mut().skip(10).take(20) {
            *b ^= 0x5a;
        }
        let e = read_err(&gz, ".inr.gz");
        assert!(
            matches!(e.kind, ErrorKind::BadFormat | ErrorKind::Truncated),
            "{:?} {}",
            e.kind,
            e.message
        );
    }
}
