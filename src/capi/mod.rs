//! The C API: opaque handles, status codes, exported functions. Thin: no algorithm lives
//! here. The only module allowed `unsafe`, and within it every `unsafe` block (raw-pointer
//! casts, reads and writes, the call of the caller's progress callback) is in [`ffi`]; the
//! exported functions are `unsafe extern "C"` only to state their callers' obligations.
//!
//! Conventions (also in the header):
//! - every fallible function returns a `dracostem_status` (0 = OK) and writes its results
//!   through trailing out-params, only on success; one exception: the functions that copy
//!   into a caller buffer also write the needed size to their size out-param on
//!   `DRACOSTEM_STATUS_BUFFER_TOO_SMALL` (that is what the size is for), the buffer
//!   untouched;
//! - each handle type has one constructor family and one `_free`, which accepts NULL;
//!   freed, foreign or wrong-type handles are detected and give
//!   `DRACOSTEM_STATUS_INVALID_HANDLE` (a registry of live addresses: a freed pointer
//!   whose memory a new handle of the same type reuses is taken for that handle);
//! - the message of a failed call (with file, label, dimension...) is stored in the handles
//!   it was given (subject and options) and read with the `*_last_error` functions;
//! - a Rust panic never crosses the boundary: it becomes `DRACOSTEM_STATUS_PANIC`;
//! - arrays handed to C are borrowed views valid until the owning handle is freed or
//!   modified (documented per function), or copied into caller buffers with a size query.

#![allow(unsafe_code)]
// C names (dracostem_image, dracostem_status...) are the exported type names.
#![allow(non_camel_case_types)]

pub mod complex;
mod ffi;
pub mod image;
pub mod measures;
pub mod mesh;
pub mod options;
pub mod progress;
pub mod quality;
pub mod status;
pub mod stem;
pub mod tissue;
pub mod version;
