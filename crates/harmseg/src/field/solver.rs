//! The harmonic field constrained by the strokes' ends (METHOD.md section 4, the paper's eq. 1-3).
//!
//! [`FieldSolver`] assembles the system once per mesh and weight kind, keeps faer's symbolic
//! Cholesky analysis (AMD ordering, elimination tree, supernodes) and, once factored, the numeric
//! Cholesky factor of a stroke-independent *base* matrix. Each stroke is then a low-rank update of
//! that factor (see [`SolveMethod::Update`]): one multi-column triangular solve with one column per
//! constrained vertex (plus one per component's pinned vertex) and a small dense system. The fresh
//! direct path (add the penalties, refactor, solve) stays available as [`SolveMethod::Fresh`].
//!
//! The base matrices (METHOD.md 4), with `mu` the mean diagonal of the assembled matrix and `r_k`
//! the lowest vertex of component `k`:
//! * least squares: `B = L^T L + mu sum_k e_rk e_rk^T`; the stroke system is
//!   `A = B + Q S Q^T`, `Q` the columns `e_c` of the constrained vertices and of the pinned
//!   vertices `r_k` of the components holding a constraint, `S = W^2` at constraints, `-mu` at
//!   pinned vertices (both at a pinned constrained vertex). With `Z = B^-1 Q`, `G = Q^T Z`, the
//!   field is `u = Z w` with `(S^-1 + G) w = S^-1 beta`, `beta = W^2 x` (Woodbury). `mu` does
//!   not depend on W, so one factor serves every W.
//! * dirichlet: `K = L' + mu sum_k e_rk e_rk^T`; the constrained problem is the bordered system
//!   `(K - mu R R^T) u + E lambda = 0`, `E^T u = x` (`R`: pinned vertices that are not
//!   constrained), solved through `Z = K^-1 [E R]` and its small Schur complement.
//!
//! On large parts (from 150,000 vertices, `REFINE_FROM` in `kernels`) both finish with a step of iterative refinement
//! against the sparse system itself. The field equals a fresh direct solve to ~1e-9 relative or
//! better (tests/update.rs, docs/BENCHMARKS.md); at that size the two differ mostly by the fresh
//! solve's own rounding (`L^T L` is ill-conditioned: its smallest eigenvalues shrink like 1/n^2).

use crate::error::{HarmsegError, Result};
use super::laplacian::laplacian;
use crate::progress::Progress;
use super::constraints::{check_constraints, stroke_constraints, Constraint};
use super::formulation::{FieldSolve, Formulation, FormulationKind};
use super::kernels::{
    backward_one, backward_one_split, forward_one, forward_one_split, penalty_residual, sparse_forward_many, supernode_of_rows, HalfColumn,
    TreeSplit, PARALLEL_FROM, REFINE_FROM,
};
use super::route::SolveMethod;
use crate::mesh::Mesh;
use super::weights::{edge_weight_values, WeightKind};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymbolicCholeskyRaw};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};
use nalgebra_sparse::CsrMatrix;
use std::sync::{Arc, OnceLock};

/// The update solves one column per constrained vertex (plus one per pinned component): beyond
/// this many columns (e.g. `end_fraction` constraining a long stroke's path) a fresh
/// factorization is cheaper, and [`SolveMethod::Update`] takes the fresh path for that stroke.
/// Measured on a 12.9k-vertex tube: 40 columns cost 75 ms against a 26 ms refactorization.
pub(crate) const UPDATE_MAX_COLUMNS: usize = 16;

/// The stroke-independent structure of a field system: its sparsity pattern (symmetric, full,
/// CSC), the position of each diagonal entry and faer's symbolic Cholesky analysis (AMD ordering,
/// elimination tree, supernodes). It depends on the mesh and the formulation's kind only (METHOD.md
/// 4: `L^T L` couples each vertex with its two-ring, `L'` with its one-ring, whatever the weights),
/// so solvers of several weight kinds on one part share it.
#[derive(Debug)]
pub struct SymbolicSystem {
    kind: FormulationKind,
    pattern: SymbolicSparseColMat<usize>,
    diag: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
}

impl SymbolicSystem {
    pub fn kind(&self) -> FormulationKind {
        self.kind
    }
    pub fn n(&self) -> usize {
        self.diag.len()
    }
    /// Entries of the Cholesky factor.
    pub fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }
    /// Approximate heap size in bytes (pattern, diagonal positions, ordering and supernodes).
    pub fn bytes(&self) -> usize {
        let n = self.n();
        8 * (self.pattern.row_idx().len() + 2 * n + 1) + 8 * 6 * n + self.symbolic.len_val()
    }
}

/// The numeric Cholesky factor of the stroke-independent base matrix (see the module's doc).
#[derive(Debug)]
struct BaseFactor {
    l: Vec<f64>,
    /// The supernode holding each (permuted) row, for the sparse forward solves (empty for a
    /// simplicial factor).
    super_of_row: Vec<u32>,
    /// The penalty on each component's pinned vertex.
    mu: f64,
    /// The elimination tree split between two threads for the single-column solves (`None`: a
    /// simplicial factor, or a tree without two balanced groups).
    split: Option<TreeSplit>,
}

/// An assembled field system for one mesh, weight kind and formulation, with its symbolic
/// analysis and, once [`FieldSolver::factorize`] ran (or the first stroke was solved), the numeric
/// factor every later stroke reuses (METHOD.md 4).
#[derive(Debug)]
pub struct FieldSolver {
    n: usize,
    formulation: Formulation,
    sym: Arc<SymbolicSystem>,
    /// The system's stroke-independent values, on `sym`'s pattern.
    values: Vec<f64>,
    /// Threads for faer's numeric factorization and its solves (the fresh path, a simplicial
    /// factor): sequential below [`PARALLEL_FROM`] vertices, where the supernodes are too small
    /// for threads to pay (see docs/BENCHMARKS.md). The update's own solves split by the tree.
    par: Par,
    /// Lowest vertex of each connected component, and each vertex's component.
    component_root: Vec<usize>,
    vertex_component: Vec<usize>,
    method: SolveMethod,
    /// Iterative refinement steps after an update (at most; each stops early once converged).
    refine_steps: usize,
    /// `None` inside: the base matrix is not positive definite (possible with cotangent weights),
    /// so every stroke takes the fresh path.
    base: OnceLock<Option<BaseFactor>>,
}

fn oom<E>(_: E) -> HarmsegError {
    HarmsegError::Failed("out of memory for the Cholesky factor".into())
}

impl FieldSolver {
    /// Assembles the system and runs the symbolic analysis (AMD ordering). A new solver takes the
    /// fresh direct path ([`SolveMethod::Fresh`], bit for bit what it always gave); call
    /// `set_method(SolveMethod::Update)` to keep a factor and update it per stroke, as the
    /// [`crate::Segmenter`] does by default.
    pub fn new(mesh: &Mesh, kind: WeightKind, formulation: Formulation) -> Result<Self> {
        Self::with_symbolic(mesh, kind, formulation, None, &Progress::none())
    }

    /// [`FieldSolver::new`] reusing a symbolic analysis of the same mesh and formulation kind when
    /// its pattern matches (it does for every weight kind), reporting "weights", "assembly" and
    /// "ordering" to `progress`.
    pub fn with_symbolic(
        mesh: &Mesh,
        kind: WeightKind,
        formulation: Formulation,
        symbolic: Option<&Arc<SymbolicSystem>>,
        progress: &Progress,
    ) -> Result<Self> {
        formulation.validate()?;
        let n = mesh.n_vertices();
        progress.stage("weights", 0.0)?;
        let (col_ptr, row_idx, values) = match formulation {
            Formulation::LeastSquares { .. } => {
                let l = laplacian(mesh, kind)?;
                progress.stage("assembly", 0.0)?;
                let ltl: CsrMatrix<f64> = &l.transpose() * &l;
                // L^T L is symmetric: its CSR arrays are also its CSC arrays.
                let (o, c, v) = ltl.disassemble();
                (o, c, v)
            }
            Formulation::Dirichlet => {
                let w = edge_weight_values(mesh, kind)?;
                progress.stage("assembly", 0.0)?;
                let offs = mesh.neighbour_offsets();
                // W' = (W + W^T)/2: find w_ji for each entry (i, j) via the edge's other slot.
                let mut col_ptr = Vec::with_capacity(n + 1);
                let mut row_idx = Vec::with_capacity(offs[n] + n);
                let mut vals = Vec::with_capacity(offs[n] + n);
                col_ptr.push(0);
                for i in 0..n {
                    let mut entries: Vec<(usize, f64)> = Vec::with_capacity(offs[i + 1] - offs[i] + 1);
                    let mut d = 0.0;
                    for (slot, &j) in mesh.neighbours(i).iter().enumerate() {
                        let wij = w[offs[i] + slot];
                        let k = mesh.neighbours(j).binary_search(&i).map_err(|_| {
                            HarmsegError::Failed("internal: one-ring is not symmetric".into())
                        })?;
                        let wji = w[offs[j] + k];
                        let s = 0.5 * (wij + wji);
                        d += s;
                        entries.push((j, -s));
                    }
                    entries.push((i, d));
                    entries.sort_unstable_by_key(|e| e.0);
                    for (j, x) in entries {
                        row_idx.push(j);
                        vals.push(x);
                    }
                    col_ptr.push(row_idx.len());
                }
                (col_ptr, row_idx, vals)
            }
        };
        progress.check()?;
        let reuse = symbolic.filter(|s| {
            s.kind == formulation.kind() && s.pattern.col_ptr() == col_ptr.as_slice() && s.pattern.row_idx() == row_idx.as_slice()
        });
        let sym = match reuse {
            Some(s) => s.clone(),
            None => {
                let mut diag = vec![usize::MAX; n];
                for j in 0..n {
                    for p in col_ptr[j]..col_ptr[j + 1] {
                        if row_idx[p] == j {
                            diag[j] = p;
                        }
                    }
                    if diag[j] == usize::MAX {
                        return Err(HarmsegError::Failed(format!("internal: no diagonal entry for vertex {j}")));
                    }
                }
                let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
                progress.stage("ordering", 0.0)?;
                // AMD ordering (faer's default), elimination tree, supernodes: once per mesh.
                let symbolic =
                    factorize_symbolic_cholesky(pattern.as_ref(), Side::Lower, Default::default(), Default::default())
                        .map_err(|e| HarmsegError::Failed(format!("symbolic Cholesky analysis failed: {e:?}")))?;
                Arc::new(SymbolicSystem { kind: formulation.kind(), pattern, diag, symbolic })
            }
        };
        progress.stage("ordering", 1.0)?;
        let par = if n >= PARALLEL_FROM { Par::rayon(0) } else { Par::Seq };
        let mut component_root = vec![usize::MAX; mesh.n_components()];
        for (v, &c) in mesh.vertex_component().iter().enumerate() {
            if component_root[c] == usize::MAX {
                component_root[c] = v;
            }
        }
        Ok(FieldSolver {
            n,
            formulation,
            sym,
            values,
            par,
            component_root,
            vertex_component: mesh.vertex_component().to_vec(),
            method: SolveMethod::Fresh,
            refine_steps: if n >= REFINE_FROM { 1 } else { 0 },
            base: OnceLock::new(),
        })
    }

    pub fn formulation(&self) -> Formulation {
        self.formulation
    }
    pub fn n_vertices(&self) -> usize {
        self.n
    }
    /// The shared symbolic analysis.
    pub fn symbolic(&self) -> &Arc<SymbolicSystem> {
        &self.sym
    }
    pub fn method(&self) -> SolveMethod {
        self.method
    }
    /// Chooses between the low-rank update and the fresh direct path (the default of a new solver);
    /// `Auto` and `OneRing` mean the update here (the one-ring route is its own solver, which the
    /// Segmenter builds instead of this one).
    pub fn set_method(&mut self, method: SolveMethod) {
        self.method = method;
    }
    /// At most this many iterative refinement steps after each update (default: 1 from
    /// 150,000 vertices, else 0).
    pub fn set_refine_steps(&mut self, steps: usize) {
        self.refine_steps = steps;
    }
    /// Whether the base factor is built (so a stroke costs only the update).
    pub fn is_factored(&self) -> bool {
        matches!(self.base.get(), Some(Some(_)))
    }

    /// Approximate heap size in bytes of what this solver owns (values, component maps and the
    /// base factor once built; the shared [`SymbolicSystem`] is counted on its own).
    pub fn bytes(&self) -> usize {
        let f = match self.base.get() {
            Some(Some(b)) => b.l.len() + b.super_of_row.len() / 2,
            _ => 0,
        };
        8 * (self.values.len() + self.component_root.len() + self.vertex_component.len() + f)
    }

    /// Bytes the base factor takes (or will take) once built.
    pub fn factor_bytes(&self) -> usize {
        8 * self.sym.symbolic.len_val()
    }

    /// Builds the numeric factor of the base matrix now (METHOD.md 4; see the module's doc), so the
    /// next stroke is a low-rank update. Returns false when the base matrix is not positive
    /// definite (strokes then take the fresh path). Reports "factorization".
    pub fn factorize(&self, progress: &Progress) -> Result<bool> {
        Ok(self.base_factor(progress)?.is_some())
    }

    fn base_factor(&self, progress: &Progress) -> Result<Option<&BaseFactor>> {
        if let Some(b) = self.base.get() {
            return Ok(b.as_ref());
        }
        progress.stage("factorization", 0.0)?;
        let sym = &self.sym;
        let mut vals = self.values.clone();
        let mu = sym.diag.iter().map(|&p| vals[p].abs()).sum::<f64>() / self.n.max(1) as f64;
        let mu = if mu > 0.0 && mu.is_finite() { mu } else { 1.0 };
        for &r in &self.component_root {
            vals[sym.diag[r]] += mu;
        }
        let mat = SparseColMatRef::new(sym.pattern.as_ref(), &vals);
        let mut l = crate::memory::zeroed(sym.symbolic.len_val()).map_err(oom)?;
        let mut buf =
            MemBuffer::try_new(sym.symbolic.factorize_numeric_llt_scratch::<f64>(self.par, Default::default())).map_err(oom)?;
        let ok = sym
            .symbolic
            .factorize_numeric_llt(&mut l, mat, Side::Lower, Default::default(), self.par, MemStack::new(&mut buf), Default::default())
            .is_ok();
        drop(vals);
        let super_of_row = supernode_of_rows(&sym.symbolic, self.n);
        let split = match sym.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) if ok => TreeSplit::new(sn),
            _ => None,
        };
        let _ = self.base.set(if ok { Some(BaseFactor { l, mu, super_of_row, split }) } else { None });
        progress.stage("factorization", 1.0)?;
        Ok(self.base.get().and_then(|b| b.as_ref()))
    }

    /// Solves for the field under `constraints` with the solver's formulation.
    ///
    /// A component holding no constraint has the field 0 (its lowest vertex is pinned to 0).
    /// Errors: a vertex out of range, a vertex constrained to two different values, no constraint,
    /// a system that is not positive definite.
    pub fn solve(&self, constraints: &[Constraint]) -> Result<Vec<f64>> {
        self.solve_with(constraints, self.formulation, &Progress::none())
    }

    /// [`FieldSolver::solve`] for another formulation of the same kind (a least-squares solver
    /// serves every W: the factor does not depend on it), reporting "factorization" (the first
    /// time) and "solve".
    pub fn solve_with(&self, constraints: &[Constraint], formulation: Formulation, progress: &Progress) -> Result<Vec<f64>> {
        formulation.validate()?;
        if formulation.kind() != self.formulation.kind() {
            return Err(HarmsegError::InvalidParameter(format!(
                "this solver is assembled for {:?}, not {:?}",
                self.formulation.kind(),
                formulation.kind()
            )));
        }
        let (cons, mult) = check_constraints(constraints, self.n)?;
        let u = match self.method {
            SolveMethod::Fresh => self.solve_fresh(&cons, &mult, formulation, progress)?,
            _ if cons.len() + self.component_root.len().min(cons.len()) > UPDATE_MAX_COLUMNS => {
                self.solve_fresh(&cons, &mult, formulation, progress)?
            }
            _ => match self.base_factor(progress)? {
                Some(base) => self.solve_update(base, &cons, &mult, formulation, progress)?,
                None => self.solve_fresh(&cons, &mult, formulation, progress)?,
            },
        };
        if let Some(i) = u.iter().position(|x| !x.is_finite()) {
            return Err(HarmsegError::Failed(format!("the field is not finite at vertex {i}")));
        }
        Ok(u)
    }

    fn llt_solve(&self, l: &[f64], rhs: faer::MatMut<'_, f64>) -> Result<()> {
        let llt = LltRef::new(&self.sym.symbolic, l);
        let mut buf = MemBuffer::try_new(self.sym.symbolic.solve_in_place_scratch::<f64>(rhs.ncols(), self.par)).map_err(oom)?;
        llt.solve_in_place_with_conj(Conj::No, rhs, self.par, MemStack::new(&mut buf));
        Ok(())
    }

    /// `y = A u` with the assembled (symmetric, full) matrix.
    fn matvec(&self, u: &[f64]) -> Vec<f64> {
        let cp = self.sym.pattern.col_ptr();
        let ri = self.sym.pattern.row_idx();
        let mut y = vec![0.0; self.n];
        for j in 0..self.n {
            let mut acc = 0.0;
            for p in cp[j]..cp[j + 1] {
                acc += self.values[p] * u[ri[p]];
            }
            // Symmetric: row j of A is column j.
            y[j] = acc;
        }
        y
    }

    /// The low-rank update on the base factor (see the module's doc), with iterative refinement.
    ///
    /// With a supernodal factor `B = P^T L L^T P` the columns are only half-solved:
    /// `Y = L^-1 P Q` costs one sparse forward solve per column (its nonzeros lie on the column's
    /// path up the elimination tree), `G = Y^T Y`, and the field is one backward solve
    /// `u = P^T L^-T (Y w)`. A simplicial factor (small meshes) solves `Z = B^-1 Q` in full.
    fn solve_update(
        &self,
        base: &BaseFactor,
        cons: &[Constraint],
        mult: &[f64],
        formulation: Formulation,
        progress: &Progress,
    ) -> Result<Vec<f64>> {
        let n = self.n;
        let mu = base.mu;
        progress.stage("solve", 0.0)?;
        let mut covered = vec![false; self.component_root.len()];
        for &(v, _) in cons {
            covered[self.vertex_component[v]] = true;
        }
        let nc = cons.len();
        let mut q: Vec<usize> = cons.iter().map(|c| c.0).collect();
        for (c, &r) in self.component_root.iter().enumerate() {
            if covered[c] && !cons.iter().any(|x| x.0 == r) {
                q.push(r);
            }
        }
        let k = q.len();
        let is_root = |v: usize| self.component_root[self.vertex_component[v]] == v;
        let h = Halves::new(self, base);
        let ys = h.columns(&q)?;
        progress.check()?;
        let g = h.gram(&ys, &q);
        let comb = |coef: &[f64], out: &mut [f64]| {
            for (y, &c) in ys.iter().zip(coef) {
                if c != 0.0 {
                    y.add_to(c, out);
                }
            }
        };
        let max_refine = self.refine_steps;
        match formulation {
            Formulation::LeastSquares { weight } => {
                let w2 = weight * weight;
                // A = B + Q S Q^T.
                let s: Vec<f64> = q
                    .iter()
                    .enumerate()
                    .map(|(j, &v)| (if j < nc { w2 * mult[j] } else { 0.0 }) - if is_root(v) { mu } else { 0.0 })
                    .collect();
                let m = Mat::<f64>::from_fn(k, k, |i, j| if i == j { 1.0 } else { 0.0 } + s[i] * g[(i, j)]);
                let lu = m.full_piv_lu();
                // b = Q beta; u = Z w with (I + S G) w = beta.
                let mut w = Mat::<f64>::from_fn(k, 1, |j, _| if j < nc { w2 * mult[j] * cons[j].1 } else { 0.0 });
                lu.solve_in_place(w.as_mut());
                let wv: Vec<f64> = (0..k).map(|j| w[(j, 0)]).collect();
                let mut v = vec![0.0; n];
                comb(&wv, &mut v);
                let mut u = h.right(v)?;
                // Iterative refinement on A u = b: u += A^-1 (b - A u) through the same update.
                let bnorm = cons.iter().zip(mult).fold(1.0f64, |a, (&(_, x), &m)| a.max((m * w2 * x).abs()));
                for _ in 0..max_refine {
                    let mut r = self.matvec(&u);
                    let rnorm = penalty_residual(&mut r, &u, cons, mult, w2);
                    if rnorm <= 1e-15 * bnorm {
                        break;
                    }
                    progress.check()?;
                    let mut t = h.left(r)?;
                    let gq = h.qt(&t, &ys, &q);
                    let mut y = Mat::<f64>::from_fn(k, 1, |j, _| s[j] * gq[j]);
                    lu.solve_in_place(y.as_mut());
                    let yv: Vec<f64> = (0..k).map(|j| -y[(j, 0)]).collect();
                    comb(&yv, &mut t);
                    let d = h.right(t)?;
                    let (mut dn, mut un) = (0.0f64, 0.0f64);
                    for (ui, di) in u.iter_mut().zip(&d) {
                        *ui += di;
                        dn = dn.max(di.abs());
                        un = un.max(ui.abs());
                    }
                    if dn <= 1e-14 * un {
                        break;
                    }
                }
                Ok(u)
            }
            Formulation::Dirichlet => {
                // (K - mu R R^T) u + E lambda = 0, E^T u = x; u = Z D z, H z = t.
                let d: Vec<f64> = (0..k).map(|j| if j < nc { -1.0 } else { mu }).collect();
                let hm = Mat::<f64>::from_fn(k, k, |i, j| g[(i, j)] * d[j] - if i == j && i >= nc { 1.0 } else { 0.0 });
                let lu = hm.full_piv_lu();
                let mut t = Mat::<f64>::from_fn(k, 1, |j, _| if j < nc { cons[j].1 } else { 0.0 });
                lu.solve_in_place(t.as_mut());
                let dz: Vec<f64> = (0..k).map(|j| d[j] * t[(j, 0)]).collect();
                let mut v = vec![0.0; n];
                comb(&dz, &mut v);
                let mut u = h.right(v)?;
                let mut fixed = vec![false; n];
                for &(v, x) in cons {
                    u[v] = x;
                    fixed[v] = true;
                }
                let scale = self.sym.diag.iter().fold(1.0f64, |a, &p| a.max(self.values[p].abs()));
                for _ in 0..max_refine {
                    let mut r = self.matvec(&u);
                    let mut rnorm = 0.0f64;
                    for (i, x) in r.iter_mut().enumerate() {
                        *x = if fixed[i] { 0.0 } else { -*x };
                        rnorm = rnorm.max(x.abs());
                    }
                    if rnorm <= 1e-15 * scale {
                        break;
                    }
                    progress.check()?;
                    let mut tt = h.left(r)?;
                    let gq = h.qt(&tt, &ys, &q);
                    let mut y = Mat::<f64>::from_fn(k, 1, |j, _| -gq[j]);
                    lu.solve_in_place(y.as_mut());
                    let dy: Vec<f64> = (0..k).map(|j| d[j] * y[(j, 0)]).collect();
                    comb(&dy, &mut tt);
                    let delta = h.right(tt)?;
                    let (mut dn, mut un) = (0.0f64, 0.0f64);
                    for (i, (ui, di)) in u.iter_mut().zip(&delta).enumerate() {
                        if !fixed[i] {
                            *ui += di;
                        }
                        dn = dn.max(di.abs());
                        un = un.max(ui.abs());
                    }
                    if dn <= 1e-14 * un {
                        break;
                    }
                }
                Ok(u)
            }
        }
    }

    /// The fresh direct path: the strokes' penalties added (least squares) or the fixed vertices
    /// eliminated (dirichlet), numeric factorization and two triangular solves.
    fn solve_fresh(&self, cons: &[Constraint], mult: &[f64], formulation: Formulation, progress: &Progress) -> Result<Vec<f64>> {
        let n = self.n;
        let sym = &self.sym;
        let mut fixed: Vec<Option<f64>> = vec![None; n];
        let mut all: Vec<(usize, f64, f64)> = cons.iter().zip(mult).map(|(&(v, x), &m)| (v, x, m)).collect();
        for &(v, x) in cons {
            fixed[v] = Some(x);
        }
        let mut covered = vec![false; self.component_root.len()];
        for &(v, _) in cons {
            covered[self.vertex_component[v]] = true;
        }
        for (c, &r) in self.component_root.iter().enumerate() {
            if !covered[c] {
                all.push((r, 0.0, 1.0));
                fixed[r] = Some(0.0);
            }
        }
        progress.stage("factorization", 0.0)?;
        let mut vals = self.values.clone();
        let mut rhs = Mat::<f64>::zeros(n, 1);
        match formulation {
            Formulation::LeastSquares { weight } => {
                let w2 = weight * weight;
                for &(v, x, m) in &all {
                    vals[sym.diag[v]] += m * w2;
                    rhs[(v, 0)] += m * w2 * x;
                }
            }
            Formulation::Dirichlet => {
                let cp = sym.pattern.col_ptr();
                let ri = sym.pattern.row_idx();
                for j in 0..n {
                    for p in cp[j]..cp[j + 1] {
                        let i = ri[p];
                        match (fixed[i], fixed[j]) {
                            (None, None) => {}
                            (None, Some(uj)) => {
                                rhs[(i, 0)] -= vals[p] * uj;
                                vals[p] = 0.0;
                            }
                            (Some(_), _) => vals[p] = if i == j { 1.0 } else { 0.0 },
                        }
                    }
                }
                for (v, x) in fixed.iter().enumerate() {
                    if let Some(x) = x {
                        rhs[(v, 0)] = *x;
                    }
                }
            }
        }
        let mat = SparseColMatRef::new(sym.pattern.as_ref(), &vals);
        let mut factor = crate::memory::zeroed(sym.symbolic.len_val()).map_err(oom)?;
        let mut buf =
            MemBuffer::try_new(sym.symbolic.factorize_numeric_llt_scratch::<f64>(self.par, Default::default())).map_err(oom)?;
        sym.symbolic
            .factorize_numeric_llt(&mut factor, mat, Side::Lower, Default::default(), self.par, MemStack::new(&mut buf), Default::default())
            .map_err(|e| {
                HarmsegError::Failed(format!(
                    "the field's system is not positive definite ({e:?}); with cotangent weights this \
                     happens on meshes with needle or very obtuse triangles (the repair on load, \
                     `Mesh::load` / `Mesh::from_arrays`, collapses needles; uniform or concavity \
                     weights avoid it)"
                ))
            })?;
        drop(vals);
        progress.stage("solve", 0.0)?;
        self.llt_solve(&factor, rhs.as_mut())?;
        Ok((0..n).map(|i| rhs[(i, 0)]).collect())
    }
}

/// Solves with the base factor, split in halves when it is supernodal (see
/// [`FieldSolver::solve_update`]): `left(x) = L^-1 P x`, `right(v) = P^T L^-T v`; for a simplicial
/// factor `left` is the full solve `B^-1 x` and `right` the identity.
struct Halves<'a> {
    s: &'a FieldSolver,
    base: &'a BaseFactor,
    sn: Option<&'a SymbolicSupernodalCholesky<usize>>,
}

impl<'a> Halves<'a> {
    fn new(s: &'a FieldSolver, base: &'a BaseFactor) -> Self {
        let sn = match s.sym.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) if base.super_of_row.len() == s.n => Some(sn),
            _ => None,
        };
        Halves { s, base, sn }
    }

    fn perm(&self) -> Option<(&'a [usize], &'a [usize])> {
        self.s.sym.symbolic.perm().map(|p| p.arrays())
    }

    /// `Y_j = left(e_{q_j})`: sparse forward solves up the elimination tree (supernodal), or one
    /// multi-column full solve (simplicial).
    fn columns(&self, q: &[usize]) -> Result<Vec<HalfColumn>> {
        let n = self.s.n;
        let Some(sn) = self.sn else {
            let mut z = Mat::<f64>::zeros(n, q.len());
            for (j, &v) in q.iter().enumerate() {
                z[(v, j)] = 1.0;
            }
            self.s.llt_solve(&self.base.l, z.as_mut())?;
            return Ok((0..q.len()).map(|j| HalfColumn::dense(z.col(j).iter().copied().collect())).collect());
        };
        let inv = self.perm().map(|p| p.1);
        let starts: Vec<usize> = q.iter().map(|&v| inv.map_or(v, |inv| inv[v])).collect();
        Ok(sparse_forward_many(sn, &self.base.l, &self.base.super_of_row, &starts))
    }

    /// `left(x)`: with the supernodal factor, our kernels (`kernels::forward_one`, or
    /// `forward_one_split` on two threads where the tree splits). They replaced faer's solves,
    /// first below 100,000 vertices (PSB 161's update took 2.18-2.25 ms with them against
    /// 2.47-2.55 ms), then at every size once the split ran the backward half on two threads (at
    /// 111k vertices a later stroke took 39 against 44-45 ms with faer's threaded solves;
    /// docs/BENCHMARKS.md, "The two-ring route's solves on two threads").
    fn left(&self, x: Vec<f64>) -> Result<Vec<f64>> {
        let n = self.s.n;
        let Some(sn) = self.sn else {
            let mut m = Mat::<f64>::from_fn(n, 1, |i, _| x[i]);
            self.s.llt_solve(&self.base.l, m.as_mut())?;
            return Ok(m.col(0).iter().copied().collect());
        };
        let mut m: Vec<f64> = match self.perm() {
            Some((fwd, _)) => fwd.iter().map(|&v| x[v]).collect(),
            None => x,
        };
        match &self.base.split {
            Some(split) => forward_one_split(sn, &self.base.l, split, &mut m),
            None => forward_one(sn, &self.base.l, &mut m),
        }
        Ok(m)
    }

    /// `right(v)`: `kernels::backward_one`, or `backward_one_split` (the same bits) where the
    /// tree splits.
    fn right(&self, mut v: Vec<f64>) -> Result<Vec<f64>> {
        let Some(sn) = self.sn else {
            return Ok(v);
        };
        match &self.base.split {
            Some(split) => backward_one_split(sn, &self.base.l, split, &mut v),
            None => backward_one(sn, &self.base.l, &mut v),
        }
        Ok(match self.perm() {
            Some((_, inv)) => inv.iter().map(|&k| v[k]).collect(),
            None => v,
        })
    }

    /// Entry `i` of `Q^T right-solved(t)`: `Y_i . t` (supernodal) or `t[q_i]` (simplicial).
    fn qt_one(&self, t: &[f64], ys: &[HalfColumn], q: &[usize], i: usize) -> f64 {
        match self.sn {
            Some(_) => ys[i].dot(t),
            None => t[q[i]],
        }
    }

    fn qt(&self, t: &[f64], ys: &[HalfColumn], q: &[usize]) -> Vec<f64> {
        (0..q.len()).map(|i| self.qt_one(t, ys, q, i)).collect()
    }

    /// `G = Q^T B^-1 Q`: `Y^T Y` (supernodal; symmetric, each pair once, over the rows both
    /// columns may be nonzero on) or `Q^T Z` (simplicial).
    fn gram(&self, ys: &[HalfColumn], q: &[usize]) -> Mat<f64> {
        let k = q.len();
        match self.sn {
            Some(_) => {
                let mut g = Mat::<f64>::zeros(k, k);
                for j in 0..k {
                    for i in 0..=j {
                        let v = ys[i].dot_column(&ys[j]);
                        g[(i, j)] = v;
                        g[(j, i)] = v;
                    }
                }
                g
            }
            None => Mat::<f64>::from_fn(k, k, |i, j| self.qt_one(&ys[j].x, ys, q, i)),
        }
    }
}


impl FieldSolve for FieldSolver {
    fn solve_with(&self, constraints: &[Constraint], formulation: Formulation, progress: &Progress) -> Result<Vec<f64>> {
        FieldSolver::solve_with(self, constraints, formulation, progress)
    }
}

/// One-shot field: assemble, factor and solve for `strokes` (METHOD.md 4).
pub fn harmonic_field(
    mesh: &Mesh,
    strokes: &[Vec<usize>],
    kind: WeightKind,
    formulation: Formulation,
) -> Result<Vec<f64>> {
    super::strokes::validate_strokes(mesh, strokes)?;
    // One stroke only: the fresh path factors once, as the update's base factor would.
    FieldSolver::new(mesh, kind, formulation)?.solve(&stroke_constraints(strokes))
}
