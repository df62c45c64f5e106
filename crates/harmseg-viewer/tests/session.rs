//! One session format: the viewer writes and reads the library's `harmseg::session::Session`.
//! A session the viewer saves replays in the library to the same labels; a session the library
//! writes (as the CLI and Python do) opens in the viewer with the same labels, cuts and part
//! names; the viewer's old version 1 files still open.

use harmseg::session::Session;
use harmseg::{Mesh, Params, Segmenter};
use harmseg_viewer::app::demo_stroke;
use harmseg_viewer::state::CutParams;
use harmseg_viewer::ViewerState;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

const T: Duration = Duration::from_secs(120);

/// A fresh folder with the sample written as `data/teddy.off`.
fn folder_with_teddy(name: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("harmseg-viewer-session-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("data")).unwrap();
    std::fs::create_dir_all(dir.join("sessions")).unwrap();
    let m = harmseg_viewer::sample::teddy();
    let mesh = dir.join("data").join("teddy.off");
    harmseg::io::write_mesh(&mesh, m.vertices(), m.faces()).unwrap();
    (dir, mesh)
}

/// The arm stroke of the sample (right hand to chest), along its shortest path.
fn arm_stroke(m: &Mesh) -> Vec<usize> {
    let hand = m.nearest_vertex([1.35, -0.1, 0.35]);
    let chest = m.nearest_vertex([0.25, 0.2, 0.7]);
    harmseg::stroke_path(m, &[hand, chest]).unwrap()
}

/// The demo stroke (head front to belly front), along its shortest path.
fn head_stroke(m: &Mesh) -> Vec<usize> {
    let a = m.nearest_vertex([0.0, 1.62, 0.7]);
    let b = m.nearest_vertex([0.0, 0.2, 0.75]);
    harmseg::stroke_path(m, &[a, b]).unwrap()
}

fn open(path: &std::path::Path) -> ViewerState {
    let mut s = ViewerState::default();
    s.open_path(path);
    assert!(s.wait_idle(T), "{} did not open", path.display());
    assert!(s.error.is_none(), "{:?}", s.error);
    s
}

#[test]
fn a_session_saved_by_the_viewer_replays_in_the_library() {
    let (dir, mesh) = folder_with_teddy("viewer");
    let mut s = open(&mesh);
    s.params = CutParams::paper();
    s.params_changed();
    assert!(s.wait_idle(T));
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    // Another row than the score's, then a second cut with boundary optimization.
    let chosen = s.proposal().unwrap().seg.chosen;
    let other = if chosen > 0 { chosen - 1 } else { chosen + 1 };
    s.select_row(other);
    assert!(s.wait_idle(T));
    assert!(s.accept());
    s.params.boundary = harmseg::Boundary::Optimize { levels: 1, eta: 0.5, lambda: 1.0 };
    s.params_changed();
    assert!(s.wait_idle(T));
    let m = s.mesh().unwrap().clone();
    s.add_stroke_vertices(&arm_stroke(&m), false);
    assert!(s.wait_idle(T));
    assert!(s.accept(), "{:?}", s.error);
    s.rename_part(1, "head");
    s.set_part_color(2, Some([10, 200, 30]));
    s.set_part_visible(0, false);
    assert_eq!(s.part_color_u8(2), [10, 200, 30], "a part's own colour is shown");
    assert_eq!(s.part_color_u8(1), harmseg_viewer::palette::part_color_u8(1));

    let path = dir.join("sessions").join("viewer.json");
    assert!(s.wait_idle(T), "the worker publishes the document");
    s.save_session(&path).unwrap();
    assert!(!s.dirty);
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(json["version"], 2);
    assert_eq!(json["mesh"]["path"], "../data/teddy.off", "the mesh path is relative to the session");
    assert_eq!(json["cuts"][0]["row"], other);
    assert_eq!(json["cuts"][1]["params"]["boundary"], "optimize");

    let lib = Session::load(&path).unwrap();
    let replayed = lib.replay().unwrap();
    assert_eq!(replayed.labels(), s.labels(), "the library replays the viewer's labels");
    assert_eq!(replayed.cuts(), s.cuts());
    assert_eq!(replayed.cuts()[0].row, Some(other));
    let names: Vec<&str> = replayed.parts().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["part 0", "head", "part 2"]);
    assert_eq!(replayed.parts()[2].color, Some([10, 200, 30]));
    assert!(!replayed.parts()[0].visible);
    assert_eq!(lib.labels, harmseg::export::file_labels(&m, s.labels()).unwrap());

    // And back in the viewer.
    let r = open(&path);
    assert_eq!(r.labels(), s.labels());
    assert_eq!(r.cuts(), s.cuts());
    assert_eq!(r.document().parts, s.document().parts);
}

#[test]
fn a_session_written_by_the_library_opens_in_the_viewer() {
    let (dir, mesh_path) = folder_with_teddy("library");
    let mesh = Arc::new(Mesh::load(&mesh_path).unwrap());
    let mut seg = Segmenter::new(mesh.clone(), Params::default()).unwrap();
    seg.add_stroke(&head_stroke(&mesh)).unwrap();
    let p = seg.propose(&[arm_stroke(&mesh)]).unwrap();
    let other = if p.chosen > 0 { p.chosen - 1 } else { p.chosen + 1 };
    let picked = seg.choose_row(&p, Some(other)).unwrap();
    seg.accept(&picked).unwrap();
    let mut head = seg.parts()[1].clone();
    head.name = "head".into();
    seg.set_part(1, head).unwrap();
    let path = dir.join("sessions").join("library.json");
    // As the CLI and Python write it.
    Session::from_segmenter(Some(&mesh_path), &seg).unwrap().save(&path).unwrap();

    let s = open(&path);
    assert_eq!(s.labels(), seg.labels());
    assert_eq!(s.n_parts(), 3);
    assert_eq!(s.cuts(), seg.cuts());
    assert_eq!(s.cuts()[1].row, Some(other));
    assert_eq!(s.document().parts, seg.parts());
    assert_eq!(s.part(1).unwrap().name, "head");
    assert_eq!(s.session_path.as_deref(), Some(path.as_path()));
    // The next stroke's parameters are the session's.
    assert_eq!(s.params, CutParams::default());
}

#[test]
fn an_old_viewer_session_still_opens() {
    // Version 1 as the viewer wrote it: the sample (mesh null), per-cut viewer parameters, a row.
    let m = Arc::new(harmseg_viewer::sample::teddy());
    let stroke = head_stroke(&m);
    let mut lib = Segmenter::paper(m.clone()).unwrap();
    let p = lib.propose(std::slice::from_ref(&stroke)).unwrap();
    let params = serde_json::json!({
        "kind": "concavity", "sigma": 0.5, "formulation": "least_squares", "weight": 1000.0,
        "n_isolines": 15, "score_sigma": 2.0, "optimize_boundary": false, "boundary_levels": 1
    });
    let v1 = serde_json::json!({
        "format": "harmseg-session", "version": 1, "mesh": null, "params": params,
        "cuts": [ { "strokes": [stroke], "params": params, "row": p.chosen } ],
        "parts": [ { "name": "body", "visible": true }, { "name": "head", "visible": true } ]
    });
    let dir = std::env::temp_dir().join(format!("harmseg-viewer-session-{}-v1", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("old.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v1).unwrap()).unwrap();
    lib.accept(&p).unwrap();

    let s = open(&path);
    assert_eq!(s.labels(), lib.labels());
    assert_eq!(s.part(1).unwrap().name, "head");
    assert_eq!(s.cuts().len(), 1);
}

/// A session the library writes with side marks (as the CLI and Python do) opens in the viewer
/// with the marked cut replayed; a mark of the next cut goes on top, and the viewer's session
/// holds both cuts' marks.
#[test]
fn a_session_with_marks_written_by_the_library_opens_in_the_viewer() {
    let (dir, mesh_path) = folder_with_teddy("marks");
    let mesh = Arc::new(Mesh::load(&mesh_path).unwrap());
    let mut seg = Segmenter::new(mesh.clone(), Params::default()).unwrap();
    let plain = seg.propose(&[head_stroke(&mesh)]).unwrap();
    let new = plain.labels.iter().copied().max().unwrap();
    // An inside mark three rings below the plain cut, in front.
    let below = harmseg_viewer::sample::vertex_beside_cut(&mesh, &|f| plain.labels[f] == new, false, 3, [0.0, 0.7, 0.8])
        .unwrap();
    let input = harmseg::CutInput::new(vec![head_stroke(&mesh)]).with_marks(vec![vec![below]], vec![]);
    let marked = seg.propose(input).unwrap();
    assert_ne!(marked.labels, plain.labels, "the mark moves the cut");
    seg.accept(&marked).unwrap();
    let path = dir.join("sessions").join("marks.json");
    Session::from_segmenter(Some(&mesh_path), &seg).unwrap().save(&path).unwrap();
    assert_eq!(Session::load(&path).unwrap().cuts[0].inside, vec![vec![mesh.vertex_to_file(below)]]);

    let mut s = open(&path);
    assert_eq!(s.labels(), seg.labels());
    assert_eq!(s.cuts(), seg.cuts());
    assert_eq!(s.cuts()[0].inside, vec![vec![below]]);
    // The arm's cut with an outside mark on the arm, two rings from its cut.
    s.add_stroke_vertices(&arm_stroke(&mesh), false);
    assert!(s.wait_idle(T));
    let p = s.proposal().unwrap().clone();
    let arm = harmseg_viewer::sample::vertex_beside_cut(&mesh, &|f| p.seg.labels[f] == p.new_label, true, 2, [0.6, 0.1, 0.6])
        .unwrap();
    assert!(s.add_mark(harmseg_viewer::state::Side::Outside, &[arm]));
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?} {}", s.error, s.status);
    assert!(s.accept());
    let out = dir.join("sessions").join("marks2.json");
    assert!(s.wait_idle(T), "the worker publishes the document");
    s.save_session(&out).unwrap();
    let lib = Session::load(&out).unwrap();
    assert_eq!(lib.cuts[0].inside, vec![vec![mesh.vertex_to_file(below)]]);
    assert_eq!(lib.cuts[1].outside, vec![vec![mesh.vertex_to_file(arm)]]);
    assert_eq!(lib.replay().unwrap().labels(), s.labels());
}
