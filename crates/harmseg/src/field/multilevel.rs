//! An experimental multilevel solver for the least-squares field (METHOD.md 4) on a nested mesh
//! hierarchy (issue 8 item 4, measured in docs/BENCHMARKS.md "A million vertices: routes
//! measured"; not wired into the Segmenter).
//!
//! Levels are meshes from coarsest to finest where each finer mesh keeps the coarser one's
//! vertices first (loop or midpoint subdivision do): a fine vertex `i < n_coarse` is coarse vertex
//! `i`, any other takes the mean of its coarse neighbours (the two ends of the edge it was made
//! on). On every level the operator is `A_l = s_l L_l^T L_l + W^2 sum_c e_c e_c^T`, applied matrix-
//! free through the one-ring `L_l`; `s_l` scales a coarse `L^T L` to the fine one's energy
//! (measured on quadratic functions). The finest system is solved by conjugate gradients,
//! preconditioned by one symmetric V-cycle (Chebyshev-Jacobi smoothing, a sparse Cholesky of the
//! coarsest `A` per stroke), started from the coarsest field prolonged. Constrained vertices must
//! be vertices of the coarsest mesh.

use crate::error::{HarmsegError, Result};
use super::constraints::Constraint;
use super::laplacian::laplacian;
use crate::mesh::Mesh;
use super::weights::WeightKind;
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use nalgebra_sparse::CsrMatrix;

struct Level {
    n: usize,
    l: CsrMatrix<f64>,
    /// `s_l`.
    scale: f64,
    /// Column norms squared of `L` (the diagonal of `L^T L`).
    colsq: Vec<f64>,
    /// Prolongation from the next coarser level: for each vertex, its coarse parents and weights.
    parents: Vec<Vec<(usize, f64)>>,
    /// Largest eigenvalue of `D^-1 A` (estimated per stroke, depends on the penalties).
    lmax: f64,
}

/// The hierarchy (see the module's doc).
pub struct MultilevelSolver {
    levels: Vec<Level>,
    /// Chebyshev degree of each pre- and post-smoothing (default 8; 3 converged more slowly,
    /// docs/BENCHMARKS.md).
    pub degree: usize,
    /// The smoothing interval is `[lmax / lower, lmax]` (default 30).
    pub lower: f64,
}

/// What one solve did.
#[derive(Debug, Clone, Default)]
pub struct MultilevelStats {
    pub iterations: usize,
    /// Relative residual `|b - A u| / |b|` after each iteration (index 0: the starting guess).
    pub residuals: Vec<f64>,
}

fn spmv(l: &CsrMatrix<f64>, x: &[f64], y: &mut [f64]) {
    for (i, row) in l.row_iter().enumerate() {
        let mut acc = 0.0;
        for (&j, &v) in row.col_indices().iter().zip(row.values()) {
            acc += v * x[j];
        }
        y[i] = acc;
    }
}

fn spmv_t(l: &CsrMatrix<f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for (i, row) in l.row_iter().enumerate() {
        let xi = x[i];
        for (&j, &v) in row.col_indices().iter().zip(row.values()) {
            y[j] += v * xi;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Level {
    fn apply(&self, x: &[f64], pen: &[(usize, f64)], tmp: &mut [f64], y: &mut [f64]) {
        spmv(&self.l, x, tmp);
        spmv_t(&self.l, tmp, y);
        for v in y.iter_mut() {
            *v *= self.scale;
        }
        for &(c, p) in pen {
            y[c] += p * x[c];
        }
    }
    fn diag(&self, pen: &[(usize, f64)]) -> Vec<f64> {
        let mut d: Vec<f64> = self.colsq.iter().map(|c| self.scale * c).collect();
        for &(c, p) in pen {
            d[c] += p;
        }
        d
    }
}

impl MultilevelSolver {
    /// `meshes` from coarsest to finest, each finer one keeping the coarser one's vertices first.
    pub fn new(meshes: &[&Mesh], kind: WeightKind) -> Result<Self> {
        if meshes.is_empty() {
            return Err(HarmsegError::InvalidParameter("no mesh".into()));
        }
        let mut levels: Vec<Level> = Vec::new();
        for (k, m) in meshes.iter().enumerate() {
            let l = laplacian(m, kind)?;
            let n = m.n_vertices();
            let mut colsq = vec![0.0; n];
            for row in l.row_iter() {
                for (&j, &v) in row.col_indices().iter().zip(row.values()) {
                    colsq[j] += v * v;
                }
            }
            let parents = if k == 0 { Vec::new() } else { loop_prolongation(meshes[k - 1], m)? };
            levels.push(Level { n, l, scale: 1.0, colsq, parents, lmax: 0.0 });
        }
        // Scales: the finest keeps 1; each coarser one matches |L_f P x|^2 / |L_c x|^2 on quadratics.
        for k in (0..levels.len() - 1).rev() {
            let verts = meshes[k].vertices();
            let mut num = 0.0;
            let mut den = 0.0;
            for q in 0..3 {
                let x: Vec<f64> = verts
                    .iter()
                    .map(|p| match q {
                        0 => p[0] * p[0],
                        1 => p[1] * p[2],
                        _ => p[2] * p[2] + p[0] * p[1],
                    })
                    .collect();
                let fine = &levels[k + 1];
                let xf = prolong(&fine.parents, &x);
                let mut t = vec![0.0; fine.n];
                spmv(&fine.l, &xf, &mut t);
                num += fine.scale * dot(&t, &t);
                let mut tc = vec![0.0; levels[k].n];
                spmv(&levels[k].l, &x, &mut tc);
                den += dot(&tc, &tc);
            }
            levels[k].scale = if den > 0.0 { num / den } else { 1.0 };
        }
        Ok(MultilevelSolver { levels, degree: 8, lower: 30.0 })
    }

    /// The scale of each level's `L^T L` (coarsest first).
    pub fn scales(&self) -> Vec<f64> {
        self.levels.iter().map(|l| l.scale).collect()
    }

    /// Solves the least-squares field for `constraints` (weight `weight`) on the finest mesh.
    /// Stops when the relative residual is below `tol` or after `max_iter` iterations; `record`
    /// gets the field after each iteration count it lists.
    pub fn solve(
        &mut self,
        constraints: &[Constraint],
        weight: f64,
        tol: f64,
        max_iter: usize,
        record: &[usize],
        mut on_record: impl FnMut(usize, &[f64]),
    ) -> Result<(Vec<f64>, MultilevelStats)> {
        let w2 = weight * weight;
        let nc0 = self.levels[0].n;
        let mut pen: Vec<(usize, f64)> = Vec::new();
        for &(v, _) in constraints {
            if v >= nc0 {
                return Err(HarmsegError::InvalidParameter(format!(
                    "constrained vertex {v} is not a vertex of the coarsest level"
                )));
            }
            match pen.iter_mut().find(|p| p.0 == v) {
                Some(p) => p.1 += w2,
                None => pen.push((v, w2)),
            }
        }
        let nl = self.levels.len();
        // Largest eigenvalue of D^-1 A per level (power iteration).
        for lev in self.levels.iter_mut().skip(1) {
            let d = lev.diag(&pen);
            let mut x: Vec<f64> = (0..lev.n).map(|i| 1.0 + ((i * 7919) % 13) as f64 / 13.0).collect();
            let mut tmp = vec![0.0; lev.n];
            let mut y = vec![0.0; lev.n];
            let mut lam = 1.0;
            for _ in 0..12 {
                let nx = dot(&x, &x).sqrt();
                x.iter_mut().for_each(|v| *v /= nx);
                lev.apply(&x, &pen, &mut tmp, &mut y);
                for i in 0..lev.n {
                    y[i] /= d[i];
                }
                lam = dot(&x, &y);
                std::mem::swap(&mut x, &mut y);
            }
            lev.lmax = lam * 1.1;
        }
        // The coarsest A, factored.
        let c = &self.levels[0];
        let llt = {
            let ltl: CsrMatrix<f64> = &c.l.transpose() * &c.l;
            let mut trip = Vec::with_capacity(ltl.nnz() + pen.len());
            for (i, row) in ltl.row_iter().enumerate() {
                for (&j, &v) in row.col_indices().iter().zip(row.values()) {
                    trip.push(Triplet::new(i, j, c.scale * v));
                }
            }
            for &(v, p) in &pen {
                trip.push(Triplet::new(v, v, p));
            }
            let a = SparseColMat::<usize, f64>::try_new_from_triplets(c.n, c.n, &trip)
                .map_err(|e| HarmsegError::Failed(format!("coarse matrix: {e:?}")))?;
            a.sp_cholesky(Side::Lower).map_err(|e| HarmsegError::Failed(format!("coarse Cholesky: {e:?}")))?
        };
        let coarse_solve = |r: &[f64]| -> Vec<f64> {
            let mut m = Mat::<f64>::from_fn(r.len(), 1, |i, _| r[i]);
            llt.solve_in_place(m.as_mut());
            (0..r.len()).map(|i| m[(i, 0)]).collect()
        };
        let diags: Vec<Vec<f64>> = self.levels.iter().map(|l| l.diag(&pen)).collect();
        let degree = (self.degree, self.lower);
        let levels = &self.levels;
        // One V-cycle on level k for A e = r from e = 0.
        fn vcycle(
            levels: &[Level],
            diags: &[Vec<f64>],
            pen: &[(usize, f64)],
            degree: (usize, f64),
            k: usize,
            r: &[f64],
            coarse: &dyn Fn(&[f64]) -> Vec<f64>,
        ) -> Vec<f64> {
            if k == 0 {
                return coarse(r);
            }
            let lev = &levels[k];
            let d = &diags[k];
            let mut x = vec![0.0; lev.n];
            chebyshev(lev, d, pen, degree, r, &mut x);
            let mut tmp = vec![0.0; lev.n];
            let mut ax = vec![0.0; lev.n];
            lev.apply(&x, pen, &mut tmp, &mut ax);
            let res: Vec<f64> = r.iter().zip(&ax).map(|(a, b)| a - b).collect();
            let rc = restrict(&lev.parents, &res, levels[k - 1].n);
            let ec = vcycle(levels, diags, pen, degree, k - 1, &rc, coarse);
            let ef = prolong(&lev.parents, &ec);
            for (xi, e) in x.iter_mut().zip(&ef) {
                *xi += e;
            }
            chebyshev(lev, d, pen, degree, r, &mut x);
            x
        }
        let fine = &levels[nl - 1];
        let n = fine.n;
        let mut b = vec![0.0; n];
        for &(v, x) in constraints {
            b[v] += w2 * x;
        }
        // Start: the coarsest field, prolonged.
        let mut bc = vec![0.0; levels[0].n];
        for &(v, x) in constraints {
            bc[v] += w2 * x;
        }
        let mut u = coarse_solve(&bc);
        for lev in levels.iter().skip(1) {
            u = prolong(&lev.parents, &u);
        }
        let mut tmp = vec![0.0; n];
        let mut au = vec![0.0; n];
        fine.apply(&u, &pen, &mut tmp, &mut au);
        let mut r: Vec<f64> = b.iter().zip(&au).map(|(a, c)| a - c).collect();
        let bn = dot(&b, &b).sqrt().max(1e-300);
        let mut stats = MultilevelStats { iterations: 0, residuals: vec![dot(&r, &r).sqrt() / bn] };
        if record.contains(&0) {
            on_record(0, &u);
        }
        if nl == 1 {
            return Ok((coarse_solve(&b), stats));
        }
        let mut z = vcycle(levels, &diags, &pen, degree, nl - 1, &r, &coarse_solve);
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        let mut ap = vec![0.0; n];
        for it in 1..=max_iter {
            fine.apply(&p, &pen, &mut tmp, &mut ap);
            let alpha = rz / dot(&p, &ap);
            for i in 0..n {
                u[i] += alpha * p[i];
                r[i] -= alpha * ap[i];
            }
            stats.iterations = it;
            let rel = dot(&r, &r).sqrt() / bn;
            stats.residuals.push(rel);
            if record.contains(&it) {
                on_record(it, &u);
            }
            if rel <= tol {
                break;
            }
            z = vcycle(levels, &diags, &pen, degree, nl - 1, &r, &coarse_solve);
            let rz2 = dot(&r, &z);
            let beta = rz2 / rz;
            rz = rz2;
            for i in 0..n {
                p[i] = z[i] + beta * p[i];
            }
        }
        Ok((u, stats))
    }
}

/// `degree` Chebyshev-Jacobi steps on `A x = r` from the given `x`, on `[lmax / lower, lmax]`.
fn chebyshev(lev: &Level, d: &[f64], pen: &[(usize, f64)], (degree, lower): (usize, f64), r: &[f64], x: &mut [f64]) {
    let n = lev.n;
    let (lo, hi) = (lev.lmax / lower, lev.lmax);
    let theta = 0.5 * (hi + lo);
    let delta = 0.5 * (hi - lo);
    let sigma = theta / delta;
    let mut rho = 1.0 / sigma;
    let mut tmp = vec![0.0; n];
    let mut ax = vec![0.0; n];
    lev.apply(x, pen, &mut tmp, &mut ax);
    let mut res: Vec<f64> = r.iter().zip(&ax).map(|(a, b)| a - b).collect();
    let mut dk: Vec<f64> = (0..n).map(|i| res[i] / d[i] / theta).collect();
    for k in 0..degree {
        for i in 0..n {
            x[i] += dk[i];
        }
        if k + 1 == degree {
            break;
        }
        lev.apply(&dk, pen, &mut tmp, &mut ax);
        for i in 0..n {
            res[i] -= ax[i];
        }
        let rho1 = 1.0 / (2.0 * sigma - rho);
        for i in 0..n {
            dk[i] = rho1 * rho * dk[i] + 2.0 * rho1 / delta * res[i] / d[i];
        }
        rho = rho1;
    }
}

fn prolong(parents: &[Vec<(usize, f64)>], xc: &[f64]) -> Vec<f64> {
    parents.iter().map(|p| p.iter().map(|&(j, w)| w * xc[j]).sum::<f64>()).collect()
}

fn restrict(parents: &[Vec<(usize, f64)>], r: &[f64], nc: usize) -> Vec<f64> {
    let mut out = vec![0.0; nc];
    for (p, &ri) in parents.iter().zip(r) {
        for &(j, w) in p {
            out[j] += w * ri;
        }
    }
    out
}

/// Loop subdivision's masks as the prolongation from `coarse` to `fine` (fine keeps the coarse
/// vertices first; any other fine vertex lies on the coarse edge between its two coarse
/// neighbours): an edge vertex takes 3/8 of each end and 1/8 of each opposite vertex (1/2 of
/// each end on a boundary edge), a kept vertex `(1 - k b) v + b sum of its k neighbours` with
/// Warren's `b = 3 / (8k)` (`3/16` for k = 3), or itself on the boundary.
fn loop_prolongation(coarse: &Mesh, fine: &Mesh) -> Result<Vec<Vec<(usize, f64)>>> {
    let nc = coarse.n_vertices();
    let n = fine.n_vertices();
    if nc >= n {
        return Err(HarmsegError::InvalidParameter("levels must grow".into()));
    }
    let boundary_vertex: Vec<bool> = {
        let mut b = vec![false; nc];
        for (e, f) in coarse.edge_faces().iter().enumerate() {
            if f[1] == usize::MAX || f[0] == f[1] {
                let [a, c] = coarse.edges()[e];
                b[a] = true;
                b[c] = true;
            }
        }
        b
    };
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        if i < nc {
            let nb = coarse.neighbours(i);
            let k = nb.len();
            if boundary_vertex[i] || k == 0 {
                out.push(vec![(i, 1.0)]);
                continue;
            }
            let b = if k == 3 { 3.0 / 16.0 } else { 3.0 / (8.0 * k as f64) };
            let mut p = vec![(i, 1.0 - k as f64 * b)];
            p.extend(nb.iter().map(|&j| (j, b)));
            out.push(p);
            continue;
        }
        let ends: Vec<usize> = fine.neighbours(i).iter().copied().filter(|&j| j < nc).collect();
        if ends.len() != 2 {
            return Err(HarmsegError::InvalidParameter(format!(
                "fine vertex {i} has {} coarse neighbours, not 2: the meshes are not nested",
                ends.len()
            )));
        }
        let (a, c) = (ends[0], ends[1]);
        let slot = coarse.neighbours(a).binary_search(&c).map_err(|_| {
            HarmsegError::InvalidParameter(format!("fine vertex {i}: {a}-{c} is not a coarse edge"))
        })?;
        let e = coarse.neighbour_edges(a)[slot];
        let opp: Vec<usize> = coarse.edge_faces()[e]
            .iter()
            .filter(|&&f| f < coarse.n_faces())
            .map(|&f| *coarse.faces()[f].iter().find(|&&v| v != a && v != c).unwrap())
            .collect();
        if opp.len() == 2 && opp[0] != opp[1] {
            out.push(vec![(a, 0.375), (c, 0.375), (opp[0], 0.125), (opp[1], 0.125)]);
        } else {
            out.push(vec![(a, 0.5), (c, 0.5)]);
        }
    }
    Ok(out)
}
