//! `segment` (the one-shot cut, fresh path) timed from Rust, for the Python-vs-Rust comparison in
//! docs/BENCHMARKS.md.
//!
//!     cargo run --release -p harmseg --example segment_once -- MESH.off [RUNS]

use harmseg::{segment, Mesh, Params};
use std::sync::Arc;
use std::time::Instant;

fn main() -> harmseg::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let mesh = Arc::new(Mesh::load(&a[1])?);
    let runs: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let mut ts = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        segment(&mesh, &[vec![8732, 13695]], &Params::default())?;
        ts.push((t.elapsed().as_secs_f64() * 1e3).round());
    }
    println!("rust segment ms {ts:?}");
    Ok(())
}
