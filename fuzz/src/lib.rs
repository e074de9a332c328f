//! Helpers shared by the fuzz targets.

use std::path::PathBuf;

use dracostem::ErrorKind;
use dracostem::image::{LabelVolume, LoadOptions};

/// A file path private to this fuzzing process (in /dev/shm when it exists), for the
/// readers that take a path.
pub fn scratch_path(suffix: &str) -> PathBuf {
    let dir = if std::path::Path::new("/dev/shm").is_dir() {
        PathBuf::from("/dev/shm")
    } else {
        std::env::temp_dir()
    };
    dir.join(format!("dracostem-fuzz-{}{suffix}", std::process::id()))
}

/// Writes `bytes` to the scratch file and loads it as a label image: the result must be an
/// image whose sizes agree, or an error of a reader's kind with a message naming the file.
pub fn load_bytes(bytes: &[u8], suffix: &str) {
    let path = scratch_path(suffix);
    std::fs::write(&path, bytes).expect("scratch file");
    let result = dracostem::image::load(&path, &LoadOptions::default());
    check_load(result, &path.display().to_string());
}

/// The properties every load result must have.
pub fn check_load(result: dracostem::Result<LabelVolume>, name: &str) {
    match result {
        Ok(v) => {
            let [nx, ny, nz] = v.shape();
            assert_eq!(v.len(), nx * ny * nz);
            assert!(v.voxel_size().iter().all(|s| s.is_finite() && *s > 0.0));
        }
        Err(e) => {
            assert!(
                matches!(
                    e.kind,
                    ErrorKind::BadFormat
                        | ErrorKind::Truncated
                        | ErrorKind::UnsupportedSampleType
                        | ErrorKind::TooLarge
                        | ErrorKind::InvalidArgument
                ),
                "{:?}: {}",
                e.kind,
                e.message
            );
            assert!(e.message.contains(name), "{}", e.message);
        }
    }
}
