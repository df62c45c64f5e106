//! Starting the loading threads and the worker's jobs, reading their replies, cancelling the
//! superseded ones and measuring their latency (the tickets themselves are in `tickets`).

use super::proposal::Proposal;
use super::tickets::{Job, JobMsg, JobOutput, Latency, Progress, Ticket, TicketKind};
use super::viewer::ViewerState;
use crate::worker::{panic_message, Command, JobId, Reply};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::channel;
use std::sync::Arc;
use std::time::{Duration, Instant};

impl ViewerState {
    // ---- jobs ----------------------------------------------------------------------------

    pub(crate) fn spawn<F>(&mut self, what: &str, f: F) -> Job
    where
        F: FnOnce(&Progress) -> Result<JobOutput, String> + Send + 'static,
    {
        let (tx, rx) = channel();
        let id = self.next_job;
        self.next_job += 1;
        let progress = Progress {
            tx: tx.clone(),
            wake: self.wake.clone(),
        };
        let wake = self.wake.clone();
        std::thread::Builder::new()
            .name(format!("harmseg-{what}"))
            .spawn(move || {
                crate::worker::lower_priority();
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&progress)))
                    .unwrap_or_else(|p| Err(format!("loading failed: {}", panic_message(p))));
                let _ = tx.send(JobMsg::Done(r));
                wake();
            })
            .expect("spawning a worker thread");
        Job {
            id,
            what: what.to_string(),
            progress: String::new(),
            started: Instant::now(),
            rx,
        }
    }

    /// Applies what the workers sent. Call once per frame.
    pub fn poll(&mut self) {
        self.poll_load();
        self.poll_worker();
    }

    pub(crate) fn poll_load(&mut self) {
        let Some(j) = self.load_job.as_mut() else { return };
        let mut done = None;
        while let Ok(msg) = j.rx.try_recv() {
            match msg {
                JobMsg::Progress(p) => j.progress = p,
                JobMsg::Done(r) => done = Some(r),
            }
        }
        if done.is_none() {
            // A worker that vanished without a result (cannot happen with catch_unwind).
            if let Err(std::sync::mpsc::TryRecvError::Disconnected) = j.rx.try_recv() {
                done = Some(Err("the loading thread stopped unexpectedly".into()));
            }
        }
        let Some(r) = done else { return };
        let _id = j.id;
        self.load_job = None;
        match r {
            Ok(JobOutput::Loaded(l)) => self.install(*l),
            Ok(JobOutput::Proposal(_)) => {}
            Err(e) => {
                self.status = String::new();
                self.error = Some(e);
            }
        }
    }

    pub(crate) fn poll_worker(&mut self) {
        let mut replies = Vec::new();
        let mut gone = false;
        if let Some(w) = &self.worker {
            loop {
                match w.rx.try_recv() {
                    Ok(r) => replies.push(r),
                    Err(std::sync::mpsc::TryRecvError::Empty) => break,
                    Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                        gone = true;
                        break;
                    }
                }
            }
        }
        for r in replies {
            self.apply_reply(r);
        }
        if gone && (self.propose_job.is_some() || self.prepare_job.is_some()) {
            self.propose_job = None;
            self.prepare_job = None;
            self.worker = None;
            self.error = Some("the background worker stopped; reopen the mesh (the cuts can be saved first)".into());
        }
    }

    pub(crate) fn ticket_mut(&mut self, job: JobId) -> Option<&mut Ticket> {
        if self.propose_job.as_ref().is_some_and(|t| t.id == job) {
            self.propose_job.as_mut()
        } else if self.prepare_job.as_ref().is_some_and(|t| t.id == job) {
            self.prepare_job.as_mut()
        } else {
            None
        }
    }

    pub(crate) fn apply_reply(&mut self, r: Reply) {
        match r {
            Reply::Started { job } => {
                if let Some(t) = self.ticket_mut(job) {
                    t.stage = "running".into();
                }
            }
            Reply::Progress { job, stage, fraction } => {
                if let Some(t) = self.ticket_mut(job) {
                    t.stage = stage;
                    t.fraction = Some(fraction);
                }
            }
            Reply::Prepared { job, elapsed } => {
                if self.prepare_job.as_ref().is_some_and(|t| t.id == job) {
                    self.prepare_job = None;
                    self.last_prepare = Some(elapsed);
                    if self.propose_job.is_none() && self.proposal.is_none() {
                        self.status = format!("parts prepared in {:.2} s: draw a stroke", elapsed.as_secs_f64());
                    }
                } else {
                    self.stale_replies += 1;
                }
            }
            Reply::Proposal {
                job,
                proposal,
                started,
                elapsed,
                library,
            } => {
                let Some(t) = self.propose_job.as_ref().filter(|t| t.id == job && !t.cancel.load(Ordering::SeqCst))
                else {
                    // A superseded job that finished before it saw its cancel flag.
                    self.stale_replies += 1;
                    return;
                };
                let now = Instant::now();
                let preview = proposal.seg.preview;
                let lat = Latency {
                    kind: t.kind,
                    total: now - t.issued,
                    queued: started.saturating_duration_since(t.issued),
                    worker: elapsed,
                    library,
                    delivery: now.saturating_duration_since(started + elapsed),
                    frame: Duration::ZERO,
                    prepared: t.prepared,
                    preview,
                };
                let issued = t.issued;
                let kind = t.kind;
                let note = t.note.clone();
                if preview {
                    // Shown at once, marked; the job runs on to the exact proposal.
                    self.latency_pending = Some((lat, issued, now));
                    self.status = format!(
                        "preview in {:.0} ms: computing the exact cut…",
                        lat.total.as_secs_f64() * 1e3
                    );
                    self.set_proposal(Some(Arc::new(*proposal)));
                    return;
                }
                self.propose_job = None;
                self.last_solve = Some(elapsed);
                self.latency_pending = Some((lat, issued, now));
                self.status = if let Some(note) = note {
                    note
                } else if kind == TicketKind::ChooseRow {
                    format!("isoline {} as the cut: Enter accepts, Esc discards", proposal.row + 1)
                } else if !proposal.marks.is_empty() {
                    format!(
                        "cut proposed with {} inside and {} outside marks in {:.0} ms: Enter accepts, Esc discards",
                        proposal.marks.inside.len(),
                        proposal.marks.outside.len(),
                        lat.total.as_secs_f64() * 1e3
                    )
                } else {
                    format!("cut proposed in {:.0} ms: Enter accepts, Esc discards", lat.total.as_secs_f64() * 1e3)
                };
                self.set_proposal(Some(Arc::new(*proposal)));
                if std::mem::take(&mut self.accept_when_exact) {
                    self.accept();
                }
            }
            Reply::Document(doc) => {
                self.doc_in_flight = self.doc_in_flight.saturating_sub(1);
                self.doc = doc;
                self.gen.accepted += 1;
                self.gen.labels += 1;
                self.gen.palette += 1;
                if self.doc_in_flight == 0 {
                    // Everything sent is published: the document shows it all.
                    self.accepting = None;
                    self.part_edits.clear();
                    if let Some(path) = self.deferred_save.take() {
                        if let Err(e) = self.save_session(&path) {
                            self.error = Some(e);
                        }
                    }
                }
            }
            Reply::Cancelled { job } => {
                // The UI drops a ticket when it cancels it; this one was already forgotten.
                if self.ticket_mut(job).is_some() {
                    if self.propose_job.as_ref().is_some_and(|t| t.id == job) {
                        self.propose_job = None;
                    } else {
                        self.prepare_job = None;
                    }
                }
            }
            Reply::Failed { job: Some(job), error, invalid_mark } => {
                let running = self.propose_job.as_ref().filter(|t| t.id == job).map(|t| t.kind);
                if invalid_mark && matches!(running, Some(TicketKind::Propose | TicketKind::Mark)) {
                    // The library refused a mark: the mark is dropped and the previous proposal
                    // kept (document.rs), unless the failing step was a stroke's (one added onto
                    // a mark it contradicts): then as any stroke that gives no cut.
                    self.propose_job = None;
                    if !self.refuse_mark(&error) {
                        self.set_proposal(None);
                        self.status = String::new();
                        self.error = Some(error);
                    }
                } else if self.propose_job.as_ref().is_some_and(|t| t.id == job && t.kind == TicketKind::ChooseRow) {
                    // That row gives no cut: the shown proposal stays.
                    self.propose_job = None;
                    self.status = String::new();
                    self.error = Some(error);
                } else if self.propose_job.as_ref().is_some_and(|t| t.id == job) {
                    // The stroke gave no cut: it stays in the history (undo removes it).
                    self.propose_job = None;
                    self.accept_when_exact = false;
                    self.set_proposal(None);
                    self.status = String::new();
                    self.error = Some(error);
                } else if self.prepare_job.as_ref().is_some_and(|t| t.id == job) {
                    // Not fatal: the first stroke prepares what it needs itself.
                    self.prepare_job = None;
                    self.error = Some(error);
                } else {
                    self.stale_replies += 1;
                }
            }
            Reply::Failed { job: None, error, .. } => {
                self.error = Some(format!("{error} (save the session and reopen it if cuts look wrong)"));
            }
        }
    }

    /// Call once a frame has been drawn: completes the latency of a proposal shown in it.
    pub fn frame_shown(&mut self) {
        if let Some((mut l, issued, arrived)) = self.latency_pending.take() {
            l.total = issued.elapsed();
            l.frame = arrived.elapsed();
            self.latencies.push(l);
        }
    }

    /// Blocks until the worker has published every document change sent (on exit, before the
    /// last save), up to `timeout`; false when it has not.
    pub fn settle_document(&mut self, timeout: Duration) -> bool {
        let t0 = Instant::now();
        while self.document_pending() {
            if t0.elapsed() > timeout || self.worker.is_none() {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
            self.poll();
        }
        true
    }

    /// Blocks until no job runs (tests and scripted runs), up to `timeout`.
    pub fn wait_idle(&mut self, timeout: Duration) -> bool {
        let t0 = Instant::now();
        while self.busy() {
            if t0.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
            self.poll();
            self.frame_shown();
        }
        self.frame_shown();
        true
    }

    pub(crate) fn set_proposal(&mut self, p: Option<Arc<Proposal>>) {
        self.proposal = p;
        self.gen.labels += 1;
        self.gen.palette += 1;
        self.gen.field += 1;
        self.gen.lines += 1;
    }

    // ---- background jobs -----------------------------------------------------------------

    pub(crate) fn ticket(&mut self, kind: TicketKind, what: &str) -> Ticket {
        let id = self.next_job;
        self.next_job += 1;
        Ticket {
            id,
            kind,
            cancel: Arc::new(AtomicBool::new(false)),
            what: what.to_string(),
            stage: "waiting".into(),
            fraction: None,
            issued: Instant::now(),
            prepared: self.prepare_job.is_none(),
            base: None,
            note: None,
        }
    }

    pub(crate) fn send(&mut self, c: Command) -> bool {
        let ok = self.worker.as_ref().is_some_and(|w| w.send(c));
        if !ok && self.data.is_some() {
            self.error = Some("the background worker is gone; reopen the mesh (save the session first)".into());
        }
        ok
    }

    /// Cancels the running proposal (its result will never be shown).
    pub(crate) fn cancel_propose(&mut self) {
        self.accept_when_exact = false;
        if let Some(t) = self.propose_job.take() {
            t.cancel();
        }
    }

    pub(crate) fn cancel_prepare(&mut self) {
        if let Some(t) = self.prepare_job.take() {
            t.cancel();
        }
    }

    /// Starts preparing these parts (all with `None`) in the background, replacing a
    /// preparation that runs.
    pub(crate) fn start_prepare(&mut self, parts: Option<Vec<usize>>) {
        self.cancel_prepare();
        if self.worker.is_none() {
            return;
        }
        let what = match &parts {
            None if self.n_parts() <= 1 => "preparing the mesh".to_string(),
            None => "preparing the parts".to_string(),
            Some(p) => format!(
                "preparing part{} {}",
                if p.len() > 1 { "s" } else { "" },
                p.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" and ")
            ),
        };
        let t = self.ticket(TicketKind::Prepare, &what);
        let c = Command::Prepare {
            job: t.id,
            parts,
            params: self.params.clone(),
            cancel: t.cancel.clone(),
        };
        if self.send(c) {
            self.prepare_job = Some(t);
        }
    }

    /// Solves the pending strokes and marks on the worker, superseding a proposal that runs.
    pub(crate) fn start_propose(&mut self) {
        self.start_propose_as(TicketKind::Propose);
    }

    /// [`ViewerState::start_propose`], the ticket labelled `kind` (`Propose` or `Mark`).
    pub(crate) fn start_propose_as(&mut self, kind: TicketKind) {
        self.cancel_propose();
        if self.data.is_none() || self.pending.strokes.is_empty() {
            return;
        }
        self.gen.lines += 1;
        let t = self.ticket(kind, "solving the field");
        let c = Command::Propose {
            job: t.id,
            strokes: self.pending.strokes.clone(),
            marks: self.pending.marks.clone(),
            params: self.params.clone(),
            cancel: t.cancel.clone(),
        };
        if self.send(c) {
            self.status = "solving the field…".into();
            self.propose_job = Some(t);
        }
    }

    /// The proposal's isolines and scores again with the current parameters, without a solve.
    pub(crate) fn start_rescore(&mut self, base: Arc<Proposal>) {
        self.cancel_propose();
        let mut t = self.ticket(TicketKind::Rescore, "re-scoring the candidates");
        t.base = Some(base.clone());
        let c = Command::Rescore {
            job: t.id,
            base,
            params: self.params.clone(),
            cancel: t.cancel.clone(),
        };
        if self.send(c) {
            self.status = "re-scoring the candidates…".into();
            self.propose_job = Some(t);
        }
    }

}
