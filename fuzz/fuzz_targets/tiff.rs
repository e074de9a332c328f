//! The TIFF reader on arbitrary bytes (written to a scratch file, loaded by
//! `image::load`, which sniffs the format).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    dracostem_fuzz::load_bytes(data, ".tif");
});
