//! The low-rank update (factor once per part, METHOD.md 4) against the fresh direct solve: the
//! same field to 1e-8 relative and the same cut, over many random and simulated strokes, for both
//! formulations.

use harmseg::field::{stroke_constraints, FieldSolver, Formulation, SolveMethod};
use harmseg::mesh::shapes::{grid_plane, tube};
use harmseg::{Mesh, Params, Segmenter, WeightKind};
use std::sync::Arc;

mod common;

/// A small deterministic generator (no dependency).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Random strokes: 1 to 3 of them, all ends distinct and in one component.
fn random_strokes(mesh: &Mesh, rng: &mut Rng) -> Vec<Vec<usize>> {
    let n = mesh.n_vertices();
    let comp = mesh.vertex_component();
    let c = comp[rng.below(n)];
    let mut used = Vec::new();
    let ns = 1 + rng.below(3);
    let mut strokes = Vec::new();
    while strokes.len() < ns {
        let (p, q) = (rng.below(n), rng.below(n));
        if p == q || comp[p] != c || comp[q] != c || used.contains(&p) || used.contains(&q) {
            continue;
        }
        used.extend([p, q]);
        strokes.push(vec![p, q]);
    }
    strokes
}

fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let num = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    let den = b.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    num / den.max(1e-300)
}

fn check_fields(mesh: &Mesh, kind: WeightKind, f: Formulation, trials: usize, seed: u64) -> f64 {
    let mut update = FieldSolver::new(mesh, kind, f).unwrap();
    update.set_method(SolveMethod::Update);
    let mut fresh = FieldSolver::new(mesh, kind, f).unwrap();
    fresh.set_method(SolveMethod::Fresh);
    let mut rng = Rng(seed);
    let mut worst = 0.0f64;
    for _ in 0..trials {
        let strokes = random_strokes(mesh, &mut rng);
        let c = stroke_constraints(&strokes);
        let a = update.solve(&c).unwrap();
        let b = fresh.solve(&c).unwrap();
        let d = rel_diff(&a, &b);
        assert!(d <= 1e-8, "{f:?} {kind:?}: the update differs from the fresh solve by {d:e} for {strokes:?}");
        worst = worst.max(d);
    }
    assert!(update.is_factored(), "the update path did not keep a factor");
    worst
}

fn meshes() -> Vec<(String, Mesh)> {
    let mut v = vec![
        ("tube".to_string(), tube(24, 40, 4.0, true, |t| 1.0 + 0.3 * (6.0 * t).sin())),
        ("plane".to_string(), grid_plane(30, 20, 3.0, 2.0)),
    ];
    // Two components at once.
    v.push(("two components".to_string(), common::two_components().0));
    if let Some(root) = common::psb("update: the meshes") {
        v.push(("161".to_string(), Mesh::load(root.join("off/161.off")).unwrap()));
    }
    v
}

#[test]
fn update_equals_fresh_least_squares_random_strokes() {
    for (name, m) in meshes() {
        for kind in [WeightKind::default(), WeightKind::Uniform] {
            for w in [1000.0, 10.0] {
                let d = check_fields(&m, kind, Formulation::LeastSquares { weight: w }, 25, 7);
                eprintln!("least squares {name} {kind:?} W={w}: worst relative difference {d:e}");
            }
        }
    }
}

#[test]
fn update_equals_fresh_dirichlet_random_strokes() {
    for (name, m) in meshes() {
        for kind in [WeightKind::default(), WeightKind::Uniform] {
            let d = check_fields(&m, kind, Formulation::Dirichlet, 25, 11);
            eprintln!("dirichlet {name} {kind:?}: worst relative difference {d:e}");
        }
    }
}

/// Many constraints (a stroke's path ends held, as `end_fraction` does): past the update's
/// column limit (16 columns, a private tuning constant of `field::solver`) the update path
/// refactors; either way the field is the fresh one. 4 and 15 stay under it, 40 goes past.
#[test]
fn many_constraints_equal_fresh() {
    let m = tube(20, 30, 3.0, true, |t| 1.0 + 0.2 * t);
    for f in [Formulation::default(), Formulation::Dirichlet] {
        let mut s = FieldSolver::new(&m, WeightKind::default(), f).unwrap();
        s.set_method(SolveMethod::Update);
        let mut fresh = FieldSolver::new(&m, WeightKind::default(), f).unwrap();
        fresh.set_method(SolveMethod::Fresh);
        for count in [4usize, 15, 40] {
            let c: Vec<(usize, f64)> = (0..count).map(|i| (i * 7 % m.n_vertices(), if i % 2 == 0 { 1.0 } else { 0.0 })).collect();
            let (a, b) = (s.solve(&c).unwrap(), fresh.solve(&c).unwrap());
            assert!(rel_diff(&a, &b) <= 1e-8, "{f:?}, {count} constraints: {:e}", rel_diff(&a, &b));
        }
    }
}

/// One least-squares factor serves every W: the update at W equals the fresh solve at W.
#[test]
fn one_factor_serves_every_weight() {
    let m = tube(20, 30, 3.0, true, |t| 1.0 + 0.2 * t);
    let mut s = FieldSolver::new(&m, WeightKind::default(), Formulation::default()).unwrap();
    s.set_method(SolveMethod::Update);
    let c = stroke_constraints(&[vec![3, m.n_vertices() - 5]]);
    for w in [1.0, 30.0, 1000.0, 1e4] {
        let f = Formulation::LeastSquares { weight: w };
        let a = s.solve_with(&c, f, &harmseg::Progress::none()).unwrap();
        let mut fresh = FieldSolver::new(&m, WeightKind::default(), f).unwrap();
        fresh.set_method(SolveMethod::Fresh);
        let b = fresh.solve(&c).unwrap();
        assert!(rel_diff(&a, &b) <= 1e-8, "W = {w}: {:e}", rel_diff(&a, &b));
    }
}

/// Simulated strokes on PSB 161 (the evaluation's simulated user): the Segmenter's cuts with the
/// update equal those of the fresh path, label for label, for both formulations.
#[test]
fn update_keeps_the_cuts_of_simulated_strokes() {
    let Some(root) = common::psb("update_keeps_the_cuts_of_simulated_strokes") else { return };
    let mesh = Arc::new(Mesh::load(root.join("off/161.off")).unwrap());
    let seg_file = root.join("seg/161/161_0.seg");
    let human: Vec<usize> =
        std::fs::read_to_string(seg_file).unwrap().split_whitespace().map(|t| t.parse().unwrap()).collect();
    let sim = harmseg::eval::simulate::simulate_strokes(&mesh, &human).unwrap();
    assert!(sim.len() >= 3);
    for f in [Formulation::default(), Formulation::Dirichlet] {
        let params = Params { formulation: f, ..Params::default() };
        let mut a = Segmenter::new(mesh.clone(), params.clone()).unwrap();
        let mut b = Segmenter::new(mesh.clone(), params).unwrap();
        b.set_solve_method(SolveMethod::Fresh);
        let mut compared = 0;
        let mut worst = 0.0f64;
        for s in &sim {
            let ra = a.propose(&[s.stroke.clone()]);
            let rb = b.propose(&[s.stroke.clone()]);
            match (ra, rb) {
                (Ok(x), Ok(y)) => {
                    assert_eq!(x.chosen, y.chosen);
                    assert_eq!(x.labels, y.labels, "{f:?}: labels differ for stroke {:?}", s.stroke);
                    let d = rel_diff(&x.field, &y.field);
                    worst = worst.max(d);
                    assert!(d <= 1e-8, "{f:?}: the field differs by {d:e} for stroke {:?}", s.stroke);
                    a.accept(&x).unwrap();
                    b.accept(&y).unwrap();
                    compared += 1;
                }
                (Err(x), Err(y)) => assert_eq!(x.to_string(), y.to_string()),
                (x, y) => panic!("one path failed: {:?} / {:?}", x.err(), y.err()),
            }
        }
        assert!(compared >= 3, "{f:?}: only {compared} cuts compared");
        eprintln!("{f:?}: {compared} simulated cuts identical, worst field difference {worst:e}");
    }
}
