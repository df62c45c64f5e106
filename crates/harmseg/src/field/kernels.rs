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

/// A column of a half solve: its values (dense) and the ranges of rows where they may be nonzero,
/// increasing. A sparse forward solve's column is nonzero only on the supernodes of its path up
/// the elimination tree; the products below run over those rows only, in increasing order, so
/// they give the dense loops' values bit for bit (the terms they skip are zeros; a product with
/// no common row is -0.0 where the dense loop gives 0.0) at a fraction of the cost.
pub(crate) struct HalfColumn {
    pub x: Vec<f64>,
    pub rows: Vec<std::ops::Range<usize>>,
}

impl HalfColumn {
    /// A dense column (every row may be nonzero).
    #[allow(clippy::single_range_in_vec_init)] // one range of rows, not a Vec of the rows
    pub fn dense(x: Vec<f64>) -> Self {
        let n = x.len();
        HalfColumn { x, rows: vec![0..n] }
    }

    /// `self . t` for a dense `t`.
    pub fn dot(&self, t: &[f64]) -> f64 {
        self.rows.iter().flat_map(|r| r.clone()).map(|i| self.x[i] * t[i]).sum()
    }

    /// `self . other`, over the rows both may be nonzero on. Their ranges are whole supernodes
    /// (or one full range), so two ranges are equal, nested or apart.
    pub fn dot_column(&self, other: &HalfColumn) -> f64 {
        let (a, b) = (&self.rows, &other.rows);
        let (mut i, mut j) = (0, 0);
        let mut common: Vec<std::ops::Range<usize>> = Vec::new();
        while i < a.len() && j < b.len() {
            let (lo, hi) = (a[i].start.max(b[j].start), a[i].end.min(b[j].end));
            if lo < hi {
                common.push(lo..hi);
            }
            if a[i].end <= b[j].end {
                i += 1;
            } else {
                j += 1;
            }
        }
        common.into_iter().flatten().map(|r| self.x[r] * other.x[r]).sum()
    }

    /// `out += c self`.
    pub fn add_to(&self, c: f64, out: &mut [f64]) {
        for r in &self.rows {
            for (o, y) in out[r.clone()].iter_mut().zip(&self.x[r.clone()]) {
                *o += c * y;
            }
        }
    }
}

/// `L^-1 e_i` for a supernodal Cholesky factor `L` (values `l`, `super_of_row` the supernode of
/// each row), `i` a permuted index: a sparse forward solve that touches only the supernodes on the
/// path from `i`'s up the elimination tree (the rest of the result is 0).
pub(crate) fn sparse_forward(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], super_of_row: &[u32], i: usize) -> HalfColumn {
    let mut x = vec![0.0; super_of_row.len()];
    let rows = sparse_forward_in(sn, l, super_of_row, i, &mut x);
    HalfColumn { x, rows }
}

/// [`sparse_forward`] into `x`, which must be zero (n entries); returns the row ranges it wrote.
pub(crate) fn sparse_forward_in(
    sn: &SymbolicSupernodalCholesky<usize>,
    l: &[f64],
    super_of_row: &[u32],
    i: usize,
    x: &mut [f64],
) -> Vec<std::ops::Range<usize>> {
    let llt = SupernodalLltRef::<usize, f64>::new(sn, l);
    let mut rows = Vec::new();
    x[i] = 1.0;
    let mut s = super_of_row[i] as usize;
    loop {
        let node = llt.supernode(s);
        let start = node.start();
        let pattern = node.pattern();
        let m = node.val();
        let size = m.ncols();
        rows.push(start..start + size);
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
    rows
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A column with the given nonzero row ranges, values from a fixed sequence.
    fn column(n: usize, rows: &[std::ops::Range<usize>], seed: f64) -> HalfColumn {
        let mut x = vec![0.0; n];
        for (k, i) in rows.iter().flat_map(|r| r.clone()).enumerate() {
            x[i] = ((k as f64 + seed) * 0.7548776662).fract() - 0.5;
        }
        HalfColumn { x, rows: rows.to_vec() }
    }

    fn dense_dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    #[test]
    fn half_columns_products_equal_the_dense_loops_bit_for_bit() {
        let n = 40;
        let a = column(n, &[2..5, 9..14, 20..31, 36..40], 0.1);
        let b = column(n, &[0..2, 9..14, 31..36, 36..40], 0.3);
        let c = column(n, &[20..31], 0.7);
        let full = HalfColumn::dense(column(n, &[0..n], 0.9).x);
        let t: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        // Bit for bit, but for the sign of a zero (no common row: -0.0 against the dense 0.0).
        let same = |x: f64, y: f64| if x == 0.0 { y == 0.0 } else { x.to_bits() == y.to_bits() };
        for (p, q) in [(&a, &b), (&b, &a), (&a, &c), (&b, &c), (&a, &full), (&full, &c), (&full, &full)] {
            assert!(same(p.dot_column(q), dense_dot(&p.x, &q.x)));
            assert!(same(p.dot(&t), dense_dot(&p.x, &t)));
        }
        assert_ne!(a.dot_column(&b), 0.0, "the columns share rows");
        let mut out = t.clone();
        let mut want = t.clone();
        a.add_to(1.5, &mut out);
        for (w, y) in want.iter_mut().zip(&a.x) {
            *w += 1.5 * y;
        }
        assert_eq!(out, want);
    }
}
