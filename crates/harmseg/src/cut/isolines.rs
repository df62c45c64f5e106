//! Isolines of a piecewise-linear field: level sets as polylines, chained into components
//! (METHOD.md section 5; the chaining and numbering rules are in `docs/CHOICES.md`).

use crate::error::{HarmsegError, Result};
use crate::mesh::{norm, sub, Mesh, NO_FACE};
use rustc_hash::FxHashSet;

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
    if let Some(t) = values.iter().find(|t| !t.is_finite()) {
        return Err(HarmsegError::InvalidParameter(format!("isoline value {t} is not finite")));
    }
    Ok(level_sets(mesh, u, values, false).into_iter().flatten().collect())
}

pub(crate) fn level_set(mesh: &Mesh, u: &[f64], tau: f64) -> Vec<Isoline> {
    trace(mesh, u, tau, 0..mesh.n_faces())
}

/// [`level_set`] of each of `taus`, in their order: one pass over the faces finds the faces
/// each level straddles (`min u < tau <= max u` over the face's vertices), then each level is
/// traced from those faces only, in increasing order as [`level_set`] meets them, so the result
/// is the same. With `parallel`, the levels are traced on all cores.
pub(crate) fn level_sets(mesh: &Mesh, u: &[f64], taus: &[f64], parallel: bool) -> Vec<Vec<Isoline>> {
    let mut order: Vec<usize> = (0..taus.len()).collect();
    order.sort_by(|&a, &b| taus[a].total_cmp(&taus[b]));
    let sorted: Vec<f64> = order.iter().map(|&i| taus[i]).collect();
    let faces = mesh.faces();
    let straddled = |range: std::ops::Range<usize>| {
        let mut starts: Vec<Vec<usize>> = vec![Vec::new(); taus.len()];
        for f in range {
            let t = faces[f];
            let (a, b, c) = (u[t[0]], u[t[1]], u[t[2]]);
            let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
            // The levels in (lo, hi]: counted without branches (a binary search's branches
            // mispredict on every face), and most faces straddle none.
            let first = sorted.iter().filter(|&&x| x <= lo).count();
            if sorted.get(first).is_none_or(|&x| x > hi) {
                continue;
            }
            let end = first + sorted[first..].iter().filter(|&&x| x <= hi).count();
            for &k in &order[first..end] {
                starts[k].push(f);
            }
        }
        starts
    };
    if !parallel {
        let starts = straddled(0..faces.len());
        return (0..taus.len()).map(|k| trace(mesh, u, taus[k], starts[k].iter().copied())).collect();
    }
    use rayon::prelude::*;
    // Chunks of faces on all cores; each level's faces stay in increasing order (chunk by chunk).
    let chunk = faces.len().div_ceil(4 * rayon::current_num_threads()).max(1);
    let parts: Vec<Vec<Vec<usize>>> =
        (0..faces.len().div_ceil(chunk)).into_par_iter().map(|c| straddled(c * chunk..((c + 1) * chunk).min(faces.len()))).collect();
    (0..taus.len())
        .into_par_iter()
        .map(|k| trace(mesh, u, taus[k], parts.iter().flat_map(|p| p[k].iter().copied())))
        .collect()
}

/// The level set `u = tau`, its components found from the faces of `starts` (increasing; every
/// face the level straddles among them).
fn trace(mesh: &Mesh, u: &[f64], tau: f64, starts: impl Iterator<Item = usize>) -> Vec<Isoline> {
    let v = mesh.vertices();
    let edges = mesh.edges();
    let ef = mesh.edge_faces();
    let fe = mesh.face_edges();
    let above = |x: usize| u[x] >= tau;
    let crossed = |e: usize| {
        let [a, b] = edges[e];
        above(a) != above(b)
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
        let n_above = above(t[0]) as u8 + above(t[1]) as u8 + above(t[2]) as u8;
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
    // The faces walked so far: only faces the level straddles, a few thousand of a mesh's
    // millions, so a set rather than a flag per face (15 levels cleared 26 MB at 885k vertices).
    let mut visited: FxHashSet<usize> = FxHashSet::default();
    let mut out = Vec::new();
    for f0 in starts {
        if visited.contains(&f0) {
            continue;
        }
        let Some([e_back, e_fwd]) = face_crossed(f0) else { continue };
        visited.insert(f0);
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
            if !visited.insert(g) {
                break;
            }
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
                if !visited.insert(g) {
                    break;
                }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{midpoint_subdivide, tube};

    #[test]
    fn level_sets_in_one_pass_equal_each_level_traced_alone() {
        let m = midpoint_subdivide(&tube(16, 12, 3.0, true, |z| 1.0 + 0.3 * (2.0 * z).sin()));
        // A field with several components per level: a wave along the tube and around it.
        let u: Vec<f64> =
            m.vertices().iter().map(|p| 0.5 + 0.3 * (2.1 * p[2]).sin() + 0.15 * (3.0 * p[1].atan2(p[0])).cos()).collect();
        // Unsorted, repeated, and outside the field's range.
        let taus = [0.6, 0.2, 0.5, 0.5, 0.95, -1.0, 0.35, 0.8];
        for parallel in [false, true] {
            let sets = level_sets(&m, &u, &taus, parallel);
            assert_eq!(sets.len(), taus.len());
            for (set, &tau) in sets.iter().zip(&taus) {
                assert_eq!(set, &level_set(&m, &u, tau), "tau {tau}, parallel {parallel}");
            }
        }
        let components: usize = [0.2, 0.35, 0.5, 0.6, 0.8].iter().map(|&t| level_set(&m, &u, t).len()).sum();
        assert!(components > taus.len(), "the field should give several components per level");
    }
}
