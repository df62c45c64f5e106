//! The snapping cut (beyond the paper, issue 19): a minimum cut on the part's face graph that
//! honours the side marks and lets the boundary leave the chosen isoline for a nearby crease.
//!
//! The field `u` and the chosen level `tau` (METHOD.md 4-7) give each face a side and a
//! confidence; the marks ([`crate::cut::marks`]) overrule both. Every face `f` gets a side minimizing
//!
//! ```text
//! E = sum_f a_f (w_f D_f(side_f) + (1 - w_f) M_f(side_f)) + lambda * sum_{f~g, side_f != side_g} c_fg
//! ```
//!
//! * **field term**: with `s_f = clamp((mean u over f - tau) / h, -1, 1)` and `h = band`
//!   candidate spacings (`band / (N + 1)`), `D_f(start) = max(0, -s_f)` and
//!   `D_f(end) = max(0, s_f)`; `a_f` is the face's area over the mean face area;
//! * **edge capacities** from concavity (METHOD.md 2's kernel on the dihedral angle, times edge
//!   length), on each edge between two faces: `c_fg = (len / mean len) * k`, with
//!   `k = 1 / (1 + crease * d / avg(d))` on a concave edge (`d = |n_f - n_g|^2 / 2 = 1 - cos` of
//!   the angle between the unit face normals, `avg(d)` its mean over the part's interior edges;
//!   concave: `n_f . (c_g - c_f) + n_g . (c_f - c_g) > 0` with `c` the centroids) and `k = 1` on a
//!   convex or flat one: a boundary is cheap along a valley and costs its length elsewhere;
//! * **hard faces**: the faces around each stroke's start and each `inside` mark's vertices are
//!   on the start side, those around each stroke's end and each `outside` mark's on the end side
//!   (a face around vertices of both kinds is free);
//! * **the marks' reach and pull** (what keeps a click from cutting out an island, the shrinking
//!   bias of graph cuts with point seeds): a mark whose faces the field puts on the other side
//!   (`s_f >= 0` against an inside mark, `s_f < 0` against an outside one, for any of its faces)
//!   takes over the data term around itself. Its reach is `r = reach * depth`, its depth the
//!   largest distance of its faces from the chosen isoline (Dijkstra between face centroids from
//!   the faces with a neighbour on the other field side). Around it, a crease-aware distance
//!   `dist` (Dijkstra between face centroids whose steps across a concave edge cost
//!   `1 + wall * d / avg(d)` times their length) gives `w_f = dist / r` where it is below 1: the
//!   field's share grows from 0 at the mark to 1 at its reach, and the mark's pull
//!   `M_f(side) = 1` on the side away from the mark (0 on its side) takes the rest. Where several
//!   marks reach a face, the one of smallest `w_f` counts (ties: the first, inside marks before
//!   outside ones). Elsewhere `w_f = 1`.
//!
//! Faces with `|s_f| = 1` and `w_f = 1` that are not hard keep their field side, and hard faces
//! their imposed side: the graph holds only the free faces (the field's doubt plus the marks'
//! reach; an edge to a fixed face is a unary cost of the free one), so it is small.
//! [`boundary::min_cut`](super::boundary::min_cut) solves it exactly. After the cut, start-side
//! faces not connected (across edges, through start-side faces) to a hard start-side face go to
//! the end side: METHOD.md 7's start side, grown from the strokes' starts and the inside marks.
//!
//! The parameters' defaults and every alternative tried are measured in docs/EVALUATION.md
//! ("Side marks").

use super::boundary::{min_cut, BoundaryGraph};
use crate::mesh::{Mesh, RadixHeap, NO_FACE, cross, dot, norm, sub};
use crate::error::{HarmsegError, Result};
use super::marks::CutInput;
use rayon::prelude::*;

/// The snapping cut's parameters (the fields of [`crate::Boundary::Snap`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SnapParams {
    /// Weight of the edge capacities against the data term.
    pub lambda: f64,
    /// Half-width of the field's doubt, in candidate spacings `1 / (N + 1)`.
    pub band: f64,
    /// A contradicting mark clears the data term up to `reach` times its depth.
    pub reach: f64,
    /// How much cheaper a concave edge is to cut.
    pub crease: f64,
    /// How much longer a step across a concave edge is for a mark's reach.
    pub wall: f64,
}

impl Default for SnapParams {
    /// The measured defaults (docs/EVALUATION.md, "Side marks").
    fn default() -> Self {
        SnapParams { lambda: 2.0, band: 3.0, reach: 3.0, crease: 1.0, wall: 4.0 }
    }
}

impl SnapParams {
    pub fn validate(&self) -> Result<()> {
        for (name, x) in [
            ("lambda", self.lambda),
            ("band", self.band),
            ("reach", self.reach),
            ("crease", self.crease),
            ("wall", self.wall),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(HarmsegError::InvalidParameter(format!("snap: {name} must be finite and >= 0, got {x}")));
            }
        }
        if self.band <= 0.0 {
            return Err(HarmsegError::InvalidParameter(format!("snap: band must be > 0, got {}", self.band)));
        }
        Ok(())
    }
}

/// An interior edge between faces `f` and `g`.
#[derive(Debug, Clone, Copy)]
struct FaceEdge {
    f: u32,
    g: u32,
    /// Length over the mean length.
    len: f64,
    /// `d / avg(d)` on a concave edge, 0 on a convex or flat one.
    concave: f64,
    /// Distance between the two face centroids.
    step: f64,
}

/// The face graph with the geometry the cut needs (it depends on the mesh alone, so the
/// Segmenter keeps one per part in its cache).
#[derive(Debug)]
pub(crate) struct FaceGraph {
    /// Face areas over their mean.
    area: Vec<f64>,
    /// Interior edges.
    edges: Vec<FaceEdge>,
    /// CSR of each face's interior edges, as `[face across, index into edges]` by increasing
    /// edge: with the face across at hand, a walk over the faces reads no edge.
    offs: Vec<usize>,
    adj: Vec<[u32; 2]>,
    /// Every face once, in breadth-first order across the interior edges (each component from its
    /// first face). The cut numbers its free faces in this order, so neighbours get near ids and
    /// the max flow's arrays are read close together: at 1.77M faces its time halved against
    /// face order (docs/BENCHMARKS.md).
    order: Vec<u32>,
}

impl FaceGraph {
    pub(crate) fn new(mesh: &Mesh) -> FaceGraph {
        let (v, faces) = (mesh.vertices(), mesh.faces());
        let m = faces.len();
        // Each face's area, centroid and unit normal (`None` for a degenerate face).
        let geometry: Vec<(f64, [f64; 3], Option<[f64; 3]>)> = per_face(m, |f| {
            let t = faces[f];
            let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
            let n = cross(sub(b, a), sub(c, a));
            let len = norm(n);
            let centroid = [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0, (a[2] + b[2] + c[2]) / 3.0];
            (0.5 * len, centroid, (len > 0.0 && len.is_finite()).then(|| [n[0] / len, n[1] / len, n[2] / len]))
        });
        let mut area: Vec<f64> = geometry.iter().map(|g| g.0).collect();
        let mean_area = area.iter().sum::<f64>() / m.max(1) as f64;
        if mean_area > 0.0 {
            area.iter_mut().for_each(|a| *a /= mean_area);
        }
        // The interior edges, first with their raw length and `d` (negated on a convex or flat
        // edge), then scaled by the means, summed in edge order as before.
        let edge_faces = mesh.edge_faces();
        let edge = |e: usize| -> Option<FaceEdge> {
            let [f, g] = edge_faces[e];
            if g == NO_FACE || f == NO_FACE || f == g {
                return None;
            }
            let [a, b] = mesh.edges()[e];
            let (cf, cg) = (geometry[f].1, geometry[g].1);
            let signed_d = match (geometry[f].2, geometry[g].2) {
                (Some(nf), Some(ng)) => {
                    let dn = sub(nf, ng);
                    let d = (0.5 * dot(dn, dn)).clamp(0.0, 2.0);
                    // Concave: each face's neighbour rises above its plane.
                    let rise = dot(nf, sub(cg, cf)) + dot(ng, sub(cf, cg));
                    if rise > 0.0 { d } else { -d }
                }
                _ => -0.0,
            };
            Some(FaceEdge { f: f as u32, g: g as u32, len: norm(sub(v[a], v[b])), concave: signed_d, step: norm(sub(cg, cf)) })
        };
        let mut edges: Vec<FaceEdge> = if m >= PARALLEL_FACES {
            (0..edge_faces.len()).into_par_iter().with_min_len(CHUNK).filter_map(edge).collect()
        } else {
            (0..edge_faces.len()).filter_map(edge).collect()
        };
        drop(geometry);
        let k = edges.len().max(1) as f64;
        let mean_len = edges.iter().map(|e| e.len).sum::<f64>() / k;
        let avg_d = edges.iter().map(|e| e.concave.abs()).sum::<f64>() / k;
        for e in &mut edges {
            e.len = if mean_len > 0.0 { e.len / mean_len } else { 1.0 };
            e.concave = if e.concave > 0.0 && avg_d > 1e-12 { e.concave / avg_d } else { 0.0 };
        }
        let mut offs = vec![0usize; m + 1];
        for e in &edges {
            offs[e.f as usize + 1] += 1;
            offs[e.g as usize + 1] += 1;
        }
        for i in 0..m {
            offs[i + 1] += offs[i];
        }
        let mut fill = offs.clone();
        let mut adj = vec![[0u32; 2]; offs[m]];
        for (i, e) in edges.iter().enumerate() {
            let (f, g) = (e.f as usize, e.g as usize);
            adj[fill[f]] = [e.g, i as u32];
            fill[f] += 1;
            adj[fill[g]] = [e.f, i as u32];
            fill[g] += 1;
        }
        let mut g = FaceGraph { area, edges, offs, adj, order: Vec::new() };
        let mut order = Vec::with_capacity(m);
        let mut seen = vec![false; m];
        for r in 0..m {
            if seen[r] {
                continue;
            }
            seen[r] = true;
            let mut head = order.len();
            order.push(r as u32);
            while head < order.len() {
                let f = order[head] as usize;
                head += 1;
                for &[h, _] in &g.adj[g.offs[f]..g.offs[f + 1]] {
                    if !std::mem::replace(&mut seen[h as usize], true) {
                        order.push(h);
                    }
                }
            }
        }
        g.order = order;
        g
    }

    /// Approximate heap size in bytes.
    pub(crate) fn bytes(&self) -> usize {
        self.area.len() * (8 + 8 + 4) + self.edges.len() * (std::mem::size_of::<FaceEdge>() + 16)
    }

    /// The faces next to `f`, with the interior edge between them.
    fn around(&self, f: usize) -> impl Iterator<Item = (usize, &FaceEdge)> + '_ {
        self.adj[self.offs[f]..self.offs[f + 1]].iter().map(move |&[h, i]| (h as usize, &self.edges[i as usize]))
    }

    /// Multi-source Dijkstra between face centroids; a step across a concave edge is `1 + wall *
    /// d` times longer. Stops past `limit` (`INFINITY` beyond), or once every face of `until`
    /// has its distance (`None`: never).
    fn distances(&self, sources: &[usize], wall: f64, limit: f64, until: Option<&[usize]>) -> Vec<f64> {
        let mut d = vec![f64::INFINITY; self.area.len()];
        let mut wanted = vec![false; if until.is_some() { self.area.len() } else { 0 }];
        let mut left = 0usize;
        for &f in until.unwrap_or(&[]) {
            if !wanted[f] {
                wanted[f] = true;
                left += 1;
            }
        }
        if until.is_some() && left == 0 {
            return d;
        }
        let mut heap = RadixHeap::default();
        for &s in sources {
            d[s] = 0.0;
            heap.push(0.0, s);
        }
        // The radix heap pops in increasing distance: past `limit`, every later entry is too.
        while let Some((dx, x)) = heap.pop() {
            if dx > limit {
                break;
            }
            if dx > d[x] {
                continue;
            }
            if until.is_some() && wanted[x] {
                wanted[x] = false;
                left -= 1;
                if left == 0 {
                    break;
                }
            }
            for (y, e) in self.around(x) {
                let nd = dx + e.step * (1.0 + wall * e.concave);
                if nd < d[y] {
                    d[y] = nd;
                    heap.push(nd, y);
                }
            }
        }
        d
    }
}

/// The snapping cut's labelling problem: the free faces as a [`BoundaryGraph`] (its `faces` are
/// the free faces' ids, the edges to fixed faces folded into their unary costs), and the side of
/// every face that is not free (`side[f]`, `true` = start side; free faces hold their field side).
#[derive(Debug, Clone)]
pub struct SnapGraph {
    pub graph: BoundaryGraph,
    pub side: Vec<bool>,
    /// Faces around a stroke start or an inside mark (where the start side grows from).
    pub seeds: Vec<usize>,
}

/// The start side of the snapping cut on `mesh` (one flag per face): the field `field` cut at
/// `tau`, the field's doubt `half_width` (in field units), the strokes and marks of `input` (ids
/// of `mesh`). See the module doc for the energy: [`snap_graph`] builds it, [`min_cut`] solves it
/// exactly, and the start side is what is connected to a seed.
///
/// # Errors
/// [`HarmsegError::InvalidParameter`] for a field of the wrong length or with a non-finite value,
/// `tau` outside `(0, 1)`, `half_width <= 0` or invalid parameters; [`HarmsegError::InvalidMark`]
/// and [`HarmsegError::InvalidStroke`] for ids out of range.
pub fn snap_cut(mesh: &Mesh, field: &[f64], tau: f64, half_width: f64, input: &CutInput, p: &SnapParams) -> Result<Vec<bool>> {
    snap_cut_on(mesh, None, field, tau, half_width, input, p)
}

/// [`snap_cut`] with the mesh's face graph when it is kept (`None`: built here).
pub(crate) fn snap_cut_on(
    mesh: &Mesh,
    g: Option<&FaceGraph>,
    field: &[f64],
    tau: f64,
    half_width: f64,
    input: &CutInput,
    p: &SnapParams,
) -> Result<Vec<bool>> {
    let SnapGraph { graph, mut side, seeds } = snap_graph_on(mesh, g, field, tau, half_width, input, p)?;
    let (labels, _) = min_cut(&graph);
    for (k, &f) in graph.faces.iter().enumerate() {
        side[f] = labels[k];
    }
    // The start side is what is connected to a stroke start or an inside mark.
    Ok(mesh.flood_faces(seeds.iter().copied(), |f| side[f]))
}

/// The labelling problem of [`snap_cut`] (see the module doc), before it is solved.
pub fn snap_graph(mesh: &Mesh, field: &[f64], tau: f64, half_width: f64, input: &CutInput, p: &SnapParams) -> Result<SnapGraph> {
    let sg = snap_graph_on(mesh, None, field, tau, half_width, input, p)?;
    Ok(SnapGraph { graph: in_face_order(sg.graph), ..sg })
}

fn snap_graph_on(
    mesh: &Mesh,
    g: Option<&FaceGraph>,
    field: &[f64],
    tau: f64,
    half_width: f64,
    input: &CutInput,
    p: &SnapParams,
) -> Result<SnapGraph> {
    p.validate()?;
    let (n, m) = (mesh.n_vertices(), mesh.n_faces());
    if field.len() != n {
        return Err(HarmsegError::InvalidParameter(format!("snap: the field has {} values for {n} vertices", field.len())));
    }
    if let Some(i) = field.iter().position(|x| !x.is_finite()) {
        return Err(HarmsegError::InvalidParameter(format!("snap: the field at vertex {i} is not finite")));
    }
    if !(tau > 0.0 && tau < 1.0) || !(half_width > 0.0 && half_width.is_finite()) {
        return Err(HarmsegError::InvalidParameter(format!(
            "snap: tau must be in (0, 1) and the half-width > 0, got {tau} and {half_width}"
        )));
    }
    super::marks::validate_marks(mesh, input)?;
    for st in &input.strokes {
        if let Some(&v) = st.iter().find(|&&v| v >= n) {
            return Err(HarmsegError::InvalidStroke(format!("vertex {v} is out of range (the mesh has {n} vertices)")));
        }
    }
    let faces = mesh.faces();
    let built;
    let g = match g {
        Some(g) if g.area.len() == faces.len() => g,
        _ => {
            built = FaceGraph::new(mesh);
            &built
        }
    };
    let s: Vec<f64> = per_face(m, |f| {
        let t = faces[f];
        (((field[t[0]] + field[t[1]] + field[t[2]]) / 3.0 - tau) / half_width).clamp(-1.0, 1.0)
    });

    // Hard sides: 1 start, 2 end, 3 both (then neither is imposed).
    let mut vmark = vec![0u8; n];
    for st in &input.strokes {
        if let (Some(&a), Some(&b)) = (st.first(), st.last()) {
            vmark[a] |= 1;
            vmark[b] |= 2;
        }
    }
    for mk in &input.inside {
        mk.iter().for_each(|&v| vmark[v] |= 1);
    }
    for mk in &input.outside {
        mk.iter().for_each(|&v| vmark[v] |= 2);
    }
    let fmark: Vec<u8> = per_face(m, |f| {
        let t = faces[f];
        vmark[t[0]] | vmark[t[1]] | vmark[t[2]]
    });
    let hard = |f: usize| -> Option<bool> {
        match fmark[f] {
            1 => Some(true),
            2 => Some(false),
            _ => None,
        }
    };

    // The marks' reach: each mark the field puts on the other side takes over the data term
    // around it; `w[f]` is the field's share, `pull[f]` the side of the nearest such mark.
    // Without marks, `w` stays empty: 1 everywhere.
    let mut w = Vec::new();
    let mut pull = Vec::new();
    let marks: Vec<(bool, &Vec<usize>)> =
        input.inside.iter().map(|x| (true, x)).chain(input.outside.iter().map(|x| (false, x))).collect();
    if !marks.is_empty() {
        w = vec![1.0f64; m];
        pull = vec![false; m];
        // Each mark's faces, and whether the field puts any of them on the other side.
        let marked: Vec<(bool, Vec<usize>)> = marks
            .into_iter()
            .map(|(inside, mk)| {
                let mut src: Vec<usize> = mk.iter().flat_map(|&v| mesh.vertex_faces(v)).collect();
                src.sort_unstable();
                src.dedup();
                (inside, src)
            })
            .filter(|(inside, src)| src.iter().any(|&f| (s[f] >= 0.0) != *inside))
            .collect();
        let wanted: Vec<usize> = marked.iter().flat_map(|(_, src)| src.iter().copied()).collect();
        let level: Vec<usize> = (0..m).filter(|&f| g.around(f).any(|(h, _)| (s[h] >= 0.0) != (s[f] >= 0.0))).collect();
        let depth = g.distances(&level, 0.0, f64::INFINITY, Some(&wanted));
        for (inside, src) in &marked {
            let deepest = src.iter().map(|&f| depth[f]).filter(|d| d.is_finite()).fold(0.0, f64::max);
            let r = p.reach * deepest;
            if r <= 0.0 {
                continue;
            }
            let dz = g.distances(src, p.wall, r, None);
            for f in 0..m {
                let x = dz[f] / r;
                if x < w[f] {
                    w[f] = x;
                    pull[f] = *inside;
                }
            }
        }
    }

    // The free faces and the graph on them; the rest keep a side (free faces their field side).
    let share = |f: usize| if w.is_empty() { 1.0 } else { w[f] };
    let side: Vec<bool> = per_face(m, |f| hard(f).unwrap_or(s[f] >= 0.0));
    let free: Vec<bool> = per_face(m, |f| hard(f).is_none() && (share(f) < 1.0 || s[f].abs() < 1.0));
    // Nodes in the face graph's breadth-first order (`FaceGraph::order`).
    let mut node = vec![u32::MAX; m];
    let mut ids = Vec::new();
    for &f in &g.order {
        if free[f as usize] {
            node[f as usize] = ids.len() as u32;
            ids.push(f as usize);
        }
    }
    // Each node's costs and its pairs to later nodes, so the pairs come sorted by their first
    // node; a fixed neighbour's term is folded in the face's edge order, as a pass over the
    // edges would add it.
    let costs_of = |k0: usize, chunk: &[usize]| {
        let (mut start, mut end, mut pairs) = (Vec::with_capacity(chunk.len()), Vec::with_capacity(chunk.len()), Vec::new());
        for (k, &f) in (k0..).zip(chunk) {
            let mark_cost = |side: bool| if !pull.is_empty() && pull[f] != side { 1.0 - w[f] } else { 0.0 };
            let (mut cs, mut ce) =
                (g.area[f] * (share(f) * (-s[f]).max(0.0) + mark_cost(true)), g.area[f] * (share(f) * s[f].max(0.0) + mark_cost(false)));
            for (h, e) in g.around(f) {
                let c = p.lambda * e.len / (1.0 + p.crease * e.concave);
                match node[h] {
                    u32::MAX if side[h] => ce += c,
                    u32::MAX => cs += c,
                    l if l as usize > k => pairs.push((k, l as usize, c)),
                    _ => {}
                }
            }
            start.push(cs);
            end.push(ce);
        }
        (start, end, pairs)
    };
    let (cost_start, cost_end, pairs) = if m >= PARALLEL_FACES {
        let parts: Vec<_> = ids.par_chunks(CHUNK).enumerate().map(|(c, chunk)| costs_of(c * CHUNK, chunk)).collect();
        let (mut cs, mut ce, mut pairs) = (Vec::with_capacity(ids.len()), Vec::with_capacity(ids.len()), Vec::new());
        pairs.reserve(parts.iter().map(|p| p.2.len()).sum());
        for (a, b, c) in parts {
            cs.extend(a);
            ce.extend(b);
            pairs.extend(c);
        }
        (cs, ce, pairs)
    } else {
        costs_of(0, &ids)
    };
    let seeds = (0..m).filter(|&f| fmark[f] == 1).collect();
    Ok(SnapGraph { graph: BoundaryGraph { faces: ids, cost_start, cost_end, pairs }, side, seeds })
}

/// From this many faces the snapping cut's passes over the faces run on rayon's threads, in
/// chunks of [`CHUNK`].
const PARALLEL_FACES: usize = 100_000;
const CHUNK: usize = 16_384;

/// `f(0..m)` collected, on rayon's threads from [`PARALLEL_FACES`].
fn per_face<T: Send>(m: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    if m >= PARALLEL_FACES {
        (0..m).into_par_iter().with_min_len(CHUNK).map(f).collect()
    } else {
        (0..m).map(f).collect()
    }
}

/// `g` with its nodes in increasing face order and its pairs sorted, the form [`snap_graph`]
/// documents (the cut itself takes the face graph's order: the same minimum up to rounding near
/// ties, found faster; docs/EVALUATION.md, "Rechecked after issue 18's seventh stop").
fn in_face_order(g: BoundaryGraph) -> BoundaryGraph {
    let mut by_face: Vec<usize> = (0..g.faces.len()).collect();
    by_face.sort_unstable_by_key(|&k| g.faces[k]);
    let mut new = vec![0usize; by_face.len()];
    for (i, &k) in by_face.iter().enumerate() {
        new[k] = i;
    }
    let mut pairs: Vec<(usize, usize, f64)> =
        g.pairs.iter().map(|&(k, l, c)| (new[k].min(new[l]), new[k].max(new[l]), c)).collect();
    pairs.sort_unstable_by_key(|q| (q.0, q.1));
    BoundaryGraph {
        faces: by_face.iter().map(|&k| g.faces[k]).collect(),
        cost_start: by_face.iter().map(|&k| g.cost_start[k]).collect(),
        cost_end: by_face.iter().map(|&k| g.cost_end[k]).collect(),
        pairs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{midpoint_subdivide, tube};

    /// A necked tube of 128,000 faces (so the passes run on threads), midpoint-subdivided so its
    /// face order jumps between the four children of each face, and a wavy field along it.
    fn case() -> (Mesh, Vec<f64>, CutInput) {
        let m = midpoint_subdivide(&midpoint_subdivide(&tube(40, 100, 4.0, false, |z| 1.0 - 0.3 * (-(z - 2.0) * (z - 2.0) / 0.2).exp())));
        let u: Vec<f64> = m.vertices().iter().map(|p| (p[2] / 4.0 + 0.04 * (5.0 * p[0]).sin() * (3.0 * p[1]).cos()).clamp(0.0, 1.0)).collect();
        let input = CutInput::new(vec![vec![0, 100 * 40 + 7]]);
        (m, u, input)
    }

    /// The costs and pairs of the snapping cut's graph by a plain pass over the edges in edge
    /// order (no marks): an oracle for the chunked, renumbered construction.
    fn by_edges(m: &Mesh, g: &FaceGraph, u: &[f64], tau: f64, h: f64, input: &CutInput, p: &SnapParams) -> BoundaryGraph {
        let faces = m.faces();
        let s: Vec<f64> = faces.iter().map(|t| (((u[t[0]] + u[t[1]] + u[t[2]]) / 3.0 - tau) / h).clamp(-1.0, 1.0)).collect();
        let (a, b) = (input.strokes[0][0], *input.strokes[0].last().unwrap());
        let hard = |f: usize| {
            let (x, y) = (faces[f].contains(&a), faces[f].contains(&b));
            if x != y { Some(x) } else { None }
        };
        let free: Vec<bool> = (0..faces.len()).map(|f| hard(f).is_none() && s[f].abs() < 1.0).collect();
        let ids: Vec<usize> = (0..faces.len()).filter(|&f| free[f]).collect();
        let mut node = vec![usize::MAX; faces.len()];
        ids.iter().enumerate().for_each(|(k, &f)| node[f] = k);
        let mut cs: Vec<f64> = ids.iter().map(|&f| g.area[f] * (-s[f]).max(0.0)).collect();
        let mut ce: Vec<f64> = ids.iter().map(|&f| g.area[f] * s[f].max(0.0)).collect();
        let mut pairs = Vec::new();
        for e in &g.edges {
            let (f, h) = (e.f as usize, e.g as usize);
            let c = p.lambda * e.len / (1.0 + p.crease * e.concave);
            match (free[f], free[h]) {
                (true, true) => pairs.push((node[f].min(node[h]), node[f].max(node[h]), c)),
                (true, false) | (false, true) => {
                    let (k, other) = if free[f] { (node[f], h) } else { (node[h], f) };
                    if hard(other).unwrap_or(s[other] >= 0.0) { ce[k] += c } else { cs[k] += c }
                }
                _ => {}
            }
        }
        pairs.sort_unstable_by_key(|q| (q.0, q.1));
        BoundaryGraph { faces: ids, cost_start: cs, cost_end: ce, pairs }
    }

    #[test]
    fn the_graph_in_the_face_graphs_order_is_the_edge_passes_graph_and_cuts_the_same() {
        let (m, u, input) = case();
        assert!(m.n_faces() >= PARALLEL_FACES, "{} faces: the threaded passes would not run", m.n_faces());
        let g = FaceGraph::new(&m);
        let (tau, h, p) = (0.47, 3.0 / 16.0, SnapParams::default());
        let internal = snap_graph_on(&m, Some(&g), &u, tau, h, &input, &p).unwrap();
        let k = internal.graph.faces.len();
        assert!(k > 20_000, "{k} free faces");
        assert!(internal.graph.faces.windows(2).any(|w| w[0] > w[1]), "the nodes are in face order: nothing was renumbered");
        // The pairs come sorted by their first node.
        assert!(internal.graph.pairs.windows(2).all(|w| w[0].0 <= w[1].0));
        let canon = in_face_order(internal.graph.clone());
        let want = by_edges(&m, &g, &u, tau, h, &input, &p);
        assert!(canon.faces == want.faces, "the free faces differ");
        // Bit for bit: each folded cost sums the same terms in the same order.
        let differ = |a: &[f64], b: &[f64]| a.iter().zip(b).filter(|(x, y)| x != y).count();
        assert_eq!(differ(&canon.cost_start, &want.cost_start), 0, "start costs differ");
        assert_eq!(differ(&canon.cost_end, &want.cost_end), 0, "end costs differ");
        assert_eq!(canon.pairs.len(), want.pairs.len());
        assert_eq!(canon.pairs.iter().zip(&want.pairs).filter(|(x, y)| x != y).count(), 0, "pairs differ");
        // The same minimum cut, face for face.
        let (a, ea) = min_cut(&internal.graph);
        let (b, eb) = min_cut(&canon);
        let mut start = vec![None; m.n_faces()];
        internal.graph.faces.iter().zip(&a).for_each(|(&f, &x)| start[f] = Some(x));
        assert!(canon.faces.iter().zip(&b).all(|(&f, &x)| start[f] == Some(x)));
        assert!((ea - eb).abs() <= 1e-9 * ea.abs(), "{ea} against {eb}");
        assert!(a.iter().any(|&x| x) && a.iter().any(|&x| !x), "the cut is trivial");
    }

    #[test]
    fn the_breadth_first_order_holds_every_face_once() {
        let (m, _, _) = case();
        let g = FaceGraph::new(&m);
        let mut seen = vec![false; m.n_faces()];
        for &f in &g.order {
            assert!(!std::mem::replace(&mut seen[f as usize], true), "face {f} twice");
        }
        assert!(seen.iter().all(|&x| x));
    }
}
