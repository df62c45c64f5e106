//! The viewer's state: [`ViewerState`], its fields and its queries (the other files of
//! `state/` implement its actions: editing, jobs, loading, saving).

use super::history::Action;
use super::mesh_data::MeshData;
use super::params::CutParams;
use super::proposal::{DocumentView, Draft, Marks, Proposal, Side, Stroke, Tool};
use super::tickets::{Activity, Job, Latency, Ticket};
use crate::bvh::{Hit, Ray};
use crate::camera::Camera;
use crate::palette;
use crate::worker::{Worker, WorkerStats};
use harmseg::{CutRecord, Document, Mesh, PartInfo};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the last change touched, for the renderer to re-upload only that.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Generations {
    pub mesh: u64,
    pub labels: u64,
    pub palette: u64,
    pub field: u64,
    pub lines: u64,
    /// The accepted labels (not the proposal's preview).
    pub accepted: u64,
}

/// Line segments for the 3D view, shared.
pub type Segments = Arc<Vec<[[f32; 3]; 2]>>;

/// The whole viewer state.
pub struct ViewerState {
    pub data: Option<MeshData>,
    /// The background worker that owns the Segmenter of the open mesh.
    pub(super) worker: Option<Worker>,
    /// The document as the worker's Segmenter last published it ([`Reply::Document`]): labels,
    /// cuts, parts and undo state. The UI keeps no copy of its own.
    pub(super) doc: Arc<DocumentView>,
    /// Document commands (accept, undo, redo, part changes) sent and not yet published back.
    pub(super) doc_in_flight: usize,
    /// The proposal just accepted (or redone), shown as the labels until the worker publishes
    /// the document with it (so the display never falls back to the labels before it).
    pub(super) accepting: Option<Arc<Proposal>>,
    /// Accept was asked for while a preview was shown: the exact proposal is accepted on arrival
    /// (new input, a discard or a failure forgets it).
    pub(super) accept_when_exact: bool,
    /// Parts of at least this many vertices preview on a coarse proxy first, for the meshes
    /// opened from now on (`None`: the library's default).
    pub preview_from: Option<usize>,
    /// Part changes sent and not yet published back, shown at once.
    pub(super) part_edits: Vec<(usize, PartInfo)>,
    /// A session save asked for while the worker still had a change to publish: written as
    /// soon as it has.
    pub(super) deferred_save: Option<PathBuf>,
    pub params: CutParams,
    /// Strokes and side marks of the pending proposal (computed or being computed).
    pub(super) pending: Draft,
    pub(super) proposal: Option<Arc<Proposal>>,
    /// The stroke being drawn.
    pub drawing: Option<Stroke>,
    /// The side mark being painted: its side and the (snapped) vertices the drag went through.
    pub painting: Option<(Side, Vec<usize>)>,
    /// What a left-drag or click on the surface does (the paint modes' keys set it).
    pub tool: Tool,
    pub(super) undo_stack: Vec<Action>,
    pub(super) redo_stack: Vec<Action>,
    pub(super) propose_job: Option<Ticket>,
    pub(super) prepare_job: Option<Ticket>,
    pub(super) load_job: Option<Job>,
    pub(super) next_job: u64,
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
    pub(super) wake: Arc<dyn Fn() + Send + Sync>,
    /// The worker's time for the last proposal.
    pub last_solve: Option<Duration>,
    /// A proposal published this frame, its latency measured once the frame is shown.
    pub(super) latency_pending: Option<(Latency, Instant, Instant)>,
    /// Every measured latency, in order.
    pub latencies: Vec<Latency>,
    /// Replies of superseded jobs that were dropped.
    pub stale_replies: usize,
    /// How long the last background preparation took.
    pub last_prepare: Option<Duration>,
    /// The accepted cuts' outline and the generations it was traced at.
    pub(super) outline_cache: std::sync::Mutex<(Option<(u64, u64, u64)>, Segments)>,
}

impl Default for ViewerState {
    fn default() -> Self {
        ViewerState::new(Arc::new(|| {}))
    }
}

impl ViewerState {
    /// `wake` is called from worker threads when they have news (the app passes
    /// `ctx.request_repaint`).
    pub fn new(wake: Arc<dyn Fn() + Send + Sync>) -> ViewerState {
        ViewerState {
            data: None,
            worker: None,
            doc: Arc::new(DocumentView {
                document: Document::empty(0),
                gpu_labels: Arc::default(),
                counts: vec![0],
                outline: Arc::default(),
            }),
            doc_in_flight: 0,
            accepting: None,
            accept_when_exact: false,
            preview_from: None,
            part_edits: Vec::new(),
            deferred_save: None,
            params: CutParams::default(),
            pending: Draft::default(),
            proposal: None,
            drawing: None,
            painting: None,
            tool: Tool::Stroke,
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
            outline_cache: Default::default(),
        }
    }

    // ---- queries -------------------------------------------------------------------------

    pub fn mesh(&self) -> Option<&Arc<Mesh>> {
        self.data.as_ref().map(|d| &d.mesh)
    }
    /// Accepted labels, one per face: the published document's, or the proposal just accepted
    /// until the worker publishes it.
    pub fn labels(&self) -> &[usize] {
        match &self.accepting {
            Some(p) => &p.seg.labels,
            None => &self.doc.document.labels,
        }
    }
    pub fn n_parts(&self) -> usize {
        match &self.accepting {
            Some(p) => p.new_label + 1,
            None => self.doc.document.n_parts,
        }
    }
    /// The accepted cuts, as the worker's Segmenter recorded them.
    pub fn cuts(&self) -> &[CutRecord] {
        &self.doc.document.cuts
    }
    /// The document the worker last published.
    pub fn document(&self) -> &Document {
        &self.doc.document
    }
    /// The accepted labels as the GPU takes them (built on the worker).
    pub fn gpu_labels(&self) -> &Arc<Vec<u32>> {
        match &self.accepting {
            Some(p) => &p.gpu_labels,
            None => &self.doc.gpu_labels,
        }
    }
    /// Whether the worker has document changes still to publish.
    pub fn document_pending(&self) -> bool {
        self.doc_in_flight > 0
    }
    /// Part `label`'s name, colour and visibility: the change just made to it, else the
    /// document's.
    pub fn part(&self, label: usize) -> Option<&PartInfo> {
        self.part_edits.iter().rev().find(|e| e.0 == label).map(|e| &e.1).or_else(|| self.doc.document.parts.get(label))
    }
    pub fn proposal(&self) -> Option<&Proposal> {
        self.proposal.as_deref()
    }
    pub fn pending_strokes(&self) -> &[Stroke] {
        &self.pending.strokes
    }
    /// The side marks of the pending proposal (mesh vertex ids).
    pub fn pending_marks(&self) -> &Marks {
        &self.pending.marks
    }
    /// The pending proposal's strokes and marks.
    pub fn draft(&self) -> &Draft {
        &self.pending
    }
    /// Labels to show: the proposal's preview if there is one.
    pub fn display_labels(&self) -> &[usize] {
        match &self.proposal {
            Some(p) => &p.seg.labels,
            None => self.labels(),
        }
    }
    /// Number of labels the display uses.
    pub fn display_label_count(&self) -> usize {
        match &self.proposal {
            Some(p) => p.new_label + 1,
            None => self.n_parts(),
        }
    }
    pub fn is_solving(&self) -> bool {
        self.propose_job.is_some()
    }
    /// Whether the shown proposal is a preview whose exact proposal is being computed.
    pub fn showing_preview(&self) -> bool {
        self.is_solving() && self.proposal.as_ref().is_some_and(|p| p.seg.preview)
    }
    /// Whether an accept waits for the exact proposal (asked for while a preview was shown).
    pub fn accept_waits(&self) -> bool {
        self.accept_when_exact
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
        self.is_solving() || self.is_loading() || self.is_preparing() || self.document_pending()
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
        !self.undo_stack.is_empty() && !self.is_loading() && self.drawing.is_none() && self.painting.is_none()
    }
    pub fn can_redo(&self) -> bool {
        !self.redo_stack.is_empty() && !self.is_loading() && self.drawing.is_none() && self.painting.is_none()
    }
    /// Part colors for the labels in display (the preview's new part included): the part's own
    /// colour when it has one (a session can carry them), else the palette's (sRGB in [0, 1]).
    pub fn part_color(&self, label: usize) -> [f32; 3] {
        match self.part(label).and_then(|p| p.color) {
            Some(c) => c.map(|x| x as f32 / 255.0),
            None => palette::part_color(label),
        }
    }
    /// [`ViewerState::part_color`] as 8-bit sRGB.
    pub fn part_color_u8(&self, label: usize) -> [u8; 3] {
        match self.part(label).and_then(|p| p.color) {
            Some(c) => c,
            None => palette::part_color_u8(label),
        }
    }
    /// Part `label`'s name (a part of a cut not yet published has the library's default name).
    pub fn part_name(&self, label: usize) -> String {
        self.part(label).map_or_else(|| PartInfo::new(label).name, |p| p.name.clone())
    }
    pub fn part_visible(&self, label: usize) -> bool {
        self.part(label).is_none_or(|p| p.visible)
    }
    /// Face counts per accepted label (counted on the worker).
    pub fn part_face_counts(&self) -> Vec<usize> {
        match &self.accepting {
            Some(p) => p.counts.clone(),
            None => self.doc.counts.clone(),
        }
    }

    /// The outline of the accepted cuts: the mesh edges between faces of different accepted
    /// labels, at least one of them in a visible part, as line segments for the 3D view (traced
    /// on the worker; filtered here once per change of the labels or of the parts' visibility,
    /// a pass over the outline, not the mesh).
    pub fn accepted_outline(&self) -> Segments {
        let key = (self.gen.accepted, self.gen.mesh, self.gen.palette);
        let Ok(mut cache) = self.outline_cache.lock() else { return Arc::default() };
        if cache.0 != Some(key) {
            let segs = self
                .doc
                .outline
                .iter()
                .filter(|(_, [a, b])| self.part_visible(*a) || self.part_visible(*b))
                .map(|(s, _)| *s)
                .collect();
            *cache = (Some(key), Arc::new(segs));
        }
        cache.1.clone()
    }

    // ---- picking -------------------------------------------------------------------------

    /// Casts a ray against the visible faces.
    pub fn pick(&self, ray: &Ray) -> Option<Hit> {
        let d = self.data.as_ref()?;
        let labels = self.display_labels();
        let all_visible = (0..self.n_parts()).all(|l| self.part_visible(l));
        if all_visible {
            d.bvh.cast(ray)
        } else {
            d.bvh
                .cast_filtered(ray, &|f| !self.part_visible(labels.get(f).copied().unwrap_or(0)))
        }
    }

}
