//! Later strokes on a prepared Segmenter: the interactive case the viewer and Python meet after
//! the first cut. Loads MESH, prepares once, proposes the first bench stroke, then times ROUNDS
//! rounds of 5 later strokes (each against the same prepared state). Prints the median later
//! stroke, the median of each stage (the library's progress stages: the paths before the solve,
//! then solve, isolines, refinement), where the last one's time went, a hash of every proposal's field, candidates and labels
//! (equal across builds that should agree bit for bit), and the peak resident memory.
//!
//!     cargo run --release -p harmseg --example later_timing -- MESH.off [ROUNDS]
//!
//! `ROUTE=update|onering|fresh` forces the field's route (`Segmenter::set_solve_method`);
//! `COLD=1` skips `prepare`, so the first stroke is a cold one (it builds the factor);
//! `PREVIEWS=1` also times the strokes' previews after the proposals (with their stages and a
//! hash of them);
//! `ARRAYS=1` builds the mesh from the file's arrays in their order (`Mesh::from_arrays`, as
//! Python's `hs.Mesh(V, F)`) instead of loading it (which renumbers a large file along space).
//!
//! The strokes: from the centre-most of the first 13,826 vertices (PSB 161's own, which loop and
//! midpoint subdivision keep first) to the extreme one along +x, -x, +y, -y and +z.

use harmseg::{Mesh, Params, Progress, Segmenter};
use std::sync::Arc;
use std::time::Instant;

#[path = "shared/bench.rs"]
mod bench;
use bench::{bench_strokes, median, on_mesh, peak_mib, preview_staged, propose_staged, psb_vertices, stage_line, stages};

/// FNV-1a over 64-bit words.
fn fnv(h: &mut u64, x: u64) {
    for b in x.to_le_bytes() {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x100000001b3);
    }
}

fn main() -> harmseg::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: later_timing MESH.off [ROUNDS]");
    let rounds: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2);
    let t = Instant::now();
    // `ARRAYS=1`: the mesh from the file's arrays, in their order (`Mesh::from_arrays`, as
    // Python's `hs.Mesh(V, F)`), not renumbered along space as `Mesh::load` does a large file.
    let mesh = Arc::new(if std::env::var("ARRAYS").is_ok_and(|v| v == "1") {
        let (v, f) = harmseg::io::read_mesh(std::path::Path::new(path))?;
        Mesh::from_arrays(v, f, &harmseg::LoadOptions::default())?
    } else {
        Mesh::load(path)?
    });
    println!("mesh {path}: {} vertices, load {:.0} ms", mesh.n_vertices(), t.elapsed().as_secs_f64() * 1e3);
    let [s1, _] = bench_strokes(&mesh);
    // In file ids among PSB 161's own vertices, then on the mesh.
    let (vs, centre) = psb_vertices(&mesh);
    let extreme = |k: usize, sign: f64| (0..vs.len()).max_by(|&a, &b| (sign * vs[a][k]).total_cmp(&(sign * vs[b][k]))).unwrap();
    let later: Vec<Vec<usize>> = [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0)]
        .iter()
        .map(|&(k, s)| vec![on_mesh(&mesh, centre), on_mesh(&mesh, extreme(k, s))])
        .collect();
    // A mesh smaller than PSB 161 (the bench's first stroke names its vertices): the first later one.
    let s1 = if mesh.n_file_vertices() < 13_826 { later[0].clone() } else { s1 };

    let mut seg = Segmenter::new(mesh.clone(), Params::default())?;
    // `ROUTE=update|onering|fresh` forces the field's route (default: the Segmenter's choice).
    if let Ok(route) = std::env::var("ROUTE") {
        seg.set_solve_method(harmseg::field::SolveMethod::parse(&route)?);
    }
    // `COLD=1`: no `prepare`; the first stroke builds the factor (a cold first stroke).
    let cold = std::env::var("COLD").is_ok_and(|v| v == "1");
    if !cold {
        let t = Instant::now();
        seg.prepare(None, &Progress::none())?;
        println!("prepare {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    }
    let (_, log, end) = propose_staged(&mut seg, &s1)?;
    let first = if cold { "cold first stroke" } else { "prepared first stroke" };
    println!("{first} {end:.1} ms (route {:?}; {})", seg.last_route(), stage_line(&log, end));
    let mut times = Vec::new();
    // Each stage's times over the timed strokes, and the time before the first stage (the paths).
    let mut spans: Vec<(String, Vec<f64>)> = Vec::new();
    let mut before = Vec::new();
    let mut hash = 0xcbf29ce484222325u64;
    // The labels in file order and the choices alone: the same whatever order the mesh has.
    let mut file_hash = 0xcbf29ce484222325u64;
    for r in 0..rounds {
        let mut round = Vec::new();
        for st in &later {
            let (p, log, end) = propose_staged(&mut seg, st)?;
            round.push(end);
            add_spans(&mut spans, &log, end);
            before.push(log.first().map_or(end, |x| x.1));
            if r == 0 {
                hash_proposal(&mut hash, &p);
                mesh.labels_to_file(&p.labels).iter().for_each(|&l| fnv(&mut file_hash, l as u64));
                fnv(&mut file_hash, p.chosen as u64);
            }
        }
        println!("round {r}: {}", round.iter().map(|t| format!("{t:.1}")).collect::<Vec<_>>().join(" "));
        times.extend(round);
    }
    println!("later stroke median {:.2} ms over {} ({} rounds of {})", median(times.clone()), times.len(), rounds, later.len());
    println!("stage medians (ms): before the solve {:.2}, {}", median(before), span_medians(spans));
    println!("proposal hash {hash:016x}, file labels and choices {file_hash:016x}");
    // Where a later stroke's time goes.
    println!("stages (ms from the call): {}", stages(&mut seg, &later[0])?);
    // `PREVIEWS=1`: then the same strokes' previews (on the part's proxy, from 100,000 vertices).
    if std::env::var("PREVIEWS").is_ok_and(|v| v == "1") {
        let (mut pt, mut spans, mut hash) = (Vec::new(), Vec::<(String, Vec<f64>)>::new(), 0xcbf29ce484222325u64);
        for r in 0..rounds {
            for st in &later {
                let (p, log, end) = preview_staged(&mut seg, st)?;
                if std::env::var_os("PREVIEW_STAGES").is_some() {
                    println!("preview {}", stage_line(&log, end));
                }
                pt.push(end);
                add_spans(&mut spans, &log, end);
                if r == 0 {
                    hash_proposal(&mut hash, &p);
                }
            }
        }
        println!("preview median {:.2} ms over {} (stage medians: {}), preview hash {hash:016x}", median(pt.clone()), pt.len(), span_medians(spans));
    }
    println!("peak resident {:.0} MiB", peak_mib());
    Ok(())
}

/// Each stage's time in `log` (from its start to the next one's, the last one's to `end`), added
/// to its list in `spans`.
fn add_spans(spans: &mut Vec<(String, Vec<f64>)>, log: &[(String, f64)], end: f64) {
    for (i, (name, at)) in log.iter().enumerate() {
        let next = log.get(i + 1).map_or(end, |x| x.1);
        match spans.iter_mut().find(|(n, _)| n == name) {
            Some((_, v)) => v.push(next - at),
            None => spans.push((name.clone(), vec![next - at])),
        }
    }
}

/// "name median, ..." over [`add_spans`]' lists.
fn span_medians(spans: Vec<(String, Vec<f64>)>) -> String {
    let spans: Vec<String> = spans.into_iter().map(|(n, v)| format!("{n} {:.2}", median(v))).collect();
    spans.join(", ")
}

/// A proposal's field, labels and choice into `hash`.
fn hash_proposal(hash: &mut u64, p: &harmseg::Segmentation) {
    p.field.iter().for_each(|x| fnv(hash, x.to_bits()));
    p.labels.iter().for_each(|&l| fnv(hash, l as u64));
    fnv(hash, p.chosen as u64);
}
