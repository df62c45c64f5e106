//! One binary cut (METHOD.md 5-7): the candidate isolines that cross every stroke, their scores,
//! the chosen (or picked) one and the start side; the boundary optimization and exact split of a
//! cut (METHOD.md 8) through the context it keeps.

use crate::error::{HarmsegError, Result};
use crate::field::{constraints_of_paths, stroke_path, FieldSolve, FieldSolver, OneRingSolver, SolveMethod, validate_strokes};
use super::isolines::{candidate_values, level_sets, Isoline};
use super::marks::CutInput;
use super::snap::{FaceGraph, SnapParams};
use crate::mesh::{Mesh, Region};
use super::params::{Boundary, Params};
use crate::progress::Progress;
use super::refine::{band, labels_to_parent, refine_band, split_exact, Refined};
use super::select::score_isolines;
use rustc_hash::FxHashMap;
use std::sync::Arc;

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
#[derive(Debug, Clone)]
pub(crate) struct CutContext {
    /// The (sub)mesh the field lives on, with its field and the chosen value.
    pub(crate) mesh: Arc<Mesh>,
    pub(crate) field: Vec<f64>,
    pub(crate) tau: f64,
    /// Stroke starts, ids of `mesh`.
    pub(crate) starts: Vec<usize>,
    /// The faces of the chosen isoline's counted components (ids of `mesh`).
    pub(crate) cut_faces: Vec<usize>,
    /// Full-mesh face id of each face of `mesh`.
    pub(crate) to_full_face: Arc<[usize]>,
    /// Full-mesh labels before the cut, and the label of the start side.
    pub(crate) base_labels: Arc<Vec<usize>>,
    pub(crate) new_label: usize,
    /// What [`crate::Segmenter::rescore`] needs: the strokes in `mesh`'s ids, the parameters that made
    /// the field, and the part it was computed on (`None` for [`segment`]'s whole-mesh cut).
    pub(crate) sub_strokes: Vec<Vec<usize>>,
    /// Their paths along the edges ([`stroke_paths`]).
    pub(crate) sub_paths: Arc<[Vec<usize>]>,
    /// The side marks in `mesh`'s ids.
    pub(crate) sub_inside: Vec<Vec<usize>>,
    pub(crate) sub_outside: Vec<Vec<usize>>,
    pub(crate) params: Params,
    /// The boundary mode the cut was finished with.
    pub(crate) boundary: Boundary,
    /// The part and the full mesh it belongs to.
    pub(crate) region: Option<(Arc<Region>, Arc<Mesh>)>,
    /// `mesh`'s face graph for the snapping cut, when the Segmenter keeps it (else built there).
    pub(crate) face_graph: Option<Arc<FaceGraph>>,
    /// The Segmenter that proposed the cut (its unique id), 0 for [`segment`]'s: a Segmenter
    /// accepts, re-scores and re-rows only its own proposals.
    pub(crate) owner: u64,
}

/// One cut: the labels, the field and the candidates' table (the paper's Table 1).
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// One label per face, 0-based and contiguous.
    pub labels: Vec<usize>,
    /// 0-based index of the candidate that makes the cut: the score's choice, or the row the
    /// user picked ([`crate::Segmenter::choose_row`]).
    pub chosen: usize,
    /// 0-based index of the candidate the score chose (METHOD.md 6-7), whatever was picked.
    pub best: usize,
    /// The row the user picked instead of the score's choice, if any.
    pub picked: Option<usize>,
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
    /// The side marks of this cut (vertex ids of the mesh it was asked on): faces around
    /// `inside` marks are on the new part, around `outside` marks on the rest.
    pub inside: Vec<Vec<usize>>,
    pub outside: Vec<Vec<usize>>,
    /// The optimized or exactly split boundary, when the Segmenter's [`Boundary`] asks for one.
    pub refinement: Option<Arc<Refinement>>,
    /// True for a preview ([`crate::Segmenter::preview`]): the field came from the part's coarse
    /// proxy. A preview shows where the cut will go; it cannot be accepted.
    pub preview: bool,
    pub(crate) ctx: Option<Arc<CutContext>>,
}

/// Parts with at least this many faces trace their candidate level sets in parallel. Measured
/// (later strokes, alternated rounds in one process): on PSB 161 (27,648 faces) 5.02-5.14 ms
/// against 5.21-5.37 ms on one thread, on PSB 143 (18.5k) 3.67 against 3.86 ms, on PSB 83 (12.7k)
/// 1.54 against 1.60 ms; on PSB 341 (3.3k) the same (docs/BENCHMARKS.md, "The two-ring route's
/// solves on two threads").
const PARALLEL_LEVEL_SETS_FROM: usize = 10_000;

/// The binary cut on one (sub)mesh.
#[derive(Clone)]
pub(crate) struct BinaryCut {
    /// The start side of each face; empty when [`Sides::Later`] left it to
    /// [`BinaryCut::field_side`].
    pub(crate) start_side: Vec<bool>,
    pub(crate) seg: Segmentation,
}

/// Whether [`cut_from_field`] labels the faces (the field's start side, METHOD.md 7) and fills
/// the context's maps for the whole mesh, or leaves both to the Segmenter's proposal, which maps
/// them to the full mesh and usually replaces the side by the snapping cut's: at 885k vertices
/// the flood and the face-long buffers cost about 40 ms per stroke.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sides {
    Here,
    Later,
}

impl BinaryCut {
    /// The start side of METHOD.md 7: the faces above the chosen level connected to a stroke's
    /// start. An error when it leaves one side empty.
    pub(crate) fn field_side(mesh: &Mesh, u: &[f64], tau: f64, starts: &[usize]) -> Result<Vec<bool>> {
        let start_side = connected_to_starts(mesh, above_level(mesh, u, tau), starts);
        let n_start = start_side.iter().filter(|&&s| s).count();
        if n_start == 0 || n_start == start_side.len() {
            return Err(HarmsegError::Failed(format!("the chosen isoline (u = {tau}) leaves one side of the cut empty")));
        }
        Ok(start_side)
    }

    /// [`BinaryCut::field_side`]'s refusal alone, mostly without its flood: the side is empty
    /// when no face around a start lies above the level, and it can be every face only when no
    /// face lies below it (then the flood decides). [`Sides::Later`] refuses the same strokes.
    fn check_field_side(mesh: &Mesh, u: &[f64], tau: f64, starts: &[usize]) -> Result<()> {
        let high = above_level(mesh, u, tau);
        if starts.iter().flat_map(|&p| mesh.vertex_faces(p)).any(high) && !(0..mesh.n_faces()).all(high) {
            return Ok(());
        }
        Self::field_side(mesh, u, tau, starts).map(|_| ())
    }
}

/// The field of `input` on `mesh` (its strokes, and its marks with [`Params::marks_in_field`])
/// and the binary cut of METHOD.md 5-7 on it; the marks are kept in the context for the
/// snapping cut.
pub(crate) fn binary_cut(
    mesh: &Arc<Mesh>,
    solver: &dyn FieldSolve,
    input: &CutInput,
    paths: &Arc<[Vec<usize>]>,
    params: &Params,
    sides: Sides,
    progress: &Progress,
) -> Result<BinaryCut> {
    params.validate()?;
    let constraints = field_constraints(input, paths, params)?;
    let u = solver.solve_with(&constraints, params.formulation, progress)?;
    cut_from_field(mesh, u, input, paths, params, None, sides, progress)
}

/// The path along the edges of each stroke ([`stroke_path`]), checked.
pub(crate) fn stroke_paths(mesh: &Mesh, strokes: &[Vec<usize>]) -> Result<Arc<[Vec<usize>]>> {
    validate_strokes(mesh, strokes)?;
    strokes.iter().map(|st| stroke_path(mesh, st)).collect::<Result<Vec<_>>>().map(Into::into)
}

/// The constrained vertices of `input`'s field on `mesh` (METHOD.md 4): its strokes' paths, and
/// its marks with [`Params::marks_in_field`].
pub(crate) fn field_constraints(input: &CutInput, paths: &[Vec<usize>], params: &Params) -> Result<Vec<crate::field::Constraint>> {
    // The marks were checked on the full mesh by the Segmenter (a part's ids map one to one), and
    // the snapping cut checks them again on its own entry.
    let mut constraints = constraints_of_paths(&input.strokes, paths, params.end_fraction)?;
    if params.marks_in_field && input.has_marks() {
        constraints.retain(|c| {
            !input.inside.iter().chain(&input.outside).any(|mk| mk.contains(&c.0))
        });
        for (value, marks) in [(1.0, &input.inside), (0.0, &input.outside)] {
            for &v in marks.iter().flatten() {
                if !constraints.iter().any(|c| c.0 == v) {
                    constraints.push((v, value));
                }
            }
        }
    }
    Ok(constraints)
}

/// METHOD.md 5-7 on a solved field: candidates, scores, the chosen isoline (or the candidate
/// `row` the user picked) and the binary cut. Side marks do not change the level (measured in
/// docs/EVALUATION.md, "Side marks"); they are kept in the context for the snapping cut.
pub(crate) fn cut_from_field(
    mesh: &Arc<Mesh>,
    u: Vec<f64>,
    input: &CutInput,
    paths: &Arc<[Vec<usize>]>,
    params: &Params,
    row: Option<usize>,
    sides: Sides,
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
    let strokes = &input.strokes[..];
    let mut edge_strokes: FxHashMap<usize, Vec<usize>> = FxHashMap::default();
    if paths.len() != strokes.len() {
        return Err(HarmsegError::Failed("internal: one path per stroke expected".into()));
    }
    for (s, path) in paths.iter().enumerate() {
        for e in path.windows(2).filter_map(|w| mesh.edge_id(w[0], w[1])) {
            edge_strokes.entry(e).or_default().push(s);
        }
    }
    let mut values = Vec::new();
    let mut radii = Vec::new();
    let mut cuts: Vec<Vec<Isoline>> = Vec::new();
    let taus = candidate_values(params.n_isolines);
    progress.stage("isolines", 0.0)?;
    // The level sets are independent: on a large part they are traced on all cores.
    let sets = level_sets(mesh, &u, &taus, mesh.n_faces() >= PARALLEL_LEVEL_SETS_FROM);
    progress.stage("isolines", 1.0)?;
    for (&tau, set) in taus.iter().zip(sets) {
        let mut crossed = vec![false; strokes.len()];
        let mut length = 0.0;
        let mut counted = Vec::new();
        // Every component counts, open ones ending on an earlier cut included (METHOD.md 7).
        for comp in set {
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
    let best = sc.chosen;
    if let Some(r) = row {
        if r >= values.len() {
            return Err(HarmsegError::InvalidParameter(format!(
                "row {r} does not exist: the cut has {} candidates (rows 0..{})",
                values.len(),
                values.len() - 1
            )));
        }
        sc.chosen = r;
    }
    let tau = values[sc.chosen];

    let starts: Vec<usize> = strokes.iter().map(|st| st[0]).collect();
    let m = mesh.n_faces();
    let (start_side, labels, to_full_face, base_labels) = match sides {
        Sides::Here => {
            let start_side = BinaryCut::field_side(mesh, &u, tau, &starts)?;
            let labels = start_side.iter().map(|&s| s as usize).collect();
            (start_side, labels, (0..m).collect(), vec![0; m])
        }
        Sides::Later => {
            BinaryCut::check_field_side(mesh, &u, tau, &starts)?;
            (Vec::new(), Vec::new(), Arc::from([]), Vec::new())
        }
    };
    let cut_lines = cuts.swap_remove(sc.chosen);
    let ctx = CutContext {
        mesh: mesh.clone(),
        field: u.clone(),
        tau,
        starts,
        cut_faces: cut_lines.iter().flat_map(|l| l.faces.iter().copied()).collect(),
        to_full_face,
        base_labels: Arc::new(base_labels),
        new_label: 1,
        sub_strokes: strokes.to_vec(),
        sub_paths: paths.clone(),
        sub_inside: input.inside.clone(),
        sub_outside: input.outside.clone(),
        params: params.clone(),
        boundary: Boundary::AsCut,
        region: None,
        face_graph: None,
        owner: 0,
    };
    Ok(BinaryCut {
        start_side,
        seg: Segmentation {
            labels,
            chosen: sc.chosen,
            best,
            picked: row,
            values,
            radii,
            centreness: sc.centreness,
            concavity: sc.concavity,
            score: sc.score,
            field: u,
            cut: cut_lines,
            strokes: strokes.to_vec(),
            inside: input.inside.clone(),
            outside: input.outside.clone(),
            refinement: None,
            preview: false,
            ctx: Some(Arc::new(ctx)),
        },
    })
}

/// Whether face `f` lies on the start side of level `tau`: the mean of its corners' `u` at or
/// above it (METHOD.md 7).
fn above_level<'a>(mesh: &'a Mesh, u: &'a [f64], tau: f64) -> impl Fn(usize) -> bool + Sync + Copy + 'a {
    move |f| {
        let t = mesh.faces()[f];
        (u[t[0]] + u[t[1]] + u[t[2]]) / 3.0 >= tau
    }
}

/// The faces with `high(f)` connected through such faces to a face that uses a stroke start
/// (METHOD.md 7's start side).
pub(crate) fn connected_to_starts(mesh: &Mesh, high: impl Fn(usize) -> bool + Sync, starts: &[usize]) -> Vec<bool> {
    // The faces around each start, from its one-ring (not a pass over every face).
    let seeds = starts.iter().flat_map(|&p| mesh.vertex_faces(p));
    mesh.flood_faces(seeds, high)
}

impl CutContext {
    /// Labels of the full mesh from a start side on a refined (sub)mesh.
    fn finish(&self, r: Refined, start: Vec<bool>) -> Refinement {
        let part_label = |sub_face: usize| self.base_labels[self.to_full_face[sub_face]];
        let labels: Vec<usize> =
            start.iter().zip(&r.parent_face).map(|(&s, &p)| if s { self.new_label } else { part_label(p) }).collect();
        let on_sub = labels_to_parent(&r, &labels, self.mesh.n_faces());
        let mut original_labels = self.base_labels.to_vec();
        for (sf, &l) in on_sub.iter().enumerate() {
            original_labels[self.to_full_face[sf]] = l;
        }
        let parent_face = r.parent_face.iter().map(|&p| self.to_full_face[p]).collect();
        Refinement { mesh: r.mesh, labels, field: r.field, parent_face, original_labels }
    }

    /// METHOD.md 8.1-8.2 on this cut.
    pub(crate) fn optimize(&self, levels: usize, eta: f64, lambda: f64) -> Result<Refinement> {
        Boundary::Optimize { levels, eta, lambda }.validate()?;
        let r = refine_band(&self.mesh, &self.field, self.tau, levels)?;
        let m = &r.mesh;
        let side = connected_to_starts(m, above_level(m, &r.field, self.tau), &self.starts);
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
        let opt = super::boundary::optimize_boundary(m, &r.field, self.tau, &b, &side, eta, lambda)?;
        // Keep the start side connected to the strokes' starts.
        let start = connected_to_starts(m, |f| opt[f], &self.starts);
        if !start.iter().any(|&x| x) || start.iter().all(|&x| x) {
            return Err(HarmsegError::Failed("the optimized boundary leaves one side empty".into()));
        }
        Ok(self.finish(r, start))
    }

    /// The snapping cut ([`crate::cut::snap`]) of this cut's field at its level, with its strokes and
    /// marks: the start side, one flag per face of `mesh`.
    pub(crate) fn snap(&self, p: &SnapParams) -> Result<Vec<bool>> {
        let input = CutInput {
            strokes: self.sub_strokes.clone(),
            inside: self.sub_inside.clone(),
            outside: self.sub_outside.clone(),
        };
        let h = p.band / (self.params.n_isolines + 1) as f64;
        super::snap::snap_cut_on(&self.mesh, self.face_graph.as_deref(), &self.field, self.tau, h, &input, p)
    }

    /// METHOD.md 8.3 on this cut.
    pub(crate) fn exact(&self) -> Result<Refinement> {
        let (r, above) = split_exact(&self.mesh, &self.field, self.tau)?;
        let start = connected_to_starts(&r.mesh, |f| above[f], &self.starts);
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

    /// The parameters the cut was made with (`None` for a segmentation built by hand).
    pub fn params(&self) -> Option<&Params> {
        self.ctx.as_deref().map(|c| &c.params)
    }

    /// The boundary mode the cut was finished with ([`Boundary::AsCut`] for [`segment`]'s).
    pub fn boundary(&self) -> Boundary {
        self.ctx.as_deref().map_or(Boundary::AsCut, |c| c.boundary)
    }

    /// The level set of every candidate (one list per row of the table, in the order of
    /// `values`), as line segments on the mesh: what a viewer draws for the rows (METHOD.md 5).
    /// Only the part that was cut carries the field, so the lines lie on it.
    pub fn candidate_segments(&self) -> Result<Vec<Vec<[[f64; 3]; 2]>>> {
        let ctx = self.context()?;
        let sets = level_sets(&ctx.mesh, &ctx.field, &self.values, ctx.mesh.n_faces() >= PARALLEL_LEVEL_SETS_FROM);
        Ok(sets
            .into_iter()
            .map(|set| {
                let mut segs = Vec::new();
                for line in set {
                    let p = &line.points;
                    let n = p.len();
                    let m = if line.closed { n } else { n.saturating_sub(1) };
                    segs.extend((0..m).map(|i| [p[i], p[(i + 1) % n]]));
                }
                segs
            })
            .collect())
    }

    pub(crate) fn context(&self) -> Result<&CutContext> {
        self.ctx.as_deref().ok_or_else(|| {
            HarmsegError::InvalidParameter("this segmentation carries no field to refine (it was built by hand)".into())
        })
    }
}

/// METHOD.md 5-7 on a field computed elsewhere (e.g. by an approximate solver being compared
/// with the exact one): candidates, scores, the chosen isoline and the binary cut of the whole
/// mesh, as [`segment`] gives them for its own field.
pub fn cut_of_field(mesh: &Arc<Mesh>, field: Vec<f64>, strokes: &[Vec<usize>], params: &Params) -> Result<Segmentation> {
    validate_strokes(mesh, strokes)?;
    let paths = stroke_paths(mesh, strokes)?;
    Ok(cut_from_field(mesh, field, &CutInput::new(strokes.to_vec()), &paths, params, None, Sides::Here, &Progress::none())?.seg)
}

/// One binary cut of the whole mesh with all `strokes` constraining one field (METHOD.md 4-7).
/// Labels: 1 on the strokes' start side, 0 on the end side. The result keeps what
/// [`Segmentation::optimize_boundary`] and [`Segmentation::split_exact`] need.
pub fn segment(mesh: &Arc<Mesh>, strokes: &[Vec<usize>], params: &Params) -> Result<Segmentation> {
    params.validate()?;
    let paths = stroke_paths(mesh, strokes)?;
    let none = Progress::none();
    let n = mesh.n_vertices();
    // The Segmenter's automatic route: the one-ring factor on large meshes where it applies (the
    // two-ring solver if its matrix is not positive definite); else one stroke takes the fresh
    // path (a new solver's default), which factors once, as the update would.
    if SolveMethod::Auto.route(n, params.kind, params.formulation)? == SolveMethod::OneRing {
        match OneRingSolver::with_progress(mesh, params.kind, &none) {
            Ok(solver) => return Ok(binary_cut(mesh, &solver, &CutInput::new(strokes.to_vec()), &paths, params, Sides::Here, &none)?.seg),
            Err(e @ HarmsegError::Cancelled) => return Err(e),
            Err(_) => {}
        }
    }
    let solver = FieldSolver::new(mesh, params.kind, params.formulation)?;
    Ok(binary_cut(mesh, &solver, &CutInput::new(strokes.to_vec()), &paths, params, Sides::Here, &none)?.seg)
}
