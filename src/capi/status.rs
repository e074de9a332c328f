//! Status codes returned by every fallible C function, and their static descriptions.

use crate::ErrorKind;
use std::ffi::c_char;

/// Result of a C API call. `DRACOSTEM_STATUS_OK` (0) is success; every other value is an
/// error whose details (file, label, dimension...) are in the last-error message of the
/// handle(s) the call was given (see `dracostem_options_last_error` and the other
/// `*_last_error` functions). Values are fixed and never reused.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(non_camel_case_types)]
pub enum dracostem_status {
    /// Success.
    Ok = 0,
    /// A required pointer argument is NULL.
    NullArgument = 1,
    /// A handle argument is freed, of another type, or was never created by dracostem.
    InvalidHandle = 2,
    /// An argument has an invalid value (unknown option, inconsistent sizes, ...).
    InvalidArgument = 3,
    /// The file does not exist or cannot be opened.
    FileNotFound = 4,
    /// Reading or writing failed at the operating-system level.
    Io = 5,
    /// The file is not in the expected format (wrong magic, malformed header).
    BadFormat = 6,
    /// The file ends before the data its header announces.
    Truncated = 7,
    /// The file's sample type is not supported (float, signed, RGB...).
    UnsupportedSampleType = 8,
    /// The dimensions overflow or exceed the memory limit.
    TooLarge = 9,
    /// The image holds no cell, or too few cells for the step asked.
    NoCells = 10,
    /// Reserved: never returned by this version. Every step takes the values it depends on
    /// as handles (a complex needs a tissue, a mesh a tissue or a complex), so no call can
    /// come before the step it depends on; the value stays assigned and is not reused.
    WrongOrder = 11,
    /// The progress callback asked to stop.
    Cancelled = 12,
    /// An algorithm could not produce a valid result.
    Algorithm = 13,
    /// The caller's buffer is too small; the needed size was written to the size out-param.
    BufferTooSmall = 14,
    /// The requested value was not computed: an image estimator of a quality computed
    /// without an image, or the STEM report of a mesh that STEM did not make.
    NotAvailable = 15,
    /// An internal error (a caught Rust panic). The handles involved may be inconsistent.
    Panic = 99,
}

impl From<ErrorKind> for dracostem_status {
    fn from(kind: ErrorKind) -> Self {
        match kind {
            ErrorKind::InvalidArgument => dracostem_status::InvalidArgument,
            ErrorKind::FileNotFound => dracostem_status::FileNotFound,
            ErrorKind::Io => dracostem_status::Io,
            ErrorKind::BadFormat => dracostem_status::BadFormat,
            ErrorKind::Truncated => dracostem_status::Truncated,
            ErrorKind::UnsupportedSampleType => dracostem_status::UnsupportedSampleType,
            ErrorKind::TooLarge => dracostem_status::TooLarge,
            ErrorKind::NoCells => dracostem_status::NoCells,
            ErrorKind::WrongOrder => dracostem_status::WrongOrder,
            ErrorKind::Cancelled => dracostem_status::Cancelled,
            ErrorKind::Algorithm => dracostem_status::Algorithm,
        }
    }
}

/// Every status, in value order.
pub(crate) const ALL_STATUSES: [dracostem_status; 17] = [
    dracostem_status::Ok,
    dracostem_status::NullArgument,
    dracostem_status::InvalidHandle,
    dracostem_status::InvalidArgument,
    dracostem_status::FileNotFound,
    dracostem_status::Io,
    dracostem_status::BadFormat,
    dracostem_status::Truncated,
    dracostem_status::UnsupportedSampleType,
    dracostem_status::TooLarge,
    dracostem_status::NoCells,
    dracostem_status::WrongOrder,
    dracostem_status::Cancelled,
    dracostem_status::Algorithm,
    dracostem_status::BufferTooSmall,
    dracostem_status::NotAvailable,
    dracostem_status::Panic,
];

impl dracostem_status {
    /// The static, NUL-terminated description.
    pub(crate) fn description(self) -> &'static std::ffi::CStr {
        match self {
            dracostem_status::Ok => c"success",
            dracostem_status::NullArgument => c"a required pointer argument is NULL",
            dracostem_status::InvalidHandle => {
                c"invalid handle (freed, of another type, or not created by dracostem)"
            }
            dracostem_status::InvalidArgument => c"invalid argument",
            dracostem_status::FileNotFound => c"file not found or cannot be opened",
            dracostem_status::Io => c"input/output error",
            dracostem_status::BadFormat => c"bad file format",
            dracostem_status::Truncated => c"file truncated",
            dracostem_status::UnsupportedSampleType => c"unsupported sample type",
            dracostem_status::TooLarge => c"too large (overflow or over the memory limit)",
            dracostem_status::NoCells => c"no cells (or too few for this step)",
            dracostem_status::WrongOrder => c"reserved (not returned by this version)",
            dracostem_status::Cancelled => c"cancelled by the progress callback",
            dracostem_status::Algorithm => c"the algorithm could not produce a valid result",
            dracostem_status::BufferTooSmall => c"caller buffer too small",
            dracostem_status::NotAvailable => c"value not available",
            dracostem_status::Panic => c"internal error (caught panic)",
        }
    }

    /// The status with numeric value `code`, if any.
    pub(crate) fn from_code(code: i32) -> Option<Self> {
        ALL_STATUSES.iter().copied().find(|s| *s as i32 == code)
    }
}

/// A static, NUL-terminated English description of `status` (any integer is accepted;
/// unknown values give "unknown status"). Never NULL; never free it.
#[unsafe(no_mangle)]
pub extern "C" fn dracostem_status_str(status: i32) -> *const c_char {
    match dracostem_status::from_code(status) {
        Some(s) => s.description().as_ptr(),
        None => c"unknown status".as_ptr(),
    }
}
