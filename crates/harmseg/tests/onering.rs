//! The one-ring route (`harmseg::onering`, issue 8 item 4) against the exact two-ring direct
//! solve: the same least-squares field to rounding and the same cut (chosen isoline, >= 99.9%
//! identical labels) on PSB 161 subdivided once (55k vertices, 1-to-4 midpoint subdivision made
//! here), on small meshes with several strokes and components, for the symmetric weight kinds.

use harmseg::cut::cut_of_field;
use harmseg::field::{stroke_constraints, FieldSolver, Formulation, SolveMethod};
use harmseg::onering::OneRingSolver;
use harmseg::shapes::{grid_plane, tube};
use harmseg::{Mesh, Params, WeightKind};
use std::path::PathBuf;
use std::sync::Arc;

fn psb() -> Option<PathBuf> {
    let root = std::env::var("HARMSEG_PSB")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/psb")));
    root.join("off/161.off").exists().then_some(root)
}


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
    let a = tube(16, 20, 2.0, true, |_| 1.0);
    let b = grid_plane(12, 12, 1.0, 1.0);
    let off = a.n_vertices();
    let mut verts = a.vertices().to_vec();
    verts.extend(b.vertices().iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut faces = a.faces().to_vec();
    faces.extend(b.faces().iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    let two = Mesh::new(verts, faces).unwrap();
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
    let Some(root) = psb() else {
        // CI has the data: there a missing folder is a failure, not a silent pass.
        assert!(std::env::var("CI").as_deref() != Ok("true"), "PSB data not found (set HARMSEG_PSB) and CI=true");
        eprintln!("PSB data not found (set HARMSEG_PSB): skipped");
        return;
    };
    let mesh = Arc::new(harmseg::shapes::midpoint_subdivide(&Mesh::load(root.join("off/161.off")).unwrap()));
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
