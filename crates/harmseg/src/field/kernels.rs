//! Sparse kernels shared by the field's solvers (the two-ring [`super::FieldSolver`] and the
//! one-ring [`super::OneRingSolver`]): sparse forward solves with a supernodal factor, the
//! least-squares residual, and the size thresholds for threads and refinement.

use super::constraints::Constraint;
use faer::sparse::linalg::cholesky::supernodal::{SupernodalLltRef, SymbolicSupernodalCholesky};
use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};

/// Meshes with at least this many vertices factor with all threads; smaller ones sequentially.
pub(crate) const PARALLEL_FROM: usize = 100_000;

/// Parts with at least this many vertices refine each updated field once against the sparse
/// system (one more forward and backward solve); smaller ones need not: measured on PSB 161 and
/// its subdivisions, the update without refinement differs from the refined field by 1.6e-12
/// (13.8k vertices), 1.4e-10 (55k) and 2e-9 (221k) in max norm (docs/BENCHMARKS.md).
pub(crate) const REFINE_FROM: usize = 150_000;

/// `L^-1 e_i` for a supernodal Cholesky factor `L` (values `l`, `super_of_row` the supernode of
/// each row), `i` a permuted index: a sparse forward solve that touches only the supernodes on the
/// path from `i`'s up the elimination tree (the rest of the result is 0).
pub(crate) fn sparse_forward(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], super_of_row: &[u32], i: usize) -> Vec<f64> {
    let llt = SupernodalLltRef::<usize, f64>::new(sn, l);
    let mut x = vec![0.0; super_of_row.len()];
    x[i] = 1.0;
    let mut s = super_of_row[i] as usize;
    loop {
        let node = llt.supernode(s);
        let start = node.start();
        let pattern = node.pattern();
        let m = node.val();
        let size = m.ncols();
        // x_top <- Ls_top^-1 x_top, then x[pattern] -= Ls_bot x_top (column by column).
        for j in 0..size {
            let col = m.col(j).try_as_col_major().map(|c| c.as_slice());
            let xj = x[start + j] / m[(j, j)];
            x[start + j] = xj;
            if xj == 0.0 {
                continue;
            }
            match col {
                Some(c) => {
                    for (r, &lij) in c[j + 1..size].iter().enumerate() {
                        x[start + j + 1 + r] -= lij * xj;
                    }
                    for (&row, &lij) in pattern.iter().zip(&c[size..]) {
                        x[row] -= lij * xj;
                    }
                }
                None => {
                    for r in j + 1..size {
                        x[start + r] -= m[(r, j)] * xj;
                    }
                    for (idx, &row) in pattern.iter().enumerate() {
                        x[row] -= m[(size + idx, j)] * xj;
                    }
                }
            }
        }
        match pattern.first() {
            Some(&row) => s = super_of_row[row] as usize,
            None => break,
        }
    }
    x
}

/// The supernode of each (permuted) row of a supernodal analysis, for [`sparse_forward`]; empty
/// for a simplicial one (or more rows than `u32` counts).
pub(crate) fn supernode_of_rows(symbolic: &SymbolicCholesky<usize>, n: usize) -> Vec<u32> {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(sn) if n <= u32::MAX as usize => {
            let mut v = vec![0u32; n];
            let (begin, end) = (sn.supernode_begin(), sn.supernode_end());
            for s in 0..sn.n_supernodes() {
                for x in &mut v[begin[s]..end[s]] {
                    *x = s as u32;
                }
            }
            v
        }
        _ => Vec::new(),
    }
}

/// The least-squares residual `b - A u` in place, given `r = L^T L u`: adds the penalties
/// `m W^2 (u_c - x_c)` of the constraints and negates; returns its max norm. Shared by the
/// iterative refinement of every field solver (`FieldSolver`, `onering`).
pub(crate) fn penalty_residual(r: &mut [f64], u: &[f64], cons: &[Constraint], mult: &[f64], w2: f64) -> f64 {
    for (&(v, x), &m) in cons.iter().zip(mult) {
        r[v] += m * w2 * (u[v] - x);
    }
    let mut rnorm = 0.0f64;
    for x in r.iter_mut() {
        *x = -*x;
        rnorm = rnorm.max(x.abs());
    }
    rnorm
}
