//! The real label images of the shared data directory: `$DRACOSTEM_DATA`, by default
//! `../shared/data` beside the repository. Tests that use it fail (never skip) when it is
//! missing.

use std::path::PathBuf;

/// The data directory; panics with a readable message when it has no README.md.
pub fn data_dir() -> PathBuf {
    let dir = std::env::var("DRACOSTEM_DATA")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data").to_string());
    let dir = PathBuf::from(dir);
    assert!(
        dir.join("README.md").is_file(),
        "real data directory {} not found: set DRACOSTEM_DATA to the shared data directory",
        dir.display()
    );
    dir
}
