//! Progress reports and cancellation for long work (preparing a part, proposing a cut), so a
//! caller such as the viewer can run the [`crate::Segmenter`] on a worker thread, show what is
//! being done and drop superseded work.

use crate::error::{HarmsegError, Result};
use std::sync::atomic::{AtomicBool, Ordering};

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
