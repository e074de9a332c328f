//! The cell-complex PLY reader on arbitrary bytes; a mesh it accepts goes through the
//! invariant check and the embedding test, which must not panic either.
#![no_main]

use dracostem::ErrorKind;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    match dracostem::io::ply::parse_ply(data) {
        Ok((mesh, _)) => {
            let _ = dracostem::mesh::invariants::check(&mesh);
        }
        Err(e) => assert!(
            matches!(
                e.kind,
                ErrorKind::BadFormat
                    | ErrorKind::Truncated
                    | ErrorKind::InvalidArgument
                    | ErrorKind::Algorithm
            ),
            "{:?}: {}",
            e.kind,
            e.message
        ),
    }
});
