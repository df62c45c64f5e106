//! METHOD.md section 8 through the public API: the optimized boundary follows the chosen isoline
//! more closely than the raw cut (the paper's Fig. 7 claim, measured), the exact split's boundary
//! is the isoline, and the Segmenter applies either to every cut.

use harmseg::mesh::NO_FACE;
use harmseg::mesh::shapes::tube;
use harmseg::eval::metrics;
use harmseg::*;
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

mod common;

/// The refinement's labels carried back to the original mesh by area, independently of the
/// library's carry-back: each original face the refinement covers takes the refined label with
/// the largest share of its area (ties: the smaller label); the other faces keep `before`.
fn carried_back(r: &Refinement, before: &[usize]) -> Vec<usize> {
    let areas = harmseg::mesh::face_areas(&r.mesh);
    let mut per: HashMap<usize, BTreeMap<usize, f64>> = HashMap::new();
    for (f, (&p, &l)) in r.parent_face.iter().zip(&r.labels).enumerate() {
        *per.entry(p).or_default().entry(l).or_insert(0.0) += areas[f];
    }
    let mut out = before.to_vec();
    for (p, by_label) in per {
        let best = by_label.iter().fold((usize::MAX, f64::NEG_INFINITY), |acc, (&l, &a)| if a > acc.1 { (l, a) } else { acc });
        out[p] = best.0;
    }
    out
}


fn fit(m: &Mesh, labels: &[usize], cut: &[Isoline]) -> (f64, f64) {
    metrics::boundary_fit(m, labels, cut).unwrap().expect("a boundary and an isoline")
}

/// The paper's Fig. 7 claim on the teddy, measured (numbers in docs/BOUNDARY.md). What holds
/// with METHOD.md 8.2 as written: the optimized boundary is much shorter, its length close to the
/// isoline's, and density enhancement alone (lambda = 0) brings the cut closer to the isoline.
/// What does not: with lambda = 1 the smoothness term straightens the boundary along the neck's
/// crease, and its midpoints end up farther from the isoline than the raw cut's zigzag.
#[test]
fn optimized_boundary_on_the_teddy() {
    let Some(p) = common::psb("optimized_boundary_on_the_teddy") else { return };
    let mesh = Arc::new(Mesh::load(p.join("off/161.off")).unwrap());
    let seg = segment(&mesh, &[vec![8732, 13695]], &Params::paper()).unwrap();
    let (d0, r0) = fit(&mesh, &seg.labels, &seg.cut);
    let opt = seg.optimize_boundary(1, 0.5, 1.0).unwrap();
    let (d1, r1) = fit(&opt.mesh, &opt.labels, &seg.cut);
    println!("teddy: distance {d0:.5} -> {d1:.5}, length ratio {r0:.4} -> {r1:.4}");
    assert!(r0 > 1.1, "the raw cut zigzags: {r0}");
    assert!((r1 - 1.0).abs() < 0.5 * (r0 - 1.0).abs(), "length ratio {r0} -> {r1}");
    let refined_only = seg.optimize_boundary(1, 0.5, 0.0).unwrap();
    let (d2, _) = fit(&refined_only.mesh, &refined_only.labels, &seg.cut);
    assert!(d2 < 0.6 * d0, "density enhancement alone brings the cut closer: {d0} -> {d2}");
    // The carried-back labels keep the same two parts, nearly the same faces.
    let changed = opt.original_labels.iter().zip(&seg.labels).filter(|(a, b)| a != b).count();
    assert!(changed < mesh.n_faces() / 50, "{changed} faces changed side");
    assert_eq!(opt.labels.len(), opt.mesh.n_faces());
    assert_eq!(opt.parent_face.len(), opt.mesh.n_faces());
    assert_eq!(opt.mesh.n_boundary_edges(), 0, "a closed mesh stays closed");
}

#[test]
fn exact_split_boundary_is_the_isoline() {
    let m = Arc::new(tube(20, 40, 4.0, true, |z| 1.0 - 0.4 * (-((z - 2.0) / 0.5).powi(2)).exp()));
    let seg = segment(&m, &[vec![20 * 38 + 2, 20 * 3 + 11]], &Params::paper()).unwrap();
    let ex = seg.split_exact().unwrap();
    let r = &ex.mesh;
    let v = r.vertices();
    let tau = seg.values[seg.chosen];
    let mut len = 0.0;
    let mut n_edges = 0;
    for (e, ef) in r.edge_faces().iter().enumerate() {
        if ef[1] == NO_FACE || ex.labels[ef[0]] == ex.labels[ef[1]] {
            continue;
        }
        let [a, b] = r.edges()[e];
        // Both ends are on the isoline: the field there is tau.
        assert!((ex.field[a] - tau).abs() < 1e-12 && (ex.field[b] - tau).abs() < 1e-12);
        len += mesh::norm_of(v[a], v[b]);
        n_edges += 1;
    }
    let iso: f64 = seg.cut.iter().map(|l| l.length).sum();
    assert!(n_edges > 0);
    assert!((len - iso).abs() < 1e-12 * iso.max(1.0), "boundary length {len} vs isoline {iso}");
    // Every isoline point is a vertex of the split mesh, bit for bit.
    for l in &seg.cut {
        for p in &l.points {
            assert!(v.iter().any(|q| q == p), "isoline point {p:?} is not a vertex");
        }
    }
    assert_eq!(r.n_boundary_edges(), 0, "a closed mesh stays closed");
}

#[test]
fn segmenter_optimizes_or_splits_every_cut() {
    let m = Arc::new(tube(24, 90, 6.0, true, |z| {
        1.0 - 0.5 * (-((z - 2.0) / 0.4).powi(2)).exp() - 0.5 * (-((z - 4.0) / 0.4).powi(2)).exp()
    }));
    let ring = |z: f64| ((z / 6.0) * 90.0).round() as usize * 24;
    for b in [Boundary::Optimize { levels: 1, eta: 0.5, lambda: 1.0 }, Boundary::Exact] {
        let mut s = Segmenter::new(m.clone(), Params::paper()).unwrap();
        s.boundary = b;
        let first = s.add_stroke(&[ring(5.5) + 1, ring(3.0) + 7]).unwrap();
        let r1 = first.refinement.as_ref().unwrap();
        assert_eq!(s.labels(), carried_back(r1, &vec![0; m.n_faces()]).as_slice(), "{b:?}: the first cut's labels");
        let second = s.add_stroke(&[ring(3.0) + 3, ring(0.5) + 9]).unwrap();
        let r = second.refinement.as_ref().unwrap();
        assert_eq!(s.labels(), carried_back(r, &first.labels).as_slice(), "{b:?}: the second cut's labels");
        assert_eq!(s.n_parts(), 3, "{b:?}");
        let mut counts = [0usize; 3];
        for &l in s.labels() {
            counts[l] += 1;
        }
        assert!(counts.iter().all(|&c| c > 300), "{b:?}: {counts:?}");
        assert!(s.undo());
        assert_eq!(s.labels(), first.labels.as_slice());
    }
}
