//! Boundary refinement around a level set (METHOD.md section 8): the band around the isoline,
//! density enhancement of that band by conforming 1-to-4 midpoint subdivision (METHOD 8.1), the
//! exact split of the crossed triangles along the isoline itself (METHOD 8.3), and the way back
//! from labels on a refined mesh to labels on the original faces.
//!
//! Every function keeps the original vertices first with their ids, positions and field values;
//! new vertices are appended. The refined meshes are built with [`Mesh::new`], so they are
//! validated (manifold, no zero-area face).
//!
//! Choices fixed here (METHOD.md leaves them open):
//! * Band ([`band`]): a face *spans* `tau` when some vertex has `u >= tau` and some `u < tau` (the
//!   "above" rule of the isolines, METHOD 5); the band is every face that shares a vertex with a
//!   spanning face (the spanning faces included).
//! * Closure ([`refine_band`]), red-green: the band's faces are split 1-to-4 ("red"); then, until
//!   stable, any other face with two or three split edges becomes red too; finally a face with
//!   exactly one split edge is bisected ("green") from that edge's midpoint to the opposite vertex.
//! * Exact split ([`split_exact`]): the quad side of a crossed triangle is cut along its shorter
//!   diagonal (ties: the diagonal from the crossing on the edge leaving the lone vertex to the far
//!   corner, see [`split_exact`]); crossings within [`SNAP_TOLERANCE`] (edge parameter) of a vertex
//!   snap to it.

pub use crate::mesh::face_areas;
use crate::error::{HarmsegError, Result};
use super::isolines::check_field;
use crate::mesh::{cross, dot, sub, Mesh};
use std::collections::HashMap;

/// A mesh derived from an original one: original vertices keep their ids `0..n-1` (same
/// positions, same field values); new vertices are appended. `parent_face[f]` = the original
/// face that refined face `f` lies in.
#[derive(Debug, Clone)]
pub struct Refined {
    pub mesh: Mesh,
    /// The field on the refined mesh's vertices (the original values first, unchanged).
    pub field: Vec<f64>,
    /// For each face of `mesh`, the face of the original mesh it lies in.
    pub parent_face: Vec<usize>,
}

/// Crossings of the level set closer than this to an edge end (as a fraction of the edge, i.e.
/// the crossing parameter `t <= SNAP_TOLERANCE` or `t >= 1 - SNAP_TOLERANCE`) are snapped to that
/// vertex by [`split_exact`]: no new vertex is made and the faces use the original vertex. This
/// includes the exact hits `t == 0` (a vertex with `u == tau`) and `t == 1`.
pub const SNAP_TOLERANCE: f64 = 1e-9;

/// A piece made by [`split_exact`] whose signed area (measured along its parent's normal) is at
/// most this fraction of its parent's area counts as degenerate in floating point; the nearest
/// unsnapped crossing of its parent is then snapped to its vertex. With [`SNAP_TOLERANCE`] every
/// exact piece has at least `SNAP_TOLERANCE^2` of its parent's area, well above this.
pub const MIN_AREA_RATIO: f64 = 1e-20;

/// Label [`labels_to_parent`] gives an original face that has no refined child (never the case
/// for a [`Refined`] made by this module).
pub const NO_LABEL: usize = usize::MAX;

fn check_tau(tau: f64) -> Result<()> {
    if !tau.is_finite() {
        return Err(HarmsegError::InvalidParameter(format!("the level value tau = {tau} is not finite")));
    }
    Ok(())
}

/// The band around the level set `u = tau` (METHOD.md 8.1): faces whose vertex values span `tau`
/// (some vertex has `u >= tau` and some `u < tau`), plus every face that shares a vertex with
/// such a face. One flag per face.
///
/// Panics if `u` has fewer values than the mesh has vertices.
pub fn band(mesh: &Mesh, u: &[f64], tau: f64) -> Vec<bool> {
    assert!(u.len() >= mesh.n_vertices(), "band: {} field values for {} vertices", u.len(), mesh.n_vertices());
    band_of(mesh.faces(), &u[..mesh.n_vertices()], tau)
}

/// Density enhancement (METHOD.md 8.1): `levels` times (`levels = 0` returns the mesh unchanged),
/// recompute the [`band`] on the current mesh and split each band face 1-to-4 at its edge
/// midpoints.
///
/// The band's border is closed conformingly (red-green refinement): a face outside the band with
/// one split edge is bisected into 2 (midpoint to the opposite corner); a face with two or three
/// split edges is refined like a band face, and this closure is iterated until stable. So the mesh
/// stays manifold, keeps its boundary (a closed mesh stays closed; boundary edges are halved at
/// their midpoints, so the boundary curve is the same) and its Euler characteristic.
///
/// New vertices get the linear interpolation of the field, `(u_a + u_b) / 2` at the midpoint
/// `(V_a + V_b) / 2` of edge `(a, b)`: the piecewise-linear field does not change. Each split
/// edge gets one midpoint vertex, shared by its two faces; new vertices are numbered in the order
/// of the split edges `(a, b)`, `a < b` (the mesh's edge-id order). Children keep their parent's
/// orientation; a red face `(v0, v1, v2)` with midpoints `m01, m12, m20` becomes
/// `(v0, m01, m20), (m01, v1, m12), (m20, m12, v2), (m01, m12, m20)`, a green face with split
/// side `(vk, vk+1)` and midpoint `m` becomes `(vk, m, vk+2), (m, vk+1, vk+2)`; untouched faces
/// are copied. Faces are emitted parent by parent, in the parent's order.
///
/// A level whose band is empty changes nothing (nor do the later ones).
pub fn refine_band(mesh: &Mesh, u: &[f64], tau: f64, levels: usize) -> Result<Refined> {
    check_field(mesh, u)?;
    check_tau(tau)?;
    let identity = || Refined { mesh: mesh.clone(), field: u.to_vec(), parent_face: (0..mesh.n_faces()).collect() };
    if levels == 0 {
        return Ok(identity());
    }
    // The levels work on plain arrays (their own light topology); only the result is built and
    // validated as a Mesh.
    let mut cur = Level {
        vertices: mesh.vertices().to_vec(),
        field: u.to_vec(),
        faces: mesh.faces().to_vec(),
        parent: (0..mesh.n_faces()).collect(),
    };
    let mut changed = false;
    for _ in 0..levels {
        if !cur.refine(tau) {
            break;
        }
        changed = true;
    }
    if !changed {
        return Ok(identity());
    }
    Ok(Refined { mesh: Mesh::new(cur.vertices, cur.faces)?, field: cur.field, parent_face: cur.parent })
}

/// The state between levels of [`refine_band`]; `parent` maps to the original mesh's faces.
struct Level {
    vertices: Vec<[f64; 3]>,
    field: Vec<f64>,
    faces: Vec<[usize; 3]>,
    parent: Vec<usize>,
}

/// Faces spanning `tau` and those sharing a vertex with one (the rule of [`band`]).
fn band_of(faces: &[[usize; 3]], u: &[f64], tau: f64) -> Vec<bool> {
    let mut touched = vec![false; u.len()];
    for t in faces {
        let above = t.iter().filter(|&&v| u[v] >= tau).count();
        if above == 1 || above == 2 {
            for &v in t {
                touched[v] = true;
            }
        }
    }
    faces.iter().map(|t| t.iter().any(|&v| touched[v])).collect()
}

#[inline]
fn key(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

impl Level {
    /// One level of [`refine_band`]; `false` (and nothing changed) when the band is empty.
    fn refine(&mut self, tau: f64) -> bool {
        let n = self.vertices.len();
        let m = self.faces.len();
        let faces = &self.faces;
        let mut red = band_of(faces, &self.field, tau);
        if !red.iter().any(|&b| b) {
            return false;
        }
        // Vertex -> faces incidence (CSR), for the vertices of the band's faces only: the closure
        // only asks for the faces of edges of red faces, and a face that turns red has two split
        // edges, so all its vertices are already vertices of red faces. The faces of edge (a, b)
        // are those of a that hold b.
        let mut local = vec![usize::MAX; n];
        let mut n_local = 0;
        for (t, _) in faces.iter().zip(&red).filter(|(_, &r)| r) {
            for &v in t {
                if local[v] == usize::MAX {
                    local[v] = n_local;
                    n_local += 1;
                }
            }
        }
        let mut offsets = vec![0usize; n_local + 1];
        for t in faces {
            for &v in t {
                if local[v] != usize::MAX {
                    offsets[local[v] + 1] += 1;
                }
            }
        }
        for i in 0..n_local {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut incident = vec![0usize; offsets[n_local]];
        for (f, t) in faces.iter().enumerate() {
            for &v in t {
                let l = local[v];
                if l != usize::MAX {
                    incident[fill[l]] = f;
                    fill[l] += 1;
                }
            }
        }
        drop(fill);
        let faces_at = |v: usize| {
            let l = local[v];
            &incident[offsets[l]..offsets[l + 1]]
        };

        // Red-green closure: split every edge of a red face; a face with >= 2 split edges turns red.
        let mut split: HashMap<(usize, usize), usize> = HashMap::new();
        let mut n_split = vec![0u8; m];
        let mut stack: Vec<usize> = (0..m).filter(|&f| red[f]).collect();
        while let Some(f) = stack.pop() {
            let t = faces[f];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if split.insert(key(a, b), usize::MAX).is_some() {
                    continue;
                }
                for &g in faces_at(a) {
                    if !faces[g].contains(&b) {
                        continue;
                    }
                    n_split[g] += 1;
                    if !red[g] && n_split[g] >= 2 {
                        red[g] = true;
                        stack.push(g);
                    }
                }
            }
        }

        // Midpoint vertices, in increasing (a, b) order (the mesh's edge-id order).
        let mut keys: Vec<(usize, usize)> = split.keys().copied().collect();
        keys.sort_unstable();
        self.vertices.reserve(keys.len());
        self.field.reserve(keys.len());
        for (a, b) in keys {
            split.insert((a, b), self.vertices.len());
            let (pa, pb) = (self.vertices[a], self.vertices[b]);
            self.vertices.push([0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])]);
            self.field.push(0.5 * (self.field[a] + self.field[b]));
        }

        let n_red = red.iter().filter(|&&r| r).count();
        let n_green = (0..m).filter(|&f| !red[f] && n_split[f] == 1).count();
        let cap = m + 3 * n_red + n_green;
        let mut new_faces = Vec::with_capacity(cap);
        let mut parent = Vec::with_capacity(cap);
        let mid = |a: usize, b: usize| split.get(&key(a, b)).copied();
        for (f, t) in faces.iter().enumerate() {
            let p = self.parent[f];
            if red[f] {
                let m01 = mid(t[0], t[1]).expect("red edges are split");
                let m12 = mid(t[1], t[2]).expect("red edges are split");
                let m20 = mid(t[2], t[0]).expect("red edges are split");
                new_faces.push([t[0], m01, m20]);
                new_faces.push([m01, t[1], m12]);
                new_faces.push([m20, m12, t[2]]);
                new_faces.push([m01, m12, m20]);
                parent.extend_from_slice(&[p; 4]);
            } else if n_split[f] == 1 {
                let (k, mm) = (0..3).find_map(|k| mid(t[k], t[(k + 1) % 3]).map(|mm| (k, mm))).expect("one split edge");
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                new_faces.push([a, mm, c]);
                new_faces.push([mm, b, c]);
                parent.extend_from_slice(&[p; 2]);
            } else {
                new_faces.push(*t);
                parent.push(p);
            }
        }
        self.faces = new_faces;
        self.parent = parent;
        true
    }
}

/// A crossing of the level set on a mesh edge, for [`split_exact`].
struct Crossing {
    edge: usize,
    /// Edge parameter from the edge's lower vertex id (the formula of `isolines`).
    t: f64,
    point: [f64; 3],
    /// The vertex the crossing is snapped to, if any.
    snapped: Option<usize>,
}

/// Exact split (METHOD.md 8.3): cut every triangle the level set crosses along the isoline
/// itself, so that the part boundary is the isoline. Returns the refined mesh and, for each of its
/// faces, whether it lies on the `u >= tau` side.
///
/// Each crossed edge `(a, b)`, `a < b` (a vertex is above when `u >= tau`), gets a new vertex at
/// `V_a + t (V_b - V_a)`, `t = (tau - u_a) / (u_b - u_a)` (exactly the formula of
/// [`crate::cut::isolines()`], so the new vertices are bit-for-bit the isoline's points) with field
/// value `tau`. New vertices are numbered in the order of their edges' ids. A crossed triangle
/// `(a, b, c)` (rotated so that `a` is the lone vertex on its side, orientation kept) with
/// crossings `p` on `ab` and `q` on `ca` becomes the triangle `(a, p, q)` on `a`'s side and the
/// quad `(p, b, c, q)` on the other side, split along its shorter diagonal: `(p, b, c), (p, c, q)`
/// when `|p - c| <= |b - q|`, else `(p, b, q), (b, c, q)`. Uncrossed faces are copied. Faces are
/// emitted parent by parent (lone-side triangle first); a piece that is its whole parent (all
/// its crossings snapped) keeps the parent's vertex triple.
///
/// Snapping: a crossing with `t <= SNAP_TOLERANCE` (or `t >= 1 - SNAP_TOLERANCE`) uses the
/// vertex `a` (or `b`) itself instead of a new vertex; this covers the exact hit `u == tau` at a
/// vertex (`t == 0` or `t == 1`), which would otherwise make zero-area faces. A snapped vertex keeps
/// its id and field value, and counts as lying on the isoline: pieces that would collapse are
/// dropped, and a quad with a snapped corner that lies on one of its sides is split along the only
/// diagonal that makes two proper triangles. If a piece is still degenerate in floating point
/// (signed area along the parent's normal at most [`MIN_AREA_RATIO`] of the parent's), the
/// parent's unsnapped crossing nearest to a vertex is snapped as well, and the split redone until
/// no piece is degenerate. Every face then lies on one side: all its vertices have `u >= tau` or
/// all `u <= tau`, counting new and snapped vertices as on the isoline.
pub fn split_exact(mesh: &Mesh, u: &[f64], tau: f64) -> Result<(Refined, Vec<bool>)> {
    check_field(mesh, u)?;
    check_tau(tau)?;
    let n = mesh.n_vertices();
    let v = mesh.vertices();
    let faces = mesh.faces();
    let fe = mesh.face_edges();
    let edges = mesh.edges();
    let above = |i: usize| u[i] >= tau;

    // Crossings, in edge order.
    let mut crossing_of = vec![usize::MAX; edges.len()];
    let mut crossings: Vec<Crossing> = Vec::new();
    for (e, &[a, b]) in edges.iter().enumerate() {
        if above(a) == above(b) {
            continue;
        }
        let t = (tau - u[a]) / (u[b] - u[a]);
        let d = sub(v[b], v[a]);
        let point = [v[a][0] + t * d[0], v[a][1] + t * d[1], v[a][2] + t * d[2]];
        let snapped = if t <= SNAP_TOLERANCE {
            Some(a)
        } else if t >= 1.0 - SNAP_TOLERANCE {
            Some(b)
        } else {
            None
        };
        crossing_of[e] = crossings.len();
        crossings.push(Crossing { edge: e, t, point, snapped });
    }
    let crossed_faces: Vec<usize> =
        (0..faces.len()).filter(|&f| fe[f].iter().any(|&e| crossing_of[e] != usize::MAX)).collect();

    // Provisional ids: an original vertex, or n + crossing index.
    let node = |cs: &[Crossing], e: usize| {
        let ci = crossing_of[e];
        cs[ci].snapped.unwrap_or(n + ci)
    };
    let pos = |cs: &[Crossing], id: usize| if id < n { v[id] } else { cs[id - n].point };

    // The pieces of crossed face f: (triangle, on the >= side); or the crossing to snap.
    let pieces = |cs: &[Crossing], f: usize| -> std::result::Result<Vec<([usize; 3], bool)>, usize> {
        let t = faces[f];
        let k = (0..3)
            .find(|&k| above(t[k]) != above(t[(k + 1) % 3]) && above(t[k]) != above(t[(k + 2) % 3]))
            .expect("a crossed face has a lone vertex");
        let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let (e_ab, e_ca) = (fe[f][k], fe[f][(k + 2) % 3]);
        let (p, q) = (node(cs, e_ab), node(cs, e_ca));
        let side_a = above(a);
        let mut out = Vec::with_capacity(3);
        if p != a && q != a {
            out.push(([a, p, q], side_a));
        }
        let mut quad: Vec<usize> = Vec::with_capacity(4);
        for id in [p, b, c, q] {
            if quad.last() != Some(&id) {
                quad.push(id);
            }
        }
        if quad.len() > 1 && quad[0] == quad[quad.len() - 1] {
            quad.pop();
        }
        match quad.len() {
            3 => out.push(([quad[0], quad[1], quad[2]], !side_a)),
            4 => {
                // p == a: q lies on side c-a, only the diagonal b-q is proper; q == a: only p-c.
                let along_pc = if p == a {
                    false
                } else if q == a {
                    true
                } else {
                    let d = |x: usize, y: usize| {
                        let w = sub(pos(cs, x), pos(cs, y));
                        dot(w, w)
                    };
                    d(p, c) <= d(b, q)
                };
                if along_pc {
                    out.push(([p, b, c], !side_a));
                    out.push(([p, c, q], !side_a));
                } else {
                    out.push(([p, b, q], !side_a));
                    out.push(([b, c, q], !side_a));
                }
            }
            _ => {}
        }
        // A piece that is the whole face (every crossing snapped) keeps the face's own triple.
        for (tri, _) in out.iter_mut() {
            if (0..3).any(|r| [tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]] == t) {
                *tri = t;
            }
        }
        // Floating-point degeneracy guard.
        let cp = cross(sub(v[b], v[a]), sub(v[c], v[a]));
        let cp2 = dot(cp, cp);
        for (tri, _) in &out {
            let [x, y, z] = tri.map(|id| pos(cs, id));
            if dot(cross(sub(y, x), sub(z, x)), cp) <= MIN_AREA_RATIO * cp2 {
                let cand =
                    [e_ab, e_ca].into_iter().map(|e| crossing_of[e]).filter(|&ci| cs[ci].snapped.is_none()).min_by(
                        |&i, &j| {
                            let (ti, tj) = (cs[i].t.min(1.0 - cs[i].t), cs[j].t.min(1.0 - cs[j].t));
                            ti.total_cmp(&tj).then(i.cmp(&j))
                        },
                    );
                if let Some(ci) = cand {
                    return Err(ci);
                }
                // Both crossings snapped: the pieces are proper sub-triangles of the face (or the
                // face itself), so this cannot happen; keep them and let Mesh::new judge.
                break;
            }
        }
        Ok(out)
    };

    // Snap until no piece is degenerate (each round snaps at least one more crossing).
    loop {
        let mut changed = false;
        for &f in &crossed_faces {
            if let Err(ci) = pieces(&crossings, f) {
                let c = &mut crossings[ci];
                let [a, b] = edges[c.edge];
                c.snapped = Some(if c.t <= 0.5 { a } else { b });
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }

    // Final ids of the new vertices.
    let mut vertices = v.to_vec();
    let mut field = u.to_vec();
    let mut final_id = vec![usize::MAX; crossings.len()];
    for (ci, c) in crossings.iter().enumerate() {
        if c.snapped.is_none() {
            final_id[ci] = vertices.len();
            vertices.push(c.point);
            field.push(tau);
        }
    }
    let remap = |id: usize| if id < n { id } else { final_id[id - n] };

    let mut is_crossed = vec![false; faces.len()];
    for &f in &crossed_faces {
        is_crossed[f] = true;
    }
    let cap = faces.len() + 2 * crossed_faces.len();
    let mut new_faces = Vec::with_capacity(cap);
    let mut parent = Vec::with_capacity(cap);
    let mut side = Vec::with_capacity(cap);
    for (f, t) in faces.iter().enumerate() {
        if is_crossed[f] {
            let ps = match pieces(&crossings, f) {
                Ok(ps) => ps,
                Err(_) => unreachable!("snapping loop reached a fixed point"),
            };
            for (tri, s) in ps {
                new_faces.push(tri.map(remap));
                parent.push(f);
                side.push(s);
            }
        } else {
            new_faces.push(*t);
            parent.push(f);
            side.push(above(t[0]));
        }
    }
    let mesh = Mesh::new(vertices, new_faces)?;
    Ok((Refined { mesh, field, parent_face: parent }, side))
}

/// Carries labels on a [`Refined`]'s faces back to the original faces: each original face gets
/// the label covering the largest area among its refined children (ties: the smaller label).
/// An original face with no child gets [`NO_LABEL`].
///
/// Panics if `labels` does not have one label per refined face or a parent face is not below
/// `n_original_faces`.
pub fn labels_to_parent(refined: &Refined, labels: &[usize], n_original_faces: usize) -> Vec<usize> {
    let nf = refined.mesh.n_faces();
    assert_eq!(labels.len(), nf, "labels_to_parent: {} labels for {nf} refined faces", labels.len());
    assert_eq!(refined.parent_face.len(), nf, "labels_to_parent: parent_face has the wrong length");
    let areas = face_areas(&refined.mesh);
    let mut order: Vec<usize> = (0..nf).collect();
    order.sort_unstable_by_key(|&f| (refined.parent_face[f], labels[f]));
    let mut out = vec![NO_LABEL; n_original_faces];
    let mut best_area = vec![f64::NEG_INFINITY; n_original_faces];
    let mut i = 0;
    while i < order.len() {
        let (p, l) = (refined.parent_face[order[i]], labels[order[i]]);
        assert!(p < n_original_faces, "labels_to_parent: parent face {p} out of range ({n_original_faces} faces)");
        let mut area = 0.0;
        while i < order.len() && refined.parent_face[order[i]] == p && labels[order[i]] == l {
            area += areas[order[i]];
            i += 1;
        }
        // Labels come in increasing order per parent: a strict comparison keeps the smaller on ties.
        if area > best_area[p] {
            best_area[p] = area;
            out[p] = l;
        }
    }
    out
}
