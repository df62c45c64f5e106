//! A nested-dissection fill-reducing ordering for the one-ring factor (`field/onering.rs`) of
//! large parts (issue 8, item 4; issue 18; METHOD.md 4 fixes the system, not how it is factored).
//!
//! Recursive bisection of the matrix graph by breadth-first level structures: from a
//! pseudo-peripheral vertex (two sweeps), the separator is the BFS level `S` of least
//! `|S| / (|A| |B|)` (a ratio cut: `A` the levels before, `B` those beyond) among those with at
//! least a tenth of the vertices on either side, less its vertices with no neighbour beyond it
//! (they separate nothing). In pieces of at least [`FM_FROM`] vertices the separator is then
//! refined by Fiduccia-Mattheyses passes ([`refine`]). The two sides are ordered first,
//! recursively, each connected piece
//! on its own, the separator last; a piece whose bigger side would hold more than 95% of it is
//! a leaf. Each piece is copied into a compact graph of its own, so the two sides of every
//! separator are ordered on two threads at once (rayon's fork-join) and the searches read
//! memory close together. The order is then put in postorder (see [`dissection_then_amd`]).
//!
//! Pieces of at most a leaf size are ordered by approximate minimum degree (faer's AMD on the
//! piece's graph): [`dissection_then_amd`], which the one-ring solver uses from
//! [`DISSECTION_FROM`] vertices. [`nested_dissection`] dissects down to [`LEAF`] vertices and
//! keeps the leaves in their own order (an experiment). At 885k vertices (PSB 161 subdivided),
//! on the one-ring matrix, dissection to pieces of 500 gave a factor of 62.5M entries and 16.6 G
//! multiply-adds (69.2M and 24.8 G without the refinement), against AMD's 90.2M and 56.8 G; on 6
//! other PSB meshes subdivided twice (111k-404k vertices) it gave fewer entries and
//! multiply-adds than AMD and than the unrefined dissection (docs/BENCHMARKS.md, "The
//! dissection's separators refined").

use rayon::prelude::*;

/// Pieces at most this large are not dissected further by [`nested_dissection`].
pub const LEAF: usize = 64;

/// The one-ring solver orders its matrix by [`dissection_then_amd`] from this many vertices
/// (AMD below, where dissection's fill is no better and AMD is fast; docs/BENCHMARKS.md,
/// "prepare at 885k: nested dissection").
pub const DISSECTION_FROM: usize = 100_000;

/// The leaf size the one-ring solver dissects down to.
pub const SOLVER_LEAF: usize = 500;

/// The least share of a piece, in percent, on either side of its separator.
const MIN_SIDE: usize = 10;

/// Pieces at least this large split their two sides between two threads.
const PARALLEL_PIECE: usize = 20_000;

/// `perm[k]` = the vertex eliminated k-th, for the symmetric pattern given by CSC `col_ptr`,
/// `row_idx` (full: both triangles; the diagonal is ignored). Returns `(perm, inverse)`.
pub fn nested_dissection(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let g = Piece::whole(n, col_ptr, row_idx);
    let order = order(g, LEAF, &|p: &Piece| p.ids.clone());
    with_inverse(postorder(col_ptr, row_idx, order))
}

/// Nested dissection down to pieces of at most `leaf` vertices, each piece then ordered by
/// approximate minimum degree (faer's AMD on the piece's own graph), on all threads. Returns
/// `(perm, inverse)` as [`nested_dissection`].
pub fn dissection_then_amd(n: usize, col_ptr: &[usize], row_idx: &[usize], leaf: usize) -> (Vec<usize>, Vec<usize>) {
    let g = Piece::whole(n, col_ptr, row_idx);
    let order = order(g, leaf.max(LEAF), &amd);
    with_inverse(postorder(col_ptr, row_idx, order))
}

/// `order` (the vertex eliminated k-th) renumbered so that its elimination tree is in postorder:
/// every subtree a contiguous run ending at its root, as the threaded factorization and the split
/// solves need (`field/kernels.rs`, `Tree`). faer postorders its own AMD, not a given ordering.
/// Children are visited in increasing order, so an order already in postorder is kept. The tree
/// by Liu's algorithm (path compression through `ancestor`).
fn postorder(col_ptr: &[usize], row_idx: &[usize], order: Vec<u32>) -> Vec<u32> {
    const NONE: u32 = u32::MAX;
    let n = order.len();
    let mut inv = vec![0u32; n];
    for (k, &v) in order.iter().enumerate() {
        inv[v as usize] = k as u32;
    }
    let (mut parent, mut ancestor) = (vec![NONE; n], vec![NONE; n]);
    for k in 0..n {
        let v = order[k] as usize;
        for &w in &row_idx[col_ptr[v]..col_ptr[v + 1]] {
            let mut r = inv[w];
            if r as usize >= k {
                continue;
            }
            while ancestor[r as usize] != NONE && ancestor[r as usize] != k as u32 {
                let next = ancestor[r as usize];
                ancestor[r as usize] = k as u32;
                r = next;
            }
            if ancestor[r as usize] == NONE {
                ancestor[r as usize] = k as u32;
                parent[r as usize] = k as u32;
            }
        }
    }
    drop(ancestor);
    // Children lists in increasing order (by counting), then a depth-first walk from each root.
    let mut head = vec![0u32; n + 1];
    for &p in &parent {
        if p != NONE {
            head[p as usize + 1] += 1;
        }
    }
    for k in 0..n {
        head[k + 1] += head[k];
    }
    let mut next = head.clone();
    let mut child = vec![0u32; head[n] as usize];
    for (k, &p) in parent.iter().enumerate() {
        if p != NONE {
            child[next[p as usize] as usize] = k as u32;
            next[p as usize] += 1;
        }
    }
    let mut out = Vec::with_capacity(n);
    // The stack holds (node, its next child's position).
    let mut stack: Vec<(u32, u32)> = Vec::new();
    for root in (0..n).filter(|&k| parent[k] == NONE) {
        stack.push((root as u32, head[root]));
        while let Some(top) = stack.last_mut() {
            let (v, c) = *top;
            if c < head[v as usize + 1] {
                top.1 += 1;
                let ch = child[c as usize];
                stack.push((ch, head[ch as usize]));
            } else {
                out.push(order[v as usize]);
                stack.pop();
            }
        }
    }
    out
}

fn with_inverse(order: Vec<u32>) -> (Vec<usize>, Vec<usize>) {
    let order: Vec<usize> = order.into_iter().map(|v| v as usize).collect();
    let mut inv = vec![0; order.len()];
    for (k, &v) in order.iter().enumerate() {
        inv[v] = k;
    }
    (order, inv)
}

/// A piece of the graph in its own numbering: the neighbours of local vertex `v` are
/// `adj[xadj[v]..xadj[v + 1]]` (no self loops), and `ids[v]` is its vertex in the whole graph.
struct Piece {
    xadj: Vec<u32>,
    adj: Vec<u32>,
    ids: Vec<u32>,
}

impl Piece {
    fn whole(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Piece {
        assert!(n < u32::MAX as usize && row_idx.len() < u32::MAX as usize, "the dissection numbers vertices and entries in u32");
        let mut xadj = Vec::with_capacity(n + 1);
        let mut adj = Vec::with_capacity(row_idx.len());
        xadj.push(0);
        for v in 0..n {
            adj.extend(row_idx[col_ptr[v]..col_ptr[v + 1]].iter().filter(|&&w| w != v).map(|&w| w as u32));
            xadj.push(adj.len() as u32);
        }
        Piece { xadj, adj, ids: (0..n as u32).collect() }
    }
    fn len(&self) -> usize {
        self.ids.len()
    }
    fn neighbours(&self, v: usize) -> &[u32] {
        &self.adj[self.xadj[v] as usize..self.xadj[v + 1] as usize]
    }
    /// The pieces of a labelling: piece `c` holds the vertices with `label[v] == c` (`c <
    /// count`) and the edges between them, in one pass over the vertices for all pieces.
    fn split(&self, label: &[u32], count: usize) -> Vec<Piece> {
        let mut local = vec![0u32; self.len()];
        let mut pieces: Vec<Piece> = (0..count).map(|_| Piece { xadj: vec![0], adj: Vec::new(), ids: Vec::new() }).collect();
        for (v, &c) in label.iter().enumerate() {
            let p = &mut pieces[c as usize];
            local[v] = p.ids.len() as u32;
            p.ids.push(self.ids[v]);
        }
        for (v, &c) in label.iter().enumerate() {
            let p = &mut pieces[c as usize];
            p.adj.extend(self.neighbours(v).iter().filter(|&&w| label[w as usize] == c).map(|&w| local[w as usize]));
            p.xadj.push(p.adj.len() as u32);
        }
        pieces
    }
    /// Breadth first from `root` within the vertices not yet `level`led (`u32::MAX`), their
    /// levels written to `level`; the vertices reached, in the order reached, appended to `queue`.
    fn bfs(&self, root: usize, level: &mut [u32], queue: &mut Vec<u32>) {
        let begin = queue.len();
        level[root] = 0;
        queue.push(root as u32);
        let mut i = begin;
        while i < queue.len() {
            let v = queue[i] as usize;
            i += 1;
            let next = level[v] + 1;
            for &w in self.neighbours(v) {
                if level[w as usize] == u32::MAX {
                    level[w as usize] = next;
                    queue.push(w);
                }
            }
        }
    }
}

/// The elimination order of piece `g` (its vertices in the whole graph's ids), dissected down to
/// pieces of at most `leaf` vertices, which `leaf_order` orders.
fn order(g: Piece, leaf: usize, leaf_order: &(dyn Fn(&Piece) -> Vec<u32> + Sync)) -> Vec<u32> {
    let n = g.len();
    if n <= leaf {
        return leaf_order(&g);
    }
    let mut level = vec![u32::MAX; n];
    let mut queue = Vec::with_capacity(n);
    g.bfs(0, &mut level, &mut queue);
    if queue.len() < n {
        // More than one connected piece: each on its own.
        let mut comp = vec![0u32; n];
        let mut count = 1u32;
        for v in 0..n {
            if level[v] == u32::MAX {
                let from = queue.len();
                g.bfs(v, &mut level, &mut queue);
                for &w in &queue[from..] {
                    comp[w as usize] = count;
                }
                count += 1;
            }
        }
        let pieces = g.split(&comp, count as usize);
        drop(g);
        let ordered: Vec<Vec<u32>> = if n >= PARALLEL_PIECE {
            pieces.into_par_iter().map(|p| order(p, leaf, leaf_order)).collect()
        } else {
            pieces.into_iter().map(|p| order(p, leaf, leaf_order)).collect()
        };
        return ordered.concat();
    }
    let Some(part) = bisect(&g, level, queue) else { return leaf_order(&g) };
    let [a, sep, b]: [Piece; 3] = g.split(&part, 3).try_into().ok().expect("three parts");
    // A side of more than 95% (a huge level whose vertices mostly touch nothing beyond it, as
    // around a vertex of very high degree) would shrink the pieces too slowly: the piece is a
    // leaf then, so that the recursion stays about log(n) deep.
    if a.len().max(b.len()) * 20 > 19 * n {
        return leaf_order(&g);
    }
    drop((g, part));
    let sep = sep.ids;
    let (mut oa, ob) = if n >= PARALLEL_PIECE {
        rayon::join(|| order(a, leaf, leaf_order), || order(b, leaf, leaf_order))
    } else {
        (order(a, leaf, leaf_order), order(b, leaf, leaf_order))
    };
    oa.extend(ob);
    oa.extend(sep);
    oa
}

/// The separator of connected piece `g` (see the module doc), as each vertex's part: 0 before the
/// separator, 1 on it, 2 beyond it; no edge joins parts 0 and 2. `level` and `queue` hold the
/// first sweep from vertex 0 (all reached). `None` where the piece is too shallow to split
/// (fewer than 3 levels from its pseudo-peripheral vertex).
fn bisect(g: &Piece, mut level: Vec<u32>, mut queue: Vec<u32>) -> Option<Vec<u32>> {
    let n = g.len();
    // The second sweep, from the farthest vertex of the first.
    let far = *queue.last()? as usize;
    level.fill(u32::MAX);
    queue.clear();
    g.bfs(far, &mut level, &mut queue);
    let depth = level[*queue.last()? as usize] as usize;
    if depth < 2 {
        return None;
    }
    let mut size = vec![0usize; depth + 1];
    for &l in &level {
        size[l as usize] += 1;
    }
    // The level of least |S| / (|A| |B|) among those with at least MIN_SIDE of the vertices on
    // either side (the median's level where none has).
    let mut mid = (level[queue[n / 2] as usize] as usize).clamp(1, depth - 1);
    let (mut best, mut below) = (f64::INFINITY, 0usize);
    for (l, &s) in size.iter().enumerate().take(depth) {
        let (a, b) = (below, n - below - s);
        if l >= 1 && a.min(b) * 100 >= MIN_SIDE * n {
            let cost = s as f64 / (a as f64 * b as f64);
            if cost < best {
                (best, mid) = (cost, l);
            }
        }
        below += s;
    }
    let mid = mid as u32;
    // The separator less the vertices with no neighbour beyond it: they join the side before
    // (no edge then joins the two sides).
    let mut part: Vec<u32> = level.iter().map(|&l| (l >= mid) as u32 + (l > mid) as u32).collect();
    for v in 0..n {
        if part[v] == 1 && !g.neighbours(v).iter().any(|&w| level[w as usize] > mid) {
            part[v] = 0;
        }
    }
    if n >= FM_FROM {
        refine(g, &mut part);
    }
    Some(part)
}

/// Pieces at least this large refine their separator ([`refine`]). At 885k vertices refining
/// every separator gave 60.4M factor entries, from 10,000 vertices 62.5M, from 50,000 64.1M and
/// none 69.2M; the small pieces' passes cost more ordering time than they save
/// (docs/BENCHMARKS.md, "The dissection's separators refined").
const FM_FROM: usize = 10_000;
/// A refinement pass gives up after `FM_PATIENCE_MIN + n / FM_PATIENCE_PER` moves (a piece of
/// `n` vertices) that found no better separator.
const FM_PATIENCE_MIN: usize = 1000;
const FM_PATIENCE_PER: usize = 20;
/// At most this many rounds of two passes (a third changed nothing at 885k).
const FM_ROUNDS: usize = 2;
/// Neither side of a refined separator grows past this share of the piece, in percent (or its
/// size before, if larger). 60% gave 64.2M entries at 885k, 80% 61.9M, 90% 65.5M, with the
/// separator's size as the objective; with the ratio (below) 80% and 90% both 60.4M.
const FM_MAX_SIDE: usize = 80;

/// Shrinks the separator of `part` (0 and 2 the sides, 1 the separator, no edge joining 0 and
/// 2) by Fiduccia-Mattheyses passes on the vertex separator. A pass moves separator vertices
/// into one side, best first, each pulling its neighbours on the other side into the separator
/// (its gain: 1 less the neighbours it pulls). It lets the separator grow for a while (the
/// patience above) to climb out of a local minimum, and keeps the prefix of its moves that left
/// the least `|S| / (|A| |B|)`, the ratio [`bisect`] chose the level by. Passes alternate
/// between the sides, the smaller side first, until a round changes nothing. Neither side grows
/// past [`FM_MAX_SIDE`] nor shrinks below [`MIN_SIDE`] percent. Every move keeps the two sides
/// apart, so the result is a separator.
fn refine(g: &Piece, part: &mut [u32]) {
    let n = part.len();
    let mut size = [0usize; 3];
    part.iter().for_each(|&p| size[p as usize] += 1);
    let max_side = size[0].max(size[2]).max(n * FM_MAX_SIDE / 100);
    let min_side = (n * MIN_SIDE).div_ceil(100);
    let mut other = vec![0u32; n];
    let mut heap = std::collections::BinaryHeap::new();
    let mut moved = vec![false; n];
    for _round in 0..FM_ROUNDS {
        let before = size;
        let first = if size[0] <= size[2] { 0 } else { 2 };
        for into in [first, 2 - first] {
            pass(g, part, &mut size, into, max_side, min_side, &mut other, &mut heap, &mut moved);
        }
        if size == before {
            break;
        }
    }
}

/// One pass of [`refine`] moving separator vertices into side `into` (0 or 2). `other[v]`,
/// `heap` and `moved` are scratch (`moved` all false on entry and on return).
#[allow(clippy::too_many_arguments)]
fn pass(
    g: &Piece,
    part: &mut [u32],
    size: &mut [usize; 3],
    into: u32,
    max_side: usize,
    min_side: usize,
    other: &mut [u32],
    heap: &mut std::collections::BinaryHeap<(i64, u32)>,
    moved: &mut [bool],
) {
    let from = 2 - into;
    let count = |part: &[u32], v: usize| g.neighbours(v).iter().filter(|&&w| part[w as usize] == from).count() as u32;
    heap.clear();
    for v in 0..part.len() {
        if part[v] == 1 {
            other[v] = count(part, v);
            heap.push((1 - other[v] as i64, v as u32));
        }
    }
    // (the vertex moved, where its pulled neighbours start in `pulled`)
    let mut moves: Vec<(u32, usize)> = Vec::new();
    let mut pulled: Vec<u32> = Vec::new();
    let cost = |size: &[usize; 3]| size[1] as f64 / (size[0] as f64 * size[2] as f64);
    let (mut best, mut best_len) = (cost(size), 0usize);
    while let Some((gain, v)) = heap.pop() {
        let v = v as usize;
        if part[v] != 1 || moved[v] || gain != 1 - other[v] as i64 {
            continue;
        }
        if size[into as usize] + 1 > max_side {
            break;
        }
        if size[from as usize] < min_side + other[v] as usize {
            continue;
        }
        part[v] = into;
        moved[v] = true;
        size[1] -= 1;
        size[into as usize] += 1;
        moves.push((v as u32, pulled.len()));
        for &w in g.neighbours(v) {
            let w = w as usize;
            if part[w] != from {
                continue;
            }
            part[w] = 1;
            size[from as usize] -= 1;
            size[1] += 1;
            pulled.push(w as u32);
            other[w] = count(part, w);
            heap.push((1 - other[w] as i64, w as u32));
            for &z in g.neighbours(w) {
                let z = z as usize;
                if part[z] == 1 && !moved[z] {
                    other[z] -= 1;
                    heap.push((1 - other[z] as i64, z as u32));
                }
            }
        }
        if cost(size) < best {
            (best, best_len) = (cost(size), moves.len());
        } else if moves.len() - best_len >= FM_PATIENCE_MIN + part.len() / FM_PATIENCE_PER {
            break;
        }
    }
    // Undo the moves after the best prefix; clear `moved`.
    for (k, &(v, at)) in moves.iter().enumerate().rev() {
        let end = moves.get(k + 1).map_or(pulled.len(), |m| m.1);
        if k >= best_len {
            for &w in &pulled[at..end] {
                part[w as usize] = from;
                size[from as usize] += 1;
                size[1] -= 1;
            }
            part[v as usize] = 1;
            size[into as usize] -= 1;
            size[1] += 1;
        }
        moved[v as usize] = false;
    }
}

/// A leaf's order by faer's AMD on its own graph (its vertices as given where AMD fails, which
/// it does only for lack of memory).
fn amd(p: &Piece) -> Vec<u32> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::SymbolicSparseColMatRef;
    let m = p.len();
    if m <= 2 {
        return p.ids.clone();
    }
    let cp: Vec<usize> = p.xadj.iter().map(|&x| x as usize).collect();
    let ri: Vec<usize> = p.adj.iter().map(|&x| x as usize).collect();
    let pat = SymbolicSparseColMatRef::new_unsorted_checked(m, m, &cp, None, &ri);
    let (mut perm, mut inv) = (vec![0usize; m], vec![0usize; m]);
    let mut buf = MemBuffer::new(faer::sparse::linalg::amd::order_maybe_unsorted_scratch::<usize>(m, ri.len()));
    match faer::sparse::linalg::amd::order_maybe_unsorted(&mut perm, &mut inv, pat, Default::default(), MemStack::new(&mut buf)) {
        Ok(_) => perm.iter().map(|&i| p.ids[i]).collect(),
        Err(_) => p.ids.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSC pattern (both triangles, with the diagonal) of an `a` x `b` grid graph with its
    /// diagonals (a triangulated square), and of `copies` disjoint copies of it.
    fn grid(a: usize, b: usize, copies: usize) -> (usize, Vec<usize>, Vec<usize>) {
        let per = a * b;
        let (mut cp, mut ri) = (vec![0], Vec::new());
        for c in 0..copies {
            for i in 0..a {
                for j in 0..b {
                    let mut nb = Vec::new();
                    for (di, dj) in [(-1i64, -1i64), (-1, 0), (0, -1), (0, 0), (0, 1), (1, 0), (1, 1)] {
                        let (x, y) = (i as i64 + di, j as i64 + dj);
                        if x >= 0 && y >= 0 && (x as usize) < a && (y as usize) < b {
                            nb.push(c * per + x as usize * b + y as usize);
                        }
                    }
                    nb.sort_unstable();
                    ri.extend(nb);
                    cp.push(ri.len());
                }
            }
        }
        (per * copies, cp, ri)
    }

    /// Fill of the Cholesky factor of the pattern under `perm` (entries of L, with the diagonal),
    /// by the elimination tree's row counts: a plain symbolic elimination, independent of faer.
    fn fill(n: usize, cp: &[usize], ri: &[usize], perm: &[usize], inv: &[usize]) -> usize {
        // Column j of L (in the permuted order) = rows reached by the rows of A's column below j
        // through the elimination tree; counted by the row subtrees (Gilbert, Ng, Peyton).
        let mut parent = vec![usize::MAX; n];
        let mut mark = vec![usize::MAX; n];
        let mut count = n;
        for k in 0..n {
            mark[k] = k;
            let v = perm[k];
            for &w in &ri[cp[v]..cp[v + 1]] {
                let mut i = inv[w];
                if i >= k {
                    continue;
                }
                // Walk up from i to k, counting the new entries L[k, .].
                while mark[i] != k {
                    mark[i] = k;
                    count += 1;
                    if parent[i] == usize::MAX {
                        parent[i] = k;
                    }
                    let next = parent[i];
                    i = next;
                }
            }
        }
        count
    }

    fn is_permutation(perm: &[usize], inv: &[usize]) -> bool {
        let mut seen = vec![false; perm.len()];
        perm.iter().all(|&v| v < perm.len() && !std::mem::replace(&mut seen[v], true))
            && perm.iter().enumerate().all(|(k, &v)| inv[v] == k)
    }

    #[test]
    fn both_orderings_are_permutations_also_of_disconnected_graphs() {
        // 1, 3 and 4,000 components (the last: pieces split in one pass, not one per piece).
        for (a, b, copies) in [(150, 160, 1), (150, 160, 3), (5, 6, 4000)] {
            let (n, cp, ri) = grid(a, b, copies);
            let (p, i) = nested_dissection(n, &cp, &ri);
            assert!(is_permutation(&p, &i));
            let (p, i) = dissection_then_amd(n, &cp, &ri, 500);
            assert!(is_permutation(&p, &i));
        }
    }

    /// A fan of `k` triangles around vertex 0 whose rim vertices also reach, each, a short
    /// whisker of 3 more vertices: one BFS level holds almost all vertices, and most of them touch
    /// nothing beyond it.
    fn fan_with_whiskers(k: usize) -> (usize, Vec<usize>, Vec<usize>) {
        let n = 1 + 4 * k;
        let mut adj = vec![Vec::new(); n];
        let mut edge = |a: usize, b: usize| {
            adj[a].push(b);
            adj[b].push(a);
        };
        for i in 0..k {
            let r = 1 + i;
            edge(0, r);
            edge(r, 1 + (i + 1) % k);
            let w = 1 + k + 3 * i;
            edge(r, w);
            edge(w, w + 1);
            edge(w + 1, w + 2);
        }
        let (mut cp, mut ri) = (vec![0], Vec::new());
        for (v, nb) in adj.iter_mut().enumerate() {
            nb.push(v);
            nb.sort_unstable();
            nb.dedup();
            ri.extend(nb.iter().copied());
            cp.push(ri.len());
        }
        (n, cp, ri)
    }

    #[test]
    fn a_vertex_of_huge_degree_orders_into_a_permutation() {
        // 120,001 vertices, one of degree 30,000: the first sweep's levels are few and one of
        // them holds a quarter of the vertices.
        let (n, cp, ri) = fan_with_whiskers(30_000);
        let (p, i) = dissection_then_amd(n, &cp, &ri, 500);
        assert!(is_permutation(&p, &i));
        let (p, i) = nested_dissection(n, &cp, &ri);
        assert!(is_permutation(&p, &i));
    }

    #[test]
    fn the_orderings_elimination_trees_are_in_postorder() {
        use faer::perm::PermRef;
        use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymbolicCholeskyRaw, SymmetricOrdering};
        use faer::sparse::SymbolicSparseColMatRef;
        // Three disjoint grids, so that the tree is a forest, and leaves in their own order
        // (nested_dissection), which are not in postorder before `postorder`.
        let (n, cp, ri) = grid(120, 130, 3);
        let pat = SymbolicSparseColMatRef::new_checked(n, n, &cp, None, &ri);
        for (p, i) in [nested_dissection(n, &cp, &ri), dissection_then_amd(n, &cp, &ri, 500)] {
            let params = faer::sparse::linalg::cholesky::CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            };
            let sym = factorize_symbolic_cholesky(pat, faer::Side::Lower, SymmetricOrdering::Custom(PermRef::new_checked(&p, &i, n)), params).unwrap();
            let SymbolicCholeskyRaw::Supernodal(sn) = sym.raw() else { panic!("a supernodal factor") };
            assert!(crate::field::kernels::Tree::new(sn, |w, h| w * (w + h)).is_some(), "not in postorder");
            assert!(crate::field::kernels::TreeSplit::new(sn).is_some(), "no split between two threads");
        }
    }

    #[test]
    fn a_grids_separator_splits_it_in_balanced_sides_along_a_short_line() {
        // A 150 x 400 grid: the separator crosses the long side, about one line of 150.
        let (n, cp, ri) = grid(150, 400, 1);
        let g = Piece::whole(n, &cp, &ri);
        let (mut level, mut queue) = (vec![u32::MAX; n], Vec::new());
        g.bfs(0, &mut level, &mut queue);
        let part = bisect(&g, level, queue).expect("a grid splits");
        for v in 0..n {
            for &w in g.neighbours(v) {
                assert!(part[v] + part[w as usize] != 2 || part[v] == 1, "edge {v}-{w} joins the two sides");
            }
        }
        let count = |p: u32| part.iter().filter(|&&x| x == p).count();
        let (a, s, b) = (count(0), count(1), count(2));
        assert!(a.min(b) * 100 >= 30 * n, "sides of {a} and {b} of {n}");
        assert!((150..=200).contains(&s), "a separator of {s} vertices");
        // Every separator vertex touches both sides (none is there for nothing).
        for v in (0..n).filter(|&v| part[v] == 1) {
            let nb: Vec<u32> = g.neighbours(v).iter().map(|&w| part[w as usize]).collect();
            assert!(nb.contains(&0) && nb.contains(&2), "separator vertex {v} touches {nb:?}");
        }
    }

    #[test]
    fn refinement_straightens_a_staircase_separator_and_keeps_the_sides_apart() {
        // A 60 x 200 grid cut by a staircase (row i at column 60 + 2i, with what joins the rows):
        // about 120 vertices, where a straight line across the 60 rows separates it too.
        let (a, b) = (60usize, 200usize);
        let (n, cp, ri) = grid(a, b, 1);
        let g = Piece::whole(n, &cp, &ri);
        let mut part: Vec<u32> = (0..n).map(|v| (v % b).cmp(&(60 + 2 * (v / b))) as i32 as u32 + 1).collect();
        for v in 0..n {
            for &w in g.neighbours(v) {
                if part[v] == 0 && part[w as usize] == 2 {
                    part[w as usize] = 1;
                }
            }
        }
        let seps = |part: &[u32]| part.iter().filter(|&&p| p == 1).count();
        let apart = |part: &[u32]| (0..n).all(|v| g.neighbours(v).iter().all(|&w| part[v] + part[w as usize] != 2 || part[v] == 1));
        let before = seps(&part);
        assert!(apart(&part) && before >= 110, "the staircase: {before} vertices");
        refine(&g, &mut part);
        let after = seps(&part);
        assert!(apart(&part), "an edge joins the two sides after the refinement");
        let side = |p: u32| part.iter().filter(|&&x| x == p).count();
        assert!(side(0).min(side(2)) * 100 >= MIN_SIDE * n, "sides of {} and {}", side(0), side(2));
        assert!(after <= 70, "the refined separator has {after} vertices (the staircase {before}, a straight line 60)");
    }

    #[test]
    fn dissection_then_amd_fills_a_large_grid_less_than_amd_alone() {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::SymbolicSparseColMatRef;
        let (n, cp, ri) = grid(400, 500, 1);
        let (p, i) = dissection_then_amd(n, &cp, &ri, 500);
        let ours = fill(n, &cp, &ri, &p, &i);
        let pat = SymbolicSparseColMatRef::new_checked(n, n, &cp, None, &ri);
        let (mut ap, mut ai) = (vec![0usize; n], vec![0usize; n]);
        let mut buf = MemBuffer::new(faer::sparse::linalg::amd::order_maybe_unsorted_scratch::<usize>(n, ri.len()));
        faer::sparse::linalg::amd::order_maybe_unsorted(&mut ap, &mut ai, pat, Default::default(), MemStack::new(&mut buf)).unwrap();
        let amd = fill(n, &cp, &ri, &ap, &ai);
        // The natural (row by row) order, a banded factor: far more.
        let nat: Vec<usize> = (0..n).collect();
        let banded = fill(n, &cp, &ri, &nat, &nat);
        assert!(ours < amd, "dissection {ours} entries against AMD's {amd}");
        assert!(amd < banded, "AMD {amd} against the band's {banded}");
    }
}
