//! A coarse proxy of a part for previews (issue 18): the field of METHOD.md 4 solved on a mesh of
//! about `target` vertices, then prolonged to the part's own vertices, where the cut's candidates
//! (METHOD.md 5-7) are computed as usual.
//!
//! The proxy is a surface clustering and its dual triangulation (as in ACVD):
//! 1. seeds: one vertex per occupied cell of a uniform grid whose cell holds about one seed's share
//!    of the surface area (the vertex nearest the cell's centre), plus one per component without one;
//! 2. cells: every vertex joins the seed nearest along mesh edges (multi-source Dijkstra), so a
//!    cell is connected on the surface and never bridges a gap between two sheets;
//! 3. triangles: each face whose three vertices lie in three different cells gives the triangle of
//!    those cells' seeds; duplicates, zero-area triangles and any that would make an edge with three
//!    faces are dropped; a seed left with no triangle gives its vertices to a neighbouring cell.
//!
//! [`Proxy::map`] sends every vertex to its cell's proxy vertex (the constraints go through it);
//! the field is prolonged by inverse-distance weights of the three nearest proxy vertices among the
//! cell's and its proxy neighbours'.

use super::constraints::Constraint;
use super::formulation::Formulation;
use super::route::SolveMethod;
use super::solver::FieldSolver;
use super::weights::WeightKind;
use crate::error::{HarmsegError, Result};
use crate::mesh::{cross, dot, norm, sub, Mesh, MinItem};
use crate::progress::Progress;
use std::collections::{BinaryHeap, HashMap};

/// A part's coarse mesh, the map of its vertices to the proxy and the prolongation (see the
/// module's doc).
pub struct Proxy {
    mesh: Mesh,
    /// Part vertex -> proxy vertex.
    map: Vec<u32>,
    /// Part vertex -> three proxy vertices and weights summing to 1.
    prolong: Vec<[(u32, f32); 3]>,
}

const UNSET: u32 = u32::MAX;

/// Parts with at least this many vertices get a proxy for previews (below it the exact
/// proposal is fast enough: docs/BENCHMARKS.md, "Previews").
pub const PREVIEW_FROM: usize = 100_000;
/// The proxy's size in vertices.
pub const PROXY_VERTICES: usize = 20_000;

impl Proxy {
    /// The proxy of `mesh` with about `target` vertices (at least 4).
    ///
    /// # Errors
    /// [`HarmsegError::Failed`] when the clustering gives no valid coarse mesh (too few
    /// triangles, or a proxy in more pieces than the part: it could not carry the field).
    pub fn build(mesh: &Mesh, target: usize) -> Result<Proxy> {
        let target = target.max(4);
        let vs = mesh.vertices();
        let n = vs.len();
        // 1. Seeds on a grid.
        let area: f64 = mesh
            .faces()
            .iter()
            .map(|t| {
                let (a, b) = (sub(vs[t[1]], vs[t[0]]), sub(vs[t[2]], vs[t[0]]));
                0.5 * norm(cross(a, b))
            })
            .sum();
        let h = (area / target as f64).sqrt().max(f64::MIN_POSITIVE);
        let mut lo = [f64::INFINITY; 3];
        for v in vs {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
            }
        }
        let mut best: HashMap<[i64; 3], (f64, usize)> = HashMap::with_capacity(2 * target);
        for (i, v) in vs.iter().enumerate() {
            let mut key = [0i64; 3];
            let mut d2 = 0.0;
            for k in 0..3 {
                let x = (v[k] - lo[k]) / h;
                key[k] = x.floor() as i64;
                d2 += (x - x.floor() - 0.5).powi(2);
            }
            let e = best.entry(key).or_insert((f64::INFINITY, i));
            if d2 < e.0 {
                *e = (d2, i);
            }
        }
        let mut seeds: Vec<usize> = best.values().map(|&(_, i)| i).collect();
        seeds.sort_unstable();
        let mut has_seed = vec![false; mesh.n_components()];
        for &s in &seeds {
            has_seed[mesh.vertex_component()[s]] = true;
        }
        for v in 0..n {
            let c = mesh.vertex_component()[v];
            if !has_seed[c] {
                has_seed[c] = true;
                seeds.push(v);
            }
        }
        // 2. Cells: the nearest seed along edges.
        let mut cell = vec![UNSET; n];
        nearest_seed(mesh, &seeds, &mut cell);
        // 3. The dual triangles.
        let mut tris: Vec<[usize; 3]> = Vec::new();
        let mut seen: HashMap<[u32; 3], ()> = HashMap::new();
        let mut edge_use: HashMap<[u32; 2], u8> = HashMap::new();
        for t in mesh.faces() {
            let c = [cell[t[0]], cell[t[1]], cell[t[2]]];
            if c[0] == c[1] || c[1] == c[2] || c[0] == c[2] {
                continue;
            }
            let mut key = c;
            key.sort_unstable();
            if seen.contains_key(&key) {
                continue;
            }
            let p = c.map(|s| vs[seeds[s as usize]]);
            let cr = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            if dot(cr, cr) == 0.0 {
                continue;
            }
            let edges = [[key[0], key[1]], [key[1], key[2]], [key[0], key[2]]];
            if edges.iter().any(|e| edge_use.get(e).is_some_and(|&u| u >= 2)) {
                continue;
            }
            for e in edges {
                *edge_use.entry(e).or_insert(0) += 1;
            }
            seen.insert(key, ());
            tris.push(c.map(|s| s as usize));
        }
        if tris.len() < 4 {
            return Err(HarmsegError::Failed(format!(
                "the proxy of a {n}-vertex part has only {} triangles",
                tris.len()
            )));
        }
        // Seeds with a triangle become the proxy's vertices; the others' cells go to a neighbour.
        let mut proxy_id = vec![UNSET; seeds.len()];
        let mut verts = Vec::new();
        for t in &mut tris {
            for s in t.iter_mut() {
                if proxy_id[*s] == UNSET {
                    proxy_id[*s] = verts.len() as u32;
                    verts.push(vs[seeds[*s]]);
                }
                *s = proxy_id[*s] as usize;
            }
        }
        let mut map: Vec<u32> = cell.iter().map(|&c| proxy_id[c as usize]).collect();
        let orphan_sources: Vec<usize> = (0..n).filter(|&v| map[v] != UNSET).collect();
        if orphan_sources.len() < n {
            // Each vertex of a dropped cell takes the proxy vertex of the nearest kept one.
            let kept: Vec<u32> = map.clone();
            let mut near = vec![UNSET; n];
            nearest_seed(mesh, &orphan_sources, &mut near);
            for v in 0..n {
                if map[v] == UNSET && near[v] != UNSET {
                    map[v] = kept[orphan_sources[near[v] as usize]];
                }
            }
        }
        if let Some(v) = map.iter().position(|&m| m == UNSET) {
            return Err(HarmsegError::Failed(format!(
                "the proxy leaves vertex {v} without a proxy vertex (its component has no proxy triangle)"
            )));
        }
        let proxy = Mesh::new(verts, tris)?;
        if proxy.n_components() > mesh.n_components() {
            return Err(HarmsegError::Failed(format!(
                "the proxy falls into {} pieces where the part has {}",
                proxy.n_components(),
                mesh.n_components()
            )));
        }
        let prolong = (0..n)
            .map(|v| {
                let o = map[v] as usize;
                let mut near: Vec<(f64, u32)> = std::iter::once(o)
                    .chain(proxy.neighbours(o).iter().copied())
                    .map(|p| (norm(sub(vs[v], proxy.vertices()[p])), p as u32))
                    .collect();
                near.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
                idw(&near)
            })
            .collect();
        Ok(Proxy { mesh: proxy, map, prolong })
    }

    /// The coarse mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// Part vertex -> proxy vertex, for every vertex of the part.
    pub fn map(&self) -> &[u32] {
        &self.map
    }

    /// The constraints on the proxy: each constrained vertex moves to its proxy vertex; two that
    /// land on one proxy vertex with different values are both dropped (the proxy cannot tell
    /// them apart).
    pub fn restrict(&self, constraints: &[Constraint]) -> Vec<Constraint> {
        let mut out: Vec<(usize, f64, bool)> = Vec::new();
        for &(v, value) in constraints {
            let p = self.map[v] as usize;
            match out.iter_mut().find(|c| c.0 == p) {
                Some(c) if c.1 != value => c.2 = false,
                Some(_) => {}
                None => out.push((p, value, true)),
            }
        }
        out.into_iter().filter(|c| c.2).map(|c| (c.0, c.1)).collect()
    }

    /// The proxy field `u` on the part's vertices.
    pub fn prolong(&self, u: &[f64]) -> Vec<f64> {
        self.prolong
            .iter()
            .map(|w| w.iter().map(|&(p, a)| f64::from(a) * u[p as usize]).sum())
            .collect()
    }

    /// Approximate heap size in bytes.
    pub fn bytes(&self) -> usize {
        self.map.len() * (4 + 24) + crate::mesh::mesh_bytes(&self.mesh)
    }
}

/// A proxy and its factored solver (what the Segmenter keeps per part).
pub struct ProxySolver {
    pub proxy: Proxy,
    solver: FieldSolver,
}

impl ProxySolver {
    /// The proxy of `mesh` with about `target` vertices and its factor for `kind` and
    /// `formulation`.
    pub fn build(
        mesh: &Mesh,
        target: usize,
        kind: WeightKind,
        formulation: Formulation,
        progress: &Progress,
    ) -> Result<Self> {
        let proxy = Proxy::build(mesh, target)?;
        progress.check()?;
        let mut solver = FieldSolver::new(proxy.mesh(), kind, formulation)?;
        solver.set_method(SolveMethod::Update);
        solver.factorize(progress)?;
        Ok(ProxySolver { proxy, solver })
    }

    /// The part's field from the proxy (`constraints` on the part's vertices).
    ///
    /// # Errors
    /// [`HarmsegError::Failed`] when no constraint of value 1 or none of value 0 survives on the
    /// proxy (a stroke shorter than a proxy cell): the exact field is needed.
    pub fn solve(&self, constraints: &[Constraint], formulation: Formulation, progress: &Progress) -> Result<Vec<f64>> {
        let coarse = self.proxy.restrict(constraints);
        if !coarse.iter().any(|c| c.1 == 1.0) || !coarse.iter().any(|c| c.1 == 0.0) {
            return Err(HarmsegError::Failed("the stroke is shorter than the preview's resolution".into()));
        }
        let u = self.solver.solve_with(&coarse, formulation, progress)?;
        Ok(self.proxy.prolong(&u))
    }

    /// Approximate heap size in bytes.
    pub fn bytes(&self) -> usize {
        self.proxy.bytes() + self.solver.bytes() + self.solver.factor_bytes()
    }
}

/// Multi-source Dijkstra along edges: `owner[v]` = the index in `sources` of the nearest source
/// (`UNSET` where none is reachable).
fn nearest_seed(mesh: &Mesh, sources: &[usize], owner: &mut [u32]) {
    let vs = mesh.vertices();
    let mut dist = vec![f64::INFINITY; vs.len()];
    let mut heap = BinaryHeap::with_capacity(sources.len());
    for (k, &s) in sources.iter().enumerate() {
        dist[s] = 0.0;
        owner[s] = k as u32;
        heap.push(MinItem(0.0, s));
    }
    while let Some(MinItem(d, v)) = heap.pop() {
        if d > dist[v] {
            continue;
        }
        for &w in mesh.neighbours(v) {
            let nd = d + norm(sub(vs[w], vs[v]));
            if nd < dist[w] {
                dist[w] = nd;
                owner[w] = owner[v];
                heap.push(MinItem(nd, w));
            }
        }
    }
}

/// Inverse-distance weights of the (up to) three nearest of `near` (sorted by distance); a
/// vertex on a proxy vertex takes it alone.
fn idw(near: &[(f64, u32)]) -> [(u32, f32); 3] {
    let mut out = [(near[0].1, 0.0f32); 3];
    if near[0].0 <= 1e-12 * (1.0 + near.last().map_or(0.0, |x| x.0)) {
        out[0].1 = 1.0;
        return out;
    }
    let k = near.len().min(3);
    let total: f64 = near[..k].iter().map(|x| 1.0 / x.0).sum();
    for (i, x) in near[..k].iter().enumerate() {
        out[i] = (x.1, (1.0 / x.0 / total) as f32);
    }
    out
}
