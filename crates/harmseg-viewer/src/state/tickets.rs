//! The UI side of the jobs: loading threads (with progress), the tickets of the worker's jobs
//! (prepare, propose, re-score, another row), their replies, cancels and latencies. A cancelled
//! or superseded job never publishes.

use super::mesh_data::MeshData;
use super::params::CutParams;
use super::proposal::{DocumentView, Proposal};
use crate::worker::JobId;
use harmseg::Segmenter;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Everything a worker thread sends back.
pub enum JobOutput {
    Proposal(Box<Proposal>),
    Loaded(Box<Loaded>),
}

/// A mesh (and possibly a replayed session) loaded on a worker.
pub struct Loaded {
    pub data: MeshData,
    pub segmenter: Segmenter,
    /// The Segmenter's document with its display data (built on the loading thread).
    pub document: DocumentView,
    pub params: CutParams,
    pub session_path: Option<PathBuf>,
}

pub(crate) enum JobMsg {
    Progress(String),
    Done(Result<JobOutput, String>),
}

pub(crate) struct Job {
    pub(crate) id: u64,
    pub(crate) what: String,
    pub(crate) progress: String,
    pub(crate) started: Instant,
    pub(crate) rx: Receiver<JobMsg>,
}

/// What a job of the background worker computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TicketKind {
    Prepare,
    Propose,
    /// A proposal computed again for a new side mark (the same job as a stroke's).
    Mark,
    Rescore,
    /// Another row of the candidates' table, cut by the library from the kept field.
    ChooseRow,
}

/// A job sent to the background worker, as the UI tracks it.
pub(crate) struct Ticket {
    pub(crate) id: JobId,
    pub(crate) kind: TicketKind,
    pub(crate) cancel: Arc<AtomicBool>,
    pub(crate) what: String,
    pub(crate) stage: String,
    pub(crate) fraction: Option<f32>,
    /// When the UI asked for it (the stroke's release for a proposal).
    pub(crate) issued: Instant,
    /// Whether the background preparation was done when it was asked for.
    pub(crate) prepared: bool,
    /// The proposal it re-scores.
    pub(crate) base: Option<Arc<Proposal>>,
    /// The status line once its proposal is shown, instead of the timing (a refused mark's
    /// message, when the marks before it are proposed again).
    pub(crate) note: Option<String>,
}

impl Ticket {
    pub(super) fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }
}

/// What is running, for the progress bar.
#[derive(Debug, Clone, PartialEq)]
pub struct Activity {
    /// What the job is ("opening 161.off", "preparing the parts", "solving the field").
    pub what: String,
    /// Its current stage ("factorization", ...), empty before the first report.
    pub stage: String,
    /// The stage's fraction done, when the stage reports one.
    pub fraction: Option<f32>,
    pub elapsed: Duration,
}

impl Activity {
    pub fn text(&self) -> String {
        let secs = self.elapsed.as_secs_f32();
        match (self.stage.is_empty(), self.fraction) {
            (true, _) => format!("{} ({secs:.1} s)", self.what),
            (false, Some(f)) => format!("{}: {} {:.0}% ({secs:.1} s)", self.what, self.stage, 100.0 * f),
            (false, None) => format!("{}: {} ({secs:.1} s)", self.what, self.stage),
        }
    }
}

/// One measured proposal: from the stroke's release (or the parameter change) to the frame
/// that shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Latency {
    pub kind: TicketKind,
    /// Release to the shown proposal.
    pub total: Duration,
    /// Waiting for the worker (behind other jobs) before the job started.
    pub queued: Duration,
    /// The worker's own time for the job.
    pub worker: Duration,
    /// Of `worker`, the library's call (the rest builds the proposal's lines).
    pub library: Duration,
    /// From the worker's reply to the UI reading it (the frame loop's wake-up).
    pub delivery: Duration,
    /// From the reply's arrival in the UI to the end of the frame that shows it (uploading the
    /// new labels, field and lines, drawing).
    pub frame: Duration,
    /// Whether the part had been prepared in the background when the stroke was released.
    pub prepared: bool,
    /// A preview from the part's coarse proxy (its exact proposal follows).
    pub preview: bool,
}

impl Latency {
    /// One JSON object (milliseconds), for benchmarks that read the latency run's output.
    pub fn json(&self) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        format!(
            "{{\"kind\": \"{}\", \"total_ms\": {:.3}, \"queued_ms\": {:.3}, \"worker_ms\": {:.3}, \"library_ms\": {:.3}, \"delivery_ms\": {:.3}, \"frame_ms\": {:.3}, \"prepared\": {}}}",
            match self.kind {
                _ if self.preview => "preview",
                TicketKind::Prepare => "prepare",
                TicketKind::Propose => "propose",
                TicketKind::Mark => "mark",
                TicketKind::Rescore => "rescore",
                TicketKind::ChooseRow => "choose_row",
            },
            ms(self.total),
            ms(self.queued),
            ms(self.worker),
            ms(self.library),
            ms(self.delivery),
            ms(self.frame),
            self.prepared
        )
    }

    pub fn text(&self) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        format!(
            "{} -> shown {} {:.1} ms (queued {:.1} ms, worker {:.1} ms of which library {:.1} ms, delivery {:.1} ms, showing frame {:.1} ms{})",
            match self.kind {
                TicketKind::Rescore => "parameter change",
                TicketKind::ChooseRow => "row pick",
                TicketKind::Mark => "side mark",
                _ => "stroke release",
            },
            if self.preview { "preview" } else { "proposal" },
            ms(self.total),
            ms(self.queued),
            ms(self.worker),
            ms(self.library),
            ms(self.delivery),
            ms(self.frame),
            if self.prepared { ", prepared" } else { ", preparation still running" }
        )
    }
}

/// Reports progress from a worker.
#[derive(Clone)]
pub struct Progress {
    pub(super) tx: Sender<JobMsg>,
    pub(super) wake: Arc<dyn Fn() + Send + Sync>,
}

impl Progress {
    pub fn report(&self, msg: impl Into<String>) {
        let _ = self.tx.send(JobMsg::Progress(msg.into()));
        (self.wake)();
    }
}
