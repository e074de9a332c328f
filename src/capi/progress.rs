//! The C progress/cancel callback, adapted to [`crate::progress::Progress`]. The call
//! itself (the raw function pointer) is [`super::ffi::call_progress`].

use std::ffi::{c_char, c_void};
use std::sync::Mutex;

/// Progress callback of long steps: receives the step name (NUL-terminated, valid during
/// the call), the fraction done in [0, 1] and the caller's `userdata`; returns non-zero to
/// continue, 0 to cancel (the step then fails with `DRACOSTEM_STATUS_CANCELLED` and
/// produces no result). It may be called from worker threads, but never concurrently:
/// the library serializes the calls.
pub type dracostem_progress_fn =
    Option<unsafe extern "C" fn(step: *const c_char, fraction: f64, userdata: *mut c_void) -> i32>;

/// A C callback with its user data, callable from any thread, one call at a time.
pub(crate) struct CProgress {
    callback: dracostem_progress_fn,
    userdata: Mutex<usize>,
}

impl CProgress {
    /// Wraps `callback` (may be NULL) and `userdata`.
    pub fn new(callback: dracostem_progress_fn, userdata: *mut c_void) -> Self {
        CProgress {
            callback,
            userdata: Mutex::new(userdata as usize),
        }
    }

    /// Forwards one report; `true` to continue.
    pub fn report(&self, step: &str, fraction: f64) -> bool {
        let Some(callback) = self.callback else {
            return true;
        };
        let userdata = self.userdata.lock().unwrap_or_else(|p| p.into_inner());
        let step = super::ffi::to_cstring(step);
        // The lock held across the call serializes the calls, as documented.
        super::ffi::call_progress(callback, &step, fraction, *userdata as *mut c_void)
    }
}
