//! Progress reports and cancellation for long work (preparing a part, proposing a cut), so a
//! caller such as the viewer can run the [`crate::Segmenter`] on a worker thread, show what is
//! being done and drop superseded work.

use crate::error::{HarmsegError, Result};
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

fn no_report(_: &str, _: f32) {}
static NEVER: AtomicBool = AtomicBool::new(false);

/// A progress hook: `report(stage, fraction)` with a short stage label ("weights", "assembly",
/// "ordering", "factorization", "solve", "isolines", "refinement") and a fraction in [0, 1] of that
/// stage; `cancel`, when set by another thread, stops the work with [`HarmsegError::Cancelled`] at
/// the next check (between stages and inside long loops; a running factorization finishes first).
pub struct Progress<'a> {
    pub report: &'a (dyn Fn(&str, f32) + Sync),
    pub cancel: &'a AtomicBool,
}

impl Progress<'_> {
    /// No reports, never cancelled.
    pub fn none() -> Progress<'static> {
        Progress { report: &no_report, cancel: &NEVER }
    }

    /// Reports `stage` at `fraction`, then returns [`HarmsegError::Cancelled`] if cancellation was
    /// asked for.
    pub fn stage(&self, stage: &str, fraction: f32) -> Result<()> {
        (self.report)(stage, fraction.clamp(0.0, 1.0));
        self.check()
    }

    /// [`HarmsegError::Cancelled`] if cancellation was asked for.
    pub fn check(&self) -> Result<()> {
        if self.cancel.load(Ordering::Relaxed) {
            Err(HarmsegError::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// A text progress bar on stderr for a [`Progress`]'s reports (`harmseg eval`, long runs from a
/// terminal): `[#####     ] 50% models, 12 s elapsed, ~12 s left`, redrawn in place, ended with
/// a newline at 100%.
pub struct TextBar {
    what: String,
    start: Instant,
    last: Mutex<Option<(String, u32)>>,
}

impl TextBar {
    pub fn new(what: &str) -> Self {
        TextBar { what: what.to_string(), start: Instant::now(), last: Mutex::new(None) }
    }

    /// Draws `stage` at `fraction` (use as `Progress::report`); redraws only on a new stage or a
    /// new whole percent.
    pub fn report(&self, stage: &str, fraction: f32) {
        let pct = (fraction.clamp(0.0, 1.0) * 100.0).floor() as u32;
        let Ok(mut last) = self.last.lock() else { return };
        if last.as_ref().is_some_and(|(s, p)| s == stage && *p == pct) {
            return;
        }
        *last = Some((stage.to_string(), pct));
        let width = 30usize;
        let filled = width * pct as usize / 100;
        let el = self.start.elapsed().as_secs_f64();
        let left = if pct > 0 { el * f64::from(100 - pct) / f64::from(pct) } else { 0.0 };
        let label = if stage == self.what { stage.to_string() } else { format!("{} ({stage})", self.what) };
        let mut e = std::io::stderr();
        let _ = write!(e, "\r[{}{}] {pct:3}% {label}, {el:.0} s elapsed, ~{left:.0} s left", "#".repeat(filled), " ".repeat(width - filled));
        if pct == 100 {
            let _ = writeln!(e);
        }
        let _ = e.flush();
    }
}
