//! The C API: opaque handles, status codes, exported functions. Thin: no algorithm lives here.
