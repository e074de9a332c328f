//! The INR / INR.GZ reader on arbitrary bytes, loaded as they are (plain INR, a gzip stream
//! with its own compression errors, or garbage); bytes that start with the INR magic are
//! also gzip-compressed and loaded again, so the fuzzer's INR headers and samples reach the
//! reader through a valid compressed stream too.
#![no_main]

use std::io::Write;

use dracostem::image::file::INR_MAGIC;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    dracostem_fuzz::load_bytes(data, ".inr");
    if data.starts_with(INR_MAGIC) {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(data).unwrap();
        dracostem_fuzz::load_bytes(&enc.finish().unwrap(), ".inr.gz");
    }
});
