//! Sparse kernels shared by the field's solvers (the two-ring [`super::FieldSolver`] and the
//! one-ring [`super::OneRingSolver`]): sparse forward solves with a supernodal factor, the
//! one-ring route's row-major backward solve, the least-squares residual, and the size thresholds
//! for threads and refinement.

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

/// `L^-1 e_i` for each `i` of `starts`, for a supernodal Cholesky factor `L` (values `l`,
/// `super_of_row` the supernode of each row), `i` permuted indices: sparse forward solves that
/// touch only the supernodes on the path from `i`'s up the elimination tree (the rest of each
/// result is 0), as [`sparse_forward_many_in`] computes them.
pub(crate) fn sparse_forward_many(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], super_of_row: &[u32], starts: &[usize]) -> Vec<HalfColumn> {
    let mut xs: Vec<Vec<f64>> = starts.iter().map(|_| vec![0.0; super_of_row.len()]).collect();
    let rows = {
        let mut views: Vec<&mut [f64]> = xs.iter_mut().map(|x| x.as_mut_slice()).collect();
        sparse_forward_many_in(sn, l, super_of_row, starts, &mut views)
    };
    xs.into_iter().zip(rows).map(|(x, rows)| HalfColumn { x, rows }).collect()
}

/// The sparse forward solves of [`sparse_forward_many`] into `xs` (`starts[c]` into `xs[c]`,
/// each zero). A column's values are those of its own solve alone (the same operations in the
/// same order), but the supernodes are visited once, in order, for all the columns whose paths
/// hold them, so a supernode on several paths (the top of the tree is on all) is read from memory
/// once and then from cache. Returns each column's row ranges.
pub(crate) fn sparse_forward_many_in(
    sn: &SymbolicSupernodalCholesky<usize>,
    l: &[f64],
    super_of_row: &[u32],
    starts: &[usize],
    xs: &mut [&mut [f64]],
) -> Vec<Vec<std::ops::Range<usize>>> {
    let llt = SupernodalLltRef::<usize, f64>::new(sn, l);
    // Each column's path up the elimination tree (increasing supernodes), and their union.
    let paths: Vec<Vec<usize>> = starts
        .iter()
        .map(|&i| {
            let mut path = vec![super_of_row[i] as usize];
            while let Some(&row) = llt.supernode(*path.last().unwrap_or(&0)).pattern().first() {
                path.push(super_of_row[row] as usize);
            }
            path
        })
        .collect();
    let mut union: Vec<usize> = paths.iter().flatten().copied().collect();
    union.sort_unstable();
    union.dedup();
    for (x, &i) in xs.iter_mut().zip(starts) {
        x[i] = 1.0;
    }
    let mut next = vec![0usize; starts.len()];
    let mut rows = vec![Vec::new(); starts.len()];
    for s in union {
        let node = llt.supernode(s);
        let (start, pattern, m) = (node.start(), node.pattern(), node.val());
        for (c, x) in xs.iter_mut().enumerate() {
            if paths[c].get(next[c]) != Some(&s) {
                continue;
            }
            next[c] += 1;
            rows[c].push(start..start + m.ncols());
            forward_supernode(start, pattern, m, x);
        }
    }
    rows
}

/// One supernode of a forward solve: `x_top <- Ls_top^-1 x_top` column by column, then
/// `x[pattern] -= Ls_bot x_top`. faer stores a supernode's values column-major, so the columns
/// are slices; any other layout is copied first (as in [`backward_rows`]).
fn forward_supernode(start: usize, pattern: &[usize], m: faer::MatRef<'_, f64>, x: &mut [f64]) {
    match m.try_as_col_major() {
        Some(cm) => forward_columns(start, pattern, cm, x),
        None => {
            let owned = m.to_owned();
            if let Some(cm) = owned.as_ref().try_as_col_major() {
                forward_columns(start, pattern, cm, x);
            }
        }
    }
}

/// [`forward_supernode`] on a column-major supernode.
fn forward_columns(start: usize, pattern: &[usize], cm: faer::MatRef<'_, f64, usize, usize, faer::ContiguousFwd>, x: &mut [f64]) {
    let size = cm.ncols();
    let mut below: Vec<(&[f64], f64)> = Vec::new();
    for j in 0..size {
        let c = cm.col(j).as_slice();
        let xj = x[start + j] / c[j];
        x[start + j] = xj;
        if xj == 0.0 {
            continue;
        }
        for (r, &lij) in c[j + 1..size].iter().enumerate() {
            x[start + j + 1 + r] -= lij * xj;
        }
        below.push((&c[size..], xj));
    }
    subtract_below(x, pattern, &below);
}

/// `x[pattern[r]] -= sum_j c_j[r] x_j` over the columns `(c_j, x_j)` of `below`, in their order:
/// each row's terms are subtracted one by one in column order, as the column-by-column loop did
/// (so the values are the same bit for bit), but a block of [`ROWS`] rows at a time, in registers,
/// and each row of `x` (scattered through `pattern`) is read and written once instead of once per
/// column.
fn subtract_below(x: &mut [f64], pattern: &[usize], below: &[(&[f64], f64)]) {
    if below.is_empty() {
        return;
    }
    let mut b = 0;
    while b + ROWS <= pattern.len() {
        let rows = &pattern[b..b + ROWS];
        let mut acc = [0.0f64; ROWS];
        for (a, &row) in acc.iter_mut().zip(rows) {
            *a = x[row];
        }
        for &(c, xj) in below {
            let c = &c[b..b + ROWS];
            for t in 0..ROWS {
                acc[t] -= c[t] * xj;
            }
        }
        for (&a, &row) in acc.iter().zip(rows) {
            x[row] = a;
        }
        b += ROWS;
    }
    for (r, &row) in pattern.iter().enumerate().skip(b) {
        let mut a = x[row];
        for &(c, xj) in below {
            a -= c[r] * xj;
        }
        x[row] = a;
    }
}

/// Rows per block of [`subtract_below`].
const ROWS: usize = 8;

/// `X <- L^-T X` for a supernodal Cholesky factor `L` (values `l`) and `X` row-major with `k`
/// columns (row `r` is `x[r * k..(r + 1) * k]`): the backward half of the one-ring route's
/// multi-column solve. faer's `l_transpose_solve_with_conj` takes the columns apart (a row's
/// values in `k` cache lines) and calls a dense product per supernode, most of which are a few
/// columns wide at a million vertices. Here a row is one run of `k` values, and each supernode
/// updates its columns from the rows below it 4 columns at a time, in registers, compiled for
/// AVX2 where the processor has it (no fused multiply-add: the same bits on every processor).
pub(crate) fn backward_many(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], x: &mut [f64], k: usize) {
    match k {
        0 => {}
        1..=4 => padded::<4>(sn, l, x, k),
        _ => padded::<8>(sn, l, x, k),
    }
}

/// The row width [`backward_many`] solves `k` columns in without copying them (`k` padded with
/// zero columns).
pub(crate) fn backward_width(k: usize) -> usize {
    match k {
        0..=4 => 4,
        5..=8 => 8,
        _ => k,
    }
}

/// [`backward_many`] for `k` columns in `K`-wide rows (`k <= K`: padded with zeros, which stay
/// zero; `k > K`: `K` columns at a time).
fn padded<const K: usize>(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], x: &mut [f64], k: usize) {
    if k == K {
        return backward_dispatch::<K>(sn, l, x);
    }
    let n = x.len() / k;
    let mut p = vec![0.0; n * K];
    for c0 in (0..k).step_by(K) {
        let w = K.min(k - c0);
        for (row, src) in p.chunks_exact_mut(K).zip(x.chunks_exact(k)) {
            row[..w].copy_from_slice(&src[c0..c0 + w]);
            row[w..].fill(0.0);
        }
        backward_dispatch::<K>(sn, l, &mut p);
        for (row, dst) in p.chunks_exact(K).zip(x.chunks_exact_mut(k)) {
            dst[c0..c0 + w].copy_from_slice(&row[..w]);
        }
    }
}

/// [`backward_rows`], compiled for AVX2 where the processor has it: the library is built for
/// baseline x86-64 (2 doubles to a vector). The body is `#[inline(always)]` so that it takes the
/// feature; a closure passed in would not (measured: SSE2 code and no gain).
fn backward_dispatch<const K: usize>(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], x: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked just above).
        return unsafe { backward_avx2::<K>(sn, l, x) };
    }
    backward_rows::<K>(sn, l, x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn backward_avx2<const K: usize>(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], x: &mut [f64]) {
    backward_rows::<K>(sn, l, x)
}

/// The supernodes of [`backward_many`] from the root down.
#[inline(always)]
fn backward_rows<const K: usize>(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], x: &mut [f64]) {
    let llt = SupernodalLltRef::<usize, f64>::new(sn, l);
    for s in (0..sn.n_supernodes()).rev() {
        let node = llt.supernode(s);
        let (start, pattern, m) = (node.start(), node.pattern(), node.val());
        // faer stores a supernode column-major; any other layout is copied first.
        match m.try_as_col_major() {
            Some(cm) => backward_supernode::<K>(start, pattern, cm, x),
            None => {
                let owned = m.to_owned();
                if let Some(cm) = owned.as_ref().try_as_col_major() {
                    backward_supernode::<K>(start, pattern, cm, x);
                }
            }
        }
    }
}

/// One supernode of [`backward_rows`]: for each of its columns `j`,
/// `x_j -= sum_i L[pattern_i, j] x[pattern_i]` over the rows below (already solved), then its own
/// triangle, `x_j = (x_j - sum_{r > j} L[r, j] x_r) / L[j, j]` from its last column to its first.
#[inline(always)]
fn backward_supernode<const K: usize>(
    start: usize,
    pattern: &[usize],
    cm: faer::MatRef<'_, f64, usize, usize, faer::ContiguousFwd>,
    x: &mut [f64],
) {
    const J: usize = 4;
    let size = cm.ncols();
    let p = pattern.len();
    let mut j0 = 0;
    while j0 < size {
        let jb = J.min(size - j0);
        let cs: [&[f64]; J] = std::array::from_fn(|b| if b < jb { &cm.col(j0 + b).as_slice()[size..size + p] } else { &[][..] });
        let mut acc = [[0.0f64; K]; J];
        if jb == J {
            for (i, &r) in pattern.iter().enumerate() {
                let xr: [f64; K] = std::array::from_fn(|t| x[r * K + t]);
                for b in 0..J {
                    let c = cs[b][i];
                    for t in 0..K {
                        acc[b][t] += c * xr[t];
                    }
                }
            }
        } else {
            for (b, cb) in cs.iter().enumerate().take(jb) {
                for (&c, &r) in cb.iter().zip(pattern) {
                    for t in 0..K {
                        acc[b][t] += c * x[r * K + t];
                    }
                }
            }
        }
        for (b, a) in acc.iter().enumerate().take(jb) {
            let xj = &mut x[(start + j0 + b) * K..(start + j0 + b + 1) * K];
            for t in 0..K {
                xj[t] -= a[t];
            }
        }
        j0 += jb;
    }
    for j in (0..size).rev() {
        let c = cm.col(j).as_slice();
        let mut acc = [0.0f64; K];
        for r in j + 1..size {
            for t in 0..K {
                acc[t] += c[r] * x[(start + r) * K + t];
            }
        }
        let d = c[j];
        let xj = &mut x[(start + j) * K..(start + j + 1) * K];
        for t in 0..K {
            xj[t] = (xj[t] - acc[t]) / d;
        }
    }
}

/// The supernode of each (permuted) row of a supernodal analysis, for [`sparse_forward_many`]; empty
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

    /// The old single-column forward solve, column by column (every update of a row below the
    /// supernode in its own step): the reference the blocked kernel must equal bit for bit.
    fn forward_column_by_column(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], super_of_row: &[u32], i: usize) -> Vec<f64> {
        let llt = SupernodalLltRef::<usize, f64>::new(sn, l);
        let mut x = vec![0.0; super_of_row.len()];
        x[i] = 1.0;
        let mut s = super_of_row[i] as usize;
        loop {
            let node = llt.supernode(s);
            let (start, pattern, m) = (node.start(), node.pattern(), node.val());
            for j in 0..m.ncols() {
                let xj = x[start + j] / m[(j, j)];
                x[start + j] = xj;
                if xj == 0.0 {
                    continue;
                }
                for r in j + 1..m.ncols() {
                    x[start + r] -= m[(r, j)] * xj;
                }
                for (k, &row) in pattern.iter().enumerate() {
                    x[row] -= m[(m.ncols() + k, j)] * xj;
                }
            }
            match pattern.first() {
                Some(&row) => s = super_of_row[row] as usize,
                None => break,
            }
        }
        x
    }

    /// A supernodal factor of a 40 x 30 grid plane's graph Laplacian plus a shift: the values,
    /// the analysis and the supernode of each row.
    fn grid_factor() -> (Vec<f64>, SymbolicCholesky<usize>, Vec<u32>) {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering};
        use faer::sparse::linalg::SupernodalThreshold;
        use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
        use faer::{Par, Side};
        let m = crate::mesh::shapes::grid_plane(40, 30, 4.0, 3.0);
        let n = m.n_vertices();
        let (mut col_ptr, mut row_idx, mut val) = (vec![0usize], Vec::new(), Vec::new());
        for i in 0..n {
            let mut entries: Vec<(usize, f64)> = m.neighbours(i).iter().map(|&j| (j, -1.0)).collect();
            entries.push((i, m.neighbours(i).len() as f64 + 0.05));
            entries.sort_by_key(|e| e.0);
            for (j, v) in entries {
                row_idx.push(j);
                val.push(v);
            }
            col_ptr.push(row_idx.len());
        }
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let params = CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL, ..Default::default() };
        let symbolic = factorize_symbolic_cholesky(pattern.as_ref(), Side::Lower, SymmetricOrdering::Amd, params).unwrap();
        let mut l = vec![0.0; symbolic.len_val()];
        let mat = SparseColMatRef::new(pattern.as_ref(), &val);
        let mut buf = MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
        symbolic.factorize_numeric_llt(&mut l, mat, Side::Lower, Default::default(), Par::Seq, MemStack::new(&mut buf), Default::default()).unwrap();
        let super_of_row = supernode_of_rows(&symbolic, n);
        (l, symbolic, super_of_row)
    }

    #[test]
    fn the_row_major_backward_solve_equals_faers_for_any_number_of_columns() {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::{Conj, Mat, Par};
        let (l, symbolic, super_of_row) = grid_factor();
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { panic!("not supernodal") };
        let n = super_of_row.len();
        // Supernodes wider than one block of 4 columns, and narrower ones.
        let widths: Vec<usize> = (0..sn.n_supernodes()).map(|s| sn.supernode_end()[s] - sn.supernode_begin()[s]).collect();
        assert!(widths.iter().any(|&w| w > 4) && widths.iter().any(|&w| w % 4 != 0), "{widths:?}");
        let llt = SupernodalLltRef::<usize, f64>::new(sn, &l);
        // Padded to 4 and to 8, exactly 4 and 8, and past 8 (8 at a time).
        for k in [1, 3, 4, 6, 8, 11] {
            let b = Mat::<f64>::from_fn(n, k, |r, c| ((r * 31 + c * 17) as f64 * 0.618).fract() - 0.5);
            let mut want = b.clone();
            let mut buf = MemBuffer::new(sn.solve_in_place_scratch::<f64>(k, Par::Seq));
            llt.l_transpose_solve_with_conj(Conj::No, want.as_mut(), Par::Seq, MemStack::new(&mut buf));
            let mut x: Vec<f64> = (0..n * k).map(|i| b[(i / k, i % k)]).collect();
            backward_many(sn, &l, &mut x, k);
            let scale = (0..n * k).fold(0.0f64, |a, i| a.max(want[(i / k, i % k)].abs()));
            let err = (0..n * k).fold(0.0f64, |a, i| a.max((x[i] - want[(i / k, i % k)]).abs()));
            assert!(err <= 1e-12 * scale, "{k} columns: {err:e} from faer's backward solve (scale {scale:e})");
        }
    }

    #[test]
    fn the_many_column_forward_solve_equals_each_column_alone_and_the_full_solve() {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::{Conj, Mat, Par};
        let (l, symbolic, super_of_row) = grid_factor();
        let n = super_of_row.len();
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { panic!("not supernodal") };
        assert!(sn.n_supernodes() > 20, "{} supernodes", sn.n_supernodes());
        // Columns from all over the tree, one twice, and one at the last row (the root).
        let starts = [0, 17, 400, n / 2, 17, n - 1, 901, 1111];
        let many = sparse_forward_many(sn, &l, &super_of_row, &starts);
        let llt = SupernodalLltRef::<usize, f64>::new(sn, &l);
        for (c, &i) in starts.iter().enumerate() {
            // Bit for bit the old column-by-column solve of this column alone.
            let alone = forward_column_by_column(sn, &l, &super_of_row, i);
            let same = many[c].x.iter().zip(&alone).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "column {c} (row {i}) differs from its solve alone");
            // Zero outside its rows.
            let mut inside = vec![false; n];
            for r in many[c].rows.iter().flat_map(|r| r.clone()) {
                inside[r] = true;
            }
            assert!(many[c].x.iter().zip(&inside).all(|(x, &k)| k || *x == 0.0), "column {c} is nonzero outside its rows");
            // And faer's own dense forward solve of e_i, to rounding.
            let mut e = Mat::<f64>::zeros(n, 1);
            e[(i, 0)] = 1.0;
            let mut buf = MemBuffer::new(sn.solve_in_place_scratch::<f64>(1, Par::Seq));
            llt.l_solve_with_conj(Conj::No, e.as_mut(), Par::Seq, MemStack::new(&mut buf));
            let err = (0..n).map(|r| (e[(r, 0)] - many[c].x[r]).abs()).fold(0.0, f64::max);
            assert!(err < 1e-12, "column {c}: {err:e} from faer's forward solve");
        }
    }
}
