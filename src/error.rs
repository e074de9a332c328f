//! Error type shared by the whole library. Each [`ErrorKind`] maps to one C status code
//! (see `capi`); the message carries the context (file, label, dimension...).

use std::fmt;

/// What went wrong, coarse enough to map one-to-one onto a C status code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// A caller-supplied argument is invalid (bad value, inconsistent sizes, unknown key).
    InvalidArgument,
    /// The file does not exist or cannot be opened.
    FileNotFound,
    /// Reading or writing failed at the operating-system level.
    Io,
    /// The file is not in the expected format (wrong magic, malformed header).
    BadFormat,
    /// The file ends before the data its header announces.
    Truncated,
    /// The format is valid but its sample type is not supported (float, signed, RGB...).
    UnsupportedSampleType,
    /// The image dimensions overflow or exceed the configured memory limit.
    TooLarge,
    /// The image holds no cell (only background), or too few cells for the step asked.
    NoCells,
    /// A step was called before the step it depends on.
    WrongOrder,
    /// The operation was cancelled by the progress callback.
    Cancelled,
    /// An algorithm could not produce a valid result (topology invariant violated...).
    Algorithm,
}

/// An error with its kind and a human-readable message giving the context.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    /// The category of the error.
    pub kind: ErrorKind,
    /// A readable message with context (file name, label, dimension...).
    pub message: String,
}

impl Error {
    /// Creates an error of `kind` with `message`.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            message: message.into(),
        }
    }

    /// Shorthand for an [`ErrorKind::InvalidArgument`] error.
    pub fn invalid(message: impl Into<String>) -> Self {
        Error::new(ErrorKind::InvalidArgument, message)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// Result alias used throughout the crate.
pub type Result<T> = std::result::Result<T, Error>;
