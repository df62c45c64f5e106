//! Session files version 2 (docs/SESSION.md), the picked candidate row and the candidates' level
//! sets (issue 11 items 1-2): round trips with relative paths, both version 1 variants, refusals.

use harmseg::session::{Session, FORMAT};
use harmseg::mesh::shapes::tube;
use harmseg::{Boundary, HarmsegError, Mesh, Params, PartInfo, Segmentation, Segmenter};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A tube with two necks (z = 1.3 and z = 2.7): two cuts in a row.
fn two_necks() -> Mesh {
    let g = |z: f64, c: f64| (-((z - c) / 0.3).powi(2)).exp();
    tube(24, 60, 4.0, true, move |z| 1.0 - 0.5 * g(z, 1.3) - 0.5 * g(z, 2.7))
}
const N: usize = 24;
fn first_stroke() -> Vec<usize> {
    vec![5 * N, 30 * N]
}
fn second_stroke() -> Vec<usize> {
    vec![55 * N + 3, 34 * N + 3]
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harmseg-session-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The mesh written as `<dir>/meshes/necks.off`, loaded back from the file.
fn mesh_file(dir: &Path) -> (PathBuf, Arc<Mesh>) {
    let m = two_necks();
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    let p = dir.join("meshes").join("necks.off");
    harmseg::io::write_mesh(&p, m.vertices(), m.faces()).unwrap();
    let loaded = Arc::new(Mesh::load(&p).unwrap());
    (p, loaded)
}

/// Independent of the library's cut: the faces of `mesh` whose mean field is >= tau, connected
/// through such faces to a face using `start` (METHOD.md 7's start side).
fn start_side(mesh: &Mesh, u: &[f64], tau: f64, start: usize) -> Vec<bool> {
    let f = mesh.faces();
    let high: Vec<bool> = f.iter().map(|t| (u[t[0]] + u[t[1]] + u[t[2]]) / 3.0 >= tau).collect();
    let mut side = vec![false; f.len()];
    let mut q: VecDeque<usize> = (0..f.len()).filter(|&i| high[i] && f[i].contains(&start)).collect();
    for &i in &q {
        side[i] = true;
    }
    while let Some(i) = q.pop_front() {
        for j in 0..f.len() {
            if !side[j] && high[j] && f[j].iter().filter(|v| f[i].contains(v)).count() == 2 {
                side[j] = true;
                q.push_back(j);
            }
        }
    }
    side
}

fn other_row(seg: &Segmentation) -> usize {
    // A row two away from the score's choice, inside the table.
    if seg.best + 2 < seg.values.len() {
        seg.best + 2
    } else {
        seg.best - 2
    }
}

#[test]
fn a_picked_row_cuts_at_that_rows_isoline() {
    let m = Arc::new(two_necks());
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.boundary = Boundary::AsCut;
    let seg = s.propose(&[first_stroke()]).unwrap();
    assert_eq!((seg.chosen, seg.picked), (seg.best, None));
    let r = other_row(&seg);
    let picked = s.choose_row(&seg, Some(r)).unwrap();
    assert_eq!((picked.chosen, picked.best, picked.picked), (r, seg.best, Some(r)));
    let want = start_side(&m, &seg.field, seg.values[r], first_stroke()[0]);
    let got: Vec<bool> = picked.labels.iter().map(|&l| l == 1).collect();
    assert_eq!(got, want, "the picked row's cut is not its isoline's start side");
    assert_ne!(picked.labels, seg.labels, "the picked row gave the chosen row's cut");
    // Back to the score's choice.
    assert_eq!(s.choose_row(&picked, None).unwrap().labels, seg.labels);
    assert!(s.choose_row(&seg, Some(seg.values.len())).is_err());
    // Accepting records the row.
    s.accept(&picked).unwrap();
    assert_eq!(s.cuts()[0].row, Some(r));
}

#[test]
fn a_picked_row_gets_the_boundary_optimization_too() {
    let m = Arc::new(two_necks());
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.boundary = Boundary::Optimize { levels: 1, eta: 0.5, lambda: 1.0 };
    let seg = s.propose(&[first_stroke()]).unwrap();
    let r = other_row(&seg);
    let picked = s.choose_row(&seg, Some(r)).unwrap();
    let refined = picked.refinement.as_ref().expect("the picked row was not refined");
    // The refined boundary follows the picked row's isoline, not the chosen one's: the field at
    // the refined mesh's boundary edges is nearer to tau_r.
    let (tr, tb) = (seg.values[r], seg.values[seg.best]);
    let rm = &refined.mesh;
    let (mut dr, mut db, mut n) = (0.0, 0.0, 0);
    for (e, ef) in rm.edges().iter().zip(rm.edge_faces()) {
        if ef[1] != harmseg::mesh::NO_FACE && refined.labels[ef[0]] != refined.labels[ef[1]] {
            let u = 0.5 * (refined.field[e[0]] + refined.field[e[1]]);
            dr += (u - tr).abs();
            db += (u - tb).abs();
            n += 1;
        }
    }
    assert!(n > 0);
    assert!(dr < 0.5 * db, "the refined boundary is not at the picked row: {dr} vs {db} over {n} edges");
    assert_eq!(picked.boundary(), s.boundary);
}

#[test]
fn candidate_segments_hold_every_row_and_the_cut() {
    let m = Arc::new(two_necks());
    let mut s = Segmenter::new(m, Params::default()).unwrap();
    let seg = s.propose(&[first_stroke()]).unwrap();
    let rows = seg.candidate_segments().unwrap();
    assert_eq!(rows.len(), seg.values.len());
    // Each segment's ends lie at the row's value of the field, interpolated along the segment's
    // face: checked through the cut's own polylines, whose consecutive points are segments.
    let chosen = &rows[seg.chosen];
    for line in &seg.cut {
        let k = line.points.len();
        for i in 0..if line.closed { k } else { k - 1 } {
            let (a, b) = (line.points[i], line.points[(i + 1) % k]);
            assert!(
                chosen.iter().any(|s| (s[0] == a && s[1] == b) || (s[0] == b && s[1] == a)),
                "segment {i} of the cut is not among the chosen row's segments"
            );
        }
    }
    // A ring around the tube at every row: at least one segment per face around (24).
    for (i, row) in rows.iter().enumerate() {
        assert!(row.len() >= N, "row {i} has {} segments", row.len());
    }
}

/// Two cuts, the second with another boundary mode and a picked row, a named part.
fn two_cuts(mesh: Arc<Mesh>) -> Segmenter {
    let mut s = Segmenter::new(mesh, Params::default()).unwrap();
    s.add_stroke(&first_stroke()).unwrap();
    s.boundary = Boundary::Optimize { levels: 1, eta: 0.5, lambda: 1.0 };
    s.params.n_isolines = 11;
    let seg = s.propose(&[second_stroke()]).unwrap();
    let seg = s.choose_row(&seg, Some(other_row(&seg))).unwrap();
    s.accept(&seg).unwrap();
    s.set_part(2, PartInfo { name: "end cap".into(), color: Some([10, 200, 30]), visible: false }).unwrap();
    s
}

#[test]
fn a_session_round_trips_with_the_mesh_path_relative_to_the_session_file() {
    let d = tmp("roundtrip");
    let (mp, mesh) = mesh_file(&d);
    let s = two_cuts(mesh);
    std::fs::create_dir_all(d.join("sessions")).unwrap();
    let sp = d.join("sessions").join("s.json");
    Session::from_segmenter(Some(&mp), &s).unwrap().save(&sp).unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&sp).unwrap()).unwrap();
    assert_eq!(doc["format"], FORMAT);
    assert_eq!(doc["version"], 2);
    assert_eq!(doc["mesh"]["path"], "../meshes/necks.off");
    assert_eq!(doc["cuts"][0]["row"], serde_json::Value::Null);
    assert!(doc["cuts"][1]["row"].is_u64());
    assert_eq!(doc["cuts"][1]["params"]["boundary"], "optimize");
    assert_eq!(doc["cuts"][1]["params"]["n_isolines"], 11);
    assert_eq!(doc["parts"][2]["name"], "end cap");
    // Moved together, the session still finds its mesh.
    let moved = d.join("moved");
    std::fs::rename(&d.join("meshes"), &d.join("moved_meshes")).unwrap();
    std::fs::create_dir_all(moved.join("sessions")).unwrap();
    std::fs::rename(&d.join("moved_meshes"), &moved.join("meshes")).unwrap();
    std::fs::copy(&sp, moved.join("sessions").join("s.json")).unwrap();
    let back = Session::load(&moved.join("sessions").join("s.json")).unwrap();
    let r = back.replay().unwrap();
    assert_eq!(r.labels(), s.labels());
    assert_eq!(r.cuts(), s.cuts());
    assert_eq!(r.parts(), s.parts());
    assert_eq!(r.params, s.params);
    assert_eq!(r.boundary, s.boundary);
    // Undo history included: the replayed cuts undo one by one.
    let mut r = r;
    assert!(r.undo() && r.undo() && !r.undo());
    assert_eq!(r.n_parts(), 1);
}

#[test]
fn a_mesh_with_no_file_replays_on_the_mesh() {
    let m = Arc::new(two_necks());
    let s = two_cuts(m.clone());
    let sess = Session::from_segmenter(None, &s).unwrap();
    assert!(sess.mesh.path.is_none() && sess.mesh.sha256.is_none());
    let d = tmp("nofile");
    sess.save(&d.join("s.json")).unwrap();
    let back = Session::load(&d.join("s.json")).unwrap();
    assert!(back.replay().err().unwrap().to_string().contains("no file"));
    assert_eq!(back.replay_on(m).unwrap().labels(), s.labels());
    // Another mesh is refused.
    let other = Arc::new(tube(20, 30, 4.0, true, |_| 1.0));
    assert!(back.replay_on(other).err().unwrap().to_string().contains("vertices"));
}

#[test]
fn version_1_files_of_the_library_and_of_the_viewer_are_read() {
    let d = tmp("v1");
    let (mp, mesh) = mesh_file(&d);
    let mut s = Segmenter::new(mesh, Params::default()).unwrap();
    s.add_stroke(&first_stroke()).unwrap();
    s.add_stroke(&second_stroke()).unwrap();
    let p = serde_json::to_value(harmseg::session::SessionParams::new(&s.params, s.boundary)).unwrap();
    let sha = harmseg::session::file_sha256(&mp).unwrap();
    let lib_v1 = serde_json::json!({
        "format": "harmseg-session", "version": 1,
        "mesh": { "path": "meshes/necks.off", "sha256": sha, "n_vertices": s.mesh().n_file_vertices(), "n_faces": s.mesh().n_file_faces() },
        "params": p, "cuts": [{ "strokes": [first_stroke()] }, { "strokes": [second_stroke()] }],
        "labels": s.labels(),
    });
    std::fs::write(d.join("lib.json"), serde_json::to_vec(&lib_v1).unwrap()).unwrap();
    let r = Session::load(&d.join("lib.json")).unwrap().replay().unwrap();
    assert_eq!(r.labels(), s.labels());
    assert_eq!(r.parts().len(), 3);

    // The viewer's version 1: mesh as a path string, its own parameter shape per cut, the row.
    let ui = serde_json::json!({
        "kind": "cotangent", "sigma": 0.5, "formulation": "least_squares", "weight": 1000.0,
        "n_isolines": 15, "score_sigma": 2.0, "optimize_boundary": false, "boundary_levels": 1,
        "exclude_ends": true, "end_fraction": 0.1,
    });
    let first = s.cuts().len();
    assert_eq!(first, 2);
    // Version 1 knew no snapping cut: its cuts are isolines.
    let mut t = Segmenter::new(s.mesh().clone(), Params::default()).unwrap();
    t.boundary = Boundary::AsCut;
    let seg = t.propose(&[first_stroke()]).unwrap();
    let row = other_row(&seg);
    let seg = t.choose_row(&seg, Some(row)).unwrap();
    t.accept(&seg).unwrap();
    let viewer_v1 = serde_json::json!({
        "format": "harmseg-session", "version": 1, "mesh": mp.to_string_lossy(),
        "params": ui, "cuts": [{ "strokes": [first_stroke()], "params": ui, "row": row }],
        "parts": [{ "name": "body", "visible": true }, { "name": "cap", "visible": false }],
    });
    std::fs::write(d.join("viewer.json"), serde_json::to_vec(&viewer_v1).unwrap()).unwrap();
    let r = Session::load(&d.join("viewer.json")).unwrap().replay().unwrap();
    assert_eq!(r.labels(), t.labels());
    assert_eq!(r.cuts()[0].row, Some(row));
    assert_eq!(r.parts()[1].name, "cap");
    assert!(!r.parts()[1].visible);
    // Saved again, it is a version 2 file that replays the same.
    Session::from_segmenter(Some(&mp), &r).unwrap().save(&d.join("again.json")).unwrap();
    assert_eq!(Session::load(&d.join("again.json")).unwrap().replay().unwrap().labels(), t.labels());
}

#[test]
fn a_changed_mesh_a_newer_version_and_another_format_are_refused() {
    let d = tmp("refuse");
    let (mp, mesh) = mesh_file(&d);
    let mut s = Segmenter::new(mesh, Params::default()).unwrap();
    s.add_stroke(&first_stroke()).unwrap();
    let sp = d.join("s.json");
    Session::from_segmenter(Some(&mp), &s).unwrap().save(&sp).unwrap();
    let mut text = std::fs::read_to_string(&mp).unwrap();
    text.push('\n');
    std::fs::write(&mp, text).unwrap();
    assert!(Session::load(&sp).unwrap().replay().err().unwrap().to_string().contains("has changed"));
    std::fs::write(&sp, r#"{"format": "harmseg-session", "version": 3}"#).unwrap();
    assert!(Session::load(&sp).unwrap_err().to_string().contains("version 3"));
    std::fs::write(&sp, r#"{"format": "other", "version": 2}"#).unwrap();
    assert!(Session::load(&sp).unwrap_err().to_string().contains("not a harmseg session"));
}

#[test]
fn undo_and_redo_keep_each_cuts_record_and_part() {
    let m = Arc::new(two_necks());
    let mut s = two_cuts(m);
    let (cuts, parts) = (s.cuts().to_vec(), s.parts().to_vec());
    assert!(s.undo());
    assert_eq!((s.cuts().len(), s.parts().len()), (1, 2));
    assert!(s.redo());
    assert_eq!(s.cuts(), &cuts[..]);
    assert_eq!(s.parts(), &parts[..]);
    assert!(s.set_part(3, PartInfo::new(3)).is_err());
}

/// A session records how its mesh was read (`strict`, `weld`) and replays the file the same way:
/// the two-neck tube written with ring 30 duplicated (the upper half uses the copies), read with
/// `weld: false`, is two open halves, and the cut of the lower half replays only on those; read
/// with the defaults (welded) the same strokes give another cut, which the replay refuses.
#[test]
fn a_session_replays_with_the_load_options_it_was_made_with() {
    use harmseg::LoadOptions;
    let dir = tmp("load-options");
    let m = two_necks();
    let split = 30;
    let mut verts = m.vertices().to_vec();
    let copies: Vec<usize> = (0..N).map(|i| {
        verts.push(verts[split * N + i]);
        verts.len() - 1
    }).collect();
    // Faces above the split ring use its copies.
    let faces: Vec<[usize; 3]> = m
        .faces()
        .iter()
        .map(|t| {
            let above = t.iter().any(|&v| v >= (split + 1) * N && v < m.n_vertices());
            t.map(|v| if above && v / N == split && v < m.n_vertices() { copies[v % N] } else { v })
        })
        .collect();
    let p = dir.join("split.off");
    harmseg::io::write_mesh(&p, &verts, &faces).unwrap();
    let apart = LoadOptions { strict: false, weld: false };
    let open = Arc::new(Mesh::load_with(&p, &apart).unwrap());
    assert_eq!(open.n_components(), 2, "kept apart, the halves are two components");
    assert_eq!(Mesh::load(&p).unwrap().n_components(), 1, "welded, one tube");
    let mut s = Segmenter::new(open.clone(), Params::default()).unwrap();
    let seg = s.propose(&[vec![3 * N, 27 * N + 5]]).unwrap();
    s.accept(&seg).unwrap();
    let file = dir.join("split.json");
    Session::from_segmenter(Some(&p), &s).unwrap().save(&file).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["mesh"]["load"], serde_json::json!({"strict": false, "weld": false}), "{text}");
    let back = Session::load(&file).unwrap().replay().unwrap();
    assert_eq!(back.mesh().n_components(), 2, "replayed on the halves");
    assert_eq!(back.labels(), s.labels());
    // Without the record, the file is welded and the same strokes cut the whole tube.
    let mut json = json;
    json["mesh"].as_object_mut().unwrap().remove("load");
    std::fs::write(&file, serde_json::to_string(&json).unwrap()).unwrap();
    // (Its labels differ from the halves' by less than the replay's tolerance or by more.)
    match Session::load(&file).unwrap().replay() {
        Ok(w) => {
            assert_eq!(w.mesh().n_components(), 1, "without the record the file is welded");
            assert_ne!(w.labels(), s.labels(), "the welded replay reproduced the halves' labels exactly");
        }
        Err(e) => assert!(e.to_string().contains("triangles differ"), "{e}"),
    }
}

/// A replay that reproduces the saved labels up to a few triangles (a tie broken differently
/// elsewhere) opens the session; one that differs on more than `REPLAY_TOLERANCE` of them is
/// refused with the count.
#[test]
fn a_replay_tolerates_a_few_differing_triangles_and_refuses_more() {
    let m = Arc::new(two_necks());
    let s = two_cuts(m.clone());
    let mut sess = Session::from_segmenter(None, &s).unwrap();
    let n = sess.labels.len();
    let few = ((harmseg::session::REPLAY_TOLERANCE * n as f64) as usize).max(1);
    for f in 0..few {
        sess.labels[f] = (sess.labels[f] + 1) % s.n_parts();
    }
    let r = sess.replay_on(m.clone()).expect("a few differing triangles still open");
    assert_eq!(r.labels(), s.labels(), "the replayed labels are the cuts'");
    // The checked replay counts them for the warning; strict refuses them.
    use harmseg::session::ReplayCheck;
    let checked = sess.replay_checked(Some(m.clone()), ReplayCheck::Tolerant, &harmseg::Progress::none()).unwrap();
    assert_eq!((checked.differing, checked.total), (few, n));
    match sess.replay_checked(Some(m.clone()), ReplayCheck::Strict, &harmseg::Progress::none()) {
        Err(HarmsegError::Failed(msg)) => assert!(msg.contains(&format!("{few} of {n} triangles differ")) && msg.contains("strict"), "{msg}"),
        other => panic!("strict replay opened {few} differing triangles: {:?}", other.map(|r| r.differing)),
    }
    // An exact session opens strict, with nothing to warn about.
    let exact = Session::from_segmenter(None, &s).unwrap();
    let r = exact.replay_checked(Some(m.clone()), ReplayCheck::Strict, &harmseg::Progress::none()).unwrap();
    assert_eq!(r.differing, 0);
    for f in few..few + n / 10 {
        sess.labels[f] = (sess.labels[f] + 1) % s.n_parts();
    }
    match sess.replay_on(m) {
        Err(HarmsegError::Failed(msg)) => assert!(msg.contains(&format!("of {n} triangles differ")), "{msg}"),
        other => panic!("a tenth of the triangles relabelled still replayed: {:?}", other.map(|s| s.n_parts())),
    }
}
