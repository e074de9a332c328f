//! Progress reporting and cancellation for long steps. A step calls [`Progress::report`]
//! now and then; the caller's callback may ask to stop, which makes the step return
//! [`ErrorKind::Cancelled`](crate::ErrorKind::Cancelled). Safe to call from worker threads.

use crate::{Error, ErrorKind, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// Callback type: receives the step name and the fraction done in [0, 1];
/// returns `true` to continue, `false` to cancel.
pub type ProgressFn<'a> = dyn Fn(&str, f64) -> bool + Sync + 'a;

/// A progress sink shared by the threads of one step.
pub struct Progress<'a> {
    callback: Option<&'a ProgressFn<'a>>,
    cancelled: AtomicBool,
}

impl<'a> Progress<'a> {
    /// A sink that reports nowhere and never cancels.
    pub fn none() -> Self {
        Progress {
            callback: None,
            cancelled: AtomicBool::new(false),
        }
    }

    /// A sink that forwards to `callback`.
    pub fn new(callback: &'a ProgressFn<'a>) -> Self {
        Progress {
            callback: Some(callback),
            cancelled: AtomicBool::new(false),
        }
    }

    /// Reports that `step` is `fraction` done. Returns an error once the callback has
    /// asked to cancel (and on every later call).
    pub fn report(&self, step: &str, fraction: f64) -> Result<()> {
        if self.cancelled.load(Ordering::Relaxed) {
            return Err(cancelled(step));
        }
        if let Some(cb) = self.callback {
            if !cb(step, fraction.clamp(0.0, 1.0)) {
                self.cancelled.store(true, Ordering::Relaxed);
                return Err(cancelled(step));
            }
        }
        Ok(())
    }

    /// Whether the callback has asked to cancel.
    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

fn cancelled(step: &str) -> Error {
    Error::new(
        ErrorKind::Cancelled,
        format!("{step}: cancelled by the progress callback"),
    )
}
