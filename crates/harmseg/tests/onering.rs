//! The one-ring route (`harmseg::field::onering`, issue 8 item 4) against the exact two-ring direct
//! solve: the same least-squares field to rounding and the same cut (chosen isoline, >= 99.9%
//! identical labels) on PSB 161 subdivided once (55k vertices, 1-to-4 midpoint subdivision made
//! here), on small meshes with several strokes and components, for the symmetric weight kinds.

use harmseg::cut::cut_of_field;
use harmseg::field::{stroke_constraints, FieldSolver, Formulation, SolveMethod};
use harmseg::field::onering::OneRingSolver;
use harmseg::mesh::shapes::{grid_plane, tube};
use harmseg::{Mesh, Params, WeightKind};
use std::path::PathBuf;
use std::sync::Arc;

mod common;

fn exact(mesh: &Mesh, kind: WeightKind, cons: &[(usize, f64)], weight: f64) -> Vec<f64> {
    let mut s = FieldSolver::new(mesh, kind, Formulation::LeastSquares { weight }).unwrap();
    s.set_method(SolveMethod::Update);
    s.solve(cons).unwrap()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn one_ring_equals_two_ring_on_small_meshes() {
    let plane = grid_plane(30, 20, 3.0, 2.0);
    let t = tube(24, 40, 4.0, true, |t| 1.0 + 0.3 * (6.0 * t).sin());
    // Two components: a stroke on the first only (the second gets 0), then one on each.
    let (two, off) = common::two_components();
    let cases: Vec<(&Mesh, Vec<Vec<usize>>)> = vec![
        (&plane, vec![vec![3, 500]]),
        (&plane, vec![vec![3, 500], vec![40, 610]]),
        (&t, vec![vec![10, 900], vec![10, 950]]),
        (&two, vec![vec![5, 300]]),
        (&two, vec![vec![5, 300], vec![off + 3, off + 150]]),
    ];
    for kind in [WeightKind::Uniform, WeightKind::Cotangent] {
        for (mesh, strokes) in &cases {
            for weight in [1000.0, 10.0] {
                let cons = stroke_constraints(strokes);
                let e = exact(mesh, kind, &cons, weight);
                // The default: one refinement step below NO_REFINE_FROM vertices.
                let s = OneRingSolver::new(mesh, kind).unwrap();
                let u = s.solve(&cons, weight).unwrap();
                let d = max_diff(&u, &e);
                assert!(d < 1e-9, "{kind:?} {strokes:?} W={weight}: max |u - exact| = {d:e}");
            }
        }
    }
}

#[test]
fn one_ring_refuses_asymmetric_weights() {
    let plane = grid_plane(10, 10, 1.0, 1.0);
    let bumpy = Mesh::new(
        plane.vertices().iter().map(|p| [p[0], p[1], 0.1 * (5.0 * p[0]).sin() * (3.0 * p[1]).cos()]).collect(),
        plane.faces().to_vec(),
    )
    .unwrap();
    assert!(OneRingSolver::new(&bumpy, WeightKind::Concavity { sigma: 0.5 }).is_err());
}

/// PSB 161 subdivided once (55,298 vertices): the field to 1e-7 and the same cut for two strokes.
#[test]
fn one_ring_keeps_the_cut_on_subdivided_161() {
    let Some(root) = common::psb("one_ring_keeps_the_cut_on_subdivided_161") else { return };
    let mesh = Arc::new(harmseg::mesh::shapes::midpoint_subdivide(&Mesh::load(root.join("off/161.off")).unwrap()));
    assert_eq!(mesh.n_vertices(), 55_298);
    let params = Params { kind: WeightKind::Cotangent, ..Params::paper() };
    let Formulation::LeastSquares { weight } = params.formulation else { unreachable!() };
    let solver = OneRingSolver::new(&mesh, params.kind).unwrap();
    for stroke in [vec![8732, 13695], vec![1200, 7000]] {
        let strokes = vec![stroke];
        let cons = stroke_constraints(&strokes);
        let e = exact(&mesh, params.kind, &cons, weight);
        let u = solver.solve(&cons, weight).unwrap();
        let d = max_diff(&u, &e);
        assert!(d < 1e-7, "{strokes:?}: max |u - exact| = {d:e}");
        let se = cut_of_field(&mesh, e, &strokes, &params).unwrap();
        let so = cut_of_field(&mesh, u, &strokes, &params).unwrap();
        assert_eq!(se.chosen, so.chosen, "{strokes:?}: chosen isoline");
        let same = se.labels.iter().zip(&so.labels).filter(|(a, b)| a == b).count();
        assert!(same as f64 >= 0.999 * se.labels.len() as f64, "{strokes:?}: {same} of {} labels", se.labels.len());
    }
}

/// The Segmenter's route (`SolveMethod::route`): `Auto` takes the one-ring factor from its
/// threshold for the least-squares field with symmetric weights, the two-ring update otherwise;
/// `OneRing` asked for by name refuses what it cannot solve. The one-ring route gives the two-ring
/// route's field to 1e-9 and its cut, through proposals and an accepted cut (a submesh part).
#[test]
fn the_segmenter_routes_by_method_threshold_weights_and_formulation() {
    use harmseg::Segmenter;
    let t = Arc::new(tube(24, 60, 6.0, true, |t| 1.0 - 0.4 * (-((t - 0.5) / 0.08).powi(2)).exp()));
    let n = t.n_vertices();
    let (top, bottom) = (5, n - 5);
    let route = |method: SolveMethod, from: usize, params: Params| {
        let mut s = Segmenter::new(t.clone(), params).unwrap();
        s.set_solve_method(method);
        s.set_one_ring_from(from);
        s.propose(&[vec![top, bottom]]).map(|_| s.last_route().unwrap())
    };
    let cot = Params::default();
    assert_eq!(cot.kind, WeightKind::Cotangent);
    assert_eq!(route(SolveMethod::Auto, n, cot.clone()).unwrap(), SolveMethod::OneRing);
    assert_eq!(route(SolveMethod::Auto, n + 1, cot.clone()).unwrap(), SolveMethod::Update);
    let uniform = Params { kind: WeightKind::Uniform, ..Params::default() };
    assert_eq!(route(SolveMethod::Auto, 0, uniform).unwrap(), SolveMethod::OneRing);
    let paper = Params::paper();
    assert_eq!(route(SolveMethod::Auto, 0, paper.clone()).unwrap(), SolveMethod::Update);
    let dirichlet = Params { formulation: Formulation::Dirichlet, ..Params::default() };
    assert_eq!(route(SolveMethod::Auto, 0, dirichlet.clone()).unwrap(), SolveMethod::Update);
    assert_eq!(route(SolveMethod::Fresh, 0, cot.clone()).unwrap(), SolveMethod::Fresh);
    for refused in [paper, dirichlet] {
        let e = route(SolveMethod::OneRing, 0, refused).unwrap_err();
        assert!(e.to_string().contains("one-ring"), "{e}");
    }
    // The default threshold keeps the default on small meshes.
    assert_eq!(Segmenter::new(t.clone(), cot.clone()).unwrap().one_ring_from(), harmseg::field::ONE_RING_FROM);

    // Same fields and cuts on both routes, before and after an accepted cut.
    let mut a = Segmenter::new(t.clone(), cot.clone()).unwrap();
    a.set_one_ring_from(0);
    let mut b = Segmenter::new(t.clone(), cot).unwrap();
    b.set_solve_method(SolveMethod::Update);
    let (x, y) = (a.propose(&[vec![top, bottom]]).unwrap(), b.propose(&[vec![top, bottom]]).unwrap());
    assert!(max_diff(&x.field, &y.field) < 1e-9, "{:e}", max_diff(&x.field, &y.field));
    assert_eq!((x.chosen, &x.labels), (y.chosen, &y.labels));
    a.accept(&x).unwrap();
    b.accept(&y).unwrap();
    // The second stroke within the part holding the tube's bottom end.
    let part = b.labels()[t.faces().iter().position(|f| f.contains(&bottom)).unwrap()];
    let mut inside: Vec<usize> =
        t.faces().iter().zip(b.labels()).filter(|(_, &l)| l == part).flat_map(|(f, _)| f.iter().copied()).collect();
    inside.sort_by(|&i, &j| t.vertices()[i][2].partial_cmp(&t.vertices()[j][2]).unwrap());
    inside.dedup();
    let (p, q) = (inside[inside.len() / 3], inside[inside.len() - 3]);
    let (x, y) = (a.propose(&[vec![p, q]]).unwrap(), b.propose(&[vec![p, q]]).unwrap());
    assert_eq!(a.last_route(), Some(SolveMethod::OneRing));
    assert_eq!(b.last_route(), Some(SolveMethod::Update));
    assert!(max_diff(&x.field, &y.field) < 1e-9, "{:e}", max_diff(&x.field, &y.field));
    assert_eq!((x.chosen, &x.labels), (y.chosen, &y.labels));
}

/// The cut must not change (issue 8 item 4): on every mesh of the PSB dev set, the Segmenter's
/// default parameters and four strokes in turn (each accepted), the one-ring route and the
/// exact two-ring update choose the same isoline with >= 99.9% identical labels; the field
/// difference is printed and bounded.
#[test]
fn the_one_ring_route_keeps_the_cut_on_the_psb_dev_set() {
    use harmseg::Segmenter;
    let Some(root) = common::psb("the_one_ring_route_keeps_the_cut_on_the_psb_dev_set") else { return };
    let mut names: Vec<PathBuf> =
        std::fs::read_dir(root.join("off")).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|x| x == "off")).collect();
    names.sort();
    assert_eq!(names.len(), 57, "the dev set has 57 meshes");
    let (mut compared, mut worst) = (0usize, 0.0f64);
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = |k: usize| {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 33) as usize % k
    };
    for path in &names {
        let mesh = Arc::new(Mesh::load(path).unwrap());
        let mut a = Segmenter::new(mesh.clone(), Params::default()).unwrap();
        a.set_one_ring_from(0);
        let mut b = Segmenter::new(mesh.clone(), Params::default()).unwrap();
        b.set_solve_method(SolveMethod::Update);
        // Each stroke joins the two ends of the longest axis of the largest part (a quarter of
        // its vertices each), so later strokes cut submeshes.
        let v = mesh.vertices();
        for _ in 0..4 {
            let labels = a.labels().to_vec();
            let mut count = vec![0usize; a.n_parts()];
            labels.iter().for_each(|&l| count[l] += 1);
            let big = (0..count.len()).max_by_key(|&l| count[l]).unwrap();
            let mut inside: Vec<usize> =
                mesh.faces().iter().zip(&labels).filter(|(_, &l)| l == big).flat_map(|(t, _)| t.iter().copied()).collect();
            inside.sort_unstable();
            inside.dedup();
            let span = |d: usize| {
                inside.iter().fold(f64::NEG_INFINITY, |m, &i| m.max(v[i][d])) - inside.iter().fold(f64::INFINITY, |m, &i| m.min(v[i][d]))
            };
            let axis = (0..3).max_by(|&i, &j| span(i).partial_cmp(&span(j)).unwrap()).unwrap();
            inside.sort_by(|&i, &j| v[i][axis].partial_cmp(&v[j][axis]).unwrap());
            let k = inside.len();
            let stroke = vec![inside[next(k / 4)], inside[k - 1 - next(k / 4)]];
            let (x, y) = (a.propose(&[stroke.clone()]), b.propose(&[stroke.clone()]));
            let (x, y) = match (x, y) {
                (Ok(x), Ok(y)) => (x, y),
                (Err(e), Err(f)) => {
                    assert_eq!(e.to_string(), f.to_string(), "{path:?} {stroke:?}");
                    continue;
                }
                (x, y) => panic!("{path:?} {stroke:?}: one route failed: {:?} / {:?}", x.err(), y.err()),
            };
            assert_eq!(a.last_route(), Some(SolveMethod::OneRing));
            let d = max_diff(&x.field, &y.field);
            worst = worst.max(d);
            assert!(d < 1e-6, "{path:?} {stroke:?} after {:?}: max |u_onering - u_exact| = {d:e}", a.cuts().iter().map(|c| &c.strokes).collect::<Vec<_>>());
            assert_eq!(x.chosen, y.chosen, "{path:?} {stroke:?}: chosen isoline");
            let same = x.labels.iter().zip(&y.labels).filter(|(p, q)| p == q).count();
            assert!(same as f64 >= 0.999 * x.labels.len() as f64, "{path:?} {stroke:?}: {same} of {} labels", x.labels.len());
            compared += 1;
            a.accept(&x).unwrap();
            b.accept(&y).unwrap();
        }
    }
    eprintln!("PSB dev set: {compared} strokes compared, max field difference {worst:e}");
    assert!(compared >= 100, "only {compared} strokes gave a cut");
}

/// From `DISSECTION_FROM` vertices the one-ring factor is ordered by nested dissection
/// (`field/ordering.rs`) and factored on two threads: the field still equals the two-ring
/// solve's, on two tubes of 112,000 vertices in all (two components, so the dissection starts
/// from a forest), one stroke on each.
#[test]
fn one_ring_by_nested_dissection_equals_two_ring_on_two_large_tubes() {
    let (a, b) = (tube(160, 400, 20.0, false, |t| 1.0 + 0.2 * (5.0 * t).sin()), tube(120, 400, 16.0, false, |_| 1.0));
    let off = a.n_vertices();
    let mut vertices = a.vertices().to_vec();
    vertices.extend(b.vertices().iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
    let mut faces = a.faces().to_vec();
    faces.extend(b.faces().iter().map(|f| f.map(|v| v + off)));
    let mesh = Mesh::new(vertices, faces).unwrap();
    let n = mesh.n_vertices();
    assert!(n >= harmseg::field::ordering::DISSECTION_FROM && mesh.n_components() == 2, "{n} vertices");
    let strokes = vec![vec![7, off - 100], vec![off + 3, n - 50]];
    let cons = stroke_constraints(&strokes);
    let e = exact(&mesh, WeightKind::Cotangent, &cons, 1000.0);
    let u = OneRingSolver::new(&mesh, WeightKind::Cotangent).unwrap().solve(&cons, 1000.0).unwrap();
    let d = max_diff(&u, &e);
    assert!(d < 1e-8, "max |u - exact| = {d:e}");
    let (lo, hi) = u.iter().fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(lo < 0.05 && hi > 0.95, "the field spans the constraints ({lo}..{hi})");
}

/// `OneRingSolver::with_beside` on a part large enough for the dissection (100,000 vertices and
/// more), where the caller's work and the factor's lower columns run beside faer's symbolic
/// analysis: the work runs once, and the factor is the one the field needs (the exact two-ring
/// field to rounding). Cancelled before the analysis, the work does not run.
#[test]
fn the_work_beside_the_symbolic_analysis_runs_once_and_the_factor_is_right() {
    use harmseg::Progress;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let mesh = grid_plane(330, 320, 3.3, 3.2);
    assert!(mesh.n_vertices() >= harmseg::field::ordering::DISSECTION_FROM, "{} vertices", mesh.n_vertices());
    let runs = AtomicUsize::new(0);
    let (solver, got) = OneRingSolver::with_beside(&mesh, WeightKind::Uniform, &Progress::none(), || {
        runs.fetch_add(1, Ordering::SeqCst);
        7
    });
    assert_eq!((got, runs.load(Ordering::SeqCst)), (Some(7), 1));
    let cons = stroke_constraints(&[vec![331 * 40 + 20, 331 * 300 + 310]]);
    let u = solver.unwrap().solve(&cons, 1000.0).unwrap();
    let e = exact(&mesh, WeightKind::Uniform, &cons, 1000.0);
    // 8e-7 measured: both fields carry the rounding of L^T L's condition on a regular grid of
    // this size (the field spans 0-1); a factor of a wrongly permuted matrix is off by O(1).
    let d = max_diff(&u, &e);
    assert!(d < 1e-5, "max |u - exact| = {d:e}");
    // Cancelled from the start: an error, and the work never ran.
    let cancel = AtomicBool::new(true);
    let quiet = |_: &str, _: f32| {};
    let (solver, got) = OneRingSolver::with_beside(&mesh, WeightKind::Uniform, &Progress { report: &quiet, cancel: &cancel }, || {
        runs.fetch_add(1, Ordering::SeqCst);
        7
    });
    assert!(solver.is_err() && got.is_none() && runs.load(Ordering::SeqCst) == 1);
    // A small part: the work runs too (before the solver, not beside anything).
    let (solver, got) = OneRingSolver::with_beside(&grid_plane(20, 20, 1.0, 1.0), WeightKind::Uniform, &Progress::none(), || 8);
    assert!(solver.is_ok() && got == Some(8));
}
