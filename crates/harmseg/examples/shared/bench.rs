//! Shared by the timing examples (`#[path]` modules: this folder holds no `main.rs`, so cargo
//! does not build it as an example of its own).

use harmseg::{Mesh, Progress, Segmenter};
use std::time::Instant;

/// Peak resident memory of this process (`VmHWM`), in MiB (0 where /proc cannot be read).
pub fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok()))
        .unwrap_or(0.0)
        / 1024.0
}

/// PSB 161's own vertices (the first 13,826 of the file: loop and midpoint subdivision keep the
/// original vertices first) and the file id of the one nearest their centroid.
#[allow(dead_code)] // not every example proposes the bench's strokes
pub fn psb_vertices(mesh: &Mesh) -> (&[[f64; 3]], usize) {
    let n0 = mesh.n_file_vertices().min(13826);
    let vs = &mesh.file_vertices()[..n0];
    let c = vs.iter().fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]);
    let c = [c[0] / n0 as f64, c[1] / n0 as f64, c[2] / n0 as f64];
    let d2 = |p: &[f64; 3]| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
    let centre = (0..n0).min_by(|&a, &b| d2(&vs[a]).total_cmp(&d2(&vs[b]))).unwrap();
    (vs, centre)
}

/// The mesh's vertex for file vertex `v` (the examples name PSB 161's vertices in file ids).
#[allow(dead_code)] // not every example proposes the bench's strokes
pub fn on_mesh(mesh: &Mesh, v: usize) -> usize {
    mesh.vertex_from_file(v).expect("a file vertex the mesh keeps")
}

/// The strokes of benchmarks/bench_speed.py: 8732 -> 13695 (head to body of PSB 161), then the
/// vertex of largest x among PSB 161's own (`psb_vertices`) to the one nearest their centroid.
#[allow(dead_code)] // not every example proposes the bench's strokes
pub fn bench_strokes(mesh: &Mesh) -> [Vec<usize>; 2] {
    let (vs, centre) = psb_vertices(mesh);
    let n0 = vs.len();
    let right = (0..n0).max_by(|&a, &b| vs[a][0].total_cmp(&vs[b][0])).unwrap();
    let on = |v: usize| on_mesh(mesh, v);
    [vec![on(8732.min(n0 - 1)), on(13695.min(n0 - 1))], vec![on(right), on(centre)]]
}

/// The median of `v` (the upper one of an even count).
#[allow(dead_code)] // not every example takes medians
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A proposal, when each of its stages began (ms from the call, in the order the library reported
/// them) and when the call ended.
#[allow(dead_code)] // not every example reports stages
pub type Staged = (harmseg::Segmentation, Vec<(String, f64)>, f64);

/// Proposes `stroke` on `seg`, with its stages' times.
#[allow(dead_code)] // not every example reports stages
pub fn propose_staged(seg: &mut Segmenter, stroke: &[usize]) -> harmseg::Result<Staged> {
    staged(seg, stroke, false)
}

/// [`propose_staged`] for the stroke's preview ([`Segmenter::preview_with`]).
#[allow(dead_code)] // not every example times previews
pub fn preview_staged(seg: &mut Segmenter, stroke: &[usize]) -> harmseg::Result<Staged> {
    staged(seg, stroke, true)
}

fn staged(seg: &mut Segmenter, stroke: &[usize], preview: bool) -> harmseg::Result<Staged> {
    let t0 = Instant::now();
    let log = std::sync::Mutex::new(Vec::<(String, f64)>::new());
    let report = |st: &str, _f: f32| {
        let mut l = log.lock().unwrap();
        if l.last().map(|x| x.0 != st).unwrap_or(true) {
            l.push((st.to_string(), t0.elapsed().as_secs_f64() * 1e3));
        }
    };
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let progress = Progress { report: &report, cancel: &cancel };
    let strokes = vec![stroke.to_vec()];
    let p = if preview { seg.preview_with(strokes, &progress)? } else { seg.propose_with(&strokes, &progress)? };
    let end = t0.elapsed().as_secs_f64() * 1e3;
    Ok((p, log.into_inner().unwrap(), end))
}

/// Proposes `stroke` on `seg` and says when each stage began (ms from the call) and when it
/// ended: "solve @ 0.10, isolines @ 3.50, ... ; end @ 7.30".
#[allow(dead_code)] // not every example reports stages
pub fn stages(seg: &mut Segmenter, stroke: &[usize]) -> harmseg::Result<String> {
    let (_, l, end) = propose_staged(seg, stroke)?;
    Ok(stage_line(&l, end))
}

/// "solve @ 0.10, isolines @ 3.50, ... ; end @ 7.30" for a [`propose_staged`] log and its end.
#[allow(dead_code)] // not every example reports stages
pub fn stage_line(log: &[(String, f64)], end: f64) -> String {
    let stages: Vec<String> = log.iter().map(|(n, t)| format!("{n} @ {t:.2}")).collect();
    format!("{} ; end @ {end:.2}", stages.join(", "))
}
