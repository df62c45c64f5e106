//! Tests of `harmseg::cut::refine` (METHOD.md 8.1 density enhancement, 8.3 exact split) on generated
//! meshes (a closed capped tube, an open grid) and, when the benchmark folder is present, on the
//! PSB teddy (161.off) with the field of a stroke 8732 -> 13695 and tau = 0.5.

use harmseg::mesh::NO_FACE;
use harmseg::cut::refine::*;
use harmseg::mesh::shapes::{grid_plane, tube};
use harmseg::{harmonic_field, isolines, Formulation, Mesh, WeightKind};
use std::collections::{HashMap, HashSet};
use std::sync::OnceLock;
use std::time::Instant;

mod common;

// ---------------------------------------------------------------------------------------------
// Helpers

fn euler(m: &Mesh) -> i64 {
    m.n_vertices() as i64 - m.edges().len() as i64 + m.n_faces() as i64
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn edge_len(m: &Mesh, e: [usize; 2]) -> f64 {
    dist(m.vertices()[e[0]], m.vertices()[e[1]])
}

fn boundary_length(m: &Mesh) -> f64 {
    m.edges().iter().zip(m.edge_faces()).filter(|(_, f)| f[1] == NO_FACE).map(|(&e, _)| edge_len(m, e)).sum()
}

fn total_area(m: &Mesh) -> f64 {
    face_areas(m).iter().sum()
}

fn face_normal(m: &Mesh, t: [usize; 3]) -> [f64; 3] {
    let v = m.vertices();
    let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

fn bits(p: [f64; 3]) -> [u64; 3] {
    p.map(f64::to_bits)
}

/// A capped tube (closed) with a field that is not aligned with the rings.
fn closed_case() -> (Mesh, Vec<f64>, f64) {
    let m = tube(20, 30, 3.0, true, |z| 1.0 + 0.2 * (2.0 * z).sin());
    let u = m.vertices().iter().map(|p| p[2] / 3.0 + 0.07 * p[0] - 0.05 * p[1] * p[0]).collect();
    (m, u, 0.45)
}

/// An open grid with a wavy field.
fn open_case() -> (Mesh, Vec<f64>, f64) {
    let m = grid_plane(17, 13, 2.0, 1.5);
    let u = m.vertices().iter().map(|p| 0.4 * p[0] + 0.15 * p[1] + 0.1 * (4.0 * p[1]).sin()).collect();
    (m, u, 0.43)
}

/// The PSB teddy with the stroke's field (computed once), or `None` (with the reason printed)
/// when the benchmark folder is absent.
fn teddy_case(test: &str) -> Option<(Mesh, Vec<f64>, f64)> {
    static TEDDY: OnceLock<(Mesh, Vec<f64>)> = OnceLock::new();
    let root = common::psb(test)?;
    let (m, u) = TEDDY.get_or_init(|| {
        let m = Mesh::load(root.join("off/161.off")).expect("161.off loads");
        let u = harmonic_field(&m, &[vec![8732, 13695]], WeightKind::default(), Formulation::default())
            .expect("the teddy's field");
        (m, u)
    });
    Some((m.clone(), u.clone(), 0.5))
}

fn all_cases(test: &str) -> Vec<(&'static str, Mesh, Vec<f64>, f64)> {
    let mut out = Vec::new();
    let (m, u, t) = closed_case();
    out.push(("closed tube", m, u, t));
    let (m, u, t) = open_case();
    out.push(("open grid", m, u, t));
    if let Some((m, u, t)) = teddy_case(test) {
        out.push(("teddy 161", m, u, t));
    }
    out
}

/// Checks shared by both refinements: the original vertices and their field unchanged bit for
/// bit, parents valid with children summing to the parent's area, children oriented like the
/// parent, total area, boundary and Euler characteristic kept.
fn check_common(name: &str, mesh: &Mesh, u: &[f64], r: &Refined) {
    assert_eq!(r.field.len(), r.mesh.n_vertices(), "{name}: field length");
    assert_eq!(r.parent_face.len(), r.mesh.n_faces(), "{name}: parent_face length");
    for (i, (p, &ui)) in mesh.vertices().iter().zip(u).enumerate() {
        assert_eq!(bits(r.mesh.vertices()[i]), bits(*p), "{name}: vertex {i} moved");
        assert_eq!(r.field[i].to_bits(), ui.to_bits(), "{name}: field at old vertex {i} changed");
    }
    let pa = face_areas(mesh);
    let ca = face_areas(&r.mesh);
    let mut sum = vec![0.0; mesh.n_faces()];
    for (f, &p) in r.parent_face.iter().enumerate() {
        assert!(p < mesh.n_faces(), "{name}: parent {p} of face {f} out of range");
        sum[p] += ca[f];
        let np = face_normal(mesh, mesh.faces()[p]);
        let nc = face_normal(&r.mesh, r.mesh.faces()[f]);
        assert!(dot(np, nc) > 0.0, "{name}: face {f} is not oriented like its parent {p}");
    }
    for p in 0..mesh.n_faces() {
        assert!(close(sum[p], pa[p], 1e-12), "{name}: children of face {p} have area {} != {}", sum[p], pa[p]);
    }
    assert!(close(total_area(&r.mesh), total_area(mesh), 1e-12), "{name}: total area changed");
    if mesh.n_boundary_edges() == 0 {
        assert_eq!(r.mesh.n_boundary_edges(), 0, "{name}: a closed mesh must stay closed");
    } else {
        assert!(close(boundary_length(&r.mesh), boundary_length(mesh), 1e-12), "{name}: boundary length changed");
    }
    assert_eq!(euler(&r.mesh), euler(mesh), "{name}: Euler characteristic changed");
    assert_eq!(r.mesh.n_components(), mesh.n_components(), "{name}: components changed");
}

/// One level of `refine_band` from `prev`, checked in detail against the band of `prev`.
fn check_one_level(name: &str, prev: &Mesh, pu: &[f64], tau: f64, r: &Refined) {
    let n = prev.n_vertices();
    check_common(name, prev, pu, r);
    // Each new vertex is the midpoint of one edge of `prev`, its field the mean; no duplicates.
    let mut mid_of: HashMap<[u64; 3], [usize; 2]> = HashMap::new();
    for &[a, b] in prev.edges() {
        let (pa, pb) = (prev.vertices()[a], prev.vertices()[b]);
        let m = [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])];
        mid_of.insert(bits(m), [a, b]);
    }
    let mut parents_of: Vec<HashSet<usize>> = vec![HashSet::new(); r.mesh.n_vertices() - n];
    for (f, t) in r.mesh.faces().iter().enumerate() {
        for &v in t.iter().filter(|&&v| v >= n) {
            parents_of[v - n].insert(r.parent_face[f]);
        }
    }
    let mut used_edges = HashSet::new();
    let mut seen = HashSet::new();
    for i in n..r.mesh.n_vertices() {
        let p = r.mesh.vertices()[i];
        let [a, b] = *mid_of.get(&bits(p)).unwrap_or_else(|| panic!("{name}: new vertex {i} is no edge midpoint"));
        assert!(used_edges.insert([a, b]), "{name}: edge ({a}, {b}) has two midpoint vertices");
        assert!(seen.insert(bits(p)), "{name}: duplicate new vertex position {p:?}");
        let want = 0.5 * (pu[a] + pu[b]);
        assert!((r.field[i] - want).abs() <= 1e-12, "{name}: field at new vertex {i}: {} != {want}", r.field[i]);
        // The midpoint is used by faces on both sides of its edge (shared, not duplicated).
        let e = prev.edge_id(a, b).unwrap();
        let ef = prev.edge_faces()[e];
        let n_sides = if ef[1] == NO_FACE { 1 } else { 2 };
        let users = &parents_of[i - n];
        assert_eq!(users.len(), n_sides, "{name}: midpoint of ({a}, {b}) is used by {} parents", users.len());
    }
    // Children per parent: 4 (red), 2 (green) or 1 (unchanged).
    let b = band(prev, pu, tau);
    let mut children = vec![Vec::new(); prev.n_faces()];
    for (f, &p) in r.parent_face.iter().enumerate() {
        children[p].push(f);
    }
    let red: Vec<bool> = children.iter().map(|c| c.len() == 4).collect();
    let (mut n_red, mut n_green, mut n_same) = (0, 0, 0);
    for p in 0..prev.n_faces() {
        let c = &children[p];
        let red_nbrs = prev.face_neighbours(p).filter(|&g| red[g]).count();
        match c.len() {
            4 => {
                n_red += 1;
                assert!(b[p] || red_nbrs >= 2, "{name}: face {p} is refined without reason");
                // Corners keep the parent's vertices, one each.
                let old: Vec<usize> = c.iter().flat_map(|&f| r.mesh.faces()[f]).filter(|&v| v < n).collect();
                let mut sorted = old.clone();
                sorted.sort_unstable();
                let mut want = prev.faces()[p].to_vec();
                want.sort_unstable();
                assert_eq!(sorted, want, "{name}: red children of {p}");
            }
            2 => {
                n_green += 1;
                assert!(!b[p], "{name}: band face {p} bisected");
                assert_eq!(red_nbrs, 1, "{name}: green face {p} must border exactly one red face");
            }
            1 => {
                n_same += 1;
                assert!(!b[p], "{name}: band face {p} not refined");
                assert!(red_nbrs == 0, "{name}: face {p} borders a refined face but was not split");
                assert_eq!(r.mesh.faces()[c[0]], prev.faces()[p], "{name}: unchanged face {p} differs");
            }
            k => panic!("{name}: face {p} has {k} children"),
        }
    }
    assert_eq!(r.mesh.n_faces(), prev.n_faces() + 3 * n_red + n_green, "{name}: face count");
    assert_eq!(n_red + n_green + n_same, prev.n_faces());
    // No face outside the band and away from it changed.
    let untouched = (0..prev.n_faces()).filter(|&p| !b[p] && prev.face_neighbours(p).all(|g| !red[g])).count();
    assert_eq!(untouched, n_same, "{name}: faces away from the band must be kept");
    assert!(n_red >= b.iter().filter(|&&x| x).count());
}

// ---------------------------------------------------------------------------------------------
// band

#[test]
fn band_is_spanning_faces_and_their_vertex_neighbours() {
    for (name, m, u, tau) in all_cases("band") {
        let b = band(&m, &u, tau);
        assert_eq!(b.len(), m.n_faces());
        let spans = |t: &[usize; 3]| {
            let k = t.iter().filter(|&&v| u[v] >= tau).count();
            k == 1 || k == 2
        };
        let span_verts: HashSet<usize> = m.faces().iter().filter(|t| spans(t)).flatten().copied().collect();
        assert!(!span_verts.is_empty(), "{name}: the level set must cross the mesh");
        for (f, t) in m.faces().iter().enumerate() {
            let want = t.iter().any(|v| span_verts.contains(v));
            assert_eq!(b[f], want, "{name}: band flag of face {f}");
            if spans(t) {
                assert!(b[f]);
            }
        }
        assert!(b.iter().any(|&x| !x), "{name}: the band must not be everything");
    }
    // A level outside the field's range: empty band.
    let (m, u, _) = open_case();
    assert!(band(&m, &u, 10.0).iter().all(|&x| !x));
}

// ---------------------------------------------------------------------------------------------
// refine_band

#[test]
fn refine_band_levels_zero_is_identity() {
    for (name, m, u, tau) in all_cases("refine_band_levels_zero_is_identity") {
        let r = refine_band(&m, &u, tau, 0).unwrap();
        assert!(r.mesh.faces() == m.faces(), "{name}");
        assert!(r.mesh.vertices() == m.vertices(), "{name}");
        assert_eq!(r.field, u, "{name}");
        assert_eq!(r.parent_face, (0..m.n_faces()).collect::<Vec<_>>(), "{name}");
    }
}

#[test]
fn refine_band_one_level() {
    for (name, m, u, tau) in all_cases("refine_band_one_level") {
        let r = refine_band(&m, &u, tau, 1).unwrap();
        assert!(r.mesh.n_faces() > m.n_faces(), "{name}: nothing was refined");
        check_one_level(name, &m, &u, tau, &r);
        println!(
            "{name}: {} -> {} faces, {} -> {} vertices",
            m.n_faces(),
            r.mesh.n_faces(),
            m.n_vertices(),
            r.mesh.n_vertices()
        );
    }
}

#[test]
fn refine_band_several_levels() {
    for (name, m, u, tau) in all_cases("refine_band_several_levels") {
        let mut prev = refine_band(&m, &u, tau, 1).unwrap();
        for levels in 2..=3 {
            let r = refine_band(&m, &u, tau, levels).unwrap();
            let label = format!("{name}, levels = {levels}");
            check_common(&label, &m, &u, &r);
            // Level k is one more level on level k - 1.
            let step = refine_band(&prev.mesh, &prev.field, tau, 1).unwrap();
            assert!(r.mesh.faces() == step.mesh.faces(), "{label}: faces");
            assert!(r.mesh.vertices() == step.mesh.vertices(), "{label}: vertices");
            assert_eq!(r.field, step.field, "{label}: field");
            let composed: Vec<usize> = step.parent_face.iter().map(|&p| prev.parent_face[p]).collect();
            assert_eq!(r.parent_face, composed, "{label}: parent faces");
            check_one_level(&label, &prev.mesh, &prev.field, tau, &step);
            // The linear field does not change: at the isoline's crossings of the old mesh the
            // refined field interpolates to tau as well (the level set lengths agree closely).
            prev = r;
        }
    }
}

#[test]
fn refine_band_keeps_the_isoline() {
    // The refined field is the same piecewise-linear function: the level set is the same curve,
    // so its points on the refined mesh lie on the old level set's segments.
    for (name, m, u, tau) in all_cases("refine_band_keeps_the_isoline") {
        let old = isolines(&m, &u, tau).unwrap();
        let r = refine_band(&m, &u, tau, 2).unwrap();
        let new = isolines(&r.mesh, &r.field, tau).unwrap();
        let l_old: f64 = old.iter().map(|c| c.length).sum();
        let l_new: f64 = new.iter().map(|c| c.length).sum();
        // Within a face the level set is one straight segment; refining inserts points on it.
        assert!(close(l_old, l_new, 1e-9), "{name}: isoline length {l_old} -> {l_new}");
    }
}

#[test]
fn refine_band_outside_the_range_changes_nothing() {
    let (m, u, _) = closed_case();
    let r = refine_band(&m, &u, 5.0, 3).unwrap();
    assert!(r.mesh.faces() == m.faces());
    assert_eq!(r.mesh.n_vertices(), m.n_vertices());
}

#[test]
fn refine_band_rejects_bad_input() {
    let (m, u, _) = open_case();
    assert!(refine_band(&m, &u[1..], 0.5, 1).is_err());
    assert!(refine_band(&m, &u, f64::NAN, 1).is_err());
    assert!(split_exact(&m, &u[1..], 0.5).is_err());
    assert!(split_exact(&m, &u, f64::INFINITY).is_err());
}

// ---------------------------------------------------------------------------------------------
// split_exact

/// The part boundary is the isoline: its new vertices are the isoline's points, the boundary
/// edges are the isoline's segments. Crossings within `SNAP_TOLERANCE` of a vertex (the rule of
/// `split_exact`) use that vertex, which then counts as on the level.
fn check_split(name: &str, m: &Mesh, u: &[f64], tau: f64) {
    let n = m.n_vertices();
    let (r, side) = split_exact(m, u, tau).unwrap();
    check_common(name, m, u, &r);
    assert_eq!(side.len(), r.mesh.n_faces(), "{name}: side length");
    // One new vertex per crossed edge, except the snapped crossings.
    let mut on_level = vec![false; n];
    let mut n_crossed = 0;
    let mut n_snapped = 0;
    let mut snap_dist = 0.0;
    for &[a, b] in m.edges() {
        if (u[a] >= tau) == (u[b] >= tau) {
            continue;
        }
        n_crossed += 1;
        let t = (tau - u[a]) / (u[b] - u[a]);
        if t <= SNAP_TOLERANCE || t >= 1.0 - SNAP_TOLERANCE {
            n_snapped += 1;
            on_level[if t <= SNAP_TOLERANCE { a } else { b }] = true;
            snap_dist += t.min(1.0 - t) * edge_len(m, [a, b]);
        }
    }
    assert_eq!(r.mesh.n_vertices() - n, n_crossed - n_snapped, "{name}: new vertex count");
    for i in n..r.mesh.n_vertices() {
        assert_eq!(r.field[i], tau, "{name}: field at new vertex {i}");
    }
    let level = |v: usize| v >= n || on_level[v];
    // Every face on one side.
    for (f, t) in r.mesh.faces().iter().enumerate() {
        for &v in t.iter().filter(|&&v| !level(v)) {
            if side[f] {
                assert!(u[v] >= tau, "{name}: face {f} on the >= side has vertex {v} below");
            } else {
                assert!(u[v] < tau, "{name}: face {f} on the < side has vertex {v} above");
            }
        }
    }
    // The part boundary is made of edges between vertices on the level, and every edge between
    // two new vertices is on it.
    let mut boundary_len = 0.0;
    let mut n_boundary = 0;
    for (e, (&[a, b], ef)) in r.mesh.edges().iter().zip(r.mesh.edge_faces()).enumerate() {
        let is_cut = ef[1] != NO_FACE && side[ef[0]] != side[ef[1]];
        if a >= n && b >= n {
            assert!(is_cut, "{name}: edge {e} ({a}, {b}) joins new vertices but is no cut");
        }
        if is_cut {
            assert!(level(a) && level(b), "{name}: cut edge {e} ({a}, {b}) leaves the isoline");
            boundary_len += edge_len(&r.mesh, [a, b]);
            n_boundary += 1;
        }
    }
    // The new vertices are the isoline's points.
    let iso = isolines(m, u, tau).unwrap();
    let points: Vec<[f64; 3]> = iso.iter().flat_map(|c| c.points.iter().copied()).collect();
    assert_eq!(points.len(), n_crossed, "{name}: isoline point count");
    let mut matched = vec![false; points.len()];
    for i in n..r.mesh.n_vertices() {
        let p = r.mesh.vertices()[i];
        let k = (0..points.len())
            .find(|&k| !matched[k] && dist(points[k], p) <= 1e-12)
            .unwrap_or_else(|| panic!("{name}: new vertex {i} at {p:?} is no isoline point"));
        matched[k] = true;
    }
    let iso_len: f64 = iso.iter().map(|c| c.length).sum();
    if n_snapped == 0 {
        let iso_segments: usize = iso.iter().map(|c| c.faces.len()).sum();
        assert_eq!(n_boundary, iso_segments, "{name}: boundary edge count");
    }
    assert!(
        (boundary_len - iso_len).abs() <= 1e-12 * iso_len + 2.0 * snap_dist,
        "{name}: boundary length {boundary_len} != isoline {iso_len}"
    );
    // Three pieces per crossed face without snapping.
    if n_snapped == 0 {
        let n_crossed_faces = m
            .faces()
            .iter()
            .filter(|t| {
                let k = t.iter().filter(|&&v| u[v] >= tau).count();
                k == 1 || k == 2
            })
            .count();
        assert_eq!(r.mesh.n_faces(), m.n_faces() + 2 * n_crossed_faces, "{name}: face count");
    }
    println!(
        "{name}: {n_crossed} crossed edges, {n_snapped} snapped, {} new vertices, boundary {boundary_len:.9} \
         (isoline {iso_len:.9})",
        r.mesh.n_vertices() - n
    );
}

#[test]
fn split_exact_follows_the_isoline() {
    for (name, m, u, tau) in all_cases("split_exact_follows_the_isoline") {
        check_split(name, &m, &u, tau);
    }
}

#[test]
fn split_exact_after_refine_band() {
    for (name, m, u, tau) in all_cases("split_exact_after_refine_band") {
        let r = refine_band(&m, &u, tau, 2).unwrap();
        check_split(&format!("{name} refined twice"), &r.mesh, &r.field, tau);
    }
}

#[test]
fn split_exact_uses_the_shorter_diagonal() {
    let (m, u, tau) = open_case();
    let n = m.n_vertices();
    let (r, _) = split_exact(&m, &u, tau).unwrap();
    let v = r.mesh.vertices();
    let mut children = vec![Vec::new(); m.n_faces()];
    for (f, &p) in r.parent_face.iter().enumerate() {
        children[p].push(f);
    }
    let mut checked = 0;
    for c in children.iter().filter(|c| c.len() == 3) {
        // The two quad pieces share the diagonal, an edge with one old and one new end (the lone
        // triangle shares only the new-new isoline segment with a quad piece).
        let pieces: Vec<[usize; 3]> = c.iter().map(|&f| r.mesh.faces()[f]).collect();
        let mut best: Option<(f64, f64)> = None;
        for i in 0..3 {
            for j in (i + 1)..3 {
                let (s, t) = (pieces[i], pieces[j]);
                let shared: Vec<usize> = s.iter().copied().filter(|x| t.contains(x)).collect();
                if shared.len() != 2 {
                    continue;
                }
                let (x, y) = (shared[0], shared[1]);
                if (x >= n) == (y >= n) {
                    continue; // the isoline segment (new-new), not the diagonal
                }
                // The other diagonal joins the two unshared corners.
                let sx = *s.iter().find(|z| !shared.contains(z)).unwrap();
                let tx = *t.iter().find(|z| !shared.contains(z)).unwrap();
                best = Some((dist(v[x], v[y]), dist(v[sx], v[tx])));
            }
        }
        let (used, other) = best.expect("a quad diagonal");
        assert!(used <= other, "diagonal {used} is longer than the other {other}");
        checked += 1;
    }
    assert!(checked > 10);
}

#[test]
fn split_exact_reuses_vertices_on_the_level() {
    // Field = ring index / n_along exactly: tau = 0.5 is met at the vertices of ring 15.
    let (na, nl) = (16, 30);
    let m = tube(na, nl, 3.0, true, |_| 1.0);
    let n = m.n_vertices();
    let u: Vec<f64> = (0..n)
        .map(|i| {
            if i == n - 2 {
                -0.1
            } else if i == n - 1 {
                1.1
            } else {
                (i / na) as f64 / nl as f64
            }
        })
        .collect();
    let tau = 0.5;
    assert!(u.contains(&tau));
    let (r, side) = split_exact(&m, &u, tau).unwrap();
    check_common("ring hit", &m, &u, &r);
    assert_eq!(r.mesh.n_vertices(), n, "no new vertex: every crossing is at a ring vertex");
    assert!(r.mesh.faces() == m.faces(), "every face is kept whole");
    for (f, t) in r.mesh.faces().iter().enumerate() {
        for &v in t {
            assert!(if side[f] { u[v] >= tau } else { u[v] <= tau }, "face {f}");
        }
    }
    // The part boundary is ring 15, as long as the isoline.
    let mut len = 0.0;
    for (&[a, b], ef) in r.mesh.edges().iter().zip(r.mesh.edge_faces()) {
        if ef[1] != NO_FACE && side[ef[0]] != side[ef[1]] {
            assert!(u[a] == tau && u[b] == tau);
            len += edge_len(&r.mesh, [a, b]);
        }
    }
    let iso: f64 = isolines(&m, &u, tau).unwrap().iter().map(|c| c.length).sum();
    assert!(close(len, iso, 1e-12), "{len} vs {iso}");

    // A generic field with tau equal to one vertex's value: mixed reuse and new vertices.
    let (m, u0, _) = open_case();
    let tau = u0[100];
    let (r, side) = split_exact(&m, &u0, tau).unwrap();
    check_common("vertex hit", &m, &u0, &r);
    let nn = m.n_vertices();
    let on_level = |v: usize| v >= nn || r.field[v] == tau;
    for (f, t) in r.mesh.faces().iter().enumerate() {
        for &v in t {
            assert!(if side[f] { r.field[v] >= tau } else { r.field[v] <= tau }, "face {f}");
        }
    }
    let mut len = 0.0;
    for (&[a, b], ef) in r.mesh.edges().iter().zip(r.mesh.edge_faces()) {
        if ef[1] != NO_FACE && side[ef[0]] != side[ef[1]] {
            assert!(on_level(a) && on_level(b));
            len += edge_len(&r.mesh, [a, b]);
        }
    }
    let iso: f64 = isolines(&m, &u0, tau).unwrap().iter().map(|c| c.length).sum();
    assert!(close(len, iso, 1e-12), "{len} vs {iso}");
}

#[test]
fn split_exact_snaps_near_hits() {
    // Field = column index, tau just above column 3: every crossing is 1e-13 from column 3.
    let m = grid_plane(8, 5, 8.0, 5.0);
    let u: Vec<f64> = m.vertices().iter().map(|p| p[0]).collect();
    let tau = 3.0 + 1e-13;
    let (r, side) = split_exact(&m, &u, tau).unwrap();
    check_common("near hit", &m, &u, &r);
    assert_eq!(r.mesh.n_vertices(), m.n_vertices(), "crossings snap to column 3");
    let mut len = 0.0;
    for (&[a, b], ef) in r.mesh.edges().iter().zip(r.mesh.edge_faces()) {
        if ef[1] != NO_FACE && side[ef[0]] != side[ef[1]] {
            assert!(u[a] == 3.0 && u[b] == 3.0, "boundary edge ({a}, {b}) off column 3");
            len += edge_len(&r.mesh, [a, b]);
        }
    }
    assert!(close(len, 5.0, 1e-12));
    for (f, t) in r.mesh.faces().iter().enumerate() {
        for &v in t {
            assert!(if side[f] { u[v] >= 3.0 } else { u[v] <= 3.0 }, "face {f}");
        }
    }

    // One crossing of a triangle snapped to its lone vertex, the other not: the quad's corner
    // lies on its side, so only one diagonal is proper. Both orientations.
    let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let u = vec![0.5 + 1e-12, -0.5, 0.5 - 1e-4];
    for face in [[0, 1, 2], [0, 2, 1]] {
        let m = Mesh::new(v.clone(), vec![face]).unwrap();
        let (r, side) = split_exact(&m, &u, 0.5).unwrap();
        check_common("snapped lone vertex", &m, &u, &r);
        assert_eq!(r.mesh.n_vertices(), 4, "one new vertex on edge (0, 2)");
        assert_eq!(r.mesh.n_faces(), 2);
        assert!(side.iter().all(|&s| !s), "the lone side collapsed onto vertex 0");
        let p = r.mesh.vertices()[3];
        assert!(p[0] == 0.0 && p[1] > 0.0 && p[1] < 1e-6);
    }

    // A crossing that is not within SNAP_TOLERANCE but rounds onto its vertex (coordinates far
    // from the origin): the degenerate piece makes it snap.
    let o = 1e6;
    let v = vec![[o, o, o], [o + 1e-3, o, o], [o, o + 1e-3, o]];
    let m = Mesh::new(v, vec![[0, 1, 2]]).unwrap();
    let u = vec![1.0, 0.0, 0.0];
    let tau = 1.0 - 1e-8;
    let (r, side) = split_exact(&m, &u, tau).unwrap();
    check_common("far from the origin", &m, &u, &r);
    assert_eq!(r.mesh.n_vertices(), 3);
    assert!(r.mesh.faces() == m.faces());
    assert_eq!(side, vec![false]);
}

#[test]
fn split_exact_outside_the_range_changes_nothing() {
    let (m, u, _) = closed_case();
    let (r, side) = split_exact(&m, &u, -3.0).unwrap();
    assert!(r.mesh.faces() == m.faces());
    assert!(side.iter().all(|&s| s));
    let (r, side) = split_exact(&m, &u, 3.0).unwrap();
    assert_eq!(r.mesh.n_vertices(), m.n_vertices());
    assert!(side.iter().all(|&s| !s));
}

// ---------------------------------------------------------------------------------------------
// face_areas, labels_to_parent

#[test]
fn face_areas_of_a_grid() {
    let m = grid_plane(3, 2, 3.0, 4.0);
    for a in face_areas(&m) {
        assert!((a - 1.0).abs() < 1e-15);
    }
}

#[test]
fn labels_to_parent_takes_the_majority_area() {
    // Two squares' worth of faces refined 1-to-4 (all in the band): four equal children each.
    let m = grid_plane(1, 1, 1.0, 1.0);
    let u: Vec<f64> = m.vertices().iter().map(|p| p[0]).collect();
    let r = refine_band(&m, &u, 0.5, 1).unwrap();
    assert_eq!(r.mesh.n_faces(), 8);
    let mut labels = vec![0; 8];
    let pf = &r.parent_face;
    let kids = |p: usize| (0..8).filter(move |&f| pf[f] == p);
    for (k, f) in kids(0).enumerate() {
        labels[f] = [2, 2, 1, 1][k]; // tie between 1 and 2: the smaller
    }
    for (k, f) in kids(1).enumerate() {
        labels[f] = [0, 3, 3, 3][k];
    }
    assert_eq!(labels_to_parent(&r, &labels, 2), vec![1, 3]);

    // Unequal areas: one triangle cut at x = 0.8 (u = x): the lone corner (area 0.02) against the
    // quad's two pieces.
    let m = Mesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).unwrap();
    let u = vec![0.0, 1.0, 0.0];
    let (r, side) = split_exact(&m, &u, 0.8).unwrap();
    assert_eq!(r.mesh.n_faces(), 3);
    let a = face_areas(&r.mesh);
    let lone = side.iter().position(|&s| s).unwrap();
    assert!((a[lone] - 0.02).abs() < 1e-15);
    let by_side: Vec<usize> = side.iter().map(|&s| s as usize).collect();
    assert_eq!(labels_to_parent(&r, &by_side, 1), vec![0]);
    // Lone corner 5, quad pieces 7 and 4: the larger quad piece wins.
    let quad: Vec<usize> = (0..3).filter(|&f| f != lone).collect();
    let (big, small) = if a[quad[0]] >= a[quad[1]] { (quad[0], quad[1]) } else { (quad[1], quad[0]) };
    let mut labels = vec![0; 3];
    labels[lone] = 5;
    labels[big] = 7;
    labels[small] = 4;
    assert_eq!(labels_to_parent(&r, &labels, 1), vec![7]);
    // Lone corner and the small piece together outweigh the big piece only if their area does.
    labels[small] = 5;
    let want = if a[lone] + a[small] > a[big] { 5 } else { 7 };
    assert_eq!(labels_to_parent(&r, &labels, 1), vec![want]);
    // A parent without children gets NO_LABEL.
    assert_eq!(labels_to_parent(&r, &labels, 2)[1], NO_LABEL);
}

// ---------------------------------------------------------------------------------------------
// Speed (run with `cargo test --release -p harmseg --test refine -- --ignored --nocapture`)

#[test]
#[ignore]
fn speed_one_million_faces() {
    let t0 = Instant::now();
    let m = grid_plane(708, 708, 1.0, 1.0);
    println!("grid: {} faces in {:?}", m.n_faces(), t0.elapsed());
    // Circles of radius 1/6, 2/6 and (clipped) 3/6: about 20k band faces.
    let u: Vec<f64> = m
        .vertices()
        .iter()
        .map(|p| 0.5 + 0.5 * (6.0 * std::f64::consts::PI * ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)).sqrt()).sin())
        .collect();
    let tau = 0.5 + 1e-7;
    let b = band(&m, &u, tau);
    println!("band: {} faces", b.iter().filter(|&&x| x).count());
    let t = Instant::now();
    let _ = Mesh::new(m.vertices().to_vec(), m.faces().to_vec()).unwrap();
    println!("Mesh::new alone: {:?}", t.elapsed());
    let t = Instant::now();
    let r = refine_band(&m, &u, tau, 1).unwrap();
    println!("refine_band, 1 level: {:?} ({} faces)", t.elapsed(), r.mesh.n_faces());
    let t = Instant::now();
    let r2 = refine_band(&m, &u, tau, 2).unwrap();
    println!("refine_band, 2 levels: {:?} ({} faces)", t.elapsed(), r2.mesh.n_faces());
    let t = Instant::now();
    let (s, _) = split_exact(&m, &u, tau).unwrap();
    println!("split_exact: {:?} ({} faces)", t.elapsed(), s.mesh.n_faces());
    let t = Instant::now();
    let labels: Vec<usize> = (0..r.mesh.n_faces()).map(|f| f % 3).collect();
    let _ = labels_to_parent(&r, &labels, m.n_faces());
    println!("labels_to_parent: {:?}", t.elapsed());
}
