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
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked just above).
        return unsafe { forward_many_avx2(sn, l, super_of_row, starts, xs) };
    }
    forward_many(sn, l, super_of_row, starts, xs)
}

/// [`forward_many`] compiled for AVX2 (as [`backward_dispatch`]; no fused multiply-add, so the
/// same bits as the baseline build: unit test).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn forward_many_avx2(
    sn: &SymbolicSupernodalCholesky<usize>,
    l: &[f64],
    super_of_row: &[u32],
    starts: &[usize],
    xs: &mut [&mut [f64]],
) -> Vec<Vec<std::ops::Range<usize>>> {
    forward_many(sn, l, super_of_row, starts, xs)
}

/// The body of [`sparse_forward_many_in`].
#[inline(always)]
fn forward_many(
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

/// A supernode's values, column-major (its columns are slices).
type ColMajor<'a> = faer::MatRef<'a, f64, usize, usize, faer::ContiguousFwd>;

/// The supernode `m` column-major: faer stores a supernode so; any other layout is copied into
/// `owned` first. A view, not a closure taking one, so that the kernels' bodies stay inline in
/// their AVX2 builds (a closure called from two places was compiled apart, without the feature).
#[inline(always)]
fn col_major<'a>(m: faer::MatRef<'a, f64>, owned: &'a mut Option<faer::Mat<f64>>) -> Option<ColMajor<'a>> {
    match m.try_as_col_major() {
        Some(cm) => Some(cm),
        None => owned.insert(m.to_owned()).as_ref().try_as_col_major(),
    }
}

/// One supernode of a forward solve: `x_top <- Ls_top^-1 x_top` column by column, then
/// `x[pattern] -= Ls_bot x_top`.
#[inline(always)]
fn forward_supernode(start: usize, pattern: &[usize], m: faer::MatRef<'_, f64>, x: &mut [f64]) {
    let mut owned = None;
    if let Some(cm) = col_major(m, &mut owned) {
        forward_columns(start, pattern, cm, x);
    }
}

/// [`forward_supernode`] on a column-major supernode. The columns below go to
/// [`subtract_below`] [`BELOW`] at a time (the same bits as all at once: a row's terms keep their
/// order, and the rows below are not the supernode's own), without an allocation per supernode.
#[inline(always)]
fn forward_columns(start: usize, pattern: &[usize], cm: ColMajor<'_>, x: &mut [f64]) {
    let size = cm.ncols();
    let mut below: [(&[f64], f64); BELOW] = [(&[], 0.0); BELOW];
    let mut nb = 0;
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
        below[nb] = (&c[size..], xj);
        nb += 1;
        if nb == BELOW {
            subtract_below(x, pattern, &below);
            nb = 0;
        }
    }
    subtract_below(x, pattern, &below[..nb]);
}

/// Columns per call of [`subtract_below`] in [`forward_columns`].
const BELOW: usize = 16;

/// `x[pattern[r]] -= sum_j c_j[r] x_j` over the columns `(c_j, x_j)` of `below`, in their order:
/// each row's terms are subtracted one by one in column order, as the column-by-column loop did
/// (so the values are the same bit for bit), but a block of [`ROWS`] rows at a time, in registers,
/// and each row of `x` (scattered through `pattern`) is read and written once instead of once per
/// column.
#[inline(always)]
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
    let all = || (0..sn.n_supernodes()).rev();
    match k {
        0 => {}
        1..=4 => padded::<4>(x, k, |x| backward_dispatch::<4>(sn, l, all(), x)),
        _ => padded::<8>(x, k, |x| backward_dispatch::<8>(sn, l, all(), x)),
    }
}

/// [`backward_many`] on two threads by the tree's `split` ([`TreeSplit`]): the top first, then
/// each group, the second on its own copy of the rows it reads (the top's and its own), so each
/// thread streams half of the factor with all the columns at once. At 885k vertices, with the
/// columns in two halves instead, one per thread, each streaming the whole factor, a stroke's 8
/// columns took 165 ms against 103 ms now (medians, with the forward solves;
/// docs/BENCHMARKS.md, "One pass over the factor for the Woodbury columns"). Every row's values
/// come from the same operations in the same order as in [`backward_many`]: the same bits.
pub(crate) fn backward_many_split(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], split: &TreeSplit, x: &mut [f64], k: usize) {
    match k {
        0 => {}
        1..=4 => padded::<4>(x, k, |x| backward_split::<4>(sn, l, split, x)),
        _ => padded::<8>(x, k, |x| backward_split::<8>(sn, l, split, x)),
    }
}

/// The body of [`backward_many_split`] on rows `K` wide: [`backward_split_in`] with the second
/// group's copy from the scratch pool.
fn backward_split<const K: usize>(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], split: &TreeSplit, x: &mut [f64]) {
    match crate::memory::pooled_scratch(x.len()) {
        Ok(mut xb) => backward_split_in::<K>(sn, l, split, x, &mut xb),
        // No memory for the copy: the groups one after the other on this thread.
        Err(_) => {
            backward_dispatch::<K>(sn, l, split.top.iter().rev().copied(), x);
            backward_dispatch::<K>(sn, l, split.backward(0).chain(split.backward(1)), x)
        }
    }
}

/// `X <- L^-T X` (rows `K` wide) on two threads by `split`: the top first, then each group, the
/// second on `xb` (as long as `x`), into which only the rows it reads are copied (the top's and
/// its own; the rest of `xb` is never read), its rows copied back after. The same bits as the
/// solve on one thread.
fn backward_split_in<const K: usize>(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], split: &TreeSplit, x: &mut [f64], xb: &mut [f64]) {
    backward_dispatch::<K>(sn, l, split.top.iter().rev().copied(), x);
    for &r in &split.top_rows {
        xb[r * K..(r + 1) * K].copy_from_slice(&x[r * K..(r + 1) * K]);
    }
    take_group_rows(sn, &split.groups[1], x, xb, K);
    rayon::join(|| backward_dispatch::<K>(sn, l, split.backward(0), x), || backward_dispatch::<K>(sn, l, split.backward(1), xb));
    take_group_rows(sn, &split.groups[1], xb, x, K);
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

/// `solve` (a backward solve of rows `K` wide) on `x`'s `k` columns: in place where `k == K`,
/// else through `K`-wide copies (`k < K`: padded with zeros, which stay zero; `k > K`: `K`
/// columns at a time).
fn padded<const K: usize>(x: &mut [f64], k: usize, solve: impl Fn(&mut [f64])) {
    if k == K {
        return solve(x);
    }
    let n = x.len() / k;
    // Every value of `p` is written before it is read.
    let (mut kept, mut fresh);
    let p: &mut [f64] = match crate::memory::pooled_scratch(n * K) {
        Ok(b) => {
            kept = b;
            &mut kept
        }
        Err(_) => {
            fresh = vec![0.0; n * K];
            &mut fresh
        }
    };
    for c0 in (0..k).step_by(K) {
        let w = K.min(k - c0);
        for (row, src) in p.chunks_exact_mut(K).zip(x.chunks_exact(k)) {
            row[..w].copy_from_slice(&src[c0..c0 + w]);
            row[w..].fill(0.0);
        }
        solve(p);
        for (row, dst) in p.chunks_exact(K).zip(x.chunks_exact_mut(k)) {
            dst[c0..c0 + w].copy_from_slice(&row[..w]);
        }
    }
}

/// The backward step of the supernodes `order` (each after the rows below it) on `x`, row-major
/// `K` wide, compiled for AVX2 where the processor has it: the library is built for baseline
/// x86-64 (2 doubles to a vector). The body is `#[inline(always)]` so that it takes the feature;
/// a closure passed in would not (measured: SSE2 code and no gain).
fn backward_dispatch<const K: usize>(
    sn: &SymbolicSupernodalCholesky<usize>,
    l: &[f64],
    order: impl Iterator<Item = usize>,
    x: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked just above).
        return unsafe { backward_avx2::<K>(sn, l, order, x) };
    }
    backward_rows::<K>(sn, l, order, x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn backward_avx2<const K: usize>(
    sn: &SymbolicSupernodalCholesky<usize>,
    l: &[f64],
    order: impl Iterator<Item = usize>,
    x: &mut [f64],
) {
    backward_rows::<K>(sn, l, order, x)
}

/// The supernodes `order` of a backward solve (`(0..n_supernodes).rev()` for all of it).
#[inline(always)]
fn backward_rows<const K: usize>(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], order: impl Iterator<Item = usize>, x: &mut [f64]) {
    let llt = SupernodalLltRef::<usize, f64>::new(sn, l);
    let mut below = Vec::new();
    for s in order {
        let node = llt.supernode(s);
        let mut owned = None;
        let Some(cm) = col_major(node.val(), &mut owned) else { continue };
        if K == 1 {
            backward_supernode_one(node.start(), node.pattern(), cm, x, &mut below)
        } else {
            backward_supernode::<K>(node.start(), node.pattern(), cm, x)
        }
    }
}

/// [`backward_supernode`] for one column (`K = 1`), where there is nothing to vectorize across
/// columns: the rows below are gathered once into `below`, and each column's sums are dot products
/// over contiguous values, [`LANES`] partial sums at a time (in a fixed order: the same bits on
/// every processor).
#[inline(always)]
fn backward_supernode_one(
    start: usize,
    pattern: &[usize],
    cm: ColMajor<'_>,
    x: &mut [f64],
    below: &mut Vec<f64>,
) {
    let size = cm.ncols();
    below.clear();
    below.extend(pattern.iter().map(|&r| x[r]));
    for j in 0..size {
        let c = cm.col(j).as_slice();
        x[start + j] -= dot_lanes(&c[size..], below);
    }
    for j in (0..size).rev() {
        let c = cm.col(j).as_slice();
        let acc = dot_lanes(&c[j + 1..size], &x[start + j + 1..start + size]);
        x[start + j] = (x[start + j] - acc) / c[j];
    }
}

/// Partial sums of [`dot_lanes`].
const LANES: usize = 8;

/// `a . b` in [`LANES`] partial sums (element `i` into sum `i % LANES`), added in order at the end.
#[inline(always)]
fn dot_lanes(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for t in 0..LANES {
            acc[t] += x[t] * y[t];
        }
    }
    for (t, (x, y)) in ra.iter().zip(rb).enumerate() {
        acc[t] += x * y;
    }
    acc.iter().sum()
}

/// One supernode of [`backward_rows`]: for each of its columns `j`,
/// `x_j -= sum_i L[pattern_i, j] x[pattern_i]` over the rows below (already solved), then its own
/// triangle, `x_j = (x_j - sum_{r > j} L[r, j] x_r) / L[j, j]` from its last column to its first.
#[inline(always)]
fn backward_supernode<const K: usize>(
    start: usize,
    pattern: &[usize],
    cm: ColMajor<'_>,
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
            let [c0, c1, c2, c3] = cs;
            for ((((&r, &a0), &a1), &a2), &a3) in pattern.iter().zip(c0).zip(c1).zip(c2).zip(c3) {
                let xr = row::<K>(x, r);
                for (b, c) in [a0, a1, a2, a3].into_iter().enumerate() {
                    for t in 0..K {
                        acc[b][t] += c * xr[t];
                    }
                }
            }
        } else {
            for (b, cb) in cs.iter().enumerate().take(jb) {
                for (&c, &r) in cb.iter().zip(pattern) {
                    let xr = row::<K>(x, r);
                    for t in 0..K {
                        acc[b][t] += c * xr[t];
                    }
                }
            }
        }
        for (b, a) in acc.iter().enumerate().take(jb) {
            let xj = row_mut::<K>(x, start + j0 + b);
            for t in 0..K {
                xj[t] -= a[t];
            }
        }
        j0 += jb;
    }
    for j in (0..size).rev() {
        let c = cm.col(j).as_slice();
        let mut acc = [0.0f64; K];
        for (r, &cr) in c.iter().enumerate().take(size).skip(j + 1) {
            let xr = row::<K>(x, start + r);
            for t in 0..K {
                acc[t] += cr * xr[t];
            }
        }
        let d = c[j];
        let xj = row_mut::<K>(x, start + j);
        for t in 0..K {
            xj[t] = (xj[t] - acc[t]) / d;
        }
    }
}

/// Row `r` of `x`, row-major `K` wide: one bounds check, and the compiler loads it as vectors
/// (indexing each value apart had it gather them one by one).
#[inline(always)]
fn row<const K: usize>(x: &[f64], r: usize) -> &[f64; K] {
    x[r * K..(r + 1) * K].try_into().expect("K values")
}

/// [`row`], mutable.
#[inline(always)]
fn row_mut<const K: usize>(x: &mut [f64], r: usize) -> &mut [f64; K] {
    (&mut x[r * K..(r + 1) * K]).try_into().expect("K values")
}

/// A supernodal elimination tree in postorder: each supernode's children, the first supernode
/// of its subtree (a subtree is the contiguous range `first[s]..=s`) and the subtree's work, the
/// sum of `cost(width, rows below)` over its supernodes. Shared by the split solve
/// ([`TreeSplit`]) and the threaded factorization (`field/factor.rs`).
pub(crate) struct Tree {
    pub children: Vec<Vec<usize>>,
    pub roots: Vec<usize>,
    pub first: Vec<usize>,
    pub work: Vec<usize>,
    pub total: usize,
}

impl Tree {
    /// `sn`'s tree, `None` when its supernodes are not in postorder.
    pub fn new(sn: &SymbolicSupernodalCholesky<usize>, cost: impl Fn(usize, usize) -> usize) -> Option<Tree> {
        let ns = sn.n_supernodes();
        let (begin, end) = (sn.supernode_begin(), sn.supernode_end());
        let n = if ns == 0 { 0 } else { end[ns - 1] };
        let mut super_of_row = vec![0usize; n];
        for s in 0..ns {
            super_of_row[begin[s]..end[s]].fill(s);
        }
        let (mut children, mut roots) = (vec![Vec::new(); ns], Vec::new());
        let (mut first, mut count, mut work): (Vec<usize>, _, _) = ((0..ns).collect(), vec![1usize; ns], vec![0usize; ns]);
        for s in 0..ns {
            let pattern = sn.supernode(s).pattern();
            work[s] += cost(end[s] - begin[s], pattern.len());
            match pattern.first().map(|&r| super_of_row[r]) {
                None => roots.push(s),
                Some(p) if p > s => {
                    children[p].push(s);
                    first[p] = first[p].min(first[s]);
                    count[p] += count[s];
                    work[p] += work[s];
                }
                Some(_) => return None,
            }
        }
        // Postorder: each subtree is the contiguous range of supernodes below its root.
        if (0..ns).any(|s| s + 1 - first[s] != count[s]) {
            return None;
        }
        let total = roots.iter().map(|&r| work[r]).sum();
        Some(Tree { children, roots, first, work, total })
    }
}

/// A split of a supernodal elimination tree between two threads, for the solves of each stroke
/// at a million vertices: disjoint subtrees in two groups of about equal work (factor entries),
/// and the `top` above them (their ancestors). A subtree's forward solve changes only its own rows
/// and the top's; its backward solve reads only those and writes only its own. So the two groups
/// run at once, each on its own copy of the column, and the top runs alone (after them forward,
/// before them backward). faer's threaded solve gained nothing on 2 cores (docs/BENCHMARKS.md).
#[derive(Debug)]
pub(crate) struct TreeSplit {
    /// The top's supernodes, increasing.
    top: Vec<usize>,
    /// The top's rows.
    top_rows: Vec<usize>,
    /// Each group's subtrees, as ranges of supernodes (a subtree is contiguous: checked in
    /// [`TreeSplit::new`]), increasing.
    groups: [Vec<std::ops::Range<usize>>; 2],
}

impl TreeSplit {
    /// Group `g`'s supernodes in a forward solve's order (each before its ancestors).
    fn forward(&self, g: usize) -> impl Iterator<Item = usize> + '_ {
        self.groups[g].iter().flat_map(|r| r.clone())
    }

    /// Group `g`'s supernodes in a backward solve's order (each after its ancestors).
    fn backward(&self, g: usize) -> impl Iterator<Item = usize> + '_ {
        self.groups[g].iter().rev().flat_map(|r| r.clone().rev())
    }

    /// The split of `sn`'s tree, `None` when it is not in postorder or has no two groups of at
    /// least a third of the work each.
    pub fn new(sn: &SymbolicSupernodalCholesky<usize>) -> Option<Self> {
        let (begin, end) = (sn.supernode_begin(), sn.supernode_end());
        let pattern = |s: usize| sn.supernode(s).pattern();
        // A supernode's factor entries.
        let own = |s: usize| {
            let w = end[s] - begin[s];
            w * (w + pattern(s).len())
        };
        let Tree { children, roots, first, work, total } = Tree::new(sn, |w, h| w * (w + h))?;
        // The frontier's subtrees in two groups, largest first into the lighter group: the groups
        // and the heavier one's work.
        let assign = |frontier: &[usize]| -> ([Vec<usize>; 2], usize) {
            let mut order = frontier.to_vec();
            order.sort_unstable_by_key(|&s| std::cmp::Reverse(work[s]));
            let (mut groups, mut load) = ([Vec::new(), Vec::new()], [0usize; 2]);
            for s in order {
                let g = usize::from(load[1] < load[0]);
                load[g] += work[s];
                groups[g].push(s);
            }
            (groups, load[0].max(load[1]))
        };
        // The largest subtree gives way to its children (its root goes to the top) until the
        // lighter group has at least a third of the work, then for as long as that lowers the
        // time of a solve: the top's work plus the heavier group's.
        let (mut frontier, mut top, mut top_work) = (roots, Vec::new(), 0usize);
        let expand = |frontier: &mut Vec<usize>, top: &mut Vec<usize>, top_work: &mut usize| -> Option<()> {
            let (i, &s) = frontier.iter().enumerate().filter(|(_, &s)| !children[s].is_empty()).max_by_key(|(_, &s)| work[s])?;
            frontier.swap_remove(i);
            top.push(s);
            *top_work += own(s);
            frontier.extend_from_slice(&children[s]);
            Some(())
        };
        let mut split = assign(&frontier);
        while 3 * (total - top_work - split.1) < total {
            expand(&mut frontier, &mut top, &mut top_work)?;
            split = assign(&frontier);
        }
        for _ in 0..32 {
            let (mut f, mut t, mut tw) = (frontier.clone(), top.clone(), top_work);
            if expand(&mut f, &mut t, &mut tw).is_none() {
                break;
            }
            let g = assign(&f);
            if tw + g.1 >= top_work + split.1 {
                break;
            }
            (frontier, top, top_work, split) = (f, t, tw, g);
        }
        let groups = split.0.map(|g| {
            let mut ranges: Vec<std::ops::Range<usize>> = g.iter().map(|&f| first[f]..f + 1).collect();
            ranges.sort_unstable_by_key(|r| r.start);
            ranges
        });
        top.sort_unstable();
        let top_rows = top.iter().flat_map(|&s| begin[s]..end[s]).collect();
        Some(TreeSplit { top, top_rows, groups })
    }
}

/// `x <- L^-T L^-1 x` (a full solve of one column, in the factor's order) on two threads by the
/// tree's `split`: [`forward_split_in`], then [`backward_split_in`] on the same copy. The result
/// is faer's to rounding, not bit for bit.
pub(crate) fn solve_split(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], split: &TreeSplit, x: &mut [f64]) {
    let mut xb = x.to_vec();
    forward_split_in(sn, l, split, x, &mut xb);
    backward_split_in::<1>(sn, l, split, x, &mut xb);
}

/// `x <- L^-1 x` for one dense column on two threads by `split` (the forward half of the
/// two-ring route's refinement step; see [`backward_one_split`]). Not bit for bit
/// [`forward_one`]: the top's rows add up both groups' updates.
pub(crate) fn forward_one_split(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], split: &TreeSplit, x: &mut [f64]) {
    let mut xb = x.to_vec();
    forward_split_in(sn, l, split, x, &mut xb);
}

/// The forward solve of one column on two threads by `split`, `xb` a copy of `x`: each group runs
/// on its own copy, the top's rows add up both groups' updates (`x + x' - x0`), then the top
/// runs alone. Leaves `x` solved (`xb` is scratch).
fn forward_split_in(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], split: &TreeSplit, x: &mut [f64], xb: &mut [f64]) {
    let x0: Vec<f64> = split.top_rows.iter().map(|&r| x[r]).collect();
    rayon::join(|| forward_dispatch(sn, l, split.forward(0), x), || forward_dispatch(sn, l, split.forward(1), xb));
    take_group_rows(sn, &split.groups[1], xb, x, 1);
    for (&r, &v0) in split.top_rows.iter().zip(&x0) {
        x[r] += xb[r] - v0;
    }
    forward_dispatch(sn, l, split.top.iter().copied(), x);
}

/// `to`'s rows of the subtrees `group` (ranges of supernodes) from `from`, rows `width` wide.
fn take_group_rows(sn: &SymbolicSupernodalCholesky<usize>, group: &[std::ops::Range<usize>], from: &[f64], to: &mut [f64], width: usize) {
    let (begin, end) = (sn.supernode_begin(), sn.supernode_end());
    for r in group {
        let rows = begin[r.start] * width..end[r.end - 1] * width;
        to[rows.clone()].copy_from_slice(&from[rows]);
    }
}

/// `x <- L^-1 x` for one dense column, in the factor's order (every supernode; the zero entries
/// skip their columns): the forward half of the two-ring route's refinement step where its tree
/// does not split ([`forward_one_split`] where it does). faer's `l_solve` calls a dense kernel per
/// supernode, most of which are a few columns wide.
pub(crate) fn forward_one(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], x: &mut [f64]) {
    forward_dispatch(sn, l, 0..sn.n_supernodes(), x)
}

/// `x <- L^-T x` for one dense column, in the factor's order: [`backward_many`]'s kernel one
/// column wide.
pub(crate) fn backward_one(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], x: &mut [f64]) {
    backward_dispatch::<1>(sn, l, (0..sn.n_supernodes()).rev(), x)
}

/// [`backward_one`] on two threads by the tree's `split` ([`backward_many_split`] one column
/// wide): the same bits. The two-ring route's field at every size where the tree splits (later
/// strokes, alternated rounds in one process): on PSB 161 (13.8k vertices) 4.3-4.9 against
/// 4.7-5.4 ms, at 55k 18-20 against 21 ms, at 111k 39 against 44-45 ms (docs/BENCHMARKS.md,
/// "The two-ring route's solves on two threads").
pub(crate) fn backward_one_split(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], split: &TreeSplit, x: &mut [f64]) {
    backward_split::<1>(sn, l, split, x)
}

/// The forward step of the supernodes `order` on a dense column, compiled for AVX2 where the
/// processor has it (as [`backward_dispatch`]).
fn forward_dispatch(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], order: impl Iterator<Item = usize>, x: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked just above).
        return unsafe { forward_dense_avx2(sn, l, order, x) };
    }
    forward_dense(sn, l, order, x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn forward_dense_avx2(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], order: impl Iterator<Item = usize>, x: &mut [f64]) {
    forward_dense(sn, l, order, x)
}

#[inline(always)]
fn forward_dense(sn: &SymbolicSupernodalCholesky<usize>, l: &[f64], order: impl Iterator<Item = usize>, x: &mut [f64]) {
    let llt = SupernodalLltRef::<usize, f64>::new(sn, l);
    for s in order {
        let node = llt.supernode(s);
        forward_supernode(node.start(), node.pattern(), node.val(), x);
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
    fn the_row_major_backward_solve_and_the_single_column_solves_equal_faers() {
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
        // One dense column, forward and backward (the two-ring route's single solves).
        let b: Vec<f64> = (0..n).map(|r| ((r * 13) as f64 * 0.618).fract() - 0.5).collect();
        for forward in [true, false] {
            let mut want = Mat::<f64>::from_fn(n, 1, |r, _| b[r]);
            let mut buf = MemBuffer::new(sn.solve_in_place_scratch::<f64>(1, Par::Seq));
            let mut x = b.clone();
            if forward {
                llt.l_solve_with_conj(Conj::No, want.as_mut(), Par::Seq, MemStack::new(&mut buf));
                forward_one(sn, &l, &mut x);
            } else {
                llt.l_transpose_solve_with_conj(Conj::No, want.as_mut(), Par::Seq, MemStack::new(&mut buf));
                backward_one(sn, &l, &mut x);
            }
            let scale = (0..n).fold(0.0f64, |a, r| a.max(want[(r, 0)].abs()));
            let err = (0..n).fold(0.0f64, |a, r| a.max((x[r] - want[(r, 0)]).abs()));
            assert!(err <= 1e-12 * scale, "forward {forward}: {err:e} from faer's solve (scale {scale:e})");
        }
    }

    #[test]
    fn the_split_multi_column_backward_solve_is_the_sequential_one_bit_for_bit() {
        let (l, symbolic, super_of_row) = grid_factor();
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { panic!("not supernodal") };
        let n = super_of_row.len();
        let split = TreeSplit::new(sn).expect("the grid's tree splits");
        assert!(split.groups.iter().all(|g| !g.is_empty()) && !split.top.is_empty());
        // Padded to 4 and to 8, exactly 4 and 8, and past 8 (8 at a time).
        for k in [1, 3, 4, 6, 8, 11] {
            let b: Vec<f64> = (0..n * k).map(|i| ((i * 29) as f64 * 0.618).fract() - 0.5).collect();
            let (mut want, mut got) = (b.clone(), b.clone());
            backward_many(sn, &l, &mut want, k);
            backward_many_split(sn, &l, &split, &mut got, k);
            let same = want.iter().zip(&got).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "{k} columns: the split solve differs from the sequential one");
            assert!(got != b, "{k} columns: nothing was solved");
        }
    }

    #[test]
    fn the_split_one_column_solves_are_the_sequential_ones() {
        let (l, symbolic, super_of_row) = grid_factor();
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { panic!("not supernodal") };
        let n = super_of_row.len();
        let split = TreeSplit::new(sn).expect("the grid's tree splits");
        let b: Vec<f64> = (0..n).map(|i| ((i * 41) as f64 * 0.618).fract() - 0.5).collect();
        // Backward: bit for bit.
        let (mut want, mut got) = (b.clone(), b.clone());
        backward_one(sn, &l, &mut want);
        backward_one_split(sn, &l, &split, &mut got);
        assert!(want.iter().zip(&got).all(|(a, b)| a.to_bits() == b.to_bits()), "the split backward solve differs");
        assert!(got != b, "nothing was solved backward");
        // Forward: to rounding (the top's rows add up both groups' updates).
        let (mut want, mut got) = (b.clone(), b.clone());
        forward_one(sn, &l, &mut want);
        forward_one_split(sn, &l, &split, &mut got);
        let scale = want.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let err = want.iter().zip(&got).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(err <= 1e-13 * scale && got != b, "the split forward solve is {err:e} off (scale {scale:e})");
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

    #[test]
    fn the_two_thread_full_solve_equals_faers_and_splits_the_tree_into_disjoint_subtrees() {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::{Conj, Mat, Par};
        let (l, symbolic, super_of_row) = grid_factor();
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { panic!("not supernodal") };
        let n = super_of_row.len();
        let split = TreeSplit::new(sn).expect("the grid's tree splits");
        // Every supernode once: in the top or in one group's subtrees.
        let mut seen = vec![0u8; sn.n_supernodes()];
        split.top.iter().for_each(|&s| seen[s] += 1);
        for g in &split.groups {
            assert!(!g.is_empty(), "a group has no subtree");
            g.iter().flat_map(|r| r.clone()).for_each(|s| seen[s] += 1);
        }
        assert!(seen.iter().all(|&k| k == 1), "a supernode is missed or in two places");
        // No group's subtree reaches a row of the other group's: its pattern stays in its own rows
        // or the top's.
        let mut owner = vec![2u8; n];
        for (g, ranges) in split.groups.iter().enumerate() {
            for s in ranges.iter().flat_map(|r| r.clone()) {
                owner[sn.supernode_begin()[s]..sn.supernode_end()[s]].fill(g as u8);
            }
        }
        for (g, ranges) in split.groups.iter().enumerate() {
            for s in ranges.iter().flat_map(|r| r.clone()) {
                assert!(sn.supernode(s).pattern().iter().all(|&r| owner[r] == g as u8 || owner[r] == 2));
            }
        }
        let b: Vec<f64> = (0..n).map(|r| ((r * 37) as f64 * 0.618).fract() - 0.5).collect();
        let mut want = Mat::<f64>::from_fn(n, 1, |r, _| b[r]);
        let llt = SupernodalLltRef::<usize, f64>::new(sn, &l);
        let mut buf = MemBuffer::new(sn.solve_in_place_scratch::<f64>(1, Par::Seq));
        llt.solve_in_place_with_conj(Conj::No, want.as_mut(), Par::Seq, MemStack::new(&mut buf));
        let mut x = b.clone();
        solve_split(sn, &l, &split, &mut x);
        let scale = (0..n).fold(0.0f64, |a, r| a.max(want[(r, 0)].abs()));
        let err = (0..n).fold(0.0f64, |a, r| a.max((x[r] - want[(r, 0)]).abs()));
        assert!(err <= 1e-12 * scale, "{err:e} from faer's full solve (scale {scale:e})");
    }
}
