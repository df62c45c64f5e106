//! The stroke simulator: from a human segmentation, the strokes a user would draw to reproduce
//! it, one per segment to cut off. The protocol is written in `docs/EVALUATION.md`.
//!
//! Deterministic: it depends only on the mesh and the labels.

use crate::error::{HarmsegError, Result};
use crate::export::check_labels;
use crate::mesh::{norm, sub, Mesh, NO_FACE};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// One simulated stroke: cut `segment` off, drawn from inside it to inside `neighbour`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedStroke {
    pub segment: usize,
    pub neighbour: usize,
    /// `[start, end]`: start inside `segment`, end inside `neighbour`.
    pub stroke: Vec<usize>,
}

#[derive(PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}

/// Multi-source Dijkstra along mesh edges, restricted to vertices with `allowed[v]`.
fn distances(mesh: &Mesh, sources: &[usize], allowed: &[bool]) -> Vec<f64> {
    let v = mesh.vertices();
    let mut d = vec![f64::INFINITY; v.len()];
    let mut heap = BinaryHeap::new();
    for &s in sources {
        d[s] = 0.0;
        heap.push(Item(0.0, s));
    }
    while let Some(Item(dx, x)) = heap.pop() {
        if dx > d[x] {
            continue;
        }
        for &y in mesh.neighbours(x) {
            if !allowed[y] {
                continue;
            }
            let nd = dx + norm(sub(v[y], v[x]));
            if nd < d[y] {
                d[y] = nd;
                heap.push(Item(nd, y));
            }
        }
    }
    d
}

/// The strokes that reproduce `labels` (one label per face, contiguous), in the order they are
/// drawn. See `docs/EVALUATION.md` for the protocol.
pub fn simulate_strokes(mesh: &Mesh, labels: &[usize]) -> Result<Vec<SimulatedStroke>> {
    let k = check_labels(mesh, labels)?;
    let n = mesh.n_vertices();
    let vx = mesh.vertices();
    // Areas and shared boundary lengths between segments.
    let mut area = vec![0.0; k];
    for (f, t) in mesh.faces().iter().enumerate() {
        area[labels[f]] += 0.5 * norm(crate::mesh::cross(sub(vx[t[1]], vx[t[0]]), sub(vx[t[2]], vx[t[0]])));
    }
    let mut shared = vec![vec![0.0f64; k]; k];
    for (e, ef) in mesh.edge_faces().iter().enumerate() {
        if ef[1] == NO_FACE {
            continue;
        }
        let (a, b) = (labels[ef[0]], labels[ef[1]]);
        if a != b {
            let [p, q] = mesh.edges()[e];
            let len = norm(sub(vx[p], vx[q]));
            shared[a][b] += len;
            shared[b][a] += len;
        }
    }
    // Which segments touch each vertex.
    let mut touches: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (f, t) in mesh.faces().iter().enumerate() {
        for &v in t {
            if !touches[v].contains(&labels[f]) {
                touches[v].push(labels[f]);
            }
        }
    }
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| area[a].total_cmp(&area[b]).then(a.cmp(&b)));
    let mut remaining = vec![true; k];
    let mut out = Vec::new();
    for &s in order.iter().take(k.saturating_sub(1)) {
        // The still-attached neighbour sharing the longest boundary.
        let Some(nb) = (0..k)
            .filter(|&j| j != s && remaining[j] && shared[s][j] > 0.0)
            .max_by(|&a, &b| shared[s][a].total_cmp(&shared[s][b]).then(b.cmp(&a)))
        else {
            continue;
        };
        remaining[s] = false;
        // Start: the vertex of s deepest from s's boundary (along edges inside s).
        let in_s: Vec<bool> = touches.iter().map(|t| t.contains(&s)).collect();
        let s_border: Vec<usize> = (0..n).filter(|&v| in_s[v] && touches[v].len() > 1).collect();
        let ds = distances(mesh, &s_border, &in_s);
        let start = (0..n)
            .filter(|&v| in_s[v] && ds[v].is_finite())
            .max_by(|&a, &b| ds[a].total_cmp(&ds[b]).then(b.cmp(&a)));
        let Some(start) = start else { continue };
        let depth = ds[start];
        // End: inside the neighbour, at least as deep from the shared boundary as the start is
        // (or as deep as the neighbour allows), nearest to the start.
        let in_n: Vec<bool> = touches.iter().map(|t| t.contains(&nb)).collect();
        let n_border: Vec<usize> = (0..n).filter(|&v| in_n[v] && touches[v].contains(&s)).collect();
        let dn = distances(mesh, &n_border, &in_n);
        let interior = |v: usize| in_n[v] && touches[v].len() == 1 && dn[v].is_finite();
        let max_depth = (0..n).filter(|&v| interior(v)).map(|v| dn[v]).fold(0.0, f64::max);
        let want = depth.min(max_depth);
        let dist_to_start = |v: usize| norm(sub(vx[v], vx[start]));
        let end = (0..n)
            .filter(|&v| interior(v) && dn[v] >= want)
            .min_by(|&a, &b| dist_to_start(a).total_cmp(&dist_to_start(b)).then(a.cmp(&b)));
        let Some(end) = end else { continue };
        if end == start {
            continue;
        }
        out.push(SimulatedStroke { segment: s, neighbour: nb, stroke: vec![start, end] });
    }
    if k > 1 && out.is_empty() {
        return Err(HarmsegError::Failed("no stroke could be placed for this segmentation".into()));
    }
    Ok(out)
}
