//! Successive cuts on one mesh (METHOD.md 7): the Segmenter, its parts as cached submeshes with
//! their solvers, proposals, accept, undo and redo.

mod cache;

pub use self::cache::default_budget;
use self::cache::{CacheKey, LruCache, WeightKey};
use crate::mesh::{Mesh, PartKey, Region};
use crate::cut::{BinaryCut, Boundary, CutContext, CutInput, FaceGraph, Params, Segmentation, binary_cut, cut_from_field};
use crate::error::{HarmsegError, Result};
use crate::field::{FieldSolve, FieldSolver, OneRingSolver, SolveMethod, SymbolicSystem, validate_strokes};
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
    labels: Vec<usize>,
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
    labels: Vec<usize>,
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
            labels: vec![0; m],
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
            labels: Arc::new(self.labels.clone()),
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

    fn region(&mut self, faces: Vec<usize>) -> Result<Arc<Region>> {
        let key = PartKey::new(faces);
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

    /// The part's face graph for the snapping cut, kept in the cache.
    fn face_graph(&mut self, region: &Region) -> Arc<FaceGraph> {
        let key = CacheKey::FaceGraph(region.key.clone());
        if let Some(Cached::FaceGraph(g)) = self.cache.get(&key) {
            return g;
        }
        let g = Arc::new(FaceGraph::new(&region.mesh));
        self.cache.insert(key, Cached::FaceGraph(g.clone()), g.bytes());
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
                    let s = match OneRingSolver::with_progress(&region.mesh, kind, progress) {
                        Ok(s) => Some(Arc::new(s)),
                        Err(e @ HarmsegError::Cancelled) => return Err(e),
                        // Asked for by name: say why it cannot serve this part.
                        Err(e) if self.solve_method == SolveMethod::OneRing => return Err(e),
                        // Auto: not positive definite (or out of memory): the two-ring solver.
                        Err(_) => None,
                    };
                    let bytes = s.as_ref().map_or(64, |s| s.bytes());
                    self.cache.insert(okey, Cached::OneRing(s.clone()), bytes);
                    s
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

    /// The edge-connected pieces of part `part`, each as its sorted face list.
    fn pieces(&self, part: usize) -> Vec<Vec<usize>> {
        self.mesh.face_pieces(|f| self.labels[f] == part)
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
        for part in parts {
            for piece in self.pieces(part) {
                progress.check()?;
                let region = self.region(piece)?;
                self.solver(&region, progress)?;
                if matches!(self.boundary, Boundary::Snap(_)) {
                    self.face_graph(&region);
                }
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
                let cut = cut_from_field(&ctx.mesh, ctx.field.clone(), &sub, params, row, &none)?;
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
                let cut = cut_from_field(&region.mesh, ctx.field.clone(), &sub, params, row, &none)?;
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
        let input: CutInput = input.into();
        let strokes = &input.strokes[..];
        self.params.validate()?;
        self.boundary.validate()?;
        let full = self.mesh.clone();
        validate_strokes(&full, strokes)?;
        crate::cut::validate_marks(&full, &input)?;
        let faces = full.faces();
        // The part: the lowest label whose faces use both ends of the first stroke.
        let (p, q) = (strokes[0][0], *strokes[0].last().unwrap_or(&strokes[0][0]));
        let labels_at = |v: usize| -> Vec<usize> {
            let mut l: Vec<usize> =
                faces.iter().enumerate().filter(|(_, t)| t.contains(&v)).map(|(f, _)| self.labels[f]).collect();
            l.sort_unstable();
            l.dedup();
            l
        };
        let (lp, lq) = (labels_at(p), labels_at(q));
        let part = *lp.iter().find(|l| lq.contains(l)).ok_or_else(|| {
            HarmsegError::InvalidStroke(format!(
                "the stroke's ends lie in different parts (vertex {p} in part(s) {lp:?}, vertex {q} in part(s) {lq:?}); \
                 a stroke cuts the one part that holds both of its ends"
            ))
        })?;
        // The region: the edge-connected piece of that part that uses p, grown from one face.
        // Where several pieces of the part touch only at p, it is the first (by lowest face) that
        // also uses q, else the first: seeding from every face at p would join pieces that share
        // no edge, a bow tie that the region's submesh cannot be.
        let seeds: Vec<usize> =
            (0..faces.len()).filter(|&f| self.labels[f] == part && faces[f].contains(&p)).collect();
        let grow = |seed: usize| -> Vec<bool> { full.flood_faces([seed], |g| self.labels[g] == part) };
        let mut in_region: Option<Vec<bool>> = None;
        let mut tried = vec![false; faces.len()];
        for &seed in &seeds {
            if tried[seed] {
                continue;
            }
            let piece = grow(seed);
            for &f in &seeds {
                tried[f] |= piece[f];
            }
            let holds_q = (0..faces.len()).any(|f| piece[f] && faces[f].contains(&q));
            if holds_q || in_region.is_none() {
                in_region = Some(piece);
            }
            if holds_q {
                break;
            }
        }
        let in_region = in_region.unwrap_or_default();
        let region_faces: Vec<usize> = (0..in_region.len()).filter(|&f| in_region[f]).collect();
        let region = self.region(region_faces)?;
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
        let reuse = self.last_cut.as_ref().filter(|c| {
            Arc::ptr_eq(&c.region, &region) && c.strokes == sub.strokes && c.params == self.params && c.marks == marks
        });
        let cut = match reuse {
            Some(last) => {
                let mut cut = last.cut.clone();
                if let Some(ctx) = cut.seg.ctx.as_mut() {
                    let mut c = CutContext::clone(ctx);
                    c.sub_inside = sub.inside.clone();
                    c.sub_outside = sub.outside.clone();
                    *ctx = Arc::new(c);
                }
                cut
            }
            None => {
                let solver = self.solver(&region, progress)?;
                let cut = binary_cut(&region.mesh, solver.as_ref(), &sub, &self.params, progress)?;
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
        finish_proposal(&full, &region, cut, &input, &self.labels, self.n_parts, self.boundary, graph, self.id, progress)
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
        let old = std::mem::replace(&mut self.labels, seg.labels.clone());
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
        self.labels.iter_mut().for_each(|l| *l = 0);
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
        self.redo_stack.push((Snapshot { labels: cur, n_parts: self.n_parts }, cut, part));
        self.n_parts = before.n_parts;
        true
    }

    /// Redoes the last undone cut; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some((after, cut, part)) = self.redo_stack.pop() else { return false };
        let cur = std::mem::replace(&mut self.labels, after.labels);
        self.undo_stack.push(Snapshot { labels: cur, n_parts: self.n_parts });
        self.cuts.push(cut);
        self.parts.push(part);
        self.n_parts = after.n_parts;
        true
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
    base_labels: &[usize],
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
            to_full_face: region.faces().to_vec(),
            base_labels: base_labels.to_vec(),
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

