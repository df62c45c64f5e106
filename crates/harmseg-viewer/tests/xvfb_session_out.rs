//! `main_with_args` and the real binary's `--stroke A,B --accept --session-out OUT.json` under
//! `xvfb-run` (what `harmseg_rs.view` runs): the scripted stroke's cut is accepted and the session
//! written when the window closes; without `--accept` the session is written with no cuts; a file
//! that cannot be opened exits non-zero and writes nothing.
//!
//! Needs `xvfb-run` and a Vulkan driver (`crates/harmseg-viewer/install-deps.sh`); without them the
//! binary tests fail.

use std::path::Path;
use std::process::Output;

mod common;
use common::xvfb_run;

fn text(o: &Output) -> String {
    format!(
        "status {}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("harmseg-session-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn read_json(p: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("no session at {}: {e}", p.display()));
    serde_json::from_str(&t).unwrap()
}

/// The demo stroke's ends on the sample (head front to belly front).
/// The demo stroke's ends as `--stroke` takes them: vertex ids of the sample's "file" (its
/// generated arrays, before the repair).
fn sample_stroke() -> (usize, usize) {
    let m = harmseg_viewer::sample::teddy();
    (
        m.vertex_to_file(m.nearest_vertex([0.0, 1.62, 0.7])),
        m.vertex_to_file(m.nearest_vertex([0.0, 0.2, 0.75])),
    )
}

#[test]
fn bad_arguments_return_a_failure_status_without_opening_a_window() {
    let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(harmseg_viewer::main_with_args(args(&["--help"])), 0);
    assert_eq!(harmseg_viewer::main_with_args(args(&["--bogus"])), 1);
    assert_eq!(harmseg_viewer::main_with_args(args(&["--accept"])), 1, "--accept needs --stroke");
    assert_eq!(harmseg_viewer::main_with_args(args(&["--session-out"])), 1);
    assert_eq!(harmseg_viewer::main_with_args(args(&["--stroke", "3"])), 1);
    assert_eq!(harmseg_viewer::main_with_args(args(&["a.off", "b.off"])), 1);
}

#[test]
fn scripted_stroke_accepted_and_session_written_on_close() {
    let dir = scratch("accept");
    let out = dir.join("out.json");
    let (a, b) = sample_stroke();
    let ab = format!("{a},{b}");
    let o = xvfb_run(None, &["--stroke".as_ref(), ab.as_ref(), "--accept".as_ref(), "--session-out".as_ref(), out.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("harmseg-viewer accepted: 2 parts"), "{}", text(&o));
    // One frame-rate summary of the whole run, as JSON.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let fps: Vec<serde_json::Value> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("harmseg-viewer fps-json: "))
        .map(|j| serde_json::from_str(j).unwrap())
        .collect();
    assert_eq!(fps.len(), 1, "{}", text(&o));
    let (frames, rate) = (fps[0]["frames"].as_u64().unwrap(), fps[0]["fps"].as_f64().unwrap());
    let (slowest, app) = (fps[0]["slowest_frame_ms"].as_f64().unwrap(), fps[0]["slowest_app_ms"].as_f64().unwrap());
    assert!(frames > 0 && rate > 0.0 && app > 0.0 && slowest > 0.0, "{}", text(&o));
    let s = read_json(&out);
    assert_eq!(s["format"], "harmseg-session");
    let cuts = s["cuts"].as_array().expect("cuts");
    assert_eq!(cuts.len(), 1, "{s}");
    let stroke: Vec<usize> = serde_json::from_value(cuts[0]["strokes"][0].clone()).unwrap();
    assert_eq!((stroke[0], *stroke.last().unwrap()), (a, b), "the cut's stroke runs from A to B");
    assert_eq!(s["parts"].as_array().map(|p| p.len()), Some(2));
    // Nothing but the session is left in the folder (the write is atomic).
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("out.json")]);
}

#[test]
fn without_accept_the_session_is_written_with_no_cuts() {
    let dir = scratch("noaccept");
    let out = dir.join("out.json");
    let (a, b) = sample_stroke();
    let ab = format!("{a},{b}");
    let o = xvfb_run(None, &["--stroke".as_ref(), ab.as_ref(), "--session-out".as_ref(), out.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o));
    let s = read_json(&out);
    assert_eq!(s["cuts"].as_array().map(|c| c.len()), Some(0), "{s}");
}

#[test]
fn a_file_that_cannot_be_opened_exits_non_zero_and_writes_nothing() {
    let dir = scratch("missing");
    let out = dir.join("out.json");
    let missing = dir.join("no-such-mesh.off");
    let o = xvfb_run(None, &[missing.as_os_str(), "--stroke".as_ref(), "0,1".as_ref(), "--session-out".as_ref(), out.as_os_str()]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-mesh.off"), "{}", text(&o));
    assert!(!out.exists());
    let png = dir.join("shot.png");
    let o = xvfb_run(None, &[missing.as_os_str(), "--screenshot".as_ref(), png.as_os_str()]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(!png.exists());
}

/// A session opened by a relative path from another working directory: its mesh path is
/// resolved against the session file, the scripted stroke adds a cut, and OUT.json (relative to
/// the working directory) holds both cuts with the first one's labels kept.
#[test]
fn a_session_opens_by_a_relative_path_from_another_working_directory() {
    let dir = scratch("relative");
    for d in ["data", "sessions", "work"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
    }
    let teddy = harmseg_viewer::sample::teddy();
    let mesh_path = dir.join("data").join("teddy.off");
    harmseg::io::write_mesh(&mesh_path, teddy.vertices(), teddy.faces()).unwrap();
    let mesh = std::sync::Arc::new(harmseg::Mesh::load(&mesh_path).unwrap());
    // The head cut, as the library (CLI, Python) writes it.
    let (a, b) = sample_stroke();
    let mut seg = harmseg::Segmenter::new(mesh.clone(), harmseg::Params::default()).unwrap();
    seg.add_stroke(&harmseg::stroke_path(&mesh, &[a, b]).unwrap()).unwrap();
    let session = dir.join("sessions").join("head.json");
    harmseg::session::Session::from_segmenter(Some(&mesh_path), &seg).unwrap().save(&session).unwrap();
    let before = seg.labels().to_vec();
    // The second stroke: right hand to chest, inside the body.
    let hand = mesh.nearest_vertex([1.35, -0.1, 0.35]);
    let chest = mesh.nearest_vertex([0.25, 0.2, 0.7]);
    let ab = format!("{hand},{chest}");

    let work = dir.join("work");
    let o = xvfb_run(
        Some(&work),
        &["../sessions/head.json".as_ref(), "--stroke".as_ref(), ab.as_ref(), "--accept".as_ref(), "--session-out".as_ref(), "out.json".as_ref()],
    );
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.join("work").join("out.json");
    assert_eq!(read_json(&out)["mesh"]["path"], "../data/teddy.off", "relative to OUT.json");
    let s = harmseg::session::Session::load(&out).unwrap();
    assert_eq!(s.cuts.len(), 2, "one more cut");
    let replayed = s.replay().unwrap();
    assert_eq!(replayed.n_parts(), 3);
    let after = replayed.labels();
    let cut_part = before[mesh.faces().iter().position(|t| t.contains(&hand)).unwrap()];
    for (f, (&old, &new)) in before.iter().zip(after).enumerate() {
        if old != cut_part {
            assert_eq!(new, old, "face {f} outside the cut part changed its label");
        } else {
            assert!(new == old || new == 2, "face {f}: {old} -> {new}");
        }
    }
    assert!(after.iter().filter(|&&l| l == 2).count() > 100, "the arm is cut off");
}

/// File ids of two vertices three rings from the scripted stroke's cut with the viewer's default
/// parameters: one below it (in the rest) and one above it (in the new part).
fn sample_marks() -> (usize, usize) {
    let m = std::sync::Arc::new(harmseg_viewer::sample::teddy());
    let (a, b) = sample_stroke();
    let path = harmseg::stroke_path(&m, &[m.vertex_from_file(a).unwrap(), m.vertex_from_file(b).unwrap()]).unwrap();
    let mut seg = harmseg::Segmenter::new(m.clone(), harmseg::Params::default()).unwrap();
    let p = seg.propose(&[path]).unwrap();
    let new = p.labels.iter().copied().max().unwrap();
    let beside = |new_side: bool, toward: [f64; 3]| {
        let v = harmseg_viewer::sample::vertex_beside_cut(&m, &|f| p.labels[f] == new, new_side, 3, toward).unwrap();
        m.vertex_to_file(v)
    };
    (beside(false, [0.0, 0.7, 0.8]), beside(true, [0.0, 1.2, 0.8]))
}

#[test]
fn scripted_marks_go_with_the_accepted_cut_into_the_session() {
    let dir = scratch("marks");
    let out = dir.join("out.json");
    let (a, b) = sample_stroke();
    let (below, above) = sample_marks();
    let ab = format!("{a},{b}");
    let (i, o) = (below.to_string(), above.to_string());
    let args: Vec<&std::ffi::OsStr> = vec![
        "--stroke".as_ref(),
        ab.as_ref(),
        "--inside".as_ref(),
        i.as_ref(),
        "--outside".as_ref(),
        o.as_ref(),
        "--accept".as_ref(),
        "--session-out".as_ref(),
        out.as_os_str(),
    ];
    let run = xvfb_run(None, &args);
    assert!(run.status.success(), "{}", text(&run));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("harmseg-viewer latency: marks of stroke 1"), "{}", text(&run));
    assert!(stdout.contains("\"kind\": \"mark\""), "{}", text(&run));
    let s = harmseg::session::Session::load(&out).unwrap();
    assert_eq!((s.cuts[0].inside.clone(), s.cuts[0].outside.clone()), (vec![vec![below]], vec![vec![above]]));
    // The replayed cut honours them.
    let m = std::sync::Arc::new(harmseg_viewer::sample::teddy());
    let r = s.replay_on(m.clone()).unwrap();
    let label_at = |file_v: usize| {
        let v = m.vertex_from_file(file_v).unwrap();
        let f = m.faces().iter().position(|t| t.contains(&v)).unwrap();
        r.labels()[f]
    };
    assert_eq!((label_at(below), label_at(above)), (1, 0));
}

#[test]
fn a_scripted_mark_the_library_refuses_exits_with_its_message() {
    let dir = scratch("badmark");
    let out = dir.join("out.json");
    let (a, b) = sample_stroke();
    let (below, _) = sample_marks();
    let ab = format!("{a},{b}");
    let v = below.to_string();
    let run = xvfb_run(None, &[
        "--stroke".as_ref(),
        ab.as_ref(),
        "--inside".as_ref(),
        v.as_ref(),
        "--outside".as_ref(),
        v.as_ref(),
        "--session-out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(run.status.code(), Some(2), "{}", text(&run));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("mark refused") && stderr.contains("both"), "{}", text(&run));
}
