//! Where `Segmenter::prepare` spends its time: the one-ring factor's stages alone (weights,
//! assembly, ordering, factorization, as reported to its progress hook), the proxy alone, then
//! the Segmenter's `prepare` (both, on two threads), ROUNDS times each.
//!
//!     cargo run --release -p harmseg --example prepare_timing -- MESH.off [ROUNDS]
//!
//! With `PROXY_ONLY=1`, only the proxy's clustering, ROUNDS times (its own stage, shorter to
//! repeat). With `PREPARE_ONLY=1`, only the Segmenter's `prepare`, ROUNDS times (for a profile
//! of it alone).

use harmseg::field::{OneRingSolver, Proxy};
use harmseg::{Mesh, Params, Progress, Segmenter};
use std::sync::{Arc, Mutex};
use std::time::Instant;

#[path = "shared/bench.rs"]
mod bench;
use bench::peak_mib;

fn main() -> harmseg::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: prepare_timing MESH.off [ROUNDS]");
    let rounds: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2);
    let t = Instant::now();
    let mesh = Arc::new(Mesh::load(path)?);
    println!("mesh {path}: {} vertices, load {:.0} ms", mesh.n_vertices(), t.elapsed().as_secs_f64() * 1e3);
    if std::env::var("PROXY_ONLY").is_ok_and(|v| v == "1") {
        for r in 0..rounds {
            let t = Instant::now();
            let p = Proxy::build(&mesh, harmseg::field::proxy::PROXY_VERTICES)?;
            println!("round {r}: proxy clustering {:.0} ms ({} vertices)", t.elapsed().as_secs_f64() * 1e3, p.mesh().n_vertices());
        }
        return Ok(());
    }
    if std::env::var("PREPARE_ONLY").is_ok_and(|v| v == "1") {
        for r in 0..rounds {
            let mut seg = Segmenter::new(mesh.clone(), Params::default())?;
            let t = Instant::now();
            seg.prepare(None, &Progress::none())?;
            println!("round {r}: Segmenter::prepare {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
        }
        println!("peak resident {:.0} MiB", peak_mib());
        return Ok(());
    }
    for r in 0..rounds {
        let t0 = Instant::now();
        let log = Mutex::new(Vec::<(String, f64)>::new());
        let report = |st: &str, _f: f32| {
            let mut l = log.lock().unwrap();
            if l.last().map(|x| x.0 != st).unwrap_or(true) {
                l.push((st.to_string(), t0.elapsed().as_secs_f64() * 1e3));
            }
        };
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let s = OneRingSolver::with_progress(&mesh, Params::default().kind, &Progress { report: &report, cancel: &cancel })?;
        let total = t0.elapsed().as_secs_f64() * 1e3;
        let l = log.into_inner().unwrap();
        let st: Vec<String> = l.iter().map(|(n, t)| format!("{n} @ {t:.0}")).collect();
        println!("round {r}: one-ring {total:.0} ms ({} ; end), {} MB", st.join(", "), s.bytes() / 1_000_000);
        drop(s);
        let t = Instant::now();
        let p = Proxy::build(&mesh, harmseg::field::proxy::PROXY_VERTICES)?;
        println!("round {r}: proxy clustering {:.0} ms ({} vertices)", t.elapsed().as_secs_f64() * 1e3, p.mesh().n_vertices());
        drop(p);
        let mut seg = Segmenter::new(mesh.clone(), Params::default())?;
        let t = Instant::now();
        seg.prepare(None, &Progress::none())?;
        println!("round {r}: Segmenter::prepare {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    }
    println!("peak resident {:.0} MiB", peak_mib());
    Ok(())
}
