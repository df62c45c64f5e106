//! A nested-dissection fill-reducing ordering for the field's Cholesky factor (issue 8, item 4;
//! METHOD.md 4 fixes the system, not how it is factored).
//!
//! Recursive bisection of the matrix graph by breadth-first level structures: from a
//! pseudo-peripheral vertex, the smallest BFS level among those with 35-65% of the vertices below
//! them is the separator; the two sides are ordered first (recursively, each connected piece on
//! its own), the separator last. Pieces below [`LEAF`](crate::field::ordering::LEAF) vertices
//! keep their BFS order ([`nested_dissection`](crate::field::ordering::nested_dissection)), or
//! pieces below a larger size are ordered by AMD
//! ([`dissection_then_amd`](crate::field::ordering::dissection_then_amd)). At 885k vertices (PSB
//! 161 subdivided), on the one-ring matrix, this gave 29% fewer multiply-adds than AMD, but the
//! dissection is sequential and slower to compute (docs/BENCHMARKS.md, "prepare at 885k"), so
//! the solvers use AMD.

use std::collections::VecDeque;

/// Pieces at most this large are not dissected further.
pub const LEAF: usize = 64;

/// `perm[k]` = the vertex eliminated k-th, for the symmetric pattern given by CSC `col_ptr`,
/// `row_idx` (full: both triangles; the diagonal is ignored). Returns `(perm, inverse)`.
pub fn nested_dissection(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let order: Vec<usize> = dissect(n, col_ptr, row_idx, LEAF).into_iter().flat_map(|b| b.vertices).collect();
    with_inverse(order)
}

/// Nested dissection down to pieces of at most `leaf` vertices, each piece then ordered by
/// approximate minimum degree (faer's AMD on the piece's own graph), the pieces on all threads.
/// Returns `(perm, inverse)` as [`nested_dissection`].
pub fn dissection_then_amd(n: usize, col_ptr: &[usize], row_idx: &[usize], leaf: usize) -> (Vec<usize>, Vec<usize>) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::SymbolicSparseColMatRef;
    use rayon::prelude::*;
    let blocks = dissect(n, col_ptr, row_idx, leaf.max(LEAF));
    // Each vertex's leaf and its index there (the leaves are disjoint).
    let (mut leaf_of, mut local) = (vec![u32::MAX; n], vec![u32::MAX; n]);
    for (k, b) in blocks.iter().enumerate().filter(|(_, b)| b.leaf) {
        for (i, &v) in b.vertices.iter().enumerate() {
            leaf_of[v] = k as u32;
            local[v] = i as u32;
        }
    }
    let ordered: Vec<Vec<usize>> = blocks
        .par_iter()
        .enumerate()
        .map(|(k, b)| {
            let m = b.vertices.len();
            if !b.leaf || m <= LEAF {
                return b.vertices.clone();
            }
            let (mut cp, mut ri) = (Vec::with_capacity(m + 1), Vec::new());
            cp.push(0usize);
            for &v in &b.vertices {
                for &w in &row_idx[col_ptr[v]..col_ptr[v + 1]] {
                    if w != v && leaf_of[w] == k as u32 {
                        ri.push(local[w] as usize);
                    }
                }
                cp.push(ri.len());
            }
            let pat = SymbolicSparseColMatRef::new_unsorted_checked(m, m, &cp, None, &ri);
            let (mut perm, mut inv) = (vec![0usize; m], vec![0usize; m]);
            let mut buf = MemBuffer::new(faer::sparse::linalg::amd::order_maybe_unsorted_scratch::<usize>(m, ri.len()));
            match faer::sparse::linalg::amd::order_maybe_unsorted(&mut perm, &mut inv, pat, Default::default(), MemStack::new(&mut buf)) {
                Ok(_) => perm.iter().map(|&i| b.vertices[i]).collect(),
                Err(_) => b.vertices.clone(),
            }
        })
        .collect();
    with_inverse(ordered.into_iter().flatten().collect())
}

fn with_inverse(order: Vec<usize>) -> (Vec<usize>, Vec<usize>) {
    let mut inv = vec![0; order.len()];
    for (k, &v) in order.iter().enumerate() {
        inv[v] = k;
    }
    (order, inv)
}

/// A run of the elimination order: a piece left undissected (`leaf`) or a separator.
struct Block {
    leaf: bool,
    vertices: Vec<usize>,
}

/// The dissection of [`nested_dissection`], pieces of at most `leaf` vertices left whole, as the
/// blocks of the elimination order.
fn dissect(n: usize, col_ptr: &[usize], row_idx: &[usize], leaf: usize) -> Vec<Block> {
    let mut order: Vec<Block> = Vec::new();
    // 0: not yet ordered and in the current piece set; marks reused per BFS via stamps.
    let mut done = vec![false; n];
    let mut stamp = vec![0u32; n];
    let mut level = vec![0u32; n];
    let mut cur = 0u32;
    // Work stack of pieces (vertex lists) still to dissect; separators are pushed to be appended
    // after their sides, so use an explicit stack of tasks.
    enum Task {
        Piece(Vec<usize>),
        Emit(Vec<usize>),
    }
    // Connected pieces of the whole graph.
    let mut stack: Vec<Task> = Vec::new();
    {
        let mut seen = vec![false; n];
        for s in 0..n {
            if seen[s] {
                continue;
            }
            let mut piece = vec![s];
            seen[s] = true;
            let mut i = 0;
            while i < piece.len() {
                let v = piece[i];
                i += 1;
                for &w in &row_idx[col_ptr[v]..col_ptr[v + 1]] {
                    if !seen[w] {
                        seen[w] = true;
                        piece.push(w);
                    }
                }
            }
            stack.push(Task::Piece(piece));
        }
        stack.reverse();
    }
    let mut in_piece = vec![0u32; n];
    let mut piece_id = 0u32;
    while let Some(task) = stack.pop() {
        let piece = match task {
            Task::Emit(sep) => {
                for &v in &sep {
                    done[v] = true;
                }
                order.push(Block { leaf: false, vertices: sep });
                continue;
            }
            Task::Piece(p) => p,
        };
        if piece.len() <= leaf {
            for &v in &piece {
                done[v] = true;
            }
            order.push(Block { leaf: true, vertices: piece });
            continue;
        }
        piece_id += 1;
        for &v in &piece {
            in_piece[v] = piece_id;
        }
        // BFS inside the piece from `root`; returns the vertices by level.
        let mut bfs = |root: usize, level: &mut [u32]| -> Vec<usize> {
            cur += 1;
            let mut out = Vec::with_capacity(piece.len());
            let mut q = VecDeque::new();
            stamp[root] = cur;
            level[root] = 0;
            q.push_back(root);
            while let Some(v) = q.pop_front() {
                out.push(v);
                for &w in &row_idx[col_ptr[v]..col_ptr[v + 1]] {
                    if in_piece[w] == piece_id && !done[w] && stamp[w] != cur {
                        stamp[w] = cur;
                        level[w] = level[v] + 1;
                        q.push_back(w);
                    }
                }
            }
            out
        };
        // Pseudo-peripheral root: two sweeps.
        let first = bfs(piece[0], &mut level);
        let far = *first.last().unwrap_or(&piece[0]);
        let by_level = bfs(far, &mut level);
        let depth = level[*by_level.last().unwrap_or(&far)] as usize;
        if depth < 2 {
            for &v in &by_level {
                done[v] = true;
            }
            order.push(Block { leaf: true, vertices: by_level });
            continue;
        }
        // The smallest level among those with 35-65% of the vertices below them (the median's
        // where that window holds no other).
        let mut size = vec![0usize; depth + 1];
        for &v in &by_level {
            size[level[v] as usize] += 1;
        }
        let half = by_level.len() / 2;
        let mut mid = (level[by_level[half]] as usize).clamp(1, depth - 1) as u32;
        let (lo, hi) = (by_level.len() * 35 / 100, by_level.len() * 65 / 100);
        let mut below = 0;
        for l in 0..depth {
            if l >= 1 && below >= lo && below <= hi && size[l] < size[mid as usize] {
                mid = l as u32;
            }
            below += size[l];
        }
        let sep: Vec<usize> = by_level.iter().copied().filter(|&v| level[v] == mid).collect();
        let sides: Vec<usize> = by_level.iter().copied().filter(|&v| level[v] != mid).collect();
        // Mark the separator so that the sides' pieces do not cross it, then split the sides into
        // connected pieces.
        for &v in &sep {
            done[v] = true;
        }
        piece_id += 1;
        for &v in &sides {
            in_piece[v] = piece_id;
        }
        let mut pieces = Vec::new();
        cur += 1;
        for &s in &sides {
            if stamp[s] == cur {
                continue;
            }
            stamp[s] = cur;
            let mut p = vec![s];
            let mut i = 0;
            while i < p.len() {
                let v = p[i];
                i += 1;
                for &w in &row_idx[col_ptr[v]..col_ptr[v + 1]] {
                    if in_piece[w] == piece_id && !done[w] && stamp[w] != cur {
                        stamp[w] = cur;
                        p.push(w);
                    }
                }
            }
            pieces.push(p);
        }
        for &v in &sep {
            done[v] = false;
        }
        stack.push(Task::Emit(sep));
        for p in pieces {
            stack.push(Task::Piece(p));
        }
    }
    order
}
