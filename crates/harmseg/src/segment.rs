//! The cut: candidate isolines that cross every stroke, the chosen one, the binary cut, and
//! successive multi-part cuts on the part that holds each stroke (METHOD.md sections 5-7; the
//! open choices are in `docs/CHOICES.md`).

use crate::cache::{default_budget, CacheKey, LruCache, PartKey, WeightKey};
use crate::error::{HarmsegError, Result};
use crate::field::{FieldSolver, Formulation, SolveMethod, SymbolicSystem};
use crate::isolines::{candidate_values, level_set, Isoline};
use crate::mesh::{Mesh, NO_FACE};
use crate::select::score_isolines;
use crate::strokes::{stroke_path_edges, validate_strokes};
use crate::refine::{band, labels_to_parent, refine_band, split_exact, Refined};
use crate::weights::WeightKind;
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

pub use crate::progress::Progress;

/// The method's parameters. `Params::default()` is the best configuration measured on the
/// benchmark (docs/EVALUATION.md: cotangent weights, `exclude_ends`, `end_fraction` 0.1);
/// [`Params::paper`] is the paper's exact one.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Number of candidate isolines N (15).
    pub n_isolines: usize,
    pub kind: WeightKind,
    pub formulation: Formulation,
    /// Centre of the centre-ness term; `None` means N'/2 over the N' candidates.
    pub t: Option<f64>,
    /// Sigma of the concavity kernel f(k) (2).
    pub score_sigma: f64,
    /// Beyond the paper: never choose the first or last candidate. Their concavity uses clamped
    /// neighbours (METHOD.md 6), which makes a radius that merely grows towards the stroke's middle
    /// look concave at the ends (docs/eval/summary.md, variant `interior`). Default false.
    pub exclude_ends: bool,
    /// Beyond the paper: also constrain this fraction of each stroke's path vertices next to each
    /// end (to 1 near the start, 0 near the end; `crate::constraints`). 0 in the paper.
    pub end_fraction: f64,
}

impl Default for Params {
    /// The best measured configuration (docs/EVALUATION.md): one stroke per segment on the 57
    /// development models, 1 - RI 0.1076 against the paper's 0.1464.
    fn default() -> Self {
        Params { kind: WeightKind::Cotangent, exclude_ends: true, end_fraction: 0.1, ..Params::paper() }
    }
}

impl Params {
    /// The paper's exact configuration (METHOD.md): concavity weights (sigma 0.5), the
    /// least-squares field (W = 1000), 15 isolines, t = N'/2, sigma 2, every candidate allowed.
    pub fn paper() -> Self {
        Params {
            n_isolines: 15,
            kind: WeightKind::default(),
            formulation: Formulation::default(),
            t: None,
            score_sigma: 2.0,
            exclude_ends: false,
            end_fraction: 0.0,
        }
    }

    fn validate(&self) -> Result<()> {
        crate::constraints::validate_end_fraction(self.end_fraction)?;
        if self.n_isolines == 0 || self.n_isolines > 10_000 {
            return Err(HarmsegError::InvalidParameter(format!(
                "n_isolines must be between 1 and 10000, got {}",
                self.n_isolines
            )));
        }
        self.kind.validate()?;
        self.formulation.validate()
    }
}

/// What happens to the boundary of each accepted cut (METHOD.md 8).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Boundary {
    /// The cut as the isoline rule gives it (METHOD.md 7).
    #[default]
    AsCut,
    /// Density enhancement for `levels` levels, then the minimum-cut labelling (METHOD.md 8.1-8.2);
    /// the labels are carried back to the original faces by majority of area.
    Optimize { levels: usize, eta: f64, lambda: f64 },
    /// Split the triangles along the chosen isoline (METHOD.md 8.3); the labels are carried back
    /// to the original faces by majority of area.
    Exact,
}

impl Boundary {
    fn validate(&self) -> Result<()> {
        if let Boundary::Optimize { eta, lambda, levels } = *self {
            if !(0.0..=1.0).contains(&eta) {
                return Err(HarmsegError::InvalidParameter(format!("eta must lie in [0, 1], got {eta}")));
            }
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(HarmsegError::InvalidParameter(format!("lambda must be >= 0 and finite, got {lambda}")));
            }
            if levels > 8 {
                return Err(HarmsegError::InvalidParameter(format!(
                    "levels = {levels} would multiply the band's faces by 4^{levels}; use at most 8"
                )));
            }
        }
        Ok(())
    }
}

/// A cut's boundary after optimization or the exact split: the refined mesh of the part that was
/// cut (the whole mesh for a first cut), its labels, and the labels carried back to the original
/// faces.
#[derive(Debug, Clone)]
pub struct Refinement {
    /// The refined mesh: the original vertices of the cut part first, new vertices appended.
    pub mesh: Mesh,
    /// One label per refined face (the cut's new label on the start side, the part's label on the
    /// other).
    pub labels: Vec<usize>,
    /// The field on the refined mesh.
    pub field: Vec<f64>,
    /// For each refined face, the face of the full original mesh it lies in.
    pub parent_face: Vec<usize>,
    /// Labels on the full original mesh: each face takes the label covering most of its area.
    pub original_labels: Vec<usize>,
}

/// What a cut was computed on, kept so its boundary can be optimized or split afterwards.
#[derive(Debug)]
struct CutContext {
    /// The (sub)mesh the field lives on, with its field and the chosen value.
    mesh: Arc<Mesh>,
    field: Vec<f64>,
    tau: f64,
    /// Stroke starts, ids of `mesh`.
    starts: Vec<usize>,
    /// The faces of the chosen isoline's counted components (ids of `mesh`).
    cut_faces: Vec<usize>,
    /// Full-mesh face id of each face of `mesh`.
    to_full_face: Vec<usize>,
    /// Full-mesh labels before the cut, and the label of the start side.
    base_labels: Vec<usize>,
    new_label: usize,
    /// What [`Segmenter::rescore`] needs: the strokes in `mesh`'s ids, the parameters that made
    /// the field, and the part it was computed on (`None` for [`segment`]'s whole-mesh cut).
    sub_strokes: Vec<Vec<usize>>,
    kind: WeightKind,
    formulation: Formulation,
    /// The part and the full mesh it belongs to.
    region: Option<(Arc<Region>, Arc<Mesh>)>,
}

/// One cut: the labels, the field and the candidates' table (the paper's Table 1).
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// One label per face, 0-based and contiguous.
    pub labels: Vec<usize>,
    /// 0-based index of the chosen candidate.
    pub chosen: usize,
    /// Value tau of each candidate (levels that cross no stroke are dropped).
    pub values: Vec<f64>,
    pub radii: Vec<f64>,
    pub centreness: Vec<f64>,
    pub concavity: Vec<f64>,
    pub score: Vec<f64>,
    /// The field, one value per vertex (0 outside the part that was cut).
    pub field: Vec<f64>,
    /// The chosen level set's components that cross a stroke path.
    pub cut: Vec<Isoline>,
    /// The strokes that made this cut (vertex ids of the mesh it was asked on).
    pub strokes: Vec<Vec<usize>>,
    /// The optimized or exactly split boundary, when the Segmenter's [`Boundary`] asks for one.
    pub refinement: Option<Arc<Refinement>>,
    ctx: Option<Arc<CutContext>>,
}

/// The binary cut on one (sub)mesh.
struct BinaryCut {
    start_side: Vec<bool>,
    seg: Segmentation,
}

fn binary_cut(
    mesh: &Arc<Mesh>,
    solver: &FieldSolver,
    strokes: &[Vec<usize>],
    params: &Params,
    progress: &Progress,
) -> Result<BinaryCut> {
    params.validate()?;
    validate_strokes(mesh, strokes)?;
    let constraints = crate::constraints::path_constraints(mesh, strokes, params.end_fraction)?;
    let u = solver.solve_with(&constraints, params.formulation, progress)?;
    cut_from_field(mesh, u, strokes, params, progress)
}

/// METHOD.md 5-7 on a solved field: candidates, scores, the chosen isoline and the binary cut.
fn cut_from_field(
    mesh: &Arc<Mesh>,
    u: Vec<f64>,
    strokes: &[Vec<usize>],
    params: &Params,
    progress: &Progress,
) -> Result<BinaryCut> {
    params.validate()?;
    if u.len() != mesh.n_vertices() {
        return Err(HarmsegError::InvalidParameter(format!(
            "the field has {} values for {} vertices",
            u.len(),
            mesh.n_vertices()
        )));
    }
    let mut edge_strokes: HashMap<usize, Vec<usize>> = HashMap::new();
    for (s, st) in strokes.iter().enumerate() {
        for e in stroke_path_edges(mesh, st)? {
            edge_strokes.entry(e).or_default().push(s);
        }
    }
    let mut values = Vec::new();
    let mut radii = Vec::new();
    let mut cuts: Vec<Vec<Isoline>> = Vec::new();
    let taus = candidate_values(params.n_isolines);
    for (ti, &tau) in taus.iter().enumerate() {
        progress.stage("isolines", ti as f32 / taus.len() as f32)?;
        let mut crossed = vec![false; strokes.len()];
        let mut length = 0.0;
        let mut counted = Vec::new();
        // Every component counts, open ones ending on an earlier cut included (METHOD.md 7).
        for comp in level_set(mesh, &u, tau) {
            let mut hits = false;
            for e in &comp.edges {
                if let Some(ss) = edge_strokes.get(e) {
                    hits = true;
                    for &s in ss {
                        crossed[s] = true;
                    }
                }
            }
            if hits {
                length += comp.length;
                counted.push(comp);
            }
        }
        if crossed.iter().all(|&c| c) {
            values.push(tau);
            radii.push(length / (2.0 * std::f64::consts::PI));
            cuts.push(counted);
        }
    }
    if values.is_empty() {
        return Err(HarmsegError::Failed(format!(
            "none of the {} isolines crosses every stroke's path; draw the stroke across the boundary, \
             from well inside one part to well inside the other",
            params.n_isolines
        )));
    }
    let mut sc = score_isolines(&radii, params.t, params.score_sigma)?;
    if params.exclude_ends && values.len() >= 3 {
        sc.chosen = (1..values.len() - 1).fold(1, |b, i| if sc.score[i] < sc.score[b] { i } else { b });
    }
    let tau = values[sc.chosen];

    let faces = mesh.faces();
    let high: Vec<bool> = faces.iter().map(|t| (u[t[0]] + u[t[1]] + u[t[2]]) / 3.0 >= tau).collect();
    let starts: Vec<usize> = strokes.iter().map(|st| st[0]).collect();
    let start_side = connected_to_starts(mesh, &high, &starts);
    let n_start = start_side.iter().filter(|&&s| s).count();
    if n_start == 0 || n_start == faces.len() {
        return Err(HarmsegError::Failed(format!(
            "the chosen isoline (u = {tau}) leaves one side of the cut empty"
        )));
    }
    let labels = start_side.iter().map(|&s| s as usize).collect();
    let cut_lines = cuts.swap_remove(sc.chosen);
    let ctx = CutContext {
        mesh: mesh.clone(),
        field: u.clone(),
        tau,
        starts,
        cut_faces: cut_lines.iter().flat_map(|l| l.faces.iter().copied()).collect(),
        to_full_face: (0..mesh.n_faces()).collect(),
        base_labels: vec![0; mesh.n_faces()],
        new_label: 1,
        sub_strokes: strokes.to_vec(),
        kind: params.kind,
        formulation: params.formulation,
        region: None,
    };
    Ok(BinaryCut {
        start_side,
        seg: Segmentation {
            labels,
            chosen: sc.chosen,
            values,
            radii,
            centreness: sc.centreness,
            concavity: sc.concavity,
            score: sc.score,
            field: u,
            cut: cut_lines,
            strokes: strokes.to_vec(),
            refinement: None,
            ctx: Some(Arc::new(ctx)),
        },
    })
}

/// The faces with `high[f]` connected through such faces to a face that uses a stroke start
/// (METHOD.md 7's start side).
fn connected_to_starts(mesh: &Mesh, high: &[bool], starts: &[usize]) -> Vec<bool> {
    let faces = mesh.faces();
    let mut is_start = vec![false; mesh.n_vertices()];
    for &p in starts {
        is_start[p] = true;
    }
    let mut side = vec![false; faces.len()];
    let mut queue = VecDeque::new();
    for (f, t) in faces.iter().enumerate() {
        if high[f] && t.iter().any(|&v| is_start[v]) {
            side[f] = true;
            queue.push_back(f);
        }
    }
    while let Some(f) = queue.pop_front() {
        for g in mesh.face_neighbours(f) {
            if high[g] && !side[g] {
                side[g] = true;
                queue.push_back(g);
            }
        }
    }
    side
}

impl CutContext {
    /// Labels of the full mesh from a start side on a refined (sub)mesh.
    fn finish(&self, r: Refined, start: Vec<bool>) -> Refinement {
        let part_label = |sub_face: usize| self.base_labels[self.to_full_face[sub_face]];
        let labels: Vec<usize> =
            start.iter().zip(&r.parent_face).map(|(&s, &p)| if s { self.new_label } else { part_label(p) }).collect();
        let on_sub = labels_to_parent(&r, &labels, self.mesh.n_faces());
        let mut original_labels = self.base_labels.clone();
        for (sf, &l) in on_sub.iter().enumerate() {
            original_labels[self.to_full_face[sf]] = l;
        }
        let parent_face = r.parent_face.iter().map(|&p| self.to_full_face[p]).collect();
        Refinement { mesh: r.mesh, labels, field: r.field, parent_face, original_labels }
    }

    /// METHOD.md 8.1-8.2 on this cut.
    fn optimize(&self, levels: usize, eta: f64, lambda: f64) -> Result<Refinement> {
        Boundary::Optimize { levels, eta, lambda }.validate()?;
        let r = refine_band(&self.mesh, &self.field, self.tau, levels)?;
        let m = &r.mesh;
        let high: Vec<bool> =
            m.faces().iter().map(|t| (r.field[t[0]] + r.field[t[1]] + r.field[t[2]]) / 3.0 >= self.tau).collect();
        let side = connected_to_starts(m, &high, &self.starts);
        // The energy's band: the band of the refined mesh, kept to the neighbourhood of the
        // chosen isoline's components (a loop elsewhere must not pull faces across).
        let mut near = vec![false; self.mesh.n_faces()];
        let mut near_vertex = vec![false; self.mesh.n_vertices()];
        for &f in &self.cut_faces {
            for &v in &self.mesh.faces()[f] {
                near_vertex[v] = true;
            }
        }
        for (f, t) in self.mesh.faces().iter().enumerate() {
            near[f] = t.iter().any(|&v| near_vertex[v]);
        }
        let mut b = band(m, &r.field, self.tau);
        for (f, x) in b.iter_mut().enumerate() {
            *x &= near[r.parent_face[f]];
        }
        let opt = crate::boundary::optimize_boundary(m, &r.field, self.tau, &b, &side, eta, lambda)?;
        // Keep the start side connected to the strokes' starts.
        let start = connected_to_starts(m, &opt, &self.starts);
        if !start.iter().any(|&x| x) || start.iter().all(|&x| x) {
            return Err(HarmsegError::Failed("the optimized boundary leaves one side empty".into()));
        }
        Ok(self.finish(r, start))
    }

    /// METHOD.md 8.3 on this cut.
    fn exact(&self) -> Result<Refinement> {
        let (r, above) = split_exact(&self.mesh, &self.field, self.tau)?;
        let start = connected_to_starts(&r.mesh, &above, &self.starts);
        Ok(self.finish(r, start))
    }
}

impl Segmentation {
    /// Density enhancement (`levels`, default 1) and the minimum-cut boundary (METHOD.md 8.1-8.2,
    /// `eta` = 0.5, `lambda` = 1 by default).
    pub fn optimize_boundary(&self, levels: usize, eta: f64, lambda: f64) -> Result<Refinement> {
        self.context()?.optimize(levels, eta, lambda)
    }

    /// Splits the triangles along the chosen isoline, so the part boundary is the isoline
    /// (METHOD.md 8.3).
    pub fn split_exact(&self) -> Result<Refinement> {
        self.context()?.exact()
    }

    fn context(&self) -> Result<&CutContext> {
        self.ctx.as_deref().ok_or_else(|| {
            HarmsegError::InvalidParameter("this segmentation carries no field to refine (it was built by hand)".into())
        })
    }
}

/// One binary cut of the whole mesh with all `strokes` constraining one field (METHOD.md 4-7).
/// Labels: 1 on the strokes' start side, 0 on the end side. The result keeps what
/// [`Segmentation::optimize_boundary`] and [`Segmentation::split_exact`] need.
pub fn segment(mesh: &Arc<Mesh>, strokes: &[Vec<usize>], params: &Params) -> Result<Segmentation> {
    params.validate()?;
    validate_strokes(mesh, strokes)?;
    // One stroke: the fresh path (a new solver's default) factors once, as the update would.
    let solver = FieldSolver::new(mesh, params.kind, params.formulation)?;
    Ok(binary_cut(mesh, &solver, strokes, params, &Progress::none())?.seg)
}

/// A connected piece of one part, as a submesh (its solvers are cached on their own).
#[derive(Debug)]
struct Region {
    key: PartKey,
    mesh: Arc<Mesh>,
    /// Submesh vertex id -> full mesh vertex id.
    to_full: Vec<usize>,
    /// (full id, submesh id) sorted by full id; `None` when the region is the whole mesh.
    from_full: Option<Vec<(usize, usize)>>,
    cut_edge: Vec<bool>,
}

impl Region {
    fn faces(&self) -> &[usize] {
        self.key.faces()
    }
    /// The submesh id of full-mesh vertex `v`, if it is on this region.
    fn to_sub(&self, v: usize) -> Option<usize> {
        match &self.from_full {
            None => (v < self.to_full.len()).then_some(v),
            Some(pairs) => pairs.binary_search_by_key(&v, |p| p.0).ok().map(|i| pairs[i].1),
        }
    }
    /// Approximate heap size in bytes (a submesh of the full mesh, or only the maps when it is the
    /// full mesh itself).
    fn bytes(&self, full: &Arc<Mesh>) -> usize {
        let own = 8 * (self.key.faces().len() + self.to_full.len()) + self.cut_edge.len()
            + self.from_full.as_ref().map_or(0, |p| 16 * p.len());
        if Arc::ptr_eq(&self.mesh, full) {
            own
        } else {
            own + mesh_bytes(&self.mesh)
        }
    }
}

/// Approximate heap size of a mesh: vertices, faces, edges, one-rings and their maps.
fn mesh_bytes(m: &Mesh) -> usize {
    m.n_vertices() * (24 + 8 + 8) + m.n_faces() * (24 + 24 + 8) + m.edges().len() * (16 + 16) + 2 * 16 * m.edges().len()
}

/// Everything the Segmenter caches, as one budget (see [`crate::cache`]).
#[derive(Clone)]
enum Cached {
    Region(Arc<Region>),
    Symbolic(Arc<SymbolicSystem>),
    Solver(Arc<FieldSolver>),
}

/// Successive cuts on one mesh (METHOD.md 7): each stroke cuts the part that holds it, the field
/// computed on that part alone. Each part's numeric factor is kept (in a cache with a byte budget,
/// [`Segmenter::set_cache_budget`]), so every stroke after the first on a part, or after an undo,
/// is a low-rank update of it (METHOD.md 4, `field.rs`); [`Segmenter::prepare`] builds it ahead
/// of the first stroke. `Segmenter` is `Send`: a viewer may keep it on a worker thread.
pub struct Segmenter {
    mesh: Arc<Mesh>,
    pub params: Params,
    /// Applied to every proposed cut.
    pub boundary: Boundary,
    labels: Vec<usize>,
    n_parts: usize,
    /// The strokes of each accepted cut, in order.
    cuts: Vec<Vec<Vec<usize>>>,
    undo_stack: Vec<(Vec<usize>, usize, Vec<Vec<usize>>)>,
    redo_stack: Vec<(Vec<usize>, usize, Vec<Vec<usize>>)>,
    cache: LruCache<CacheKey, Cached>,
    solve_method: SolveMethod,
}

impl Segmenter {
    pub fn new(mesh: Arc<Mesh>, params: Params) -> Result<Self> {
        params.validate()?;
        let m = mesh.n_faces();
        Ok(Segmenter {
            mesh,
            params,
            boundary: Boundary::AsCut,
            labels: vec![0; m],
            n_parts: 1,
            cuts: Vec::new(),
            undo_stack: Vec::new(),
            redo_stack: Vec::new(),
            cache: LruCache::new(default_budget()),
            solve_method: SolveMethod::default(),
        })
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
    /// Low-rank update on a kept factor (default) or the fresh direct path for every stroke.
    pub fn set_solve_method(&mut self, method: SolveMethod) {
        if method != self.solve_method {
            self.solve_method = method;
            self.cache.clear();
        }
    }
    pub fn solve_method(&self) -> SolveMethod {
        self.solve_method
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
    /// The strokes of every accepted cut, in order (what a session file stores).
    pub fn cuts(&self) -> &[Vec<Vec<usize>>] {
        &self.cuts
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
        let cut_edge = mesh
            .edges()
            .iter()
            .zip(mesh.edge_faces())
            .map(|(&[a, b], ef)| {
                ef[1] == NO_FACE
                    && full
                        .edge_id(to_full[a], to_full[b])
                        .is_some_and(|e| full.edge_faces()[e][1] != NO_FACE)
            })
            .collect();
        let r = Arc::new(Region { key: key.clone(), mesh, to_full, from_full, cut_edge });
        let bytes = r.bytes(&self.mesh);
        self.cache.insert(CacheKey::Region(key), Cached::Region(r.clone()), bytes);
        Ok(r)
    }

    /// The region's solver for the current parameters, built (with the symbolic analysis shared
    /// across weight kinds) and factored if needed.
    fn solver(&mut self, region: &Region, progress: &Progress) -> Result<Arc<FieldSolver>> {
        let (kind, formulation) = (self.params.kind, self.params.formulation);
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
                s.set_method(self.solve_method);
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
        if self.solve_method == SolveMethod::Update && !solver.is_factored() {
            solver.factorize(progress)?;
            self.cache.resize(&skey, solver.bytes());
        }
        Ok(solver)
    }

    /// The edge-connected pieces of part `part`, each as its sorted face list.
    fn pieces(&self, part: usize) -> Vec<Vec<usize>> {
        let m = self.mesh.n_faces();
        let mut seen = vec![false; m];
        let mut out = Vec::new();
        for f0 in 0..m {
            if seen[f0] || self.labels[f0] != part {
                continue;
            }
            seen[f0] = true;
            let mut piece = vec![f0];
            let mut queue = VecDeque::from([f0]);
            while let Some(f) = queue.pop_front() {
                for g in self.mesh.face_neighbours(f) {
                    if !seen[g] && self.labels[g] == part {
                        seen[g] = true;
                        piece.push(g);
                        queue.push_back(g);
                    }
                }
            }
            piece.sort_unstable();
            out.push(piece);
        }
        out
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
            }
        }
        Ok(())
    }

    /// Re-scores an existing proposal for parameters that do not change the field (`n_isolines`,
    /// `score_sigma`, `t`, `exclude_ends`) without solving (METHOD.md 5-7 on the kept field), and
    /// with the Segmenter's current [`Boundary`]. Errors when `params` would change the field
    /// (weight kind or formulation).
    pub fn rescore(&self, seg: &Segmentation, params: &Params) -> Result<Segmentation> {
        params.validate()?;
        self.boundary.validate()?;
        let ctx = seg.context()?;
        if params.kind != ctx.kind || params.formulation != ctx.formulation {
            return Err(HarmsegError::InvalidParameter(
                "the weight kind and the formulation change the field: propose the cut again".into(),
            ));
        }
        let none = Progress::none();
        match &ctx.region {
            None => {
                let cut = cut_from_field(&ctx.mesh, ctx.field.clone(), &ctx.sub_strokes, params, &none)?;
                Ok(cut.seg)
            }
            Some((region, full)) => {
                if !Arc::ptr_eq(full, &self.mesh) {
                    return Err(HarmsegError::InvalidParameter(
                        "the segmentation was proposed on another mesh than this Segmenter's".into(),
                    ));
                }
                let cut = cut_from_field(
                    &region.mesh,
                    ctx.field.clone(),
                    &ctx.sub_strokes,
                    params,
                    &none,
                )?;
                finish_proposal(
                    &self.mesh,
                    region,
                    cut,
                    &seg.strokes,
                    &ctx.base_labels,
                    ctx.new_label,
                    self.boundary,
                    &none,
                )
            }
        }
    }

    /// Computes the cut one more stroke would make, without applying it.
    pub fn propose(&mut self, strokes: &[Vec<usize>]) -> Result<Segmentation> {
        self.propose_with(strokes, &Progress::none())
    }

    /// [`Segmenter::propose`], reporting each stage to `progress` and stopping with
    /// [`HarmsegError::Cancelled`] when it is cancelled (a cancelled proposal changes nothing but
    /// the caches).
    pub fn propose_with(&mut self, strokes: &[Vec<usize>], progress: &Progress) -> Result<Segmentation> {
        self.params.validate()?;
        self.boundary.validate()?;
        let full = self.mesh.clone();
        validate_strokes(&full, strokes)?;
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
        let grow = |seed: usize| -> Vec<bool> {
            let mut piece = vec![false; faces.len()];
            piece[seed] = true;
            let mut queue: VecDeque<usize> = VecDeque::from([seed]);
            while let Some(f) = queue.pop_front() {
                for g in full.face_neighbours(f) {
                    if !piece[g] && self.labels[g] == part {
                        piece[g] = true;
                        queue.push_back(g);
                    }
                }
            }
            piece
        };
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
        let solver = self.solver(&region, progress)?;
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
        let cut = binary_cut(&region.mesh, &solver, &sub_strokes, &self.params, progress)?;
        finish_proposal(&full, &region, cut, strokes, &self.labels, self.n_parts, self.boundary, progress)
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
        let old = std::mem::replace(&mut self.labels, seg.labels.clone());
        let strokes = self.cuts.last().cloned().unwrap_or_default();
        self.undo_stack.push((old, self.n_parts, strokes));
        self.cuts.push(seg.strokes.clone());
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
        self.undo_stack.clear();
        self.redo_stack.clear();
    }

    /// Undoes the last cut; false when there is none.
    pub fn undo(&mut self) -> bool {
        match self.undo_stack.pop() {
            Some((labels, n, _)) => {
                let cur = std::mem::replace(&mut self.labels, labels);
                let strokes = self.cuts.pop().unwrap_or_default();
                self.redo_stack.push((cur, self.n_parts, strokes));
                self.n_parts = n;
                true
            }
            None => false,
        }
    }

    /// Redoes the last undone cut; false when there is none.
    pub fn redo(&mut self) -> bool {
        match self.redo_stack.pop() {
            Some((labels, n, strokes)) => {
                let cur = std::mem::replace(&mut self.labels, labels);
                self.undo_stack.push((cur, self.n_parts, Vec::new()));
                self.cuts.push(strokes);
                self.n_parts = n;
                true
            }
            None => false,
        }
    }
}

/// A cut on a region, in full-mesh terms: the context, the refinement the Segmenter's
/// [`Boundary`] asks for, the labels, the field and the cut lines.
#[allow(clippy::too_many_arguments)]
fn finish_proposal(
    full: &Arc<Mesh>,
    region: &Arc<Region>,
    mut cut: BinaryCut,
    strokes: &[Vec<usize>],
    base_labels: &[usize],
    n_parts: usize,
    boundary: Boundary,
    progress: &Progress,
) -> Result<Segmentation> {
    // The context in full-mesh terms, so refinement labels land on the right faces.
    let ctx = match cut.seg.ctx.take() {
        Some(c) => Arc::new(CutContext {
            to_full_face: region.faces().to_vec(),
            base_labels: base_labels.to_vec(),
            new_label: n_parts,
            region: Some((region.clone(), full.clone())),
            ..Arc::try_unwrap(c).map_err(|_| HarmsegError::Failed("internal: shared cut context".into()))?
        }),
        None => return Err(HarmsegError::Failed("internal: cut without context".into())),
    };
    if boundary != Boundary::AsCut {
        progress.stage("refinement", 0.0)?;
    }
    let refinement = match boundary {
        Boundary::AsCut => None,
        Boundary::Optimize { levels, eta, lambda } => Some(Arc::new(ctx.optimize(levels, eta, lambda)?)),
        Boundary::Exact => Some(Arc::new(ctx.exact()?)),
    };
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
        strokes: strokes.to_vec(),
        refinement,
        ctx: Some(ctx),
        ..cut.seg
    })
}
