//! Analytic and property checks of METHOD.md sections 1-7 on generated meshes. The numeric
//! comparison with an independent numpy/scipy implementation lives in the Python tests
//! (`tests/test_reference.py`).

use harmseg::field::stroke_constraints;
use harmseg::mesh::shapes::{grid_plane, tube};
use harmseg::*;
use std::f64::consts::PI;
use std::sync::Arc;

const KINDS: [WeightKind; 3] = [WeightKind::Uniform, WeightKind::Cotangent, WeightKind::Concavity { sigma: 0.5 }];

/// A capped tube with a narrow neck at z = 2 (radius 1 -> 0.45).
fn neck_tube() -> Arc<Mesh> {
    Arc::new(tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp()))
}
fn top(m: &Mesh) -> usize {
    m.n_vertices() - 1
}
fn bottom(m: &Mesh) -> usize {
    m.n_vertices() - 2
}

#[test]
fn laplacian_rows_sum_to_zero() {
    for m in [neck_tube(), Arc::new(grid_plane(7, 5, 2.0, 1.0))] {
        for k in KINDS {
            let l = laplacian(&m, k).unwrap();
            for (i, row) in l.row_iter().enumerate() {
                let s: f64 = row.values().iter().sum();
                assert!(s.abs() < 1e-14, "{k:?}: row {i} sums to {s}");
                assert!(row.col_indices().contains(&i));
            }
        }
    }
}

#[test]
fn weights_have_the_documented_properties() {
    let m = neck_tube();
    let cot = edge_weights(&m, WeightKind::Cotangent).unwrap();
    let t = cot.transpose();
    for (a, b) in cot.triplet_iter().zip(t.triplet_iter()) {
        assert_eq!((a.0, a.1), (b.0, b.1));
        assert!((a.2 - b.2).abs() < 1e-15, "cotangent weights are symmetric");
    }
    let conc = edge_weights(&m, WeightKind::Concavity { sigma: 0.5 }).unwrap();
    assert!(conc.values().iter().all(|&w| w > 0.0 && w <= 1.0));
    // On a flat grid all normals agree: alpha = 0 everywhere, so wn = 1 and k = 0 so wc = 1.
    let flat = edge_weights(&grid_plane(4, 4, 1.0, 1.0), WeightKind::Concavity { sigma: 0.3 }).unwrap();
    assert!(flat.values().iter().all(|&w| (w - 1.0).abs() < 1e-15));
    // Cotangent weight of a diagonal of a right isoceles grid cell: both opposite angles are 90 deg.
    let g = grid_plane(2, 2, 2.0, 2.0);
    let w = edge_weights(&g, WeightKind::Cotangent).unwrap();
    let e = w.get_entry(0, 4).unwrap().into_value();
    assert!(e.abs() < 1e-15, "diagonal of a square: cot 90 = 0, got {e}");
    let e = w.get_entry(4, 5).unwrap().into_value();
    assert!((e - 1.0).abs() < 1e-15, "interior grid edge: (cot 45 + cot 45)/2 = 1, got {e}");
}

#[test]
fn normals_of_a_plane_point_up() {
    for n in vertex_normals(&grid_plane(3, 3, 1.0, 1.0)) {
        assert_eq!(n, [0.0, 0.0, 1.0]);
    }
}

#[test]
fn isoline_on_a_plane_has_the_plane_height() {
    let m = grid_plane(10, 7, 2.0, 1.5);
    let u: Vec<f64> = m.vertices().iter().map(|v| v[0] / 2.0).collect();
    for tau in [0.13, 0.5, 0.77] {
        let lines = isolines(&m, &u, tau).unwrap();
        assert_eq!(lines.len(), 1);
        assert!(!lines[0].closed);
        assert!((lines[0].length - 1.5).abs() < 1e-12, "length {}", lines[0].length);
        assert!(lines[0].points.iter().all(|p| (p[0] - 2.0 * tau).abs() < 1e-12));
    }
}

#[test]
fn linear_field_on_a_tube_gives_evenly_spaced_rings() {
    let (n, r, len) = (16usize, 0.7, 3.0);
    let m = tube(n, 12, len, false, |_| r);
    let u: Vec<f64> = m.vertices().iter().map(|v| v[2] / len).collect();
    let polygon = 2.0 * n as f64 * r * (PI / n as f64).sin();
    let values = harmseg::cut::isolines::candidate_values(15);
    let mut zs = Vec::new();
    for &tau in &values {
        let lines = isolines(&m, &u, tau).unwrap();
        assert_eq!(lines.len(), 1);
        assert!(lines[0].closed);
        assert_eq!(lines[0].points.len(), 2 * n, "a ring crosses the 2n edges of its band");
        let z = lines[0].points[0][2];
        assert!(lines[0].points.iter().all(|p| (p[2] - z).abs() < 1e-12));
        // The ring cuts the triangles of one band: its polygon is the n-gon's (the band's
        // diagonals put points between the n-gon's vertices on straight chords).
        assert!((lines[0].length - polygon).abs() < 1e-12, "{} vs {polygon}", lines[0].length);
        zs.push(z);
    }
    let d: Vec<f64> = zs.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(d.iter().all(|x| (x - len / 16.0).abs() < 1e-12), "spacing {d:?}");
}

#[test]
fn table_1_of_the_paper() {
    let radii = [
        0.329619, 0.291536, 0.263238, 0.241766, 0.224106, 0.209203, 0.197797, 0.191638, 0.192596, 0.199868,
        0.210924, 0.223829, 0.237291,
    ];
    let cen = [
        0.686908, 0.764228, 0.83527, 0.89683, 0.945959, 0.9801994, 0.99778, 0.99778, 0.980199, 0.9459594, 0.89683,
        0.83527, 0.764228,
    ];
    let lam = [0.069181, 0.0145211, -0.0125843, -0.0218866, -0.0251432, -0.0290432, -0.0343168, -0.0376692, -0.0334415];
    let s = score_isolines(&radii, Some(7.5), 2.0).unwrap();
    for i in 0..13 {
        assert!((s.centreness[i] - cen[i]).abs() < 1e-5, "Cen_{}", i + 1);
        assert!((s.score[i] - s.centreness[i] * s.concavity[i]).abs() < 1e-15);
    }
    for i in 0..9 {
        assert!((s.concavity[i] - lam[i]).abs() < 2e-4, "Lam_{}: {} vs {}", i + 1, s.concavity[i], lam[i]);
    }
    assert_eq!(s.chosen, 7, "line 8 is chosen");
    assert!(score_isolines(&[], None, 2.0).is_err());
}

#[test]
fn the_cut_finds_the_neck() {
    let m = neck_tube();
    for formulation in [Formulation::LeastSquares { weight: 1000.0 }, Formulation::Dirichlet] {
        for kind in [WeightKind::Concavity { sigma: 0.5 }, WeightKind::Uniform] {
            let p = Params { kind, formulation, ..Params::paper() };
            let seg = segment(&m, &[vec![top(&m), bottom(&m)]], &p).unwrap();
            assert_eq!(seg.cut.len(), 1);
            let z: f64 = seg.cut[0].points.iter().map(|p| p[2]).sum::<f64>() / seg.cut[0].points.len() as f64;
            assert!((z - 2.0).abs() < 0.2, "{kind:?} {formulation:?}: cut at z = {z}");
            // The start (top) side is label 1 and holds the top apex's faces.
            for (f, t) in m.faces().iter().enumerate() {
                if t.contains(&top(&m)) {
                    assert_eq!(seg.labels[f], 1);
                }
                if t.contains(&bottom(&m)) {
                    assert_eq!(seg.labels[f], 0);
                }
            }
            assert!(seg.field.iter().all(|x| x.is_finite()));
        }
    }
}

#[test]
fn dirichlet_field_obeys_the_maximum_principle() {
    let m = neck_tube();
    let u = harmonic_field(&m, &[vec![top(&m), bottom(&m)]], WeightKind::Uniform, Formulation::Dirichlet).unwrap();
    assert_eq!(u[top(&m)], 1.0);
    assert_eq!(u[bottom(&m)], 0.0);
    assert!(u.iter().all(|&x| (0.0..=1.0).contains(&x)));
}

#[test]
fn cached_solver_matches_a_fresh_one() {
    let m = neck_tube();
    let k = WeightKind::default();
    let f = Formulation::default();
    // A bare solver takes the fresh path; the Segmenter's cached solver keeps a factor and updates.
    let mut solver = FieldSolver::new(&m, k, f).unwrap();
    solver.set_method(SolveMethod::Update);
    let a = vec![vec![top(&m), bottom(&m)]];
    let b = vec![vec![5, 900]];
    let _ = solver.solve(&stroke_constraints(&a)).unwrap();
    // The cached solver kept its numeric base factor: the second stroke was a low-rank update.
    assert!(solver.is_factored(), "the first solve did not keep a base factor: no update path");
    let ub = solver.solve(&stroke_constraints(&b)).unwrap();
    // The fresh path factors the constrained system itself.
    let mut fresh_solver = FieldSolver::new(&m, k, f).unwrap();
    fresh_solver.set_method(SolveMethod::Fresh);
    let fresh = fresh_solver.solve(&stroke_constraints(&b)).unwrap();
    assert!(!fresh_solver.is_factored(), "the fresh path built a base factor");
    let scale = fresh.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let diff = ub.iter().zip(&fresh).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(diff <= 1e-9 * scale, "update vs fresh: {diff:e}");
    // Least squares: the constraints hold to about 1/W^2 of the Laplacian residual.
    assert!((ub[5] - 1.0).abs() < 1e-3 && ub[900].abs() < 1e-3);
}

#[test]
fn successive_cuts_undo_and_redo() {
    // Two necks: at z = 2 and z = 4.
    let m = Arc::new(tube(24, 90, 6.0, true, |z| {
        1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp() - 0.55 * (-((z - 4.0) / 0.35).powi(2)).exp()
    }));
    let (t, b) = (top(&m), bottom(&m));
    let mut s = Segmenter::new(m.clone(), Params::paper()).unwrap();
    let first = s.add_stroke(&[t, b]).unwrap();
    assert_eq!(s.n_parts(), 2);
    assert_eq!(first.labels, s.labels());
    // The second stroke crosses the neck the first cut did not take, inside one part.
    let ring = |z: f64| ((z / 6.0) * 90.0).round() as usize * 24;
    let z_first = first.cut[0].points[0][2];
    let (a, c) = if z_first > 3.0 { (ring(3.0), ring(1.0)) } else { (ring(5.0), ring(3.0)) };
    let second = s.add_stroke(&[a, c]).unwrap();
    assert_eq!(s.n_parts(), 3);
    let mut counts = [0usize; 3];
    for &l in s.labels() {
        counts[l] += 1;
    }
    assert!(counts.iter().all(|&c| c > 500), "three real parts: {counts:?}");
    let z2 = second.cut[0].points[0][2];
    assert!(((z2 - 2.0).abs() < 0.3) || ((z2 - 4.0).abs() < 0.3), "second cut at z = {z2}");
    assert!((z2 - z_first).abs() > 1.0);
    assert!(s.undo());
    assert_eq!(s.n_parts(), 2);
    assert_eq!(s.labels(), first.labels.as_slice());
    assert!(s.redo());
    assert_eq!(s.n_parts(), 3);
    assert!(s.undo() && s.undo());
    assert_eq!(s.n_parts(), 1);
    assert!(!s.undo());
    assert!(s.labels().iter().all(|&l| l == 0));
}

fn expect_mesh_error(v: Vec<[f64; 3]>, f: Vec<[usize; 3]>, word: &str) {
    match Mesh::new(v, f) {
        Err(HarmsegError::InvalidMesh(m)) => assert!(m.contains(word), "message '{m}' lacks '{word}'"),
        other => panic!("expected InvalidMesh containing '{word}', got {other:?}"),
    }
}

#[test]
fn bad_meshes_are_typed_errors() {
    let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    expect_mesh_error(v.clone(), vec![[0, 1, 7]], "out of range");
    let mut nan = v.clone();
    nan[2][1] = f64::NAN;
    expect_mesh_error(nan, vec![[0, 1, 2]], "non-finite");
    expect_mesh_error(v.clone(), vec![[0, 1, 1], [0, 2, 3]], "repeats a vertex");
    let line = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
    expect_mesh_error(line, vec![[0, 1, 2]], "zero area");
    let mut v5 = v.clone();
    v5.push([0.0, -1.0, 0.0]);
    expect_mesh_error(v5, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]], "non-manifold");
    expect_mesh_error(v.clone(), vec![[0, 1, 2]], "unreferenced");
    expect_mesh_error(v.clone(), vec![[0, 1, 2], [2, 1, 0], [0, 1, 3], [0, 2, 3]], "duplicates");
    expect_mesh_error(vec![], vec![], "empty");
}

#[test]
fn bad_strokes_are_typed_errors() {
    let m = neck_tube();
    let n = m.n_vertices();
    let p = Params::paper();
    let cases: Vec<(Vec<Vec<usize>>, &str)> = vec![
        (vec![vec![3, 3]], "same vertex"),
        (vec![vec![3]], "at least 2"),
        (vec![vec![3, n + 10]], "out of range"),
        (vec![vec![top(&m), bottom(&m)], vec![5, top(&m)]], "both"),
        (vec![], "no stroke"),
    ];
    for (strokes, word) in cases {
        match segment(&m, &strokes, &p) {
            Err(HarmsegError::InvalidStroke(msg)) => assert!(msg.contains(word), "'{msg}' lacks '{word}'"),
            other => panic!("{strokes:?}: expected InvalidStroke, got {other:?}"),
        }
    }
    // Two components: a stroke across them.
    let a = tube(8, 4, 1.0, true, |_| 1.0);
    let mut v = a.vertices().to_vec();
    let mut f = a.faces().to_vec();
    let off = v.len();
    v.extend(a.vertices().iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    f.extend(a.faces().iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    let two = Arc::new(Mesh::new(v, f).unwrap());
    assert_eq!(two.n_components(), 2);
    match segment(&two, &[vec![0, off + 3]], &p) {
        Err(HarmsegError::InvalidStroke(msg)) => assert!(msg.contains("different connected components")),
        other => panic!("expected InvalidStroke, got {other:?}"),
    }
    // A stroke on one component of a two-component mesh works (apex to apex of the first
    // tube): the other component's field stays 0 and its faces on the end side.
    let seg = segment(&two, &[vec![off - 1, off - 2]], &p).expect("a stroke along one tube cuts it");
    assert!(seg.field.iter().all(|x| x.is_finite()));
    assert!(seg.field[off..].iter().all(|&x| x.abs() < 1e-9));
    let nf = a.n_faces();
    assert!(seg.labels[..nf].contains(&1) && seg.labels[nf..].iter().all(|&l| l == 0));
    // Bad parameters.
    assert!(matches!(WeightKind::parse("cotan", 0.5), Err(HarmsegError::InvalidParameter(_))));
    assert!(matches!(WeightKind::parse("concavity", -1.0), Err(HarmsegError::InvalidParameter(_))));
    assert!(matches!(Formulation::parse("least_squares", f64::NAN), Err(HarmsegError::InvalidParameter(_))));
    let short = vec![0.0; 3];
    assert!(matches!(isolines(&m, &short, 0.5), Err(HarmsegError::InvalidParameter(_))));
}

#[test]
fn a_stroke_no_isoline_crosses_fails_cleanly() {
    // With a tiny constraint weight the least-squares field is nearly constant, so no candidate
    // level lies between its values at the stroke's ends: a typed Failed, no labels.
    let m = Arc::new(grid_plane(6, 6, 1.0, 1.0));
    let weak = Params { n_isolines: 3, formulation: Formulation::LeastSquares { weight: 1e-6 }, ..Params::paper() };
    match segment(&m, &[vec![0, 48]], &weak) {
        Err(HarmsegError::Failed(msg)) => assert!(msg.contains("isoline"), "{msg}"),
        other => panic!("expected Failed, got {other:?}"),
    }
    // The same stroke with the default weight cuts the plane in two.
    let seg = segment(&m, &[vec![0, 48]], &Params { n_isolines: 3, ..Params::paper() }).unwrap();
    assert!(seg.labels.contains(&1) && seg.labels.contains(&0));
}

#[test]
fn accept_refuses_a_stale_proposal() {
    let m = Arc::new(tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp()));
    let (top, bottom) = (m.n_vertices() - 1, m.n_vertices() - 2);
    let mut s = Segmenter::new(m.clone(), Params::paper()).unwrap();
    let first = s.propose(&[vec![top, bottom]]).unwrap();
    let other = s.propose(&[vec![bottom, top]]).unwrap();
    s.accept(&first).unwrap();
    // `other` was proposed before `first` was accepted: its labels would drop that cut.
    match s.accept(&other) {
        Err(HarmsegError::InvalidParameter(msg)) => assert!(msg.contains("propose it again"), "{msg}"),
        r => panic!("a stale proposal was accepted: {r:?}"),
    }
    assert_eq!(s.n_parts(), 2);
    // After an undo the state is the one it was proposed from again.
    assert!(s.undo());
    s.accept(&other).unwrap();
    assert_eq!(s.n_parts(), 2);
    // A cut of the whole mesh from segment() matches a fresh Segmenter only.
    let seg = segment(&m, &[vec![top, bottom]], &Params::paper()).unwrap();
    assert!(s.accept(&seg).is_err());
    let mut fresh = Segmenter::new(m.clone(), Params::paper()).unwrap();
    fresh.accept(&seg).unwrap();
    assert_eq!(fresh.labels(), &seg.labels[..]);
}
