//! The app in egui_kittest, rendered with wgpu (lavapipe on CI): the scenario, the quit
//! prompt, a screenshot, and snapshot images of the view.
//!
//! Rendering failures fail these tests: the harness is built with `.wgpu()`, which panics when no
//! adapter is found, and the app must have created its GPU view.

use eframe::egui::{self, Key, Modifiers, Pos2};
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use harmseg_viewer::sample::landmarks;
use harmseg_viewer::{StartOptions, ViewerApp};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

const SIZE: [f32; 2] = [1100.0, 700.0];

fn harness() -> Harness<'static, ViewerApp> {
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_eframe(|cc| ViewerApp::new(cc, StartOptions::default()));
    wait_idle(&mut h);
    let app = h.state();
    let gpu = app
        .gpu()
        .unwrap_or_else(|| panic!("the app has no GPU view: {:?}", app.gpu_error));
    println!("adapter: {}", gpu.adapter_info);
    assert!(
        app.state.mesh().is_some(),
        "the sample did not load: {:?}",
        app.state.error
    );
    h
}

/// Steps until the worker is idle (and a few frames more).
fn wait_idle(h: &mut Harness<'static, ViewerApp>) {
    let t0 = Instant::now();
    loop {
        h.step();
        if !h.state().state.busy() {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(180), "the worker did not finish");
        std::thread::sleep(Duration::from_millis(10));
    }
    h.step();
    h.step();
}

fn ctrl() -> Modifiers {
    Modifiers {
        ctrl: true,
        command: true,
        ..Modifiers::NONE
    }
}

/// Drags with the left button from `a` to `b` in `n` moves.
fn drag(h: &mut Harness<'static, ViewerApp>, a: Pos2, b: Pos2, n: usize) {
    h.hover_at(a);
    h.step();
    h.drag_at(a);
    h.step();
    for k in 1..=n {
        h.hover_at(a + (b - a) * (k as f32 / n as f32));
        h.step();
    }
    h.drop_at(b);
    h.step();
}

fn head_and_body(app: &ViewerApp, labels: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let (head, body) = harmseg_viewer::sample::head_and_body_faces(app.state.mesh().unwrap());
    (
        head.iter().map(|&f| labels[f]).collect(),
        body.iter().map(|&f| labels[f]).collect(),
    )
}

fn snapshot_options() -> SnapshotOptions {
    // Per-pixel tolerance above the default (0.6) for software rasterizers of other Mesa
    // versions (edge anti-aliasing, shading rounding), and a small budget of pixels.
    SnapshotOptions::new().threshold(2.0).max_failed_pixels(1500)
}

/// Hides what changes from run to run or machine to machine: the status bar (timings, adapter).
fn mask_status(h: &mut Harness<'static, ViewerApp>) {
    h.mask(egui::Rect::from_min_max(
        Pos2::new(0.0, SIZE[1] - 28.0),
        Pos2::new(SIZE[0], SIZE[1]),
    ));
}

#[test]
fn stroke_head_to_body_accept_undo_redo_and_corrupt_file() {
    let mut h = harness();
    // The viewer's mechanics on the paper's configuration (the teddy tests' one), chosen with the
    // panel's preset as a user would.
    h.state_mut().state.params = harmseg_viewer::state::CutParams::paper();
    h.state_mut().state.params_changed();
    wait_idle(&mut h);
    assert_eq!(h.state().state.n_parts(), 1);
    let n_faces = h.state().state.mesh().unwrap().n_faces();
    h.state_mut().view.show_candidates = true;
    mask_status(&mut h);
    let mut results = egui_kittest::SnapshotResults::new();
    results.add(h.try_snapshot_options("sample_start", &snapshot_options()));

    // Drag from the head to the body.
    let a = h.state().screen_pos(landmarks::HEAD).expect("head on screen");
    let b = h.state().screen_pos([0.0, 0.15, 0.0]).expect("body on screen");
    let rect = h.state().view_rect().unwrap();
    assert!(rect.contains(a) && rect.contains(b), "{a:?} {b:?} {rect:?}");
    drag(&mut h, a, b, 12);
    assert!(h.state().state.drawing.is_none(), "the stroke ended");
    assert!(
        h.state().state.is_solving() || h.state().state.proposal().is_some(),
        "status: {}",
        h.state().state.status
    );
    // The UI keeps running while the worker solves.
    let frames_before = h.state().gpu().unwrap().frames_rendered;
    wait_idle(&mut h);
    assert!(h.state().gpu().unwrap().frames_rendered > frames_before);
    let app = h.state();
    assert!(app.state.error.is_none(), "{:?}", app.state.error);
    let p = app.state.proposal().expect("a cut is proposed");
    assert!(p.seg.labels.contains(&p.new_label));
    // The candidates' table is shown, with the chosen line marked.
    assert!(
        h.query_by_label(&format!("*{}", p.seg.chosen + 1)).is_some(),
        "chosen row in the table"
    );
    mask_status(&mut h);
    results.add(h.try_snapshot_options("proposed_cut", &snapshot_options()));

    // Enter accepts: two parts, the head's faces in one.
    h.key_press(Key::Enter);
    h.step();
    let app = h.state();
    assert_eq!(app.state.n_parts(), 2);
    let (head, body) = head_and_body(app, app.state.labels());
    assert!(head.len() > 300);
    assert!(head.iter().all(|&l| l == head[0]), "all head faces in one part");
    assert!(body.iter().all(|&l| l != head[0]), "the body is in the other part");
    assert!(
        h.query_by_label("part 1").is_some(),
        "the parts list shows the new part"
    );
    // Accepting prepares both new parts in the background: snapshot once that is done.
    assert!(h.state().state.is_preparing());
    wait_idle(&mut h);
    mask_status(&mut h);
    results.add(h.try_snapshot_options("after_cut", &snapshot_options()));

    // Undo gives one part, redo two.
    h.key_press_modifiers(ctrl(), Key::Z);
    h.step();
    wait_idle(&mut h); // the worker's Segmenter undoes the cut and publishes the document
    assert_eq!(h.state().state.n_parts(), 1, "undo");
    h.key_press_modifiers(ctrl() | Modifiers::SHIFT, Key::Z);
    h.step();
    assert_eq!(h.state().state.n_parts(), 2, "redo");

    // A corrupt file, dropped on the window: an error in the UI, the mesh stays.
    let dir = std::env::temp_dir().join(format!("harmseg-kittest-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("corrupt.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\nnot numbers\n").unwrap();
    h.input_mut().dropped_files.push(Arc::new(Dropped(bad.clone())));
    h.step();
    // The cuts are unsaved: opening asks first; Cancel keeps everything.
    assert!(h.state().confirming_open(), "opening with unsaved cuts asks first");
    h.get_by_label("Cancel").click();
    h.step();
    assert!(!h.state().confirming_open());
    assert!(h.state().state.error.is_none());
    h.input_mut().dropped_files.push(Arc::new(Dropped(bad.clone())));
    h.step();
    h.get_by_label("Open without saving").click();
    h.step();
    wait_idle(&mut h);
    let app = h.state();
    assert!(app.state.error.is_some());
    assert!(
        h.query_by_label_contains("Error: cannot parse").is_some(),
        "the error is shown in the UI"
    );
    assert_eq!(h.state().state.mesh().unwrap().n_faces(), n_faces, "the mesh is kept");
    assert_eq!(h.state().state.n_parts(), 2, "the cuts are kept");
    h.get_by_label("Dismiss").click();
    h.step();
    h.step();
    assert!(h.state().state.error.is_none());

    // A screenshot through the panel's path field.
    let png = dir.join("shot.png");
    h.state_mut().path_text = png.display().to_string();
    h.step();
    h.get_by_label("Save PNG").click();
    for _ in 0..4 {
        h.step();
    }
    let img = image::open(&png).expect("the screenshot was written").to_rgba8();
    assert_eq!((img.width(), img.height()), (SIZE[0] as u32, SIZE[1] as u32));
    results.unwrap();
}

#[test]
fn a_stroke_an_accept_and_an_undo_draw_the_overlay_over_the_kept_mesh_image() {
    // The stroke's line changes every frame of the drag; the mesh is drawn again only when what
    // it shows changes (here: the proposal's labels), not for the overlay.
    let mut h = harness();
    let a = h.state().screen_pos(landmarks::HEAD).expect("head on screen");
    let b = h.state().screen_pos([0.0, 0.15, 0.0]).expect("body on screen");
    let gpu = |h: &Harness<'static, ViewerApp>| {
        let g = h.state().gpu().unwrap();
        (g.frames_rendered, g.mesh_renders)
    };
    h.hover_at(a);
    h.step();
    h.drag_at(a);
    h.step();
    let (frames0, meshes0) = gpu(&h);
    for k in 1..=8 {
        h.hover_at(a + (b - a) * (k as f32 / 8.0));
        h.step();
    }
    let (frames1, meshes1) = gpu(&h);
    assert!(frames1 >= frames0 + 8, "each move of the stroke rendered the view ({frames0} -> {frames1})");
    assert_eq!(meshes1, meshes0, "the mesh was drawn again for the stroke's line");
    h.drop_at(b);
    h.step();
    wait_idle(&mut h);
    assert!(h.state().state.proposal().is_some(), "status: {}", h.state().state.status);
    let meshes2 = gpu(&h).1;
    assert!(meshes2 > meshes1, "the proposal's labels were not drawn");
    // Accepting shows the proposal's labels, which the GPU holds, and the cut's outline: only the
    // overlay is drawn again. So is an undo, which shows the proposal again.
    for (key, mods, parts) in [(Key::Enter, Modifiers::NONE, 2), (Key::Z, ctrl(), 1)] {
        let frames = gpu(&h).0;
        h.key_press_modifiers(mods, key);
        wait_idle(&mut h);
        assert_eq!(h.state().state.n_parts(), parts);
        assert!(gpu(&h).0 > frames, "the view was not rendered after {key:?}");
        assert_eq!(gpu(&h).1, meshes2, "the mesh was drawn again after {key:?}");
    }
}

#[test]
fn quitting_with_unsaved_cuts_asks() {
    let mut h = harness();
    harmseg_viewer::app::demo_stroke(&mut h.state_mut().state);
    wait_idle(&mut h);
    h.key_press(Key::Enter);
    h.step();
    assert!(h.state().state.dirty);
    h.input_mut()
        .viewports
        .entry(egui::ViewportId::ROOT)
        .or_default()
        .events
        .push(egui::ViewportEvent::Close);
    h.step();
    let cancel = h
        .output()
        .viewport_output
        .get(&egui::ViewportId::ROOT)
        .is_some_and(|v| v.commands.contains(&egui::ViewportCommand::CancelClose));
    assert!(cancel, "the close was cancelled");
    h.step();
    assert!(h.state().confirming_quit());
    assert!(h.query_by_label("Quit without saving?").is_some());
    h.get_by_label("Cancel").click();
    h.step();
    h.step();
    assert!(!h.state().confirming_quit());
}

#[test]
fn wireframe_and_field_views_render() {
    let mut h = harness();
    harmseg_viewer::app::demo_stroke(&mut h.state_mut().state);
    wait_idle(&mut h);
    h.key_press(Key::W);
    h.key_press(Key::C);
    h.step();
    h.step();
    assert!(h.state().view.wireframe && h.state().view.show_field);
    let img = h.state().gpu().unwrap().read_back().expect("read back the view");
    // The field colormap's ends (dark purple and yellow) both show.
    let (mut dark, mut yellow) = (0, 0);
    for p in img.pixels() {
        let [r, g, b, _] = p.0;
        if r > 150 && g > 140 && b < 90 {
            yellow += 1;
        }
        if b > r && b > 40 && g < 60 && r < 90 {
            dark += 1;
        }
    }
    assert!(yellow > 500 && dark > 500, "field colors: {yellow} yellow, {dark} dark");
    mask_status(&mut h);
    let r = h.try_snapshot_options("field_wireframe", &snapshot_options());
    let mut results = egui_kittest::SnapshotResults::new();
    results.add(r);
    results.unwrap();
}

#[derive(Debug)]
struct Dropped(PathBuf);
impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn camera_orbits_pans_and_zooms() {
    let mut h = harness();
    let rect = h.state().view_rect().unwrap();
    let cam0 = h.state().state.camera.clone();
    // Left-drag off the surface orbits.
    let a = rect.min + egui::vec2(30.0, 30.0);
    drag(&mut h, a, a + egui::vec2(120.0, 40.0), 6);
    let cam1 = h.state().state.camera.clone();
    assert!(
        h.state().state.drawing.is_none() && h.state().state.pending_strokes().is_empty(),
        "no stroke off the surface"
    );
    assert!(
        (cam1.yaw - cam0.yaw).abs() > 0.3 && (cam1.pitch - cam0.pitch).abs() > 0.1,
        "orbit: {cam0:?} -> {cam1:?}"
    );
    // The wheel zooms.
    h.hover_at(rect.center());
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 200.0),
        phase: egui::TouchPhase::Move,
        modifiers: Modifiers::NONE,
    });
    for _ in 0..10 {
        h.step();
    }
    let cam2 = h.state().state.camera.clone();
    assert!(
        cam2.distance < cam1.distance * 0.9,
        "zoom: {} -> {}",
        cam1.distance,
        cam2.distance
    );
    // Middle-drag pans.
    let c = rect.center();
    h.event(egui::Event::PointerButton {
        pos: c,
        button: egui::PointerButton::Middle,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    for k in 1..=6 {
        h.event(egui::Event::PointerMoved(c + egui::vec2(10.0 * k as f32, 0.0)));
    }
    h.event(egui::Event::PointerButton {
        pos: c + egui::vec2(60.0, 0.0),
        button: egui::PointerButton::Middle,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.step();
    let cam3 = h.state().state.camera.clone();
    assert!((cam3.target - cam2.target).length() > 1e-3, "pan");
    // R resets the view.
    h.key_press(Key::R);
    h.step();
    let cam4 = h.state().state.camera.clone();
    assert_eq!((cam4.yaw, cam4.pitch), (cam0.yaw, cam0.pitch));
}

#[test]
fn undo_while_a_solve_runs_returns_within_a_frame() {
    let mut h = harness();
    harmseg_viewer::app::demo_stroke(&mut h.state_mut().state);
    wait_idle(&mut h);
    h.key_press(Key::Enter);
    h.step();
    wait_idle(&mut h);
    assert_eq!(h.state().state.n_parts(), 2);
    // What a frame takes here (lavapipe renders on the CPU).
    let t = Instant::now();
    for _ in 0..5 {
        h.step();
    }
    let frame = t.elapsed() / 5;
    // A stroke on the body whose solve holds the worker for 5 s (it does not stop midway).
    let stats = h.state().state.worker_stats().unwrap().clone();
    stats.slow_solve_ms.store(5000, std::sync::atomic::Ordering::SeqCst);
    let m = h.state().state.mesh().unwrap().clone();
    let hand = m.nearest_vertex([1.35, -0.1, 0.35]);
    let chest = m.nearest_vertex([0.25, 0.2, 0.7]);
    let path = harmseg::stroke_path(&m, &[hand, chest]).unwrap();
    h.state_mut().state.add_stroke_vertices(&path, false);
    h.step();
    std::thread::sleep(Duration::from_millis(100));
    h.step();
    assert!(h.state().state.is_solving());
    // Ctrl+Z undoes the stroke, a second Ctrl+Z the cut, each in the frame that reads the key,
    // while the worker is still inside the solve.
    let budget = (4 * frame).max(Duration::from_millis(1000));
    let t = Instant::now();
    h.key_press_modifiers(ctrl(), Key::Z);
    h.step();
    let dt1 = t.elapsed();
    assert!(!h.state().state.is_solving(), "the solve is cancelled");
    assert!(h.state().state.pending_strokes().is_empty(), "the stroke is undone");
    let t = Instant::now();
    h.key_press_modifiers(ctrl(), Key::Z);
    h.step();
    let dt2 = t.elapsed();
    let p = h.state().state.proposal().expect("the cut's proposal is back at once").clone();
    assert_eq!(h.state().state.display_labels(), &p.seg.labels[..], "and shown at once");
    assert!(h.state().state.document_pending(), "the worker's Segmenter undoes the cut after its solve");
    println!("a frame {frame:?}; undo frames {dt1:?} and {dt2:?}");
    assert!(dt1 < budget && dt2 < budget, "undo frames {dt1:?}, {dt2:?} (a frame: {frame:?})");
    // Frames keep coming while the worker finishes the cancelled solve.
    let t = Instant::now();
    let mut n = 0;
    while t.elapsed() < Duration::from_millis(1500) {
        h.step();
        n += 1;
    }
    println!("{n} frames in 1.5 s while the worker was busy");
    assert!(n >= 3);
    // The worker catches up with the document: redo the cut, then cut the arm off the body.
    stats.slow_solve_ms.store(0, std::sync::atomic::Ordering::SeqCst);
    wait_idle(&mut h);
    assert_eq!(h.state().state.n_parts(), 1, "the cut is undone in the published document");
    h.key_press_modifiers(ctrl() | Modifiers::SHIFT, Key::Z);
    h.step();
    assert_eq!(h.state().state.n_parts(), 2, "redo");
    h.state_mut().state.add_stroke_vertices(&path, false);
    wait_idle(&mut h);
    let app = h.state();
    assert!(app.state.error.is_none(), "{:?}", app.state.error);
    let p = app.state.proposal().expect("the arm's proposal");
    assert_eq!((p.part, p.new_label), (0, 2));
    assert!(app.state.last_latency().is_some());
}

/// Pixels of the 3D view near a colour (sRGB, 0..1), within `tol` per channel (0..255).
fn count_colour(app: &ViewerApp, c: [f32; 4], tol: i32) -> usize {
    let img = app.gpu().unwrap().read_back().expect("read back the view");
    let c = [0, 1, 2].map(|k| (c[k] * 255.0).round() as i32);
    img.pixels()
        .filter(|p| (0..3).all(|k| (p.0[k] as i32 - c[k]).abs() <= tol))
        .count()
}

/// A click on the surface.
fn click(h: &mut Harness<'static, ViewerApp>, at: Pos2) {
    h.hover_at(at);
    h.step();
    h.drag_at(at);
    h.step();
    h.drop_at(at);
    h.step();
}

#[test]
fn paint_modes_mark_the_surface_and_propose_again() {
    use harmseg_viewer::palette::{INSIDE_MARK, OUTSIDE_MARK};
    use harmseg_viewer::state::{Side, Tool};
    let mut h = harness();
    h.state_mut().state.params = harmseg_viewer::state::CutParams::paper();
    h.state_mut().state.params_changed();
    wait_idle(&mut h);
    let m = h.state().state.mesh().unwrap().clone();
    let faces_of = |v: usize| (0..m.n_faces()).filter(|&f| m.faces()[f].contains(&v)).collect::<Vec<_>>();

    // A click in the inside paint mode with no proposed cut: refused, with a message.
    h.key_press(Key::Num2);
    h.step();
    assert_eq!(h.state().state.tool, Tool::Mark(Side::Inside));
    let body = h.state().screen_pos([0.0, 0.15, 0.75]).expect("body on screen");
    click(&mut h, body);
    assert!(h.state().state.status.contains("no proposed cut"), "{}", h.state().state.status);
    assert!(!h.state().state.is_solving());

    harmseg_viewer::app::demo_stroke(&mut h.state_mut().state);
    wait_idle(&mut h);
    let p0 = h.state().state.proposal().unwrap().clone();
    let new = p0.new_label;
    assert_eq!(count_colour(h.state(), INSIDE_MARK, 24), 0, "no mark drawn yet");
    // Click the front of the chest, three rings below the cut: an inside mark there.
    let rest = harmseg_viewer::sample::vertex_beside_cut(&m, &|f| p0.seg.labels[f] == new, false, 3, [0.0, 0.7, 0.9])
        .unwrap();
    let at = h.state().screen_pos(m.vertices()[rest]).expect("the vertex on screen");
    click(&mut h, at);
    // Proposed again: still solving, or (a mark re-proposes in milliseconds) already shown.
    let st = &h.state().state;
    let reproposed = st.proposal().is_some_and(|p| p.marks.inside.iter().any(|mk| mk.contains(&rest)));
    assert!(st.is_solving() || reproposed, "a click marks and proposes again: {}", st.status);
    wait_idle(&mut h);
    let app = h.state();
    assert!(app.state.error.is_none(), "{:?}", app.state.error);
    let marks = app.state.pending_marks().clone();
    assert_eq!((marks.inside.len(), marks.inside[0].len(), marks.outside.len()), (1, 1, 0), "{marks:?}");
    let p1 = app.state.proposal().unwrap().clone();
    assert_eq!(p1.marks, marks);
    for f in faces_of(marks.inside[0][0]) {
        assert_eq!(p1.seg.labels[f], new, "the clicked vertex's faces are in the new part");
    }
    let green = count_colour(app, INSIDE_MARK, 24);
    assert!(green >= 12, "the inside mark is drawn: {green} pixels");

    // Key 3, then a drag on the head: a painted outside mark.
    h.key_press(Key::Num3);
    h.step();
    assert_eq!(h.state().state.tool, Tool::Mark(Side::Outside));
    let a = h.state().screen_pos([-0.15, 1.45, 0.62]).unwrap();
    let b = h.state().screen_pos([0.15, 1.45, 0.62]).unwrap();
    assert_eq!(count_colour(h.state(), OUTSIDE_MARK, 24), 0);
    drag(&mut h, a, b, 8);
    wait_idle(&mut h);
    let app = h.state();
    assert!(app.state.error.is_none(), "{:?} {}", app.state.error, app.state.status);
    let out = app.state.pending_marks().outside.clone();
    assert!(out.len() == 1 && out[0].len() >= 3, "a path mark: {out:?}");
    let p2 = app.state.proposal().unwrap().clone();
    for &v in &out[0] {
        assert!(faces_of(v).iter().all(|&f| p2.seg.labels[f] != new), "vertex {v} of the outside mark");
    }
    let orange = count_colour(app, OUTSIDE_MARK, 24);
    assert!(orange >= 30, "the outside mark is drawn: {orange} pixels");
    mask_status(&mut h);
    let mut results = egui_kittest::SnapshotResults::new();
    results.add(h.try_snapshot_options("marked_cut", &snapshot_options()));

    // Ctrl+Z drops the painted mark (and its drawing); Ctrl+Shift+Z brings it back.
    h.key_press_modifiers(ctrl(), Key::Z);
    h.step();
    h.step();
    assert!(h.state().state.pending_marks().outside.is_empty());
    assert_eq!(h.state().state.proposal().unwrap().seg.labels, p1.seg.labels);
    assert_eq!(count_colour(h.state(), OUTSIDE_MARK, 24), 0, "the undone mark is not drawn");
    h.key_press_modifiers(ctrl() | Modifiers::SHIFT, Key::Z);
    wait_idle(&mut h);
    assert_eq!(h.state().state.pending_marks().outside, out);
    // Enter accepts the cut with its marks; 1 goes back to strokes.
    h.key_press(Key::Enter);
    h.step();
    let c = &h.state().state.cuts()[0];
    assert_eq!((c.inside.clone(), c.outside.clone()), (marks.inside.clone(), out));
    h.key_press(Key::Num1);
    h.step();
    assert_eq!(h.state().state.tool, Tool::Stroke);
    results.unwrap();
}

#[test]
fn a_preview_is_marked_in_the_panel_and_enter_waits_for_the_exact_cut() {
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_eframe(|cc| ViewerApp::new(cc, StartOptions { preview_from: Some(0), ..StartOptions::default() }));
    wait_idle(&mut h);
    let stats = h.state().state.worker_stats().unwrap().clone();
    // The exact proposal is held back until released below (the worker rereads the hook).
    stats.slow_exact_ms.store(600_000, std::sync::atomic::Ordering::SeqCst);
    harmseg_viewer::app::demo_stroke(&mut h.state_mut().state);
    let t0 = Instant::now();
    while h.state().state.proposal().is_none() {
        assert!(t0.elapsed() < Duration::from_secs(120), "no preview was shown");
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.step();
    assert!(h.state().state.showing_preview());
    assert!(h.query_by_label_contains("PREVIEW").is_some(), "the panel marks the preview");
    h.key_press(Key::Enter);
    h.step();
    assert!(h.state().state.accept_waits(), "status: {}", h.state().state.status);
    assert_eq!(h.state().state.n_parts(), 1, "a preview is never accepted");
    stats.slow_exact_ms.store(0, std::sync::atomic::Ordering::SeqCst);
    wait_idle(&mut h);
    let app = h.state();
    assert!(app.state.error.is_none(), "{:?}", app.state.error);
    assert_eq!(app.state.n_parts(), 2, "the exact cut was accepted when it arrived");
    assert!(h.query_by_label_contains("PREVIEW").is_none());
}

#[test]
fn a_large_meshs_proposal_accept_and_undo_cost_the_ui_thread_no_long_frame() {
    // 1.28M faces (the sample subdivided three times). What the worker prepares (labels as the
    // GPU takes them, outlines, candidate lines) costs 10-100 ms per pass over the faces here, on
    // the UI thread a frozen frame; what the UI thread itself does per frame must not grow with
    // the mesh. Bounds: 12 ms of the UI thread's CPU outside the 3D view (measured 5-7 ms, most
    // of it the panel's text for a new table; one pass over the edges for the outline adds
    // 10 ms here), and the 50 ms for the view's uploads: a proposal's labels and field,
    // 6-11 ms here. An accept or an undo shows what the GPU holds and writes nothing (when it
    // wrote the labels and a zero field again, accept took 28 ms here and 61 ms in CI).
    let teddy = harmseg_viewer::sample::teddy();
    let big = (0..3).fold(teddy, |m, _| harmseg::mesh::shapes::midpoint_subdivide(&m));
    let dir = std::env::temp_dir().join(format!("harmseg-kittest-large-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("teddy_x64.ply");
    harmseg::io::write_mesh(&path, big.vertices(), big.faces()).unwrap();
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_eframe(|cc| ViewerApp::new(cc, StartOptions { path: Some(path.clone()), ..StartOptions::default() }));
    wait_idle(&mut h);
    assert_eq!(h.state().state.mesh().map(|m| m.n_faces()), Some(big.n_faces()), "{:?}", h.state().state.error);
    const BOUNDS: [Duration; 2] = [Duration::from_millis(12), Duration::from_millis(50)];
    let mut worst = [(Duration::ZERO, ""); 2];
    let mut by_phase: Vec<(&'static str, [Duration; 2])> = Vec::new();
    let mut watch = |h: &mut Harness<'static, ViewerApp>, phase: &'static str| {
        let took = h.state_mut().frames.take_worst();
        for (w, &d) in worst.iter_mut().zip(&took) {
            if d > w.0 {
                *w = (d, phase);
            }
        }
        match by_phase.iter_mut().find(|p| p.0 == phase) {
            Some(p) => p.1 = [p.1[0].max(took[0]), p.1[1].max(took[1])],
            None => by_phase.push((phase, took)),
        }
    };
    // A stroke: its preview, then the exact proposal, arrive. The exact one is held back until
    // a frame has shown the preview, however long a frame's submission blocks: lavapipe blocked
    // for up to 2 s here beside the other tests, and with a fixed hold of 3 s the exact
    // proposal once came in the same poll as the preview, which then was never shown.
    let stats = h.state().state.worker_stats().unwrap().clone();
    stats.slow_exact_ms.store(600_000, std::sync::atomic::Ordering::SeqCst);
    h.state_mut().frames.take_worst();
    harmseg_viewer::app::demo_stroke(&mut h.state_mut().state);
    let t0 = Instant::now();
    let mut saw_preview = false;
    loop {
        h.step();
        watch(&mut h, "proposal");
        let s = &h.state().state;
        if s.showing_preview() && !saw_preview {
            saw_preview = true;
            stats.slow_exact_ms.store(0, std::sync::atomic::Ordering::SeqCst);
        }
        if s.proposal().is_some() && !s.showing_preview() && !s.busy() {
            break;
        }
        let waiting = if saw_preview { "exact proposal" } else { "preview (the exact proposal is held for it)" };
        assert!(t0.elapsed() < Duration::from_secs(180), "no {waiting}: {}", s.status);
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(saw_preview, "a part this large previews first");
    // Accept, then undo: each publishes a new document. Both show labels and a field the GPU
    // holds already (the proposal's), so neither writes them again.
    let uploads = h.state().gpu().unwrap().uploads;
    for (key, mods, phase, parts) in [(Key::Enter, Modifiers::NONE, "accept", 2), (Key::Z, ctrl(), "undo", 1)] {
        h.key_press_modifiers(mods, key);
        let t0 = Instant::now();
        loop {
            h.step();
            watch(&mut h, phase);
            if h.state().state.n_parts() == parts && !h.state().state.busy() {
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(120), "{phase} did not finish: {}", h.state().state.status);
            std::thread::sleep(Duration::from_millis(2));
        }
        for _ in 0..3 {
            h.step();
            watch(&mut h, phase);
        }
    }
    assert_eq!(h.state().gpu().unwrap().uploads, uploads, "labels or field written again by accept or undo");
    println!("the longest app work outside the 3D view: {:?} ({}); in it, besides the submission: {:?} ({})", worst[0].0, worst[0].1, worst[1].0, worst[1].1);
    for (phase, [outside, view]) in &by_phase {
        println!("  {phase}: outside the 3D view {outside:?}, in it besides the submission {view:?}");
    }
    for ((w, phase), (bound, what)) in worst.iter().zip(BOUNDS.iter().zip(["outside the 3D view", "in the 3D view besides the submission"])) {
        assert!(w <= bound, "a frame took {w:?} of app work {what} in the {phase} phase (bound {bound:?})");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
