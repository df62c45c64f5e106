//! The harmonic field constrained by the strokes' ends (METHOD.md section 4, the paper's eq. 1-3).
//!
//! [`FieldSolver`] assembles the system once per mesh and weight kind and keeps faer's symbolic
//! Cholesky analysis (AMD ordering, elimination tree, supernodes). The sparsity pattern does not
//! depend on the strokes, so each later solve on the same mesh only refactors numerically.

use crate::error::{HarmsegError, Result};
use crate::laplacian::laplacian;
use crate::mesh::Mesh;
use crate::weights::{edge_weight_values, WeightKind};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymbolicCholesky};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};
use nalgebra_sparse::CsrMatrix;

/// Which system defines the field (METHOD.md 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Formulation {
    /// The paper's: minimize `|L u|^2 + W^2 sum_s ((u_p - 1)^2 + u_q^2)` (default, `weight` = 1000).
    LeastSquares { weight: f64 },
    /// The classic harmonic field of the symmetrized Laplacian with `u` fixed at the strokes' ends.
    Dirichlet,
}

impl Default for Formulation {
    fn default() -> Self {
        Formulation::LeastSquares { weight: 1000.0 }
    }
}

impl Formulation {
    /// Parses `least_squares` (with `weight`) or `dirichlet`.
    pub fn parse(name: &str, weight: f64) -> Result<Self> {
        let f = match name {
            "least_squares" | "lsq" => Formulation::LeastSquares { weight },
            "dirichlet" => Formulation::Dirichlet,
            other => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "unknown formulation '{other}' (expected 'least_squares' or 'dirichlet')"
                )))
            }
        };
        f.validate()?;
        Ok(f)
    }

    pub(crate) fn validate(&self) -> Result<()> {
        if let Formulation::LeastSquares { weight } = *self {
            if !(weight.is_finite() && weight > 0.0) {
                return Err(HarmsegError::InvalidParameter(format!(
                    "the constraint weight W must be a positive finite number, got {weight}"
                )));
            }
        }
        Ok(())
    }
}

/// Meshes with at least this many vertices factor with all threads; smaller ones sequentially.
pub const PARALLEL_FROM: usize = 100_000;

/// A constraint `u(vertex) = value`.
pub type Constraint = (usize, f64);

/// The constraints of a list of strokes: `(p, 1)` and `(q, 0)` for each (METHOD.md 4).
pub fn stroke_constraints(strokes: &[Vec<usize>]) -> Vec<Constraint> {
    strokes
        .iter()
        .filter(|s| s.len() >= 2)
        .flat_map(|s| [(s[0], 1.0), (s[s.len() - 1], 0.0)])
        .collect()
}

/// An assembled field system for one mesh, weight kind and formulation, with its cached symbolic
/// factorization.
#[derive(Debug)]
pub struct FieldSolver {
    n: usize,
    formulation: Formulation,
    /// The system's pattern (symmetric, full, CSC) and its stroke-independent values.
    pattern: SymbolicSparseColMat<usize>,
    values: Vec<f64>,
    /// Position of each diagonal entry in `values`.
    diag: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    /// Threads for the numeric factorization: sequential below [`PARALLEL_FROM`] vertices,
    /// where the supernodes are too small for threads to pay (see docs/BENCHMARKS.md).
    par: Par,
    /// Lowest vertex of each connected component, and each vertex's component.
    component_root: Vec<usize>,
    vertex_component: Vec<usize>,
}

impl FieldSolver {
    /// Assembles the system and runs the symbolic analysis (AMD ordering).
    pub fn new(mesh: &Mesh, kind: WeightKind, formulation: Formulation) -> Result<Self> {
        formulation.validate()?;
        let n = mesh.n_vertices();
        let (col_ptr, row_idx, values) = match formulation {
            Formulation::LeastSquares { .. } => {
                let l = laplacian(mesh, kind)?;
                let ltl: CsrMatrix<f64> = &l.transpose() * &l;
                // L^T L is symmetric: its CSR arrays are also its CSC arrays.
                let (o, c, v) = ltl.disassemble();
                (o, c, v)
            }
            Formulation::Dirichlet => {
                let w = edge_weight_values(mesh, kind)?;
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
        // AMD ordering (faer's default), elimination tree, supernodes: once per mesh.
        let symbolic = factorize_symbolic_cholesky(pattern.as_ref(), Side::Lower, Default::default(), Default::default())
            .map_err(|e| HarmsegError::Failed(format!("symbolic Cholesky analysis failed: {e:?}")))?;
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
            pattern,
            values,
            diag,
            symbolic,
            par,
            component_root,
            vertex_component: mesh.vertex_component().to_vec(),
        })
    }

    pub fn formulation(&self) -> Formulation {
        self.formulation
    }
    pub fn n_vertices(&self) -> usize {
        self.n
    }

    /// Solves for the field under `constraints` (numeric factorization + two triangular solves).
    ///
    /// A component holding no constraint has its lowest vertex pinned to 0, so the field is 0 there.
    /// Errors: a vertex out of range, a vertex constrained to two different values, no constraint,
    /// a system that is not positive definite.
    pub fn solve(&self, constraints: &[Constraint]) -> Result<Vec<f64>> {
        if constraints.is_empty() {
            return Err(HarmsegError::InvalidStroke("the field needs at least one stroke".into()));
        }
        let n = self.n;
        let mut fixed: Vec<Option<f64>> = vec![None; n];
        for &(v, x) in constraints {
            if v >= n {
                return Err(HarmsegError::InvalidStroke(format!(
                    "vertex {v} is out of range (the mesh has {n} vertices)"
                )));
            }
            if !x.is_finite() {
                return Err(HarmsegError::InvalidStroke(format!("vertex {v} is constrained to {x}")));
            }
            match fixed[v] {
                Some(y) if y != x => {
                    return Err(HarmsegError::InvalidStroke(format!(
                        "vertex {v} is both a stroke start (u = 1) and a stroke end (u = 0)"
                    )))
                }
                _ => fixed[v] = Some(x),
            }
        }
        let mut all: Vec<Constraint> = constraints.to_vec();
        let mut covered = vec![false; self.component_root.len()];
        for &(v, _) in constraints {
            covered[self.vertex_component[v]] = true;
        }
        for (c, &r) in self.component_root.iter().enumerate() {
            if !covered[c] {
                all.push((r, 0.0));
                fixed[r] = Some(0.0);
            }
        }

        let mut vals = self.values.clone();
        let mut rhs = Mat::<f64>::zeros(n, 1);
        match self.formulation {
            Formulation::LeastSquares { weight } => {
                let w2 = weight * weight;
                for &(v, x) in &all {
                    vals[self.diag[v]] += w2;
                    rhs[(v, 0)] += w2 * x;
                }
            }
            Formulation::Dirichlet => {
                let cp = self.pattern.col_ptr();
                let ri = self.pattern.row_idx();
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
        let mat = SparseColMatRef::new(self.pattern.as_ref(), &vals);
        let oom = |_| HarmsegError::Failed("out of memory for the Cholesky factor".into());
        let mut factor = vec![0.0f64; self.symbolic.len_val()];
        let mut buf = MemBuffer::try_new(self.symbolic.factorize_numeric_llt_scratch::<f64>(self.par, Default::default()))
            .map_err(oom)?;
        let llt = self
            .symbolic
            .factorize_numeric_llt(&mut factor, mat, Side::Lower, Default::default(), self.par, MemStack::new(&mut buf), Default::default())
            .map_err(|e| {
                HarmsegError::Failed(format!(
                    "the field's system is not positive definite ({e:?}); with cotangent weights and the \
                     dirichlet formulation this happens on meshes with very obtuse triangles"
                ))
            })?;
        let mut buf = MemBuffer::try_new(self.symbolic.solve_in_place_scratch::<f64>(1, self.par)).map_err(oom)?;
        llt.solve_in_place_with_conj(Conj::No, rhs.as_mut(), self.par, MemStack::new(&mut buf));
        let u: Vec<f64> = (0..n).map(|i| rhs[(i, 0)]).collect();
        if let Some(i) = u.iter().position(|x| !x.is_finite()) {
            return Err(HarmsegError::Failed(format!("the field is not finite at vertex {i}")));
        }
        Ok(u)
    }
}

/// One-shot field: assemble, factor and solve for `strokes` (METHOD.md 4).
pub fn harmonic_field(
    mesh: &Mesh,
    strokes: &[Vec<usize>],
    kind: WeightKind,
    formulation: Formulation,
) -> Result<Vec<f64>> {
    crate::strokes::validate_strokes(mesh, strokes)?;
    FieldSolver::new(mesh, kind, formulation)?.solve(&stroke_constraints(strokes))
}
