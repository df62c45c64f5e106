//! Side marks and the snapping cut (issue 19): marks end on their side, the cut can leave the
//! isolines for a boundary that is no isoline, the snapping energy's minimum against brute force,
//! bad marks are typed errors, and marks go through sessions.

mod common;

use harmseg::cut::boundary::{energy, min_cut};
use harmseg::session::Session;
use harmseg::mesh::shapes::{grid_plane, tube};
use harmseg::cut::snap::{snap_cut, snap_graph};
use harmseg::*;
use std::f64::consts::PI;
use std::sync::Arc;

/// A capped tube of radius 1 along z in [0, 6] with a groove on the slanted plane
/// `z = 3 + 1.2 cos(angle)`: the boundary between its two halves is no isoline of a field along
/// the tube (those are rings of constant z). With each face's side of the groove (`true` below).
fn slanted_groove() -> (Arc<Mesh>, Vec<bool>) {
    let (n_around, n_along, len) = (48usize, 120usize, 6.0);
    let groove = |a: f64| 3.0 + 1.2 * a.cos();
    // `shapes::tube` of radius 1 (same ids and faces), its rings pressed in along the groove.
    let plain = tube(n_around, n_along, len, true, |_| 1.0);
    let f = plain.faces().to_vec();
    let mut v = plain.vertices().to_vec();
    for p in v.iter_mut().take(n_around * (n_along + 1)) {
        let r = 1.0 - 0.3 * (-((p[2] - groove(p[1].atan2(p[0]))) / 0.12).powi(2)).exp();
        p[0] *= r;
        p[1] *= r;
    }
    let below: Vec<bool> = f
        .iter()
        .map(|t: &[usize; 3]| {
            let c: Vec<[f64; 3]> = t.iter().map(|&i| v[i]).collect();
            let z = (c[0][2] + c[1][2] + c[2][2]) / 3.0;
            let (x, y) = ((c[0][0] + c[1][0] + c[2][0]) / 3.0, (c[0][1] + c[1][1] + c[2][1]) / 3.0);
            z < groove(y.atan2(x))
        })
        .collect();
    (Arc::new(Mesh::new(v, f).unwrap()), below)
}

/// The vertex of ring `k` nearest the angle `a` on the slanted-groove tube.
fn ring_vertex(k: usize, a: f64) -> usize {
    let j = ((a / (2.0 * PI) * 48.0).round() as usize) % 48;
    k * 48 + j
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let i = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let u = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    i as f64 / u as f64
}

fn side(seg: &Segmentation, label: usize) -> Vec<bool> {
    seg.labels.iter().map(|&l| l == label).collect()
}

/// Every face around one of `vs` has label `label`.
fn faces_around_have(m: &Mesh, labels: &[usize], vs: &[usize], label: usize) -> bool {
    m.faces().iter().enumerate().all(|(f, t)| !t.iter().any(|v| vs.contains(v)) || labels[f] == label)
}

#[test]
fn two_marks_move_the_cut_onto_a_boundary_that_is_no_isoline() {
    let (m, below) = slanted_groove();
    let bottom = m.n_vertices() - 2;
    let top = m.n_vertices() - 1;
    let stroke = vec![vec![bottom, top]];
    // One stroke alone: the cut is an isoline, a ring of nearly constant z, not the groove; the
    // snapping cut moves it only within the field's doubt.
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.boundary = Boundary::AsCut;
    let iou_isoline = iou(&side(&s.propose(&stroke).unwrap(), 1), &below);
    s.boundary = Boundary::snap();
    let alone = s.propose(&stroke).unwrap();
    let iou_alone = iou(&side(&alone, 1), &below);
    for x in [iou_isoline, iou_alone] {
        assert!(x < 0.9, "one stroke alone already follows the slanted groove (IoU {x})");
    }
    // Two clicks: inside where the groove is high (angle 0), outside where it is low (angle pi),
    // each halfway between the isoline and the groove.
    let input = CutInput::new(stroke.clone())
        .with_marks(vec![vec![ring_vertex(70, 0.0)]], vec![vec![ring_vertex(50, PI)]]);
    let marked = s.propose(&input).unwrap();
    let iou_marked = iou(&side(&marked, 1), &below);
    assert!(iou_marked > 0.97, "two marks: IoU with the groove's side {iou_marked} (one stroke: {iou_alone})");
    assert!(iou_marked > iou_alone + 0.05);
}

#[test]
fn a_mark_always_ends_on_its_side_even_far_from_the_isoline() {
    let m = Arc::new(tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp()));
    let (bottom, top) = (m.n_vertices() - 2, m.n_vertices() - 1);
    let stroke = vec![vec![top, bottom]];
    for boundary in [Boundary::AsCut, Boundary::snap(), Boundary::Exact, Boundary::Optimize { levels: 1, eta: 0.5, lambda: 1.0 }] {
        let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
        s.boundary = boundary;
        let plain = s.propose(&stroke).unwrap();
        // Marks on every ring from far below the neck to far above, on both sides.
        for k in [3usize, 10, 20, 27, 33, 40, 50, 57] {
            let v = k * 24 + (k % 24);
            let inside_now = faces_around_have(&m, &plain.labels, &[v], 1);
            let input = if inside_now {
                CutInput::new(stroke.clone()).with_marks(vec![], vec![vec![v]])
            } else {
                CutInput::new(stroke.clone()).with_marks(vec![vec![v]], vec![])
            };
            let seg = s.propose(&input).unwrap();
            let want = if inside_now { 0 } else { 1 };
            assert!(
                faces_around_have(&m, &seg.labels, &[v], want),
                "{boundary:?}: a mark at ring {k} (vertex {v}) does not end on its side {want}"
            );
            // The stroke's ends keep their sides.
            assert!(faces_around_have(&m, &seg.labels, &[top], 1));
            assert!(faces_around_have(&m, &seg.labels, &[bottom], 0));
        }
        // A painted mark (a path of vertices) and several marks at once.
        let path: Vec<usize> = (5..15).map(|k| k * 24 + 3).collect();
        let high: Vec<usize> = (45..52).map(|k| k * 24 + 12).collect();
        let input = CutInput::new(stroke.clone()).with_marks(vec![path.clone()], vec![high.clone(), vec![55 * 24]]);
        let seg = s.propose(&input).unwrap();
        assert!(faces_around_have(&m, &seg.labels, &path, 1), "{boundary:?}: painted inside mark");
        assert!(faces_around_have(&m, &seg.labels, &high, 0), "{boundary:?}: painted outside mark");
        assert!(faces_around_have(&m, &seg.labels, &[55 * 24], 0), "{boundary:?}: outside click");
    }
}

#[test]
fn marks_are_recorded_accepted_undone_and_replayed_from_a_session() {
    let (m, _) = slanted_groove();
    let (bottom, top) = (m.n_vertices() - 2, m.n_vertices() - 1);
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.boundary = Boundary::AsCut;
    let input = CutInput::new(vec![vec![bottom, top]])
        .with_marks(vec![vec![ring_vertex(70, 0.0)]], vec![vec![ring_vertex(50, PI)]]);
    let seg = s.propose(&input).unwrap();
    assert_eq!(seg.inside, input.inside);
    assert_eq!(seg.outside, input.outside);
    s.accept(&seg).unwrap();
    assert_eq!(s.cuts()[0].inside, input.inside);
    assert_eq!(s.cuts()[0].outside, input.outside);
    // Under the isoline's mode a marked cut took the snapping cut, and says so.
    assert_eq!(s.boundary, Boundary::AsCut);
    assert_eq!(s.cuts()[0].boundary, Boundary::snap());
    let labels = s.labels().to_vec();
    let dir = std::env::temp_dir().join(format!("harmseg-marks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.json");
    Session::from_segmenter(None, &s).unwrap().save(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\"inside\"") && text.contains("\"outside\""), "{text}");
    let replayed = Session::load(&path).unwrap().replay_on(m.clone()).unwrap();
    assert_eq!(replayed.labels(), &labels[..]);
    assert_eq!(replayed.cuts()[0].inside, input.inside);
    // Without its marks the same cut gives other labels: the replay used them.
    let mut bare = Segmenter::new(m.clone(), Params::default()).unwrap();
    let plain = bare.propose(&input.strokes).unwrap();
    assert_ne!(plain.labels, labels);
    assert!(s.undo());
    assert!(s.labels().iter().all(|&l| l == 0));
    assert!(s.redo());
    assert_eq!(s.cuts()[0].outside, input.outside);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_marks_are_typed_errors_naming_the_mark_and_change_nothing() {
    let m = Arc::new(tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp()));
    let (bottom, top) = (m.n_vertices() - 2, m.n_vertices() - 1);
    let stroke = vec![vec![top, bottom]];
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    // One accepted cut, then a second part holds the top.
    let first = s.propose(&stroke).unwrap();
    s.accept(&first).unwrap();
    let labels = s.labels().to_vec();
    let n = m.n_vertices();
    let cases: Vec<(CutInput, &str)> = vec![
        (CutInput::new(stroke.clone()).with_marks(vec![vec![n + 5]], vec![]), "inside mark 0"),
        (CutInput::new(stroke.clone()).with_marks(vec![], vec![vec![3], vec![]]), "outside mark 1"),
        (CutInput::new(stroke.clone()).with_marks(vec![vec![100]], vec![vec![7, 100]]), "outside mark 0"),
        (CutInput::new(stroke.clone()).with_marks(vec![vec![bottom]], vec![]), "inside mark 0"),
        (CutInput::new(stroke.clone()).with_marks(vec![], vec![vec![top]]), "outside mark 0"),
    ];
    for (input, name) in cases {
        match s.propose(&input) {
            Err(e @ HarmsegError::InvalidMark(_)) => assert!(e.to_string().contains(name), "{e} does not name {name}"),
            other => panic!("{input:?}: expected an InvalidMark error naming {name}, got {other:?}"),
        }
    }
    // A mark in another part than the cut's: a stroke in the top part, a mark in the bottom one.
    let top_part: Vec<usize> = (0..n)
        .filter(|&v| m.faces().iter().enumerate().all(|(f, t)| !t.contains(&v) || labels[f] == 1))
        .collect();
    let bottom_part: Vec<usize> = (0..n)
        .filter(|&v| m.faces().iter().enumerate().all(|(f, t)| !t.contains(&v) || labels[f] == 0))
        .collect();
    let input = CutInput::new(vec![vec![top, top_part[top_part.len() / 2]]]).with_marks(vec![vec![bottom_part[3]]], vec![]);
    match s.propose(&input) {
        Err(e @ HarmsegError::InvalidMark(_)) => assert!(e.to_string().contains("inside mark 0") && e.to_string().contains("part"), "{e}"),
        other => panic!("a mark in another part: expected InvalidMark, got {other:?}"),
    }
    assert_eq!(s.labels(), &labels[..], "a refused proposal changed the accepted labels");
    assert_eq!(s.n_parts(), 2);
}

#[test]
fn the_snapping_minimum_equals_brute_force_on_small_meshes() {
    // A 4 x 3 grid (24 faces): a field along x with noise, marks in random places.
    let m = grid_plane(4, 3, 1.0, 1.0);
    let mut seed = 7u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let n = m.n_vertices();
    for trial in 0..40 {
        let u: Vec<f64> = m.vertices().iter().map(|p| (p[0] + 0.3 * (rnd() - 0.5)).clamp(0.0, 1.0)).collect();
        let a = (rnd() * n as f64) as usize % n;
        let b = (a + 1 + (rnd() * (n - 1) as f64) as usize) % n;
        let input = CutInput::new(vec![vec![0, n - 1]]).with_marks(
            if a != 0 && a != n - 1 { vec![vec![a]] } else { vec![] },
            if b != 0 && b != n - 1 && b != a { vec![vec![b]] } else { vec![] },
        );
        let p = SnapParams { lambda: 0.2 + rnd(), band: 0.5 + 3.0 * rnd(), reach: 3.0 * rnd(), crease: 1.0, wall: 4.0 };
        let g = snap_graph(&m, &u, 0.5, 0.25, &input, &p).unwrap();
        let k = g.graph.faces.len();
        assert!(k <= 20, "trial {trial}: {k} free faces is too many for brute force");
        let (labels, e) = min_cut(&g.graph);
        let best = (0u32..1 << k)
            .map(|bits| energy(&g.graph, &(0..k).map(|i| bits >> i & 1 == 1).collect::<Vec<_>>()))
            .fold(f64::INFINITY, f64::min);
        assert!((e - best).abs() <= 1e-9 * best.abs().max(1.0), "trial {trial}: min cut {e}, brute force {best}");
        assert!((energy(&g.graph, &labels) - e).abs() < 1e-12);
        // The cut itself honours the marks.
        let start = snap_cut(&m, &u, 0.5, 0.25, &input, &p).unwrap();
        // (A face around both an inside and an outside vertex, a stroke's start counting as
        // inside and its end as outside, has no imposed side.)
        let ins: Vec<usize> = input.inside.iter().flatten().copied().chain([0]).collect();
        let outs: Vec<usize> = input.outside.iter().flatten().copied().chain([n - 1]).collect();
        for (f, t) in m.faces().iter().enumerate() {
            let (i, o) = (ins.iter().any(|v| t.contains(v)), outs.iter().any(|v| t.contains(v)));
            if i && !o {
                assert!(start[f], "trial {trial}: inside face {f} on the end side");
            }
            if o && !i {
                assert!(!start[f], "trial {trial}: outside face {f} on the start side");
            }
        }
    }
}

#[test]
fn snapping_a_first_cut_follows_a_nearby_crease() {
    // The neck tube's field gives the isoline near the neck; snapping lands the cut in the
    // neck's valley: the cut ring's mean radius is at most the isoline's.
    let m = Arc::new(tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp()));
    let (bottom, top) = (m.n_vertices() - 2, m.n_vertices() - 1);
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.boundary = Boundary::snap();
    let seg = s.propose(&[vec![top, bottom]]).unwrap();
    // The boundary between the labels: edges whose two faces differ.
    let mut zs = Vec::new();
    for (e, &[f, g]) in m.edge_faces().iter().enumerate() {
        if g != usize::MAX && seg.labels[f] != seg.labels[g] {
            let [a, b] = m.edges()[e];
            zs.push(0.5 * (m.vertices()[a][2] + m.vertices()[b][2]));
        }
    }
    let z = zs.iter().sum::<f64>() / zs.len() as f64;
    assert!((z - 2.0).abs() < 0.1, "the snapped cut lies at z = {z}, not in the neck at 2");
    assert!(zs.iter().all(|&x| (x - 2.0).abs() < 0.2), "a ragged boundary: {zs:?}");
}

/// A proposal that only changes the marks reuses the last proposal's field and table; it equals
/// a fresh Segmenter's proposal of the same input, and nothing stale is reused when the
/// parameters, the strokes or the part change, or when the marks enter the field.
#[test]
fn a_marks_only_proposal_equals_a_fresh_one() {
    let (m, _) = slanted_groove();
    let (bottom, top) = (m.n_vertices() - 2, m.n_vertices() - 1);
    let stroke = vec![vec![bottom, top]];
    let input = CutInput::new(stroke.clone())
        .with_marks(vec![vec![ring_vertex(70, 0.0)]], vec![vec![ring_vertex(50, PI)]]);
    let same = |a: &Segmentation, b: &Segmentation, what: &str| {
        let differ = a.labels.iter().zip(&b.labels).filter(|(x, y)| x != y).count();
        assert!(a.labels == b.labels, "{what}: {differ} labels differ");
        assert_eq!(a.values, b.values, "{what}: candidates");
        assert_eq!(a.chosen, b.chosen, "{what}: chosen row");
        assert!(a.field == b.field, "{what}: the fields differ");
        assert_eq!((&a.inside, &a.outside), (&b.inside, &b.outside), "{what}: marks");
    };
    let fresh = |params: Params, input: &CutInput| {
        let mut s = Segmenter::new(m.clone(), params).unwrap();
        s.propose(input).unwrap()
    };
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.propose(&stroke).unwrap();
    let reused = s.propose(&input).unwrap();
    same(&reused, &fresh(Params::default(), &input), "marks after their stroke");
    // A picked row of the reused proposal snaps with its marks too.
    let row = s.choose_row(&reused, Some(reused.chosen.saturating_sub(1))).unwrap();
    assert!(faces_around_have(&m, &row.labels, &[ring_vertex(70, 0.0)], 1));
    // Other parameters: a new field and table.
    s.params.n_isolines = 9;
    let p9 = Params { n_isolines: 9, ..Params::default() };
    same(&s.propose(&input).unwrap(), &fresh(p9.clone(), &input), "after changing n_isolines");
    // Marks in the field: they change it, so no reuse between two sets of marks.
    s.params.marks_in_field = true;
    let pf = Params { marks_in_field: true, ..p9.clone() };
    let other = CutInput::new(stroke.clone()).with_marks(vec![vec![ring_vertex(75, 0.0)]], vec![]);
    s.propose(&input).unwrap();
    same(&s.propose(&other).unwrap(), &fresh(pf, &other), "marks in the field");
    // Another part: accept a cut, then the same strokes on the rest.
    s.params = Params::default();
    let cut = s.propose(&input).unwrap();
    s.accept(&cut).unwrap();
    let mut t = Segmenter::new(m.clone(), Params::default()).unwrap();
    let first = t.propose(&input).unwrap();
    t.accept(&first).unwrap();
    let side_stroke = vec![vec![ring_vertex(92, 0.0), ring_vertex(115, PI)]];
    s.propose(&side_stroke).unwrap();
    let again = CutInput::new(side_stroke).with_marks(vec![], vec![vec![ring_vertex(100, 1.0)]]);
    same(&s.propose(&again).unwrap(), &t.propose(&again).unwrap(), "on the rest after a cut");
}

/// A Segmenter accepts, re-scores and re-rows only the cuts it proposed: another Segmenter's on
/// the same mesh (whose labels assume another history) or `segment()`'s are refused.
#[test]
fn a_segmenter_refuses_another_segmenters_proposal() {
    let m = Arc::new(tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp()));
    let (top, bottom) = (m.n_vertices() - 1, m.n_vertices() - 2);
    let mut a = Segmenter::new(m.clone(), Params::default()).unwrap();
    let mut b = Segmenter::new(m.clone(), Params::default()).unwrap();
    let seg = a.propose(&CutInput::new(vec![vec![top, bottom]])).unwrap();
    for e in [b.accept(&seg).unwrap_err(), b.choose_row(&seg, Some(1)).unwrap_err()] {
        assert!(e.to_string().contains("another Segmenter"), "{e}");
    }
    assert_eq!(b.n_parts(), 1);
    // segment()'s cut of another mesh (a copy with the same counts) is refused too.
    let copy = Arc::new((*m).clone());
    let whole = harmseg::segment(&copy, &[vec![top, bottom]], &Params::default()).unwrap();
    assert!(b.accept(&whole).unwrap_err().to_string().contains("another mesh"));
    // Its own proposal, and a row picked from it, are accepted.
    let row = a.choose_row(&seg, Some(seg.chosen)).unwrap();
    a.accept(&row).unwrap();
    assert_eq!(a.n_parts(), 2);
}
