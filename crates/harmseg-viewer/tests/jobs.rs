//! The background worker and the UI's jobs, without a GPU: cancelled jobs never publish, undo
//! never waits on a running solve, parameters that keep the field re-score without a solve, and
//! the work ahead (preparation) on open and after a cut.

use harmseg::{Params, Segmenter};
use harmseg_viewer::app::demo_stroke;
use harmseg::WeightKind;
use harmseg_viewer::state::{CutParams, Marks, Stroke, TicketKind};
use harmseg_viewer::worker::{Command, Reply, Worker};
use harmseg_viewer::ViewerState;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const T: Duration = Duration::from_secs(120);

fn sample_state() -> ViewerState {
    let mut s = ViewerState::default();
    s.open_sample();
    assert!(s.wait_idle(T), "the sample did not load");
    assert!(s.error.is_none(), "{:?}", s.error);
    s
}

/// The demo stroke's vertices (head to belly) on the sample.
fn demo_vertices(m: &Arc<harmseg::Mesh>) -> Vec<usize> {
    let a = m.nearest_vertex([0.0, 1.62, 0.7]);
    let b = m.nearest_vertex([0.0, 0.2, 0.75]);
    harmseg::stroke_path(m, &[a, b]).unwrap()
}

/// Replies until `pred` holds for one (which is returned with all before it).
fn replies_until(w: &Worker, pred: impl Fn(&Reply) -> bool) -> Vec<Reply> {
    let t0 = Instant::now();
    let mut out = Vec::new();
    loop {
        let r = w.rx.recv_timeout(T).expect("the worker answers");
        let done = pred(&r);
        out.push(r);
        if done {
            return out;
        }
        assert!(t0.elapsed() < T);
    }
}

#[test]
fn a_cancelled_job_never_publishes_on_the_worker() {
    let mesh = Arc::new(harmseg_viewer::sample::teddy());
    let seg = Segmenter::new(mesh.clone(), Params::default()).unwrap();
    let w = Worker::start(seg, Arc::new(|| {}));
    let strokes = vec![Stroke {
        vertices: demo_vertices(&mesh),
        points: Vec::new(),
    }];
    // Job 1 is slow and cannot stop midway; it is cancelled while it runs, job 2 supersedes it.
    w.stats.slow_solve_ms.store(400, Ordering::SeqCst);
    let c1 = Arc::new(AtomicBool::new(false));
    assert!(w.send(Command::Propose {
        job: 1,
        strokes: strokes.clone(),
        marks: Marks::default(),
        params: CutParams::default(),
        cancel: c1.clone(),
    }));
    // Wait until it has started, then cancel it.
    let first = replies_until(&w, |r| matches!(r, Reply::Started { job: 1 }));
    assert_eq!(first.len(), 1);
    c1.store(true, Ordering::SeqCst);
    w.stats.slow_solve_ms.store(0, Ordering::SeqCst);
    // Job 3 is cancelled before it starts.
    let c3 = Arc::new(AtomicBool::new(true));
    assert!(w.send(Command::Propose {
        job: 3,
        strokes: strokes.clone(),
        marks: Marks::default(),
        params: CutParams::default(),
        cancel: c3,
    }));
    assert!(w.send(Command::Propose {
        job: 2,
        strokes,
        marks: Marks::default(),
        params: CutParams::default(),
        cancel: Arc::new(AtomicBool::new(false)),
    }));
    let rs = replies_until(&w, |r| matches!(r, Reply::Proposal { job: 2, .. }));
    for r in &rs {
        if let Reply::Proposal { job, .. } = r {
            assert_eq!(*job, 2, "cancelled job {job} published its proposal");
        }
    }
    assert!(rs.iter().any(|r| matches!(r, Reply::Cancelled { job: 1 })), "job 1 reports its cancel");
    assert!(rs.iter().any(|r| matches!(r, Reply::Cancelled { job: 3 })), "job 3 reports its cancel");
    assert!(
        !rs.iter().any(|r| matches!(r, Reply::Started { job: 3 })),
        "a job cancelled before it starts does not run"
    );
    assert_eq!(w.stats.cancelled.load(Ordering::SeqCst), 2);
    assert_eq!(w.stats.published.load(Ordering::SeqCst), 1);
}

#[test]
fn a_cancelled_job_never_publishes_in_the_ui() {
    let mut s = sample_state();
    let stats = s.worker_stats().unwrap().clone();
    assert_eq!(stats.published.load(Ordering::SeqCst), 1, "the preparation");
    // The worker sends even cancelled proposals (as one that finished just before its cancel):
    // the UI alone must drop them.
    stats.publish_cancelled.store(true, Ordering::SeqCst);
    stats.slow_solve_ms.store(300, Ordering::SeqCst);
    let m = s.mesh().unwrap().clone();
    let hand = m.nearest_vertex([1.35, -0.1, 0.35]);
    let chest = m.nearest_vertex([0.25, 0.2, 0.7]);
    s.add_stroke_vertices(&harmseg::stroke_path(&m, &[hand, chest]).unwrap(), false);
    assert!(s.is_solving());
    std::thread::sleep(Duration::from_millis(50));
    // Undo cancels it at once.
    assert!(s.undo());
    assert!(!s.is_solving());
    assert!(s.pending_strokes().is_empty());
    // Its result arrives and is dropped.
    let t0 = Instant::now();
    while stats.published.load(Ordering::SeqCst) < 2 {
        assert!(t0.elapsed() < T, "the worker finished the cancelled solve");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(50));
    s.poll();
    s.frame_shown();
    assert!(s.proposal().is_none(), "the cancelled proposal was shown");
    assert_eq!(s.stale_replies, 1);
    assert!(s.latencies.is_empty());

    // A stroke superseded by another: only the second is shown.
    demo_stroke(&mut s);
    s.add_stroke_vertices(&harmseg::stroke_path(&m, &[hand, chest]).unwrap(), false);
    assert!(s.wait_idle(T));
    std::thread::sleep(Duration::from_millis(700));
    s.poll();
    assert!(s.error.is_none(), "{:?}", s.error);
    let p = s.proposal().expect("the last stroke's proposal");
    assert_eq!(p.strokes, s.pending_strokes(), "the shown proposal is the last stroke's");
    assert_eq!(p.strokes[0].vertices[0], hand);
    assert_eq!(s.latencies.len(), 1, "one proposal was shown: {:?}", s.latencies);
    // Nothing late: no reply of a cancelled job changes what is shown.
    let shown = p.seg.labels.clone();
    std::thread::sleep(Duration::from_millis(400));
    s.poll();
    assert_eq!(s.proposal().unwrap().seg.labels, shown);
}

#[test]
fn undo_while_a_solve_runs_returns_at_once() {
    let mut s = sample_state();
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    assert!(s.accept());
    assert!(s.wait_idle(T));
    let stats = s.worker_stats().unwrap().clone();
    stats.slow_solve_ms.store(3000, Ordering::SeqCst);
    // A second stroke whose solve holds the worker for 3 s.
    let m = s.mesh().unwrap().clone();
    let hand = m.nearest_vertex([1.35, -0.1, 0.35]);
    let chest = m.nearest_vertex([0.25, 0.2, 0.7]);
    s.add_stroke_vertices(&harmseg::stroke_path(&m, &[hand, chest]).unwrap(), false);
    assert!(s.is_solving());
    std::thread::sleep(Duration::from_millis(50));
    s.poll();
    // Undo the stroke, then the cut, while the worker is inside the solve.
    let t = Instant::now();
    assert!(s.undo());
    assert!(s.undo());
    let dt = t.elapsed();
    assert!(dt < Duration::from_millis(200), "undo took {dt:?}");
    let p = s.proposal().expect("its proposal is back at once");
    assert_eq!(s.display_labels(), &p.seg.labels[..], "and shown at once");
    assert_eq!(s.n_parts(), 2, "the document is the worker's: it undoes the cut after the solve");
    assert!(s.document_pending());
    // The worker catches up: a redo and a new cut on the whole mesh agree with the document.
    stats.slow_solve_ms.store(0, Ordering::SeqCst);
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    assert_eq!(s.n_parts(), 1, "the worker undid the cut and published the document");
    assert!(!s.document().can_undo);
    assert!(s.redo());
    assert_eq!(s.n_parts(), 2, "the redone cut is shown at once");
    assert!(s.wait_idle(T));
    s.add_stroke_vertices(&harmseg::stroke_path(&m, &[hand, chest]).unwrap(), false);
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    let p = s.proposal().expect("a proposal on the body");
    assert_eq!(p.part, 0);
    assert_eq!(p.new_label, 2);
}

#[test]
fn a_parameter_change_that_keeps_the_field_rescores_without_a_solve() {
    let mut s = sample_state();
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    let stats = s.worker_stats().unwrap().clone();
    assert_eq!(stats.solves.load(Ordering::SeqCst), 1);
    let before = s.proposal().unwrap().seg.clone();
    assert!(before.values.len() > 5, "{} candidates", before.values.len());

    // Fewer isolines: other candidates from the same field.
    s.params.params.n_isolines = 5;
    s.params_changed();
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    assert_eq!(stats.solves.load(Ordering::SeqCst), 1, "re-scoring solved the field");
    assert_eq!(stats.rescores.load(Ordering::SeqCst), 1);
    let p = s.proposal().unwrap();
    assert!(p.seg.values.len() <= 5, "{} candidates", p.seg.values.len());
    assert_eq!(p.seg.field, before.field, "the same field");
    assert_eq!(p.params.params.n_isolines, 5);
    assert_eq!(s.last_latency().unwrap().kind, TicketKind::Rescore);

    // Score sigma: re-scored too.
    s.params.params.score_sigma = 0.5;
    s.params_changed();
    assert!(s.wait_idle(T));
    assert_eq!(stats.solves.load(Ordering::SeqCst), 1);
    assert_eq!(stats.rescores.load(Ordering::SeqCst), 2);
    assert_eq!(s.proposal().unwrap().params.params.score_sigma, 0.5);

    // The weights change the field: solved again.
    s.params.params.kind = if s.params.params.kind == WeightKind::Uniform { WeightKind::Cotangent } else { WeightKind::Uniform };
    s.params_changed();
    assert!(s.wait_idle(T));
    assert_eq!(stats.solves.load(Ordering::SeqCst), 2);
    assert_ne!(s.proposal().unwrap().seg.field, before.field);
}

#[test]
fn the_mesh_and_both_new_parts_are_prepared_ahead() {
    let mut s = ViewerState::default();
    s.open_sample();
    // Loading, then preparing in the background, with a stage and a fraction to show.
    let t0 = Instant::now();
    let mut saw = Vec::new();
    while s.busy() {
        s.poll();
        if let Some(a) = s.activity() {
            saw.push(a);
        }
        assert!(t0.elapsed() < T);
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(s.error.is_none(), "{:?}", s.error);
    assert!(s.last_prepare.is_some(), "the mesh was prepared");
    assert!(saw.iter().any(|a| a.what.starts_with("preparing")), "{saw:?}");
    let stats = s.worker_stats().unwrap().clone();
    assert_eq!(stats.prepares.load(Ordering::SeqCst), 1);
    demo_stroke(&mut s);
    assert!(s.last_latency().is_none());
    assert!(s.wait_idle(T));
    assert!(s.last_latency().unwrap().prepared, "the first stroke found its part prepared");
    assert!(s.accept());
    assert!(s.is_preparing(), "accepting prepares both new parts");
    assert!(s.activity().unwrap().what.contains("parts 0 and 1"), "{:?}", s.activity());
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    assert_eq!(stats.prepares.load(Ordering::SeqCst), 2);
}

#[test]
fn a_row_pick_is_a_worker_job_that_newer_input_supersedes() {
    let mut s = sample_state();
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    let p = s.proposal().expect("a proposal").clone();
    let chosen = p.seg.chosen;
    let others: Vec<usize> = (0..p.seg.values.len()).filter(|&r| r != chosen).collect();
    let (a, b) = (others[0], others[others.len() - 1]);
    // The pick returns at once and shows nothing until the library's cut arrives.
    let t0 = Instant::now();
    s.select_row(a);
    assert!(t0.elapsed() < Duration::from_millis(50), "select_row waited");
    assert!(s.is_solving());
    assert_eq!(s.proposal().unwrap().row, chosen);
    // A second pick supersedes the first: only it is ever shown.
    s.select_row(b);
    assert!(s.wait_idle(T));
    std::thread::sleep(Duration::from_millis(300));
    s.poll();
    assert!(s.error.is_none(), "{:?}", s.error);
    let shown = s.proposal().unwrap();
    assert_eq!((shown.row, shown.seg.picked), (b, Some(b)));
    // The library's own cut of that row, on a Segmenter of its own (it re-rows only its own
    // proposals) with the same parameters and strokes.
    let mut lib = Segmenter::new(s.mesh().unwrap().clone(), Params::default()).unwrap();
    let own = lib.propose(&p.seg.strokes).unwrap();
    assert_eq!(own.labels, p.seg.labels);
    assert_eq!(shown.seg.labels, lib.choose_row(&own, Some(b)).unwrap().labels);
    assert_eq!(
        s.latencies.iter().filter(|l| l.kind == TicketKind::ChooseRow).count(),
        1,
        "one pick was shown: {:?}",
        s.latencies
    );
    // Back to the score's row: the proposal's own cut again, no pick recorded.
    s.select_row(chosen);
    assert!(s.wait_idle(T));
    assert_eq!(s.proposal().unwrap().seg.picked, None);
    assert_eq!(s.proposal().unwrap().seg.labels, p.seg.labels);
    // An undo while a pick runs: the pick never shows.
    s.select_row(a);
    assert!(s.undo());
    assert!(s.proposal().is_none());
    assert!(s.wait_idle(T));
    std::thread::sleep(Duration::from_millis(300));
    s.poll();
    assert!(s.proposal().is_none(), "a cancelled pick published");
}

/// A mark proposes again on the worker's job path: the UI does not wait for a slow solve, and a
/// newer mark cancels the stale proposal, which is never shown.
#[test]
fn a_newer_mark_supersedes_a_running_proposal_without_waiting() {
    use harmseg_viewer::state::Side;
    let mut s = sample_state();
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    let p = s.proposal().unwrap().clone();
    let m = s.mesh().unwrap().clone();
    let beside = |toward: [f64; 3]| {
        harmseg_viewer::sample::vertex_beside_cut(&m, &|f| p.seg.labels[f] == p.new_label, false, 3, toward).unwrap()
    };
    let (v1, v2) = (beside([0.0, 0.7, 0.8]), beside([0.0, 0.7, -0.8]));
    assert_ne!(v1, v2);
    let stats = s.worker_stats().unwrap().clone();
    let (cancelled, published, shown) =
        (stats.cancelled.load(Ordering::SeqCst), stats.published.load(Ordering::SeqCst), s.latencies.len());
    stats.slow_solve_ms.store(600, Ordering::SeqCst);
    let t = Instant::now();
    assert!(s.add_mark(Side::Inside, &[v1]));
    assert!(t.elapsed() < Duration::from_millis(300), "the UI does not wait for the solve");
    std::thread::sleep(Duration::from_millis(100));
    s.poll();
    assert!(s.is_solving());
    let t = Instant::now();
    assert!(s.add_mark(Side::Inside, &[v2]));
    assert!(t.elapsed() < Duration::from_millis(300), "nor for the running one");
    stats.slow_solve_ms.store(0, Ordering::SeqCst);
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    assert!(stats.cancelled.load(Ordering::SeqCst) > cancelled, "the first mark's job was cancelled");
    assert_eq!(stats.published.load(Ordering::SeqCst), published + 1, "only the newest proposal is published");
    assert_eq!(s.latencies.len(), shown + 1);
    assert_eq!(s.latencies.last().unwrap().kind, TicketKind::Mark);
    let q = s.proposal().unwrap();
    assert_eq!(q.seg.inside, vec![vec![v1], vec![v2]], "the shown proposal has both marks");
}

/// The sample with previews on every part (`preview_from` 0), loaded and prepared.
fn previewing_state() -> ViewerState {
    let mut s = ViewerState::default();
    s.preview_from = Some(0);
    s.open_sample();
    assert!(s.wait_idle(T), "the sample did not load");
    assert!(s.error.is_none(), "{:?}", s.error);
    s
}

/// Polls until `pred` holds (with frames shown), up to `T`.
fn poll_until(s: &mut ViewerState, what: &str, pred: impl Fn(&ViewerState) -> bool) {
    let t0 = Instant::now();
    while !pred(s) {
        assert!(t0.elapsed() < T, "{what}");
        std::thread::sleep(Duration::from_millis(2));
        s.poll();
        s.frame_shown();
    }
}

/// [`previewing_state`] with the demo stroke drawn and its preview shown, the exact proposal held
/// back 400 ms on the worker.
fn demo_preview_shown() -> (ViewerState, Arc<harmseg_viewer::worker::WorkerStats>) {
    let mut s = previewing_state();
    let stats = s.worker_stats().unwrap().clone();
    stats.slow_exact_ms.store(400, Ordering::SeqCst);
    demo_stroke(&mut s);
    poll_until(&mut s, "a preview is shown", |s| s.proposal().is_some());
    (s, stats)
}

#[test]
fn a_preview_is_shown_marked_then_replaced_by_the_exact_proposal_of_the_same_input() {
    let (mut s, stats) = demo_preview_shown();
    let preview = s.proposal().unwrap().clone();
    assert!(preview.seg.preview, "the first proposal shown is the preview");
    assert!(s.is_solving() && s.showing_preview(), "the exact proposal is still being computed");
    assert!(s.status.contains("preview"), "{}", s.status);
    assert!(s.wait_idle(T));
    let exact = s.proposal().unwrap().clone();
    assert!(!exact.seg.preview);
    assert!(!s.showing_preview());
    // The same strokes and marks; two latencies, the preview's marked.
    assert_eq!(preview.strokes, exact.strokes);
    assert_eq!(preview.marks, exact.marks);
    assert_eq!(preview.seg.strokes, exact.seg.strokes);
    assert_eq!(s.latencies.len(), 2, "{:?}", s.latencies);
    assert!(s.latencies[0].preview && !s.latencies[1].preview);
    assert!(s.latencies[0].json().contains("\"kind\": \"preview\""));
    assert!(s.latencies[1].json().contains("\"kind\": \"propose\""));
    assert_eq!(stats.solves.load(Ordering::SeqCst), 1, "a preview and its exact proposal are one solve");
    // The preview agrees with the exact cut on most faces.
    let agree = preview.seg.labels.iter().zip(&exact.seg.labels).filter(|(a, b)| a == b).count() as f64
        / exact.seg.labels.len() as f64;
    assert!(agree > 0.9, "agreement {agree}");
}

#[test]
fn accept_during_a_preview_waits_and_records_the_exact_proposal() {
    let (mut s, _) = demo_preview_shown();
    assert!(s.showing_preview());
    assert!(!s.accept(), "a preview is not accepted");
    assert!(s.accept_waits());
    assert!(s.status.contains("waiting for the exact cut"), "{}", s.status);
    assert_eq!(s.n_parts(), 1);
    // A row pick on the preview waits for the exact cut too.
    s.select_row(0);
    assert!(s.showing_preview(), "the exact job still runs");
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    assert!(!s.accept_waits());
    assert_eq!(s.n_parts(), 2, "the exact proposal was accepted on arrival");
    // What was accepted is the exact cut: the library's own exact proposal of the stroke.
    let m = s.mesh().unwrap().clone();
    let strokes = s.cuts()[0].strokes.clone();
    let mut lib = Segmenter::new(m, s.cuts()[0].params.clone()).unwrap();
    lib.boundary = s.cuts()[0].boundary;
    let exact = lib.propose(&strokes[..]).unwrap();
    assert_eq!(s.labels(), &exact.labels[..], "the accepted labels are the exact proposal's");
}

#[test]
fn new_input_during_a_preview_forgets_the_waiting_accept_and_a_stale_preview_is_never_shown() {
    let mut s = previewing_state();
    let stats = s.worker_stats().unwrap().clone();
    // The worker sends even cancelled jobs' proposals: the UI alone must drop them.
    stats.publish_cancelled.store(true, Ordering::SeqCst);
    stats.slow_exact_ms.store(400, Ordering::SeqCst);
    let m = s.mesh().unwrap().clone();
    demo_stroke(&mut s);
    poll_until(&mut s, "a preview is shown", |s| s.proposal().is_some());
    assert!(!s.accept());
    assert!(s.accept_waits());
    // A new stroke supersedes the first: the waiting accept is dropped.
    let hand = m.nearest_vertex([1.35, -0.1, 0.35]);
    let chest = m.nearest_vertex([0.25, 0.2, 0.7]);
    s.add_stroke_vertices(&harmseg::stroke_path(&m, &[hand, chest]).unwrap(), false);
    assert!(!s.accept_waits());
    assert!(s.wait_idle(T));
    std::thread::sleep(Duration::from_millis(600));
    s.poll();
    s.frame_shown();
    let p = s.proposal().expect("the newer stroke's proposal");
    assert!(!p.seg.preview, "the exact proposal of the newer input stays shown");
    assert_eq!(p.strokes, s.pending_strokes());
    assert_eq!(s.n_parts(), 1, "nothing was accepted");
    assert!(s.stale_replies >= 1, "the first job's exact proposal arrived late and was dropped");
}
