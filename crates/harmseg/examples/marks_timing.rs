//! Times proposals with side marks (issue 19) on one mesh, after `prepare` and a first stroke:
//! a new stroke (its field solved) as cut (the isoline), with the snapping cut, with one click
//! and with three clicks; the clicks added to the stroke just proposed (the field and table
//! reused); the snapping cut alone on the kept field, its graph alone, and its minimum cut by
//! Boykov-Kolmogorov and by Dinic.
//!
//!     cargo run --release -p harmseg --example marks_timing -- MESH.off [SUBDIVISIONS] [RUNS]
//!
//! `SUBDIVISIONS` midpoint-subdivides the mesh in the process (original vertices first, so the
//! benchmark's strokes stay put). Strokes as in benchmarks/bench_speed.py (shared/bench.rs); the
//! clicks are the vertices whose field is nearest `tau / 2` (inside) and `(1 + tau) / 2`
//! (outside), and the vertex nearest `tau / 4` (a second inside click).

use harmseg::mesh::shapes::midpoint_subdivide;
use harmseg::{Boundary, CutInput, Mesh, Params, Progress, Segmenter};
use std::sync::Arc;
use std::time::Instant;

#[path = "shared/bench.rs"]
mod bench;
use bench::{bench_strokes, median, peak_mib};

fn main() -> harmseg::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: marks_timing MESH.off [SUBDIVISIONS] [RUNS]");
    let subdiv: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let runs: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(5);
    let mut mesh = Mesh::load(path)?;
    for _ in 0..subdiv {
        mesh = midpoint_subdivide(&mesh);
    }
    let mesh = Arc::new(mesh);
    let [s1, s2] = bench_strokes(&mesh);
    println!("mesh {path} x{subdiv}: {} vertices, {} faces", mesh.n_vertices(), mesh.n_faces());
    let mut s = Segmenter::new(mesh.clone(), Params::default())?;
    let t = Instant::now();
    s.prepare(None, &Progress::none())?;
    println!("prepare: {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    let first = s.propose(&[s1.clone()])?;
    let tau = first.values[first.chosen];
    let nearest = |x: f64| {
        (0..mesh.n_vertices())
            .filter(|&v| v != s1[0] && v != s1[s1.len() - 1])
            .min_by(|&a, &b| (first.field[a] - x).abs().total_cmp(&(first.field[b] - x).abs()))
            .unwrap()
    };
    let (inside, outside, inside2) = (nearest(0.5 * tau), nearest(0.5 * (1.0 + tau)), nearest(0.25 * tau));
    let one = CutInput::new(vec![s1.clone()]).with_marks(vec![vec![inside]], vec![]);
    let three = CutInput::new(vec![s1.clone()]).with_marks(vec![vec![inside], vec![inside2]], vec![vec![outside]]);
    // `before` is proposed (untimed) ahead of each timed proposal: the same strokes reuse the
    // field and the table (only the marks changed), other strokes solve it.
    let time = |s: &mut Segmenter, boundary: Boundary, before: &CutInput, input: &CutInput| -> harmseg::Result<f64> {
        s.boundary = boundary;
        let mut t = Vec::new();
        for _ in 0..runs {
            s.propose(before)?;
            let t0 = Instant::now();
            s.propose(input)?;
            t.push(t0.elapsed().as_secs_f64());
        }
        Ok(median(t))
    };
    let plain = CutInput::new(vec![s1.clone()]);
    let other = CutInput::new(vec![s2.clone()]);
    let as_cut = time(&mut s, Boundary::AsCut, &other, &plain)?;
    let snapped = time(&mut s, Boundary::snap(), &other, &plain)?;
    let click = time(&mut s, Boundary::snap(), &other, &one)?;
    let clicks3 = time(&mut s, Boundary::snap(), &other, &three)?;
    let click_after = time(&mut s, Boundary::snap(), &plain, &one)?;
    let clicks3_after = time(&mut s, Boundary::snap(), &plain, &three)?;
    // The snapping cut alone, on the first cut's field (the whole mesh is the part).
    let h = harmseg::SnapParams::default().band / (s.params.n_isolines + 1) as f64;
    let (mut alone, mut graph, mut free) = (Vec::new(), Vec::new(), 0);
    let (mut bk, mut dinic) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let t0 = Instant::now();
        harmseg::cut::snap::snap_cut(&mesh, &first.field, tau, h, &three, &harmseg::SnapParams::default())?;
        alone.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let g = harmseg::cut::snap::snap_graph(&mesh, &first.field, tau, h, &three, &harmseg::SnapParams::default())?;
        graph.push(t0.elapsed().as_secs_f64());
        free = g.graph.faces.len();
        let t0 = Instant::now();
        let a = harmseg::cut::boundary::min_cut_by(&g.graph, harmseg::cut::boundary::MaxFlow::BoykovKolmogorov);
        bk.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let b = harmseg::cut::boundary::min_cut_by(&g.graph, harmseg::cut::boundary::MaxFlow::Dinic);
        dinic.push(t0.elapsed().as_secs_f64());
        assert_eq!(a.0, b.0, "the two max flows disagree");
    }
    println!(
        "the snapping graph alone: {:.1} ms ({free} free faces of {}) | its min cut: Boykov-Kolmogorov {:.1} ms, Dinic {:.1} ms",
        median(graph) * 1e3,
        mesh.n_faces(),
        median(bk) * 1e3,
        median(dinic) * 1e3
    );
    println!(
        "new stroke, as cut: {:.1} ms | snapped: {:.1} ms | + 1 click: {:.1} ms | + 3 clicks: {:.1} ms",
        as_cut * 1e3,
        snapped * 1e3,
        click * 1e3,
        clicks3 * 1e3
    );
    println!(
        "marks added to the stroke just proposed: 1 click: {:.1} ms | 3 clicks: {:.1} ms | the snapping cut alone (3 clicks): {:.1} ms | peak {:.0} MiB",
        click_after * 1e3,
        clicks3_after * 1e3,
        median(alone) * 1e3,
        peak_mib()
    );
    Ok(())
}
