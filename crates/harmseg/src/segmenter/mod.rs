//! Successive cuts on one mesh (METHOD.md 7): the Segmenter, its parts as cached submeshes with
//! their solvers, proposals, accept, undo and redo.

mod cache;

pub use self::cache::default_budget;
use self::cache::{CacheKey, LruCache, WeightKey};
use crate::mesh::{Mesh, PartKey, Region};
use crate::cut::{BinaryCut, Boundary, CutContext, CutInput, FaceGraph, Params, Segmentation, Sides, binary_cut, cut_from_field, field_constraints, stroke_paths};
use crate::error::{HarmsegError, Result};
use crate::field::{FieldSolve, FieldSolver, Formulation, OneRingSolver, ProxySolver, SolveMethod, SymbolicSystem, WeightKind, validate_strokes};
use crate::progress::Progress;
use std::sync::Arc;

/// Everything the Segmenter caches, as one budget (see [`cache`]).
#[derive(Clone)]
enum Cached {
    Region(Arc<Region>),
    Symbolic(Arc<SymbolicSystem>),
    Solver(Arc<FieldSolver>),
    /// `None`: the one-ring matrix of this part is not positive definite, so
    /// [`SolveMethod::Auto`] takes the two-ring solver (remembered, not retried every stroke).
    OneRing(Option<Arc<OneRingSolver>>),
    FaceGraph(Arc<FaceGraph>),
    /// `None`: no proxy could be built for this part, so its previews are exact proposals.
    Proxy(Option<Arc<ProxySolver>>),
}

/// The last proposal's cut before its boundary mode, by what it depends on: a proposal that only
/// changes the side marks (which do not enter the field unless [`Params::marks_in_field`]) reuses
/// its field and candidates' table.
struct LastCut {
    region: Arc<Region>,
    strokes: Vec<Vec<usize>>,
    params: Params,
    /// The marks (submesh ids, inside and outside) when they entered the field.
    marks: Option<[Vec<Vec<usize>>; 2]>,
    cut: BinaryCut,
}

/// The last strokes' paths along the edges, on their region (submesh ids).
struct LastPaths {
    region: Arc<Region>,
    strokes: Vec<Vec<usize>>,
    paths: Arc<[Vec<usize>]>,
}

/// Every part's edge-connected pieces (see [`Segmenter::piece_index`]).
struct PieceIndex {
    of_face: Vec<u32>,
    keys: Vec<PartKey>,
}

/// One accepted cut, as a session stores it: its strokes and side marks (vertex ids of the
/// Segmenter's mesh),
/// the parameters and boundary mode it was made with, and the candidate row the user picked
/// instead of the score's choice, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct CutRecord {
    pub strokes: Vec<Vec<usize>>,
    /// The cut's side marks ([`crate::CutInput`]), vertex ids of the Segmenter's mesh.
    pub inside: Vec<Vec<usize>>,
    pub outside: Vec<Vec<usize>>,
    pub params: Params,
    pub boundary: Boundary,
    pub row: Option<usize>,
}

/// A part's name, colour (`None`: the viewer's palette) and visibility, kept with the labels so
/// a session from any client carries them.
#[derive(Debug, Clone, PartialEq)]
pub struct PartInfo {
    pub name: String,
    pub color: Option<[u8; 3]>,
    pub visible: bool,
}

impl PartInfo {
    /// `part <label>`, the palette's colour, visible.
    pub fn new(label: usize) -> Self {
        PartInfo { name: format!("part {label}"), color: None, visible: true }
    }
}

/// The labels before a cut, and what the cut added (for redo).
#[derive(Debug, Clone)]
struct Snapshot {
    labels: Arc<Vec<usize>>,
    n_parts: usize,
}

/// Successive cuts on one mesh (METHOD.md 7): each stroke cuts the part that holds it, the field
/// computed on that part alone. Each part's numeric factor is kept (in a cache with a byte budget,
/// [`Segmenter::set_cache_budget`]), so every stroke after the first on a part, or after an undo,
/// is a low-rank update of it (METHOD.md 4, `field/solver.rs`); [`Segmenter::prepare`] builds it ahead
/// of the first stroke. `Segmenter` is `Send`: a viewer may keep it on a worker thread.
pub struct Segmenter {
    mesh: Arc<Mesh>,
    pub params: Params,
    /// Applied to every proposed cut (default [`Boundary::default`], the snapping cut; set
    /// [`Boundary::AsCut`] for the paper's isoline).
    pub boundary: Boundary,
    /// Shared with every proposal's context and every published [`Document`]: replaced, never
    /// written in place.
    labels: Arc<Vec<usize>>,
    n_parts: usize,
    /// Each accepted cut, in order, and one entry per part.
    cuts: Vec<CutRecord>,
    parts: Vec<PartInfo>,
    undo_stack: Vec<Snapshot>,
    redo_stack: Vec<(Snapshot, CutRecord, PartInfo)>,
    cache: LruCache<CacheKey, Cached>,
    solve_method: SolveMethod,
    /// [`SolveMethod::Auto`]'s threshold (default [`crate::field::ONE_RING_FROM`]).
    one_ring_from: usize,
    /// The route the last solver lookup took (the last proposal's or `prepare`'s).
    last_route: Option<SolveMethod>,
    last_cut: Option<LastCut>,
    /// Face -> piece of its part for the current labels, with each piece's key (`None` after
    /// the labels change: rebuilt on the next proposal).
    pieces: Option<Arc<PieceIndex>>,
    /// The last strokes' paths on their region ([`Segmenter::paths`]).
    last_paths: Option<LastPaths>,
    /// Parts with at least this many vertices get a coarse proxy for previews, of about
    /// `proxy_vertices` vertices ([`Segmenter::set_preview`]).
    preview_from: usize,
    proxy_vertices: usize,
    /// Unique per Segmenter (never 0, which marks [`crate::segment`]'s cuts): its proposals carry
    /// it, and it accepts, re-scores and re-rows only its own.
    id: u64,
}

/// A snapshot of a [`Segmenter`]'s document ([`Segmenter::document`]): what every client shows
/// and what a session saves.
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    /// One label per face of the (repaired) mesh, 0-based and contiguous.
    pub labels: Arc<Vec<usize>>,
    pub n_parts: usize,
    /// Every accepted cut, in order.
    pub cuts: Vec<CutRecord>,
    /// One entry per part (label).
    pub parts: Vec<PartInfo>,
    /// Whether the Segmenter has a cut to undo / to redo.
    pub can_undo: bool,
    pub can_redo: bool,
}

impl Document {
    /// The document of a mesh of `n_faces` faces with no cut: one part, every label 0.
    pub fn empty(n_faces: usize) -> Self {
        Document {
            labels: Arc::new(vec![0; n_faces]),
            n_parts: 1,
            cuts: Vec::new(),
            parts: vec![PartInfo::new(0)],
            can_undo: false,
            can_redo: false,
        }
    }
}

/// The next [`Segmenter`] id.
static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl Segmenter {
    pub fn new(mesh: Arc<Mesh>, params: Params) -> Result<Self> {
        params.validate()?;
        let m = mesh.n_faces();
        Ok(Segmenter {
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            mesh,
            params,
            boundary: Boundary::default(),
            labels: Arc::new(vec![0; m]),
            n_parts: 1,
            cuts: Vec::new(),
            parts: vec![PartInfo::new(0)],
            undo_stack: Vec::new(),
            redo_stack: Vec::new(),
            cache: LruCache::new(default_budget()),
            solve_method: SolveMethod::default(),
            one_ring_from: crate::field::ONE_RING_FROM,
            last_route: None,
            last_cut: None,
            last_paths: None,
            pieces: None,
            preview_from: crate::field::proxy::PREVIEW_FROM,
            proxy_vertices: crate::field::proxy::PROXY_VERTICES,
        })
    }

    /// Refuses a cut this Segmenter did not propose: another Segmenter's (even on the same mesh:
    /// its labels assume another history), or a `segment` cut of another mesh (one of this mesh
    /// is a fresh Segmenter's first cut, checked by the base labels).
    fn check_owner(&self, seg: &Segmentation) -> Result<()> {
        match seg.ctx.as_deref() {
            Some(c) if c.owner == self.id => Ok(()),
            Some(c) if c.owner == 0 && Arc::ptr_eq(&c.mesh, &self.mesh) => Ok(()),
            Some(c) if c.owner == 0 => Err(HarmsegError::InvalidParameter(
                "the segmentation was made by segment() on another mesh than this Segmenter's".into(),
            )),
            Some(_) => Err(HarmsegError::InvalidParameter(
                "the segmentation was proposed by another Segmenter: propose it with this one".into(),
            )),
            None => Err(HarmsegError::InvalidParameter("the segmentation has no cut context to accept".into())),
        }
    }

    /// The paper's exact configuration: [`Params::paper`] with [`Boundary::AsCut`] (the isoline
    /// cut, METHOD.md 7), where [`Segmenter::new`] takes [`Boundary::default`].
    pub fn paper(mesh: Arc<Mesh>) -> Result<Self> {
        let mut s = Segmenter::new(mesh, Params::paper())?;
        s.boundary = Boundary::AsCut;
        Ok(s)
    }

    /// The cache's byte budget (default: a quarter of the machine's memory); least recently used
    /// parts are evicted beyond it.
    pub fn set_cache_budget(&mut self, bytes: usize) {
        self.cache.set_budget(bytes);
    }
    pub fn cache_budget(&self) -> usize {
        self.cache.budget()
    }
    /// Bytes the cache holds now (submeshes, symbolic analyses, factors).
    pub fn cache_bytes(&self) -> usize {
        self.cache.bytes()
    }
    /// Entries the cache holds now.
    pub fn cache_len(&self) -> usize {
        self.cache.len()
    }
    /// How strokes are solved: [`SolveMethod::Auto`] (default: the one-ring route on large parts
    /// where it applies, else the two-ring update), `Update`, `OneRing`, or `Fresh` (the exact
    /// direct path, refactoring every stroke). Changing it empties the cache.
    pub fn set_solve_method(&mut self, method: SolveMethod) {
        if method != self.solve_method {
            self.solve_method = method;
            self.cache.clear();
            self.last_cut = None;
        }
    }
    pub fn solve_method(&self) -> SolveMethod {
        self.solve_method
    }
    /// Parts of at least this many vertices take the one-ring route under [`SolveMethod::Auto`]
    /// where it applies (default [`crate::field::ONE_RING_FROM`]). Changing it empties the cache.
    pub fn set_one_ring_from(&mut self, n_vertices: usize) {
        if n_vertices != self.one_ring_from {
            self.one_ring_from = n_vertices;
            self.cache.clear();
            self.last_cut = None;
        }
    }
    pub fn one_ring_from(&self) -> usize {
        self.one_ring_from
    }
    /// Which parts get previews from a coarse proxy: those with at least `from` vertices, with a
    /// proxy of about `vertices` vertices (defaults [`crate::field::proxy::PREVIEW_FROM`] and
    /// [`crate::field::proxy::PROXY_VERTICES`]). A smaller part's preview is its exact proposal.
    pub fn set_preview(&mut self, from: usize, vertices: usize) {
        self.preview_from = from;
        self.proxy_vertices = vertices.max(4);
    }
    /// `(from, vertices)` of [`Segmenter::set_preview`].
    pub fn preview_sizes(&self) -> (usize, usize) {
        (self.preview_from, self.proxy_vertices)
    }

    /// The route the last proposal's field took (or the last part [`Segmenter::prepare`] built):
    /// `Update`, `OneRing` or `Fresh`, never `Auto`; `None` before any.
    pub fn last_route(&self) -> Option<SolveMethod> {
        self.last_route
    }

    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }
    /// Current labels, one per face, 0-based and contiguous.
    pub fn labels(&self) -> &[usize] {
        &self.labels
    }
    pub fn n_parts(&self) -> usize {
        self.n_parts
    }
    /// Every accepted cut, in order (what a session file stores).
    pub fn cuts(&self) -> &[CutRecord] {
        &self.cuts
    }
    /// One entry per part (label): its name, colour and visibility.
    pub fn parts(&self) -> &[PartInfo] {
        &self.parts
    }
    /// Renames, recolours or hides part `label`.
    pub fn set_part(&mut self, label: usize, info: PartInfo) -> Result<()> {
        let n = self.parts.len();
        let slot = self.parts.get_mut(label).ok_or_else(|| {
            HarmsegError::InvalidParameter(format!("part {label} does not exist (the mesh has {n} parts)"))
        })?;
        *slot = info;
        Ok(())
    }
    /// The document as clients show it: a snapshot of the labels, cuts, parts and undo state.
    /// A client that runs the Segmenter on a worker thread (the viewer, Blender) publishes one
    /// after every change and keeps no copy of its own; [`crate::session::Session::of_document`]
    /// saves one.
    pub fn document(&self) -> Document {
        Document {
            labels: self.labels.clone(),
            n_parts: self.n_parts,
            cuts: self.cuts.clone(),
            parts: self.parts.clone(),
            can_undo: self.can_undo(),
            can_redo: self.can_redo(),
        }
    }
    /// Whether there is a cut to undo / to redo.
    pub fn can_undo(&self) -> bool {
        !self.undo_stack.is_empty()
    }
    pub fn can_redo(&self) -> bool {
        !self.redo_stack.is_empty()
    }

    fn region_of(&mut self, key: PartKey) -> Result<Arc<Region>> {
        if let Some(Cached::Region(r)) = self.cache.get(&CacheKey::Region(key.clone())) {
            return Ok(r);
        }
        let full = &self.mesh;
        let (mesh, to_full, from_full) = if key.faces().len() == full.n_faces() {
            (full.clone(), (0..full.n_vertices()).collect(), None)
        } else {
            let (m, map) = full.submesh(key.faces())?;
            let mut pairs: Vec<(usize, usize)> = map.iter().enumerate().map(|(s, &v)| (v, s)).collect();
            pairs.sort_unstable();
            (Arc::new(m), map, Some(pairs))
        };
        let r = Arc::new(Region { key: key.clone(), mesh, to_full, from_full });
        let bytes = r.bytes(&self.mesh);
        self.cache.insert(CacheKey::Region(key), Cached::Region(r.clone()), bytes);
        Ok(r)
    }

    /// Whether the snapping cut will need the face graph of `key` and the cache has none.
    fn needs_face_graph(&mut self, key: &CacheKey) -> bool {
        matches!(self.boundary, Boundary::Snap(_)) && !matches!(self.cache.get(key), Some(Cached::FaceGraph(_)))
    }

    fn store_face_graph(&mut self, key: CacheKey, graph: Option<Arc<FaceGraph>>) {
        if let Some(g) = graph {
            let bytes = g.bytes();
            self.cache.insert(key, Cached::FaceGraph(g), bytes);
        }
    }

    /// The part's face graph for the snapping cut, kept in the cache.
    fn face_graph(&mut self, region: &Region) -> Arc<FaceGraph> {
        let key = CacheKey::FaceGraph(region.key.clone());
        if let Some(Cached::FaceGraph(g)) = self.cache.get(&key) {
            return g;
        }
        let g = Arc::new(FaceGraph::new(&region.mesh));
        self.store_face_graph(key, Some(g.clone()));
        g
    }

    /// The region's solver for the current parameters and solve method (the route of
    /// [`SolveMethod::route`]), built (with the two-ring symbolic analysis shared across weight
    /// kinds) and factored if needed.
    fn solver(&mut self, region: &Region, progress: &Progress) -> Result<Arc<dyn FieldSolve>> {
        let (kind, formulation) = (self.params.kind, self.params.formulation);
        let route = self.solve_method.route_from(region.mesh.n_vertices(), kind, formulation, self.one_ring_from)?;
        if route == SolveMethod::OneRing {
            let okey = CacheKey::OneRing(region.key.clone(), WeightKey::from(kind));
            let cached = match self.cache.get(&okey) {
                Some(Cached::OneRing(s)) => Some(s),
                _ => None,
            };
            let built = match cached {
                Some(s) => s,
                None => {
                    let gkey = CacheKey::FaceGraph(region.key.clone());
                    let graph = self.needs_face_graph(&gkey);
                    let (built, face_graph) = one_ring_with_graph(&region.mesh, kind, progress, graph);
                    self.store_face_graph(gkey, face_graph);
                    self.store_one_ring(okey, built)?
                }
            };
            // (A cached `None` comes from `Auto` only: `OneRing` returned the error above, and
            // changing the method empties the cache.)
            if let Some(s) = built {
                self.last_route = Some(SolveMethod::OneRing);
                return Ok(s);
            }
        }
        // Auto on a part whose one-ring matrix failed: the two-ring update.
        let route = if route == SolveMethod::OneRing { SolveMethod::Update } else { route };
        let skey = CacheKey::Solver(region.key.clone(), WeightKey::from(kind), formulation.kind());
        let solver = match self.cache.get(&skey) {
            Some(Cached::Solver(s)) => s,
            _ => {
                let ykey = CacheKey::Symbolic(region.key.clone(), formulation.kind());
                let sym = match self.cache.get(&ykey) {
                    Some(Cached::Symbolic(s)) => Some(s),
                    _ => None,
                };
                let mut s = FieldSolver::with_symbolic(&region.mesh, kind, formulation, sym.as_ref(), progress)?;
                s.set_method(route);
                if sym.is_none() {
                    let y = s.symbolic().clone();
                    let b = y.bytes();
                    self.cache.insert(ykey, Cached::Symbolic(y), b);
                }
                let s = Arc::new(s);
                self.cache.insert(skey.clone(), Cached::Solver(s.clone()), s.bytes() + s.factor_bytes());
                s
            }
        };
        if route == SolveMethod::Update && !solver.is_factored() {
            solver.factorize(progress)?;
            self.cache.resize(&skey, solver.bytes());
        }
        self.last_route = Some(route);
        Ok(solver)
    }

    /// The region's coarse proxy and its factor for previews (`None` for a part under
    /// `preview_from` vertices, or one the clustering could not serve), built if needed.
    fn proxy(&mut self, region: &Region, progress: &Progress) -> Result<Option<Arc<ProxySolver>>> {
        if region.mesh.n_vertices() < self.preview_from {
            return Ok(None);
        }
        let key = self.proxy_key(region);
        if let Some(Cached::Proxy(p)) = self.cache.get(&key) {
            return Ok(p);
        }
        let built = build_proxy(&region.mesh, self.proxy_vertices, self.params.kind, self.params.formulation, progress)?;
        Ok(self.store_proxy(key, built))
    }

    fn proxy_key(&self, region: &Region) -> CacheKey {
        CacheKey::Proxy(region.key.clone(), WeightKey::from(self.params.kind), self.params.formulation.kind(), self.proxy_vertices)
    }

    fn store_proxy(&mut self, key: CacheKey, built: Option<Arc<ProxySolver>>) -> Option<Arc<ProxySolver>> {
        let bytes = built.as_ref().map_or(64, |p| p.bytes());
        self.cache.insert(key, Cached::Proxy(built.clone()), bytes);
        built
    }

    /// The one-ring factor as the cache keeps it: `None` when `Auto` cannot use it on this part
    /// (not positive definite, out of memory); the error when it was asked for by name.
    fn store_one_ring(&mut self, key: CacheKey, built: Result<OneRingSolver>) -> Result<Option<Arc<OneRingSolver>>> {
        let s = match built {
            Ok(s) => Some(Arc::new(s)),
            Err(e @ HarmsegError::Cancelled) => return Err(e),
            // Asked for by name: say why it cannot serve this part.
            Err(e) if self.solve_method == SolveMethod::OneRing => return Err(e),
            // Auto: not positive definite (or out of memory): the two-ring solver.
            Err(_) => None,
        };
        let bytes = s.as_ref().map_or(64, |s| s.bytes());
        self.cache.insert(key, Cached::OneRing(s.clone()), bytes);
        Ok(s)
    }

    /// [`Segmenter::prepare`] of one region: its proxy, its exact factor and, for the snapping
    /// cut, its face graph. When the part takes the one-ring route and neither the proxy nor the
    /// factor is cached, they are built on two threads: they are independent, and the proxy's
    /// clustering (single-threaded) then overlaps the one-ring ordering. At 885k vertices
    /// `prepare` went from 9.1-10.3 s one after the other to 6.4-7.6 s (docs/BENCHMARKS.md,
    /// "Later strokes, previews and prepare at 885k, second round"), and with the threaded
    /// factorization to 4.5-4.7 s from Python ("prepare at 885k"); the face graph then moved
    /// beside the symbolic analysis ("prepare at 885k: the idle thread of the symbolic analysis"),
    /// and on beside the numeric factorization where it takes longer.
    fn prepare_region(&mut self, region: &Arc<Region>, progress: &Progress) -> Result<()> {
        let (kind, formulation) = (self.params.kind, self.params.formulation);
        let n = region.mesh.n_vertices();
        let pkey = self.proxy_key(region);
        let okey = CacheKey::OneRing(region.key.clone(), WeightKey::from(kind));
        let both = n >= self.preview_from
            && self.solve_method.route_from(n, kind, formulation, self.one_ring_from)? == SolveMethod::OneRing
            && !matches!(self.cache.get(&pkey), Some(Cached::Proxy(_)))
            && !matches!(self.cache.get(&okey), Some(Cached::OneRing(_)));
        if both {
            // The proxy builds quietly: the bar follows the exact factor's stages. The face
            // graph, the face adjacency and the first stroke's scratch go beside the factor's
            // symbolic analysis and on beside its numeric factorization (`one_ring_with_graph`).
            let quiet = |_: &str, _: f32| {};
            let proxy_progress = Progress { report: &quiet, cancel: progress.cancel };
            let (mesh, size) = (&region.mesh, self.proxy_vertices);
            let gkey = CacheKey::FaceGraph(region.key.clone());
            let graph = self.needs_face_graph(&gkey);
            let (proxy, (one_ring, face_graph)) = rayon::join(
                || build_proxy(mesh, size, kind, formulation, &proxy_progress),
                || one_ring_with_graph(mesh, kind, progress, graph),
            );
            self.store_face_graph(gkey, face_graph);
            // The proxy is kept even when the factor was cancelled.
            self.store_proxy(pkey, proxy?);
            self.store_one_ring(okey, one_ring)?;
        }
        // The proxy first: previews can start while the exact factor is built.
        self.proxy(region, progress)?;
        self.solver(region, progress)?;
        if matches!(self.boundary, Boundary::Snap(_)) {
            self.face_graph(region);
        }
        Ok(())
    }

    /// The paths of `strokes` (submesh ids) on `region`, kept for the next call with the same
    /// ones (a preview and its exact proposal, a proposal that only changes the marks).
    fn paths(&mut self, region: &Arc<Region>, strokes: &[Vec<usize>]) -> Result<Arc<[Vec<usize>]>> {
        if let Some(last) = &self.last_paths {
            if Arc::ptr_eq(&last.region, region) && last.strokes == strokes {
                return Ok(last.paths.clone());
            }
        }
        let paths = stroke_paths(&region.mesh, strokes)?;
        self.last_paths = Some(LastPaths { region: region.clone(), strokes: strokes.to_vec(), paths: paths.clone() });
        Ok(paths)
    }

    /// Face -> piece for the current labels, built once per change of the labels (one pass over
    /// the faces), so a proposal finds its region without a flood fill.
    fn piece_index(&mut self) -> Arc<PieceIndex> {
        if let Some(p) = &self.pieces {
            return p.clone();
        }
        let pieces = self.mesh.label_pieces(&self.labels);
        let mut of_face = vec![0u32; self.labels.len()];
        for (i, piece) in pieces.iter().enumerate() {
            for &f in piece {
                of_face[f] = i as u32;
            }
        }
        let keys = pieces.into_iter().map(PartKey::new).collect();
        let p = Arc::new(PieceIndex { of_face, keys });
        self.pieces = Some(p.clone());
        p
    }


    /// Works ahead: builds the weights, the assembly, the symbolic analysis and the numeric factor
    /// of every connected piece of `parts` (all parts when `None`) for the current parameters, so
    /// the first stroke on each is already a low-rank update (issue 8). Call it when a mesh opens
    /// and, after [`Segmenter::accept`], for both new parts. Reports each stage to `progress` and
    /// stops with [`HarmsegError::Cancelled`] when it is cancelled.
    pub fn prepare(&mut self, parts: Option<&[usize]>, progress: &Progress) -> Result<()> {
        self.params.validate()?;
        let parts: Vec<usize> = match parts {
            Some(p) => p.to_vec(),
            None => (0..self.n_parts).collect(),
        };
        if let Some(&p) = parts.iter().find(|&&p| p >= self.n_parts) {
            return Err(HarmsegError::InvalidParameter(format!(
                "part {p} does not exist (the mesh has {} parts)",
                self.n_parts
            )));
        }
        let index = self.piece_index();
        for part in parts {
            let keys: Vec<PartKey> = index.keys.iter().filter(|k| self.labels[k.faces()[0]] == part).cloned().collect();
            for key in keys {
                progress.check()?;
                let region = self.region_of(key)?;
                self.prepare_region(&region, progress)?;
            }
        }
        Ok(())
    }

    /// Re-scores an existing proposal for parameters that do not change the field (`n_isolines`,
    /// `score_sigma`, `t`, `exclude_ends`) without solving (METHOD.md 5-7 on the kept field), and
    /// with the Segmenter's current [`Boundary`]. Errors when `params` would change the field
    /// (weight kind or formulation).
    pub fn rescore(&self, seg: &Segmentation, params: &Params) -> Result<Segmentation> {
        self.recut(seg, params, None)
    }

    /// The cut candidate `row` of a proposal's table would make (`None`: the score's choice),
    /// from the kept field and with the Segmenter's current [`Boundary`], so a picked row gets
    /// the same boundary optimization or exact split as the chosen one. Accepting it records the
    /// row ([`CutRecord::row`]).
    pub fn choose_row(&self, seg: &Segmentation, row: Option<usize>) -> Result<Segmentation> {
        let params = seg.context()?.params.clone();
        self.recut(seg, &params, row)
    }

    fn recut(&self, seg: &Segmentation, params: &Params, row: Option<usize>) -> Result<Segmentation> {
        let mut out = self.recut_field(seg, params, row)?;
        out.preview = seg.preview;
        Ok(out)
    }

    fn recut_field(&self, seg: &Segmentation, params: &Params, row: Option<usize>) -> Result<Segmentation> {
        params.validate()?;
        self.boundary.validate()?;
        let ctx = seg.context()?;
        if params.kind != ctx.params.kind
            || params.formulation != ctx.params.formulation
            || params.end_fraction != ctx.params.end_fraction
        {
            return Err(HarmsegError::InvalidParameter(
                "the weight kind, the formulation and end_fraction change the field: propose the cut again".into(),
            ));
        }
        let none = Progress::none();
        match &ctx.region {
            None => {
                if !Arc::ptr_eq(&ctx.mesh, &self.mesh) {
                    return Err(HarmsegError::InvalidParameter(
                        "the segmentation was made on another mesh than this Segmenter's".into(),
                    ));
                }
                let sub = CutInput::new(ctx.sub_strokes.clone()).with_marks(ctx.sub_inside.clone(), ctx.sub_outside.clone());
                let cut = cut_from_field(&ctx.mesh, ctx.field.clone(), &sub, &ctx.sub_paths, params, row, Sides::Here, &none)?;
                Ok(cut.seg)
            }
            Some((region, full)) => {
                if !Arc::ptr_eq(full, &self.mesh) {
                    return Err(HarmsegError::InvalidParameter(
                        "the segmentation was proposed on another mesh than this Segmenter's".into(),
                    ));
                }
                self.check_owner(seg)?;
                let sub = CutInput::new(ctx.sub_strokes.clone()).with_marks(ctx.sub_inside.clone(), ctx.sub_outside.clone());
                let cut = cut_from_field(&region.mesh, ctx.field.clone(), &sub, &ctx.sub_paths, params, row, Sides::Later, &none)?;
                let input = CutInput::new(seg.strokes.clone()).with_marks(seg.inside.clone(), seg.outside.clone());
                finish_proposal(
                    &self.mesh,
                    region,
                    cut,
                    &input,
                    &ctx.base_labels,
                    ctx.new_label,
                    self.boundary,
                    ctx.face_graph.clone(),
                    self.id,
                    &none,
                )
            }
        }
    }

    /// Computes the cut that one more set of strokes and side marks would make, without applying
    /// it. `input` is a [`CutInput`] or a plain list of strokes (`&[vec![a, b]]`). A cut with
    /// marks honours them: it takes the snapping cut ([`Boundary::Snap`], with the Segmenter's
    /// parameters when that is its mode, else the defaults).
    ///
    /// # Errors
    /// [`HarmsegError::InvalidStroke`] for a bad stroke, [`HarmsegError::InvalidMark`] for a mark
    /// with an id out of range, a vertex both inside and outside, or a vertex off the piece of the
    /// part that the strokes cut; nothing accepted changes.
    pub fn propose(&mut self, input: impl Into<CutInput>) -> Result<Segmentation> {
        self.propose_with(input, &Progress::none())
    }

    /// [`Segmenter::propose`], reporting each stage to `progress` and stopping with
    /// [`HarmsegError::Cancelled`] when it is cancelled (a cancelled proposal changes nothing but
    /// the caches).
    pub fn propose_with(&mut self, input: impl Into<CutInput>, progress: &Progress) -> Result<Segmentation> {
        self.proposal(input.into(), false, progress)
    }

    /// A quick look at the cut [`Segmenter::propose`] would make, with the same arguments: the
    /// field is solved on the part's coarse proxy (`field/proxy.rs`, built by
    /// [`Segmenter::prepare`] or here) and prolonged to the part, where the candidates, the
    /// choice and the boundary are computed as for the exact proposal. The result has
    /// [`Segmentation::preview`] set and cannot be accepted: propose the exact cut for that.
    ///
    /// A part under the preview size ([`Segmenter::set_preview`]), one without a usable proxy,
    /// a stroke shorter than a proxy cell, or strokes whose exact field the Segmenter already
    /// holds (a proposal that only changes the marks) get the exact proposal, with `preview` false.
    pub fn preview(&mut self, input: impl Into<CutInput>) -> Result<Segmentation> {
        self.preview_with(input, &Progress::none())
    }

    /// [`Segmenter::preview`] with progress and cancellation.
    pub fn preview_with(&mut self, input: impl Into<CutInput>, progress: &Progress) -> Result<Segmentation> {
        self.proposal(input.into(), true, progress)
    }

    fn proposal(&mut self, input: CutInput, preview: bool, progress: &Progress) -> Result<Segmentation> {
        let strokes = &input.strokes[..];
        self.params.validate()?;
        self.boundary.validate()?;
        let full = self.mesh.clone();
        validate_strokes(&full, strokes)?;
        crate::cut::validate_marks(&full, &input)?;
        // The part: the lowest label whose faces use both ends of the first stroke.
        let (p, q) = (strokes[0][0], *strokes[0].last().unwrap_or(&strokes[0][0]));
        let (fp, fq) = (full.vertex_faces(p), full.vertex_faces(q));
        let labels_at = |fs: &[usize]| -> Vec<usize> {
            let mut l: Vec<usize> = fs.iter().map(|&f| self.labels[f]).collect();
            l.sort_unstable();
            l.dedup();
            l
        };
        let (lp, lq) = (labels_at(&fp), labels_at(&fq));
        let part = *lp.iter().find(|l| lq.contains(l)).ok_or_else(|| {
            HarmsegError::InvalidStroke(format!(
                "the stroke's ends lie in different parts (vertex {p} in part(s) {lp:?}, vertex {q} in part(s) {lq:?}); \
                 a stroke cuts the one part that holds both of its ends"
            ))
        })?;
        // The region: the edge-connected piece of that part that uses p. Where several pieces of
        // the part touch only at p, it is the first (by lowest face at p) that also uses q, else
        // the first: joining pieces that share no edge would make a bow tie that the region's
        // submesh cannot be.
        let index = self.piece_index();
        let seeds: Vec<u32> = fp.iter().filter(|&&f| self.labels[f] == part).map(|&f| index.of_face[f]).collect();
        let piece = seeds
            .iter()
            .copied()
            .find(|&id| fq.iter().any(|&g| index.of_face[g] == id))
            .or_else(|| seeds.first().copied())
            .ok_or_else(|| HarmsegError::Failed("internal: the stroke's start has no face of its part".into()))?;
        let region = self.region_of(index.keys[piece as usize].clone())?;
        let sub_strokes = strokes
            .iter()
            .map(|st| {
                st.iter()
                    .map(|v| {
                        region.to_sub(*v).ok_or_else(|| {
                            HarmsegError::InvalidStroke(format!(
                                "stroke vertex {v} is not on the connected piece of part {part} that holds the stroke's start {p}"
                            ))
                        })
                    })
                    .collect::<Result<Vec<usize>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        let on_piece = |inside: bool, marks: &[Vec<usize>]| {
            crate::cut::map_marks(marks, inside, |v| {
                region.to_sub(v).ok_or_else(|| {
                    format!(
                        " has vertex {v}, which is not on the piece of part {part} that the strokes cut \
                         (a mark goes with the cut of its own part)"
                    )
                })
            })
        };
        let sub = CutInput {
            strokes: sub_strokes,
            inside: on_piece(true, &input.inside)?,
            outside: on_piece(false, &input.outside)?,
        };
        // The field and the table of the last proposal when only the marks changed.
        let marks = self.params.marks_in_field.then(|| [sub.inside.clone(), sub.outside.clone()]);
        let reuse = self
            .last_cut
            .as_ref()
            .filter(|c| {
                Arc::ptr_eq(&c.region, &region) && c.strokes == sub.strokes && c.params == self.params && c.marks == marks
            })
            .map(|c| c.cut.clone());
        let proxy = if preview && reuse.is_none() { self.proxy(&region, progress)? } else { None };
        let paths = self.paths(&region, &sub.strokes)?;
        let coarse = match proxy {
            Some(px) => {
                let constraints = field_constraints(&sub, &paths, &self.params)?;
                // The side is left to `finish_proposal` (a preview without marks keeps the
                // field's, the others take the snapping cut's); a level that would leave a side
                // empty is refused here all the same, which sends the stroke to the exact
                // proposal.
                let cut = px
                    .solve(&constraints, self.params.formulation, progress)
                    .and_then(|u| cut_from_field(&region.mesh, u, &sub, &paths, &self.params, None, Sides::Later, progress));
                match cut {
                    Ok(cut) => Some(cut),
                    Err(e @ HarmsegError::Cancelled) => return Err(e),
                    // A stroke the proxy cannot resolve, or a proxy field whose levels miss a
                    // stroke: the exact proposal (which says why if it cannot cut either).
                    Err(_) => None,
                }
            }
            None => None,
        };
        let is_preview = coarse.is_some();
        let reuse = if is_preview { None } else { reuse };
        let cut = match (coarse, reuse) {
            (Some(cut), _) => cut,
            (None, Some(mut cut)) => {
                if let Some(ctx) = cut.seg.ctx.as_mut() {
                    let mut c = CutContext::clone(ctx);
                    c.sub_inside = sub.inside.clone();
                    c.sub_outside = sub.outside.clone();
                    *ctx = Arc::new(c);
                }
                cut
            }
            (None, None) => {
                let solver = self.solver(&region, progress)?;
                let cut = binary_cut(&region.mesh, solver.as_ref(), &sub, &paths, &self.params, Sides::Later, progress)?;
                self.last_cut = Some(LastCut {
                    region: region.clone(),
                    strokes: sub.strokes.clone(),
                    params: self.params.clone(),
                    marks,
                    cut: cut.clone(),
                });
                cut
            }
        };
        let snapping = matches!(self.boundary, Boundary::Snap(_)) || input.has_marks();
        let graph = snapping.then(|| self.face_graph(&region));
        // A preview skips the boundary optimization (the exact proposal's job) unless marks ask
        // for the snapping cut: measured in docs/BENCHMARKS.md, "Previews".
        let boundary = if is_preview && !input.has_marks() { Boundary::AsCut } else { self.boundary };
        let mut seg =
            finish_proposal(&full, &region, cut, &input, &self.labels, self.n_parts, boundary, graph, self.id, progress)?;
        seg.preview = is_preview;
        Ok(seg)
    }

    /// Applies a proposed cut (from [`Segmenter::propose`] on the current state).
    ///
    /// # Errors
    /// [`HarmsegError::InvalidParameter`] when `seg` was not proposed from this Segmenter's
    /// current labels (another mesh, a stale proposal after an undo or another accept, one made by
    /// hand) or its labels are not contiguous.
    pub fn accept(&mut self, seg: &Segmentation) -> Result<()> {
        if seg.labels.len() != self.labels.len() {
            return Err(HarmsegError::InvalidParameter("the segmentation is for another mesh".into()));
        }
        self.check_owner(seg)?;
        if seg.preview {
            return Err(HarmsegError::InvalidParameter(
                "a preview cannot be accepted: its field comes from a coarse proxy; propose the exact cut and accept that".into(),
            ));
        }
        let current = seg
            .ctx
            .as_ref()
            .is_some_and(|c| c.new_label == self.n_parts && c.base_labels == self.labels);
        if !current {
            return Err(HarmsegError::InvalidParameter(
                "this cut was not proposed from the Segmenter's current parts (a stale proposal after \
                 an undo or another cut?): propose it again"
                    .into(),
            ));
        }
        let n_parts = seg.labels.iter().max().map_or(0, |m| m + 1);
        let mut used = vec![false; n_parts];
        for &l in &seg.labels {
            used[l] = true;
        }
        if n_parts != self.n_parts + 1 || used.iter().any(|u| !u) {
            return Err(HarmsegError::InvalidParameter(format!(
                "the cut's labels are not 0..{} with every label used",
                self.n_parts
            )));
        }
        let ctx = seg.ctx.as_deref().ok_or_else(|| HarmsegError::Failed("internal: cut without context".into()))?;
        let record = CutRecord {
            strokes: seg.strokes.clone(),
            inside: seg.inside.clone(),
            outside: seg.outside.clone(),
            params: ctx.params.clone(),
            boundary: ctx.boundary,
            row: seg.picked,
        };
        let old = std::mem::replace(&mut self.labels, Arc::new(seg.labels.clone()));
        self.pieces = None;
        self.undo_stack.push(Snapshot { labels: old, n_parts: self.n_parts });
        self.cuts.push(record);
        self.parts.push(PartInfo::new(self.n_parts));
        self.redo_stack.clear();
        self.n_parts = n_parts;
        Ok(())
    }

    /// Cuts the part holding `stroke` and applies the cut.
    pub fn add_stroke(&mut self, stroke: &[usize]) -> Result<Segmentation> {
        self.add_strokes(&[stroke.to_vec()])
    }

    /// One cut constrained by several strokes (all in the same part), applied.
    pub fn add_strokes(&mut self, strokes: &[Vec<usize>]) -> Result<Segmentation> {
        let seg = self.propose(strokes)?;
        self.accept(&seg)?;
        Ok(seg)
    }

    /// Back to one part with no history, keeping the cached factorizations (so the next first
    /// cut on the whole mesh only refactors numerically).
    pub fn reset(&mut self) {
        self.labels = Arc::new(vec![0; self.labels.len()]);
        self.pieces = None;
        self.n_parts = 1;
        self.cuts.clear();
        self.parts = vec![PartInfo::new(0)];
        self.undo_stack.clear();
        self.redo_stack.clear();
    }

    /// Undoes the last cut; false when there is none.
    pub fn undo(&mut self) -> bool {
        let (Some(before), Some(cut), Some(part)) = (self.undo_stack.pop(), self.cuts.pop(), self.parts.pop()) else {
            return false;
        };
        let cur = std::mem::replace(&mut self.labels, before.labels);
        self.pieces = None;
        self.redo_stack.push((Snapshot { labels: cur, n_parts: self.n_parts }, cut, part));
        self.n_parts = before.n_parts;
        true
    }

    /// Redoes the last undone cut; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some((after, cut, part)) = self.redo_stack.pop() else { return false };
        let cur = std::mem::replace(&mut self.labels, after.labels);
        self.pieces = None;
        self.undo_stack.push(Snapshot { labels: cur, n_parts: self.n_parts });
        self.cuts.push(cut);
        self.parts.push(part);
        self.n_parts = after.n_parts;
        true
    }
}

/// The one-ring factor of `mesh`, with the work that the first stroke would otherwise do on its
/// part run beside the factor's symbolic analysis, on the thread it leaves idle, and on beside
/// the numeric factorization until done (`OneRingSolver::with_beside`): the snapping cut's face
/// graph (with `graph`), the face adjacency the flood that ends each cut walks, and the first
/// stroke's scratch, faulted in. At 885k
/// vertices the face graph took 0.35 s on the proxy's thread, where it slowed the dissection
/// (docs/BENCHMARKS.md, "prepare at 885k: the idle thread of the symbolic analysis").
fn one_ring_with_graph(mesh: &Mesh, kind: WeightKind, progress: &Progress, graph: bool) -> (Result<OneRingSolver>, Option<Arc<FaceGraph>>) {
    let (solver, face_graph) = OneRingSolver::with_beside(mesh, kind, progress, || {
        let g = (graph && progress.check().is_ok()).then(|| Arc::new(FaceGraph::new(mesh)));
        if progress.check().is_ok() {
            let _ = mesh.face_adjacency();
            OneRingSolver::warm_scratch(mesh.n_vertices());
        }
        g
    });
    (solver, face_graph.flatten())
}

/// The proxy of `mesh` for previews with its factor; `None` when the clustering gives no usable
/// proxy (that part's previews are then exact).
fn build_proxy(mesh: &Mesh, size: usize, kind: WeightKind, formulation: Formulation, progress: &Progress) -> Result<Option<Arc<ProxySolver>>> {
    match ProxySolver::build(mesh, size, kind, formulation, progress) {
        Ok(p) => Ok(Some(Arc::new(p))),
        Err(e @ HarmsegError::Cancelled) => Err(e),
        Err(_) => Ok(None),
    }
}

/// A cut on a region, in full-mesh terms: the context, the refinement the Segmenter's
/// [`Boundary`] asks for, the labels, the field and the cut lines.
#[allow(clippy::too_many_arguments)]
fn finish_proposal(
    full: &Arc<Mesh>,
    region: &Arc<Region>,
    mut cut: BinaryCut,
    input: &CutInput,
    base_labels: &Arc<Vec<usize>>,
    n_parts: usize,
    boundary: Boundary,
    face_graph: Option<Arc<FaceGraph>>,
    owner: u64,
    progress: &Progress,
) -> Result<Segmentation> {
    // Marks are honoured by the snapping cut, whatever the mode: a cut with marks under another
    // mode takes `Boundary::snap()`, and records it (so a session replays it with these
    // parameters even if the defaults change).
    let boundary = match boundary {
        Boundary::Snap(_) => boundary,
        _ if input.has_marks() => Boundary::snap(),
        _ => boundary,
    };
    // The context in full-mesh terms, so refinement labels land on the right faces.
    let ctx = match cut.seg.ctx.take() {
        Some(c) => Arc::new(CutContext {
            to_full_face: region.key.faces_shared(),
            base_labels: base_labels.clone(),
            new_label: n_parts,
            boundary,
            region: Some((region.clone(), full.clone())),
            face_graph,
            owner,
            ..Arc::unwrap_or_clone(c)
        }),
        None => return Err(HarmsegError::Failed("internal: cut without context".into())),
    };
    let snap = match boundary {
        Boundary::Snap(p) => Some(p),
        _ => None,
    };
    // The field's side, where `cut_from_field` left it and no snapping cut replaces it (its
    // error for an empty side comes before any refinement, as it did there).
    if snap.is_none() && cut.start_side.is_empty() {
        cut.start_side = BinaryCut::field_side(&ctx.mesh, &ctx.field, ctx.tau, &ctx.starts)?;
    }
    if boundary != Boundary::AsCut {
        progress.stage("refinement", 0.0)?;
    }
    let refinement = match (snap, boundary) {
        (Some(_), _) | (None, Boundary::AsCut | Boundary::Snap(_)) => None,
        (None, Boundary::Optimize { levels, eta, lambda }) => Some(Arc::new(ctx.optimize(levels, eta, lambda)?)),
        (None, Boundary::Exact) => Some(Arc::new(ctx.exact()?)),
    };
    if let Some(p) = snap {
        cut.start_side = ctx.snap(&p)?;
    }
    let labels = match &refinement {
        Some(r) => r.original_labels.clone(),
        None => {
            let mut labels = base_labels.to_vec();
            for (sf, &s) in cut.start_side.iter().enumerate() {
                if s {
                    labels[region.faces()[sf]] = n_parts;
                }
            }
            labels
        }
    };
    // Labels stay contiguous: the new part and the part that was cut both keep a face (carrying a
    // refined cut back by area can empty either).
    let mut used = vec![false; n_parts + 1];
    for &l in &labels {
        if l <= n_parts {
            used[l] = true;
        }
    }
    if let Some(missing) = used.iter().position(|u| !u) {
        return Err(HarmsegError::Failed(if missing == n_parts {
            "the cut leaves the new part empty".into()
        } else {
            format!("the cut leaves part {missing} empty: all of it would go to the new part")
        }));
    }
    let mut field = vec![0.0; full.n_vertices()];
    for (s, &v) in region.to_full.iter().enumerate() {
        field[v] = cut.seg.field[s];
    }
    let cut_lines = cut
        .seg
        .cut
        .into_iter()
        .map(|mut line| {
            line.faces = line.faces.iter().map(|&f| region.faces()[f]).collect();
            line.edges = line
                .edges
                .iter()
                .map(|&e| {
                    let [a, b] = region.mesh.edges()[e];
                    full.edge_id(region.to_full[a], region.to_full[b]).unwrap_or(usize::MAX)
                })
                .collect();
            line
        })
        .collect();
    Ok(Segmentation {
        labels,
        field,
        cut: cut_lines,
        strokes: input.strokes.clone(),
        inside: input.inside.clone(),
        outside: input.outside.clone(),
        refinement,
        ctx: Some(ctx),
        ..cut.seg
    })
}

