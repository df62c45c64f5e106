//! The multilevel PCG experiment (`harmseg::field::multilevel`, docs/BENCHMARKS.md "A million vertices:
//! routes measured") converges to the exact least-squares field on a nested pair of meshes.

use harmseg::field::{stroke_constraints, FieldSolver, Formulation, SolveMethod};
use harmseg::field::multilevel::MultilevelSolver;
use harmseg::mesh::shapes::tube;
use harmseg::WeightKind;


#[test]
fn multilevel_converges_to_the_exact_field() {
    let coarse = tube(16, 20, 2.0, true, |t| 1.0 + 0.2 * (4.0 * t).sin());
    let fine = harmseg::mesh::shapes::midpoint_subdivide(&coarse);
    let finer = harmseg::mesh::shapes::midpoint_subdivide(&fine);
    let strokes = vec![vec![5, coarse.n_vertices() - 7]];
    let cons = stroke_constraints(&strokes);
    for kind in [WeightKind::Uniform, WeightKind::Concavity { sigma: 0.5 }] {
        let mut ex = FieldSolver::new(&finer, kind, Formulation::LeastSquares { weight: 1000.0 }).unwrap();
        ex.set_method(SolveMethod::Update);
        let e = ex.solve(&cons).unwrap();
        let mut ml = MultilevelSolver::new(&[&coarse, &fine, &finer], kind).unwrap();
        let (u, stats) = ml.solve(&cons, 1000.0, 0.0, 60, &[], |_, _| {}).unwrap();
        let d = e.iter().zip(&u).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(d < 1e-6, "{kind:?}: max |u - exact| = {d:e} after {} iterations", stats.iterations);
    }
}

#[test]
fn multilevel_refuses_meshes_that_are_not_nested() {
    let a = tube(16, 20, 2.0, true, |_| 1.0);
    let b = tube(20, 30, 2.0, true, |_| 1.0);
    assert!(MultilevelSolver::new(&[&a, &b], WeightKind::Uniform).is_err());
}
