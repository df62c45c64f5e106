//! Boundary optimization by a minimum cut: METHOD.md section 8.2 (the paper's sec. 3.3, eq. 8-11).
//!
//! On a band of faces around the chosen isoline (usually the refined band of METHOD 8.1), every band
//! face gets a side, start or end, minimizing
//!
//! ```text
//! E = sum_f E1(f, side_f) + lambda * sum_{f~g, side_f != side_g} E2(f, g)
//! ```
//!
//! * data term (eq. 8): the field is remapped so that `tau* -> 0.5` ([`remap`]):
//!   `u~ = 0.5 u / tau` below `tau`, `u~ = 0.5 + 0.5 (u - tau) / (1 - tau)` at and above `tau`;
//!   `u~_f` is the mean of the remapped values of the face's three vertices (remap, then average);
//!   `E1(f, start) = 1 - u~_f`, `E1(f, end) = u~_f`;
//! * smoothness (eq. 9-11, [`smoothness`]) on each edge shared by two faces of different sides:
//!   `E2 = eta E_ang + (1 - eta) E_edge`, `d_ang = 1 - cos(theta)` with `theta` the angle between the
//!   two unit face normals, `E_ang = 1 / (1 + d_ang / avg(d_ang))`, `E_edge = len / (len + avg(len))`;
//!   the averages are over the band's interior edges (both faces in the band).
//!
//! Faces outside the band keep their side (`start_side`); an edge between a band face and an outside
//! face gets the same `E2` (same averages) and, since one side of it is fixed, it is a unary cost of
//! the band face: it is folded into [`BoundaryGraph::cost_start`] / [`BoundaryGraph::cost_end`].
//!
//! # Choices METHOD.md leaves open
//! * Field values are clamped to `[0, 1]` before the remap (a harmonic field is in `[0, 1]` up to
//!   round-off), so every `E1` is in `[0, 1]`; a non-finite value is an error. `tau` must be in the
//!   open interval `(0, 1)` (both remap branches divide by `tau` or `1 - tau`); `u == tau` takes the
//!   upper branch and maps to exactly 0.5.
//! * `d_ang` is computed as `|n_f - n_g|^2 / 2` (equal to `1 - cos(theta)` for unit normals, without
//!   the cancellation of `1 - cos` at small angles), clamped to `[0, 2]`. A face whose normal cannot be
//!   normalized (zero or non-finite cross product) counts as coplanar with its neighbours:
//!   `d_ang = 0` on its edges. No NaN can arise.
//! * A flat band: when `avg(d_ang) <= 1e-12` (every interior edge is flat up to round-off) the angle
//!   term carries no information and `E_ang = 1` on every edge (the limit of `E_ang` as every `d_ang`
//!   goes to 0 with its average).
//! * A band without interior edges (isolated faces): the averages are taken over the edges between
//!   band faces and outside faces instead; a band face with no neighbour at all has no `E2` term.
//! * Ties: among all minimum cuts, [`min_cut`] returns the one with the largest start side (a face
//!   whose two sides cost the same goes to the start side, as METHOD 7's `>= tau*` does).
//!
//! # Max flow
//! [`min_cut`] solves the s-t minimum cut exactly by [`crate::cut::maxflow`] (Boykov-Kolmogorov by
//! default, Dinic through [`min_cut_by`]; the module doc says why no crate fitted).
//!
//! Floating point: a residual capacity `<= eps` counts as saturated, with
//! `eps = 1e-13 * (largest capacity)`; a bottleneck arc gets exactly 0 (`r - r`). The labelling
//! comes from the residual graph (faces that cannot reach the sink are on the start side) and its
//! energy is recomputed by [`energy`], so the returned pair is always consistent; it is optimal up to
//! `eps` per cut arc.

use crate::error::{HarmsegError, Result};
use crate::mesh::{cross, dot, sub, Mesh, NO_FACE};
pub use super::maxflow::MaxFlow;
use super::maxflow::sink_side;
use std::io::Write;
use std::path::Path;

/// The labelling problem on a band of faces: unary costs and pairwise weights (METHOD.md 8.2).
///
/// A labelling is a `Vec<bool>` over the nodes, `true` = start side. Its energy ([`energy`]) is
/// `sum_k (start[k] ? cost_start[k] : cost_end[k]) + sum over pairs (k, l, w) with start[k] !=
/// start[l] of w`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoundaryGraph {
    /// Band faces (ids into the mesh), in increasing order; node k of the graph is `faces[k]`.
    pub faces: Vec<usize>,
    /// Cost of putting node k on the start side: `E1(f, start) = 1 - u~_f`, plus the folded
    /// `lambda * E2` of every edge to an outside neighbour that is on the end side.
    pub cost_start: Vec<f64>,
    /// Cost of putting node k on the end side: `E1(f, end) = u~_f`, plus the folded `lambda * E2`
    /// of every edge to an outside neighbour that is on the start side.
    pub cost_end: Vec<f64>,
    /// Pairwise terms `lambda * E2` between band faces sharing an edge: `(k, l, weight)`, `k < l`,
    /// sorted by `(k, l)`. Paid when k and l get different sides.
    ///
    /// Pairwise terms between a band face and a fixed (non-band) neighbour are not listed here: they
    /// act as unary costs (if the neighbour is on the start side, putting k on the end side costs
    /// the weight, and the other way round), so they are folded into `cost_start` / `cost_end`.
    pub pairs: Vec<(usize, usize, f64)>,
}

/// The remapped field of METHOD.md 8.2 (eq. 8): `tau -> 0.5`. `u` is clamped to `[0, 1]` first;
/// `0.5 u / tau` below `tau`, `0.5 + 0.5 (u - tau) / (1 - tau)` at and above. Expects `0 < tau < 1`
/// (checked by [`boundary_graph`]).
pub fn remap(u: f64, tau: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    if u < tau {
        0.5 * u / tau
    } else {
        (0.5 + 0.5 * (u - tau) / (1.0 - tau)).min(1.0)
    }
}

/// `E2` of one edge (METHOD.md 8.2, eq. 9-11): `eta E_ang + (1 - eta) E_edge` with
/// `E_ang = 1 / (1 + d_ang / avg_d_ang)` (`1` when `avg_d_ang <= 1e-12`: a flat band) and
/// `E_edge = len / (len + avg_len)` (`1` if both are 0). In `(0, 1]` for `d_ang` in `[0, 2]`,
/// `len > 0`, `eta` in `[0, 1]`.
pub fn smoothness(d_ang: f64, len: f64, avg_d_ang: f64, avg_len: f64, eta: f64) -> f64 {
    let e_ang = if avg_d_ang > FLAT_D_ANG { 1.0 / (1.0 + d_ang / avg_d_ang) } else { 1.0 };
    let denom = len + avg_len;
    let e_edge = if denom > 0.0 { len / denom } else { 1.0 };
    eta * e_ang + (1.0 - eta) * e_edge
}

/// Below this `avg(d_ang)` the band is flat (up to round-off) and `E_ang = 1`.
const FLAT_D_ANG: f64 = 1e-12;

/// `v / max|v_i|` and `max|v_i|` (guards the products below against overflow and underflow).
fn scaled(v: [f64; 3]) -> ([f64; 3], f64) {
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    if m > 0.0 && m.is_finite() {
        ([v[0] / m, v[1] / m, v[2] / m], m)
    } else {
        ([0.0; 3], 0.0)
    }
}

/// Euclidean length without overflow; 0 for a non-finite vector.
fn length(v: [f64; 3]) -> f64 {
    let (d, m) = scaled(v);
    (m * dot(d, d).sqrt()).min(f64::MAX)
}

/// Unit normal of a face, `None` when it cannot be normalized (zero or non-finite cross product).
fn unit_normal(mesh: &Mesh, f: usize) -> Option<[f64; 3]> {
    let v = mesh.vertices();
    let [a, b, c] = mesh.faces()[f];
    let (e1, _) = scaled(sub(v[b], v[a]));
    let (e2, _) = scaled(sub(v[c], v[a]));
    let (n, m) = scaled(cross(e1, e2));
    let len = dot(n, n).sqrt();
    (m > 0.0 && len > 0.0 && len.is_finite()).then(|| [n[0] / len, n[1] / len, n[2] / len])
}

/// `d_ang = 1 - cos(theta) = |n_f - n_g|^2 / 2` for unit normals, in `[0, 2]`; 0 if a normal is
/// undefined.
fn d_ang(nf: Option<[f64; 3]>, ng: Option<[f64; 3]>) -> f64 {
    match (nf, ng) {
        (Some(a), Some(b)) => {
            let d = sub(a, b);
            (0.5 * dot(d, d)).clamp(0.0, 2.0)
        }
        _ => 0.0,
    }
}

fn invalid(msg: String) -> HarmsegError {
    HarmsegError::InvalidParameter(msg)
}

/// Checks the parameters shared by [`boundary_graph`] and [`optimize_boundary`].
fn validate(mesh: &Mesh, u: &[f64], tau: f64, band: &[bool], start_side: &[bool], eta: f64, lambda: f64) -> Result<()> {
    if u.len() != mesh.n_vertices() {
        return Err(invalid(format!(
            "boundary optimization: the field has {} values but the mesh has {} vertices",
            u.len(),
            mesh.n_vertices()
        )));
    }
    if let Some(i) = u.iter().position(|x| !x.is_finite()) {
        return Err(invalid(format!("boundary optimization: the field value at vertex {i} is not finite ({})", u[i])));
    }
    if band.len() != mesh.n_faces() {
        return Err(invalid(format!(
            "boundary optimization: the band mask has {} entries but the mesh has {} faces",
            band.len(),
            mesh.n_faces()
        )));
    }
    if start_side.len() != mesh.n_faces() {
        return Err(invalid(format!(
            "boundary optimization: the start-side mask has {} entries but the mesh has {} faces",
            start_side.len(),
            mesh.n_faces()
        )));
    }
    if !(tau > 0.0 && tau < 1.0) {
        return Err(invalid(format!("boundary optimization: tau must be in (0, 1), got {tau}")));
    }
    if !(0.0..=1.0).contains(&eta) {
        return Err(invalid(format!("boundary optimization: eta must be in [0, 1], got {eta}")));
    }
    if !(lambda >= 0.0 && lambda.is_finite()) {
        return Err(invalid(format!("boundary optimization: lambda must be finite and >= 0, got {lambda}")));
    }
    Ok(())
}

/// Builds the labelling problem of METHOD.md 8.2 on the band faces (`band[f]`), with the field `u`
/// (one value per vertex), the chosen isoline value `tau`, the current sides `start_side` (one per
/// face; only the outside faces' values are used), `eta` (angle vs edge balance, 0.5 in the paper)
/// and `lambda` (smoothness weight, 1 by default). See the module doc for the formulas and choices.
///
/// # Errors
/// [`HarmsegError::InvalidParameter`]: `u` not one finite value per vertex, `band` or `start_side`
/// not one entry per face, `tau` not in `(0, 1)`, `eta` not in `[0, 1]`, `lambda` negative or not
/// finite.
pub fn boundary_graph(
    mesh: &Mesh,
    u: &[f64],
    tau: f64,
    band: &[bool],
    start_side: &[bool],
    eta: f64,
    lambda: f64,
) -> Result<BoundaryGraph> {
    validate(mesh, u, tau, band, start_side, eta, lambda)?;
    let faces: Vec<usize> = (0..mesh.n_faces()).filter(|&f| band[f]).collect();
    let mut node = vec![usize::MAX; mesh.n_faces()];
    for (k, &f) in faces.iter().enumerate() {
        node[f] = k;
    }
    // E1 (eq. 8).
    let ut: Vec<f64> = u.iter().map(|&x| remap(x, tau)).collect();
    let mut cost_start = Vec::with_capacity(faces.len());
    let mut cost_end = Vec::with_capacity(faces.len());
    for &f in &faces {
        let [a, b, c] = mesh.faces()[f];
        let m = ((ut[a] + ut[b] + ut[c]) / 3.0).clamp(0.0, 1.0);
        cost_start.push(1.0 - m);
        cost_end.push(m);
    }

    // The two-face edges touching the band, seen from their band face k.
    struct Side {
        k: usize,
        other: usize,
        interior: bool,
        d_ang: f64,
        len: f64,
    }
    let verts = mesh.vertices();
    let mut normal: Vec<Option<Option<[f64; 3]>>> = vec![None; mesh.n_faces()];
    let mut normal_of = |f: usize| *normal[f].get_or_insert_with(|| unit_normal(mesh, f));
    let mut sides = Vec::new();
    for (e, &[fa, fb]) in mesh.edge_faces().iter().enumerate() {
        if fb == NO_FACE {
            continue;
        }
        let (ia, ib) = (band[fa], band[fb]);
        if !ia && !ib {
            continue;
        }
        let (k, other) = if ia { (node[fa], fb) } else { (node[fb], fa) };
        let [va, vb] = mesh.edges()[e];
        let len = length(sub(verts[va], verts[vb]));
        sides.push(Side { k, other, interior: ia && ib, d_ang: d_ang(normal_of(fa), normal_of(fb)), len });
    }
    // Averages over the interior edges (fallback: every band edge with two faces).
    let n_interior = sides.iter().filter(|s| s.interior).count();
    let in_avg = |s: &Side| n_interior == 0 || s.interior;
    let mean = |x: fn(&Side) -> f64| {
        let (mut sum, mut run, mut n) = (0.0, 0.0, 0.0);
        for s in sides.iter().filter(|s| in_avg(s)) {
            n += 1.0;
            sum += x(s);
            run += (x(s) - run) / n; // used only if the plain sum overflows (huge coordinates)
        }
        if n == 0.0 {
            0.0
        } else if sum.is_finite() {
            sum / n
        } else {
            run
        }
    };
    let (avg_d, avg_len) = (mean(|s| s.d_ang), mean(|s| s.len));

    let mut pairs = Vec::with_capacity(n_interior);
    for s in &sides {
        let w = lambda * smoothness(s.d_ang, s.len, avg_d, avg_len, eta);
        if s.interior {
            let l = node[s.other];
            pairs.push((s.k.min(l), s.k.max(l), w));
        } else if start_side[s.other] {
            cost_end[s.k] += w;
        } else {
            cost_start[s.k] += w;
        }
    }
    pairs.sort_unstable_by_key(|p| (p.0, p.1));
    Ok(BoundaryGraph { faces, cost_start, cost_end, pairs })
}

/// Sanitized unary cost: NaN counts as 0, infinities are clamped to +-1e150.
fn cost(c: &[f64], k: usize) -> f64 {
    let x = c.get(k).copied().unwrap_or(0.0);
    if x.is_nan() {
        0.0
    } else {
        x.clamp(-1e150, 1e150)
    }
}

/// The pairs [`energy`] and [`min_cut`] use: indices in range, `k != l`, weight finite and `> 0`
/// (a negative weight is not representable by a cut; [`boundary_graph`] never makes one).
fn valid_pairs(g: &BoundaryGraph) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
    let n = g.faces.len();
    g.pairs
        .iter()
        .copied()
        .filter(move |&(k, l, w)| k < n && l < n && k != l && w.is_finite() && w > 0.0)
        .map(|(k, l, w)| (k, l, w.min(1e150)))
}

/// Total energy of a labelling of the band nodes (`start[k]`: node k on the start side):
/// `sum E1 + sum of pair weights over the pairs with different sides` (the edges to outside faces are
/// included through the folded unary costs).
///
/// Returns `f64::INFINITY` if `start` does not have one entry per node. Graphs not built by
/// [`boundary_graph`] are read as [`min_cut`] reads them: a missing or NaN cost counts as 0, pairs
/// with an index out of range, `k == l`, or a weight not finite and > 0 are ignored.
pub fn energy(g: &BoundaryGraph, start: &[bool]) -> f64 {
    if start.len() != g.faces.len() {
        return f64::INFINITY;
    }
    let mut e = 0.0;
    for (k, &s) in start.iter().enumerate() {
        e += if s { cost(&g.cost_start, k) } else { cost(&g.cost_end, k) };
    }
    for (k, l, w) in valid_pairs(g) {
        if start[k] != start[l] {
            e += w;
        }
    }
    e
}

/// The exact minimizer of [`energy`] by an s-t minimum cut ([`crate::cut::maxflow`], by
/// Boykov-Kolmogorov). Returns the labels of the band nodes (`true` = start side) and their energy.
///
/// The graph: source = start side, sink = end side; with `m_k = min(cost_start[k], cost_end[k])`,
/// arc `s -> k` of capacity `cost_end[k] - m_k` (cut when k is on the end side), arc `k -> t` of
/// capacity `cost_start[k] - m_k` (cut when k is on the start side), and for each pair `(k, l, w)`
/// arcs `k -> l` and `l -> k` of capacity `w`. Minimum energy = max flow + `sum_k m_k`.
pub fn min_cut(g: &BoundaryGraph) -> (Vec<bool>, f64) {
    min_cut_by(g, MaxFlow::default())
}

/// [`min_cut`] by the given max-flow algorithm (both give the same labels: the nodes that cannot
/// reach the sink in the residual graph).
pub fn min_cut_by(g: &BoundaryGraph, algo: MaxFlow) -> (Vec<bool>, f64) {
    let n = g.faces.len();
    let terminal: Vec<f64> = (0..n).map(|k| cost(&g.cost_end, k) - cost(&g.cost_start, k)).collect();
    let pairs: Vec<(usize, usize, f64)> = valid_pairs(g).collect();
    let labels: Vec<bool> = sink_side(&terminal, &pairs, algo).into_iter().map(|t| !t).collect();
    let e = energy(g, &labels);
    (labels, e)
}

/// The whole step of METHOD.md 8.2: builds the graph ([`boundary_graph`]), solves it ([`min_cut`]),
/// and returns the new start side of every face of the mesh (faces outside the band keep
/// `start_side`).
///
/// # Errors
/// As [`boundary_graph`].
pub fn optimize_boundary(
    mesh: &Mesh,
    u: &[f64],
    tau: f64,
    band: &[bool],
    start_side: &[bool],
    eta: f64,
    lambda: f64,
) -> Result<Vec<bool>> {
    let g = boundary_graph(mesh, u, tau, band, start_side, eta, lambda)?;
    let (labels, _) = min_cut(&g);
    let mut out = start_side.to_vec();
    for (k, &f) in g.faces.iter().enumerate() {
        out[f] = labels[k];
    }
    Ok(out)
}

/// Writes the graph as text (atomically), for comparison with another max-flow implementation.
///
/// Format (whitespace-separated, `#` lines are comments, floats in Rust's shortest round-trip
/// exponent form, e.g. `5.25e-1`):
///
/// ```text
/// # harmseg boundary graph, format 1
/// N M                          (number of nodes, number of pairs)
/// face cost_start cost_end     (N lines, node k = line k, face = mesh face id)
/// k l weight                   (M lines, 0 <= k < l < N)
/// ```
///
/// The minimum energy is the s-t max flow of: source = start side, sink = end side, arc `s -> k` of
/// capacity `cost_end[k]`, arc `k -> t` of capacity `cost_start[k]`, arcs `k -> l` and `l -> k` of
/// capacity `weight` (see [`min_cut`] for the equivalent reduced form).
///
/// # Errors
/// [`HarmsegError::Io`] naming `path`.
pub fn write_graph(path: impl AsRef<Path>, g: &BoundaryGraph) -> Result<()> {
    crate::io::write_atomic(path.as_ref(), |w: &mut dyn Write| {
        writeln!(w, "# harmseg boundary graph, format 1")?;
        writeln!(w, "# N M / N lines: face cost_start cost_end / M lines: k l weight")?;
        writeln!(w, "{} {}", g.faces.len(), g.pairs.len())?;
        for (k, &f) in g.faces.iter().enumerate() {
            writeln!(w, "{} {:e} {:e}", f, cost(&g.cost_start, k), cost(&g.cost_end, k))?;
        }
        for &(k, l, wt) in &g.pairs {
            writeln!(w, "{k} {l} {wt:e}")?;
        }
        Ok(())
    })
}

