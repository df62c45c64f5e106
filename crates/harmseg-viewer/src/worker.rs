//! The background worker: one long-lived thread per open mesh that owns the [`Segmenter`].
//!
//! The Segmenter is the document: the worker owns it, and after every change to it (accept, undo,
//! redo, a part renamed or hidden) publishes a [`Reply::Document`], the library's
//! [`harmseg::Document`] snapshot that the UI shows and saves, with its display data
//! ([`DocumentView`]: GPU labels, face counts, outline) built here. The UI keeps no copy of its own and
//! never waits: it sends [`Command`]s over a channel and reads [`Reply`]s once per frame; the
//! worker runs the commands in the order they were sent.
//!
//! Every job that computes something (prepare, propose, rescore) carries a job id and a cancel
//! flag. A job whose flag is set is skipped if it has not started, stopped at the library's next
//! check if it has, and never publishes: its reply is [`Reply::Cancelled`]. The UI also drops any
//! reply whose id is not the job it is waiting for (a superseded job that finished anyway).

use crate::state::params::CutParams;
use crate::state::proposal::{build_proposal, DocumentView, Marks, Proposal, Stroke};
use harmseg::{PartInfo, Segmentation, Segmenter};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Identifies one job of the UI (unique per [`crate::ViewerState`]).
pub type JobId = u64;

/// What the UI asks of the worker.
pub enum Command {
    /// Weights, assembly and factorization of these parts (all parts if `None`) ahead of the
    /// user's first stroke on them.
    Prepare {
        job: JobId,
        parts: Option<Vec<usize>>,
        params: CutParams,
        cancel: Arc<AtomicBool>,
    },
    /// The cut the strokes and side marks make on the current labels (one
    /// [`harmseg::CutInput`] for [`Segmenter::propose_with`]).
    Propose {
        job: JobId,
        strokes: Vec<Stroke>,
        /// Mesh vertex ids, as the library takes them.
        marks: Marks,
        params: CutParams,
        cancel: Arc<AtomicBool>,
    },
    /// The proposal again with parameters that do not change the field (number of isolines,
    /// score sigma): new candidates and scores, no solve.
    Rescore {
        job: JobId,
        base: Arc<Proposal>,
        params: CutParams,
        cancel: Arc<AtomicBool>,
    },
    /// The cut another row of a proposal's table makes ([`Segmenter::choose_row`]: `None` for
    /// the score's choice), from the proposal's kept field, with its boundary mode.
    ChooseRow {
        job: JobId,
        base: Arc<Proposal>,
        row: Option<usize>,
        cancel: Arc<AtomicBool>,
    },
    /// Applies a cut: exactly the shown segmentation (the library records its row). `shown`:
    /// the proposal's GPU labels, which the published document shares when they are the same.
    Accept { seg: Arc<Segmentation>, shown: Arc<Vec<u32>> },
    /// The Segmenter's undo / redo of the last cut (`shown` as for `Accept`: the redone cut's).
    Undo,
    Redo { shown: Arc<Vec<u32>> },
    /// Renames, recolours or hides a part ([`Segmenter::set_part`]).
    SetPart { label: usize, info: PartInfo },
}

/// What the worker sends back.
pub enum Reply {
    /// A job started (it may have waited behind others).
    Started { job: JobId },
    /// A stage of a job and its fraction done (0..1).
    Progress { job: JobId, stage: String, fraction: f32 },
    Prepared { job: JobId, elapsed: Duration },
    /// A proposal job's result; a propose job sends its preview first (`proposal.seg.preview`),
    /// then the exact proposal under the same job id.
    Proposal {
        job: JobId,
        proposal: Box<Proposal>,
        /// When the worker started the job, and its time for it (solve or re-score, isolines,
        /// the proposal's lines).
        started: Instant,
        elapsed: Duration,
        /// Of `elapsed`, the library's call (propose or re-score).
        library: Duration,
    },
    /// The job was cancelled: no result.
    Cancelled { job: JobId },
    /// The document after an accept, undo, redo or part change (sent after each of them, also
    /// when the library refused it), with what showing it needs.
    Document(Arc<DocumentView>),
    /// A job failed (`job` is `None` for accept, undo and redo). `invalid_mark`: the library
    /// refused a side mark ([`harmseg::HarmsegError::InvalidMark`]; `error` is its message).
    Failed { job: Option<JobId>, error: String, invalid_mark: bool },
}

/// Counters of what the worker did, for the UI and tests.
#[derive(Default, Debug)]
pub struct WorkerStats {
    /// Field solves (proposals computed from strokes).
    pub solves: AtomicUsize,
    /// Proposals re-scored without a solve.
    pub rescores: AtomicUsize,
    /// Preparations run to the end.
    pub prepares: AtomicUsize,
    /// Jobs that were cancelled (skipped or stopped): none of them published a result.
    pub cancelled: AtomicUsize,
    /// Results sent to the UI.
    pub published: AtomicUsize,
    /// Test hook: before each solve the worker sleeps this many milliseconds without watching the
    /// cancel flag (as a factorization runs to its end), to make a solve slow on a small mesh.
    pub slow_solve_ms: AtomicU64,
    /// Test hook: after a preview is sent the worker waits this many milliseconds before the
    /// exact proposal (without watching the cancel flag), to keep a preview shown on a small mesh.
    /// It rereads the value while it waits: a test that has seen the preview lowers it to 0 to
    /// release the exact proposal, however long the frames took.
    pub slow_exact_ms: AtomicU64,
    /// Test hook: a proposal that was cancelled while it ran is sent anyway, as when it finished
    /// just before its flag was set; the UI must drop it by its job id.
    pub publish_cancelled: AtomicBool,
}

/// The UI's handle on the worker thread. Dropping it cancels nothing by itself (the UI sets the
/// flags of its jobs), closes the channel, and the thread ends after its current command.
pub struct Worker {
    tx: Sender<Command>,
    pub rx: Receiver<Reply>,
    pub stats: Arc<WorkerStats>,
}

impl Worker {
    /// Starts the worker thread with its Segmenter. `wake` is called after each reply.
    pub fn start(segmenter: Segmenter, wake: Arc<dyn Fn() + Send + Sync>) -> Worker {
        let (tx, crx) = channel::<Command>();
        let (rtx, rx) = channel::<Reply>();
        let stats = Arc::new(WorkerStats::default());
        let st = stats.clone();
        let spawned = std::thread::Builder::new()
            .name("harmseg-worker".into())
            .spawn(move || run(segmenter, crx, rtx, st, wake));
        if let Err(e) = spawned {
            // No thread: every command goes unanswered; the UI sees the channel closed.
            eprintln!("harmseg-viewer: cannot start the worker thread: {e}");
        }
        Worker { tx, rx, stats }
    }

    /// Sends a command; false when the worker thread is gone.
    pub fn send(&self, c: Command) -> bool {
        self.tx.send(c).is_ok()
    }
}

/// Lowers the calling thread's scheduling priority to the nice value of
/// `HARMSEG_VIEWER_WORKER_NICE` (Linux; unset or 0: unchanged) so that the UI thread and
/// the graphics driver's threads (a software rasterizer such as lavapipe runs on the same cores)
/// get the CPU first and frames keep coming while a part is factored. Threads started from this
/// one inherit it: rayon's pool, which the library's factorization uses, is started by the first
/// solve, on the worker or a loading thread. Without contention the worker still gets every core,
/// but on a machine busy with other work a niced worker is slower (docs/VIEWER_LATENCY.md), hence
/// off by default; it helps with software rendering (lavapipe), where frames need the CPU.
pub fn lower_priority() {
    let nice: i32 = std::env::var("HARMSEG_VIEWER_WORKER_NICE")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0)
        .clamp(0, 19);
    if nice == 0 {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        // SAFETY: two system calls on the calling thread's own id; no memory is shared.
        unsafe {
            let tid = libc::gettid();
            // PRIO_PROCESS with a thread id sets that thread's nice value.
            let _ = libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, nice);
        }
    }
}

struct Ctx<'a> {
    tx: &'a Sender<Reply>,
    wake: &'a (dyn Fn() + Send + Sync),
}

impl Ctx<'_> {
    fn send(&self, r: Reply) {
        let _ = self.tx.send(r);
        (self.wake)();
    }
}

fn run(
    mut seg: Segmenter,
    rx: Receiver<Command>,
    tx: Sender<Reply>,
    stats: Arc<WorkerStats>,
    wake: Arc<dyn Fn() + Send + Sync>,
) {
    lower_priority();
    let ctx = Ctx { tx: &tx, wake: &*wake };
    // The document last published, whose label-derived display data a part change reuses.
    let mut published: Option<Arc<DocumentView>> = None;
    while let Ok(cmd) = rx.recv() {
        let job = match &cmd {
            Command::Prepare { job, .. }
            | Command::Propose { job, .. }
            | Command::Rescore { job, .. }
            | Command::ChooseRow { job, .. } => Some(*job),
            _ => None,
        };
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| handle(&mut seg, cmd, &ctx, &stats, &mut published)));
        if let Err(p) = r {
            ctx.send(Reply::Failed {
                job,
                error: format!("the worker failed: {} (save the session and reopen it)", panic_message(p)),
                invalid_mark: false,
            });
        }
    }
}

/// Sends progress to the UI at most every 1% or on a new stage.
struct Reporter<'a> {
    job: JobId,
    ctx: &'a Ctx<'a>,
    last: std::sync::Mutex<(String, f32)>,
}

impl Reporter<'_> {
    fn report(&self, stage: &str, fraction: f32) {
        // Only the worker's own threads touch this lock (the library may report from several).
        let Ok(mut last) = self.last.lock() else { return };
        if last.0 == stage && (fraction - last.1).abs() < 0.01 && fraction < 1.0 {
            return;
        }
        *last = (stage.to_string(), fraction);
        drop(last);
        self.ctx.send(Reply::Progress {
            job: self.job,
            stage: stage.to_string(),
            fraction: fraction.clamp(0.0, 1.0),
        });
    }
}

fn cancelled(job: JobId, ctx: &Ctx, stats: &WorkerStats) {
    stats.cancelled.fetch_add(1, Ordering::SeqCst);
    ctx.send(Reply::Cancelled { job });
}

/// Sends a proposal job's result: the proposal `build` makes from the library's cut, unless the
/// job was cancelled while it was built (then it is never published), or the library's error.
/// `timing` is the job's start and the time spent in the library.
fn publish(
    job: JobId,
    ctx: &Ctx,
    stats: &WorkerStats,
    timing: (Instant, Duration),
    cut: harmseg::Result<Segmentation>,
    is_cancelled: impl Fn() -> bool,
    build: impl FnOnce(Segmentation) -> Proposal,
) {
    match cut {
        Ok(s) => {
            let p = build(s);
            if is_cancelled() {
                return cancelled(job, ctx, stats);
            }
            stats.published.fetch_add(1, Ordering::SeqCst);
            let (started, library) = timing;
            ctx.send(Reply::Proposal { job, proposal: Box::new(p), started, elapsed: started.elapsed(), library })
        }
        Err(e) => ctx.send(Reply::Failed {
            job: Some(job),
            invalid_mark: matches!(e, harmseg::HarmsegError::InvalidMark(_)),
            error: e.to_string(),
        }),
    }
}

fn handle(seg: &mut Segmenter, cmd: Command, ctx: &Ctx, stats: &WorkerStats, published: &mut Option<Arc<DocumentView>>) {
    match cmd {
        Command::Prepare {
            job,
            parts,
            params,
            cancel,
        } => {
            if cancel.load(Ordering::SeqCst) {
                return cancelled(job, ctx, stats);
            }
            ctx.send(Reply::Started { job });
            let t0 = Instant::now();
            seg.params = params.params.clone();
            let rep = Reporter {
                job,
                ctx,
                last: Default::default(),
            };
            let report = |s: &str, f: f32| rep.report(s, f);
            let pr = lib::Progress {
                report: &report,
                cancel: &cancel,
            };
            let r = lib::prepare(seg, parts.as_deref(), &pr);
            if cancel.load(Ordering::SeqCst) || r.as_ref().err().is_some_and(lib::is_cancelled) {
                return cancelled(job, ctx, stats);
            }
            match r {
                Ok(()) => {
                    stats.prepares.fetch_add(1, Ordering::SeqCst);
                    stats.published.fetch_add(1, Ordering::SeqCst);
                    ctx.send(Reply::Prepared {
                        job,
                        elapsed: t0.elapsed(),
                    })
                }
                Err(e) => ctx.send(Reply::Failed {
                    job: Some(job),
                    error: format!("preparing: {e}"),
                    invalid_mark: false,
                }),
            }
        }
        Command::Propose {
            job,
            strokes,
            marks,
            params,
            cancel,
        } => {
            if cancel.load(Ordering::SeqCst) {
                return cancelled(job, ctx, stats);
            }
            ctx.send(Reply::Started { job });
            let t0 = Instant::now();
            let slow = stats.slow_solve_ms.load(Ordering::SeqCst);
            if slow > 0 {
                // Like a factorization, which does not stop midway: the flag is not watched.
                std::thread::sleep(Duration::from_millis(slow));
            }
            seg.params = params.params.clone();
            seg.boundary = params.boundary;
            let rep = Reporter {
                job,
                ctx,
                last: Default::default(),
            };
            let report = |s: &str, f: f32| rep.report(s, f);
            // Past the start a cancelled job only publishes through the test hook (which also
            // keeps the flag from the library, so the job runs to its end).
            let watch = !stats.publish_cancelled.load(Ordering::SeqCst);
            let never = AtomicBool::new(false);
            let pr = lib::Progress {
                report: &report,
                cancel: if watch { &cancel } else { &never },
            };
            let lib_strokes: Vec<Vec<usize>> = strokes.iter().map(|s| s.for_library(seg.mesh().vertices())).collect();
            let input = marks.cut_input(lib_strokes);
            let t_lib = Instant::now();
            // The preview first (the part's coarse proxy): published under the same job, then
            // replaced by the exact proposal. On a small part the preview is the exact proposal.
            let r = match lib::preview_with(seg, input.clone(), &pr) {
                Ok(p) if p.preview => {
                    let library = t_lib.elapsed();
                    if watch && cancel.load(Ordering::SeqCst) {
                        return cancelled(job, ctx, stats);
                    }
                    let p = build_proposal(seg.labels(), seg.n_parts(), strokes.clone(), marks.clone(), params.clone(), p, None);
                    stats.published.fetch_add(1, Ordering::SeqCst);
                    ctx.send(Reply::Proposal { job, proposal: Box::new(p), started: t0, elapsed: t0.elapsed(), library });
                    let held = Instant::now();
                    while held.elapsed() < Duration::from_millis(stats.slow_exact_ms.load(Ordering::SeqCst)) {
                        std::thread::sleep(Duration::from_millis(2));
                    }
                    lib::propose_with(seg, input, &pr, stats)
                }
                Ok(exact) => {
                    stats.solves.fetch_add(1, Ordering::SeqCst);
                    Ok(exact)
                }
                Err(e) if lib::is_cancelled(&e) => return cancelled(job, ctx, stats),
                // A stroke the preview cannot cut: the exact proposal says why (or cuts it).
                Err(_) => lib::propose_with(seg, input, &pr, stats),
            };
            let library = t_lib.elapsed();
            if (watch && cancel.load(Ordering::SeqCst)) || r.as_ref().err().is_some_and(lib::is_cancelled) {
                return cancelled(job, ctx, stats);
            }
            let timing = (t0, library);
            let is_cancelled = || watch && cancel.load(Ordering::SeqCst);
            publish(job, ctx, stats, timing, r, is_cancelled, |s| {
                rep.report("the proposal's lines", 1.0);
                build_proposal(seg.labels(), seg.n_parts(), strokes, marks, params, s, None)
            })
        }
        Command::Rescore {
            job,
            base,
            params,
            cancel,
        } => {
            if cancel.load(Ordering::SeqCst) {
                return cancelled(job, ctx, stats);
            }
            ctx.send(Reply::Started { job });
            let t0 = Instant::now();
            seg.params = params.params.clone();
            seg.boundary = params.boundary;
            stats.rescores.fetch_add(1, Ordering::SeqCst);
            let t_lib = Instant::now();
            let r = lib::rescore(seg, &base.seg, &params.params);
            let library = t_lib.elapsed();
            if cancel.load(Ordering::SeqCst) || r.as_ref().err().is_some_and(lib::is_cancelled) {
                return cancelled(job, ctx, stats);
            }
            let is_cancelled = || cancel.load(Ordering::SeqCst);
            publish(job, ctx, stats, (t0, library), r, is_cancelled, |s| {
                build_proposal(seg.labels(), seg.n_parts(), base.strokes.clone(), base.marks.clone(), params, s, None)
            })
        }
        Command::ChooseRow { job, base, row, cancel } => {
            if cancel.load(Ordering::SeqCst) {
                return cancelled(job, ctx, stats);
            }
            ctx.send(Reply::Started { job });
            let t0 = Instant::now();
            seg.boundary = base.params.boundary;
            let t_lib = Instant::now();
            let r = lib::choose_row(seg, &base.seg, row);
            let library = t_lib.elapsed();
            if cancel.load(Ordering::SeqCst) {
                return cancelled(job, ctx, stats);
            }
            let is_cancelled = || cancel.load(Ordering::SeqCst);
            // The same field and candidates: the base's lines.
            publish(job, ctx, stats, (t0, library), r, is_cancelled, |s| {
                let lines = Some(base.candidate_segments.clone());
                let (strokes, marks) = (base.strokes.clone(), base.marks.clone());
                build_proposal(seg.labels(), seg.n_parts(), strokes, marks, base.params.clone(), s, lines)
            })
        }
        Command::Accept { seg: s, shown } => {
            if let Err(e) = seg.accept(&s) {
                ctx.send(Reply::Failed { job: None, error: format!("the cut was not accepted: {e}"), invalid_mark: false });
            }
            publish_document(seg, ctx, published, Some(&shown));
        }
        Command::Undo => {
            if !seg.undo() {
                ctx.send(Reply::Failed { job: None, error: "there was no cut to undo".into(), invalid_mark: false });
            }
            publish_document(seg, ctx, published, None);
        }
        Command::Redo { shown } => {
            if !seg.redo() {
                ctx.send(Reply::Failed { job: None, error: "there was no cut to redo".into(), invalid_mark: false });
            }
            publish_document(seg, ctx, published, Some(&shown));
        }
        Command::SetPart { label, info } => {
            if let Err(e) = seg.set_part(label, info) {
                ctx.send(Reply::Failed { job: None, error: e.to_string(), invalid_mark: false });
            }
            publish_document(seg, ctx, published, None);
        }
    }
}

/// Sends the Segmenter's document with its display data (after an accept, undo, redo or part
/// change, also a refused one), and keeps it for the next; `shown` as in [`DocumentView::after`].
fn publish_document(seg: &Segmenter, ctx: &Ctx, published: &mut Option<Arc<DocumentView>>, shown: Option<&Arc<Vec<u32>>>) {
    let view = Arc::new(DocumentView::after(published.as_deref(), seg.mesh(), seg.document(), shown));
    *published = Some(view.clone());
    ctx.send(Reply::Document(view));
}

/// The message of a caught panic.
pub(crate) fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// The library calls of the worker, in one place. Each call that solves a field counts in
/// [`WorkerStats::solves`] (a re-score does not solve).
mod lib {
    use super::WorkerStats;
    use harmseg::{CutInput, HarmsegError, Params, Result, Segmentation, Segmenter};
    use std::sync::atomic::Ordering;

    pub use harmseg::Progress;

    pub fn is_cancelled(e: &HarmsegError) -> bool {
        matches!(e, HarmsegError::Cancelled)
    }

    pub fn prepare(seg: &mut Segmenter, parts: Option<&[usize]>, pr: &Progress) -> Result<()> {
        seg.prepare(parts, pr)
    }

    /// The cut of the strokes and side marks of `input` ([`Segmenter::propose_with`]).
    pub fn propose_with(seg: &mut Segmenter, input: CutInput, pr: &Progress, stats: &WorkerStats) -> Result<Segmentation> {
        stats.solves.fetch_add(1, Ordering::SeqCst);
        seg.propose_with(input, pr)
    }

    /// The preview of `input` (not counted as a solve: its exact proposal is).
    pub fn preview_with(seg: &mut Segmenter, input: CutInput, pr: &Progress) -> Result<Segmentation> {
        seg.preview_with(input, pr)
    }

    pub fn rescore(seg: &Segmenter, base: &Segmentation, params: &Params) -> Result<Segmentation> {
        seg.rescore(base, params)
    }

    pub fn choose_row(seg: &Segmenter, base: &Segmentation, row: Option<usize>) -> Result<Segmentation> {
        seg.choose_row(base, row)
    }
}
