//! Shortest distances along mesh edges (Euclidean edge lengths), shared by the stroke paths
//! (METHOD.md 5), Cut Discrepancy (METHOD.md 9) and the simulated user.

use super::topology::{norm, sub, Mesh};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A heap entry `(distance, vertex)`; `BinaryHeap` pops the smallest distance first, ties by the
/// smaller vertex id (the rule of docs/CHOICES.md).
#[derive(PartialEq)]
struct MinItem(f64, usize);
impl Eq for MinItem {}
impl PartialOrd for MinItem {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for MinItem {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}

/// Multi-source Dijkstra: the distance of every vertex to the nearest of `sources`, moving only
/// through vertices with `allowed[v]` (all when `None`); `f64::INFINITY` where none is reachable.
pub(crate) fn distances(mesh: &Mesh, sources: &[usize], allowed: Option<&[bool]>) -> Vec<f64> {
    search(mesh, sources, allowed).0
}

/// The shortest path along mesh edges from `a` to `b` (both included), `None` when `b` is not
/// reachable (METHOD.md 5's stroke paths). `ws` is kept across calls: a drawn stroke's hundreds of
/// short segments then cost their own searches, not an array of the mesh's size each.
///
/// The path is the one of docs/CHOICES.md's Dijkstra, vertex for vertex, found by an A* search
/// ([`run_to`]): a two-vertex stroke across a part of 885k vertices settled up to the whole part
/// before (30-260 ms), and the straight-line distance to `b` keeps the search near the path.
pub(crate) fn shortest_path_in(mesh: &Mesh, a: usize, b: usize, ws: &mut Workspace) -> Option<Vec<usize>> {
    ws.reset(mesh.n_vertices());
    run_to(mesh, a, b, ws);
    if !ws.d[b].is_finite() {
        return None;
    }
    Some(dijkstra_path(mesh, a, b, &ws.d, &ws.pred))
}

/// The path Dijkstra's predecessors give from `a` to `b`, read off exact distances `d` (those of
/// every vertex within `d[b]` of `a` along the edges, through `b`'s nearer neighbours): Dijkstra
/// settles in increasing `(distance, id)` and keeps a predecessor unless a later one is strictly
/// shorter, so `y`'s predecessor is its first-settled neighbour `x` with `d[x] + |xy| == d[y]`.
/// Where rounding left none, the search's own predecessor `pred[y]` (on a shortest path too).
fn dijkstra_path(mesh: &Mesh, a: usize, b: usize, d: &[f64], pred: &[usize]) -> Vec<usize> {
    let v = mesh.vertices();
    let mut path = vec![b];
    let mut y = b;
    while y != a {
        let key = (d[y], y);
        let x = mesh
            .neighbours(y)
            .iter()
            .copied()
            .filter(|&x| (d[x], x) < key && d[x] + norm(sub(v[y], v[x])) == d[y])
            .min_by(|&p, &q| d[p].total_cmp(&d[q]).then(p.cmp(&q)))
            .unwrap_or(pred[y]);
        path.push(x);
        y = x;
    }
    path.reverse();
    path
}

/// A* from `a` towards `b` into `ws` (reset), with the straight-line distance to `b` as the
/// (consistent) heuristic. It goes on past `b` until every vertex that could lie on a shortest
/// path to `b` has its exact distance: all whose distance plus heuristic is within `d[b]` (and
/// a margin for rounding), so [`dijkstra_path`] can pick Dijkstra's predecessors. A vertex whose
/// distance a later, shorter relaxation lowers is searched again, so the distances are
/// Dijkstra's, bit for bit.
fn run_to(mesh: &Mesh, a: usize, b: usize, ws: &mut Workspace) {
    let v = mesh.vertices();
    let target = v[b];
    let h = |x: usize| norm(sub(v[x], target));
    let mut heap = BinaryHeap::new();
    ws.d[a] = 0.0;
    ws.touched.push(a);
    heap.push(MinItem(h(a), a));
    let mut bound = f64::INFINITY;
    while let Some(MinItem(fx, x)) = heap.pop() {
        if fx > bound {
            break;
        }
        let dx = ws.d[x];
        if fx > dx + h(x) {
            continue;
        }
        if x == b {
            bound = bound.min(dx + 1e-9 * (dx + h(a)));
            continue;
        }
        relax(mesh, x, dx, None, None, ws, |nd, y| heap.push(MinItem(nd + h(y), y)));
    }
}

/// The edges of `x` (reached at `dx`): a neighbour (of those `allowed`) now reached shorter gets
/// `x` as its predecessor and is handed to `push(distance, neighbour)` for the queue. Shared by
/// Dijkstra (its radix heap, keyed by the distance, with the edge lengths computed beforehand)
/// and the A* search (its binary heap, keyed by the distance plus the heuristic, with the lengths
/// computed as it goes). `lengths`, where given, are `x`'s edge lengths in the one-ring's order
/// ([`half_edge_lengths`]).
#[inline(always)]
fn relax(
    mesh: &Mesh,
    x: usize,
    dx: f64,
    allowed: Option<&[bool]>,
    lengths: Option<&[f64]>,
    ws: &mut Workspace,
    mut push: impl FnMut(f64, usize),
) {
    let v = mesh.vertices();
    for (slot, &y) in mesh.neighbours(x).iter().enumerate() {
        if allowed.is_some_and(|a| !a[y]) {
            continue;
        }
        let nd = dx + lengths.map_or_else(|| norm(sub(v[y], v[x])), |l| l[slot]);
        if nd < ws.d[y] {
            if ws.d[y] == f64::INFINITY {
                ws.touched.push(y);
            }
            ws.d[y] = nd;
            ws.pred[y] = x;
            push(nd, y);
        }
    }
}

/// Dijkstra's distances and predecessors, reused across searches on one mesh: a search resets
/// only the entries the previous one touched.
pub(crate) struct Workspace {
    d: Vec<f64>,
    pred: Vec<usize>,
    touched: Vec<usize>,
}

impl Workspace {
    pub(crate) fn new(n: usize) -> Self {
        Workspace { d: vec![f64::INFINITY; n], pred: vec![usize::MAX; n], touched: Vec::new() }
    }

    /// Every entry unreached again, for a mesh of `n` vertices.
    fn reset(&mut self, n: usize) {
        if self.d.len() != n {
            *self = Workspace::new(n);
            return;
        }
        for &v in &self.touched {
            self.d[v] = f64::INFINITY;
            self.pred[v] = usize::MAX;
        }
        self.touched.clear();
    }
}

/// For every vertex, the index in `sources` of the source nearest along the edges (`usize::MAX`
/// where none is reachable): the cells of a surface clustering (`field/proxy.rs`). Read off the
/// predecessors of one multi-source search.
pub(crate) fn nearest_source(mesh: &Mesh, sources: &[usize]) -> Vec<usize> {
    let (_, pred) = search(mesh, sources, None);
    let mut owner = vec![usize::MAX; pred.len()];
    for (k, &s) in sources.iter().enumerate() {
        owner[s] = k;
    }
    let mut chain = Vec::new();
    for v in 0..pred.len() {
        let mut x = v;
        while owner[x] == usize::MAX && pred[x] != usize::MAX {
            chain.push(x);
            x = pred[x];
        }
        let o = owner[x];
        for y in chain.drain(..) {
            owner[y] = o;
        }
    }
    owner
}

/// The one Dijkstra: distances and predecessors (`usize::MAX` for a source or an unreached
/// vertex).
fn search(mesh: &Mesh, sources: &[usize], allowed: Option<&[bool]>) -> (Vec<f64>, Vec<usize>) {
    let mut ws = Workspace::new(mesh.n_vertices());
    run(mesh, sources, allowed, &mut ws);
    (ws.d, ws.pred)
}

/// [`search`] into `ws` (reset), recording the vertices it reaches. Its queue is a
/// [`RadixHeap`], which pops in the same `(distance, vertex)` order as [`MinItem`]'s heap.
fn run(mesh: &Mesh, sources: &[usize], allowed: Option<&[bool]>, ws: &mut Workspace) {
    // Over the whole mesh, the edge lengths in the one-ring's order are computed first, in one
    // pass on all threads: the search then reads a settled vertex's lengths beside its
    // neighbours, not each neighbour's position (the proxy's clustering at 885k vertices:
    // 0.68-0.89 s against 0.78-0.97 s). A search held to `allowed` vertices computes them as it
    // goes.
    let offs = mesh.neighbour_offsets();
    let lengths = allowed.is_none().then(|| half_edge_lengths(mesh));
    let mut heap = RadixHeap::default();
    for &s in sources {
        ws.d[s] = 0.0;
        ws.touched.push(s);
        heap.push(0.0, s);
    }
    while let Some((dx, x)) = heap.pop() {
        if dx > ws.d[x] {
            continue;
        }
        let l = lengths.as_ref().map(|l| &l[offs[x]..offs[x + 1]]);
        relax(mesh, x, dx, allowed, l, ws, |nd, y| heap.push(nd, y));
    }
}

/// `|v_y - v_x|` for every `y` in `N(x)`, aligned with [`Mesh::neighbours`] (the same values
/// [`relax`] computes).
fn half_edge_lengths(mesh: &Mesh) -> Vec<f64> {
    use rayon::prelude::*;
    let (v, offs) = (mesh.vertices(), mesh.neighbour_offsets());
    let mut out = vec![0.0; offs[mesh.n_vertices()]];
    let mut rest = out.as_mut_slice();
    let mut blocks = Vec::new();
    for lo in (0..mesh.n_vertices()).step_by(16_384) {
        let hi = (lo + 16_384).min(mesh.n_vertices());
        let (b, r) = std::mem::take(&mut rest).split_at_mut(offs[hi] - offs[lo]);
        rest = r;
        blocks.push((lo..hi, b));
    }
    blocks.into_par_iter().for_each(|(range, b)| {
        let base = offs[range.start];
        for x in range {
            for (slot, &y) in mesh.neighbours(x).iter().enumerate() {
                b[offs[x] - base + slot] = norm(sub(v[y], v[x]));
            }
        }
    });
    out
}

/// A monotone priority queue of `(distance, vertex)` for Dijkstra's searches over a whole mesh
/// (a radix heap, Ahuja et al. 1990): each entry is one 128-bit key, the distance's bits (which
/// order as the non-negative distances do) above the vertex id, kept in the bucket of the highest
/// bit in which it differs from the last key popped. It pops in the order of [`MinItem`]'s
/// `BinaryHeap`, smallest distance first, ties by the smaller vertex, at a fraction of the cost
/// of a binary heap: an entry moves down a few buckets instead of sifting through `log n` levels.
///
/// Dijkstra pushes no key below the last popped one, but rounding can: a distance that an edge
/// too short to change it leaves equal to the current one, at a smaller vertex. Such keys wait in
/// a binary heap of their own, `below`, and go first, as in one binary heap.
#[derive(Default)]
pub(crate) struct RadixHeap {
    last: u128,
    buckets: Vec<Vec<u128>>,
    len: usize,
    below: BinaryHeap<std::cmp::Reverse<u128>>,
}

impl RadixHeap {
    fn key(d: f64, v: usize) -> u128 {
        debug_assert!(d >= 0.0);
        (u128::from(d.to_bits()) << 64) | v as u128
    }

    /// The bucket of a key at or above the last popped one.
    fn bucket(&self, k: u128) -> usize {
        128 - (k ^ self.last).leading_zeros() as usize
    }

    fn split(k: u128) -> (f64, usize) {
        (f64::from_bits((k >> 64) as u64), k as u64 as usize)
    }

    pub(crate) fn push(&mut self, d: f64, v: usize) {
        if self.buckets.is_empty() {
            self.buckets = vec![Vec::new(); 129];
        }
        let k = Self::key(d, v);
        if k < self.last {
            self.below.push(std::cmp::Reverse(k));
            return;
        }
        let b = self.bucket(k);
        self.buckets[b].push(k);
        self.len += 1;
    }

    pub(crate) fn pop(&mut self) -> Option<(f64, usize)> {
        if let Some(std::cmp::Reverse(k)) = self.below.pop() {
            return Some(Self::split(k));
        }
        if self.len == 0 {
            return None;
        }
        if self.buckets[0].is_empty() {
            // The first non-empty bucket holds the smallest key: it becomes the last, and the
            // bucket's entries move to lower buckets (each below the one it left, so bucket `i`
            // is left empty and gets its allocation back).
            let i = self.buckets.iter().position(|b| !b.is_empty()).expect("len > 0");
            let mut moved = std::mem::take(&mut self.buckets[i]);
            self.last = *moved.iter().min().expect("non-empty");
            for &k in &moved {
                let b = self.bucket(k);
                self.buckets[b].push(k);
            }
            moved.clear();
            self.buckets[i] = moved;
        }
        let k = self.buckets[0].pop().expect("bucket 0 holds the smallest key");
        self.len -= 1;
        Some(Self::split(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{grid_plane, midpoint_subdivide};

    /// The path of the plain Dijkstra of docs/CHOICES.md (the reference of the A* search); a
    /// settled vertex keeps its predecessor, so searching on past `b` changes nothing.
    fn dijkstra_reference(m: &Mesh, a: usize, b: usize) -> Option<Vec<usize>> {
        let (d, pred) = search(m, &[a], None);
        if !d[b].is_finite() {
            return None;
        }
        let mut path = vec![b];
        while *path.last().unwrap() != a {
            path.push(pred[*path.last().unwrap()]);
        }
        path.reverse();
        Some(path)
    }

    #[test]
    fn the_a_star_search_finds_dijkstras_path_vertex_for_vertex() {
        use crate::mesh::shapes::tube;
        // A regular grid (many shortest paths tie), the same grid bent into a tube, and an
        // irregular plane (its vertices jittered).
        let grid = midpoint_subdivide(&grid_plane(12, 9, 2.0, 1.5));
        let bent = tube(24, 30, 3.0, true, |t| 0.5 + 0.3 * (3.0 * t).sin());
        let jit = {
            let g = midpoint_subdivide(&grid_plane(14, 11, 2.0, 1.5));
            let mut vs = g.vertices().to_vec();
            for (i, p) in vs.iter_mut().enumerate() {
                let r = ((i * 2654435761) % 1000) as f64 / 1000.0 - 0.5;
                p[0] += 0.02 * r;
                p[1] -= 0.015 * r * r;
                p[2] += 0.05 * (3.0 * p[0]).sin();
            }
            Mesh::new(vs, g.faces().to_vec()).unwrap()
        };
        for m in [&grid, &bent, &jit] {
            let n = m.n_vertices();
            let mut ws = Workspace::new(n);
            let mut ties = 0;
            for k in 0..120 {
                let (a, b) = ((k * 37 + 5) % n, (k * 91 + 17) % n);
                if a == b {
                    continue;
                }
                let want = dijkstra_reference(m, a, b);
                assert_eq!(shortest_path_in(m, a, b, &mut ws), want, "{a} -> {b} on {n} vertices");
                // Count the searches where another path is as short (the ones a careless A*
                // answers differently).
                let (d, _) = search(m, &[a], None);
                let p = want.unwrap();
                ties += p.windows(2).filter(|w| {
                    let y = w[1];
                    m.neighbours(y).iter().filter(|&&x| d[x] + norm(sub(m.vertices()[y], m.vertices()[x])) == d[y]).count() > 1
                }).count().min(1);
            }
            if std::ptr::eq(m, &grid) {
                assert!(ties > 50, "the grid's paths should tie often, {ties} did");
            }
        }
    }

    #[test]
    fn a_reused_workspace_finds_the_paths_of_fresh_searches() {
        let m = midpoint_subdivide(&grid_plane(9, 7, 2.0, 1.5));
        let n = m.n_vertices();
        let mut ws = Workspace::new(n);
        let pairs: Vec<(usize, usize)> = (0..40).map(|k| ((k * 37 + 5) % n, (k * 91 + 17) % n)).filter(|(a, b)| a != b).collect();
        for &(a, b) in &pairs {
            let reused = shortest_path_in(&m, a, b, &mut ws);
            let fresh = shortest_path_in(&m, a, b, &mut Workspace::new(n));
            assert_eq!(reused, fresh, "{a} -> {b}");
            let p = reused.unwrap();
            assert_eq!((p[0], *p.last().unwrap()), (a, b));
        }
        // A workspace of another mesh's size is rebuilt, not indexed out of range.
        let small = grid_plane(2, 2, 1.0, 1.0);
        assert_eq!(shortest_path_in(&small, 0, 8, &mut ws).map(|p| p.len()), Some(3));
    }

    /// The multi-source search with `MinItem`'s binary heap, as it was before the radix heap.
    fn binary_heap_search(m: &Mesh, sources: &[usize]) -> (Vec<f64>, Vec<usize>) {
        let mut ws = Workspace::new(m.n_vertices());
        let mut heap = BinaryHeap::new();
        for &s in sources {
            ws.d[s] = 0.0;
            heap.push(MinItem(0.0, s));
        }
        while let Some(MinItem(dx, x)) = heap.pop() {
            if dx > ws.d[x] {
                continue;
            }
            relax(m, x, dx, None, None, &mut ws, |nd, y| heap.push(MinItem(nd, y)));
        }
        (ws.d, ws.pred)
    }

    #[test]
    fn the_radix_heap_pops_in_the_binary_heaps_order() {
        // Dijkstra-like traffic: every push at or above the last pop, many equal distances
        // (ties go by the vertex), the same entry pushed twice, and zero.
        let mut radix = RadixHeap::default();
        let mut binary = BinaryHeap::new();
        let mut last = 0.0f64;
        let mut popped = Vec::new();
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) as usize
        };
        for step in 0..20_000 {
            if step % 3 != 2 || binary.is_empty() {
                let (d, v) = (last + [0.0, 0.25, 0.5, 1.0 / 3.0, 1e-300][next() % 5] * (next() % 4) as f64, next() % 500);
                radix.push(d, v);
                binary.push(MinItem(d, v));
            } else {
                let MinItem(d, v) = binary.pop().unwrap();
                assert_eq!(radix.pop(), Some((d, v)), "pop {step}");
                last = d;
                popped.push((d, v));
            }
        }
        while let Some(MinItem(d, v)) = binary.pop() {
            assert_eq!(radix.pop(), Some((d, v)));
        }
        assert_eq!(radix.pop(), None);
        assert!(popped.windows(2).any(|w| w[0].0 == w[1].0 && w[0].1 < w[1].1), "the traffic should tie");
    }

    #[test]
    fn the_radix_heaps_search_matches_the_binary_heaps_on_meshes_with_ties() {
        // A regular grid ties often; its sources in several places, as the proxy's seeds are.
        let grid = midpoint_subdivide(&midpoint_subdivide(&grid_plane(12, 9, 2.0, 1.5)));
        let n = grid.n_vertices();
        let sources: Vec<usize> = (0..n).step_by(37).collect();
        let want = binary_heap_search(&grid, &sources);
        assert_eq!(search(&grid, &sources, None), want);
        let one = binary_heap_search(&grid, &[n / 2]);
        assert_eq!(search(&grid, &[n / 2], None), one);
    }
}
