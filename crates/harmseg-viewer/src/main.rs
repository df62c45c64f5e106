//! harmseg-viewer: placeholder until the egui/wgpu viewer (issue 4) lands.
//!
//! `cargo run --release -p harmseg-viewer [MESH]` loads MESH (or a generated sample: a capped tube
//! with a neck), cuts it with one stroke from end to end, and prints the cut's table.

use harmseg::{segment, shapes, Mesh, Params};
use std::process::ExitCode;

fn main() -> ExitCode {
    println!("harmseg-viewer: the interactive viewer is not built yet (placeholder).");
    println!("This run cuts a mesh with one stroke and prints the result instead.\n");
    let mesh = match std::env::args().nth(1) {
        Some(path) => match Mesh::load(&path) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        },
        None => {
            println!("No mesh given: using the generated sample (a capped tube with a neck at z = 2).");
            shapes::tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp())
        }
    };
    // Stroke: between the two vertices farthest apart along the longest bounding-box axis.
    let v = mesh.vertices();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let axis = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
    let by = |a: &usize, b: &usize| v[*a][axis].total_cmp(&v[*b][axis]);
    let p = (0..v.len()).max_by(by).unwrap_or(0);
    let q = (0..v.len()).min_by(by).unwrap_or(0);
    println!("{} vertices, {} faces; stroke from vertex {p} to vertex {q}", mesh.n_vertices(), mesh.n_faces());
    match segment(&mesh, &[vec![p, q]], &Params::default()) {
        Ok(seg) => {
            println!("\n  line      value     radius  centre-ness   concavity       score");
            for i in 0..seg.values.len() {
                println!(
                    "{} {:4}  {:9.4}  {:9.5}  {:11.6}  {:10.6}  {:10.6}",
                    if i == seg.chosen { '*' } else { ' ' },
                    i + 1,
                    seg.values[i],
                    seg.radii[i],
                    seg.centreness[i],
                    seg.concavity[i],
                    seg.score[i]
                );
            }
            let start = seg.labels.iter().filter(|&&l| l == 1).count();
            println!("\nstart side: {start} faces; end side: {} faces", seg.labels.len() - start);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
