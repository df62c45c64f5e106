//! Isolines of a piecewise-linear field: level sets as polylines, chained into components
//! (METHOD.md section 5; the chaining and numbering rules are in `docs/CHOICES.md`).

use crate::error::{HarmsegError, Result};
use crate::mesh::{norm, sub, Mesh, NO_FACE};

/// One connected component of the level set `u = value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Isoline {
    pub value: f64,
    /// Crossing points in chain order; a closed loop does not repeat its first point.
    pub points: Vec<[f64; 3]>,
    /// The crossed mesh edge of each point.
    pub edges: Vec<usize>,
    /// The faces the polyline runs through (one segment each).
    pub faces: Vec<usize>,
    pub closed: bool,
    /// Total length of the polyline's segments.
    pub length: f64,
    /// Index of this component among the level set's components (numbered by lowest face id).
    pub component: usize,
}

/// The candidate values `tau_i = i / (N + 1)`, i = 1..N (METHOD.md 5).
pub fn candidate_values(n: usize) -> Vec<f64> {
    (1..=n).map(|i| i as f64 / (n + 1) as f64).collect()
}

pub(crate) fn check_field(mesh: &Mesh, u: &[f64]) -> Result<()> {
    if u.len() != mesh.n_vertices() {
        return Err(HarmsegError::InvalidParameter(format!(
            "the field has {} values but the mesh has {} vertices",
            u.len(),
            mesh.n_vertices()
        )));
    }
    if let Some(i) = u.iter().position(|x| !x.is_finite()) {
        return Err(HarmsegError::InvalidParameter(format!("the field is not finite at vertex {i}")));
    }
    Ok(())
}

/// All components of the level set `u = value`: in each triangle whose vertices straddle the value
/// (a vertex is above when `u >= value`), one segment between the crossings of its two crossed
/// edges; segments sharing a crossed edge are chained.
pub fn isolines(mesh: &Mesh, u: &[f64], value: f64) -> Result<Vec<Isoline>> {
    check_field(mesh, u)?;
    if !value.is_finite() {
        return Err(HarmsegError::InvalidParameter(format!("isoline value {value} is not finite")));
    }
    Ok(level_set(mesh, u, value))
}

/// [`isolines`] for several values, concatenated in the order of `values`.
pub fn isolines_many(mesh: &Mesh, u: &[f64], values: &[f64]) -> Result<Vec<Isoline>> {
    check_field(mesh, u)?;
    let mut out = Vec::new();
    for &t in values {
        out.extend(isolines(mesh, u, t)?);
    }
    Ok(out)
}

pub(crate) fn level_set(mesh: &Mesh, u: &[f64], tau: f64) -> Vec<Isoline> {
    let v = mesh.vertices();
    let edges = mesh.edges();
    let ef = mesh.edge_faces();
    let fe = mesh.face_edges();
    let above: Vec<bool> = u.iter().map(|&x| x >= tau).collect();
    let crossed = |e: usize| {
        let [a, b] = edges[e];
        above[a] != above[b]
    };
    let point = |e: usize| {
        let [a, b] = edges[e];
        let t = (tau - u[a]) / (u[b] - u[a]);
        let d = sub(v[b], v[a]);
        [v[a][0] + t * d[0], v[a][1] + t * d[1], v[a][2] + t * d[2]]
    };
    // The two crossed edges of a straddling face.
    let face_crossed = |f: usize| -> Option<[usize; 2]> {
        let t = mesh.faces()[f];
        let n_above = above[t[0]] as u8 + above[t[1]] as u8 + above[t[2]] as u8;
        if n_above == 0 || n_above == 3 {
            return None;
        }
        let [e0, e1, e2] = fe[f];
        Some(if !crossed(e0) { [e1, e2] } else if !crossed(e1) { [e0, e2] } else { [e0, e1] })
    };
    let other_face = |e: usize, f: usize| {
        let [a, b] = ef[e];
        let o = if a == f { b } else { a };
        (o != NO_FACE).then_some(o)
    };
    let mut visited = vec![false; mesh.n_faces()];
    let mut out = Vec::new();
    for f0 in 0..mesh.n_faces() {
        if visited[f0] {
            continue;
        }
        let Some([e_back, e_fwd]) = face_crossed(f0) else { continue };
        visited[f0] = true;
        // Walk forward through e_fwd, then (if open) backward through e_back.
        let mut fwd_edges = vec![e_back, e_fwd];
        let mut fwd_faces = vec![f0];
        let mut closed = false;
        let (mut f, mut e) = (f0, e_fwd);
        while let Some(g) = other_face(e, f) {
            if g == f0 {
                closed = true;
                break;
            }
            if visited[g] {
                break;
            }
            visited[g] = true;
            let Some(ce) = face_crossed(g) else { break };
            let next = if ce[0] == e { ce[1] } else { ce[0] };
            fwd_faces.push(g);
            fwd_edges.push(next);
            f = g;
            e = next;
        }
        let (mut all_edges, mut all_faces) = (fwd_edges, fwd_faces);
        if closed {
            all_edges.pop(); // the loop's last edge is its first
        } else {
            let mut back_edges = Vec::new();
            let mut back_faces = Vec::new();
            let (mut f, mut e) = (f0, e_back);
            while let Some(g) = other_face(e, f) {
                if visited[g] {
                    break;
                }
                visited[g] = true;
                let Some(ce) = face_crossed(g) else { break };
                let next = if ce[0] == e { ce[1] } else { ce[0] };
                back_faces.push(g);
                back_edges.push(next);
                f = g;
                e = next;
            }
            back_edges.reverse();
            back_faces.reverse();
            back_edges.extend(all_edges);
            back_faces.extend(all_faces);
            all_edges = back_edges;
            all_faces = back_faces;
        }
        let points: Vec<[f64; 3]> = all_edges.iter().map(|&e| point(e)).collect();
        let mut length: f64 = points.windows(2).map(|w| norm(sub(w[1], w[0]))).sum();
        if closed && points.len() > 1 {
            length += norm(sub(points[0], points[points.len() - 1]));
        }
        out.push(Isoline {
            value: tau,
            points,
            edges: all_edges,
            faces: all_faces,
            closed,
            length,
            component: out.len(),
        });
    }
    out
}
