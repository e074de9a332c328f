//! Hostile input for the readers and the C API's mesh import: hand-made files that lie
//! about their sizes, zero dimensions, truncated and bad compression streams, wrong magic,
//! unsupported sample types, more pages than announced, and the checked-in regression
//! corpus (`tests/corpus/`, the fuzzers' findings, listed with their expected outcome in
//! `tests/corpus/expected.txt`). Each case must fail with its specific error kind and a
//! message saying why, never panic, and never hold more than [`ALLOCATION_LIMIT`] bytes of heap (the peak of live
//! bytes during the call, measured by a counting global allocator), whatever size its header announces.

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use dracostem::ErrorKind;
use dracostem::image::{LabelVolume, LoadOptions, load};
use dracostem::io::ply::parse_ply;

// ---- allocation accounting --------------------------------------------------------------

/// The most heap a hostile case may hold at once: the readers' 1 MiB buffers and chunks,
/// and a few times the (small) file.
const ALLOCATION_LIMIT: usize = 16 << 20;

/// The system allocator, counting live bytes and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Serializes the measured calls (the tests of this file run in parallel threads).
static MEASURED: Mutex<()> = Mutex::new(());

/// Runs `f` alone and returns its result with the peak of live heap bytes above the
/// level at its start.
fn measured<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let _guard = MEASURED.lock().unwrap_or_else(|e| e.into_inner());
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let result = f();
    (result, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}

// ---- helpers ----------------------------------------------------------------------------

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dracostem-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Loads `bytes` (written to a file named `name`) and returns the result with the peak
/// allocation, which is checked against the limit.
fn load_bytes(name: &str, bytes: &[u8]) -> dracostem::Result<LabelVolume> {
    let path = temp_path(name);
    std::fs::write(&path, bytes).unwrap();
    let (result, peak) = measured(|| load(&path, &LoadOptions::default()));
    assert!(
        peak <= ALLOCATION_LIMIT,
        "{name}: {peak} bytes allocated (limit {ALLOCATION_LIMIT})"
    );
    std::fs::remove_file(&path).unwrap();
    result
}

/// Asserts that loading `bytes` fails with `kind` and a message containing `needle`.
fn expect_image_error(name: &str, bytes: &[u8], kind: ErrorKind, needle: &str) {
    match load_bytes(name, bytes) {
        Ok(v) => panic!("{name}: loaded a {:?} image", v.shape()),
        Err(e) => {
            assert_eq!(e.kind, kind, "{name}: {}", e.message);
            assert!(
                e.message.contains(needle),
                "{name}: {:?} lacks {needle:?}",
                e.message
            );
            assert!(e.message.contains(name), "{name}: {:?}", e.message);
        }
    }
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    enc.write_all(bytes).unwrap();
    enc.finish().unwrap()
}

// ---- INR --------------------------------------------------------------------------------

fn inr_header(fields: &str) -> Vec<u8> {
    let mut text = format!("#INRIMAGE-4#{{\n{fields}").into_bytes();
    let len = (text.len() + 4).div_ceil(256) * 256;
    text.resize(len - 4, b'\n');
    text.extend_from_slice(b"##}\n");
    text
}

fn inr(dims: [u64; 3], bits: u32, data: &[u8]) -> Vec<u8> {
    let mut bytes = inr_header(&format!(
        "XDIM={}\nYDIM={}\nZDIM={}\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE={bits} bits\nCPU=decm\n",
        dims[0], dims[1], dims[2]
    ));
    bytes.extend_from_slice(data);
    bytes
}

#[test]
fn inr_valid_file_loads() {
    let v = load_bytes("ok.inr", &inr([2, 2, 2], 8, &[2, 3, 4, 5, 6, 7, 8, 9])).unwrap();
    assert_eq!(v.shape(), [2, 2, 2]);
    assert_eq!(v.label(1, 1, 1), 9);
    let v = load_bytes("ok.inr.gz", &gzip(&inr([2, 1, 1], 16, &[2, 0, 3, 1]))).unwrap();
    assert_eq!((v.label(0, 0, 0), v.label(1, 0, 0)), (2, 259));
}

#[test]
fn inr_lying_and_huge_sizes() {
    // Plain: the header announces more than the file holds, checked before allocating.
    expect_image_error(
        "lying.inr",
        &inr([1000, 1000, 1000], 8, &[1; 16]),
        ErrorKind::Truncated,
        "announces 1000000000 bytes",
    );
    // Compressed: 1 GiB announced (under the 8 GiB memory limit), 16 bytes held; the
    // buffer grows with the data, so the failure allocates little.
    expect_image_error(
        "lying.inr.gz",
        &gzip(&inr([1024, 1024, 1024], 8, &[1; 16])),
        ErrorKind::Truncated,
        "announces 1073741824 bytes",
    );
    for name in ["huge.inr", "huge.inr.gz"] {
        let bytes = inr([100_000, 100_000, 100_000], 32, &[1; 16]);
        let bytes = if name.ends_with(".gz") {
            gzip(&bytes)
        } else {
            bytes
        };
        expect_image_error(name, &bytes, ErrorKind::TooLarge, "memory limit");
    }
    expect_image_error(
        "overflow.inr",
        &inr([u64::MAX / 2, 4, 4], 8, &[1; 16]),
        ErrorKind::TooLarge,
        "overflow",
    );
}

#[test]
fn inr_header_inconsistencies() {
    // Sample width: 16 bits announced, 8-bit data (half the bytes).
    expect_image_error(
        "width16.inr",
        &inr([2, 2, 2], 16, &[1; 8]),
        ErrorKind::Truncated,
        "announces 16 bytes",
    );
    // 8 bits announced, 16-bit data (twice the bytes), plain and compressed.
    expect_image_error(
        "width8.inr",
        &inr([2, 2, 2], 8, &[1; 16]),
        ErrorKind::BadFormat,
        "more data than the header announces",
    );
    expect_image_error(
        "width8.inr.gz",
        &gzip(&inr([2, 2, 2], 8, &[1; 16])),
        ErrorKind::BadFormat,
        "more data than the header announces",
    );
    // Dimensions: ZDIM smaller than the data.
    expect_image_error(
        "zdim.inr",
        &inr([2, 2, 1], 8, &[1; 8]),
        ErrorKind::BadFormat,
        "more data",
    );
    expect_image_error(
        "zero.inr",
        &inr([2, 0, 2], 8, &[]),
        ErrorKind::BadFormat,
        "YDIM=\"0\" is zero",
    );
    expect_image_error(
        "float.inr",
        &inr_header("XDIM=1\nYDIM=1\nTYPE=float\nPIXSIZE=32 bits\n"),
        ErrorKind::UnsupportedSampleType,
        "TYPE=\"float\"",
    );
    expect_image_error(
        "pixsize.inr",
        &inr([1, 1, 1], 12, &[1, 1]),
        ErrorKind::UnsupportedSampleType,
        "PIXSIZE",
    );
}

#[test]
fn inr_wrong_magic_and_bad_compression_streams() {
    let mut not_inr = b"#INRIMAGE-5#{\n".to_vec();
    not_inr.resize(512, b'\n');
    expect_image_error(
        "magic.inr",
        &not_inr,
        ErrorKind::BadFormat,
        "unknown image format",
    );
    expect_image_error(
        "short.inr",
        b"#INRIMAGE-4#{\nXDIM=2\n",
        ErrorKind::BadFormat,
        "ends inside the header",
    );
    // A gzip magic followed by garbage: not a deflate stream.
    let mut garbage = vec![0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 255];
    garbage.extend((0..200u32).map(|i| (i * 37 % 251) as u8));
    let e = load_bytes("garbage.inr.gz", &garbage).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::BadFormat | ErrorKind::Truncated),
        "{:?} {}",
        e.kind,
        e.message
    );
    // A valid stream cut short, and one whose CRC does not match.
    let noise: Vec<u8> = (0..1024u32).map(|i| (i * 7919 % 251) as u8).collect();
    let gz = gzip(&inr([16, 16, 4], 8, &noise));
    expect_image_error(
        "cut.inr.gz",
        &gz[..gz.len() - 40],
        ErrorKind::Truncated,
        "truncated",
    );
    let mut bad_crc = gz.clone();
    let n = bad_crc.len();
    bad_crc[n - 8] ^= 0xff;
    expect_image_error("crc.inr.gz", &bad_crc, ErrorKind::BadFormat, "");
}

// ---- TIFF -------------------------------------------------------------------------------

/// One page of a hand-made TIFF.
#[derive(Clone)]
struct Page {
    width: u32,
    height: u32,
    bits: u16,
    samples_per_pixel: u16,
    /// 1 unsigned, 2 signed, 3 float.
    sample_format: u16,
    photometric: u16,
    compression: u16,
    strip: Vec<u8>,
    /// Written instead of the strip's length when set.
    byte_count: Option<u32>,
    /// Added to the strip's offset.
    offset_shift: u32,
    description: Option<String>,
}

impl Page {
    fn gray8(width: u32, height: u32) -> Page {
        Page {
            width,
            height,
            bits: 8,
            samples_per_pixel: 1,
            sample_format: 1,
            photometric: 1,
            compression: 1,
            strip: vec![2; (width * height) as usize],
            byte_count: None,
            offset_shift: 0,
            description: None,
        }
    }
}

/// A little-endian classic TIFF with one strip per page: each page's strip, then its IFD
/// and the IFD's out-of-line values.
fn tiff_file(pages: &[Page]) -> Vec<u8> {
    let mut out = b"II*\0\0\0\0\0".to_vec();
    let mut link_at = 4usize;
    for page in pages {
        let strip_offset = out.len() as u32;
        out.extend_from_slice(&page.strip);
        if out.len() % 2 == 1 {
            out.push(0);
        }
        let ifd_at = out.len() as u32;
        out[link_at..link_at + 4].copy_from_slice(&ifd_at.to_le_bytes());
        let spp = page.samples_per_pixel;
        let bits: Vec<u8> = (0..spp).flat_map(|_| page.bits.to_le_bytes()).collect();
        let formats: Vec<u8> = (0..spp)
            .flat_map(|_| page.sample_format.to_le_bytes())
            .collect();
        let mut entries: Vec<(u16, u16, u32, Vec<u8>)> = vec![
            (256, 4, 1, page.width.to_le_bytes().to_vec()),
            (257, 4, 1, page.height.to_le_bytes().to_vec()),
            (258, 3, u32::from(spp), bits),
            (259, 3, 1, page.compression.to_le_bytes().to_vec()),
            (262, 3, 1, page.photometric.to_le_bytes().to_vec()),
            (
                273,
                4,
                1,
                (strip_offset + page.offset_shift).to_le_bytes().to_vec(),
            ),
            (277, 3, 1, spp.to_le_bytes().to_vec()),
            (278, 4, 1, page.height.to_le_bytes().to_vec()),
            (
                279,
                4,
                1,
                page.byte_count
                    .unwrap_or(page.strip.len() as u32)
                    .to_le_bytes()
                    .to_vec(),
            ),
            (339, 3, u32::from(spp), formats),
        ];
        if let Some(d) = &page.description {
            let mut text = d.clone().into_bytes();
            text.push(0);
            entries.push((270, 2, text.len() as u32, text));
        }
        entries.sort_by_key(|e| e.0);
        let n = entries.len();
        let extra_at = ifd_at as usize + 2 + 12 * n + 4;
        let mut extra = Vec::new();
        out.extend_from_slice(&(n as u16).to_le_bytes());
        for (tag, ty, count, value) in &entries {
            out.extend_from_slice(&tag.to_le_bytes());
            out.extend_from_slice(&ty.to_le_bytes());
            out.extend_from_slice(&count.to_le_bytes());
            if value.len() <= 4 {
                let mut v = value.clone();
                v.resize(4, 0);
                out.extend_from_slice(&v);
            } else {
                out.extend_from_slice(&((extra_at + extra.len()) as u32).to_le_bytes());
                extra.extend_from_slice(value);
                if extra.len() % 2 == 1 {
                    extra.push(0);
                }
            }
        }
        link_at = out.len();
        out.extend_from_slice(&[0; 4]);
        out.extend_from_slice(&extra);
    }
    out
}

#[test]
fn tiff_valid_file_loads() {
    let v = load_bytes(
        "ok.tif",
        &tiff_file(&[Page::gray8(3, 2), Page::gray8(3, 2)]),
    )
    .unwrap();
    assert_eq!(v.shape(), [3, 2, 2]);
    assert_eq!(v.label(2, 1, 1), 2);
}

#[test]
fn tiff_unsupported_sample_types() {
    let one_bit = Page {
        bits: 1,
        strip: vec![0xff; 2],
        ..Page::gray8(3, 2)
    };
    let float = Page {
        bits: 32,
        sample_format: 3,
        strip: vec![0; 24],
        ..Page::gray8(3, 2)
    };
    let signed = Page {
        bits: 16,
        sample_format: 2,
        strip: vec![0; 12],
        ..Page::gray8(3, 2)
    };
    let rgb = Page {
        samples_per_pixel: 3,
        photometric: 2,
        strip: vec![7; 18],
        ..Page::gray8(3, 2)
    };
    let jpeg = Page {
        compression: 7,
        ..Page::gray8(3, 2)
    };
    for (name, page, needle) in [
        ("onebit.tif", one_bit, "Gray(1)"),
        ("float.tif", float, "floating-point"),
        ("signed.tif", signed, "signed"),
        ("rgb.tif", rgb, "RGB"),
        ("jpeg.tif", jpeg, "compression 7"),
    ] {
        expect_image_error(
            name,
            &tiff_file(&[page]),
            ErrorKind::UnsupportedSampleType,
            needle,
        );
    }
}

#[test]
fn tiff_lying_sizes_are_caught_before_decoding() {
    // 65535 x 65535 announced, 6 bytes stored, uncompressed and deflate.
    let huge = Page {
        width: 65535,
        height: 65535,
        strip: vec![1; 6],
        ..Page::gray8(1, 1)
    };
    expect_image_error(
        "huge.tif",
        &tiff_file(std::slice::from_ref(&huge)),
        ErrorKind::Truncated,
        "announces 65535x65535 samples",
    );
    let deflate = Page {
        compression: 8,
        ..huge
    };
    expect_image_error(
        "huge-deflate.tif",
        &tiff_file(&[deflate]),
        ErrorKind::Truncated,
        "too few at compression 8",
    );
    // A strip count that runs past the end of the file, and an offset past it.
    let long = Page {
        byte_count: Some(1 << 30),
        ..Page::gray8(3, 2)
    };
    expect_image_error(
        "long-strip.tif",
        &tiff_file(&[long]),
        ErrorKind::Truncated,
        "ends past the end",
    );
    let shifted = Page {
        offset_shift: 1 << 20,
        ..Page::gray8(3, 2)
    };
    expect_image_error(
        "far-strip.tif",
        &tiff_file(&[shifted]),
        ErrorKind::Truncated,
        "ends past the end",
    );
    // An IFD entry announcing 2^28 values (the decoder would reserve room for them).
    let mut many = tiff_file(&[Page::gray8(3, 2)]);
    let at = many
        .windows(8)
        .position(|w| w == [2, 1, 3, 0, 1, 0, 0, 0])
        .unwrap();
    many[at + 4..at + 8].copy_from_slice(&(1u32 << 28).to_le_bytes());
    expect_image_error(
        "many-values.tif",
        &many,
        ErrorKind::Truncated,
        "TIFF tag 258 announces 268435456 values",
    );
    // An IFD chain that loops back to its first IFD.
    let mut looped = tiff_file(&[Page::gray8(3, 2), Page::gray8(3, 2)]);
    let first = looped[4..8].to_vec();
    let n = looped.len();
    let second = u32::from_le_bytes(looped[n - 4..].try_into().unwrap());
    assert_eq!(second, 0);
    // The second page's link is the last 4 bytes before its out-of-line values (none).
    looped[n - 4..].copy_from_slice(&first);
    expect_image_error(
        "loop.tif",
        &looped,
        ErrorKind::BadFormat,
        "overlaps another IFD",
    );
    // A second page announcing more data than its strip holds.
    let short = Page {
        strip: vec![2; 3],
        ..Page::gray8(3, 2)
    };
    expect_image_error(
        "short-page.tif",
        &tiff_file(&[Page::gray8(3, 2), short]),
        ErrorKind::Truncated,
        "TIFF page 1 announces",
    );
}

#[test]
fn tiff_zero_dimensions_and_bad_streams() {
    let zero = Page {
        width: 0,
        strip: vec![],
        byte_count: Some(0),
        ..Page::gray8(3, 2)
    };
    let e = load_bytes("zero.tif", &tiff_file(&[zero])).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::BadFormat | ErrorKind::InvalidArgument),
        "{:?} {}",
        e.kind,
        e.message
    );
    // A deflate strip of garbage, long enough for the size check.
    let garbage = Page {
        compression: 8,
        strip: (0..6u8).map(|i| i.wrapping_mul(97) | 0x80).collect(),
        ..Page::gray8(3, 2)
    };
    let e = load_bytes("bad-deflate.tif", &tiff_file(&[garbage])).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::BadFormat | ErrorKind::Truncated),
        "{:?} {}",
        e.kind,
        e.message
    );
    let mut magic = tiff_file(&[Page::gray8(3, 2)]);
    magic[2] = b'X';
    expect_image_error("magic.tif", &magic, ErrorKind::BadFormat, "");
    let whole = tiff_file(&[Page::gray8(3, 2), Page::gray8(3, 2)]);
    let e = load_bytes("cut.tif", &whole[..whole.len() - 30]).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::BadFormat | ErrorKind::Truncated),
        "{:?} {}",
        e.kind,
        e.message
    );
}

#[test]
fn tiff_page_count_and_page_formats_must_agree() {
    let described = |n: usize| Page {
        description: Some(format!(
            "ImageJ=1.54f\nimages={n}\nslices={n}\nunit=micron\n"
        )),
        ..Page::gray8(3, 2)
    };
    let three = [described(2), Page::gray8(3, 2), Page::gray8(3, 2)];
    expect_image_error(
        "more-pages.tif",
        &tiff_file(&three),
        ErrorKind::BadFormat,
        "images=2 but the file has 3 pages",
    );
    expect_image_error(
        "virtual.tif",
        &tiff_file(&[described(5)]),
        ErrorKind::BadFormat,
        "images=5 but the file has 1 pages",
    );
    let v = load_bytes("described.tif", &tiff_file(&three[..2])).unwrap();
    assert_eq!(v.shape(), [3, 2, 2]);
    let hyper = Page {
        description: Some("ImageJ=1.54f\nimages=2\nchannels=2\n".to_string()),
        ..Page::gray8(3, 2)
    };
    expect_image_error(
        "hyperstack.tif",
        &tiff_file(&[hyper, Page::gray8(3, 2)]),
        ErrorKind::UnsupportedSampleType,
        "2 channels",
    );
    let other = Page {
        bits: 16,
        strip: vec![2; 12],
        ..Page::gray8(3, 2)
    };
    expect_image_error(
        "mixed.tif",
        &tiff_file(&[Page::gray8(3, 2), other]),
        ErrorKind::BadFormat,
        "TIFF page 1 is 3x2 with 16 bits",
    );
}

// ---- PLY --------------------------------------------------------------------------------

fn parse_measured(bytes: &[u8]) -> (dracostem::Result<dracostem::mesh::TissueMesh>, usize) {
    measured(|| parse_ply(bytes).map(|(m, _)| m))
}

fn expect_ply_error(what: &str, bytes: &[u8], kind: ErrorKind, needle: &str) {
    let (result, peak) = parse_measured(bytes);
    assert!(peak <= ALLOCATION_LIMIT, "{what}: {peak} bytes allocated");
    let e = result.expect_err(what);
    assert_eq!(e.kind, kind, "{what}: {}", e.message);
    assert!(
        e.message.contains(needle),
        "{what}: {:?} lacks {needle:?}",
        e.message
    );
}

const TETRA_HEADER: &str = "ply\nformat ascii 1.0\ncomment exterior_label 1\nelement vertex 4\n\
    property double x\nproperty double y\nproperty double z\nelement face 4\n\
    property list int int vertex_index\nproperty int label_a\nproperty int label_b\nend_header\n";
const TETRA_BODY: &str =
    "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1 2 1\n3 0 1 3 2 1\n3 1 2 3 2 1\n3 0 3 2 2 1\n";

#[test]
fn ply_valid_file_loads() {
    let (mesh, _) = parse_ply(format!("{TETRA_HEADER}{TETRA_BODY}").as_bytes()).unwrap();
    assert_eq!(mesh.triangles.len(), 4);
    dracostem::mesh::invariants::check(&mesh).unwrap();
}

#[test]
fn ply_huge_announced_counts_fail_before_allocating() {
    for format in ["ascii", "binary_little_endian"] {
        let text = format!(
            "ply\nformat {format} 1.0\nelement vertex 4000000000\nproperty double x\n\
             property double y\nproperty double z\nelement face 0\n\
             property list int int vertex_index\nend_header\n0 0 0\n"
        );
        expect_ply_error(
            format,
            text.as_bytes(),
            ErrorKind::Truncated,
            "element vertex announces 4000000000 rows",
        );
    }
    let overflow = "ply\nformat binary_big_endian 1.0\nelement vertex 18446744073709551615\n\
        property double x\nproperty double y\nproperty double z\nend_header\n";
    expect_ply_error(
        "overflow",
        overflow.as_bytes(),
        ErrorKind::Truncated,
        "announces 18446744073709551615 rows",
    );
    let empty = "ply\nformat ascii 1.0\nelement junk 4000000000\nelement vertex 0\n\
        property double x\nend_header\n";
    expect_ply_error(
        "no property",
        empty.as_bytes(),
        ErrorKind::BadFormat,
        "no property",
    );
}

#[test]
fn ply_header_inconsistencies() {
    let cut = format!("{TETRA_HEADER}{}", &TETRA_BODY[..TETRA_BODY.len() - 12]);
    expect_ply_error("cut", cut.as_bytes(), ErrorKind::Truncated, "ends before");
    let extra = format!("{TETRA_HEADER}{TETRA_BODY}3 0 1 2 2 1\n");
    expect_ply_error(
        "extra",
        extra.as_bytes(),
        ErrorKind::BadFormat,
        "follow the elements",
    );
    let list_x = TETRA_HEADER.replace("property double x", "property list int double x");
    expect_ply_error(
        "list x",
        format!(
            "{list_x}1 0 0 0\n1 1 0 0\n1 0 1 0\n1 0 0 1\n{}",
            &TETRA_BODY[24..]
        )
        .as_bytes(),
        ErrorKind::BadFormat,
        "property x is a list",
    );
    let bad_index = TETRA_BODY.replace("3 0 2 1 2 1", "3 0 2 9 2 1");
    expect_ply_error(
        "index",
        format!("{TETRA_HEADER}{bad_index}").as_bytes(),
        ErrorKind::BadFormat,
        "vertex index 9",
    );
    expect_ply_error("magic", b"plx\n", ErrorKind::BadFormat, "magic");
    let mut binary = TETRA_HEADER
        .replace("ascii", "binary_little_endian")
        .into_bytes();
    // Zero bytes: 4 vertices of 24 bytes, 4 faces of 12 (an empty list and two labels),
    // then 5 bytes more.
    binary.extend_from_slice(&[0; 4 * 24 + 4 * 12 + 5]);
    expect_ply_error(
        "binary extra",
        &binary,
        ErrorKind::BadFormat,
        "5 bytes of data follow",
    );
}

/// The reported case: `dracostem quality` on a PLY announcing 4,000,000,000 vertices
/// exits with status 1 and the reader's message, not an allocation abort.
#[test]
fn cli_quality_refuses_a_ply_announcing_four_billion_vertices() {
    let ply = temp_path("four-billion.ply");
    std::fs::write(
        &ply,
        "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n\
         property double x\nproperty double y\nproperty double z\nend_header\n",
    )
    .unwrap();
    let image = temp_path("four-billion.inr");
    std::fs::write(&image, inr([2, 2, 2], 8, &[1, 2, 2, 2, 2, 2, 2, 2])).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dracostem"))
        .arg("quality")
        .arg(&ply)
        .arg(&image)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("element vertex announces 4000000000 rows"),
        "{stderr}"
    );
    assert!(!stderr.contains("memory allocation"), "{stderr}");
}

// ---- the C API's mesh import ------------------------------------------------------------

#[test]
fn mesh_from_arrays_rejects_bad_arrays_with_their_status() {
    use dracostem::capi::mesh::{dracostem_mesh_free, dracostem_mesh_from_arrays};
    use dracostem::capi::status::dracostem_status as S;
    let xyz = [
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        f64::NAN,
        0.0,
        1.0,
    ];
    let cases: [(&[u32], &[u32], usize, S); 5] = [
        (&[0, 1, 2], &[2, 1], 3, S::Ok),
        (&[0, 1, 7], &[2, 1], 3, S::InvalidArgument),
        (&[0, 1, 1], &[2, 1], 3, S::InvalidArgument),
        (&[0, 1, 2], &[2, 2], 3, S::InvalidArgument),
        (&[0, 1, 3], &[2, 1], 4, S::InvalidArgument),
    ];
    for (tri, cells, nv, expected) in cases {
        let mut mesh = std::ptr::null_mut();
        let status = unsafe {
            dracostem_mesh_from_arrays(
                xyz.as_ptr(),
                nv,
                tri.as_ptr(),
                cells.as_ptr(),
                1,
                1,
                std::ptr::null(),
                &mut mesh,
            )
        };
        assert_eq!(status, expected, "{tri:?} {cells:?} {nv}");
        assert_eq!(mesh.is_null(), expected != S::Ok);
        assert_eq!(unsafe { dracostem_mesh_free(mesh) }, S::Ok);
    }
    let mut mesh = std::ptr::null_mut();
    let status = unsafe {
        dracostem_mesh_from_arrays(
            std::ptr::null(),
            3,
            [0u32, 1, 2].as_ptr(),
            [2u32, 1].as_ptr(),
            1,
            1,
            std::ptr::null(),
            &mut mesh,
        )
    };
    assert_eq!(status, S::NullArgument);
    let status = unsafe {
        dracostem_mesh_from_arrays(
            xyz.as_ptr(),
            1,
            [0u32; 3].as_ptr(),
            [0u32; 2].as_ptr(),
            usize::MAX / 2,
            1,
            std::ptr::null(),
            &mut mesh,
        )
    };
    assert_eq!(status, S::TooLarge);
}

// ---- the regression corpus --------------------------------------------------------------

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus")
}

/// One line of `tests/corpus/expected.txt`: `reader/file KIND message fragment...`.
struct Expected {
    file: String,
    kind: Option<ErrorKind>,
    needle: String,
}

fn parse_kind(word: &str) -> Option<ErrorKind> {
    Some(match word {
        "BadFormat" => ErrorKind::BadFormat,
        "Truncated" => ErrorKind::Truncated,
        "UnsupportedSampleType" => ErrorKind::UnsupportedSampleType,
        "TooLarge" => ErrorKind::TooLarge,
        "InvalidArgument" => ErrorKind::InvalidArgument,
        "Algorithm" => ErrorKind::Algorithm,
        "Ok" => return None,
        other => panic!("expected.txt: unknown kind {other}"),
    })
}

fn expectations() -> Vec<Expected> {
    let text = std::fs::read_to_string(corpus_dir().join("expected.txt")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|line| {
            let mut words = line.splitn(3, ' ');
            let file = words.next().unwrap().to_string();
            let kind = parse_kind(words.next().expect("a kind"));
            let needle = words.next().unwrap_or("").to_string();
            Expected { file, kind, needle }
        })
        .collect()
}

/// The result of the reader the corpus file is for, as a kind and a message; its heap
/// peak is checked against the limit.
fn replay(file: &str, bytes: &[u8]) -> std::result::Result<(), (ErrorKind, String)> {
    let to_pair = |e: dracostem::Error| (e.kind, e.message);
    if file.starts_with("ply/") {
        let (result, peak) = parse_measured(bytes);
        assert!(peak <= ALLOCATION_LIMIT, "{file}: {peak} bytes allocated");
        result.map(|_| ()).map_err(to_pair)
    } else if bytes.starts_with(dracostem::image::file::INR_MAGIC) {
        // As the inr fuzz target does: the compressed file too, which must not panic
        // (its outcome may differ: a compressed stream is read without the file's length).
        let _ = load_bytes("replay.inr.gz", &gzip(bytes));
        load_bytes("replay.inr", bytes).map(|_| ()).map_err(to_pair)
    } else {
        let name = Path::new(file).file_name().unwrap().to_str().unwrap();
        load_bytes(name, bytes).map(|_| ()).map_err(to_pair)
    }
}

#[test]
fn regression_corpus_replays_with_its_expected_outcome() {
    let expected = expectations();
    let mut listed = std::collections::BTreeSet::new();
    for e in &expected {
        let bytes = std::fs::read(corpus_dir().join(&e.file)).unwrap();
        // `replay` measures the allocations of the reader (and checks the limit).
        let result = std::panic::catch_unwind(|| replay(&e.file, &bytes))
            .unwrap_or_else(|_| panic!("{} panicked", e.file));
        match (result, e.kind) {
            (Ok(()), None) => {}
            (Ok(()), Some(kind)) => panic!("{}: loaded, expected {kind:?}", e.file),
            (Err((kind, message)), expected_kind) => {
                assert_eq!(Some(kind), expected_kind, "{}: {message}", e.file);
                assert!(
                    message.contains(&e.needle),
                    "{}: {message:?} lacks {:?}",
                    e.file,
                    e.needle
                );
            }
        }
        listed.insert(e.file.clone());
    }
    // Every file of the corpus has its expected outcome.
    for reader in std::fs::read_dir(corpus_dir()).unwrap() {
        let reader = reader.unwrap().path();
        if !reader.is_dir() {
            continue;
        }
        for file in std::fs::read_dir(&reader).unwrap() {
            let file = file.unwrap().path();
            let rel = file.strip_prefix(corpus_dir()).unwrap();
            let rel = rel.to_str().unwrap().replace('\\', "/");
            assert!(
                listed.contains(&rel),
                "{rel} is not in tests/corpus/expected.txt"
            );
        }
    }
    assert!(!expected.is_empty());
}

/// Found by the `mesh_from_arrays` fuzz target: the crossing check of a mesh with a
/// triangle whose first two corners share a position did not terminate (the spatial grid
/// was sized by the mean first-edge length, 0 here, so the triangle's box spanned about
/// (2e6)^3 grid cells; `dracostem_mesh_crossing_pairs` hung the same way). The grid is now
/// sized by the triangles' box sides and bounded to 64 cells per triangle.
#[test]
fn crossing_check_of_a_triangle_with_a_zero_length_edge_terminates() {
    let mesh = dracostem::mesh::TissueMesh::from_arrays(
        vec![[0.0; 3], [-21.0; 3], [-21.0; 3]],
        vec![[2, 1, 0]],
        vec![[1, 0]],
        0,
    )
    .unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(dracostem::mesh::intersections::crossing_triangle_pairs(&mesh).len());
    });
    let pairs = rx
        .recv_timeout(std::time::Duration::from_secs(10))
        .expect("the crossing check did not finish in 10 s");
    assert_eq!(pairs, 0);
}
