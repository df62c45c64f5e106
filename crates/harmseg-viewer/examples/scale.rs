//! Scale run on a ~1M-triangle teddy (about a minute on 2 cores): polygonizing, the viewer's
//! mesh data, picking, loading a PLY into the viewer state, a stroke and an accept, timed.
//! `cargo run --release -p harmseg-viewer --example scale`
//! (A benchmark, not a test: speed is measured by benchmarks; it was an ignored test before.)

use harmseg_viewer::state::MeshData;
use harmseg_viewer::ViewerState;
use std::time::{Duration, Instant};

fn main() {
    let t = Instant::now();
    let mesh = harmseg_viewer::sample::teddy_with_spacing(0.0068);
    println!("polygonized {} faces in {:.1} s", mesh.n_faces(), t.elapsed().as_secs_f64());
    assert!(mesh.n_faces() > 950_000, "{} faces", mesh.n_faces());
    let t = Instant::now();
    let data = MeshData::new(mesh, "big teddy".into(), None);
    println!("BVH, normals, adjacency in {:.2} s", t.elapsed().as_secs_f64());
    let cam = harmseg_viewer::camera::Camera::looking_at(data.center, data.radius);
    let mut worst = Duration::ZERO;
    for i in 0..200 {
        let r = cam.ray(0.3 + 0.002 * i as f32, 0.5, 1.5);
        let t = Instant::now();
        let _ = data.bvh.cast(&r);
        worst = worst.max(t.elapsed());
    }
    println!("slowest of 200 picks: {:.1} us", worst.as_secs_f64() * 1e6);
    // The whole stroke -> proposal path on the worker.
    let dir = std::env::temp_dir().join(format!("harmseg-scale-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big-teddy.ply");
    data.mesh.save(&path).unwrap();
    let mut s = ViewerState::default();
    let t = Instant::now();
    s.open_path(&path);
    assert!(s.wait_idle(Duration::from_secs(600)));
    println!("loaded the PLY in the viewer state in {:.1} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    harmseg_viewer::app::demo_stroke(&mut s);
    assert!(s.wait_idle(Duration::from_secs(600)));
    println!("stroke -> proposal in {:.1} s ({:?})", t.elapsed().as_secs_f64(), s.error);
    let t = Instant::now();
    assert!(s.accept());
    println!("accept in {:.0} ms; {} parts", t.elapsed().as_secs_f64() * 1e3, s.n_parts());
    std::fs::remove_dir_all(&dir).ok();
}
