//! The viewer's state and logic, with no GPU and no window: the mesh, the strokes, the proposed and
//! accepted cuts, the undo history, the worker jobs, sessions and exports. The egui app
//! ([`crate::app`]) draws it and feeds it input; tests drive it directly too.

use crate::bvh::{Bvh, Hit, Ray};
use crate::camera::Camera;
use crate::palette;
use glam::Vec3;
use crate::worker::{Command, JobId, Reply, Worker, WorkerStats};
use harmseg::session::{Session, SessionCut, SessionParams, SessionPart};
use harmseg::{Boundary, Formulation, Mesh, Params, Segmentation, Segmenter, WeightKind};
pub use harmseg::{CutRecord, PartInfo};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The weight kinds the panel offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KindChoice {
    Uniform,
    Cotangent,
    Concavity,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FormulationChoice {
    LeastSquares,
    Dirichlet,
}

/// The parameters as the panel edits them. Every field of the library's [`Params`] is here, so
/// the viewer's configuration is exactly the library's: the default is `Params::default()` (the
/// best measured, docs/EVALUATION.md), [`UiParams::paper`] the paper's exact configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UiParams {
    pub kind: KindChoice,
    /// Sigma of the concavity weights (mix of the normal and curvature terms), in [0, 1].
    pub sigma: f64,
    pub formulation: FormulationChoice,
    /// The constraint weight W of the least-squares formulation.
    pub weight: f64,
    pub n_isolines: usize,
    /// Sigma of the concavity kernel of the score.
    pub score_sigma: f64,
    /// Boundary optimization of every cut (METHOD.md 8.1-8.2), with its density levels.
    pub optimize_boundary: bool,
    pub boundary_levels: usize,
    /// Never choose the first or last candidate (sessions from before it was kept: false).
    #[serde(default)]
    pub exclude_ends: bool,
    /// Constrain this fraction of each stroke's path near its ends (older sessions: 0).
    #[serde(default)]
    pub end_fraction: f64,
}

impl Default for UiParams {
    fn default() -> Self {
        UiParams::from_params(&Params::default())
    }
}

impl UiParams {
    /// The panel's settings for library parameters (boundary optimization off).
    pub fn from_params(p: &Params) -> Self {
        let (kind, sigma) = match p.kind {
            WeightKind::Uniform => (KindChoice::Uniform, 0.5),
            WeightKind::Cotangent => (KindChoice::Cotangent, 0.5),
            WeightKind::Concavity { sigma } => (KindChoice::Concavity, sigma),
        };
        let (formulation, weight) = match p.formulation {
            Formulation::LeastSquares { weight } => (FormulationChoice::LeastSquares, weight),
            Formulation::Dirichlet => (FormulationChoice::Dirichlet, 1000.0),
        };
        UiParams {
            kind,
            sigma,
            formulation,
            weight,
            n_isolines: p.n_isolines,
            score_sigma: p.score_sigma,
            optimize_boundary: false,
            boundary_levels: 1,
            exclude_ends: p.exclude_ends,
            end_fraction: p.end_fraction,
        }
    }

    /// The panel's settings for library parameters and a boundary mode (the panel offers the
    /// cut as it is and boundary optimization; an exact split shows as the cut as it is).
    pub fn from_lib(p: &Params, b: Boundary) -> Self {
        let mut u = UiParams::from_params(p);
        if let Boundary::Optimize { levels, .. } = b {
            u.optimize_boundary = true;
            u.boundary_levels = levels;
        }
        u
    }

    /// The paper's exact configuration (`Params::paper()`).
    pub fn paper() -> Self {
        UiParams::from_params(&Params::paper())
    }

    /// The library's boundary mode for these settings.
    pub fn boundary(&self) -> harmseg::Boundary {
        if self.optimize_boundary {
            harmseg::Boundary::Optimize {
                levels: self.boundary_levels,
                eta: 0.5,
                lambda: 1.0,
            }
        } else {
            harmseg::Boundary::AsCut
        }
    }

    // `..Params::default()` keeps this compiling when the library adds parameters.
    #[allow(clippy::needless_update)]
    /// Whether `other` gives the same field (weights and formulation): then only the candidates
    /// and their scores can differ, and a proposal is re-scored without a solve.
    pub fn same_field(&self, other: &UiParams) -> bool {
        let (a, b) = (self.to_params(), other.to_params());
        // end_fraction changes the constrained vertices, so the field.
        a.kind == b.kind && a.formulation == b.formulation && a.end_fraction == b.end_fraction
    }

    /// Whether `other` gives the same cut from the same field: the same isolines, scores and
    /// boundary mode.
    pub fn same_cut(&self, other: &UiParams) -> bool {
        self.same_field(other) && self.to_params() == other.to_params() && self.boundary() == other.boundary()
    }

    pub fn to_params(&self) -> Params {
        Params {
            n_isolines: self.n_isolines,
            kind: match self.kind {
                KindChoice::Uniform => WeightKind::Uniform,
                KindChoice::Cotangent => WeightKind::Cotangent,
                KindChoice::Concavity => WeightKind::Concavity { sigma: self.sigma },
            },
            formulation: match self.formulation {
                FormulationChoice::LeastSquares => Formulation::LeastSquares { weight: self.weight },
                FormulationChoice::Dirichlet => Formulation::Dirichlet,
            },
            t: None,
            score_sigma: self.score_sigma,
            exclude_ends: self.exclude_ends,
            end_fraction: self.end_fraction,
            ..Params::paper()
        }
    }
}

/// A loaded mesh with what the viewer precomputes for it.
pub struct MeshData {
    pub mesh: Arc<Mesh>,
    pub bvh: Arc<Bvh>,
    pub normals: Vec<[f32; 3]>,
    /// CSR vertex -> faces.
    vf_offsets: Vec<u32>,
    vf: Vec<u32>,
    /// File name (or "sample teddy").
    pub name: String,
    /// The file it came from (made absolute when it was read); `None` for the generated sample.
    pub path: Option<PathBuf>,
    /// SHA-256 of that file when it was read (what a saved session records).
    pub sha256: Option<String>,
    pub center: Vec3,
    pub radius: f32,
}

impl MeshData {
    pub fn new(mesh: Mesh, name: String, path: Option<PathBuf>) -> MeshData {
        MeshData::from_arc(Arc::new(mesh), name, path)
    }

    /// [`MeshData::new`] for a mesh that is already shared (a replayed session's).
    pub fn from_arc(mesh: Arc<Mesh>, name: String, path: Option<PathBuf>) -> MeshData {
        let bvh = Bvh::new(mesh.vertices(), mesh.faces());
        let normals = harmseg::vertex_normals(&mesh)
            .iter()
            .map(|n| n.map(|c| c as f32))
            .collect();
        let n = mesh.n_vertices();
        let mut vf_offsets = vec![0u32; n + 1];
        for t in mesh.faces() {
            for &v in t {
                vf_offsets[v + 1] += 1;
            }
        }
        for i in 0..n {
            vf_offsets[i + 1] += vf_offsets[i];
        }
        let mut fill = vf_offsets.clone();
        let mut vf = vec![0u32; 3 * mesh.n_faces()];
        for (f, t) in mesh.faces().iter().enumerate() {
            for &v in t {
                vf[fill[v] as usize] = f as u32;
                fill[v] += 1;
            }
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for p in mesh.vertices() {
            let p = Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let center = 0.5 * (lo + hi);
        let radius = (0.5 * (hi - lo).length()).max(1e-6);
        MeshData {
            mesh,
            bvh: Arc::new(bvh),
            normals,
            vf_offsets,
            vf,
            name,
            path,
            sha256: None,
            center,
            radius,
        }
    }

    /// Faces that use vertex `v`.
    pub fn vertex_faces(&self, v: usize) -> impl Iterator<Item = usize> + '_ {
        self.vf[self.vf_offsets[v] as usize..self.vf_offsets[v + 1] as usize]
            .iter()
            .map(|&f| f as usize)
    }

    /// The mesh vertex nearest to a hit (the face's corner with the largest weight).
    pub fn hit_vertex(&self, hit: &Hit) -> usize {
        let t = self.mesh.faces()[hit.face];
        let k = (0..3).max_by(|&a, &b| hit.bary[a].total_cmp(&hit.bary[b])).unwrap_or(0);
        t[k]
    }
}

/// One stroke: the mesh vertices it went through and the surface points it was drawn at.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stroke {
    pub vertices: Vec<usize>,
    pub points: Vec<[f32; 3]>,
}

impl Stroke {
    /// At most this many vertices of a stroke go to the library ([`Stroke::for_library`]).
    pub const MAX_LIBRARY_VERTICES: usize = 256;

    /// The vertex list handed to the library: the drawn vertices in order, consecutive
    /// duplicates removed, so the library's stroke path (shortest paths between consecutive
    /// vertices) follows the drawn path. Only a very long stroke (more than
    /// [`Stroke::MAX_LIBRARY_VERTICES`] vertices) is resampled: that many vertices at even arc
    /// length along the drawn vertices (`positions`, the mesh's vertex positions), the first and
    /// last kept.
    pub fn for_library(&self, positions: &[[f64; 3]]) -> Vec<usize> {
        let mut v: Vec<usize> = Vec::with_capacity(self.vertices.len());
        for &x in &self.vertices {
            if v.last() != Some(&x) {
                v.push(x);
            }
        }
        let max = Self::MAX_LIBRARY_VERTICES;
        if v.len() <= max {
            return v;
        }
        // Arc length at each drawn vertex (an unknown vertex adds no length; the library
        // rejects it with a message).
        let pos = |i: usize| positions.get(v[i]).copied();
        let mut s = vec![0.0f64; v.len()];
        for i in 1..v.len() {
            let d = match (pos(i - 1), pos(i)) {
                (Some(a), Some(b)) => ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt(),
                _ => 0.0,
            };
            s[i] = s[i - 1] + if d.is_finite() { d } else { 0.0 };
        }
        let total = s[v.len() - 1];
        let n = v.len();
        let mut out: Vec<usize> = Vec::with_capacity(max);
        let mut j = 0;
        for k in 0..max {
            let i = if k + 1 == max {
                n - 1
            } else if total > 0.0 {
                let t = total * k as f64 / (max - 1) as f64;
                while j + 1 < n && s[j + 1] <= t {
                    j += 1;
                }
                // The nearer of the two drawn vertices around t.
                if j + 1 < n && s[j + 1] - t < t - s[j] { j + 1 } else { j }
            } else {
                k * (n - 1) / (max - 1)
            };
            if out.last() != Some(&v[i]) {
                out.push(v[i]);
            }
        }
        out
    }
}

/// A proposed cut, previewed until it is accepted or discarded.
#[derive(Debug, Clone)]
pub struct Proposal {
    pub strokes: Vec<Stroke>,
    pub params: UiParams,
    /// Shared: the worker accepts it, the UI only reads it (no copy of its arrays per click).
    pub seg: Arc<Segmentation>,
    /// The label of the part the cut splits, and the label its start side gets.
    pub part: usize,
    pub new_label: usize,
    /// Line segments of each candidate isoline (one list per row of the table).
    pub candidate_segments: Vec<Vec<[[f32; 3]; 2]>>,
    /// The row of the table whose isoline makes the cut (`seg.chosen`: the score's choice until
    /// the user picks another, which the library cuts, [`Segmenter::choose_row`]).
    pub row: usize,
}

impl Proposal {
    /// The labels if the proposal is accepted (the library's cut of the shown row).
    pub fn labels(&self) -> &[usize] {
        &self.seg.labels
    }
}

#[derive(Debug, Clone)]
enum Action {
    /// The pending strokes changed (a stroke was drawn).
    Stroke { before: Vec<Stroke>, after: Vec<Stroke> },
    /// A proposal was discarded (Esc).
    Discard { proposal: Arc<Proposal> },
    /// A proposal was accepted: the labels before and after, so undo and redo apply at once.
    Accept {
        proposal: Arc<Proposal>,
        cut: CutRecord,
        part: PartInfo,
        before: (Arc<Vec<usize>>, usize),
        after: (Arc<Vec<usize>>, usize),
    },
}

/// Everything a worker thread sends back.
pub enum JobOutput {
    Proposal(Box<Proposal>),
    Loaded(Box<Loaded>),
}

/// A mesh (and possibly a replayed session) loaded on a worker.
pub struct Loaded {
    pub data: MeshData,
    pub segmenter: Segmenter,
    pub cuts: Vec<CutRecord>,
    pub parts: Vec<PartInfo>,
    pub params: UiParams,
    pub session_path: Option<PathBuf>,
}

enum JobMsg {
    Progress(String),
    Done(Result<JobOutput, String>),
}

struct Job {
    id: u64,
    what: String,
    progress: String,
    started: Instant,
    rx: Receiver<JobMsg>,
}

/// What a job of the background worker computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TicketKind {
    Prepare,
    Propose,
    Rescore,
    /// Another row of the candidates' table, cut by the library from the kept field.
    ChooseRow,
}

/// A job sent to the background worker, as the UI tracks it.
struct Ticket {
    id: JobId,
    kind: TicketKind,
    cancel: Arc<AtomicBool>,
    what: String,
    stage: String,
    fraction: Option<f32>,
    /// When the UI asked for it (the stroke's release for a proposal).
    issued: Instant,
    /// Whether the background preparation was done when it was asked for.
    prepared: bool,
    /// The proposal it re-scores.
    base: Option<Arc<Proposal>>,
}

impl Ticket {
    fn cancel(&self) {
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
}

impl Latency {
    /// One JSON object (milliseconds), for benchmarks that read the latency run's output.
    pub fn json(&self) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        format!(
            "{{\"kind\": \"{}\", \"total_ms\": {:.3}, \"queued_ms\": {:.3}, \"worker_ms\": {:.3}, \"library_ms\": {:.3}, \"delivery_ms\": {:.3}, \"frame_ms\": {:.3}, \"prepared\": {}}}",
            match self.kind {
                TicketKind::Prepare => "prepare",
                TicketKind::Propose => "propose",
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
            "{} -> shown proposal {:.1} ms (queued {:.1} ms, worker {:.1} ms of which library {:.1} ms, delivery {:.1} ms, showing frame {:.1} ms{})",
            match self.kind {
                TicketKind::Rescore => "parameter change",
                TicketKind::ChooseRow => "row pick",
                _ => "stroke release",
            },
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
    tx: Sender<JobMsg>,
    wake: Arc<dyn Fn() + Send + Sync>,
}

impl Progress {
    pub fn report(&self, msg: impl Into<String>) {
        let _ = self.tx.send(JobMsg::Progress(msg.into()));
        (self.wake)();
    }
}

/// What the last change touched, for the renderer to re-upload only that.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Generations {
    pub mesh: u64,
    pub labels: u64,
    pub palette: u64,
    pub field: u64,
    pub lines: u64,
}

/// The whole viewer state.
pub struct ViewerState {
    pub data: Option<MeshData>,
    /// The background worker that owns the Segmenter of the open mesh.
    worker: Option<Worker>,
    labels: Vec<usize>,
    n_parts: usize,
    pub parts: Vec<PartInfo>,
    cuts: Vec<CutRecord>,
    pub params: UiParams,
    /// Strokes of the pending proposal (computed or being computed).
    pending: Vec<Stroke>,
    proposal: Option<Arc<Proposal>>,
    /// The stroke being drawn.
    pub drawing: Option<Stroke>,
    undo_stack: Vec<Action>,
    redo_stack: Vec<Action>,
    propose_job: Option<Ticket>,
    prepare_job: Option<Ticket>,
    load_job: Option<Job>,
    next_job: u64,
    /// Unsaved accepted cuts.
    pub dirty: bool,
    /// The last error, shown until dismissed.
    pub error: Option<String>,
    /// A one-line status message.
    pub status: String,
    pub camera: Camera,
    pub gen: Generations,
    /// The session file this state was saved to or loaded from.
    pub session_path: Option<PathBuf>,
    wake: Arc<dyn Fn() + Send + Sync>,
    /// The worker's time for the last proposal.
    pub last_solve: Option<Duration>,
    /// A proposal published this frame, its latency measured once the frame is shown.
    latency_pending: Option<(Latency, Instant, Instant)>,
    /// Every measured latency, in order.
    pub latencies: Vec<Latency>,
    /// Replies of superseded jobs that were dropped.
    pub stale_replies: usize,
    /// How long the last background preparation took.
    pub last_prepare: Option<Duration>,
    /// Face counts per part and the generations they were counted at.
    counts_cache: (Option<(u64, u64, usize)>, Vec<usize>),
    /// The accepted cuts' outline and the generations it was traced at.
    outline_cache: std::sync::Mutex<(Option<(u64, u64)>, Arc<Vec<[[f32; 3]; 2]>>)>,
}

impl Default for ViewerState {
    fn default() -> Self {
        ViewerState::new(Arc::new(|| {}))
    }
}

pub(crate) fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

impl ViewerState {
    /// `wake` is called from worker threads when they have news (the app passes
    /// `ctx.request_repaint`).
    pub fn new(wake: Arc<dyn Fn() + Send + Sync>) -> ViewerState {
        ViewerState {
            data: None,
            worker: None,
            labels: Vec::new(),
            n_parts: 0,
            parts: Vec::new(),
            cuts: Vec::new(),
            params: UiParams::default(),
            pending: Vec::new(),
            proposal: None,
            drawing: None,
            undo_stack: Vec::new(),
            redo_stack: Vec::new(),
            propose_job: None,
            prepare_job: None,
            load_job: None,
            next_job: 1,
            dirty: false,
            error: None,
            status: String::new(),
            camera: Camera::default(),
            gen: Generations::default(),
            session_path: None,
            wake,
            last_solve: None,
            latency_pending: None,
            latencies: Vec::new(),
            stale_replies: 0,
            last_prepare: None,
            counts_cache: Default::default(),
            outline_cache: Default::default(),
        }
    }

    // ---- queries -------------------------------------------------------------------------

    pub fn mesh(&self) -> Option<&Arc<Mesh>> {
        self.data.as_ref().map(|d| &d.mesh)
    }
    /// Accepted labels, one per face.
    pub fn labels(&self) -> &[usize] {
        &self.labels
    }
    pub fn n_parts(&self) -> usize {
        self.n_parts
    }
    pub fn cuts(&self) -> &[CutRecord] {
        &self.cuts
    }
    pub fn proposal(&self) -> Option<&Proposal> {
        self.proposal.as_deref()
    }
    pub fn pending_strokes(&self) -> &[Stroke] {
        &self.pending
    }
    /// Labels to show: the proposal's preview if there is one.
    pub fn display_labels(&self) -> &[usize] {
        match &self.proposal {
            Some(p) => &p.seg.labels,
            None => &self.labels,
        }
    }
    /// Number of labels the display uses.
    pub fn display_label_count(&self) -> usize {
        match &self.proposal {
            Some(p) => p.new_label + 1,
            None => self.n_parts,
        }
    }
    pub fn is_solving(&self) -> bool {
        self.propose_job.is_some()
    }
    pub fn is_loading(&self) -> bool {
        self.load_job.is_some()
    }
    /// Whether the parts' factorizations are being prepared in the background.
    pub fn is_preparing(&self) -> bool {
        self.prepare_job.is_some()
    }
    /// Loading, preparing or solving.
    pub fn busy(&self) -> bool {
        self.is_solving() || self.is_loading() || self.is_preparing()
    }
    /// What runs now, for the progress bar: the load first, then the proposal, then the
    /// preparation.
    pub fn activity(&self) -> Option<Activity> {
        if let Some(j) = &self.load_job {
            return Some(Activity {
                what: j.what.clone(),
                stage: j.progress.clone(),
                fraction: None,
                elapsed: j.started.elapsed(),
            });
        }
        let t = self.propose_job.as_ref().or(self.prepare_job.as_ref())?;
        Some(Activity {
            what: t.what.clone(),
            stage: t.stage.clone(),
            fraction: t.fraction,
            elapsed: t.issued.elapsed(),
        })
    }
    /// What the worker is doing, with its progress and elapsed time.
    pub fn busy_message(&self) -> Option<String> {
        self.activity().map(|a| a.text())
    }
    /// The last measured latency from a stroke's release to its shown proposal.
    pub fn last_latency(&self) -> Option<&Latency> {
        self.latencies.last()
    }
    /// The worker's counters (solves, re-scores, cancelled jobs, ...).
    pub fn worker_stats(&self) -> Option<&Arc<WorkerStats>> {
        self.worker.as_ref().map(|w| &w.stats)
    }
    pub fn can_undo(&self) -> bool {
        !self.undo_stack.is_empty() && !self.is_loading() && self.drawing.is_none()
    }
    pub fn can_redo(&self) -> bool {
        !self.redo_stack.is_empty() && !self.is_loading() && self.drawing.is_none()
    }
    /// Part colors for the labels in display (the preview's new part included).
    pub fn part_color(&self, label: usize) -> [f32; 3] {
        palette::part_color(label)
    }
    pub fn part_visible(&self, label: usize) -> bool {
        self.parts.get(label).is_none_or(|p| p.visible)
    }
    /// Face counts per accepted label (counted once per change of the labels).
    pub fn part_face_counts(&mut self) -> Vec<usize> {
        let key = (self.gen.labels, self.gen.mesh, self.n_parts);
        let cache = &mut self.counts_cache;
        if cache.0 != Some(key) {
            let mut c = vec![0usize; self.n_parts];
            for &l in &self.labels {
                if l < c.len() {
                    c[l] += 1;
                }
            }
            *cache = (Some(key), c);
        }
        cache.1.clone()
    }

    /// The outline of the accepted cuts: the mesh edges between faces of different accepted
    /// labels, as line segments for the 3D view (display only; traced once per change of the
    /// labels).
    pub fn accepted_outline(&self) -> Arc<Vec<[[f32; 3]; 2]>> {
        let key = (self.gen.labels, self.gen.mesh);
        let Ok(mut cache) = self.outline_cache.lock() else { return Arc::default() };
        if cache.0 != Some(key) {
            let segs = match &self.data {
                Some(d) if self.n_parts > 1 => boundary_edges(&d.mesh, &self.labels),
                _ => Vec::new(),
            };
            *cache = (Some(key), Arc::new(segs));
        }
        cache.1.clone()
    }

    // ---- picking -------------------------------------------------------------------------

    /// Casts a ray against the visible faces.
    pub fn pick(&self, ray: &Ray) -> Option<Hit> {
        let d = self.data.as_ref()?;
        let labels = self.display_labels();
        let all_visible = self.parts.iter().all(|p| p.visible);
        if all_visible {
            d.bvh.cast(ray)
        } else {
            d.bvh
                .cast_filtered(ray, &|f| !self.part_visible(labels.get(f).copied().unwrap_or(0)))
        }
    }

    // ---- jobs ----------------------------------------------------------------------------

    fn spawn<F>(&mut self, what: &str, f: F) -> Job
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
                    .unwrap_or_else(|p| Err(format!("internal error: {}", panic_message(p))));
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

    fn poll_load(&mut self) {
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

    fn poll_worker(&mut self) {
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

    fn ticket_mut(&mut self, job: JobId) -> Option<&mut Ticket> {
        if self.propose_job.as_ref().is_some_and(|t| t.id == job) {
            self.propose_job.as_mut()
        } else if self.prepare_job.as_ref().is_some_and(|t| t.id == job) {
            self.prepare_job.as_mut()
        } else {
            None
        }
    }

    fn apply_reply(&mut self, r: Reply) {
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
                let lat = Latency {
                    kind: t.kind,
                    total: now - t.issued,
                    queued: started.saturating_duration_since(t.issued),
                    worker: elapsed,
                    library,
                    delivery: now.saturating_duration_since(started + elapsed),
                    frame: Duration::ZERO,
                    prepared: t.prepared,
                };
                let issued = t.issued;
                let kind = t.kind;
                self.propose_job = None;
                self.last_solve = Some(elapsed);
                self.latency_pending = Some((lat, issued, now));
                self.status = if kind == TicketKind::ChooseRow {
                    format!("isoline {} as the cut: Enter accepts, Esc discards", proposal.row + 1)
                } else {
                    format!("cut proposed in {:.0} ms: Enter accepts, Esc discards", lat.total.as_secs_f64() * 1e3)
                };
                self.set_proposal(Some(Arc::new(*proposal)));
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
            Reply::Failed { job: Some(job), error } => {
                if self.propose_job.as_ref().is_some_and(|t| t.id == job) {
                    // The stroke gave no cut: it stays in the history (undo removes it).
                    self.propose_job = None;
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
            Reply::Failed { job: None, error } => {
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

    fn set_proposal(&mut self, p: Option<Arc<Proposal>>) {
        self.proposal = p;
        self.gen.labels += 1;
        self.gen.palette += 1;
        self.gen.field += 1;
        self.gen.lines += 1;
    }

    // ---- loading -------------------------------------------------------------------------

    /// Starts loading the generated sample.
    pub fn open_sample(&mut self) {
        let params = self.params.clone();
        let job = self.spawn("generating the sample", move |pr| {
            pr.report("polygonizing");
            let mesh = crate::sample::teddy();
            pr.report("building the BVH");
            let data = MeshData::new(mesh, "sample teddy".into(), None);
            fresh(data, params)
        });
        self.load_job = Some(job);
    }

    /// Starts loading a mesh file (OBJ, OFF, PLY, STL) or a session (.json). On failure the
    /// current mesh stays and the error is shown.
    pub fn open_path(&mut self, path: &Path) {
        let path = path.to_path_buf();
        let is_session = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let params = self.params.clone();
        let name = path
            .file_name()
            .map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into());
        let job = self.spawn(&format!("opening {name}"), move |pr| {
            if is_session {
                load_session(&path, pr)
            } else {
                pr.report("reading and validating");
                let mesh = Mesh::load(&path).map_err(|e| e.to_string())?;
                let sha256 = harmseg::session::file_sha256(&path).map_err(|e| e.to_string())?;
                pr.report(format!("building the BVH ({} faces)", mesh.n_faces()));
                let abs = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
                let mut data = MeshData::new(mesh, name, Some(abs));
                data.sha256 = Some(sha256);
                fresh(data, params)
            }
        });
        self.load_job = Some(job);
    }

    /// Installs a loaded mesh, replacing the current one.
    fn install(&mut self, l: Loaded) {
        let camera = Camera::looking_at(l.data.center, l.data.radius);
        self.status = format!(
            "{}: {} vertices, {} faces",
            l.data.name,
            l.data.mesh.n_vertices(),
            l.data.mesh.n_faces()
        );
        self.labels = l.segmenter.labels().to_vec();
        self.n_parts = l.segmenter.n_parts();
        self.parts = l.parts;
        self.cuts = l.cuts;
        self.params = l.params;
        // The old worker ends after its current command (its jobs are cancelled first).
        self.cancel_propose();
        self.cancel_prepare();
        self.worker = Some(Worker::start(l.segmenter, self.wake.clone()));
        self.data = Some(l.data);
        self.session_path = l.session_path;
        self.pending.clear();
        self.drawing = None;
        self.undo_stack.clear();
        self.redo_stack.clear();
        self.dirty = false;
        self.camera = camera;
        self.gen.mesh += 1;
        self.set_proposal(None);
        // Work ahead: the first stroke finds its part factored.
        self.start_prepare(None);
    }

    // ---- background jobs -----------------------------------------------------------------

    fn ticket(&mut self, kind: TicketKind, what: &str) -> Ticket {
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
        }
    }

    fn send(&mut self, c: Command) -> bool {
        let ok = self.worker.as_ref().is_some_and(|w| w.send(c));
        if !ok && self.data.is_some() {
            self.error = Some("the background worker is gone; reopen the mesh (save the session first)".into());
        }
        ok
    }

    /// Cancels the running proposal (its result will never be shown).
    fn cancel_propose(&mut self) {
        if let Some(t) = self.propose_job.take() {
            t.cancel();
        }
    }

    fn cancel_prepare(&mut self) {
        if let Some(t) = self.prepare_job.take() {
            t.cancel();
        }
    }

    /// Starts preparing these parts (all with `None`) in the background, replacing a
    /// preparation that runs.
    fn start_prepare(&mut self, parts: Option<Vec<usize>>) {
        self.cancel_prepare();
        if self.worker.is_none() {
            return;
        }
        let what = match &parts {
            None if self.n_parts <= 1 => "preparing the mesh".to_string(),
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

    // ---- strokes and cuts ----------------------------------------------------------------

    /// Starts a stroke at a surface hit.
    pub fn begin_stroke(&mut self, hit: &Hit) {
        let Some(d) = &self.data else { return };
        let v = d.hit_vertex(hit);
        self.drawing = Some(Stroke {
            vertices: vec![v],
            points: vec![hit.point],
        });
        self.gen.lines += 1;
    }

    /// Extends the stroke being drawn.
    pub fn extend_stroke(&mut self, hit: &Hit) {
        let Some(d) = &self.data else { return };
        let v = d.hit_vertex(hit);
        if let Some(s) = &mut self.drawing {
            if s.vertices.last() != Some(&v) {
                s.vertices.push(v);
            }
            s.points.push(hit.point);
            self.gen.lines += 1;
        }
    }

    /// Ends the stroke being drawn; with `add` it joins the pending strokes (one cut constrained
    /// by several strokes), otherwise it replaces them. Starts the solve.
    pub fn end_stroke(&mut self, add: bool) {
        let Some(s) = self.drawing.take() else { return };
        self.gen.lines += 1;
        let Some(d) = &self.data else { return };
        let lib = s.for_library(d.mesh.vertices());
        if lib.len() < 2 || lib[0] == lib[lib.len() - 1] {
            self.status = "stroke too short: drag from inside one part to inside another".into();
            return;
        }
        let before = self.pending.clone();
        let mut after = if add && self.proposal.is_some() {
            before.clone()
        } else {
            Vec::new()
        };
        after.push(s);
        self.push_action(Action::Stroke {
            before,
            after: after.clone(),
        });
        self.set_pending(after);
    }

    /// A whole stroke through the given vertices (for scripted use and tests).
    pub fn add_stroke_vertices(&mut self, vertices: &[usize], add: bool) {
        let Some(d) = &self.data else { return };
        let pts = vertices
            .iter()
            .map(|&v| d.mesh.vertices()[v].map(|c| c as f32))
            .collect();
        self.drawing = Some(Stroke {
            vertices: vertices.to_vec(),
            points: pts,
        });
        self.end_stroke(add);
    }

    fn push_action(&mut self, a: Action) {
        self.undo_stack.push(a);
        self.redo_stack.clear();
    }

    /// Sets the pending strokes and (re)computes their proposal.
    fn set_pending(&mut self, strokes: Vec<Stroke>) {
        self.pending = strokes;
        self.error = None;
        if self.pending.is_empty() {
            self.cancel_propose();
            self.set_proposal(None);
            return;
        }
        self.start_propose();
    }

    /// Solves the pending strokes on the worker, superseding a proposal that runs.
    fn start_propose(&mut self) {
        self.cancel_propose();
        if self.data.is_none() || self.pending.is_empty() {
            return;
        }
        self.gen.lines += 1;
        let t = self.ticket(TicketKind::Propose, "solving the field");
        let c = Command::Propose {
            job: t.id,
            strokes: self.pending.clone(),
            params: self.params.clone(),
            cancel: t.cancel.clone(),
        };
        if self.send(c) {
            self.status = "solving the field…".into();
            self.propose_job = Some(t);
        }
    }

    /// The proposal's isolines and scores again with the current parameters, without a solve.
    fn start_rescore(&mut self, base: Arc<Proposal>) {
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

    /// After a parameter change: re-scores the proposal when the field is the same (number of
    /// isolines, score sigma), otherwise solves the pending strokes again; a changed field also
    /// prepares the parts again for the new weights.
    pub fn params_changed(&mut self) {
        // The proposal the pending strokes have (shown, or being re-scored).
        let base = match &self.propose_job {
            Some(t) if matches!(t.kind, TicketKind::Rescore | TicketKind::ChooseRow) => t.base.clone(),
            Some(_) => None,
            None => self.proposal.clone().filter(|p| p.strokes == self.pending),
        };
        let field_changed = match &base {
            Some(b) => !b.params.same_field(&self.params),
            None => true,
        };
        if let Some(b) = base.filter(|b| b.params.same_field(&self.params) && b.params.boundary() == self.params.boundary())
        {
            if b.params.same_cut(&self.params) {
                // Back to the proposal's own parameters: nothing to compute.
                self.cancel_propose();
                if self.proposal.as_ref().is_none_or(|p| !Arc::ptr_eq(p, &b)) {
                    self.set_proposal(Some(b));
                }
            } else {
                self.start_rescore(b);
            }
            return;
        }
        if !self.pending.is_empty() {
            self.start_propose();
        }
        if field_changed && self.pending.is_empty() {
            self.start_prepare(None);
        }
    }

    /// Previews another candidate isoline of the proposal as the cut: the worker asks the
    /// library for that row's cut ([`Segmenter::choose_row`], with the proposal's boundary mode),
    /// as a job that a newer pick, stroke, parameter change or undo supersedes. Ignored while the
    /// proposal itself is being computed.
    pub fn select_row(&mut self, row: usize) {
        let running = self.propose_job.as_ref().map(|t| t.kind);
        if matches!(running, Some(TicketKind::Propose | TicketKind::Rescore)) {
            self.status = "still solving: pick a row when the cut is shown".into();
            return;
        }
        // The proposal the rows belong to: the one a running pick started from, or the shown one.
        let base = match &self.propose_job {
            Some(t) => t.base.clone(),
            None => self.proposal.clone(),
        };
        let Some(base) = base else { return };
        if row >= base.seg.values.len() {
            return;
        }
        if self.proposal.as_ref().is_some_and(|p| p.row == row && p.strokes == base.strokes) {
            // Already shown: a running pick of another row is dropped.
            self.cancel_propose();
            return;
        }
        self.cancel_propose();
        let mut t = self.ticket(TicketKind::ChooseRow, &format!("cutting along isoline {}", row + 1));
        t.base = Some(base.clone());
        let c = Command::ChooseRow {
            job: t.id,
            row: (row != base.seg.best).then_some(row),
            base,
            cancel: t.cancel.clone(),
        };
        if self.send(c) {
            self.status = format!("cutting along isoline {}…", row + 1);
            self.propose_job = Some(t);
        }
    }

    /// Accepts the proposal (Enter). Returns false when there is none (or it is still solving).
    /// The labels change at once; the worker applies the cut after what it is doing, then
    /// prepares both new parts.
    pub fn accept(&mut self) -> bool {
        if self.is_solving() {
            self.status = "still solving: accept when the cut is shown".into();
            return false;
        }
        let Some(p) = self.proposal.clone() else {
            return false;
        };
        if p.seg.labels.len() != self.labels.len() {
            self.error = Some("the proposal is for another mesh".into());
            return false;
        }
        let after = Arc::new(p.seg.labels.clone());
        let n = after.iter().max().map_or(0, |m| m + 1);
        // Exactly the shown segmentation: the library records its strokes, parameters, boundary
        // mode and picked row, as the document does.
        if !self.send(Command::Accept { seg: p.seg.clone() }) {
            return false;
        }
        let before = (Arc::new(std::mem::replace(&mut self.labels, after.to_vec())), self.n_parts);
        self.n_parts = n;
        let cut = CutRecord {
            strokes: p.seg.strokes.clone(),
            params: p.seg.params().cloned().unwrap_or_else(|| p.params.to_params()),
            boundary: p.seg.boundary(),
            row: p.seg.picked,
        };
        let part = PartInfo::new(n - 1);
        self.cuts.push(cut.clone());
        self.parts.push(part.clone());
        let parts = vec![p.part, p.new_label];
        self.push_action(Action::Accept {
            proposal: p,
            cut,
            part,
            before,
            after: (after, n),
        });
        self.pending.clear();
        self.dirty = true;
        self.status = format!("cut accepted: {n} parts");
        self.set_proposal(None);
        self.start_prepare(Some(parts));
        true
    }

    /// Discards the proposal (Esc).
    pub fn discard(&mut self) -> bool {
        if let Some(p) = self.proposal.clone() {
            self.push_action(Action::Discard { proposal: p });
            self.pending.clear();
            self.cancel_propose();
            self.set_proposal(None);
            self.status = "cut discarded".into();
            true
        } else if self.propose_job.is_some() || !self.pending.is_empty() {
            let before = std::mem::take(&mut self.pending);
            self.push_action(Action::Stroke {
                before,
                after: Vec::new(),
            });
            self.cancel_propose();
            self.set_proposal(None);
            true
        } else {
            false
        }
    }

    fn restore_proposal(&mut self, p: Arc<Proposal>) {
        self.pending = p.strokes.clone();
        self.cancel_propose();
        self.set_proposal(Some(p));
    }

    /// Undoes the last stroke, discard or cut (Ctrl+Z). Never waits: the document changes at
    /// once, running work is cancelled, the worker follows.
    pub fn undo(&mut self) -> bool {
        if !self.can_undo() {
            return false;
        }
        let Some(a) = self.undo_stack.pop() else { return false };
        match &a {
            Action::Stroke { before, .. } => {
                let before = before.clone();
                self.set_pending(before);
            }
            Action::Discard { proposal } => self.restore_proposal(proposal.clone()),
            Action::Accept { proposal, before, .. } => {
                if !self.send(Command::Undo) {
                    self.undo_stack.push(a);
                    return false;
                }
                let proposal = proposal.clone();
                self.labels = before.0.to_vec();
                self.n_parts = before.1;
                self.gen.labels += 1;
                self.cuts.pop();
                self.parts.pop();
                self.dirty = true;
                self.restore_proposal(proposal.clone());
                self.start_prepare(Some(vec![proposal.part]));
            }
        }
        self.redo_stack.push(a);
        self.status = format!("undone: {} parts", self.n_parts);
        true
    }

    /// Redoes the last undone action (Ctrl+Shift+Z).
    pub fn redo(&mut self) -> bool {
        if !self.can_redo() {
            return false;
        }
        let Some(a) = self.redo_stack.pop() else { return false };
        match &a {
            Action::Stroke { after, .. } => {
                let after = after.clone();
                self.set_pending(after);
            }
            Action::Discard { .. } => {
                self.pending.clear();
                self.cancel_propose();
                self.set_proposal(None);
            }
            Action::Accept {
                proposal,
                cut,
                part,
                after,
                ..
            } => {
                if !self.send(Command::Redo) {
                    self.redo_stack.push(a);
                    return false;
                }
                let (cut, part) = (cut.clone(), part.clone());
                let parts = vec![proposal.part, proposal.new_label];
                self.labels = after.0.to_vec();
                self.n_parts = after.1;
                self.gen.labels += 1;
                self.cuts.push(cut);
                self.parts.push(part);
                self.pending.clear();
                self.cancel_propose();
                self.dirty = true;
                self.set_proposal(None);
                self.start_prepare(Some(parts));
            }
        }
        self.undo_stack.push(a);
        self.status = format!("redone: {} parts", self.n_parts);
        true
    }

    pub fn set_part_visible(&mut self, label: usize, visible: bool) {
        if let Some(p) = self.parts.get_mut(label) {
            p.visible = visible;
            self.gen.palette += 1;
        }
    }

    // ---- saving --------------------------------------------------------------------------

    /// Writes the accepted labels as a `.seg` file: one label per triangle of the mesh's file
    /// (the library maps the repaired mesh's labels back, `harmseg::export::file_labels`).
    pub fn export_seg(&mut self, path: &Path) -> Result<(), String> {
        let d = self.data.as_ref().ok_or("no mesh")?;
        let labels = harmseg::export::file_labels(&d.mesh, &self.labels).map_err(|e| e.to_string())?;
        harmseg::io::write_seg(path, &labels).map_err(|e| e.to_string())?;
        self.dirty = false;
        self.status = format!("labels written to {}", path.display());
        Ok(())
    }

    /// Writes the parts: a `.ply` with one color per face, or (any other extension, e.g.
    /// `.obj`) one mesh file per part named `<stem>_<label>_<name>.<ext>`. Both are the file's
    /// own triangles (`harmseg::export`), so they address the file as its labels do.
    pub fn export_parts(&mut self, path: &Path) -> Result<Vec<PathBuf>, String> {
        let d = self.data.as_ref().ok_or("no mesh")?;
        let m = &d.mesh;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        let labels = harmseg::export::file_labels(m, &self.labels).map_err(|e| e.to_string())?;
        if ext == "ply" {
            let colors: Vec<[u8; 3]> = labels.iter().map(|&l| palette::part_color_u8(l)).collect();
            harmseg::io::write_ply_with_face_colors(path, m.file_vertices(), m.file_faces(), &colors)
                .map_err(|e| e.to_string())?;
            self.status = format!("parts written to {}", path.display());
            return Ok(vec![path.to_path_buf()]);
        }
        let stem = path
            .file_stem()
            .map_or("part".into(), |s| s.to_string_lossy().to_string());
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut out = Vec::new();
        for label in 0..self.n_parts {
            let (verts, faces) = harmseg::export::part_mesh(m, &labels, label);
            let name: String = self.parts.get(label).map_or(String::new(), |p| {
                p.name
                    .chars()
                    .map(|c| if c.is_alphanumeric() || c == '-' { c } else { '_' })
                    .collect()
            });
            let file = dir.join(format!(
                "{stem}_{label}_{name}.{}",
                if ext.is_empty() { "obj" } else { &ext }
            ));
            harmseg::io::write_mesh(&file, &verts, &faces).map_err(|e| e.to_string())?;
            out.push(file);
        }
        self.status = format!("{} parts written next to {}", out.len(), path.display());
        Ok(out)
    }

    /// The document as the library's session (docs/SESSION.md): the mesh file (`None` for the
    /// generated sample, which then replays on the sample) with the hash taken when it was read,
    /// the parameters for the next stroke, every accepted cut with its strokes (file vertex
    /// ids), parameters, boundary mode and picked row, the parts' names, colours and visibility,
    /// and the labels (file triangles).
    pub fn session(&self) -> Result<Session, String> {
        let d = self.data.as_ref().ok_or("no mesh is open")?;
        let m = &d.mesh;
        let (params, boundary) = (self.params.to_params(), self.params.boundary());
        // A fresh Segmenter only gives the session its header (no solve, no file read).
        let header = Segmenter::new(m.clone(), params.clone()).map_err(|e| e.to_string())?;
        let mut s = Session::from_segmenter(None, &header).map_err(|e| e.to_string())?;
        s.mesh.path = d.path.as_ref().map(|p| p.to_string_lossy().into_owned());
        s.mesh.sha256 = d.sha256.clone();
        s.params = SessionParams::new(&params, boundary);
        s.cuts = self
            .cuts
            .iter()
            .map(|c| SessionCut {
                strokes: c.strokes.iter().map(|st| st.iter().map(|&v| m.vertex_to_file(v)).collect()).collect(),
                params: Some(SessionParams::new(&c.params, c.boundary)),
                row: c.row,
            })
            .collect();
        s.parts = self.parts.iter().map(SessionPart::from).collect();
        s.labels = m.labels_to_file(&self.labels);
        Ok(s)
    }

    /// Saves the session (the library writes it atomically, the mesh path relative to `path`).
    pub fn save_session(&mut self, path: &Path) -> Result<(), String> {
        self.session()?.save(path).map_err(|e| e.to_string())?;
        self.dirty = false;
        self.session_path = Some(path.to_path_buf());
        self.status = format!("session saved to {}", path.display());
        Ok(())
    }
}

/// A fresh state for a loaded mesh.
fn fresh(data: MeshData, params: UiParams) -> Result<JobOutput, String> {
    let mut segmenter = Segmenter::new(data.mesh.clone(), params.to_params()).map_err(|e| e.to_string())?;
    segmenter.boundary = params.boundary();
    Ok(JobOutput::Loaded(Box::new(Loaded {
        data,
        cuts: Vec::new(),
        parts: segmenter.parts().to_vec(),
        segmenter,
        params,
        session_path: None,
    })))
}

/// Loads a session with the library ([`Session::load`] reads version 2 and both version 1
/// variants, the viewer's old files included) and replays its cuts through the library (on the
/// loading thread): on its mesh file, or on the generated sample for a session without one.
fn load_session(path: &Path, pr: &Progress) -> Result<JobOutput, String> {
    pr.report("reading the session");
    let s = Session::load(path).map_err(|e| e.to_string())?;
    let never = AtomicBool::new(false);
    let report = |stage: &str, f: f32| pr.report(format!("{stage} {:.0}%", 100.0 * f.clamp(0.0, 1.0)));
    let lp = harmseg::Progress { report: &report, cancel: &never };
    let (segmenter, name, mesh_path, sha256) = match s.mesh_path() {
        None => {
            pr.report("generating the sample");
            let mesh = Arc::new(crate::sample::teddy());
            let seg = s.replay_on_with(mesh, &lp).map_err(|e| e.to_string())?;
            (seg, "sample teddy".to_string(), None, None)
        }
        Some(mp) => {
            let seg = s.replay_with(&lp).map_err(|e| e.to_string())?;
            let sha = match &s.mesh.sha256 {
                Some(h) => h.clone(),
                None => harmseg::session::file_sha256(&mp).map_err(|e| e.to_string())?,
            };
            let name = mp.file_name().map_or_else(|| mp.display().to_string(), |n| n.to_string_lossy().into());
            let abs = std::fs::canonicalize(&mp).unwrap_or(mp);
            (seg, name, Some(abs), Some(sha))
        }
    };
    pr.report("building the BVH");
    let mut data = MeshData::from_arc(segmenter.mesh().clone(), name, mesh_path);
    data.sha256 = sha256;
    Ok(JobOutput::Loaded(Box::new(Loaded {
        data,
        cuts: segmenter.cuts().to_vec(),
        parts: segmenter.parts().to_vec(),
        params: UiParams::from_lib(&segmenter.params, segmenter.boundary),
        segmenter,
        session_path: Some(path.to_path_buf()),
    })))
}

/// The edges between faces of different labels, as f32 segments.
pub fn boundary_edges(mesh: &Mesh, labels: &[usize]) -> Vec<[[f32; 3]; 2]> {
    let (faces, v) = (mesh.faces(), mesh.vertices());
    let p = |i: usize| v[i].map(|c| c as f32);
    let mut out = Vec::new();
    if labels.len() != faces.len() {
        return out;
    }
    for (f, t) in faces.iter().enumerate() {
        for g in mesh.face_neighbours(f) {
            if g <= f || labels[g] == labels[f] {
                continue;
            }
            let shared: Vec<usize> = t.iter().copied().filter(|x| faces[g].contains(x)).collect();
            if let [a, b] = shared[..] {
                out.push([p(a), p(b)]);
            }
        }
    }
    out
}

/// The library's candidate level sets ([`Segmentation::candidate_segments`]) as f32 segments
/// for drawing (none when the segmentation carries no field).
pub(crate) fn candidate_lines(seg: &Segmentation) -> Vec<Vec<[[f32; 3]; 2]>> {
    match seg.candidate_segments() {
        Ok(rows) => rows
            .iter()
            .map(|row| row.iter().map(|s| s.map(|p| p.map(|c| c as f32))).collect())
            .collect(),
        Err(_) => vec![Vec::new(); seg.values.len()],
    }
}

/// Builds the proposal from the library's segmentation: the part it cut, and the candidates'
/// lines (`lines`: already known for the same field and candidates, e.g. another row's cut;
/// otherwise asked of the library).
pub(crate) fn build_proposal(
    labels: &[usize],
    n_parts: usize,
    strokes: Vec<Stroke>,
    params: UiParams,
    seg: Segmentation,
    lines: Option<Vec<Vec<[[f32; 3]; 2]>>>,
) -> Proposal {
    // The cut part: the old label of the faces the cut relabels.
    let part = seg
        .labels
        .iter()
        .zip(labels)
        .find(|(n, o)| n != o)
        .map_or(0, |(_, &o)| o);
    let candidate_segments = lines.unwrap_or_else(|| candidate_lines(&seg));
    Proposal {
        strokes,
        params,
        row: seg.chosen,
        seg: Arc::new(seg),
        part,
        new_label: n_parts,
        candidate_segments,
    }
}
