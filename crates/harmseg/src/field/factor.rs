//! The numeric supernodal Cholesky factorization of the one-ring matrix `M` (METHOD.md 4, through
//! [`crate::field::OneRingSolver`]) on two threads, into faer's own layout (its symbolic analysis and
//! value array), so faer's and our solve kernels read it unchanged.
//!
//! faer's numeric factorization is left-looking and sequential over the supernodes; its threads
//! only split the dense products inside a supernode, and gained little: 2.6-3.4 s against
//! 3.1-3.4 s on one thread at 885k vertices, 2 cores (docs/BENCHMARKS.md, "prepare at 885k").
//! The step per supernode here is the same left-looking one (each descendant's update, then a
//! dense Cholesky of the diagonal block and a triangular solve of the rows below), and:
//! - a supernode's columns depend only on its descendants, so the elimination tree's independent
//!   subtrees run at once (rayon's fork-join over the children; subtrees of little work run in
//!   order on one thread);
//! - the large supernodes near the root hold most of the work (at 885k, the 77 above the grain
//!   took about 90% of the time; the root is 2,962 columns wide and takes 4,938 updates). Each
//!   splits its updates by columns between two threads (no copies, no sums), and its dense steps
//!   use faer's threads.
//!
//! The values agree with faer's to rounding (unit tests).

use super::kernels::Tree;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch, LltRegularization};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{Accum, MatMut, MatRef, Par};

/// Products with at most this many multiply-adds run as plain loops (faer's own threshold for
/// its threaded products is 32^3).
const SMALL_PRODUCT: usize = 32 * 32 * 32;

/// A matrix's lower triangle in the factor's order, one column per row of the factor: the rows
/// `>= j` of column `j` and their values (unsorted).
pub struct LowerColumns {
    col_ptr: Vec<usize>,
    row_idx: Vec<u32>,
    val: Vec<f64>,
}

impl LowerColumns {
    /// The lower triangle of the symmetric matrix in full CSC `(col_ptr, row_idx, val)` (both
    /// triangles, vertex order), permuted by `(fwd, inv)`: factor position `j` is vertex `fwd[j]`.
    pub fn permuted(col_ptr: &[usize], row_idx: &[usize], val: &[f64], fwd: &[usize], inv: &[usize]) -> Self {
        let n = fwd.len();
        let nnz = (col_ptr[n] + n) / 2;
        let (mut cp, mut ri, mut vv) = (Vec::with_capacity(n + 1), Vec::with_capacity(nnz), Vec::with_capacity(nnz));
        cp.push(0);
        for &v in fwd {
            let j = inv[v];
            for p in col_ptr[v]..col_ptr[v + 1] {
                let i = inv[row_idx[p]];
                if i >= j {
                    ri.push(i as u32);
                    vv.push(val[p]);
                }
            }
            cp.push(ri.len());
        }
        LowerColumns { col_ptr: cp, row_idx: ri, val: vv }
    }
}

/// For each supernode, the earlier supernodes whose rows reach its columns (the descendants that
/// update it), increasing: CSR `(ptr, idx)`.
fn updaters(sn: &SymbolicSupernodalCholesky<usize>, super_of_row: &[u32]) -> (Vec<usize>, Vec<u32>) {
    let ns = sn.n_supernodes();
    let mut count = vec![0usize; ns + 1];
    let each = |f: &mut dyn FnMut(usize, usize)| {
        for d in 0..ns {
            let mut last = u32::MAX;
            for &r in sn.supernode(d).pattern() {
                let s = super_of_row[r];
                if s != last {
                    f(s as usize, d);
                    last = s;
                }
            }
        }
    };
    each(&mut |s, _| count[s + 1] += 1);
    for s in 0..ns {
        count[s + 1] += count[s];
    }
    let mut idx = vec![0u32; count[ns]];
    let mut next = count.clone();
    each(&mut |s, d| {
        idx[next[s]] = d as u32;
        next[s] += 1;
    });
    (count, idx)
}

/// The factor's values, shared by the threads: a supernode's values are written by its step
/// alone, and read (by its ancestors' steps) only after that step finished.
struct Values {
    ptr: *mut f64,
    len: usize,
}

// SAFETY: see the struct's doc: no two steps write the same supernode's values, and a supernode
// is read only after the step that wrote it finished.
unsafe impl Sync for Values {}
unsafe impl Send for Values {}

/// A non-positive pivot at this row of the factor: the matrix is not positive definite.
#[derive(Debug)]
pub struct NotPositive(pub usize);

/// Scratch of one supernode step.
struct Scratch {
    /// Row of the factor -> row inside the current supernode's block (below its columns).
    local: Vec<u32>,
    /// The product of one update, and of the other thread's where two share a supernode (kept:
    /// a buffer of megabytes allocated per step costs page faults and, freed, TLB shootdowns on
    /// every core).
    prod: Vec<f64>,
    prod2: Vec<f64>,
    chol: MemBuffer,
    width: usize,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Scratch { local: vec![u32::MAX; n], prod: Vec::new(), prod2: Vec::new(), chol: MemBuffer::new(faer::dyn_stack::StackReq::EMPTY), width: 0 }
    }
}

/// Scratch for the steps running at once, taken and given back around each step (a step's dense
/// products may run other steps on the same thread while they wait, so a thread-local one could
/// be borrowed twice).
struct Pool {
    n: usize,
    free: std::sync::Mutex<Vec<Scratch>>,
}

impl Pool {
    fn take(&self) -> Scratch {
        self.free.lock().unwrap_or_else(|e| e.into_inner()).pop().unwrap_or_else(|| Scratch::new(self.n))
    }

    fn give(&self, s: Scratch) {
        self.free.lock().unwrap_or_else(|e| e.into_inner()).push(s);
    }
}

/// Subtrees with less work than this share of the whole are factored on one thread, in order.
const GRAIN: usize = 256;

/// Factors `a` (the lower triangle in the factor's order) into `l` (faer's value layout for
/// `sn`), empty with room for `sn.len_val()` values (`memory::reserved`). With `parallel`,
/// independent subtrees of the elimination tree run on all threads (a supernode starts once its
/// children's subtrees are done) and the dense products of large supernodes are threaded;
/// otherwise all supernodes run in order on this thread. Each supernode's step zeroes its own
/// block first, so the fresh pages fault in on the threads that use them, and `l` holds the
/// factor (its full length) on success. On an error `l` stays empty.
pub fn factorize_into(
    sn: &SymbolicSupernodalCholesky<usize>,
    super_of_row: &[u32],
    a: &LowerColumns,
    parallel: bool,
    l: &mut Vec<f64>,
) -> Result<(), NotPositive> {
    assert!(l.is_empty() && l.capacity() >= sn.len_val());
    let values = Values { ptr: l.as_mut_ptr(), len: sn.len_val() };
    // SAFETY: `values` covers `l`'s reserved room; every step zeroes its block before it reads
    // or writes it, and the blocks cover `0..len_val()` (faer's layout: supernode `s` holds
    // `col_ptr_for_val()[s]..[s + 1]`), so all of it is written when every step has run.
    unsafe { factorize_values(sn, super_of_row, a, parallel, &values)? };
    // SAFETY: every value was written (above) and the room was reserved.
    unsafe { l.set_len(sn.len_val()) };
    Ok(())
}

/// # Safety
/// `values` covers `sn.len_val()` values.
unsafe fn factorize_values(
    sn: &SymbolicSupernodalCholesky<usize>,
    super_of_row: &[u32],
    a: &LowerColumns,
    parallel: bool,
    values: &Values,
) -> Result<(), NotPositive> {
    let n = sn.nrows();
    let ns = sn.n_supernodes();
    let (uptr, uidx) = updaters(sn, super_of_row);
    let pool = Pool { n, free: std::sync::Mutex::new(Vec::new()) };
    let cpv = sn.col_ptr_for_val();
    let step = |s: usize, par: Par| -> Result<(), NotPositive> {
        let mut scratch = pool.take();
        // SAFETY: `s`'s own block, inside `values` (the caller's contract), written by this
        // step alone.
        unsafe { std::ptr::write_bytes(values.ptr.add(cpv[s]), 0, cpv[s + 1] - cpv[s]) };
        // SAFETY: see `Values`: `s` runs once, after its descendants.
        let r = unsafe { supernode_step(sn, a, &uptr, &uidx, values, s, par, &mut scratch) };
        pool.give(scratch);
        r
    };
    // The work of a supernode's dense steps, about: width times rows squared.
    let tree = if parallel { Tree::new(sn, |w, h| w * (w + h) * (w + h)) } else { None };
    let Some(tree) = tree else {
        return (0..ns).try_for_each(|s| step(s, Par::Seq));
    };
    let grain = tree.total / GRAIN;
    fn subtree(tree: &Tree, s: usize, grain: usize, step: &(dyn Fn(usize, Par) -> Result<(), NotPositive> + Sync)) -> Result<(), NotPositive> {
        if tree.work[s] <= grain {
            return (tree.first[s]..=s).try_for_each(|t| step(t, Par::Seq));
        }
        use rayon::prelude::*;
        tree.children[s].par_iter().try_for_each(|&c| subtree(tree, c, grain, step))?;
        step(s, Par::rayon(0))
    }
    use rayon::prelude::*;
    tree.roots.par_iter().try_for_each(|&r| subtree(&tree, r, grain, &step))
}

/// Supernode `s`'s block of the factor: `A`'s columns, minus each descendant's update, then the
/// dense Cholesky of its diagonal block and the triangular solve of the rows below. With a
/// threaded `par` and many updates, two threads apply every update, each to its own columns of
/// the block (halves of its lower triangle).
///
/// # Safety
/// `s`'s values are written by this step alone, and every descendant of `s` is finished.
#[allow(clippy::too_many_arguments)]
unsafe fn supernode_step(
    sn: &SymbolicSupernodalCholesky<usize>,
    a: &LowerColumns,
    uptr: &[usize],
    uidx: &[u32],
    values: &Values,
    s: usize,
    par: Par,
    scratch: &mut Scratch,
) -> Result<(), NotPositive> {
    let (begin, end, cpv) = (sn.supernode_begin(), sn.supernode_end(), sn.col_ptr_for_val());
    let (s_start, s_end) = (begin[s], end[s]);
    let s_pattern = sn.supernode(s).pattern();
    let s_ncols = s_end - s_start;
    let s_nrows = s_ncols + s_pattern.len();
    debug_assert!(cpv[s + 1] <= values.len);
    // SAFETY: `s`'s own values, written by this step alone (the caller's contract).
    let ls = unsafe { std::slice::from_raw_parts_mut(values.ptr.add(cpv[s]), cpv[s + 1] - cpv[s]) };
    for (i, &r) in s_pattern.iter().enumerate() {
        scratch.local[r] = (s_ncols + i) as u32;
    }
    let block = Block { start: s_start, end: s_end, nrows: s_nrows, local: &scratch.local };
    for j in s_start..s_end {
        let col = &mut ls[(j - s_start) * s_nrows..(j - s_start + 1) * s_nrows];
        for p in a.col_ptr[j]..a.col_ptr[j + 1] {
            col[block.row(a.row_idx[p] as usize)] += a.val[p];
        }
    }
    let ups = &uidx[uptr[s]..uptr[s + 1]];
    // SAFETY: a descendant's values, finished (the caller's contract).
    let descendant = |d: usize| unsafe { std::slice::from_raw_parts(values.ptr.add(cpv[d]), cpv[d + 1] - cpv[d]) };
    if !matches!(par, Par::Seq) && rayon::current_num_threads() > 1 && ups.len() >= SPLIT_UPDATES {
        // Two threads, each applying every update to its own columns of the block: the split
        // halves the lower triangle's entries.
        let lower = |c: usize| c * s_nrows - c * c.saturating_sub(1) / 2;
        let total = lower(s_ncols);
        let cut = (1..s_ncols).find(|&c| 2 * lower(c) >= total).unwrap_or(s_ncols);
        let (left, right) = ls.split_at_mut(cut * s_nrows);
        let (mut prod, mut prod2) = (std::mem::take(&mut scratch.prod), std::mem::take(&mut scratch.prod2));
        rayon::join(
            || ups.iter().for_each(|&d| update(sn, &block, d as usize, descendant(d as usize), left, 0..cut, &mut prod, Par::Seq)),
            || ups.iter().for_each(|&d| update(sn, &block, d as usize, descendant(d as usize), right, cut..s_ncols, &mut prod2, Par::Seq)),
        );
        (scratch.prod, scratch.prod2) = (prod, prod2);
    } else {
        for &d in ups {
            update(sn, &block, d as usize, descendant(d as usize), ls, 0..s_ncols, &mut scratch.prod, par);
        }
    }
    for &r in s_pattern {
        scratch.local[r] = u32::MAX;
    }
    let lblock = MatMut::from_column_major_slice_mut(ls, s_nrows, s_ncols);
    let (mut top, bottom) = lblock.split_at_row_mut(s_ncols);
    if s_ncols == 1 {
        let p = top[(0, 0)];
        if p.is_nan() || p <= 0.0 {
            return Err(NotPositive(s_start));
        }
        let d = p.sqrt();
        top[(0, 0)] = d;
        let inv = 1.0 / d;
        for x in bottom.col_mut(0).iter_mut() {
            *x *= inv;
        }
        return Ok(());
    }
    if scratch.width < s_ncols {
        scratch.chol = MemBuffer::new(cholesky_in_place_scratch::<f64>(s_ncols, par, Default::default()));
        scratch.width = s_ncols;
    }
    let reg = LltRegularization { dynamic_regularization_delta: 0.0, dynamic_regularization_epsilon: 0.0 };
    cholesky_in_place(top.as_mut(), reg, par, MemStack::new(&mut scratch.chol), Default::default()).map_err(|e| match e {
        faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => NotPositive(s_start + index),
    })?;
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(top.as_ref().conjugate(), bottom.transpose_mut(), par);
    Ok(())
}

/// Supernodes with at least this many updates split them between the threads (when the step may
/// use threads).
const SPLIT_UPDATES: usize = 16;

/// The supernode being factored: its columns `start..end`, the rows of its block and where each
/// of its rows below the columns sits in the block.
struct Block<'a> {
    start: usize,
    end: usize,
    nrows: usize,
    local: &'a [u32],
}

impl Block<'_> {
    /// The block's row of factor row `r` (one of the supernode's rows).
    fn row(&self, r: usize) -> usize {
        if r < self.end {
            r - self.start
        } else {
            self.local[r] as usize
        }
    }
}

/// Subtracts descendant `d`'s update (its values `ld`) from `out`, the block's columns `cols`
/// (column major, from column `cols.start`): `L_d[rows, :] L_d[cols, :]^T` at the block's rows
/// and columns, lower triangle only.
#[allow(clippy::too_many_arguments)]
fn update(sn: &SymbolicSupernodalCholesky<usize>, block: &Block, d: usize, ld: &[f64], out: &mut [f64], cols: std::ops::Range<usize>, prod: &mut Vec<f64>, par: Par) {
    let d_pattern = sn.supernode(d).pattern();
    let d_ncols = sn.supernode_end()[d] - sn.supernode_begin()[d];
    let d_nrows = d_ncols + d_pattern.len();
    let start = d_pattern.partition_point(|&r| r < block.start);
    let mid = d_pattern[start..].partition_point(|&r| r < block.end);
    let rows = &d_pattern[start..];
    // The update's columns that fall in `cols`: jj in ja..jb.
    let ja = rows[..mid].partition_point(|&r| r < block.start + cols.start);
    let jb = rows[..mid].partition_point(|&r| r < block.start + cols.end);
    if ja == jb {
        return;
    }
    let m = rows.len();
    let below = MatRef::from_column_major_slice(ld, d_nrows, d_ncols).subrows(d_ncols + start, m);
    let nrows = block.nrows;
    // Where update column jj sits in `out`.
    let column = |jj: usize| {
        let c = rows[jj] - block.start - cols.start;
        c * nrows..(c + 1) * nrows
    };
    if (m - ja) * (jb - ja) * d_ncols <= SMALL_PRODUCT {
        // Column jj of the update: rows jj.. of `below` times row jj of it, as axpys over
        // contiguous columns, then subtracted at its rows.
        prod.clear();
        prod.resize(m, 0.0);
        for jj in ja..jb {
            prod[jj..].fill(0.0);
            for k in 0..d_ncols {
                let colk = below.col(k).try_as_col_major().unwrap().as_slice();
                let f = colk[jj];
                for (x, &y) in prod[jj..].iter_mut().zip(&colk[jj..]) {
                    *x += y * f;
                }
            }
            let col = &mut out[column(jj)];
            for ii in jj..m {
                col[block.row(rows[ii])] -= prod[ii];
            }
        }
    } else {
        // The update's square on the columns' rows (lower triangle), then the rows below it.
        let (h, w) = (m - ja, jb - ja);
        if prod.len() < h * w {
            prod.resize(h * w, 0.0);
        }
        let mut t = MatMut::from_column_major_slice_mut(&mut prod[..h * w], h, w);
        let (b_cols, b_rest) = below.subrows(ja, h).split_at_row(w);
        let (t_cols, t_rest) = t.rb_mut().split_at_row_mut(w);
        triangular::matmul(t_cols, BlockStructure::TriangularLower, Accum::Replace, b_cols, BlockStructure::Rectangular, b_cols.transpose(), BlockStructure::Rectangular, 1.0, par);
        matmul(t_rest, Accum::Replace, b_rest, b_cols.transpose(), 1.0, par);
        for jj in ja..jb {
            let col = &mut out[column(jj)];
            let tc = t.rb().col(jj - ja).try_as_col_major().unwrap().as_slice();
            for ii in jj..m {
                col[block.row(rows[ii])] -= tc[ii - ja];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering};
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
    use faer::Side;

    /// An `nx` x `ny` grid plane's graph Laplacian plus `shift` on the diagonal (full CSC), its
    /// supernodal AMD analysis and faer's factor.
    fn grid(nx: usize, ny: usize, shift: f64) -> (Vec<usize>, Vec<usize>, Vec<f64>, SymbolicCholesky<usize>) {
        let m = crate::mesh::shapes::grid_plane(nx, ny, nx as f64, ny as f64);
        let n = m.n_vertices();
        let (mut cp, mut ri, mut val) = (vec![0usize], Vec::new(), Vec::new());
        for i in 0..n {
            let mut e: Vec<(usize, f64)> = m.neighbours(i).iter().map(|&j| (j, -1.0)).collect();
            e.push((i, m.neighbours(i).len() as f64 + shift));
            e.sort_by_key(|x| x.0);
            for (j, v) in e {
                ri.push(j);
                val.push(v);
            }
            cp.push(ri.len());
        }
        let pattern = SymbolicSparseColMat::new_checked(n, n, cp.clone(), None, ri.clone());
        let params = CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL, ..Default::default() };
        let symbolic = factorize_symbolic_cholesky(pattern.as_ref(), Side::Lower, SymmetricOrdering::Amd, params).unwrap();
        (cp, ri, val, symbolic)
    }

    fn faers(cp: &[usize], ri: &[usize], val: &[f64], symbolic: &SymbolicCholesky<usize>) -> Vec<f64> {
        let n = cp.len() - 1;
        let pattern = SymbolicSparseColMat::new_checked(n, n, cp.to_vec(), None, ri.to_vec());
        let mut l = vec![0.0; symbolic.len_val()];
        let mut buf = MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
        symbolic
            .factorize_numeric_llt(&mut l, SparseColMatRef::new(pattern.as_ref(), val), Side::Lower, Default::default(), Par::Seq, MemStack::new(&mut buf), Default::default())
            .unwrap();
        l
    }

    fn ours(cp: &[usize], ri: &[usize], val: &[f64], symbolic: &SymbolicCholesky<usize>, parallel: bool) -> Result<Vec<f64>, NotPositive> {
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { panic!("not supernodal") };
        let (fwd, inv) = symbolic.perm().unwrap().arrays();
        let super_of_row = super::super::kernels::supernode_of_rows(symbolic, fwd.len());
        let lower = LowerColumns::permuted(cp, ri, val, fwd, inv);
        // Garbage in the room (NaN), so that a block a step does not zero shows.
        let mut l = vec![f64::NAN; symbolic.len_val()];
        l.clear();
        factorize_into(sn, &super_of_row, &lower, parallel, &mut l).map(|_| l)
    }

    #[test]
    fn the_factor_on_one_thread_and_on_all_equals_faers() {
        // 22,500 vertices: supernodes from one column to a root of about a hundred, with
        // products past the plain loops' size and a root with many updates.
        let (cp, ri, val, symbolic) = grid(150, 150, 0.01);
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { panic!("not supernodal") };
        let ns = sn.n_supernodes();
        let super_of_row = super::super::kernels::supernode_of_rows(&symbolic, cp.len() - 1);
        let (uptr, _) = updaters(sn, &super_of_row);
        let widest = (0..ns).map(|s| sn.supernode_end()[s] - sn.supernode_begin()[s]).max().unwrap();
        let root = ns - 1;
        assert!(widest >= 32 && uptr[root + 1] - uptr[root] >= SPLIT_UPDATES, "widest {widest}, root updates {}", uptr[root + 1] - uptr[root]);
        let tree = Tree::new(sn, |w, h| w * (w + h) * (w + h)).expect("postorder");
        assert!(tree.work.iter().filter(|&&w| w > tree.total / GRAIN).count() > 1, "subtrees above the grain");
        let want = faers(&cp, &ri, &val, &symbolic);
        let scale = want.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for parallel in [false, true] {
            let got = ours(&cp, &ri, &val, &symbolic, parallel).unwrap();
            let err = got.iter().zip(&want).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            assert!(err <= 1e-12 * scale, "parallel {parallel}: max difference {err:e} (scale {scale})");
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_is_refused() {
        // A negative shift: the Laplacian minus 0.5 I has negative eigenvalues.
        let (cp, ri, val, symbolic) = grid(30, 30, -0.5);
        for parallel in [false, true] {
            assert!(ours(&cp, &ri, &val, &symbolic, parallel).is_err(), "parallel {parallel}");
        }
    }
}
