//! File-level helpers shared by the image readers and writers: opening with the right error
//! kind, sniffing the format from the magic bytes, the memory-limit check done before any
//! allocation, and mapping `std::io` errors to [`crate::ErrorKind`].

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

use super::{LoadOptions, voxel_count};
use crate::{Error, ErrorKind, Result};

/// Image container formats recognised by their first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A gzip stream (an INR image inside, for `.inr.gz`).
    Gzip,
    /// An uncompressed INRIMAGE-4 file.
    Inr,
    /// A TIFF file (little- or big-endian, classic TIFF or BigTIFF).
    Tiff,
}

/// The magic line that starts every INRIMAGE-4 header.
pub const INR_MAGIC: &[u8] = b"#INRIMAGE-4#{";

/// Recognises the format from the first bytes of a file, `None` when unknown.
pub fn sniff(head: &[u8]) -> Option<Format> {
    if head.starts_with(&[0x1f, 0x8b]) {
        Some(Format::Gzip)
    } else if head.starts_with(INR_MAGIC) {
        Some(Format::Inr)
    } else if head.starts_with(b"II*\0")
        || head.starts_with(b"MM\0*")
        || head.starts_with(b"II+\0")
        || head.starts_with(b"MM\0+")
    {
        Some(Format::Tiff)
    } else {
        None
    }
}

/// Opens `path` for reading: a missing file is [`ErrorKind::FileNotFound`], any other
/// failure [`ErrorKind::Io`].
pub fn open(path: &Path) -> Result<File> {
    File::open(path).map_err(|e| {
        let kind = match e.kind() {
            io::ErrorKind::NotFound => ErrorKind::FileNotFound,
            _ => ErrorKind::Io,
        };
        Error::new(kind, format!("cannot open {}: {e}", path.display()))
    })
}

/// Creates (truncates) `path` for writing.
pub fn create(path: &Path) -> Result<File> {
    File::create(path).map_err(|e| {
        Error::new(
            ErrorKind::Io,
            format!("cannot create {}: {e}", path.display()),
        )
    })
}

/// Reads up to `n` first bytes of `path` (fewer when the file is shorter).
pub fn read_head(path: &Path, n: usize) -> Result<Vec<u8>> {
    let mut head = Vec::with_capacity(n);
    open(path)?
        .take(n as u64)
        .read_to_end(&mut head)
        .map_err(|e| io_error(path, "reading", e))?;
    Ok(head)
}

/// Maps an I/O error met while `doing` something with `path`: an early end of file is
/// [`ErrorKind::Truncated`], corrupt compressed data [`ErrorKind::BadFormat`], the rest
/// [`ErrorKind::Io`].
pub fn io_error(path: &Path, doing: &str, e: io::Error) -> Error {
    let kind = match e.kind() {
        io::ErrorKind::UnexpectedEof => ErrorKind::Truncated,
        io::ErrorKind::InvalidData | io::ErrorKind::InvalidInput => ErrorKind::BadFormat,
        io::ErrorKind::NotFound => ErrorKind::FileNotFound,
        _ => ErrorKind::Io,
    };
    Error::new(kind, format!("{}: error {doing}: {e}", path.display()))
}

/// Checks, before allocating, that a volume of `shape` with `bytes_per_sample` fits the
/// memory limit of `options`; returns the voxel count. Zero dimensions are rejected with
/// [`ErrorKind::InvalidArgument`], overflow and excess with [`ErrorKind::TooLarge`].
pub fn checked_voxel_count(
    shape: [usize; 3],
    bytes_per_sample: usize,
    options: &LoadOptions,
    what: &str,
) -> Result<usize> {
    if shape.contains(&0) {
        return Err(Error::invalid(format!(
            "{what}: dimensions {}x{}x{} contain a zero",
            shape[0], shape[1], shape[2]
        )));
    }
    let count = voxel_count(shape).map_err(|e| Error::new(e.kind, format!("{what}: {e}")))?;
    let bytes = (count as u64)
        .checked_mul(bytes_per_sample as u64)
        .ok_or_else(|| {
            Error::new(
                ErrorKind::TooLarge,
                format!("{what}: {count} voxels of {bytes_per_sample} bytes overflow"),
            )
        })?;
    if bytes > options.memory_limit || bytes > isize::MAX as u64 {
        return Err(Error::new(
            ErrorKind::TooLarge,
            format!(
                "{what}: {}x{}x{} voxels of {bytes_per_sample} bytes need {bytes} bytes, \
                 above the memory limit of {} bytes",
                shape[0], shape[1], shape[2], options.memory_limit
            ),
        ));
    }
    Ok(count)
}

#[cfg(test)]
pub(crate) mod test_util {
    //! Unique temporary paths for the readers' tests (no tempfile crate).

    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    static COUNTER: AtomicUsize = AtomicUsize::new(0);

    /// A fresh path in the system temp dir ending with `suffix`; the caller removes it.
    pub fn temp_path(suffix: &str) -> PathBuf {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        std::env::temp_dir().join(format!(
            "dracostem-image-test-{}-{n}{suffix}",
            std::process::id()
        ))
    }

    /// Removes the file at `path` when dropped.
    pub struct TempFile(pub PathBuf);

    impl TempFile {
        /// A fresh temporary path ending with `suffix`.
        pub fn new(suffix: &str) -> Self {
            TempFile(temp_path(suffix))
        }
    }

    impl Drop for TempFile {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_known_magics() {
        assert_eq!(sniff(&[0x1f, 0x8b, 8, 0]), Some(Format::Gzip));
        assert_eq!(sniff(b"#INRIMAGE-4#{\nXDIM"), Some(Format::Inr));
        assert_eq!(sniff(b"II*\0\x08\0"), Some(Format::Tiff));
        assert_eq!(sniff(b"MM\0*\0\0"), Some(Format::Tiff));
        assert_eq!(sniff(b"P5\n"), None);
        assert_eq!(sniff(b""), None);
    }

    #[test]
    fn memory_limit_and_overflow_are_too_large() {
        let small = LoadOptions {
            memory_limit: 1000,
            ..LoadOptions::default()
        };
        assert_eq!(
            checked_voxel_count([10, 10, 5], 2, &small, "t").unwrap(),
            500
        );
        let e = checked_voxel_count([10, 10, 6], 2, &small, "t").unwrap_err();
        assert_eq!(e.kind, ErrorKind::TooLarge);
        let e =
            checked_voxel_count([usize::MAX, 2, 1], 1, &LoadOptions::default(), "t").unwrap_err();
        assert_eq!(e.kind, ErrorKind::TooLarge);
        let e = checked_voxel_count([3, 0, 1], 1, &LoadOptions::default(), "t").unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
    }
}
