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
//!    those cells, each a proxy vertex at its cell's centroid (smoother than the seeds: fewer
//!    spurious creases for the concavity weights; docs/BENCHMARKS.md, "Previews"); duplicates,
//!    zero-area triangles and any that would make an edge with three faces are dropped, and the
//!    rest is repaired as a user's file is (`mesh/repair.rs`: a bow tie of cells is split, a
//!    stray piece dropped); a cell left with no triangle gives its vertices to a neighbouring one.
//!
//! [`Proxy::map`] sends every vertex to its cell's proxy vertex; the field is prolonged linearly:
//! each vertex takes the barycentric weights of its nearest point on the proxy's triangles around
//! its cell's proxy vertex and that vertex's neighbours.

use super::constraints::Constraint;
use super::formulation::Formulation;
use super::route::SolveMethod;
use super::solver::FieldSolver;
use super::weights::WeightKind;
use crate::error::{HarmsegError, Result};
use crate::mesh::{cross, dot, nearest_source, norm, sub, LoadOptions, Mesh};
use crate::progress::Progress;
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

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
        let mut best: HashMap<[i64; 3], (f64, usize)> = HashMap::with_capacity_and_hasher(2 * target, Default::default());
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
        let cell: Vec<u32> = nearest_source(mesh, &seeds).into_iter().map(|k| k as u32).collect();
        // Each proxy vertex sits at its cell's centroid (a smoother coarse surface than the seeds:
        // fewer spurious creases for the concavity weights).
        let mut centroid = vec![[0.0f64; 3]; seeds.len()];
        let mut count = vec![0usize; seeds.len()];
        for v in 0..n {
            let c = cell[v] as usize;
            for k in 0..3 {
                centroid[c][k] += vs[v][k];
            }
            count[c] += 1;
        }
        for (c, k) in centroid.iter_mut().zip(&count) {
            *c = c.map(|x| x / (*k).max(1) as f64);
        }
        // 3. The dual triangles.
        let mut tris: Vec<[usize; 3]> = Vec::new();
        let mut seen: HashSet<[u32; 3]> = HashSet::default();
        let mut edge_use: HashMap<[u32; 2], u8> = HashMap::default();
        for t in mesh.faces() {
            let c = [cell[t[0]], cell[t[1]], cell[t[2]]];
            if c[0] == c[1] || c[1] == c[2] || c[0] == c[2] {
                continue;
            }
            let mut key = c;
            key.sort_unstable();
            if seen.contains(&key) {
                continue;
            }
            let p = c.map(|s| centroid[s as usize]);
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
            seen.insert(key);
            tris.push(c.map(|s| s as usize));
        }
        // Seeds with a triangle become the proxy's vertices (repaired as a user's file would be:
        // a bow tie of cells is split). Where that leaves a component of the part in several
        // proxy pieces, the largest is kept and the others' cells go to a neighbour.
        let (mut proxy, mut proxy_id) = assemble(&centroid, &tris)?;
        if proxy.n_components() > mesh.n_components() {
            // Per component of the part, the proxy piece with the most triangles.
            let piece_of = |f: usize| proxy.face_component()[f];
            let mut size = vec![0usize; proxy.n_components()];
            for f in 0..proxy.n_faces() {
                size[piece_of(f)] += 1;
            }
            let mut largest: Vec<Option<usize>> = vec![None; mesh.n_components()];
            for f in 0..proxy.n_faces() {
                let fine = mesh.vertex_component()[seeds[tris[proxy.face_to_file(f)][0]]];
                if largest[fine].is_none_or(|b| size[piece_of(f)] > size[b]) {
                    largest[fine] = Some(piece_of(f));
                }
            }
            let kept: Vec<[usize; 3]> = (0..proxy.n_faces())
                .filter(|&f| largest.contains(&Some(piece_of(f))))
                .map(|f| tris[proxy.face_to_file(f)])
                .collect();
            (proxy, proxy_id) = assemble(&centroid, &kept)?;
        }
        let mut map: Vec<u32> = cell.iter().map(|&c| proxy_id[c as usize]).collect();
        let orphan_sources: Vec<usize> = (0..n).filter(|&v| map[v] != UNSET).collect();
        if orphan_sources.len() < n {
            // Each vertex of a dropped cell takes the proxy vertex of the nearest kept one.
            let kept: Vec<u32> = map.clone();
            let near = nearest_source(mesh, &orphan_sources);
            for v in 0..n {
                if map[v] == UNSET && near[v] != usize::MAX {
                    map[v] = kept[orphan_sources[near[v]]];
                }
            }
        }
        if let Some(v) = map.iter().position(|&m| m == UNSET) {
            return Err(HarmsegError::Failed(format!(
                "the proxy leaves vertex {v} without a proxy vertex (its component has no proxy triangle)"
            )));
        }
        if proxy.n_components() > mesh.n_components() {
            return Err(HarmsegError::Failed(format!(
                "the proxy falls into {} pieces where the part has {}",
                proxy.n_components(),
                mesh.n_components()
            )));
        }
        // For each proxy vertex `o`, the triangles around it and its neighbours (once each, in
        // ascending order: a triangle's position there breaks ties), those at `o` first, in one
        // list of `(triangle, position)` per proxy vertex.
        let mut around_at = Vec::with_capacity(proxy.n_vertices() + 1);
        let mut around: Vec<(u32, u32)> = Vec::new();
        around_at.push(0);
        let mut fs: Vec<usize> = Vec::new();
        for o in 0..proxy.n_vertices() {
            fs.clear();
            for q in std::iter::once(o).chain(proxy.neighbours(o).iter().copied()) {
                let faces = proxy.neighbour_edges(q).iter().flat_map(|&e| proxy.edge_faces()[e]);
                fs.extend(faces.filter(|&f| f != crate::mesh::NO_FACE));
            }
            fs.sort_unstable();
            fs.dedup();
            let at_o = |f: usize| proxy.faces()[f].contains(&o);
            let ranked = fs.iter().enumerate().map(|(i, &f)| (f as u32, i as u32));
            around.extend(ranked.clone().filter(|&(f, _)| at_o(f as usize)));
            around.extend(ranked.filter(|&(f, _)| !at_o(f as usize)));
            around_at.push(around.len());
        }
        // Each proxy triangle's bounding sphere (its centroid and the farthest corner's distance):
        // a triangle whose sphere lies farther than the best so far cannot be nearer.
        let spheres: Vec<([f64; 3], f64)> = proxy
            .faces()
            .iter()
            .map(|t| {
                let q = t.map(|i| proxy.vertices()[i]);
                let c = [0, 1, 2].map(|k| (q[0][k] + q[1][k] + q[2][k]) / 3.0);
                (c, q.iter().map(|&x| norm(sub(x, c))).fold(0.0, f64::max))
            })
            .collect();
        let prolong = {
            use rayon::prelude::*;
            (0..n)
                .into_par_iter()
                .with_min_len(4096)
                .map(|v| {
                    // The nearest point on those triangles of the cell's proxy vertex, by its
                    // barycentric weights (a linear function on the proxy is reproduced there):
                    // the first in ascending order at the least distance. The triangles at `o`
                    // go first; after the first, one whose sphere lies farther than the best is
                    // skipped, so the choice is the plain scan's, in fewer steps.
                    let o = map[v] as usize;
                    let p = vs[v];
                    // (squared distance, position, barycentric weights, triangle)
                    let mut best: Option<(f64, u32, [f64; 3], usize)> = None;
                    for &(f, i) in &around[around_at[o]..around_at[o + 1]] {
                        let f = f as usize;
                        if let Some((d, _, _, _)) = best {
                            let (c, r) = spheres[f];
                            // A lower bound of the distance, less a margin for rounding.
                            let lb = ((norm(sub(p, c)) - r) * (1.0 - 1e-9)).max(0.0);
                            if lb * lb > d {
                                continue;
                            }
                        }
                        let (d, w) = closest_on_triangle(p, proxy.faces()[f].map(|k| proxy.vertices()[k]));
                        if best.is_none_or(|b| d < b.0 || (d == b.0 && i < b.1)) {
                            best = Some((d, i, w, f));
                        }
                    }
                    best.map_or([(o as u32, 1.0), (o as u32, 0.0), (o as u32, 0.0)], |(_, _, w, f)| {
                        let t = proxy.faces()[f];
                        [0, 1, 2].map(|k| (t[k] as u32, w[k] as f32))
                    })
                })
                .collect()
        };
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

/// A proxy and its factored solver (what the Segmenter keeps per part): the field of METHOD.md 4
/// with the proxy's own weights, its constraints moved to the proxy by [`Proxy::restrict`].
///
/// Measured against the alternative of projecting the part's own energy onto the proxy's
/// piecewise-linear space (Galerkin, `|L P c|^2` with the part's `L`): the same label agreement
/// on subdivided PSB models (0.975) at four times the cost per stroke (docs/BENCHMARKS.md,
/// "Previews").
pub struct ProxySolver {
    pub proxy: Proxy,
    solver: FieldSolver,
}

impl ProxySolver {
    /// The proxy of `mesh` with about `target` vertices and its factor for `kind` and
    /// `formulation`.
    pub fn build(mesh: &Mesh, target: usize, kind: WeightKind, formulation: Formulation, progress: &Progress) -> Result<Self> {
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

/// The proxy mesh of dual triangles `tris` (seed indices) and each seed's proxy vertex (`UNSET`
/// for a seed in no triangle).
fn assemble(points: &[[f64; 3]], tris: &[[usize; 3]]) -> Result<(Mesh, Vec<u32>)> {
    if tris.len() < 4 {
        return Err(HarmsegError::Failed(format!("the proxy has only {} triangles", tris.len())));
    }
    let mut slot = vec![UNSET; points.len()];
    let mut verts = Vec::new();
    let mut faces = Vec::with_capacity(tris.len());
    for t in tris {
        faces.push(t.map(|s| {
            if slot[s] == UNSET {
                slot[s] = verts.len() as u32;
                verts.push(points[s]);
            }
            slot[s] as usize
        }));
    }
    let proxy = Mesh::from_arrays(verts, faces, &LoadOptions::default())?;
    let proxy_id = slot
        .iter()
        .map(|&k| if k == UNSET { UNSET } else { proxy.vertex_from_file(k as usize).map_or(UNSET, |p| p as u32) })
        .collect();
    Ok((proxy, proxy_id))
}

/// The point of triangle `t` nearest to `p`: its squared distance and barycentric weights (the
/// projection onto the plane, clamped to the triangle's nearest edge or corner when outside).
fn closest_on_triangle(p: [f64; 3], t: [[f64; 3]; 3]) -> (f64, [f64; 3]) {
    let (ab, ac, ap) = (sub(t[1], t[0]), sub(t[2], t[0]), sub(p, t[0]));
    let (d00, d01, d11) = (dot(ab, ab), dot(ab, ac), dot(ac, ac));
    let (d20, d21) = (dot(ap, ab), dot(ap, ac));
    let den = d00 * d11 - d01 * d01;
    let inside = if den > 0.0 {
        let v = (d11 * d20 - d01 * d21) / den;
        let w = (d00 * d21 - d01 * d20) / den;
        (v >= 0.0 && w >= 0.0 && v + w <= 1.0).then_some([1.0 - v - w, v, w])
    } else {
        None
    };
    let at = |w: [f64; 3]| {
        let q = [0, 1, 2].map(|k| w[0] * t[0][k] + w[1] * t[1][k] + w[2] * t[2][k]);
        let d = sub(p, q);
        (dot(d, d), w)
    };
    if let Some(w) = inside {
        return at(w);
    }
    // Outside: the nearest point of the three edges.
    let mut best = at([1.0, 0.0, 0.0]);
    for (a, b) in [(0, 1), (1, 2), (2, 0)] {
        let e = sub(t[b], t[a]);
        let ee = dot(e, e);
        let s = if ee > 0.0 { (dot(sub(p, t[a]), e) / ee).clamp(0.0, 1.0) } else { 0.0 };
        let mut w = [0.0; 3];
        w[a] = 1.0 - s;
        w[b] = s;
        let c = at(w);
        if c.0 < best.0 {
            best = c;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The prolongation's triangle, by the plain scan of every triangle around the cell's proxy
    /// vertex and its neighbours (the first at the least distance): the reference of the pruned
    /// search in [`Proxy::build`].
    fn scanned(mesh: &Mesh, proxy: &Proxy) -> Vec<[(u32, f32); 3]> {
        let pm = &proxy.mesh;
        (0..mesh.n_vertices())
            .map(|v| {
                let o = proxy.map[v] as usize;
                let mut fs: Vec<usize> = std::iter::once(o).chain(pm.neighbours(o).iter().copied()).flat_map(|q| pm.vertex_faces(q)).collect();
                fs.sort_unstable();
                fs.dedup();
                let mut best: Option<(f64, [(u32, f32); 3])> = None;
                for f in fs {
                    let t = pm.faces()[f];
                    let (d, w) = closest_on_triangle(mesh.vertices()[v], t.map(|i| pm.vertices()[i]));
                    if best.is_none_or(|b| d < b.0) {
                        best = Some((d, [0, 1, 2].map(|k| (t[k] as u32, w[k] as f32))));
                    }
                }
                best.map_or([(o as u32, 1.0), (o as u32, 0.0), (o as u32, 0.0)], |b| b.1)
            })
            .collect()
    }

    #[test]
    fn the_pruned_prolongation_picks_the_plain_scans_triangles() {
        let tube = crate::mesh::shapes::tube(48, 40, 4.0, true, |t| 1.0 + 0.3 * (6.0 * t).sin());
        let mesh = crate::mesh::shapes::midpoint_subdivide(&crate::mesh::shapes::midpoint_subdivide(&tube));
        let proxy = Proxy::build(&mesh, 600).unwrap();
        assert!(proxy.mesh.n_vertices() > 300 && mesh.n_vertices() > 20 * proxy.mesh.n_vertices());
        let want = scanned(&mesh, &proxy);
        let same = |a: &[(u32, f32); 3], b: &[(u32, f32); 3]| a.iter().zip(b).all(|(x, y)| x.0 == y.0 && x.1.to_bits() == y.1.to_bits());
        let differ = want.iter().zip(&proxy.prolong).filter(|(a, b)| !same(a, b)).count();
        assert_eq!(differ, 0, "{differ} of {} vertices", want.len());
    }
}
