//! Times the interactive path on one mesh: cold first stroke, prepare, prepared first stroke,
//! later stroke, re-score; checks the update against the fresh direct path (field difference,
//! chosen isoline, identical labels); prints the peak resident memory.
//!
//!     cargo run --release -p harmseg --example update_timing -- MESH.off [RUNS] [fresh]
//!
//! `METHOD=auto|update|onering` (default auto) picks the Segmenter's solve method.
//!
//! Strokes as in benchmarks/bench_speed.py: 8732 -> 13695 (head to body of PSB 161; subdivision
//! keeps the original vertices first), then the vertex of largest x among the first 13,826 to the
//! one nearest their centroid.

use harmseg::field::SolveMethod;
use harmseg::{Mesh, Params, Progress, Segmenter};
use std::sync::Arc;
use std::time::Instant;

#[path = "shared/bench.rs"]
mod bench;
use bench::{bench_strokes, median, peak_mib, stages};

fn main() -> harmseg::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: update_timing MESH.off [RUNS] [fresh]");
    let runs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let with_fresh = args.get(3).map(|s| s == "fresh").unwrap_or(true);
    let t = Instant::now();
    let mesh = Arc::new(Mesh::load(path)?);
    let load = t.elapsed().as_secs_f64();
    let base_mib = peak_mib();
    let [s1, s2] = bench_strokes(&mesh);
    println!("mesh {path}: {} vertices, {} faces, load {:.0} ms", mesh.n_vertices(), mesh.n_faces(), load * 1e3);
    let p = Params::default();
    let method = SolveMethod::parse(&std::env::var("METHOD").unwrap_or_else(|_| "auto".into()))?;
    let new_seg = || -> harmseg::Result<Segmenter> {
        let mut s = Segmenter::new(mesh.clone(), p.clone())?;
        s.set_solve_method(method);
        Ok(s)
    };

    // Cold first stroke: a new Segmenter, everything from the weights on.
    let mut cold = Vec::new();
    for _ in 0..runs {
        let mut s = new_seg()?;
        let t = Instant::now();
        s.propose(&[s1.clone()])?;
        cold.push(t.elapsed().as_secs_f64());
    }
    // Cold with the fresh path (what a first stroke cost before: no base factor).
    let mut cold_fresh = Vec::new();
    for _ in 0..if with_fresh { runs.min(3) } else { 0 } {
        let mut s = Segmenter::new(mesh.clone(), p.clone())?;
        s.set_solve_method(SolveMethod::Fresh);
        let t = Instant::now();
        s.propose(&[s1.clone()])?;
        cold_fresh.push(t.elapsed().as_secs_f64());
    }
    // Prepare, then the first stroke.
    let mut prep = Vec::new();
    let mut first = Vec::new();
    let mut later = Vec::new();
    let mut rescore = Vec::new();
    let mut seg_keep = None;
    for _ in 0..runs {
        let mut s = new_seg()?;
        let t = Instant::now();
        s.prepare(None, &Progress::none())?;
        prep.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let a = s.propose(&[s1.clone()])?;
        first.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let b = s.propose(&[s2.clone()])?;
        later.push(t.elapsed().as_secs_f64());
        let q = Params { n_isolines: 9, ..p.clone() };
        let t = Instant::now();
        s.rescore(&b, &q)?;
        rescore.push(t.elapsed().as_secs_f64());
        seg_keep = Some((s, a, b));
    }
    let (s, a, b) = seg_keep.unwrap();
    let ms = |v: Vec<f64>| median(v) * 1e3;
    println!("solve method {} -> route {:?}", method.name(), s.last_route());
    println!("cold first stroke (update path) {:.1} ms", ms(cold));
    if with_fresh {
        println!("cold first stroke (fresh path)  {:.1} ms", ms(cold_fresh));
    }
    println!("prepare                         {:.1} ms", ms(prep));
    println!("prepared first stroke           {:.2} ms", ms(first));
    println!("later stroke                    {:.2} ms", ms(later));
    println!("re-score (N = 9)                {:.2} ms", ms(rescore));
    println!("cache {:.1} MiB", s.cache_bytes() as f64 / (1 << 20) as f64);
    if with_fresh {
        let mut f = Segmenter::new(mesh.clone(), p.clone())?;
        f.set_solve_method(SolveMethod::Fresh);
        for (x, st) in [(&a, &s1), (&b, &s2)] {
            let y = f.propose(&[st.clone()])?;
            let num = x.field.iter().zip(&y.field).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            let same = x.labels.iter().zip(&y.labels).filter(|(p, q)| p == q).count();
            println!(
                "stroke {st:?}: field max |update - fresh| = {num:.2e}, chosen {} vs {}, labels identical {}/{}",
                x.chosen,
                y.chosen,
                same,
                x.labels.len()
            );
        }
    }
    // One Segmenter at a time from here, so the peak is one route's.
    let route = s.last_route();
    drop((s, a, b));
    println!("peak resident with one prepared Segmenter {:.0} MiB", peak_mib());
    // Where a later stroke's time goes: the time at each stage change.
    {
        let mut s = new_seg()?;
        s.prepare(None, &Progress::none())?;
        s.propose(&[s1.clone()])?;
        println!("later stroke stages (ms from the call): {}", stages(&mut s, &s2)?);
    }
    // The field alone, on a factored two-ring solver (the update route only: it would add its
    // factor to another route's peak).
    if route == Some(SolveMethod::Update) {
        let mut fs = harmseg::FieldSolver::new(&mesh, p.kind, p.formulation)?;
        fs.set_method(SolveMethod::Update);
        fs.factorize(&Progress::none())?;
        let c2 = harmseg::field::stroke_constraints(&[s2.clone()]);
        let mut tf = Vec::new();
        for _ in 0..runs {
            let t = Instant::now();
            fs.solve(&c2)?;
            tf.push(t.elapsed().as_secs_f64());
        }
        println!(
            "field update alone {:.2} ms (factor {} entries, {:.0} MiB)",
            ms(tf),
            fs.symbolic().factor_len(),
            fs.factor_bytes() as f64 / (1 << 20) as f64
        );
        let reference = fs.solve(&c2)?;
        for steps in [0usize, 1, 2] {
            fs.set_refine_steps(steps);
            let mut tf = Vec::new();
            let mut u = Vec::new();
            for _ in 0..runs {
                let t = Instant::now();
                u = fs.solve(&c2)?;
                tf.push(t.elapsed().as_secs_f64());
            }
            let d = u.iter().zip(&reference).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            println!("field update, at most {steps} refinement steps: {:.2} ms, max diff to 2 steps {d:.2e}", ms(tf));
        }
    }
    println!("peak resident {:.0} MiB (after load {:.0} MiB)", peak_mib(), base_mib);
    Ok(())
}
