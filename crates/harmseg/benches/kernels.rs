//! Criterion benches of the Rust kernels of one stroke, on a generated tube and, when the
//! benchmark data is there, on mesh 161: the fresh path, the base factorization and the low-rank
//! update of issue 8, a prepared `Segmenter::propose` and `rescore`.
//!
//!     cargo bench -p harmseg --bench kernels

use criterion::{criterion_group, criterion_main, Criterion};
use harmseg::field::stroke_constraints;
use harmseg::cut::isolines::{candidate_values, isolines};
use harmseg::mesh::shapes;
use harmseg::*;
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;

fn meshes() -> Vec<(String, Arc<Mesh>, Vec<Vec<usize>>)> {
    let tube = shapes::tube(64, 200, 8.0, true, |z| 1.0 - 0.5 * (-((z - 4.0) / 0.6).powi(2)).exp());
    let n = tube.n_vertices();
    let mut out = vec![("tube 12.9k".to_string(), Arc::new(tube), vec![vec![n - 1, n - 2]])];
    let psb = std::env::var_os("HARMSEG_PSB")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/psb")));
    if let Ok(m) = Mesh::load(psb.join("off/161.off")) {
        out.push(("teddy 161".to_string(), Arc::new(m), vec![vec![8732, 13695]]));
    }
    out
}

fn kernels(c: &mut Criterion) {
    for (name, mesh, strokes) in meshes() {
        let kind = WeightKind::default();
        let form = Formulation::default();
        let mut g = c.benchmark_group(name);
        g.sample_size(20);
        g.bench_function("weights+laplacian", |b| b.iter(|| laplacian(black_box(&mesh), kind).unwrap()));
        g.bench_function("assembly+symbolic", |b| b.iter(|| FieldSolver::new(&mesh, kind, form).unwrap()));
        let solver = FieldSolver::new(&mesh, kind, form).unwrap();
        let cons = stroke_constraints(&strokes);
        g.bench_function("numeric+solve", |b| b.iter(|| solver.solve(black_box(&cons)).unwrap()));
        let mut upd = FieldSolver::new(&mesh, kind, form).unwrap();
        upd.set_method(field::SolveMethod::Update);
        g.bench_function("base factorization (prepare)", |b| {
            b.iter(|| {
                let mut f = FieldSolver::new(&mesh, kind, form).unwrap();
                f.set_method(field::SolveMethod::Update);
                f.factorize(&Progress::none()).unwrap()
            })
        });
        upd.factorize(&Progress::none()).unwrap();
        g.bench_function("update solve (later stroke's field)", |b| b.iter(|| upd.solve(black_box(&cons)).unwrap()));
        let mut sg = Segmenter::new(mesh.clone(), Params::default()).unwrap();
        sg.prepare(None, &Progress::none()).unwrap();
        g.bench_function("Segmenter::propose (prepared)", |b| b.iter(|| sg.propose(black_box(&strokes)).unwrap()));
        let prop = sg.propose(&strokes).unwrap();
        let nine = Params { n_isolines: 9, ..Params::default() };
        g.bench_function("Segmenter::rescore (N = 9)", |b| b.iter(|| sg.rescore(&prop, &nine).unwrap()));
        let u = solver.solve(&cons).unwrap();
        g.bench_function("15 level sets", |b| {
            b.iter(|| candidate_values(15).into_iter().map(|t| isolines(&mesh, &u, t).unwrap().len()).sum::<usize>())
        });
        g.bench_function("stroke path", |b| b.iter(|| stroke_path(&mesh, &strokes[0]).unwrap()));
        g.bench_function("segment (first stroke)", |b| b.iter(|| segment(&mesh, &strokes, &Params::default()).unwrap()));
        let seg = segment(&mesh, &strokes, &Params::default()).unwrap();
        g.bench_function("optimize boundary (1 level)", |b| b.iter(|| seg.optimize_boundary(1, 0.5, 1.0).unwrap()));
        g.bench_function("exact split", |b| b.iter(|| seg.split_exact().unwrap()));
        g.finish();
    }
}

criterion_group!(benches, kernels);
criterion_main!(benches);
