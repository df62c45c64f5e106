//! Prints what the corrective simulated user does on one model and human segmentation:
//! `cargo run --release --example trace_user -- PSB MODEL K [VARIANT] [marks]` (`marks`: the
//! corrective user with marks).
use harmseg::eval::variant;
use harmseg::eval::simulate::{reproduce_corrective, reproduce_corrective_marks, CorrectiveOptions, SegmenterCutter};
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
    let play = if a.get(5).is_some_and(|x| x == "marks") { reproduce_corrective_marks } else { reproduce_corrective };
    let run = play(&mut SegmenterCutter::new(&mut s), &human, &CorrectiveOptions::default())?;
    for t in &run.targets {
        println!(
            "segment {} (neighbour {:?}): strokes {:?} clicks {:?}",
            t.segment, t.neighbour, t.strokes, t.clicks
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
        harmseg::eval::metrics::rand_index_error(&run.labels, &human)?
    );
    Ok(())
}
