//! Version of the loaded library (the header's `DRACOSTEM_VERSION_*` macros give the
//! version a program was compiled against).

use std::ffi::c_char;

const VERSION_NUL: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");

const fn parse_u32(s: &str) -> u32 {
    let bytes = s.as_bytes();
    let mut value = 0u32;
    let mut i = 0;
    while i < bytes.len() {
        value = value * 10 + (bytes[i] - b'0') as u32;
        i += 1;
    }
    value
}

/// major·10000 + minor·100 + patch of this crate.
pub(crate) const VERSION_NUMBER: u32 = parse_u32(env!("CARGO_PKG_VERSION_MAJOR")) * 10000
    + parse_u32(env!("CARGO_PKG_VERSION_MINOR")) * 100
    + parse_u32(env!("CARGO_PKG_VERSION_PATCH"));

/// The version of the loaded library as a static NUL-terminated string ("0.1.0").
/// Never NULL; never free it. Compare with `DRACOSTEM_VERSION_STRING` to detect a
/// header/library mismatch.
#[unsafe(no_mangle)]
pub extern "C" fn dracostem_version() -> *const c_char {
    VERSION_NUL.as_ptr().cast()
}

/// The version of the loaded library as major·10000 + minor·100 + patch (the same
/// encoding as `DRACOSTEM_VERSION_NUMBER`).
#[unsafe(no_mangle)]
pub extern "C" fn dracostem_version_number() -> u32 {
    VERSION_NUMBER
}
