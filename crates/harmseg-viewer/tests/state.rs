//! The viewer's logic without a GPU or window: strokes, cuts, undo/redo, sessions, exports,
//! loading errors.

use harmseg::{Params, Segmenter};
use harmseg_viewer::app::demo_stroke;
use harmseg_viewer::ViewerState;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

const T: Duration = Duration::from_secs(120);

/// The sample with the paper's configuration: these tests check the viewer's mechanics against
/// the teddy's known cut (the method's defaults are measured in docs/EVALUATION.md).
fn sample_state() -> ViewerState {
    let mut s = ViewerState::default();
    s.open_sample();
    assert!(s.wait_idle(T), "the sample did not load");
    assert!(s.error.is_none(), "{:?}", s.error);
    s.params = harmseg_viewer::state::CutParams::paper();
    s.params_changed();
    assert!(s.wait_idle(T));
    s
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harmseg-viewer-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Labels of faces near the head centre and near the body centre.
fn head_and_body_labels(s: &ViewerState, labels: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let (head, body) = harmseg_viewer::sample::head_and_body_faces(s.mesh().unwrap());
    (
        head.iter().map(|&f| labels[f]).collect(),
        body.iter().map(|&f| labels[f]).collect(),
    )
}

#[test]
fn stroke_cut_accept_undo_redo() {
    let mut s = sample_state();
    assert_eq!(s.n_parts(), 1);
    demo_stroke(&mut s);
    assert!(s.is_solving());
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    let p = s.proposal().expect("a proposal");
    assert!(p.seg.values.len() >= 2);
    assert_eq!(p.candidate_segments.len(), p.seg.values.len());
    assert!(p.candidate_segments.iter().all(|c| !c.is_empty()));
    assert!(s.accept());
    assert_eq!(s.n_parts(), 2);
    let (head, body) = head_and_body_labels(&s, s.labels());
    assert!(head.len() > 300, "{} head faces", head.len());
    assert!(head.iter().all(|&l| l == head[0]), "the head is cut");
    assert!(body.iter().all(|&l| l != head[0]), "the body is on the other side");
    assert!(s.dirty);
    // The accepted cut is outlined (traced on the worker, with the document it publishes): mesh
    // edges whose two faces have different labels.
    assert!(s.wait_idle(T));
    let outline = s.accepted_outline();
    assert!(outline.len() > 20, "{} outline edges", outline.len());
    let m = s.mesh().unwrap().clone();
    let pos = |p: [f32; 3]| (0..m.n_vertices()).find(|&v| m.vertices()[v].map(|c| c as f32) == p).unwrap();
    for e in outline.iter().step_by(7) {
        let (a, b) = (pos(e[0]), pos(e[1]));
        let faces: Vec<usize> = (0..m.n_faces()).filter(|&f| m.faces()[f].contains(&a) && m.faces()[f].contains(&b)).collect();
        assert_eq!(faces.len(), 2);
        assert_ne!(s.labels()[faces[0]], s.labels()[faces[1]], "an outline edge between two labels");
    }
    // Hiding one side keeps the outline (the visible part's border); hiding both drops it.
    s.set_part_visible(head[0], false);
    assert_eq!(s.accepted_outline().len(), outline.len());
    s.set_part_visible(body[0], false);
    assert!(s.accepted_outline().is_empty(), "no outline between two hidden parts");
    s.set_part_visible(head[0], true);
    s.set_part_visible(body[0], true);
    assert_eq!(s.accepted_outline().len(), outline.len());

    assert!(s.undo());
    assert!(s.proposal().is_some(), "undoing the cut shows its proposal again, at once");
    assert!(s.wait_idle(T), "the worker undoes the cut and publishes the document");
    assert_eq!(s.n_parts(), 1);
    assert!(s.accepted_outline().is_empty(), "one part: no outline");
    assert!(s.undo(), "undo the stroke");
    assert!(s.proposal().is_none());
    assert!(!s.undo(), "nothing left to undo");
    assert!(s.redo());
    assert!(s.wait_idle(T));
    assert!(s.proposal().is_some(), "redoing the stroke solves it again");
    assert!(s.redo());
    assert_eq!(s.n_parts(), 2);
    assert!(!s.redo());
}

#[test]
fn discard_and_another_row() {
    let mut s = sample_state();
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    assert!(s.discard());
    assert!(s.proposal().is_none());
    assert!(s.undo(), "undo the discard");
    let p = s.proposal().expect("the proposal is back");
    let chosen = p.seg.chosen;
    let other = if chosen + 1 < p.seg.values.len() {
        chosen + 1
    } else {
        chosen - 1
    };
    let before = p.seg.labels.clone();
    let strokes = p.seg.strokes.clone();
    s.select_row(other);
    assert!(s.is_solving(), "the pick is a job of the worker");
    assert!(!s.accept(), "no accept before the picked row's cut is shown");
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    let p = s.proposal().unwrap();
    assert_eq!(p.row, other);
    assert_eq!((p.seg.chosen, p.seg.picked), (other, Some(other)));
    // The expectation from an independent source: the library's own cut of that row, on a
    // Segmenter of its own with the same (paper) parameters.
    let mut lib = Segmenter::paper(s.mesh().unwrap().clone()).unwrap();
    let best = lib.propose(&strokes).unwrap();
    assert_eq!(best.chosen, chosen);
    let expected = lib.choose_row(&best, Some(other)).unwrap().labels;
    assert_eq!(p.seg.labels, expected, "the viewer shows the library's cut of the picked row");
    assert_ne!(expected, before, "another isoline gives other labels");
    assert!(s.accept());
    assert_eq!(s.labels(), &expected[..], "the accepted labels are shown at once");
    assert!(s.wait_idle(T), "the worker publishes the document with the cut");
    assert_eq!(s.labels(), &expected[..]);
    assert_eq!(s.cuts()[0].row, Some(other));
}

#[test]
fn session_round_trip_and_exports() {
    let mut s = sample_state();
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    let chosen = s.proposal().unwrap().seg.chosen;
    s.select_row(if chosen > 0 { chosen - 1 } else { chosen + 1 });
    assert!(s.wait_idle(T));
    assert!(s.accept());
    s.rename_part(1, "head");
    // Exports address the mesh's file: the sample's generated arrays, before the repair.
    let labels = s.mesh().unwrap().labels_to_file(s.labels());

    let seg = tmp("teddy.seg");
    s.export_seg(&seg).unwrap();
    assert!(!s.dirty);
    assert_eq!(harmseg::io::read_seg(&seg).unwrap(), labels);

    let ply = tmp("teddy_parts.ply");
    s.export_parts(&ply).unwrap();
    let (v, f) = harmseg::io::read_mesh(&ply).unwrap();
    // The parts file is the mesh's file arrays (the sample's generated ones, before the repair).
    assert_eq!((v.len(), f.len()), (s.mesh().unwrap().n_file_vertices(), s.mesh().unwrap().n_file_faces()));
    let objs = s.export_parts(&tmp("teddy_parts.obj")).unwrap();
    assert_eq!(objs.len(), 2);
    let total: usize = objs.iter().map(|p| harmseg::io::read_mesh(p).unwrap().1.len()).sum();
    assert_eq!(total, labels.len());
    assert!(objs[1].to_string_lossy().contains("head"));

    let session = tmp("teddy_session.json");
    assert!(s.wait_idle(T), "the worker publishes the document");
    s.save_session(&session).unwrap();
    let mut r = ViewerState::default();
    r.open_path(&session);
    assert!(r.wait_idle(T));
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.labels(), s.labels(), "the session reopens with its cuts");
    assert_eq!(r.n_parts(), 2);
    assert_eq!(r.part(1).unwrap().name, "head");
    assert_eq!(r.cuts(), s.cuts());
    // The file is the library's session, without a mesh file: it replays on the sample.
    let lib = harmseg::session::Session::load(&session).unwrap();
    assert_eq!((lib.version, lib.mesh.path.as_deref()), (2, None));
    let replayed = lib.replay_on(Arc::new(harmseg_viewer::sample::teddy())).unwrap();
    assert_eq!(replayed.labels(), s.labels());
}

#[test]
fn bad_files_show_an_error_and_keep_the_mesh() {
    let mut s = sample_state();
    let n = s.mesh().unwrap().n_faces();
    let cases: Vec<(&str, &[u8])> = vec![
        ("corrupt.off", b"OFF\n3 1 0\n0 0 0\nfoo bar\n"),
        ("empty.obj", b""),
        ("nan.off", b"OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"),
        ("degenerate.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n"),
        ("binary.stl", &[0u8; 90]),
        (
            "garbage.ply",
            b"ply\nformat ascii 1.0\nelement vertex 99\nend_header\n1 2\n",
        ),
        ("noext", b"hello"),
        ("session.json", b"{\"format\": 3}"),
    ];
    for (name, bytes) in cases {
        let p = tmp(name);
        std::fs::write(&p, bytes).unwrap();
        s.error = None;
        s.open_path(&p);
        assert!(s.wait_idle(T));
        assert!(s.error.is_some(), "{name}: no error shown");
        assert_eq!(s.mesh().unwrap().n_faces(), n, "{name}: the mesh was replaced");
    }
    s.open_path(&tmp("does-not-exist.obj"));
    assert!(s.wait_idle(T));
    assert!(s.error.as_deref().unwrap().contains("does-not-exist"));
}

#[test]
fn a_stroke_that_gives_no_cut_shows_an_error() {
    let mut s = sample_state();
    // Two neighbouring vertices: too short to cross any isoline... or ends coincide.
    let m = s.mesh().unwrap().clone();
    let a = 0;
    let b = m.neighbours(a)[0];
    s.add_stroke_vertices(&[a, b], false);
    assert!(s.wait_idle(T));
    // Either a proposal (tiny cut) or an error, but never a crash; then a real stroke works.
    if s.proposal().is_none() {
        assert!(s.error.is_some());
    }
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    assert!(s.proposal().is_some(), "{:?}", s.error);
}

#[test]
fn a_second_stroke_cuts_a_further_part() {
    let mut s = sample_state();
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    assert!(s.accept());
    // From the right hand to the chest: cuts the arm off the body part.
    let m = s.mesh().unwrap().clone();
    let hand = m.nearest_vertex([1.35, -0.1, 0.35]);
    let chest = m.nearest_vertex([0.25, 0.2, 0.7]);
    let path = harmseg::stroke_path(&m, &[hand, chest]).unwrap();
    s.add_stroke_vertices(&path, false);
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    let p = s.proposal().unwrap();
    assert_eq!(p.part, 0, "the stroke cuts the body part");
    assert!(s.accept());
    assert_eq!(s.n_parts(), 3);
    let counts = s.part_face_counts();
    assert!(counts.iter().all(|&c| c > 200), "{counts:?}");
    // The head (part 1) is untouched by the second cut.
    let (head, _) = head_and_body_labels(&s, s.labels());
    assert!(head.iter().all(|&l| l == 1));
    // The hand is in the new part.
    let hand_face = (0..m.n_faces()).find(|&f| m.faces()[f].contains(&hand)).unwrap();
    assert_eq!(s.labels()[hand_face], 2);
    assert!(s.undo());
    assert_eq!(s.n_parts(), 2);
}

#[test]
fn a_repaired_file_opens_and_its_exports_address_the_file() {
    // The sample with a duplicate face and an unreferenced vertex appended, as an OBJ file.
    let sample = sample_state();
    let m = sample.mesh().unwrap().clone();
    let mut v = m.vertices().to_vec();
    let mut f = m.faces().to_vec();
    f.push(f[7]);
    v.push([9.0, 9.0, 9.0]);
    let path = tmp("defective.obj");
    harmseg::io::write_mesh(&path, &v, &f).unwrap();
    let mut s = ViewerState::default();
    s.open_path(&path);
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    let r = s.mesh().unwrap().repairs();
    // The generated sample's rounding leaves needles whose ends nearly coincide: collapsed.
    assert_eq!((r.duplicate_faces, r.non_manifold_vertices, r.components), (1, 0, 1), "{r}");
    assert!(r.unreferenced_vertices >= 1, "{r}");
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    assert!(s.accept(), "{:?}", s.error);
    let seg = tmp("defective.seg");
    s.export_seg(&seg).unwrap();
    let labels = harmseg::io::read_seg(&seg).unwrap();
    assert_eq!(labels.len(), f.len(), "one label per triangle of the file");
    assert_eq!(labels[f.len() - 1], labels[7], "the duplicate takes its twin's label");
    assert_eq!(labels, harmseg::export::file_labels(s.mesh().unwrap(), s.labels()).unwrap());
    let ply = tmp("defective_parts.ply");
    s.export_parts(&ply).unwrap();
    let (pv, pf) = harmseg::io::read_mesh(&ply).unwrap();
    assert_eq!((pv.len(), pf.len()), (v.len(), f.len()), "the file's own vertices and triangles");
}

#[test]
fn strokes_keep_their_drawn_path() {
    use harmseg_viewer::state::Stroke;
    // Vertices on a line, at uneven spacing: 0, 1, 2, ... with the first half ten times denser.
    let n = 1000;
    let x = |i: usize| if i < n / 2 { i as f64 * 0.1 } else { (n / 2) as f64 * 0.1 + (i - n / 2) as f64 };
    let positions: Vec<[f64; 3]> = (0..n).map(|i| [x(i), 0.0, 0.0]).collect();
    // A short stroke with repeats: the drawn vertices, repeats removed, nothing else dropped.
    let short = Stroke { vertices: vec![3, 3, 4, 9, 9, 9, 2, 7], points: Vec::new() };
    assert_eq!(short.for_library(&positions), vec![3, 4, 9, 2, 7]);
    let mut v: Vec<usize> = (0..200).collect();
    v.insert(50, 50);
    assert_eq!(Stroke { vertices: v, points: Vec::new() }.for_library(&positions), (0..200).collect::<Vec<_>>());
    // A long stroke: at most 256 vertices, first and last kept, in order, evenly spaced by arc
    // length (not by index: few come from the dense first half).
    let long = Stroke { vertices: (0..n).collect(), points: Vec::new() };
    let r = long.for_library(&positions);
    assert!(r.len() <= Stroke::MAX_LIBRARY_VERTICES && r.len() > 200, "{}", r.len());
    assert_eq!((r[0], *r.last().unwrap()), (0, n - 1));
    assert!(r.windows(2).all(|w| w[0] < w[1]));
    let total = x(n - 1);
    let step = total / (Stroke::MAX_LIBRARY_VERTICES - 1) as f64;
    for w in r.windows(2) {
        let d = x(w[1]) - x(w[0]);
        assert!(d <= step + 1.0 + 1e-9, "a gap of {d} along the stroke, the step is {step}");
    }
    let dense = r.iter().filter(|&&i| i < n / 2).count();
    // The dense half is 50 of the 549 units of length: about 23 of 256 (by index: 128).
    assert!(dense < 40, "{dense} of {} vertices from the dense half", r.len());
}

#[test]
fn the_parameters_are_the_library_types_and_serialize() {
    use harmseg::{Boundary, Formulation, WeightKind};
    use harmseg_viewer::state::CutParams;
    let p = CutParams::new(
        Params { kind: WeightKind::Concavity { sigma: 0.3 }, formulation: Formulation::Dirichlet, ..Params::default() },
        Boundary::Optimize { levels: 2, eta: 0.4, lambda: 1.5 },
    );
    let json = serde_json::to_string(&p).unwrap();
    assert_eq!(serde_json::from_str::<CutParams>(&json).unwrap(), p, "{json}");
    assert_eq!(serde_json::from_str::<Boundary>("\"exact\"").unwrap(), Boundary::Exact);
    assert_eq!(serde_json::to_value(WeightKind::Cotangent).unwrap(), "cotangent");
    let lp: Params = serde_json::from_value(serde_json::to_value(Params::paper()).unwrap()).unwrap();
    assert_eq!(lp, Params::paper());
    // The viewer's defaults are the library's.
    let s = ViewerState::default();
    assert_eq!((&s.params.params, s.params.boundary), (&Params::default(), Boundary::snap()));
    assert_eq!(CutParams::paper(), CutParams::new(Params::paper(), Boundary::AsCut));
}

#[test]
fn an_exact_split_cut_is_recorded_and_saved() {
    let mut s = sample_state();
    s.params.boundary = harmseg::Boundary::Exact;
    s.params_changed();
    assert!(s.wait_idle(T));
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    assert!(s.accept());
    assert!(s.wait_idle(T), "the worker publishes the document with the cut");
    assert_eq!(s.cuts()[0].boundary, harmseg::Boundary::Exact);
    let path = tmp("exact_session.json");
    assert!(s.wait_idle(T), "the worker publishes the document");
    s.save_session(&path).unwrap();
    let lib = harmseg::session::Session::load(&path).unwrap();
    assert_eq!(lib.cuts[0].params.as_ref().unwrap().boundary, "exact");
    let replayed = lib.replay_on(Arc::new(harmseg_viewer::sample::teddy())).unwrap();
    assert_eq!(replayed.labels(), s.labels());
}

#[test]
fn the_default_parameters_cut_the_samples_head_like_the_paper_preset() {
    // The sample is repaired like any file (its needle triangles collapsed); unrepaired, the
    // default cotangent weights made a cut of the head and half the back (9120 of 19172 faces).
    let head = |paper: bool| {
        let mut s = ViewerState::default();
        s.open_sample();
        assert!(s.wait_idle(T));
        if paper {
            s.params = harmseg_viewer::state::CutParams::paper();
            s.params_changed();
            assert!(s.wait_idle(T));
        }
        demo_stroke(&mut s);
        assert!(s.wait_idle(T));
        let p = s.proposal().expect("the demo stroke gives a cut");
        p.seg.labels.iter().map(|&l| l == p.new_label).collect::<Vec<bool>>()
    };
    let (default, paper) = (head(false), head(true));
    let inter = default.iter().zip(&paper).filter(|(a, b)| **a && **b).count();
    let union = default.iter().zip(&paper).filter(|(a, b)| **a || **b).count();
    let iou = inter as f64 / union as f64;
    assert!(iou > 0.95, "the default preset's head differs from the paper preset's: IoU {iou:.3}");
}

// ---- side marks (issue 19) ---------------------------------------------------------------------

use harmseg_viewer::state::Side;

/// The faces around vertex `v`.
fn faces_of(m: &harmseg::Mesh, v: usize) -> Vec<usize> {
    (0..m.n_faces()).filter(|&f| m.faces()[f].contains(&v)).collect()
}

/// The demo stroke's proposal and two vertices three rings from its cut: one in the rest (below
/// the neck, in front) and one in the new part (the head, in front).
fn demo_proposal_and_marks(s: &mut ViewerState) -> (usize, usize) {
    demo_stroke(s);
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    let p = s.proposal().expect("the demo stroke's proposal");
    let (labels, new) = (p.seg.labels.clone(), p.new_label);
    let m = s.mesh().unwrap().clone();
    let in_new = |f: usize| labels[f] == new;
    let rest = harmseg_viewer::sample::vertex_beside_cut(&m, &in_new, false, 3, [0.0, 0.7, 0.8]).unwrap();
    let head = harmseg_viewer::sample::vertex_beside_cut(&m, &in_new, true, 3, [0.0, 1.2, 0.8]).unwrap();
    (rest, head)
}

#[test]
fn a_mark_reproposes_and_its_faces_end_on_its_side() {
    let mut s = sample_state();
    let (rest, head) = demo_proposal_and_marks(&mut s);
    let m = s.mesh().unwrap().clone();
    let p0 = s.proposal().unwrap().clone();
    let new = p0.new_label;
    assert!(faces_of(&m, rest).iter().all(|&f| p0.seg.labels[f] != new), "before: the vertex is in the rest");
    let solves = s.worker_stats().unwrap().solves.load(std::sync::atomic::Ordering::SeqCst);

    // An inside mark on the rest: proposed again at once, on the worker.
    assert!(s.add_mark(Side::Inside, &[rest]));
    assert!(s.is_solving(), "a new mark proposes the cut again at once");
    assert_eq!(s.pending_marks().inside, vec![vec![rest]]);
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    let p1 = s.proposal().unwrap().clone();
    assert_eq!(s.worker_stats().unwrap().solves.load(std::sync::atomic::Ordering::SeqCst), solves + 1);
    assert_eq!((p1.seg.inside.clone(), p1.seg.outside.clone()), (vec![vec![rest]], vec![]), "the library got the mark");
    assert_eq!(p1.marks, *s.pending_marks());
    for f in faces_of(&m, rest) {
        assert_eq!(p1.seg.labels[f], new, "face {f} around the inside mark is in the new part");
    }

    // An outside mark on the head, added to the same cut: both marks hold.
    assert!(faces_of(&m, head).iter().all(|&f| p1.seg.labels[f] == new), "before: the vertex is in the new part");
    assert!(s.add_mark(Side::Outside, &[head]));
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    let p2 = s.proposal().unwrap().clone();
    assert_eq!((p2.seg.inside.clone(), p2.seg.outside.clone()), (vec![vec![rest]], vec![vec![head]]));
    for f in faces_of(&m, head) {
        assert_ne!(p2.seg.labels[f], new, "face {f} around the outside mark stays out of the new part");
    }
    for f in faces_of(&m, rest) {
        assert_eq!(p2.seg.labels[f], new, "the inside mark still holds");
    }
    // A painted path: its vertices (deduplicated) are one mark.
    let path = harmseg::stroke_path(&m, &[rest, m.neighbours(rest)[0]]).unwrap();
    let mut drawn = path.clone();
    drawn.extend(path.iter().rev());
    assert!(s.add_mark(Side::Inside, &drawn));
    assert_eq!(s.pending_marks().inside[1], path, "each vertex once, in the order painted");
    assert!(s.wait_idle(T));
    // Accepting records the marks (the library's CutRecord).
    assert!(s.accept());
    assert!(s.wait_idle(T), "the worker publishes the document with the cut");
    let c = &s.cuts()[0];
    assert_eq!((c.inside.clone(), c.outside.clone()), (vec![vec![rest], path], vec![vec![head]]));
    assert!(s.pending_marks().is_empty(), "the next cut starts without marks");
}

#[test]
fn undo_and_redo_of_a_mark() {
    let mut s = sample_state();
    let (rest, _) = demo_proposal_and_marks(&mut s);
    let l0 = s.proposal().unwrap().seg.labels.clone();
    assert!(s.add_mark(Side::Inside, &[rest]));
    assert!(s.wait_idle(T));
    let l1 = s.proposal().unwrap().seg.labels.clone();
    assert_ne!(l0, l1, "the mark moved the cut");
    let solves = |s: &ViewerState| s.worker_stats().unwrap().solves.load(std::sync::atomic::Ordering::SeqCst);
    let n = solves(&s);

    // Undo drops the mark and shows the proposal before it at once.
    assert!(s.undo());
    assert!(s.pending_marks().is_empty());
    assert!(!s.is_solving(), "the previous proposal is shown again without a solve");
    assert_eq!(s.proposal().unwrap().seg.labels, l0);
    assert!(s.proposal().unwrap().marks.is_empty());
    assert_eq!(s.pending_strokes().len(), 1, "the stroke stays");
    assert!(s.wait_idle(T));
    assert_eq!(solves(&s), n);
    // Redo brings it back and proposes again.
    assert!(s.redo());
    assert_eq!(s.pending_marks().inside, vec![vec![rest]]);
    assert!(s.wait_idle(T));
    assert_eq!(s.proposal().unwrap().seg.labels, l1);
    assert!(!s.redo(), "nothing more to redo");

    // Accept, undo the cut: its proposal comes back with its mark; undo again drops the mark.
    assert!(s.accept());
    assert!(s.wait_idle(T), "the worker publishes the document with the cut");
    assert_eq!(s.cuts()[0].inside, vec![vec![rest]]);
    assert!(s.undo());
    assert!(s.wait_idle(T), "the worker undoes the cut and publishes the document");
    assert_eq!(s.n_parts(), 1);
    assert_eq!(s.pending_marks().inside, vec![vec![rest]], "the undone cut's marks are pending again");
    assert_eq!(s.proposal().unwrap().seg.labels, l1);
    assert!(s.undo());
    assert!(s.pending_marks().is_empty());
    assert_eq!(s.proposal().unwrap().seg.labels, l0);
    assert!(s.undo(), "undo the stroke");
    assert!(s.proposal().is_none());
    // And forward again to the accepted cut with its mark.
    assert!(s.redo() && s.redo());
    assert!(s.wait_idle(T));
    assert!(s.redo());
    assert_eq!(s.n_parts(), 2, "the redone cut is shown at once");
    assert!(s.wait_idle(T), "the worker redoes it and publishes the document");
    assert_eq!((s.n_parts(), s.cuts()[0].inside.clone()), (2, vec![vec![rest]]));
    assert_eq!(s.labels(), &l1[..]);
}

#[test]
fn a_refused_mark_keeps_the_proposal() {
    let mut s = sample_state();
    // No proposed cut: the mark is refused at once, with a message.
    let m = s.mesh().unwrap().clone();
    assert!(!s.add_mark(Side::Inside, &[0]));
    assert!(s.status.contains("no proposed cut"), "{}", s.status);
    assert!(!s.is_solving() && !s.can_undo());

    // The head cut accepted, then the arm's proposal on the body part.
    demo_stroke(&mut s);
    assert!(s.wait_idle(T));
    assert!(s.accept());
    let hand = m.nearest_vertex([1.35, -0.1, 0.35]);
    let chest = m.nearest_vertex([0.25, 0.2, 0.7]);
    s.add_stroke_vertices(&harmseg::stroke_path(&m, &[hand, chest]).unwrap(), false);
    assert!(s.wait_idle(T));
    let p = s.proposal().unwrap().clone();
    assert_eq!(p.part, 0);
    // A mark on the head, another part than the cut's: the library refuses it.
    let top = m.nearest_vertex([0.0, 2.0, 0.0]);
    assert!(faces_of(&m, top).iter().all(|&f| s.labels()[f] == 1), "the vertex is in the head part");
    assert!(s.add_mark(Side::Inside, &[top]));
    assert!(s.is_solving());
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "a refused mark is no error: {:?}", s.error);
    assert!(s.status.contains("mark refused") && s.status.contains("invalid mark: inside mark 0"), "{}", s.status);
    assert!(s.status.contains("not on the piece of part 0"), "the library's message: {}", s.status);
    let q = s.proposal().expect("the previous proposal stays");
    assert_eq!(q.seg.labels, p.seg.labels);
    assert!(q.marks.is_empty() && s.pending_marks().is_empty(), "the refused mark is dropped");
    // A vertex marked inside, then outside: the second is refused, the first kept.
    let v = harmseg_viewer::sample::vertex_beside_cut(&m, &|f| p.seg.labels[f] == p.new_label, false, 2, [0.8, 0.1, 0.4])
        .unwrap();
    assert!(s.add_mark(Side::Inside, &[v]));
    assert!(s.wait_idle(T));
    let with_inside = s.proposal().unwrap().seg.labels.clone();
    assert!(s.add_mark(Side::Outside, &[v]));
    assert!(s.wait_idle(T));
    assert!(s.status.contains("both"), "{}", s.status);
    assert_eq!(s.proposal().unwrap().seg.labels, with_inside);
    assert_eq!((s.pending_marks().inside.clone(), s.pending_marks().outside.len()), (vec![vec![v]], 0));
    // The history holds the stroke and the kept mark only.
    assert!(s.undo());
    assert!(s.pending_marks().is_empty());
    assert_eq!(s.proposal().unwrap().seg.labels, p.seg.labels);
    assert!(s.undo(), "undo the arm stroke");
    assert!(s.pending_strokes().is_empty());
    assert_eq!(s.n_parts(), 2, "nothing accepted changed");
}

#[test]
fn a_session_with_marks_round_trips_through_the_viewer() {
    let mut s = sample_state();
    let (rest, head) = demo_proposal_and_marks(&mut s);
    assert!(s.add_mark(Side::Inside, &[rest]));
    assert!(s.add_mark(Side::Outside, &[head]));
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    assert!(s.accept());
    let path = tmp("marks_session.json");
    assert!(s.wait_idle(T), "the worker publishes the document");
    s.save_session(&path).unwrap();
    // The library's session holds the marks, in file vertex ids.
    let m = s.mesh().unwrap().clone();
    let lib = harmseg::session::Session::load(&path).unwrap();
    assert_eq!(lib.cuts[0].inside, vec![vec![m.vertex_to_file(rest)]]);
    assert_eq!(lib.cuts[0].outside, vec![vec![m.vertex_to_file(head)]]);
    let replayed = lib.replay_on(Arc::new(harmseg_viewer::sample::teddy())).unwrap();
    assert_eq!(replayed.labels(), s.labels(), "the library replays the marked cut");
    // The viewer opens it with the marks in its cut, and the same labels.
    let mut r = ViewerState::default();
    r.open_path(&path);
    assert!(r.wait_idle(T));
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.cuts(), s.cuts());
    assert_eq!(r.cuts()[0].inside, vec![vec![rest]]);
    assert_eq!(r.labels(), s.labels());
    // Saved again from the reopened viewer: the same marks.
    let again = tmp("marks_session_again.json");
    assert!(r.wait_idle(T), "the worker publishes the document");
    r.save_session(&again).unwrap();
    let lib2 = harmseg::session::Session::load(&again).unwrap();
    assert_eq!((&lib2.cuts[0].inside, &lib2.cuts[0].outside), (&lib.cuts[0].inside, &lib.cuts[0].outside));
}

#[test]
fn the_command_line_takes_marks_for_the_stroke_before_them() {
    let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let o = harmseg_viewer::parse_args(args(&["--stroke", "1,2", "--inside", "5", "--outside", "7,8,9", "--inside", "3,4"]))
        .unwrap()
        .unwrap();
    assert_eq!(o.stroke, Some((1, 2)));
    assert_eq!(o.inside, vec![vec![5], vec![3, 4]]);
    assert_eq!(o.outside, vec![vec![7, 8, 9]]);
    assert!(harmseg_viewer::parse_args(args(&["--inside", "5", "--stroke", "1,2"])).is_err(), "a mark needs a stroke before it");
    assert!(harmseg_viewer::parse_args(args(&["--stroke", "1,2", "--outside", "x"])).is_err());
    assert!(harmseg_viewer::parse_args(args(&["--stroke", "1,2", "--inside"])).is_err());
    assert!(harmseg_viewer::parse_args(args(&["--help"])).unwrap().is_none());
}

#[test]
fn a_refused_mark_that_superseded_a_running_one_proposes_the_marks_before_it() {
    let mut s = sample_state();
    let (rest, _) = demo_proposal_and_marks(&mut s);
    let l0 = s.proposal().unwrap().seg.labels.clone();
    // The inside mark's job is superseded at once by a contradicting outside mark on the same
    // vertex, which the library refuses: the cut with the inside mark alone is proposed instead.
    assert!(s.add_mark(Side::Inside, &[rest]));
    assert!(s.add_mark(Side::Outside, &[rest]));
    assert!(s.wait_idle(T));
    assert!(s.error.is_none(), "{:?}", s.error);
    assert!(s.status.contains("mark refused") && s.status.contains("both"), "{}", s.status);
    assert_eq!(s.pending_marks().inside, vec![vec![rest]]);
    assert!(s.pending_marks().outside.is_empty());
    let p = s.proposal().unwrap();
    assert_eq!(p.marks, *s.pending_marks(), "the shown proposal is the kept marks'");
    assert_ne!(p.seg.labels, l0);
    assert!(s.undo());
    assert!(s.pending_marks().is_empty(), "one step of history for the kept mark");
    assert_eq!(s.proposal().unwrap().seg.labels, l0);
}

/// A part change keeps the labels: its document view shares the previous view's GPU labels and
/// outline (no second pass over the mesh); a cut rebuilds them.
#[test]
fn a_document_view_reuses_what_unchanged_labels_gave() {
    use harmseg_viewer::state::DocumentView;
    let m = Arc::new(harmseg::mesh::shapes::tube(16, 30, 3.0, true, |_| 1.0));
    let mut seg = Segmenter::new(m.clone(), Params::default()).unwrap();
    let first = DocumentView::of(&m, seg.document());
    let mut head = seg.parts()[0].clone();
    head.name = "body".into();
    seg.set_part(0, head).unwrap();
    let renamed = DocumentView::after(Some(&first), &m, seg.document(), None);
    assert_eq!(renamed.document.parts[0].name, "body");
    assert!(Arc::ptr_eq(&renamed.gpu_labels, &first.gpu_labels));
    assert!(Arc::ptr_eq(&renamed.outline, &first.outline));
    let p = seg.propose(vec![vec![5, m.n_vertices() - 6]]).unwrap();
    seg.accept(&p).unwrap();
    let cut = DocumentView::after(Some(&renamed), &m, seg.document(), None);
    assert!(!Arc::ptr_eq(&cut.outline, &first.outline));
    let fresh = DocumentView::of(&m, seg.document());
    assert_eq!((&cut.gpu_labels, &cut.outline, &cut.counts), (&fresh.gpu_labels, &fresh.outline, &fresh.counts));
    assert!(!cut.outline.is_empty() && cut.counts.len() == 2);
    // The labels the viewer shows meanwhile (the accepted proposal's) are shared when they are
    // the document's, and only then.
    let shown = Arc::new(fresh.gpu_labels.to_vec());
    let same = DocumentView::after(Some(&renamed), &m, seg.document(), Some(&shown));
    assert!(Arc::ptr_eq(&same.gpu_labels, &shown));
    let mut other = fresh.gpu_labels.to_vec();
    other[0] ^= 1;
    let other = Arc::new(other);
    let differ = DocumentView::after(Some(&renamed), &m, seg.document(), Some(&other));
    assert!(!Arc::ptr_eq(&differ.gpu_labels, &other));
    assert_eq!(differ.gpu_labels, fresh.gpu_labels);
}
