//! How often a preview (the field of a coarse proxy, issue 18) picks the exact proposal's
//! isoline, and how many faces it labels alike, on the PSB models: every simulated stroke of
//! every human segmentation (docs/EVALUATION.md's first step), each as a first cut.
//!
//!     cargo run --release -p harmseg --example preview_agreement -- PSB PROXY [SUBDIV] [IDS] [SEGS]
//!
//! PROXY: the proxy's size in vertices; SUBDIV: midpoint subdivisions of each model first (the
//! strokes and labels carry over; default 0); IDS: comma-separated model ids (default all);
//! SEGS: human segmentations per model (default all). Prints one line per model and the totals.

use harmseg::eval::simulate::simulate_strokes;
use harmseg::io::read_seg;
use harmseg::mesh::shapes::midpoint_subdivide;
use harmseg::*;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let psb = PathBuf::from(args.first().expect("PSB folder"));
    let proxy: usize = args.get(1).and_then(|s| s.parse().ok()).expect("PROXY vertices");
    let subdiv: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let ids: Vec<usize> = match args.get(3).filter(|s| *s != "all") {
        Some(s) => s.split(',').map(|x| x.parse().expect("model id")).collect(),
        None => harmseg::eval::benchmark::model_ids(&psb)?,
    };
    let max_segs: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(usize::MAX);
    let (mut n, mut same, mut ok98, mut failed) = (0usize, 0usize, 0usize, 0usize);
    let (mut sum_agree, mut min_agree) = (0.0f64, 1.0f64);
    let (mut t_preview, mut t_exact) = (Vec::new(), Vec::new());
    for id in ids {
        let base = Mesh::load(psb.join(format!("off/{id}.off")))?;
        let mut mesh = base.clone();
        for _ in 0..subdiv {
            mesh = midpoint_subdivide(&mesh);
        }
        let mesh = Arc::new(mesh);
        let mut s = Segmenter::new(mesh.clone(), Params::default())?;
        s.set_preview(0, proxy);
        s.prepare(None, &Progress::none())?;
        let mut segs: Vec<PathBuf> = std::fs::read_dir(psb.join(format!("seg/{id}")))
            .map_err(|e| HarmsegError::Failed(format!("reading the segmentations of model {id}: {e}")))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "seg"))
            .collect();
        segs.sort();
        let (mut mn, mut msame, mut magree) = (0usize, 0usize, 0.0f64);
        for path in segs.into_iter().take(max_segs) {
            let labels = base.labels_from_file(&read_seg(&path)?)?;
            let Ok(strokes) = simulate_strokes(&base, &labels) else { continue };
            for st in strokes {
                let input = vec![st.stroke.clone()];
                let t = Instant::now();
                let p = s.preview(&input[..]);
                let tp = t.elapsed().as_secs_f64() * 1e3;
                let t = Instant::now();
                let e = s.propose(&input[..]);
                let te = t.elapsed().as_secs_f64() * 1e3;
                let (Ok(p), Ok(e)) = (p, e) else {
                    failed += 1;
                    continue;
                };
                let agree = p.labels.iter().zip(&e.labels).filter(|(a, b)| a == b).count() as f64 / e.labels.len() as f64;
                let level = p.values[p.chosen] == e.values[e.chosen];
                n += 1;
                mn += 1;
                same += level as usize;
                msame += level as usize;
                ok98 += (agree >= 0.98) as usize;
                sum_agree += agree;
                magree += agree;
                min_agree = min_agree.min(agree);
                if p.preview {
                    t_preview.push(tp);
                }
                t_exact.push(te);
            }
        }
        println!(
            "model {id:3}: {} vertices, {mn} strokes, same isoline {:.1}%, mean agreement {:.4}",
            mesh.n_vertices(),
            100.0 * msame as f64 / mn.max(1) as f64,
            magree / mn.max(1) as f64
        );
    }
    let med = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    println!(
        "total: {n} strokes (proxy {proxy} vertices, {subdiv} subdivisions), same isoline {:.1}%, mean label agreement {:.4}, \
         strokes with >= 98% agreement {:.1}%, worst {:.4}, failed {failed}; median preview {:.1} ms, exact {:.1} ms",
        100.0 * same as f64 / n.max(1) as f64,
        sum_agree / n.max(1) as f64,
        100.0 * ok98 as f64 / n.max(1) as f64,
        min_agree,
        med(t_preview),
        med(t_exact)
    );
    Ok(())
}
