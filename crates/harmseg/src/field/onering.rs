//! The least-squares field (METHOD.md 4) through a factor of the *one-ring* Laplacian, exact to
//! rounding, for symmetric edge weights (uniform, cotangent) (issue 8 item 4; docs/BENCHMARKS.md
//! "A million vertices: routes measured").
//!
//! With symmetric weights the row-normalized Laplacian is `L = D^-1 K`, `K = D - W` symmetric
//! positive semidefinite (the weighted graph Laplacian; for cotangent weights the P1 stiffness
//! matrix), so `L^T L = K D^-2 K`. With `M = K + mu sum_k e_rk e_rk^T` (`r_k` the vertex of largest `d` in
//! component `k`, `mu` the mean of `D`), `M` is positive definite and
//! `M D^-2 M = K D^-2 K + sum_k [e_rk a_k] [[mu^2 / d_rk^2, mu], [mu, 0]] [e_rk a_k]^T`,
//! `a_k = K e_rk / d_rk^2`. So the stroke system `A = L^T L + W^2 sum_c e_c e_c^T` is
//! `B + U S U^T` with `B = M D^-2 M`, `B^-1 = M^-1 D^2 M^-1`: one sparse Cholesky of the one-ring
//! `M` (a third of the two-ring `L^T L`'s factor entries on the subdivided PSB 161) serves every
//! stroke, and a stroke is the Woodbury system of [`crate::field::solver`] with the columns `e_c` of the
//! constrained vertices and `e_rk, a_k` of the components they lie in; `Y = D M^-1 U`,
//! `G = Y^T Y`, `u = M^-1 D Y w`, then iterative refinement against `L^T L` applied through `L`.
//! `Y` and the solves stay in the factor's (fill-reducing) order, `G` does not depend on the
//! order of the rows, and only the field is permuted back, once: at 885k vertices, permuting the
//! n-by-14 `Y` (the cap of 6 path vertices per stroke end then) back and copying it took 250 ms
//! of a 1.1 s solve.

use crate::error::{HarmsegError, Result};
use super::constraints::Constraint;
use super::formulation::{FieldSolve, Formulation};
use crate::mesh::Mesh;
use crate::progress::Progress;
use super::weights::{edge_weight_values, WeightKind};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::simplicial::SimplicialLltRef;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering};
use faer::perm::PermRef;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::reborrow::ReborrowMut;
use faer::{Conj, Mat, MatMut, MatRef, Par, Side};

/// The factor of the one-ring `M` of one mesh and symmetric weight kind (see the module's doc).
pub struct OneRingSolver {
    n: usize,
    /// `K` (symmetric, full CSC; also its CSR).
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    kval: Vec<f64>,
    /// `D` (the weights' row sums).
    d: Vec<f64>,
    /// `D` in the factor's order (the Woodbury columns are kept in that order).
    dp: Vec<f64>,
    mu: f64,
    symbolic: SymbolicCholesky<usize>,
    factor: Vec<f64>,
    /// The supernode of each permuted row (empty for a simplicial factor), for the sparse forward
    /// solves of the constraints' columns.
    super_of_row: Vec<u32>,
    /// The elimination tree split between two threads for the full solve of each stroke's field,
    /// from [`super::kernels::PARALLEL_FROM`] vertices (`None` below, or for a tree that does not
    /// split).
    split: Option<super::kernels::TreeSplit>,
    component_root: Vec<usize>,
    vertex_component: Vec<usize>,
    /// `D M^-1 [e_r a]` of each component's root, in the factor's order, kept (stroke-independent) when the mesh has
    /// at most [`CACHED_COMPONENTS`] components.
    root_y: Vec<Mat<f64>>,
    /// Iterative refinement steps (at most; each stops early once converged).
    pub refine_steps: usize,
}

/// Below this many vertices one step of iterative refinement against `L^T L` (applied through
/// `L`) follows the solve, from it none (a step costs two more solves: 0.6 s at 885k). Measured
/// (docs/BENCHMARKS.md, "The automatic choice"): without refinement the field is within 3e-7 of
/// the two-ring field on the PSB dev set (228 strokes of tests/onering.rs), 1.3e-9 at 55k and
/// 4.3e-8 at 221k vertices (PSB 161 loop-subdivided), 3.5e-7 at 885k; one step brings the dev
/// set to 2.1e-8 (a second changes nothing: the two-ring field's own rounding), the cut is the
/// same either way.
pub(crate) const NO_REFINE_FROM: usize = 500_000;

/// Meshes with at most this many connected components keep their roots' solved columns.
pub(crate) const CACHED_COMPONENTS: usize = 4;

/// Whether `kind`'s weights are symmetric (`w_ij = w_ji`): uniform and cotangent, not concavity.
/// Both are one value per edge (`edge_weight_values`), so they agree to the bit, which the
/// assembly relies on ([`column_entries`] fills each column from its own vertex's row alone); a
/// kind added here must be too.
fn symmetric(kind: WeightKind) -> bool {
    matches!(kind, WeightKind::Uniform | WeightKind::Cotangent)
}

/// The rows and values of `K = D - W` by columns (`col_ptr[i] = offs[i] + i`: `N(i)` and the
/// diagonal, in ascending order), filled in blocks of vertices on all threads.
fn column_entries(mesh: &Mesh, col_ptr: &[usize], w: &[f64], d: &[f64]) -> (Vec<usize>, Vec<f64>) {
    use rayon::prelude::*;
    const BLOCK: usize = 16_384;
    let n = mesh.n_vertices();
    let offs = mesh.neighbour_offsets();
    let mut row_idx = vec![0usize; col_ptr[n]];
    let mut kval = vec![0.0f64; col_ptr[n]];
    let mut blocks = Vec::with_capacity(n.div_ceil(BLOCK));
    let (mut rows, mut vals) = (row_idx.as_mut_slice(), kval.as_mut_slice());
    for lo in (0..n).step_by(BLOCK) {
        let hi = (lo + BLOCK).min(n);
        let len = col_ptr[hi] - col_ptr[lo];
        let (r, rest_r) = std::mem::take(&mut rows).split_at_mut(len);
        let (v, rest_v) = std::mem::take(&mut vals).split_at_mut(len);
        (rows, vals) = (rest_r, rest_v);
        blocks.push((lo..hi, r, v));
    }
    blocks.into_par_iter().for_each(|(range, rows, vals)| {
        let base = col_ptr[range.start];
        for i in range {
            let (wi, nb) = (&w[offs[i]..offs[i + 1]], mesh.neighbours(i));
            let at = col_ptr[i] - base;
            let (rows, vals) = (&mut rows[at..at + nb.len() + 1], &mut vals[at..at + nb.len() + 1]);
            // The diagonal goes before the first neighbour above `i`.
            let diag = nb.partition_point(|&j| j < i);
            for (slot, (&j, &wij)) in nb.iter().zip(wi).enumerate() {
                let k = slot + usize::from(slot >= diag);
                rows[k] = j;
                vals[k] = -wij;
            }
            rows[diag] = i;
            vals[diag] = d[i];
        }
    });
    (row_idx, kval)
}

/// `M` and what the solver keeps of its assembly, between the ordering and the factorization.
struct Assembled {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    kval: Vec<f64>,
    /// `M`'s values (`K` plus `mu` at each component's root), in `K`'s pattern.
    mval: Vec<f64>,
    d: Vec<f64>,
    mu: f64,
    vertex_component: Vec<usize>,
    component_root: Vec<usize>,
    pattern: SymbolicSparseColMat<usize>,
}

fn oom<E>(_: E) -> HarmsegError {
    HarmsegError::Failed("out of memory for the one-ring Cholesky factor".into())
}

impl OneRingSolver {
    /// Assembles `K`, orders it (AMD, or nested dissection from
    /// [`super::ordering::DISSECTION_FROM`] vertices) and factors `M`. Errors when the weights
    /// are not symmetric (concavity weights: use the two-ring [`crate::FieldSolver`]) or a
    /// vertex's weights do not sum to a positive number.
    pub fn new(mesh: &Mesh, kind: WeightKind) -> Result<Self> {
        Self::with_progress(mesh, kind, &Progress::none())
    }

    /// Whether this route can solve `formulation` with `kind` weights: the least-squares field
    /// with symmetric weights (uniform, cotangent), not the paper's concavity weights.
    pub fn supports(kind: WeightKind, formulation: Formulation) -> bool {
        matches!(formulation, Formulation::LeastSquares { .. }) && symmetric(kind)
    }

    /// [`OneRingSolver::new`], reporting "weights", "assembly", "ordering" and "factorization" to
    /// `progress` (the stages of [`crate::FieldSolver`]) and stopping with
    /// [`HarmsegError::Cancelled`] between them.
    pub fn with_progress(mesh: &Mesh, kind: WeightKind, progress: &Progress) -> Result<Self> {
        Self::with_beside(mesh, kind, progress, || ()).0
    }

    /// [`OneRingSolver::with_progress`], running `beside` on a second thread from faer's symbolic
    /// analysis (single-threaded) on, where a large part leaves that thread idle: from
    /// [`super::ordering::DISSECTION_FROM`] vertices the dissection has both threads just before.
    /// The numeric factorization starts as soon as the analysis ends and takes the second thread
    /// back when `beside` is done. `Segmenter::prepare` builds the snapping cut's face graph there
    /// (docs/BENCHMARKS.md, "prepare at 885k: the idle thread of the symbolic analysis"). On a
    /// smaller part `beside` runs after the solver is built. Its result is `None` when the solver
    /// stopped before it ran (cancelled, or an error).
    pub fn with_beside<T: Send>(mesh: &Mesh, kind: WeightKind, progress: &Progress, beside: impl FnOnce() -> T + Send) -> (Result<Self>, Option<T>) {
        let mut beside = Some(beside);
        let mut out = None;
        let s = Self::build(mesh, kind, progress, &mut |f: &mut (dyn FnMut() + Send)| {
            let b = beside.take();
            let ((), r) = rayon::join(f, || b.map(|b| b()));
            out = r;
        });
        if let Some(b) = beside {
            // Not run beside anything: small parts, or the solver stopped before the analysis.
            if s.is_ok() {
                out = Some(b());
            }
        }
        (s, out)
    }

    /// The body of [`OneRingSolver::with_beside`]: `beside(f)` runs `f` (faer's symbolic analysis,
    /// the factor's lower columns and the numeric factorization, from
    /// [`super::ordering::DISSECTION_FROM`] vertices) beside the caller's work.
    fn build(mesh: &Mesh, kind: WeightKind, progress: &Progress, beside: &mut dyn FnMut(&mut (dyn FnMut() + Send))) -> Result<Self> {
        let n = mesh.n_vertices();
        if !symmetric(kind) {
            return Err(HarmsegError::InvalidParameter(format!(
                "the one-ring solver needs symmetric weights (uniform or cotangent), not {kind:?}"
            )));
        }
        progress.stage("weights", 0.0)?;
        let w = edge_weight_values(mesh, kind)?;
        progress.stage("assembly", 0.0)?;
        let offs = mesh.neighbour_offsets();
        let d = super::laplacian::weight_sums(mesh, kind, &w)?;
        // `K`'s full pattern, column `i` the sorted `N(i)` and `i` itself. Uniform and cotangent
        // weights are one value per edge (`edge_weight_values`), so `w_ij = w_ji` to the bit and
        // `K` is symmetric by construction: the columns are filled on all threads, each from its
        // own vertex's row of `w`.
        let col_ptr: Vec<usize> = (0..=n).map(|i| offs[i] + i).collect();
        let (row_idx, kval) = column_entries(mesh, &col_ptr, &w, &d);
        let vertex_component = mesh.vertex_component().to_vec();
        // Each component's root is its vertex of largest `d`: the root's correction has the
        // entry `mu^2 / d_r^2`, which a vertex of tiny `d` (a sliver's corner) would blow up and
        // with it the Woodbury system's condition (PSB 343 cut twice: the lowest vertex, d = 6.9e-3
        // against a mean of ~1, left 4e-2 of the field, and refinement diverged).
        let mut component_root = vec![usize::MAX; mesh.n_components()];
        for (v, &c) in vertex_component.iter().enumerate() {
            if component_root[c] == usize::MAX || d[v] > d[component_root[c]] {
                component_root[c] = v;
            }
        }
        let mu = d.iter().sum::<f64>() / n.max(1) as f64;
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr.clone(), None, row_idx.clone());
        progress.stage("ordering", 0.0)?;
        // From DISSECTION_FROM vertices nested dissection on both threads (0.5-1.2 s at 885k,
        // and a factor of 16.6 G multiply-adds) rather than AMD (1.5-2.0 s, 57 G):
        // docs/BENCHMARKS.md.
        let nd = (n >= super::ordering::DISSECTION_FROM)
            .then(|| super::ordering::dissection_then_amd(n, &col_ptr, &row_idx, super::ordering::SOLVER_LEAF));
        let ordering = match &nd {
            Some((fwd, inv)) => SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, n)),
            None => SymmetricOrdering::Amd,
        };
        let mut mval = kval.clone();
        for &r in &component_root {
            let p = (col_ptr[r]..col_ptr[r + 1]).find(|&p| row_idx[p] == r).unwrap();
            mval[p] += mu;
        }
        let a = Assembled { n, col_ptr, row_idx, kval, mval, d, mu, vertex_component, component_root, pattern };
        let analyse = |a: &Assembled| {
            factorize_symbolic_cholesky(a.pattern.as_ref(), Side::Lower, ordering, Default::default())
                .map_err(|e| HarmsegError::Failed(format!("symbolic Cholesky analysis failed: {e:?}")))
        };
        match &nd {
            // With the dissection's order, the threaded factorization's lower columns need only
            // that order: they are permuted beside the symbolic analysis (single-threaded). The
            // caller's `beside` work runs beside both and then beside the numeric factorization,
            // which takes the second thread back when it is done.
            Some((fwd, inv)) if n >= super::kernels::PARALLEL_FROM => {
                let (mut a, mut out) = (Some(a), None);
                beside(&mut || {
                    let Some(a) = a.take() else { return };
                    let (symbolic, lower) =
                        rayon::join(|| analyse(&a), || super::factor::LowerColumns::permuted(&a.col_ptr, &a.row_idx, &a.mval, fwd, inv));
                    out = Some(symbolic.and_then(|symbolic| {
                        // faer keeps a custom order as it is; were it ever to change it, the
                        // columns are permuted again there.
                        let same = symbolic.perm().is_some_and(|p| p.arrays().0 == fwd.as_slice());
                        Self::factorize(a, symbolic, Some(lower).filter(|_| same), progress)
                    }));
                });
                out.unwrap_or_else(|| Err(HarmsegError::Failed("internal: the factorization did not run".into())))
            }
            _ => {
                let symbolic = analyse(&a)?;
                drop(nd);
                Self::factorize(a, symbolic, None, progress)
            }
        }
    }

    /// The numeric factorization of `a`'s `M` by `symbolic` (with `lower`, its lower columns in
    /// the factor's order, when they were permuted beforehand), and the solver.
    fn factorize(a: Assembled, symbolic: SymbolicCholesky<usize>, lower: Option<super::factor::LowerColumns>, progress: &Progress) -> Result<Self> {
        let Assembled { n, col_ptr, row_idx, kval, mval, d, mu, vertex_component, component_root, pattern } = a;
        progress.stage("factorization", 0.0)?;
        let super_of_row = super::kernels::supernode_of_rows(&symbolic, n);
        let split = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) if n >= super::kernels::PARALLEL_FROM => super::kernels::TreeSplit::new(sn),
            _ => None,
        };
        let not_pd = |e: String| HarmsegError::Failed(format!("the one-ring matrix is not positive definite ({e})"));
        let factor = match (symbolic.raw(), symbolic.perm()) {
            // From PARALLEL_FROM vertices, on all threads by the elimination tree (field/factor.rs),
            // into fresh memory that the threads fault in as they write it.
            (SymbolicCholeskyRaw::Supernodal(sn), Some(perm)) if n >= super::kernels::PARALLEL_FROM && super_of_row.len() == n => {
                let (fwd, inv) = perm.arrays();
                let lower = lower.unwrap_or_else(|| super::factor::LowerColumns::permuted(&col_ptr, &row_idx, &mval, fwd, inv));
                let mut factor = crate::memory::reserved(symbolic.len_val()).map_err(oom)?;
                super::factor::factorize_into(sn, &super_of_row, &lower, true, &mut factor).map_err(|e| not_pd(format!("pivot {}", e.0)))?;
                factor
            }
            _ => {
                let mut factor = crate::memory::zeroed(symbolic.len_val()).map_err(oom)?;
                let mat = SparseColMatRef::new(pattern.as_ref(), &mval);
                let mut buf = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())).map_err(oom)?;
                symbolic
                    .factorize_numeric_llt(&mut factor, mat, Side::Lower, Default::default(), Par::Seq, MemStack::new(&mut buf), Default::default())
                    .map_err(|e| not_pd(format!("{e:?}")))?;
                factor
            }
        };
        let refine_steps = if n < NO_REFINE_FROM { 1 } else { 0 };
        let dp = match symbolic.perm() {
            Some(p) => p.arrays().0.iter().map(|&v| d[v]).collect(),
            None => d.clone(),
        };
        let mut s = OneRingSolver {
            n,
            col_ptr,
            row_idx,
            kval,
            d,
            dp,
            mu,
            symbolic,
            factor,
            super_of_row,
            split,
            component_root,
            vertex_component,
            root_y: Vec::new(),
            refine_steps,
        };
        if s.component_root.len() <= CACHED_COMPONENTS {
            s.root_y = (0..s.component_root.len()).map(|c| s.root_columns(c)).collect::<Result<_>>()?;
        }
        progress.stage("factorization", 1.0)?;
        Ok(s)
    }

    pub fn n_vertices(&self) -> usize {
        self.n
    }

    /// Approximate heap size in bytes (the factor, `K`, the ordering and the kept root columns).
    pub fn bytes(&self) -> usize {
        let n = self.n;
        8 * (self.factor.len() + 2 * self.kval.len() + self.col_ptr.len() + 4 * n)
            + 4 * self.super_of_row.len()
            + 8 * 7 * n
            + self.root_y.iter().map(|y| 8 * y.nrows() * y.ncols()).sum::<usize>()
    }

    /// The factor's permutation as `(fwd, inv)`: the vertex at position `k` of the factor's order
    /// is `fwd[k]`, vertex `v` sits at `inv[v]` (`None`: the identity).
    fn perm(&self) -> Option<(&[usize], &[usize])> {
        self.symbolic.perm().map(|p| p.arrays())
    }

    /// Vertex `v`'s position in the factor's order.
    fn position(&self, v: usize) -> usize {
        self.perm().map_or(v, |(_, inv)| inv[v])
    }

    /// `x` (one value per vertex) in the factor's order, as a column.
    fn to_factor_order(&self, x: &[f64]) -> Mat<f64> {
        match self.perm() {
            Some((fwd, _)) => Mat::from_fn(self.n, 1, |k, _| x[fwd[k]]),
            None => Mat::from_fn(self.n, 1, |k, _| x[k]),
        }
    }

    /// A column in the factor's order back to one value per vertex.
    fn to_vertex_order(&self, x: &Mat<f64>) -> Vec<f64> {
        match self.perm() {
            Some((_, inv)) => inv.iter().map(|&k| x[(k, 0)]).collect(),
            None => (0..self.n).map(|k| x[(k, 0)]).collect(),
        }
    }

    /// `D M^-1 [e_r a]` of component `c`'s root, `a = K e_r / d_r^2`, in the factor's order.
    fn root_columns(&self, c: usize) -> Result<Mat<f64>> {
        let r = self.component_root[c];
        let mut y = Mat::<f64>::zeros(self.n, 2);
        y[(self.position(r), 0)] = 1.0;
        let dr2 = self.d[r] * self.d[r];
        for p in self.col_ptr[r]..self.col_ptr[r + 1] {
            y[(self.position(self.row_idx[p]), 1)] = self.kval[p] / dr2;
        }
        if self.split.is_some() {
            // Each column on two threads by the tree's split: at 885k vertices, 0.32-0.34 s
            // against 0.62 s for faer's sequential two-column solve (timed beside a build;
            // docs/BENCHMARKS.md, "prepare at 885k").
            for j in 0..2 {
                self.psolve_one(y.as_mut().subcols_mut(j, 1))?;
            }
        } else {
            self.psolve(y.as_mut())?;
        }
        self.dscale(y.as_mut());
        Ok(y)
    }

    /// Rows times `D`, in the factor's order.
    fn dscale(&self, mut y: MatMut<'_, f64>) {
        for j in 0..y.ncols() {
            for (x, &d) in y.rb_mut().col_mut(j).iter_mut().zip(&self.dp) {
                *x *= d;
            }
        }
    }

    /// Faults in the scratch that a one-stroke solve on `n` vertices takes from the process's
    /// pool (`crate::memory::pooled`: the stroke's Woodbury columns, the backward solve's rows and
    /// their second thread's copy) and hands it back to the pool, so that the first stroke finds
    /// it there. The Segmenter calls it beside the factor's symbolic analysis and numeric
    /// factorization (`segmenter::one_ring_with_graph`): at 885k vertices the first stroke's solve
    /// took about 250 ms more than a later one's, faulting in these 185 MB (docs/BENCHMARKS.md,
    /// "The first stroke's scratch").
    pub(crate) fn warm_scratch(n: usize) {
        crate::memory::warm(&Self::stroke_scratch(n));
    }

    /// The lengths of [`OneRingSolver::warm_scratch`]'s buffers: a stroke's constrained columns
    /// (two ends and at most [`super::constraints::MAX_PER_END`] path vertices after each) and
    /// its component's two root columns, then the backward solve's rows twice.
    pub(crate) fn stroke_scratch(n: usize) -> [usize; 3] {
        let cols = 2 * (1 + super::constraints::MAX_PER_END);
        let rows = super::kernels::backward_width(cols);
        [n * (cols + 2), n * rows, n * rows]
    }

    /// Entries of the one-ring Cholesky factor.
    pub fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }

    /// `(L L^T)^-1` on the columns of `x`, in place, in the factor's order (`M^-1` without the
    /// permutations). Sequential: faer's threaded supernodal solve took 6x longer for 4
    /// right-hand sides (477 ms against 81 ms at 221k vertices, 2 cores) and gained nothing for one.
    fn psolve(&self, x: MatMut<'_, f64>) -> Result<()> {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) => {
                let mut buf = MemBuffer::try_new(sn.solve_in_place_scratch::<f64>(x.ncols(), Par::Seq)).map_err(oom)?;
                SupernodalLltRef::<usize, f64>::new(sn, &self.factor).solve_in_place_with_conj(Conj::No, x, Par::Seq, MemStack::new(&mut buf));
            }
            SymbolicCholeskyRaw::Simplicial(sy) => {
                let mut buf = MemBuffer::try_new(sy.solve_in_place_scratch::<f64>(x.ncols())).map_err(oom)?;
                SimplicialLltRef::<usize, f64>::new(sy, &self.factor).solve_in_place_with_conj(Conj::No, x, Par::Seq, MemStack::new(&mut buf));
            }
        }
        Ok(())
    }

    /// [`OneRingSolver::psolve`] of one column, on two threads by the tree's split where there is
    /// one ([`super::kernels::solve_split`]), else by the single-column kernels
    /// ([`super::kernels::forward_one`], [`super::kernels::backward_one`]): faer's solve calls a
    /// dense kernel per supernode, most a few columns wide, and took 2.5x longer on PSB 161.
    fn psolve_one(&self, mut x: MatMut<'_, f64>) -> Result<()> {
        if let (SymbolicCholeskyRaw::Supernodal(sn), Some(col)) = (self.symbolic.raw(), x.rb_mut().col_mut(0).try_as_col_major_mut()) {
            let col = col.as_slice_mut();
            match &self.split {
                Some(split) => super::kernels::solve_split(sn, &self.factor, split, col),
                None => {
                    super::kernels::forward_one(sn, &self.factor, col);
                    super::kernels::backward_one(sn, &self.factor, col);
                }
            }
            return Ok(());
        }
        self.psolve(x)
    }

    /// `M^-1 [e_v ...]` of the vertices `vs` into `y` (zero, n by `vs.len()`), in the factor's
    /// order: a sparse forward solve up the elimination tree for each (only the supernodes on its
    /// path), then one multi-column backward solve with the columns interleaved row by row
    /// ([`super::kernels::backward_many`]); a full solve for a simplicial factor. Where the
    /// factor's tree splits between two threads (from [`super::kernels::PARALLEL_FROM`]
    /// vertices), that backward solve runs on both by the split
    /// ([`super::kernels::backward_many_split`]), each thread streaming half of the factor; where
    /// it does not, from that size, the columns go in two halves, one per thread, each streaming
    /// all of it (a 14-column backward solve took 450 ms on one thread, 340 ms as two halves, at
    /// 885k vertices, 2 cores; docs/BENCHMARKS.md).
    fn minv_units(&self, vs: &[usize], y: MatMut<'_, f64>) -> Result<()> {
        let sn = match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) if self.super_of_row.len() == self.n => sn,
            _ => {
                let mut y = y;
                for (j, &v) in vs.iter().enumerate() {
                    y[(self.position(v), j)] = 1.0;
                }
                return self.psolve(y);
            }
        };
        let units = |mut y: MatMut<'_, f64>, vs: &[usize], split: Option<&super::kernels::TreeSplit>| -> Result<()> {
            let k = vs.len();
            let starts: Vec<usize> = vs.iter().map(|&v| self.position(v)).collect();
            let mut cols = Vec::with_capacity(k);
            for col in y.rb_mut().col_iter_mut() {
                let col = col.try_as_col_major_mut().map(|c| c.as_slice_mut());
                cols.push(col.ok_or_else(|| HarmsegError::Failed("internal: a column is not contiguous".into()))?);
            }
            let rows = super::kernels::sparse_forward_many_in(sn, &self.factor, &self.super_of_row, &starts, &mut cols);
            // The backward solve with the columns interleaved row by row
            // (`kernels::backward_many`); the forward results are nonzero on their paths only.
            // Rows `w` wide, the columns past `k` zero.
            let w = super::kernels::backward_width(k);
            let mut x = crate::memory::pooled(self.n * w).map_err(oom)?;
            for (c, (col, rows)) in cols.iter().zip(&rows).enumerate() {
                for r in rows.iter().flat_map(|r| r.clone()) {
                    x[r * w + c] = col[r];
                }
            }
            match split {
                Some(split) => super::kernels::backward_many_split(sn, &self.factor, split, &mut x, w),
                None => super::kernels::backward_many(sn, &self.factor, &mut x, w),
            }
            // One pass over the rows for all the columns (a pass per column read every row `k`
            // times).
            for (r, row) in x.chunks_exact(w).enumerate() {
                for (col, &v) in cols.iter_mut().zip(row) {
                    col[r] = v;
                }
            }
            Ok(())
        };
        if let Some(split) = &self.split {
            units(y, vs, Some(split))
        } else if self.n >= super::kernels::PARALLEL_FROM && vs.len() >= 2 {
            let h = vs.len() / 2;
            let (a, b) = y.split_at_col_mut(h);
            let (ra, rb) = rayon::join(|| units(a, &vs[..h], None), || units(b, &vs[h..], None));
            ra.and(rb)
        } else {
            units(y, vs, None)
        }
    }

    /// `y = K x`.
    fn kmul(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|j| (self.col_ptr[j]..self.col_ptr[j + 1]).map(|p| self.kval[p] * x[self.row_idx[p]]).sum())
            .collect()
    }

    /// The least-squares field `min |L u|^2 + W^2 sum ((u_c - x_c)^2)` (a vertex given twice is
    /// penalized twice; a component without a constraint gets 0), as [`crate::FieldSolver`] with
    /// `Formulation::LeastSquares { weight }`. The Woodbury system is solved in the factor's
    /// order; the field is permuted back once at the end.
    pub fn solve(&self, constraints: &[Constraint], weight: f64) -> Result<Vec<f64>> {
        let n = self.n;
        let w2 = weight * weight;
        let (cons, mult) = super::constraints::check_constraints(constraints, n)?;
        let nc = cons.len();
        let mut covered: Vec<usize> = cons.iter().map(|c| self.vertex_component[c.0]).collect();
        covered.sort_unstable();
        covered.dedup();
        let roots: Vec<usize> = covered.iter().map(|&c| self.component_root[c]).collect();
        let k = nc + 2 * roots.len();
        // Y = D M^-1 U with U = [e_c ..., then e_r, a = K e_r / d_r^2 for each covered component];
        // the roots' columns are kept from the factorization.
        let vs: Vec<usize> = cons.iter().map(|c| c.0).collect();
        // The last stroke's buffer where it fits (`crate::memory::pooled`), else fresh, in huge
        // pages where the kernel offers them: at 885k vertices this 71 MB buffer took 6 ms
        // reused against 9 ms fresh in huge pages and 89 ms in 4 KiB ones.
        let mut ybuf = crate::memory::pooled(n * k).map_err(oom)?;
        let mut y = MatMut::from_column_major_slice_mut(&mut ybuf, n, k);
        self.minv_units(&vs, y.rb_mut().submatrix_mut(0, 0, n, nc))?;
        self.dscale(y.rb_mut().submatrix_mut(0, 0, n, nc));
        for (t, &c) in covered.iter().enumerate() {
            let computed;
            let yr = match self.root_y.get(c) {
                Some(yr) => yr,
                None => {
                    computed = self.root_columns(c)?;
                    &computed
                }
            };
            y.rb_mut().submatrix_mut(0, nc + 2 * t, n, 2).copy_from(yr);
        }
        // S (block diagonal).
        let mut s = Mat::<f64>::zeros(k, k);
        for j in 0..nc {
            s[(j, j)] = w2 * mult[j];
        }
        for (t, &r) in roots.iter().enumerate() {
            let (e, a) = (nc + 2 * t, nc + 2 * t + 1);
            s[(e, e)] = -self.mu * self.mu / (self.d[r] * self.d[r]);
            s[(e, a)] = -self.mu;
            s[(a, e)] = -self.mu;
        }
        let y = MatRef::from_column_major_slice(&ybuf, n, k);
        let g = gram(y);
        let ism = Mat::<f64>::from_fn(k, k, |i, j| if i == j { 1.0 } else { 0.0 }) + &s * &g;
        let lu = ism.full_piv_lu();
        let mut w = Mat::<f64>::from_fn(k, 1, |j, _| if j < nc { w2 * mult[j] * cons[j].1 } else { 0.0 });
        lu.solve_in_place(w.as_mut());
        // u = M^-1 D Y w.
        let mut u = combine(y, &w, None);
        self.dscale(u.as_mut());
        self.psolve_one(u.as_mut())?;
        let mut u = self.to_vertex_order(&u);
        let bnorm = cons.iter().zip(&mult).fold(1.0f64, |a, (&(_, x), &m)| a.max((m * w2 * x).abs()));
        for _ in 0..self.refine_steps {
            // r = b - A u, A u = L^T L u + W^2 sum m e_c u_c, L = D^-1 K (K symmetric).
            let mut lu_ = self.kmul(&u);
            for i in 0..n {
                lu_[i] /= self.d[i] * self.d[i];
            }
            let mut r = self.kmul(&lu_);
            let rnorm = super::kernels::penalty_residual(&mut r, &u, &cons, &mult, w2);
            if rnorm <= 1e-15 * bnorm {
                break;
            }
            // h = D M^-1 r, y' = (I + S G)^-1 S Y^T h, d = M^-1 D (h - Y y'), in the factor's order.
            let mut h = self.to_factor_order(&r);
            self.psolve_one(h.as_mut())?;
            self.dscale(h.as_mut());
            let gq = Mat::<f64>::from_fn(k, 1, |j, _| coldot(y, j, h.as_ref(), 0));
            let mut yy = &s * &gq;
            lu.solve_in_place(yy.as_mut());
            let mut dd = combine(y, &yy, Some(&h));
            self.dscale(dd.as_mut());
            self.psolve_one(dd.as_mut())?;
            let dd = self.to_vertex_order(&dd);
            let (mut dn, mut un) = (0.0f64, 0.0f64);
            for (ui, &di) in u.iter_mut().zip(&dd) {
                *ui += di;
                dn = dn.max(di.abs());
                un = un.max(ui.abs());
            }
            if dn <= 1e-14 * un {
                break;
            }
        }
        if let Some(i) = u.iter().position(|x| !x.is_finite()) {
            return Err(HarmsegError::Failed(format!("the field is not finite at vertex {i}")));
        }
        Ok(u)
    }
}

impl FieldSolve for OneRingSolver {
    /// The least-squares field of [`OneRingSolver::solve`]; the dirichlet formulation is refused.
    fn solve_with(&self, constraints: &[Constraint], formulation: Formulation, progress: &Progress) -> Result<Vec<f64>> {
        match formulation {
            Formulation::LeastSquares { weight } => {
                formulation.validate()?;
                progress.stage("solve", 0.0)?;
                let u = self.solve(constraints, weight)?;
                progress.stage("solve", 1.0)?;
                Ok(u)
            }
            Formulation::Dirichlet => Err(HarmsegError::InvalidParameter(
                "the one-ring solver solves the least-squares field only, not the dirichlet one".into(),
            )),
        }
    }
}

/// `Y^T Y` in row blocks of [`GRAM_BLOCK`] (one dense product each), the blocks summed with
/// Neumaier's compensation: `G`'s entries are large (the biharmonic Green's function) and the
/// small Woodbury system cancels them, so a plain product over the n rows lost 8.8e-5 of the field
/// at 885k vertices (1.2e-8 on the PSB dev set), where this keeps 4e-7 (as a compensated sum
/// over every row does, at three times the cost: 70 ms against 25 ms for 16 columns at 221k).
///
/// From [`super::kernels::PARALLEL_FROM`] rows the two halves of the rows run on two threads, each
/// compensated, and their sums are added with the same compensation.
fn gram(y: MatRef<'_, f64>) -> Mat<f64> {
    let (n, k) = (y.nrows(), y.ncols());
    let (s, c) = if n >= super::kernels::PARALLEL_FROM {
        let h = (n / 2).div_ceil(GRAM_BLOCK) * GRAM_BLOCK;
        let ((s1, c1), (s2, c2)) = rayon::join(|| gram_sums(y.subrows(0, h)), || gram_sums(y.subrows(h, n - h)));
        let (mut s, mut c) = (s1, c1 + c2);
        for j in 0..k {
            for i in 0..k {
                add_compensated(&mut s[(i, j)], &mut c[(i, j)], s2[(i, j)]);
            }
        }
        (s, c)
    } else {
        gram_sums(y)
    };
    s + c
}

/// The compensated block sums of [`gram`]: the sum and its compensation.
fn gram_sums(y: MatRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
    let (n, k) = (y.nrows(), y.ncols());
    let (mut s, mut c) = (Mat::<f64>::zeros(k, k), Mat::<f64>::zeros(k, k));
    for r0 in (0..n).step_by(GRAM_BLOCK) {
        let b = y.submatrix(r0, 0, GRAM_BLOCK.min(n - r0), k);
        let p = b.transpose() * b;
        for j in 0..k {
            for i in 0..k {
                add_compensated(&mut s[(i, j)], &mut c[(i, j)], p[(i, j)]);
            }
        }
    }
    (s, c)
}

/// `s += x` with Neumaier's compensation `c`.
fn add_compensated(s: &mut f64, c: &mut f64, x: f64) {
    let t = *s + x;
    *c += if s.abs() >= x.abs() { (*s - t) + x } else { (x - t) + *s };
    *s = t;
}

/// Rows per block of [`gram`].
const GRAM_BLOCK: usize = 1024;

/// Column dot product with Neumaier's compensated summation: `G`'s entries are large (the
/// biharmonic Green's function) and the small Woodbury system cancels them, so a plain sum over
/// the n products lost up to 1e-3 of the field at 885k vertices.
fn coldot(a: MatRef<'_, f64>, i: usize, b: MatRef<'_, f64>, j: usize) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for (x, y) in a.col(i).iter().zip(b.col(j).iter()) {
        add_compensated(&mut s, &mut c, x * y);
    }
    s + c
}

/// `base - Y c` (or `Y c` without a base), one column.
fn combine(y: MatRef<'_, f64>, c: &Mat<f64>, base: Option<&Mat<f64>>) -> Mat<f64> {
    let n = y.nrows();
    let mut out = match base {
        Some(b) => b.clone(),
        None => Mat::<f64>::zeros(n, 1),
    };
    let sign = if base.is_some() { -1.0 } else { 1.0 };
    for j in 0..y.ncols() {
        let cj = sign * c[(j, 0)];
        if cj != 0.0 {
            for (o, x) in out.col_mut(0).iter_mut().zip(y.col(j).iter()) {
                *o += cj * x;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// From `PARALLEL_FROM` vertices the field's full solves go on two threads by the tree's split
    /// (`kernels::solve_split`); the field is faer's sequential solve's to rounding. A tube long
    /// enough to need refinement steps too (below `NO_REFINE_FROM`), with constraints at both ends
    /// and in the middle.
    #[test]
    fn the_field_by_the_split_tree_equals_the_sequential_solve() {
        let mesh = crate::mesh::shapes::tube(160, 700, 40.0, false, |_| 1.0);
        let n = mesh.n_vertices();
        assert!((super::super::kernels::PARALLEL_FROM..NO_REFINE_FROM).contains(&n), "{n} vertices");
        let mut s = OneRingSolver::new(&mesh, WeightKind::Cotangent).unwrap();
        assert!(s.split.is_some(), "the tree of a {n}-vertex tube does not split");
        let cons: Vec<Constraint> = vec![(5, 1.0), (170, 1.0), (n / 2, 0.4), (n - 3, 0.0), (n - 200, 0.0)];
        let split = s.solve(&cons, 1.0).unwrap();
        s.split = None;
        let seq = s.solve(&cons, 1.0).unwrap();
        let err = split.iter().zip(&seq).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(err <= 1e-9, "{err:e} between the split and the sequential solve");
        // The root's kept columns, solved by the split at construction, against faer's solve.
        let fresh = s.root_columns(0).unwrap();
        let kept = &s.root_y[0];
        let scale = (0..2).flat_map(|j| fresh.col(j).iter().copied().collect::<Vec<_>>()).fold(0.0f64, |a, x| a.max(x.abs()));
        let err = (0..2).flat_map(|j| (0..n).map(move |i| (j, i))).fold(0.0f64, |a, (j, i)| a.max((kept[(i, j)] - fresh[(i, j)]).abs()));
        assert!(scale > 0.0 && err <= 1e-9 * scale, "the root columns: {err:e} (scale {scale:e})");
        let (lo, hi) = seq.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(lo < 0.2 && hi > 0.8, "the field spans the constraints ({lo}..{hi})");
    }
}
