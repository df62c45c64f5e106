//! The paper's Fig. 7 claim, measured: how closely the part boundary follows the chosen isoline
//! before and after boundary optimization, for several levels and lambdas.
//!
//!     cargo run --release -p harmseg --example fig7 -- MESH START END
//!
//! For benchmark mesh 161 (the teddy) use START = 8732 (head) and END = 13695 (body).

use harmseg::eval::metrics::boundary_fit;
use harmseg::{segment, Mesh, Params};
use std::sync::Arc;

fn main() -> harmseg::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() != 3 {
        eprintln!("usage: fig7 MESH START END");
        std::process::exit(2);
    }
    let parse = |s: &str| s.parse::<usize>().unwrap_or_else(|_| panic!("'{s}' is not a vertex id"));
    let mesh = Arc::new(Mesh::load(&a[0])?);
    let seg = segment(&mesh, &[vec![parse(&a[1]), parse(&a[2])]], &Params::default())?;
    let fit = |m: &Mesh, l: &[usize]| boundary_fit(m, l, &seg.cut).map(|f| f.unwrap_or((f64::NAN, f64::NAN)));
    let (d0, r0) = fit(&mesh, &seg.labels)?;
    println!("| boundary | levels | lambda | mean distance to isoline | boundary / isoline length |");
    println!("|---|---:|---:|---:|---:|");
    println!("| raw cut (METHOD 7) | - | - | {d0:.5} | {r0:.4} |");
    for levels in [0, 1, 2] {
        for lambda in [0.0, 0.1, 0.3, 1.0] {
            let o = seg.optimize_boundary(levels, 0.5, lambda)?;
            let (d, r) = fit(&o.mesh, &o.labels)?;
            println!("| optimized (METHOD 8.1-8.2) | {levels} | {lambda} | {d:.5} | {r:.4} |");
        }
    }
    let x = seg.split_exact()?;
    let (d, r) = fit(&x.mesh, &x.labels)?;
    println!("| exact split (METHOD 8.3) | - | - | {d:.2e} | {r:.4} |");
    Ok(())
}
