//! Where the time of one stroke goes, step by step.
//!
//!     cargo run --release -p harmseg --example stroke_timing -- MESH.off [RUNS]
//!
//! Stroke: top-most vertex (largest y) to the vertex nearest the centroid (head to body on the
//! teddy, like the first stroke of `benchmarks/bench_speed.py`). Prints the median of RUNS
//! (default 5) for each step.

use harmseg::field::stroke_constraints;
use harmseg::cut::isolines::{candidate_values, isolines};
use harmseg::*;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut ts = Vec::new();
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        out = Some(f());
        ts.push(t.elapsed().as_secs_f64() * 1e3);
    }
    (median(ts), out.unwrap())
}

fn main() -> Result<()> {
    if std::env::var("HARMSEG_SEQ").is_ok() {
        faer::set_global_parallelism(faer::Par::Seq);
    }
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("usage: stroke_timing MESH [RUNS]");
    let runs: usize = args.next().map_or(5, |r| r.parse().expect("RUNS is a number"));
    let (t_load, mesh) = time(1, || Mesh::load(&path));
    let mesh = std::sync::Arc::new(mesh?);
    let v = mesh.vertices();
    let n = v.len() as f64;
    let c = v.iter().fold([0.0; 3], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n, a[2] + p[2] / n]);
    let d = |p: &[f64; 3]| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
    let centre = (0..v.len()).min_by(|&a, &b| d(&v[a]).total_cmp(&d(&v[b]))).unwrap();
    let top = (0..v.len()).max_by(|&a, &b| v[a][1].total_cmp(&v[b][1])).unwrap();
    let strokes = vec![vec![top, centre]];
    let kind = WeightKind::default();
    let form = Formulation::default();
    println!("{path}: {} vertices, {} faces; median of {runs} runs (ms)", mesh.n_vertices(), mesh.n_faces());
    println!("load + validate          {t_load:8.2}");
    let (t, _) = time(runs, || laplacian(&mesh, kind));
    println!("weights + Laplacian      {t:8.2}");
    let l = laplacian(&mesh, kind)?;
    let (t, ltl) = time(runs, || &l.transpose() * &l);
    println!("L^T L product            {t:8.2}");
    {
        // AMD alone on the system's pattern (the first part of the symbolic analysis).
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::{linalg::amd, SymbolicSparseColMatRef};
        let nn = ltl.nrows();
        let pat = SymbolicSparseColMatRef::new_checked(nn, nn, ltl.row_offsets(), None, ltl.col_indices());
        let (t, _) = time(runs, || {
            let (mut p, mut pi) = (vec![0usize; nn], vec![0usize; nn]);
            let mut buf = MemBuffer::new(amd::order_scratch::<usize>(nn, ltl.nnz()));
            amd::order(&mut p, &mut pi, pat, Default::default(), MemStack::new(&mut buf)).map(|_| p)
        });
        println!("AMD ordering alone       {t:8.2}   (part of the symbolic analysis below)");
    }
    let (t, solver) = time(runs, || FieldSolver::new(&mesh, kind, form));
    let solver = solver?;
    println!("assembly + symbolic      {t:8.2}   (includes the Laplacian, L^T L and AMD)");
    let (t, u) = time(runs, || solver.solve(&stroke_constraints(&strokes)));
    let u = u?;
    println!("numeric factor + solve   {t:8.2}");
    let (t, _) = time(runs, || stroke_path(&mesh, &strokes[0]));
    println!("stroke path (Dijkstra)   {t:8.2}");
    let (t, _) = time(runs, || {
        for tau in candidate_values(15) {
            let _ = isolines(&mesh, &u, tau);
        }
    });
    println!("15 level sets            {t:8.2}");
    let (t, _) = time(runs, || segment(&mesh, &strokes, &Params::default()));
    println!("segment (first stroke)   {t:8.2}");
    let mut seg = Segmenter::new(mesh.clone(), Params::default())?;
    seg.propose(&strokes)?;
    let (t, _) = time(runs, || seg.propose(&strokes));
    println!("propose (later stroke)   {t:8.2}");
    let (t, d) = time(runs, || FieldSolver::new(&mesh, WeightKind::Cotangent, Formulation::Dirichlet));
    println!("dirichlet: assembly + symbolic {t:8.2}");
    let d = d?;
    let (t, _) = time(runs, || d.solve(&stroke_constraints(&strokes)));
    println!("dirichlet: numeric + solve     {t:8.2}");
    Ok(())
}
