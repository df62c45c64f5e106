//! METHOD.md section 9: the evaluation metrics on its test vectors, hand-computed Cut Discrepancy
//! values, identities, symmetries and error cases.

use harmseg::eval::metrics::{self, Scores};
use harmseg::mesh::shapes;
use harmseg::{HarmsegError, Mesh};

const EST: [usize; 6] = [0, 0, 1, 1, 2, 2];
const REF: [usize; 6] = [0, 1, 3, 2, 2, 2];

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-14, "{what}: got {a}, expected {b}");
}

fn strip6() -> Mesh {
    // 3 x 1 squares, each split in two: 6 triangles of area 1/2.
    let m = shapes::grid_plane(3, 1, 3.0, 1.0);
    assert_eq!(m.n_faces(), 6);
    m
}

fn invalid(r: harmseg::Result<impl std::fmt::Debug>) -> String {
    match r {
        Err(HarmsegError::InvalidParameter(m)) => m,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn method_test_vectors() {
    let mesh = strip6();
    let (hd, rm, rf) = metrics::hamming(&mesh, &EST, &REF).unwrap();
    close(rm, 1.0 / 6.0, "Rm");
    close(rf, 1.0 / 3.0, "Rf");
    close(hd, 0.25, "HD");
    close(metrics::rand_index_error(&EST, &REF).unwrap(), 4.0 / 15.0, "1-RI");
    let (gce, lce) = metrics::consistency_error(&EST, &REF, None).unwrap();
    close(gce, 2.0 / 9.0, "GCE");
    close(lce, 1.0 / 12.0, "LCE");
    // Equal areas: the area version is the same.
    let (gce_a, lce_a) = metrics::consistency_error(&EST, &REF, Some(&[0.5; 6])).unwrap();
    close(gce_a, 2.0 / 9.0, "GCE by area");
    close(lce_a, 1.0 / 12.0, "LCE by area");

    let s = metrics::evaluate(&mesh, &EST, &REF).unwrap();
    close(s.rm, 1.0 / 6.0, "evaluate Rm");
    close(s.rf, 1.0 / 3.0, "evaluate Rf");
    close(s.hd, 0.25, "evaluate HD");
    close(s.rand_index_error, 4.0 / 15.0, "evaluate 1-RI");
    close(s.gce, 2.0 / 9.0, "evaluate GCE");
    close(s.lce, 1.0 / 12.0, "evaluate LCE");
    close(s.gce_area, 2.0 / 9.0, "evaluate GCE by area");
    close(s.lce_area, 1.0 / 12.0, "evaluate LCE by area");
    assert_eq!(s.cd, metrics::cut_discrepancy(&mesh, &EST, &REF).unwrap());
    assert!(s.cd.unwrap() > 0.0);
}

#[test]
fn roles_and_symmetry() {
    let mesh = strip6();
    let (hd1, rm1, rf1) = metrics::hamming(&mesh, &EST, &REF).unwrap();
    let (hd2, rm2, rf2) = metrics::hamming(&mesh, &REF, &EST).unwrap();
    assert_eq!((rm1, rf1), (rf2, rm2));
    assert_eq!(hd1, hd2);
    assert_eq!(metrics::rand_index_error(&EST, &REF).unwrap(), metrics::rand_index_error(&REF, &EST).unwrap());
    assert_eq!(metrics::consistency_error(&EST, &REF, None).unwrap(), metrics::consistency_error(&REF, &EST, None).unwrap());
    assert_eq!(metrics::cut_discrepancy(&mesh, &EST, &REF).unwrap(), metrics::cut_discrepancy(&mesh, &REF, &EST).unwrap());
}

#[test]
fn identical_segmentations_score_zero() {
    let mesh = shapes::tube(12, 8, 3.0, true, |z| 1.0 + 0.2 * z);
    let labels: Vec<usize> = (0..mesh.n_faces()).map(|f| (f * 7 / mesh.n_faces()) % 4).collect();
    let s = metrics::evaluate(&mesh, &labels, &labels).unwrap();
    assert_eq!(
        s,
        Scores { cd: Some(0.0), hd: 0.0, rm: 0.0, rf: 0.0, rand_index_error: 0.0, gce: 0.0, lce: 0.0, gce_area: 0.0, lce_area: 0.0 }
    );
    let mut areas: Vec<f64> = (0..mesh.n_faces()).map(|f| 0.1 + (f % 5) as f64).collect();
    areas[0] = 1e-9;
    assert_eq!(metrics::consistency_error(&labels, &labels, Some(&areas)).unwrap(), (0.0, 0.0));
}

#[test]
fn one_segment_everywhere() {
    let mesh = strip6();
    let one = [0usize; 6];
    let s = metrics::evaluate(&mesh, &one, &one).unwrap();
    assert_eq!(s.cd, None);
    assert_eq!((s.hd, s.rand_index_error, s.gce, s.lce), (0.0, 0.0, 0.0, 0.0));
    // Against a segmentation with cuts: CD undefined either way round.
    assert_eq!(metrics::cut_discrepancy(&mesh, &one, &EST).unwrap(), None);
    assert_eq!(metrics::cut_discrepancy(&mesh, &EST, &one).unwrap(), None);
    // All faces together versus all apart: every pair disagrees; Rm = 5/6 (one face per human
    // segment kept), Rf = 0.
    let apart = [0usize, 1, 2, 3, 4, 5];
    close(metrics::rand_index_error(&one, &apart).unwrap(), 1.0, "1-RI");
    let (hd, rm, rf) = metrics::hamming(&mesh, &apart, &one).unwrap();
    close(rm, 5.0 / 6.0, "Rm");
    close(rf, 0.0, "Rf");
    close(hd, 5.0 / 12.0, "HD");
    // GCE: E(one -> apart) = 5/6 per face, E(apart -> one) = 0: GCE = LCE = 0 (refinement).
    assert_eq!(metrics::consistency_error(&one, &apart, None).unwrap(), (0.0, 0.0));
}

#[test]
fn cut_discrepancy_by_hand() {
    // 2 x 1 squares on [0,2] x [0,1]: vertices j*3+i, faces f0 = (0,1,4), f1 = (0,4,3),
    // f2 = (1,2,5), f3 = (1,5,4).
    let mesh = shapes::grid_plane(2, 1, 2.0, 1.0);
    assert_eq!(mesh.faces(), &[[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]]);
    // a: left square vs right: cut edge (1,4), C1 = {1,4}.
    // b: f0 alone: cut edges (0,4) and (1,4), C2 = {0,1,4}.
    // d(C1 -> C2) = 0 + 0, d(C2 -> C1) = d(0, {1,4}) = 1: sum 1 over 5 cut vertices.
    // Centroids (2/3,1/3), (1/3,2/3), (5/3,1/3), (4/3,2/3), equal areas: centre (1, 1/2),
    // distances sqrt5/6, sqrt17/6, sqrt17/6, sqrt5/6: avgRadius = (sqrt5 + sqrt17) / 12.
    let a = [0, 0, 1, 1];
    let b = [0, 1, 1, 1];
    let avg_radius = (5f64.sqrt() + 17f64.sqrt()) / 12.0;
    let cd = metrics::cut_discrepancy(&mesh, &a, &b).unwrap().unwrap();
    close(cd, 0.2 / avg_radius, "CD");
    assert_eq!(metrics::cut_discrepancy(&mesh, &b, &a).unwrap(), Some(cd));

    // 4 x 1 squares: cuts at x = 1 ({1,6}), x = 2 ({2,7}), x = 3 ({3,8}). Every cut vertex is at
    // path distance 1 (resp. 2) from the other cut: CD(x=1, x=3) = 2 * CD(x=1, x=2).
    let mesh = shapes::grid_plane(4, 1, 4.0, 1.0);
    let cut_at = |x: usize| -> Vec<usize> { (0..8).map(|f| usize::from(f / 2 >= x)).collect() };
    let (c1, c2, c3) = (cut_at(1), cut_at(2), cut_at(3));
    let d12 = metrics::cut_discrepancy(&mesh, &c1, &c2).unwrap().unwrap();
    let d13 = metrics::cut_discrepancy(&mesh, &c1, &c3).unwrap().unwrap();
    // avgRadius of the 4 x 1 strip: centroids x = s + 2/3 (y 1/3) and s + 1/3 (y 2/3) for
    // s = 0..3, centre (2, 1/2).
    let mut r = 0.0;
    for s in 0..4 {
        let s = s as f64;
        r += ((s + 2.0 / 3.0 - 2.0).powi(2) + (1.0f64 / 6.0).powi(2)).sqrt();
        r += ((s + 1.0 / 3.0 - 2.0).powi(2) + (1.0f64 / 6.0).powi(2)).sqrt();
    }
    let avg_radius = r / 8.0;
    close(d12, 1.0 / avg_radius, "CD(x=1, x=2)");
    close(d13, 2.0 / avg_radius, "CD(x=1, x=3)");
    // A diagonal edge (length sqrt 2) is not shorter than the two sides: d((1,1), {3,8}) = 2.
    // Two cuts, one cut: C1 = {1,6,3,8}, C2 = {2,7}: every distance is 1.
    let two: Vec<usize> = (0..8).map(|f| usize::from(f / 2 >= 1) + usize::from(f / 2 >= 3)).collect();
    close(metrics::cut_discrepancy(&mesh, &two, &c2).unwrap().unwrap(), 1.0 / avg_radius, "CD(two cuts, x=2)");
}

#[test]
fn cut_discrepancy_disconnected_is_infinite() {
    // Two separate strips; `a` cuts both, `b` only the first: the second strip's cut vertices of
    // `a` cannot reach C2.
    let mut v = Vec::new();
    let mut f = Vec::new();
    for (k, dy) in [0.0, 5.0].into_iter().enumerate() {
        let base = 6 * k;
        for j in 0..2 {
            for i in 0..3 {
                v.push([i as f64, j as f64 + dy, 0.0]);
            }
        }
        let id = |i: usize, j: usize| base + j * 3 + i;
        for i in 0..2 {
            f.push([id(i, 0), id(i + 1, 0), id(i + 1, 1)]);
            f.push([id(i, 0), id(i + 1, 1), id(i, 1)]);
        }
    }
    let mesh = Mesh::new(v, f).unwrap();
    assert_eq!(mesh.n_components(), 2);
    let a = [0, 0, 1, 1, 2, 2, 3, 3];
    let b = [0, 0, 1, 1, 2, 2, 2, 2];
    assert_eq!(metrics::cut_discrepancy(&mesh, &a, &b).unwrap(), Some(f64::INFINITY));
}

#[test]
fn rand_index_on_a_million_faces_is_exact() {
    let n = 2_000_000usize;
    let one = vec![0usize; n];
    let halves: Vec<usize> = (0..n).map(|f| f % 2).collect();
    let pairs = |k: u128| k * (k - 1) / 2;
    let n128 = n as u128;
    let expected = (pairs(n128) - 2 * pairs(n128 / 2)) as f64 / pairs(n128) as f64;
    assert_eq!(metrics::rand_index_error(&one, &halves).unwrap(), expected);
    assert_eq!(metrics::rand_index_error(&halves, &halves).unwrap(), 0.0);
}

#[test]
fn consistency_by_area_differs_from_counts() {
    // a = {0,1} {2}, b = {0} {1,2}; areas 1, 2, 3.
    // Counts: E12 = (1/2, 1/2, 0), E21 = (0, 1/2, 1/2): GCE = min(1, 1)/3, LCE = (0+1/2+0)/3.
    // Areas: E12 = (2/3, 1/3, 0), E21 = (0, 3/5, 2/5): sums 1 and 1: GCE = 1/3;
    // LCE = (0 + 1/3 + 0) / 3 = 1/9.
    let a = [0, 0, 1];
    let b = [0, 1, 1];
    let (g, l) = metrics::consistency_error(&a, &b, None).unwrap();
    close(g, 1.0 / 3.0, "GCE");
    close(l, 1.0 / 6.0, "LCE");
    let (g, l) = metrics::consistency_error(&a, &b, Some(&[1.0, 2.0, 3.0])).unwrap();
    close(g, 1.0 / 3.0, "GCE by area");
    close(l, 1.0 / 9.0, "LCE by area");
    // Areas 1, 1, 4: E12 = (1/2, 1/2, 0), E21 = (0, 4/5, 1/5): GCE = min(1, 1)/3, LCE = 1/6.
    let (g, l) = metrics::consistency_error(&a, &b, Some(&[1.0, 1.0, 4.0])).unwrap();
    close(g, 1.0 / 3.0, "GCE by area (2)");
    close(l, 1.0 / 6.0, "LCE by area (2)");
    // a = {0} {1,2}, b = {0,1} {2}, areas 3, 1, 1: E12 = (0, 1/2, 1/2), E21 = (1/4, 3/4, 0): sums 1
    // and 1, LCE = (0 + 1/2 + 0) / 3.
    let (g, l) = metrics::consistency_error(&[0, 1, 1], &[0, 0, 1], Some(&[3.0, 1.0, 1.0])).unwrap();
    close(g, 1.0 / 3.0, "GCE by area (3)");
    close(l, 1.0 / 6.0, "LCE by area (3)");
    // a = {0} {1} {2} refines b = {0,1,2}; areas 1, 1, 2: E12 = 0, E21 = (3/4, 3/4, 1/2): both 0.
    let (g, l) = metrics::consistency_error(&[0, 1, 2], &[0, 0, 0], Some(&[1.0, 1.0, 2.0])).unwrap();
    assert_eq!((g, l), (0.0, 0.0));
}

#[test]
fn errors() {
    let mesh = strip6();
    // Wrong lengths.
    let m = invalid(metrics::evaluate(&mesh, &[0, 1, 0], &REF));
    assert!(m.contains("3 labels") && m.contains("6 faces"), "{m}");
    let m = invalid(metrics::hamming(&mesh, &EST, &[0; 7]));
    assert!(m.contains("human") && m.contains("7 labels"), "{m}");
    let m = invalid(metrics::cut_discrepancy(&mesh, &EST, &[0; 5]));
    assert!(m.contains("5 labels"), "{m}");
    let m = invalid(metrics::rand_index_error(&[0, 1], &[0, 1, 1]));
    assert!(m.contains("different numbers of faces"), "{m}");
    invalid(metrics::consistency_error(&[0, 1], &[0], None));
    invalid(metrics::rand_index_error(&[], &[]));
    let m = invalid(metrics::rand_index_error(&[0], &[0]));
    assert!(m.contains("at least 2 faces"), "{m}");
    // Non-contiguous labels.
    let m = invalid(metrics::evaluate(&mesh, &[0, 0, 2, 2, 3, 3], &REF));
    assert!(m.contains("not contiguous") && m.contains("label 1 is unused") && m.contains("benchmark"), "{m}");
    let m = invalid(metrics::evaluate(&mesh, &EST, &[1, 1, 2, 2, 1, 1]));
    assert!(m.contains("human") && m.contains("label 0 is unused"), "{m}");
    let m = invalid(metrics::rand_index_error(&[0, usize::MAX], &[0, 1]));
    assert!(m.contains("not contiguous"), "{m}");
    invalid(metrics::consistency_error(&[0, 5, 0], &[0, 1, 2], None));
    invalid(metrics::cut_discrepancy(&mesh, &EST, &[0, 0, 0, 0, 0, 9]));
    // Bad areas.
    let m = invalid(metrics::consistency_error(&EST, &REF, Some(&[1.0; 5])));
    assert!(m.contains("areas has 5"), "{m}");
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut w = [1.0; 6];
        w[3] = bad;
        let m = invalid(metrics::consistency_error(&EST, &REF, Some(&w)));
        assert!(m.contains("face 3"), "{m}");
    }
}
