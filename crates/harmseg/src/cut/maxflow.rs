//! Exact s-t minimum cuts on `f64` capacities, for the labelling problems of METHOD.md 8.2
//! ([`crate::cut::boundary`]) and of the snapping cut ([`crate::cut::snap`]).
//!
//! The problem: `n` nodes, each with a terminal capacity `t_k` (`t_k > 0`: an arc `s -> k` of
//! capacity `t_k`; `t_k < 0`: an arc `k -> t` of capacity `-t_k`) and undirected pairs `(k, l, w)`
//! (arcs `k -> l` and `l -> k` of capacity `w`). `sink_side` returns the nodes that can reach the
//! sink in the residual graph of a maximum flow: the smallest sink side among all minimum cuts,
//! the same set for every maximum flow, so both algorithms give the same labels.
//!
//! Two algorithms, measured against each other in docs/BENCHMARKS.md ("Side marks"):
//! * [`MaxFlow::BoykovKolmogorov`] (the default): Boykov and Kolmogorov's augmenting paths on two
//!   search trees that are kept between augmentations ("An Experimental Comparison of
//!   Min-Cut/Max-Flow Algorithms for Energy Minimization in Vision", PAMI 2004), with the
//!   timestamp and distance heuristics of Kolmogorov's `maxflow` 3.0. No polynomial bound, but on
//!   the graphs of meshes (planar-like, short terminal links everywhere) several times faster than
//!   Dinic.
//! * [`MaxFlow::Dinic`]: BFS level graph, blocking flow by an iterative depth-first search with
//!   current-arc pointers; `O(V^2 E)`.
//!
//! No crate fitted (looked at: `pathfinding`'s `edmonds_karp` needs `Ord` capacities and nested
//! `BTreeMap`s; `petgraph`'s `dinics` compares `f64` residuals with exact zero and allocates per
//! path; `rs-graph` is GPL; no maintained Boykov-Kolmogorov crate exists).
//!
//! Floating point: a residual capacity `<= eps` counts as saturated, with
//! `eps = 1e-13 * (largest capacity)`; a residual that falls to `<= eps` is set to exactly 0.

use std::collections::VecDeque;

/// Which max-flow algorithm solves a minimum cut (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MaxFlow {
    #[default]
    BoykovKolmogorov,
    Dinic,
}

/// The nodes on the sink side of the minimum cut (see the module doc). `terminal[k]`: the
/// terminal capacity of node `k`; `pairs`: `(k, l, w)` with `k, l < n`, `k != l`, `w` finite and
/// `> 0` (the caller filters).
pub(crate) fn sink_side(terminal: &[f64], pairs: &[(usize, usize, f64)], algo: MaxFlow) -> Vec<bool> {
    let n = terminal.len();
    if n == 0 {
        return Vec::new();
    }
    match algo {
        MaxFlow::BoykovKolmogorov => {
            let mut bk = Bk::new(terminal, pairs);
            bk.max_flow();
            (0..n).map(|k| bk.parent[k] != FREE && bk.sink[k]).collect()
        }
        MaxFlow::Dinic => {
            let (s, t) = (n, n + 1);
            let mut arcs: Vec<(usize, usize, f64)> = Vec::with_capacity(n + pairs.len());
            for (k, &c) in terminal.iter().enumerate() {
                if c > 0.0 {
                    arcs.push((s, k, c));
                } else if c < 0.0 {
                    arcs.push((k, t, -c));
                }
            }
            arcs.extend_from_slice(pairs);
            let mut flow = Dinic::new(n + 2, &arcs);
            flow.max_flow(s, t);
            let mut to_sink = flow.reaches(t);
            to_sink.truncate(n);
            to_sink
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Boykov-Kolmogorov
// ---------------------------------------------------------------------------------------------

/// `parent` of a node in no tree.
const FREE: u32 = u32::MAX;
/// `parent` of a node linked to its terminal directly.
const TERMINAL: u32 = u32::MAX - 1;
/// `parent` of a node that lost its parent arc (in the orphan queue).
const ORPHAN: u32 = u32::MAX - 2;

/// Residual graph, arcs by tail: the arcs leaving node v are `first[v]..first[v + 1]`, in the
/// order of the pairs, so a node's arcs lie together and a search reads them in one stretch
/// (with nodes numbered along the mesh, as the snapping cut numbers them, the arrays are read
/// close together). Arc `a`'s reverse is `sister[a]`. A tree node's `parent` is the arc from it
/// to its parent (towards its terminal).
struct Bk {
    head: Vec<u32>,
    sister: Vec<u32>,
    rcap: Vec<f64>,
    first: Vec<usize>,
    /// Residual terminal capacity: `> 0` to the source, `< 0` to the sink.
    tr: Vec<f64>,
    parent: Vec<u32>,
    /// The tree of a node with a parent: `true` = the sink's.
    sink: Vec<bool>,
    /// Timestamp and distance to the terminal (valid when `ts == time`).
    ts: Vec<u32>,
    dist: Vec<u32>,
    time: u32,
    active: VecDeque<u32>,
    queued: Vec<bool>,
    orphans: VecDeque<u32>,
    eps: f64,
}

impl Bk {
    fn new(terminal: &[f64], pairs: &[(usize, usize, f64)]) -> Bk {
        let n = terminal.len();
        let mut first = vec![0usize; n + 1];
        let mut max_cap = terminal.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        for &(k, l, w) in pairs {
            first[k + 1] += 1;
            first[l + 1] += 1;
            max_cap = max_cap.max(w);
        }
        for v in 0..n {
            first[v + 1] += first[v];
        }
        let n_arcs = first[n];
        let mut fill = first.clone();
        let (mut head, mut sister, mut rcap) = (vec![0u32; n_arcs], vec![0u32; n_arcs], vec![0.0f64; n_arcs]);
        for &(k, l, w) in pairs {
            let (ak, al) = (fill[k], fill[l]);
            fill[k] += 1;
            fill[l] += 1;
            (head[ak], sister[ak], rcap[ak]) = (l as u32, al as u32, w);
            (head[al], sister[al], rcap[al]) = (k as u32, ak as u32, w);
        }
        let eps = 1e-13 * max_cap;
        let mut bk = Bk {
            head,
            sister,
            rcap,
            first,
            tr: terminal.to_vec(),
            parent: vec![FREE; n],
            sink: vec![false; n],
            ts: vec![0; n],
            dist: vec![0; n],
            time: 0,
            active: VecDeque::new(),
            queued: vec![false; n],
            orphans: VecDeque::new(),
            eps,
        };
        for k in 0..n {
            if bk.tr[k].abs() > eps {
                bk.sink[k] = bk.tr[k] < 0.0;
                bk.parent[k] = TERMINAL;
                bk.dist[k] = 1;
                bk.activate(k as u32);
            } else {
                bk.tr[k] = 0.0;
            }
        }
        bk
    }

    fn activate(&mut self, v: u32) {
        if !self.queued[v as usize] {
            self.queued[v as usize] = true;
            self.active.push_back(v);
        }
    }

    /// The next active node that is still in a tree.
    fn next_active(&mut self) -> Option<u32> {
        while let Some(v) = self.active.pop_front() {
            self.queued[v as usize] = false;
            if self.parent[v as usize] != FREE {
                return Some(v);
            }
        }
        None
    }

    /// `x - b`, or exactly 0 when that is saturated.
    fn less(&self, x: f64, b: f64) -> f64 {
        let r = x - b;
        if r <= self.eps {
            0.0
        } else {
            r
        }
    }

    fn max_flow(&mut self) {
        let mut current: Option<u32> = None;
        loop {
            let i = match current.take().filter(|&i| self.parent[i as usize] != FREE) {
                Some(i) => i,
                None => match self.next_active() {
                    Some(i) => i,
                    None => break,
                },
            };
            let iu = i as usize;
            // Grow i's tree by one layer; stop at an arc into the other tree.
            let mut middle = None;
            let in_sink = self.sink[iu];
            for a in self.first[iu]..self.first[iu + 1] {
                let back = self.sister[a] as usize;
                // The arc the flow would use: i -> j in the source tree, j -> i in the sink's.
                let along = if in_sink { back } else { a };
                if self.rcap[along] <= self.eps {
                    continue;
                }
                let j = self.head[a] as usize;
                if self.parent[j] == FREE {
                    self.sink[j] = in_sink;
                    self.parent[j] = back as u32;
                    self.ts[j] = self.ts[iu];
                    self.dist[j] = self.dist[iu] + 1;
                    self.activate(j as u32);
                } else if self.sink[j] != in_sink {
                    middle = Some(along);
                    break;
                } else if self.ts[j] <= self.ts[iu] && self.dist[j] > self.dist[iu] {
                    // j is closer to its terminal through i.
                    self.parent[j] = back as u32;
                    self.ts[j] = self.ts[iu];
                    self.dist[j] = self.dist[iu] + 1;
                }
            }
            self.time += 1;
            if let Some(a) = middle {
                current = Some(i);
                self.augment(a);
                self.adopt();
            }
        }
    }

    /// Pushes the bottleneck along the path through `middle` (an arc from the source tree to the
    /// sink tree); the nodes whose parent arc or terminal link saturates become orphans.
    fn augment(&mut self, middle: usize) {
        let mut b = self.rcap[middle];
        let mut i = self.head[self.sister[middle] as usize] as usize;
        while self.parent[i] != TERMINAL {
            let a = self.parent[i] as usize;
            b = b.min(self.rcap[self.sister[a] as usize]);
            i = self.head[a] as usize;
        }
        b = b.min(self.tr[i]);
        let mut i = self.head[middle] as usize;
        while self.parent[i] != TERMINAL {
            let a = self.parent[i] as usize;
            b = b.min(self.rcap[a]);
            i = self.head[a] as usize;
        }
        b = b.min(-self.tr[i]);

        self.rcap[self.sister[middle] as usize] += b;
        self.rcap[middle] = self.less(self.rcap[middle], b);
        let mut i = self.head[self.sister[middle] as usize] as usize;
        loop {
            let a = self.parent[i];
            if a == TERMINAL {
                self.tr[i] = self.less(self.tr[i], b);
                if self.tr[i] == 0.0 {
                    self.orphan(i);
                }
                break;
            }
            let (a, back) = (a as usize, self.sister[a as usize] as usize);
            self.rcap[a] += b;
            self.rcap[back] = self.less(self.rcap[back], b);
            if self.rcap[back] == 0.0 {
                self.orphan(i);
            }
            i = self.head[a] as usize;
        }
        let mut i = self.head[middle] as usize;
        loop {
            let a = self.parent[i];
            if a == TERMINAL {
                self.tr[i] = -self.less(-self.tr[i], b);
                if self.tr[i] == 0.0 {
                    self.orphan(i);
                }
                break;
            }
            let a = a as usize;
            self.rcap[self.sister[a] as usize] += b;
            self.rcap[a] = self.less(self.rcap[a], b);
            if self.rcap[a] == 0.0 {
                self.orphan(i);
            }
            i = self.head[a] as usize;
        }
    }

    fn orphan(&mut self, v: usize) {
        self.parent[v] = ORPHAN;
        self.orphans.push_back(v as u32);
    }

    /// Finds each orphan a new parent in its own tree whose path reaches the terminal (the
    /// closest), or frees it and orphans its children.
    fn adopt(&mut self) {
        while let Some(i) = self.orphans.pop_front() {
            let i = i as usize;
            let in_sink = self.sink[i];
            let (mut best, mut d_min) = (FREE, u32::MAX);
            for a0 in self.first[i]..self.first[i + 1] {
                // The arc the flow would use between j and i.
                let along = if in_sink { a0 } else { self.sister[a0] as usize };
                if self.rcap[along] <= self.eps {
                    continue;
                }
                let j0 = self.head[a0] as usize;
                if self.sink[j0] != in_sink || self.parent[j0] == FREE {
                    continue;
                }
                // The length of j0's path to its terminal, if it has one.
                let (mut j, mut d) = (j0, 0u32);
                let reaches = loop {
                    if self.ts[j] == self.time {
                        d += self.dist[j];
                        break true;
                    }
                    let a = self.parent[j];
                    d += 1;
                    if a == TERMINAL {
                        self.ts[j] = self.time;
                        self.dist[j] = 1;
                        break true;
                    }
                    if a == ORPHAN {
                        break false;
                    }
                    j = self.head[a as usize] as usize;
                };
                if reaches {
                    if d < d_min {
                        best = a0 as u32;
                        d_min = d;
                    }
                    // Mark the path, so later searches stop early.
                    let (mut j, mut dd) = (j0, d);
                    while self.ts[j] != self.time {
                        self.ts[j] = self.time;
                        self.dist[j] = dd;
                        dd = dd.saturating_sub(1);
                        j = self.head[self.parent[j] as usize] as usize;
                    }
                }
            }
            if best != FREE {
                self.parent[i] = best;
                self.ts[i] = self.time;
                self.dist[i] = d_min + 1;
                continue;
            }
            self.parent[i] = FREE;
            for a0 in self.first[i]..self.first[i + 1] {
                let j = self.head[a0] as usize;
                if self.sink[j] != in_sink || self.parent[j] == FREE {
                    continue;
                }
                let along = if in_sink { a0 } else { self.sister[a0] as usize };
                if self.rcap[along] > self.eps {
                    self.activate(j as u32);
                }
                let a = self.parent[j];
                if a != TERMINAL && a != ORPHAN && self.head[a as usize] as usize == i {
                    self.orphan(j);
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Dinic
// ---------------------------------------------------------------------------------------------


/// Residual graph: arc `2i` is the i-th input arc, `2i + 1` its reverse (capacity 0, or the same
/// capacity for an undirected pair, which is what a pair `k <-> l` needs: one arc pair).
struct Dinic {
    /// Head of each arc; the tail of arc `a` is `head[a ^ 1]`.
    head: Vec<usize>,
    /// Residual capacity of each arc.
    res: Vec<f64>,
    /// CSR: arcs leaving node v are `adj[start[v]..start[v + 1]]`, in input order.
    start: Vec<usize>,
    adj: Vec<usize>,
    /// Residuals `<= eps` count as saturated.
    eps: f64,
}

impl Dinic {
    /// Arcs `(from, to, capacity)`; an arc between two band nodes is undirected (capacity both
    /// ways), an arc from or to a terminal (index >= n_nodes - 2) is directed.
    fn new(n_nodes: usize, arcs: &[(usize, usize, f64)]) -> Self {
        let terminal = n_nodes - 2;
        let mut head = Vec::with_capacity(2 * arcs.len());
        let mut res = Vec::with_capacity(2 * arcs.len());
        let mut deg = vec![0usize; n_nodes + 1];
        let mut max_cap: f64 = 0.0;
        for &(a, b, c) in arcs {
            let both = a < terminal && b < terminal;
            head.push(b);
            res.push(c);
            head.push(a);
            res.push(if both { c } else { 0.0 });
            deg[a] += 1;
            deg[b] += 1;
            max_cap = max_cap.max(c);
        }
        let mut start = vec![0usize; n_nodes + 1];
        for v in 0..n_nodes {
            start[v + 1] = start[v] + deg[v];
        }
        let mut fill = start.clone();
        let mut adj = vec![0usize; 2 * arcs.len()];
        for a in 0..head.len() {
            let tail = head[a ^ 1];
            adj[fill[tail]] = a;
            fill[tail] += 1;
        }
        Dinic { head, res, start, adj, eps: 1e-13 * max_cap }
    }

    /// BFS levels from `s` over arcs with residual > eps; `usize::MAX` = unreached.
    fn levels(&self, s: usize, t: usize, level: &mut [usize], queue: &mut VecDeque<usize>) -> bool {
        level.fill(usize::MAX);
        level[s] = 0;
        queue.clear();
        queue.push_back(s);
        while let Some(v) = queue.pop_front() {
            // Nodes at t's level or beyond are on no shortest path: stop there.
            if level[v] >= level[t] {
                break;
            }
            for &a in &self.adj[self.start[v]..self.start[v + 1]] {
                let w = self.head[a];
                if self.res[a] > self.eps && level[w] == usize::MAX {
                    level[w] = level[v] + 1;
                    if w != t {
                        queue.push_back(w);
                    }
                }
            }
        }
        level[t] != usize::MAX
    }

    /// Max flow from `s` to `t` (leaves the residual graph in `res`).
    fn max_flow(&mut self, s: usize, t: usize) -> f64 {
        let n = self.start.len() - 1;
        let mut level = vec![usize::MAX; n];
        let mut queue = VecDeque::with_capacity(n);
        let mut it = vec![0usize; n];
        let mut path: Vec<usize> = Vec::new();
        let mut total = 0.0;
        while self.levels(s, t, &mut level, &mut queue) {
            it.copy_from_slice(&self.start[..n]);
            path.clear();
            let mut v = s;
            loop {
                if v == t {
                    // Augment along the path by its bottleneck.
                    let d = path.iter().map(|&a| self.res[a]).fold(f64::INFINITY, f64::min);
                    let mut first_sat = path.len();
                    for (i, &a) in path.iter().enumerate() {
                        self.res[a] = if self.res[a] == d { 0.0 } else { self.res[a] - d };
                        self.res[a ^ 1] += d;
                        if self.res[a] <= self.eps && first_sat == path.len() {
                            first_sat = i;
                        }
                    }
                    total += d;
                    path.truncate(first_sat);
                    v = path.last().map_or(s, |&a| self.head[a]);
                    continue;
                }
                // Advance along the current arc of v.
                let mut advanced = false;
                while it[v] < self.start[v + 1] {
                    let a = self.adj[it[v]];
                    let w = self.head[a];
                    if self.res[a] > self.eps && level[w] == level[v].wrapping_add(1) {
                        path.push(a);
                        v = w;
                        advanced = true;
                        break;
                    }
                    it[v] += 1;
                }
                if !advanced {
                    // Retreat: v is dead in this phase.
                    if v == s {
                        break;
                    }
                    level[v] = usize::MAX;
                    let Some(a) = path.pop() else { break };
                    v = self.head[a ^ 1];
                    it[v] += 1;
                }
            }
        }
        total
    }

    /// Nodes that can reach `t` in the residual graph (residual > eps).
    fn reaches(&self, t: usize) -> Vec<bool> {
        let n = self.start.len() - 1;
        let mut seen = vec![false; n];
        seen[t] = true;
        let mut queue = VecDeque::from([t]);
        while let Some(w) = queue.pop_front() {
            for &a in &self.adj[self.start[w]..self.start[w + 1]] {
                // a: w -> v; its reverse a ^ 1: v -> w.
                let v = self.head[a];
                if !seen[v] && self.res[a ^ 1] > self.eps {
                    seen[v] = true;
                    queue.push_back(v);
                }
            }
        }
        seen
    }
}
