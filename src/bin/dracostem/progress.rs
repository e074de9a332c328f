//! Progress of long steps on stderr, only when stderr is a terminal (never in pipes or
//! CI logs), and per-step wall-clock timing.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::Instant;

/// Draws "step NN%" on one stderr line, at most a few times per second.
pub struct TerminalProgress {
    enabled: bool,
    last: Mutex<(Option<Instant>, String)>,
}

impl TerminalProgress {
    /// A reporter that draws only if stderr is a terminal.
    pub fn new() -> Self {
        TerminalProgress {
            enabled: std::io::stderr().is_terminal(),
            last: Mutex::new((None, String::new())),
        }
    }

    /// The callback for `dracostem::progress::Progress::new` (never cancels).
    pub fn report(&self, step: &str, fraction: f64) -> bool {
        if !self.enabled {
            return true;
        }
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        let now = Instant::now();
        let due = last
            .0
            .is_none_or(|t| now.duration_since(t).as_millis() >= 200);
        if due || last.1 != step || fraction >= 1.0 {
            last.0 = Some(now);
            last.1 = step.to_string();
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[2K{step} {:3.0}%", fraction * 100.0);
            let _ = err.flush();
        }
        true
    }

    /// Clears the progress line.
    pub fn finish(&self) {
        if self.enabled {
            let _ = write!(std::io::stderr(), "\r\x1b[2K");
        }
    }
}

/// Runs `f` and returns its value with the elapsed seconds.
pub fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let start = Instant::now();
    let value = f();
    (value, start.elapsed().as_secs_f64())
}
