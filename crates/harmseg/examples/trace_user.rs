//! Prints what the corrective simulated user does on one model and human segmentation:
//! `cargo run --release --example trace_user -- PSB MODEL K [VARIANT]`.
use harmseg::eval::variant;
use harmseg::simulate::{reproduce_corrective, CorrectiveOptions, SegmenterCutter};
use harmseg::{Mesh, Segmenter};
use std::path::Path;
use std::sync::Arc;

fn main() -> harmseg::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let psb = Path::new(&a[1]);
    let (model, k) = (&a[2], &a[3]);
    let (p, b) = variant(a.get(4).map_or("default", |s| s.as_str()))?;
    let mesh = Arc::new(Mesh::load(psb.join("off").join(format!("{model}.off")))?);
    let human =
        harmseg::io::read_seg(&psb.join("seg").join(model).join(format!("{model}_{k}.seg")))?;
    let mut s = Segmenter::new(mesh, p)?;
    s.boundary = b;
    let run = reproduce_corrective(
        &mut SegmenterCutter::new(&mut s),
        &human,
        &CorrectiveOptions::default(),
    )?;
    for t in &run.targets {
        println!(
            "segment {} (neighbour {:?}): strokes {:?}",
            t.segment, t.neighbour, t.strokes
        );
        println!(
            "   ious {:?} refused {:?} accepted {}",
            t.ious, t.refused, t.accepted
        );
    }
    println!(
        "failed {} skipped {} 1-RI {:.4}",
        run.failed,
        run.skipped,
        harmseg::metrics::rand_index_error(&run.labels, &human)?
    );
    Ok(())
}
