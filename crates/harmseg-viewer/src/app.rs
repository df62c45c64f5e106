//! The egui app: the 3D view, the side panel, keys and mouse, dialogs, quitting.

use crate::render::{GpuView, ViewOptions};
use crate::state::{FormulationChoice, KindChoice, UiParams, ViewerState};
use eframe::egui::{self, Color32, Key, Modifiers, PointerButton, Pos2, Rect, RichText, Sense, ViewportCommand};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How the viewer starts.
#[derive(Debug, Clone, Default)]
pub struct StartOptions {
    /// A mesh (OBJ, OFF, PLY, STL) or session (.json) to open; the sample when `None`.
    pub path: Option<PathBuf>,
    /// Take a screenshot of the window to this PNG once the mesh is shown, then quit.
    pub screenshot: Option<PathBuf>,
    /// Before the screenshot, cut the sample's head off with a stroke from head to body.
    pub demo_cut: bool,
    /// Scripted latency run: a stroke along the shortest path between these two vertices, drawn
    /// `repeat` times once the mesh is shown (and prepared, unless `cold`); each stroke's latency
    /// from release to the shown proposal, and the frame rate while the worker ran, are printed.
    pub stroke: Option<(usize, usize)>,
    pub repeat: usize,
    /// Draw the first scripted stroke as soon as the mesh is shown, while it is being prepared.
    pub cold: bool,
    /// With `stroke`: accept the (last) scripted stroke's proposal once it is shown, as Enter
    /// does, then finish the script.
    pub accept: bool,
    /// When the window closes (by the user or a script), write the session here (atomically,
    /// also with no cuts) instead of asking to save; a failed write asks (or, scripted, exits 2).
    pub session_out: Option<PathBuf>,
}

impl StartOptions {
    /// Whether the app runs a script (screenshot or latency run) and quits.
    pub fn scripted(&self) -> bool {
        self.screenshot.is_some() || self.stroke.is_some()
    }
}

/// Frame times while the worker computes (prepares or solves): the UI's frame rate under load.
#[derive(Debug, Clone, Default)]
pub struct FrameStats {
    last: Option<Instant>,
    /// Frames drawn while the worker was busy, and their summed and longest intervals.
    pub busy_frames: usize,
    pub busy_time: Duration,
    pub slowest: Duration,
    /// The same for frames while the worker was idle.
    pub idle_frames: usize,
    pub idle_time: Duration,
    /// The app's own work per frame while busy (input, panels, the 3D view's uploads and draw
    /// calls), without egui's tessellation and the present: its sum and maximum.
    pub busy_app_time: Duration,
    pub busy_app_slowest: Duration,
    /// Of that, the 3D view's uploads, draw calls and submission (the rasterizing runs in the
    /// driver: on lavapipe, on the CPU cores the worker also uses).
    pub busy_view_time: Duration,
    /// Over the last second, for the status bar.
    recent: std::collections::VecDeque<(Instant, Duration)>,
}

impl FrameStats {
    fn frame(&mut self, busy: bool, app_time: Duration, view_time: Duration) {
        let now = Instant::now();
        if let (Some(prev), true) = (self.last, busy) {
            let dt = now - prev;
            self.busy_frames += 1;
            self.busy_time += dt;
            self.slowest = self.slowest.max(dt);
            self.busy_app_time += app_time;
            self.busy_view_time += view_time;
            self.busy_app_slowest = self.busy_app_slowest.max(app_time);
            self.recent.push_back((now, dt));
        } else if let Some(prev) = self.last {
            self.idle_frames += 1;
            self.idle_time += now - prev;
        }
        while self.recent.front().is_some_and(|(t, _)| now - *t > Duration::from_secs(1)) {
            self.recent.pop_front();
        }
        self.last = Some(now);
    }

    /// Mean frames per second over the frames drawn while the worker was busy.
    pub fn busy_fps(&self) -> Option<f64> {
        (self.busy_frames > 0).then(|| self.busy_frames as f64 / self.busy_time.as_secs_f64().max(1e-9))
    }

    /// Frames per second over the last second of busy frames.
    pub fn recent_fps(&self) -> Option<f64> {
        let t: Duration = self.recent.iter().map(|r| r.1).sum();
        (self.recent.len() >= 2).then(|| self.recent.len() as f64 / t.as_secs_f64().max(1e-9))
    }

    pub fn text(&self) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let idle = if self.idle_frames > 0 {
            format!(
                "; idle: {} frames, {:.1} fps",
                self.idle_frames,
                self.idle_frames as f64 / self.idle_time.as_secs_f64().max(1e-9)
            )
        } else {
            String::new()
        };
        match self.busy_fps() {
            Some(f) => format!(
                "{} frames while the worker ran: {f:.1} fps on average, slowest frame {:.1} ms; the app's own \
                 work per frame {:.2} ms on average (the 3D view's submission {:.2} ms of it), {:.1} ms at most{idle}",
                self.busy_frames,
                ms(self.slowest),
                ms(self.busy_app_time) / self.busy_frames as f64,
                ms(self.busy_view_time) / self.busy_frames as f64,
                ms(self.busy_app_slowest)
            ),
            None => format!("no frame was drawn while the worker ran{idle}"),
        }
    }
}

/// The candidates' table's most height in the panel (points); more rows scroll.
pub const CANDIDATES_MAX_HEIGHT: f32 = 300.0;

/// The keys and mouse bindings, as the help window lists them.
pub const BINDINGS: &[(&str, &str)] = &[
    (
        "Left-drag on the surface",
        "draw a stroke (release: the cut is computed)",
    ),
    ("Shift + left-drag", "add a stroke to the proposed cut"),
    ("Left-drag off the surface, right-drag", "orbit"),
    ("Middle-drag, Shift + right-drag", "pan"),
    ("Wheel", "zoom"),
    ("Double-click", "centre the view on the point"),
    ("Enter / Esc", "accept / discard the proposed cut"),
    ("Ctrl+Z / Ctrl+Shift+Z (Ctrl+Y)", "undo / redo strokes and cuts"),
    ("F / R", "fit to view / reset the view"),
    ("W / C / I", "wireframe / field colormap / candidate isolines"),
    ("Ctrl+O / Ctrl+S", "open / save the session"),
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Drag {
    None,
    Stroke { add: bool },
    Orbit,
    Pan,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum DialogKind {
    Open,
    ExportSeg,
    ExportParts,
    SaveSession,
    Screenshot,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Script {
    /// Waiting for the mesh.
    Load,
    /// Latency run: waiting for the proposal of scripted stroke `i` (0-based).
    Stroke(usize),
    /// Waiting for the demo cut's proposal.
    Cut,
    /// Counting frames before the screenshot.
    Frames(u32),
    /// Screenshot requested.
    Shot,
    Done,
}

/// The viewer app.
pub struct ViewerApp {
    pub state: ViewerState,
    pub view: ViewOptions,
    gpu: Option<GpuView>,
    /// Why there is no GPU view, if there is none.
    pub gpu_error: Option<String>,
    /// Where the 3D view was drawn last frame (points).
    view_rect: Option<Rect>,
    drag: Drag,
    last_pointer: Option<Pos2>,
    dialog_tx: Sender<(DialogKind, Option<PathBuf>)>,
    dialog_rx: Receiver<(DialogKind, Option<PathBuf>)>,
    dialog_open: bool,
    /// Screenshot requested, to be saved here.
    screenshot_to: Option<PathBuf>,
    confirm_quit: bool,
    allow_close: bool,
    /// An open (a path, or `None` for the sample) waiting for the user to confirm dropping
    /// unsaved cuts.
    pending_open: Option<Option<PathBuf>>,
    start: StartOptions,
    script: Script,
    script_started: Instant,
    show_help: bool,
    /// Path field for open/save without a native dialog.
    pub path_text: String,
    rename: Option<(usize, String)>,
    /// The last screenshot saved (path), for tests.
    pub last_screenshot: Option<PathBuf>,
    last_title: String,
    /// The frame rate while the worker computes.
    pub frames: FrameStats,
    /// This frame's time in the 3D view's render call.
    view_time: Duration,
    /// The scripted stroke's path (computed once).
    script_path: Option<Vec<usize>>,
    /// `HARMSEG_VIEWER_FRAME_LOG=1`: print every frame whose app part takes over 100 ms.
    frame_log: bool,
    /// `--session-out`: whether a write was tried, and the error of a failed one.
    session_out_tried: bool,
    session_out_error: Option<String>,
}

impl ViewerApp {
    pub fn new(cc: &eframe::CreationContext<'_>, start: StartOptions) -> ViewerApp {
        let ctx = cc.egui_ctx.clone();
        let mut state = ViewerState::new(Arc::new(move || ctx.request_repaint()));
        let (gpu, gpu_error) = match cc.wgpu_render_state.as_ref().map(GpuView::new) {
            Some(Ok(g)) => (Some(g), None),
            Some(Err(e)) => (None, Some(e)),
            None => (
                None,
                Some("no wgpu render state (the app was not started with the wgpu renderer)".to_string()),
            ),
        };
        if let Some(e) = &gpu_error {
            eprintln!("harmseg-viewer: no 3D view: {e}");
        }
        match &start.path {
            Some(p) => state.open_path(p),
            None => state.open_sample(),
        }
        let (dialog_tx, dialog_rx) = channel();
        ViewerApp {
            state,
            view: ViewOptions::default(),
            gpu,
            gpu_error,
            view_rect: None,
            drag: Drag::None,
            last_pointer: None,
            dialog_tx,
            dialog_rx,
            dialog_open: false,
            screenshot_to: None,
            confirm_quit: false,
            pending_open: None,
            allow_close: false,
            start,
            script: Script::Load,
            script_started: Instant::now(),
            show_help: false,
            path_text: String::new(),
            rename: None,
            last_screenshot: None,
            last_title: String::new(),
            frames: FrameStats::default(),
            view_time: Duration::ZERO,
            script_path: None,
            frame_log: std::env::var_os("HARMSEG_VIEWER_FRAME_LOG").is_some_and(|v| v == "1"),
            session_out_tried: false,
            session_out_error: None,
        }
    }

    /// The GPU view (None without a wgpu render state).
    pub fn gpu(&self) -> Option<&GpuView> {
        self.gpu.as_ref()
    }

    /// Where a world point is on screen (points), using the last frame's view rectangle.
    pub fn screen_pos(&self, p: [f64; 3]) -> Option<Pos2> {
        let r = self.view_rect?;
        let (x, y) = self
            .state
            .camera
            .project(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32), r.aspect_ratio())?;
        Some(Pos2::new(r.min.x + x * r.width(), r.min.y + y * r.height()))
    }

    /// The 3D view's rectangle (points) in the last frame.
    pub fn view_rect(&self) -> Option<Rect> {
        self.view_rect
    }

    fn ray_at(&self, pos: Pos2) -> Option<crate::bvh::Ray> {
        let r = self.view_rect?;
        let x = (pos.x - r.min.x) / r.width();
        let y = (pos.y - r.min.y) / r.height();
        Some(self.state.camera.ray(x, y, r.aspect_ratio()))
    }

    /// Requests a screenshot of the window, saved as PNG to `path`.
    pub fn request_screenshot(&mut self, ctx: &egui::Context, path: PathBuf) {
        self.screenshot_to = Some(path);
        ctx.send_viewport_cmd(ViewportCommand::Screenshot(egui::UserData::default()));
    }

    fn file_dialog(&mut self, kind: DialogKind) {
        if self.dialog_open {
            return;
        }
        self.dialog_open = true;
        let tx = self.dialog_tx.clone();
        let stem = self
            .state
            .data
            .as_ref()
            .and_then(|d| d.path.as_ref())
            .and_then(|p| p.file_stem())
            .map_or("teddy".to_string(), |s| s.to_string_lossy().to_string());
        std::thread::spawn(move || {
            let d = rfd::FileDialog::new();
            let path = match kind {
                DialogKind::Open => d
                    .add_filter("Meshes and sessions", &["obj", "off", "ply", "stl", "gltf", "glb", "json"])
                    .add_filter("All files", &["*"])
                    .pick_file(),
                DialogKind::ExportSeg => d
                    .add_filter("Labels", &["seg"])
                    .set_file_name(format!("{stem}.seg"))
                    .save_file(),
                DialogKind::ExportParts => d
                    .add_filter("PLY with face colors", &["ply"])
                    .add_filter("One OBJ per part", &["obj"])
                    .set_file_name(format!("{stem}_parts.ply"))
                    .save_file(),
                DialogKind::SaveSession => d
                    .add_filter("Session", &["json"])
                    .set_file_name(format!("{stem}_session.json"))
                    .save_file(),
                DialogKind::Screenshot => d
                    .add_filter("PNG", &["png"])
                    .set_file_name(format!("{stem}.png"))
                    .save_file(),
            };
            let _ = tx.send((kind, path));
        });
    }

    fn run_file_action(&mut self, ctx: &egui::Context, kind: DialogKind, path: PathBuf) {
        let r = match kind {
            DialogKind::Open => {
                self.request_open(Some(path.clone()));
                Ok(())
            }
            DialogKind::ExportSeg => self.state.export_seg(&path),
            DialogKind::ExportParts => self.state.export_parts(&path).map(|_| ()),
            DialogKind::SaveSession => self.state.save_session(&path),
            DialogKind::Screenshot => {
                self.request_screenshot(ctx, path);
                Ok(())
            }
        };
        if let Err(e) = r {
            self.state.error = Some(e);
        }
    }

    fn handle_keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (redo, undo) = ctx.input_mut(|i| {
            let redo = i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z)
                || i.consume_key(Modifiers::COMMAND, Key::Y);
            let undo = i.consume_key(Modifiers::COMMAND, Key::Z);
            (redo, undo)
        });
        if redo {
            self.state.redo();
        }
        if undo {
            self.state.undo();
        }
        let pressed = |k: Key| ctx.input_mut(|i| i.consume_key(Modifiers::NONE, k));
        if ctx.input_mut(|i| i.consume_key(Modifiers::COMMAND, Key::O)) {
            self.file_dialog(DialogKind::Open);
        }
        if ctx.input_mut(|i| i.consume_key(Modifiers::COMMAND, Key::S)) {
            match self.state.session_path.clone() {
                Some(p) => {
                    if let Err(e) = self.state.save_session(&p) {
                        self.state.error = Some(e);
                    }
                }
                None => self.file_dialog(DialogKind::SaveSession),
            }
        }
        if pressed(Key::Enter) {
            self.state.accept();
        }
        if pressed(Key::Escape) && !self.confirm_quit {
            self.state.discard();
        }
        if pressed(Key::F) {
            if let Some(d) = &self.state.data {
                let (c, r) = (d.center, d.radius);
                self.state.camera.fit(c, r);
            }
        }
        if pressed(Key::R) {
            self.state.camera.reset();
        }
        if pressed(Key::W) {
            self.view.wireframe = !self.view.wireframe;
        }
        if pressed(Key::C) {
            self.view.show_field = !self.view.show_field;
        }
        if pressed(Key::I) {
            self.view.show_candidates = !self.view.show_candidates;
        }
    }

    /// `--session-out`: on a close request, write the session there. On failure the close is
    /// cancelled and the quit dialog shows the error (a script exits with 2 instead), unless the
    /// user already chose "Quit without saving".
    fn write_session_on_close(&mut self, ctx: &egui::Context) {
        let Some(out) = self.start.session_out.clone() else { return };
        if !ctx.input(|i| i.viewport().close_requested()) {
            return;
        }
        self.session_out_tried = true;
        if self.state.data.is_none() {
            // Nothing to write (the mesh never opened): no file tells the caller so.
            eprintln!(
                "harmseg-viewer: no mesh is open, no session written to {}: {}",
                out.display(),
                self.state.error.as_deref().unwrap_or("")
            );
            return;
        }
        match self.state.save_session(&out) {
            Ok(()) => self.session_out_error = None,
            Err(e) => {
                let msg = format!("could not write the session to {}: {e}", out.display());
                eprintln!("harmseg-viewer: {msg}");
                if self.start.scripted() {
                    std::process::exit(2);
                }
                self.state.error = Some(msg.clone());
                self.session_out_error = Some(msg);
                if !self.allow_close {
                    ctx.send_viewport_cmd(ViewportCommand::CancelClose);
                    self.confirm_quit = true;
                }
            }
        }
    }

    fn handle_close(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested()) && self.state.dirty && !self.allow_close {
            ctx.send_viewport_cmd(ViewportCommand::CancelClose);
            self.confirm_quit = true;
        }
        if !self.confirm_quit {
            return;
        }
        let modal = egui::Modal::new(egui::Id::new("confirm quit")).show(ctx, |ui| {
            ui.heading("Quit without saving?");
            ui.label("The accepted cuts are not saved (no labels, parts or session written since the last cut).");
            if let Some(e) = &self.session_out_error {
                ui.colored_label(Color32::from_rgb(255, 120, 110), e);
            }
            ui.add_space(8.0);
            ui.horizontal(|ui| {
                if ui.button("Save session…").clicked() {
                    self.confirm_quit = false;
                    self.file_dialog(DialogKind::SaveSession);
                }
                if ui.button("Quit without saving").clicked() {
                    self.confirm_quit = false;
                    self.allow_close = true;
                    ui.ctx().send_viewport_cmd(ViewportCommand::Close);
                }
                if ui.button("Cancel").clicked() {
                    self.confirm_quit = false;
                }
            });
        });
        if modal.should_close() {
            self.confirm_quit = false;
        }
    }

    /// Opens a mesh (or the sample with `None`), asking first when accepted cuts are unsaved.
    pub fn request_open(&mut self, target: Option<PathBuf>) {
        if self.state.dirty {
            self.pending_open = Some(target);
        } else {
            self.open_now(target);
        }
    }

    fn open_now(&mut self, target: Option<PathBuf>) {
        match target {
            Some(p) => self.state.open_path(&p),
            None => self.state.open_sample(),
        }
    }

    fn handle_pending_open(&mut self, ctx: &egui::Context) {
        if self.pending_open.is_none() {
            return;
        }
        let mut choice = None;
        let modal = egui::Modal::new(egui::Id::new("confirm open")).show(ctx, |ui| {
            ui.heading("Open another mesh without saving?");
            ui.label("The accepted cuts are not saved (no labels, parts or session written since the last cut).");
            ui.add_space(8.0);
            ui.horizontal(|ui| {
                if ui.button("Save session…").clicked() {
                    choice = Some(0);
                }
                if ui.button("Open without saving").clicked() {
                    choice = Some(1);
                }
                if ui.button("Cancel").clicked() {
                    choice = Some(2);
                }
            });
        });
        if modal.should_close() && choice.is_none() {
            choice = Some(2);
        }
        match choice {
            Some(0) => {
                self.pending_open = None;
                self.file_dialog(DialogKind::SaveSession);
            }
            Some(1) => {
                if let Some(t) = self.pending_open.take() {
                    self.open_now(t);
                }
            }
            Some(_) => self.pending_open = None,
            None => {}
        }
    }

    /// Whether the open-without-saving dialog is showing.
    pub fn confirming_open(&self) -> bool {
        self.pending_open.is_some()
    }

    /// Whether the quit dialog is showing.
    pub fn confirming_quit(&self) -> bool {
        self.confirm_quit
    }

    fn handle_screenshot_events(&mut self, ctx: &egui::Context) {
        let shots: Vec<Arc<egui::ColorImage>> = ctx.input(|i| {
            i.raw
                .events
                .iter()
                .filter_map(|e| match e {
                    egui::Event::Screenshot { image, .. } => Some(image.clone()),
                    _ => None,
                })
                .collect()
        });
        for img in shots {
            let Some(path) = self.screenshot_to.take() else {
                continue;
            };
            match save_png(&img, &path) {
                Ok(()) => {
                    self.state.status = format!("screenshot saved to {}", path.display());
                    self.last_screenshot = Some(path);
                }
                Err(e) => self.state.error = Some(e),
            }
            if self.script == Script::Shot {
                self.script = Script::Done;
                if self.state.error.is_some() {
                    eprintln!("harmseg-viewer: {}", self.state.error.as_deref().unwrap_or(""));
                    std::process::exit(2);
                }
                self.allow_close = true;
                ctx.send_viewport_cmd(ViewportCommand::Close);
            }
        }
    }

    /// The scripted run of `--screenshot` (and `--demo-cut`), and the latency run of `--stroke`.
    fn run_script(&mut self, ctx: &egui::Context) {
        if !self.start.scripted() {
            return;
        }
        if self.script_started.elapsed() > Duration::from_secs(900) {
            eprintln!("harmseg-viewer: the scripted run did not finish in 900 s");
            std::process::exit(3);
        }
        // About 60 frames a second, as a display would draw them (not as fast as possible, which
        // would take the cores from the worker).
        ctx.request_repaint_after(Duration::from_millis(16));
        match self.script {
            Script::Load => {
                let ready = if self.start.cold {
                    !self.state.is_loading()
                } else {
                    !self.state.busy()
                };
                if !ready {
                    return;
                }
                if self.state.data.is_none() {
                    eprintln!("harmseg-viewer: {}", self.state.error.as_deref().unwrap_or("no mesh"));
                    std::process::exit(2);
                }
                if let Some(e) = &self.gpu_error {
                    eprintln!("harmseg-viewer: cannot run the script without the 3D view: {e}");
                    std::process::exit(4);
                }
                if let Some(d) = self.state.last_prepare {
                    println!("harmseg-viewer prepared: {:.3} s", d.as_secs_f64());
                }
                if let Some((a, b)) = self.start.stroke {
                    if !self.scripted_stroke(a, b) {
                        std::process::exit(2);
                    }
                    self.script = Script::Stroke(0);
                } else if self.start.demo_cut {
                    demo_stroke(&mut self.state);
                    self.script = Script::Cut;
                } else {
                    self.script = Script::Frames(3);
                }
            }
            Script::Stroke(i) => {
                if self.state.is_solving() {
                    return;
                }
                let Some(l) = self.state.latencies.get(i).copied() else {
                    if self.state.error.is_some() || self.state.proposal().is_none() {
                        eprintln!(
                            "harmseg-viewer: scripted stroke {} gave no cut: {}",
                            i + 1,
                            self.state.error.as_deref().unwrap_or("")
                        );
                        std::process::exit(2);
                    }
                    // The proposal is in; its latency is recorded once the frame is shown.
                    return;
                };
                println!("harmseg-viewer latency: stroke {}: {}", i + 1, l.text());
                println!("harmseg-viewer latency-json: {}", l.json());
                if i + 1 < self.start.repeat.max(1) {
                    let (a, b) = self.start.stroke.unwrap_or_default();
                    if !self.scripted_stroke(a, b) {
                        std::process::exit(2);
                    }
                    self.script = Script::Stroke(i + 1);
                } else {
                    println!("harmseg-viewer fps: {}", self.frames.text());
                    if self.start.accept {
                        if !self.state.accept() {
                            eprintln!(
                                "harmseg-viewer: could not accept the scripted cut: {}",
                                self.state.error.as_deref().unwrap_or("")
                            );
                            std::process::exit(2);
                        }
                        println!("harmseg-viewer accepted: {} parts", self.state.n_parts());
                    }
                    if self.start.screenshot.is_some() {
                        self.script = Script::Frames(3);
                    } else {
                        self.script = Script::Done;
                        self.allow_close = true;
                        ctx.send_viewport_cmd(ViewportCommand::Close);
                    }
                }
            }
            Script::Cut => {
                if !self.state.busy() {
                    if !self.state.accept() {
                        eprintln!(
                            "harmseg-viewer: the demo cut failed: {}",
                            self.state.error.as_deref().unwrap_or("")
                        );
                        std::process::exit(2);
                    }
                    self.state.dirty = false;
                    self.script = Script::Frames(3);
                }
            }
            Script::Frames(_) if self.state.busy() => {}
            Script::Frames(0) => {
                self.script = Script::Shot;
                if let Some(path) = self.start.screenshot.clone() {
                    self.request_screenshot(ctx, path);
                }
            }
            Script::Frames(n) => self.script = Script::Frames(n - 1),
            Script::Shot | Script::Done => {}
        }
    }

    /// Draws the scripted stroke from vertex `a` to `b` (along their shortest path).
    fn scripted_stroke(&mut self, a: usize, b: usize) -> bool {
        let Some(m) = self.state.mesh().cloned() else { return false };
        if a >= m.n_vertices() || b >= m.n_vertices() {
            eprintln!("harmseg-viewer: --stroke {a},{b}: the mesh has {} vertices", m.n_vertices());
            return false;
        }
        if let Some(path) = &self.script_path {
            self.state.add_stroke_vertices(&path.clone(), false);
            return true;
        }
        match harmseg::stroke_path(&m, &[a, b]) {
            Ok(path) => {
                self.state.add_stroke_vertices(&path, false);
                self.script_path = Some(path);
                true
            }
            Err(e) => {
                eprintln!("harmseg-viewer: --stroke {a},{b}: {e}");
                false
            }
        }
    }

    fn view_ui(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let resp = ui.allocate_rect(rect, Sense::click_and_drag());
        self.view_rect = Some(rect);
        let ctx = ui.ctx().clone();
        let ppp = ctx.pixels_per_point();

        // Mouse.
        let (mods, press_origin, latest, scroll, zoom) = ctx.input(|i| {
            (
                i.modifiers,
                i.pointer.press_origin(),
                i.pointer.latest_pos(),
                i.smooth_scroll_delta.y,
                i.zoom_delta(),
            )
        });
        if resp.drag_started() {
            let origin = press_origin.or(latest).unwrap_or(rect.center());
            self.drag = if resp.dragged_by(PointerButton::Primary) && !mods.alt {
                match self.ray_at(origin).and_then(|r| self.state.pick(&r)) {
                    Some(hit) if self.state.data.is_some() && !self.state.is_loading() => {
                        self.state.begin_stroke(&hit);
                        Drag::Stroke { add: mods.shift }
                    }
                    _ => Drag::Orbit,
                }
            } else if resp.dragged_by(PointerButton::Middle)
                || (resp.dragged_by(PointerButton::Secondary) && mods.shift)
            {
                Drag::Pan
            } else {
                Drag::Orbit
            };
            self.last_pointer = Some(origin);
        }
        if resp.dragged() {
            let delta = resp.drag_delta();
            match self.drag {
                Drag::Stroke { .. } => {
                    if let (Some(prev), Some(cur)) = (self.last_pointer, latest) {
                        // Sample the segment every few pixels so fast strokes stay on the surface.
                        let n = ((cur - prev).length() / 4.0).ceil().max(1.0) as usize;
                        for k in 1..=n {
                            let p = prev + (cur - prev) * (k as f32 / n as f32);
                            if let Some(hit) = self.ray_at(p).and_then(|r| self.state.pick(&r)) {
                                self.state.extend_stroke(&hit);
                            }
                        }
                        self.last_pointer = Some(cur);
                    }
                }
                Drag::Orbit => self.state.camera.orbit(delta.x, delta.y),
                Drag::Pan => self.state.camera.pan(delta.x, delta.y, rect.height()),
                Drag::None => {}
            }
        }
        if resp.drag_stopped() {
            if let Drag::Stroke { add } = self.drag {
                self.state.end_stroke(add);
            }
            self.drag = Drag::None;
            self.last_pointer = None;
        }
        if resp.double_clicked() {
            if let Some(hit) = latest.and_then(|p| self.ray_at(p)).and_then(|r| self.state.pick(&r)) {
                self.state.camera.target = Vec3::from_array(hit.point);
            }
        }
        if resp.hovered() {
            if scroll != 0.0 {
                self.state.camera.zoom(scroll / 50.0);
            }
            if zoom != 1.0 {
                self.state.camera.zoom(zoom.ln() * 10.0);
            }
        }

        // The GPU view.
        let size = [
            (rect.width() * ppp).round() as u32,
            (rect.height() * ppp).round() as u32,
        ];
        let t_view = Instant::now();
        let tex = match &mut self.gpu {
            Some(g) if size[0] > 0 && size[1] > 0 => g.render(&self.state, &self.view, size, ppp),
            _ => None,
        };
        self.view_time = t_view.elapsed();
        let painter = ui.painter_at(rect);
        match tex {
            Some(id) => {
                painter.image(
                    id,
                    rect,
                    Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                    Color32::WHITE,
                );
            }
            None => {
                painter.rect_filled(rect, 0.0, Color32::from_rgb(28, 30, 36));
                let msg = format!(
                    "no 3D view: {}",
                    self.gpu_error.as_deref().unwrap_or("no GPU renderer (wgpu) available")
                );
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    msg,
                    egui::FontId::proportional(14.0),
                    Color32::LIGHT_GRAY,
                );
            }
        }

        // Overlays: progress, errors, hints.
        let mut overlay = ui.new_child(egui::UiBuilder::new().max_rect(rect.shrink(10.0)));
        if let Some(a) = self.state.activity() {
            egui::Frame::popup(overlay.style()).show(&mut overlay, |ui| {
                ui.set_max_width(320.0);
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(&a.what);
                });
                let stage = if a.stage.is_empty() { "starting" } else { a.stage.as_str() };
                let text = format!("{stage} ({:.1} s)", a.elapsed.as_secs_f32());
                let bar = match a.fraction {
                    Some(f) => egui::ProgressBar::new(f).text(text),
                    None => egui::ProgressBar::new(0.0).animate(true).text(text),
                };
                ui.add(bar.desired_width(300.0));
            });
            // Keep the bar moving (and measure the frame rate under load).
            ctx.request_repaint_after(Duration::from_millis(16));
        }
        if let Some(e) = self.gpu.as_ref().and_then(|g| g.upload_error.clone()) {
            egui::Frame::popup(overlay.style())
                .fill(Color32::from_rgb(90, 24, 24))
                .show(&mut overlay, |ui| {
                    ui.label(RichText::new(e).color(Color32::WHITE));
                });
        }
        if let Some(err) = self.state.error.clone() {
            let mut close = false;
            egui::Frame::popup(overlay.style())
                .fill(Color32::from_rgb(90, 24, 24))
                .show(&mut overlay, |ui| {
                    ui.set_max_width(rect.width() * 0.7);
                    ui.horizontal_wrapped(|ui| {
                        ui.label(RichText::new(format!("Error: {err}")).color(Color32::WHITE));
                        if ui.button("Dismiss").clicked() {
                            close = true;
                        }
                    });
                });
            if close {
                self.state.error = None;
            }
        }
        if self.state.data.is_some()
            && self.state.n_parts() <= 1
            && self.state.proposal().is_none()
            && !self.state.busy()
        {
            painter.text(
                rect.center_bottom() + egui::vec2(0.0, -14.0),
                egui::Align2::CENTER_BOTTOM,
                "Left-drag across a boundary on the surface to cut; right-drag orbits, wheel zooms; F1 for help",
                egui::FontId::proportional(13.0),
                Color32::from_gray(200),
            );
        }
    }

    fn panel_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.heading("harmseg");
            if let Some(d) = &self.state.data {
                ui.label(format!(
                    "{}: {} vertices, {} faces",
                    d.name,
                    d.mesh.n_file_vertices(),
                    d.mesh.n_file_faces()
                ));
                // What the repair on load changed (harmseg::repair), one line per repair.
                let r = d.mesh.repairs();
                if r.changed() || r.non_orientable_components > 0 {
                    egui::CollapsingHeader::new(format!("Repaired: {r}"))
                        .id_salt("repairs")
                        .show(ui, |ui| {
                            for (name, n) in r.entries() {
                                ui.label(format!("{}: {n}", name.replace('_', " ")));
                            }
                            ui.label(format!(
                                "the method runs on {} vertices, {} faces",
                                d.mesh.n_vertices(),
                                d.mesh.n_faces()
                            ));
                        });
                }
                if r.components > 1 {
                    ui.label(format!("{} components", r.components));
                }
            }
            ui.separator();

            egui::CollapsingHeader::new("File").default_open(true).show(ui, |ui| {
                ui.horizontal_wrapped(|ui| {
                    if ui
                        .button("Open…")
                        .on_hover_text("Ctrl+O: a mesh (OBJ, OFF, PLY, STL, glTF, GLB) or a session (.json)")
                        .clicked()
                    {
                        self.file_dialog(DialogKind::Open);
                    }
                    if ui.button("Sample").on_hover_text("the generated teddy").clicked() {
                        self.request_open(None);
                    }
                });
                ui.label("Export:");
                ui.horizontal_wrapped(|ui| {
                    if ui.button("Labels (.seg)…").clicked() {
                        self.file_dialog(DialogKind::ExportSeg);
                    }
                    if ui.button("Parts (.ply/.obj)…").clicked() {
                        self.file_dialog(DialogKind::ExportParts);
                    }
                    if ui.button("Session (.json)…").on_hover_text("Ctrl+S").clicked() {
                        self.file_dialog(DialogKind::SaveSession);
                    }
                    if ui.button("Screenshot (.png)…").clicked() {
                        self.file_dialog(DialogKind::Screenshot);
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("Path:");
                    ui.add(
                        egui::TextEdit::singleline(&mut self.path_text)
                            .hint_text("file path (no dialog)")
                            .desired_width(180.0),
                    );
                });
                ui.horizontal_wrapped(|ui| {
                    let p = PathBuf::from(self.path_text.trim());
                    let ok = !self.path_text.trim().is_empty();
                    for (label, kind) in [
                        ("Open path", DialogKind::Open),
                        ("Save .seg", DialogKind::ExportSeg),
                        ("Save parts", DialogKind::ExportParts),
                        ("Save session", DialogKind::SaveSession),
                        ("Save PNG", DialogKind::Screenshot),
                    ] {
                        if ui.add_enabled(ok, egui::Button::new(label).small()).clicked() {
                            self.run_file_action(&ctx, kind, p.clone());
                        }
                    }
                });
            });

            egui::CollapsingHeader::new("View").default_open(true).show(ui, |ui| {
                ui.horizontal_wrapped(|ui| {
                    ui.checkbox(&mut self.view.wireframe, "wireframe (W)");
                    ui.checkbox(&mut self.view.show_field, "field colormap (C)");
                    ui.checkbox(&mut self.view.show_candidates, "candidate isolines (I)");
                });
                ui.horizontal(|ui| {
                    if ui.button("Fit (F)").clicked() {
                        if let Some(d) = &self.state.data {
                            let (c, r) = (d.center, d.radius);
                            self.state.camera.fit(c, r);
                        }
                    }
                    if ui.button("Reset (R)").clicked() {
                        self.state.camera.reset();
                    }
                    if ui.button("Help (F1)").clicked() {
                        self.show_help = !self.show_help;
                    }
                });
            });

            egui::CollapsingHeader::new("Parameters")
                .default_open(true)
                .show(ui, |ui| {
                    let before = self.state.params.clone();
                    let p = &mut self.state.params;
                    ui.horizontal(|ui| {
                        ui.label("preset");
                        let (measured, paper) = (UiParams::default(), UiParams::paper());
                        if ui
                            .selectable_label(*p == measured, "measured best")
                            .on_hover_text("the library's defaults, chosen by measurement (docs/EVALUATION.md)")
                            .clicked()
                        {
                            *p = measured;
                        }
                        if ui
                            .selectable_label(*p == paper, "paper")
                            .on_hover_text("the paper's exact configuration (concavity weights, every candidate, stroke ends only)")
                            .clicked()
                        {
                            *p = paper;
                        }
                    });
                    egui::Grid::new("params").num_columns(2).show(ui, |ui| {
                        ui.label("weights");
                        egui::ComboBox::from_id_salt("kind")
                            .selected_text(format!("{:?}", p.kind).to_lowercase())
                            .show_ui(ui, |ui| {
                                ui.selectable_value(&mut p.kind, KindChoice::Concavity, "concavity");
                                ui.selectable_value(&mut p.kind, KindChoice::Cotangent, "cotangent");
                                ui.selectable_value(&mut p.kind, KindChoice::Uniform, "uniform");
                            });
                        ui.end_row();
                        ui.label("sigma");
                        ui.add_enabled(
                            p.kind == KindChoice::Concavity,
                            egui::Slider::new(&mut p.sigma, 0.0..=1.0),
                        )
                        .on_hover_text("mix of the normal and curvature terms of the concavity weights");
                        ui.end_row();
                        ui.label("formulation");
                        egui::ComboBox::from_id_salt("formulation")
                            .selected_text(match p.formulation {
                                FormulationChoice::LeastSquares => "least squares",
                                FormulationChoice::Dirichlet => "dirichlet",
                            })
                            .show_ui(ui, |ui| {
                                ui.selectable_value(
                                    &mut p.formulation,
                                    FormulationChoice::LeastSquares,
                                    "least squares",
                                );
                                ui.selectable_value(&mut p.formulation, FormulationChoice::Dirichlet, "dirichlet");
                            });
                        ui.end_row();
                        ui.label("W");
                        ui.add_enabled(
                            p.formulation == FormulationChoice::LeastSquares,
                            egui::DragValue::new(&mut p.weight).range(1e-3..=1e9).speed(10.0),
                        )
                        .on_hover_text("weight of the stroke constraints");
                        ui.end_row();
                        ui.label("isolines");
                        ui.add(egui::Slider::new(&mut p.n_isolines, 1..=60));
                        ui.end_row();
                        ui.label("score sigma");
                        ui.add(egui::Slider::new(&mut p.score_sigma, 0.1..=10.0));
                        ui.end_row();
                        ui.label("candidates");
                        ui.checkbox(&mut p.exclude_ends, "skip the first and last")
                            .on_hover_text("never choose the first or last candidate isoline");
                        ui.end_row();
                        ui.label("end fraction");
                        ui.add(egui::Slider::new(&mut p.end_fraction, 0.0..=0.4))
                            .on_hover_text("also constrain this fraction of each stroke's path near its ends");
                        ui.end_row();
                        ui.label("boundary");
                        ui.checkbox(&mut p.optimize_boundary, "optimize boundary")
                            .on_hover_text("density enhancement, then the minimum-cut boundary (METHOD.md 8.1-8.2)");
                        ui.end_row();
                        ui.label("levels");
                        ui.add_enabled(p.optimize_boundary, egui::Slider::new(&mut p.boundary_levels, 0..=4))
                            .on_hover_text("levels of 1-to-4 refinement of the band around the cut");
                        ui.end_row();
                    });
                    if self.state.params != before {
                        self.state.params_changed();
                    }
                });

            egui::CollapsingHeader::new("Cut").default_open(true).show(ui, |ui| {
                ui.horizontal_wrapped(|ui| {
                    let has = self.state.proposal().is_some() && !self.state.is_solving();
                    if ui.add_enabled(has, egui::Button::new("Accept (Enter)")).clicked() {
                        self.state.accept();
                    }
                    if ui.add_enabled(has, egui::Button::new("Discard (Esc)")).clicked() {
                        self.state.discard();
                    }
                    if ui
                        .add_enabled(self.state.can_undo(), egui::Button::new("Undo"))
                        .clicked()
                    {
                        self.state.undo();
                    }
                    if ui
                        .add_enabled(self.state.can_redo(), egui::Button::new("Redo"))
                        .clicked()
                    {
                        self.state.redo();
                    }
                });
                self.candidates_ui(ui);
            });

            egui::CollapsingHeader::new("Parts")
                .default_open(true)
                .show(ui, |ui| self.parts_ui(ui));
        });
    }

    fn candidates_ui(&mut self, ui: &mut egui::Ui) {
        let Some(p) = self.state.proposal() else {
            ui.label(RichText::new("No proposed cut: draw a stroke.").weak());
            return;
        };
        let s = &p.seg;
        let (chosen, row) = (s.chosen, p.row);
        let mut clicked = None;
        ui.label(format!(
            "Candidates ({} isolines cross the strokes); * = chosen:",
            s.values.len()
        ));
        // The table scrolls inside the panel (up to 15 rows shown) instead of growing it.
        egui::ScrollArea::vertical()
            .id_salt("candidates scroll")
            .max_height(CANDIDATES_MAX_HEIGHT)
            .auto_shrink([false, true])
            .show(ui, |ui| {
        egui::Grid::new("candidates")
            .striped(true)
            .num_columns(6)
            .show(ui, |ui| {
                for h in ["line", "value", "radius", "centre-ness", "concavity", "score"] {
                    ui.label(RichText::new(h).strong());
                }
                ui.end_row();
                for i in 0..s.values.len() {
                    let text = format!("{}{}", if i == chosen { "*" } else { " " }, i + 1);
                    let mut t = RichText::new(text).monospace();
                    if i == chosen {
                        t = t.strong().color(Color32::from_rgb(255, 120, 110));
                    }
                    if ui
                        .selectable_label(i == row, t)
                        .on_hover_text("preview this isoline as the cut")
                        .clicked()
                    {
                        clicked = Some(i);
                    }
                    for v in [s.values[i], s.radii[i], s.centreness[i], s.concavity[i], s.score[i]] {
                        ui.label(RichText::new(format!("{v:.4}")).monospace());
                    }
                    ui.end_row();
                }
            });
            });
        if let Some(i) = clicked {
            self.state.select_row(i);
        }
    }

    fn parts_ui(&mut self, ui: &mut egui::Ui) {
        let counts = self.state.part_face_counts();
        let mut vis_change = None;
        let mut rename_done = None;
        egui::Grid::new("parts").striped(true).num_columns(4).show(ui, |ui| {
            for h in ["", "name", "faces", "visible"] {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (l, count) in counts.iter().enumerate() {
                let c = crate::palette::part_color_u8(l);
                let (r, _) = ui.allocate_exact_size(egui::vec2(14.0, 14.0), Sense::hover());
                ui.painter().rect_filled(r, 3.0, Color32::from_rgb(c[0], c[1], c[2]));
                let name = self.state.parts.get(l).map_or(String::new(), |p| p.name.clone());
                match &mut self.rename {
                    Some((rl, text)) if *rl == l => {
                        let resp = ui.text_edit_singleline(text);
                        if resp.lost_focus() {
                            rename_done = Some((l, text.clone()));
                        } else {
                            resp.request_focus();
                        }
                    }
                    _ => {
                        if ui
                            .selectable_label(false, &name)
                            .on_hover_text("click to rename")
                            .clicked()
                        {
                            self.rename = Some((l, name.clone()));
                        }
                    }
                }
                ui.label(count.to_string());
                let mut vis = self.state.part_visible(l);
                if ui.checkbox(&mut vis, "").changed() {
                    vis_change = Some((l, vis));
                }
                ui.end_row();
            }
        });
        if let Some((l, v)) = vis_change {
            self.state.set_part_visible(l, v);
        }
        if let Some((l, name)) = rename_done {
            if let Some(p) = self.state.parts.get_mut(l) {
                if !name.trim().is_empty() {
                    p.name = name.trim().to_string();
                }
            }
            self.rename = None;
        }
    }

    fn help_ui(&mut self, ctx: &egui::Context) {
        if ctx.input_mut(|i| i.consume_key(Modifiers::NONE, Key::F1)) {
            self.show_help = !self.show_help;
        }
        let mut open = self.show_help;
        egui::Window::new("Keys and mouse")
            .open(&mut open)
            .resizable(false)
            .show(ctx, |ui| {
                egui::Grid::new("help").num_columns(2).striped(true).show(ui, |ui| {
                    for (k, v) in BINDINGS {
                        ui.label(RichText::new(*k).strong());
                        ui.label(*v);
                        ui.end_row();
                    }
                });
            });
        self.show_help = open;
    }
}

/// The demo stroke on the sample: from the front of the head to the front of the belly.
pub fn demo_stroke(state: &mut ViewerState) {
    let Some(d) = &state.data else { return };
    let m = d.mesh.clone();
    let a = nearest_vertex(&m, [0.0, 1.62, 0.7]);
    let b = nearest_vertex(&m, [0.0, 0.2, 0.75]);
    let path = harmseg::stroke_path(&m, &[a, b]).unwrap_or_else(|_| vec![a, b]);
    state.add_stroke_vertices(&path, false);
}

/// The vertex closest to a point.
pub fn nearest_vertex(m: &harmseg::Mesh, p: [f64; 3]) -> usize {
    let d2 = |v: &[f64; 3]| (v[0] - p[0]).powi(2) + (v[1] - p[1]).powi(2) + (v[2] - p[2]).powi(2);
    (0..m.n_vertices())
        .min_by(|&a, &b| d2(&m.vertices()[a]).total_cmp(&d2(&m.vertices()[b])))
        .unwrap_or(0)
}

/// Writes an egui screenshot as PNG (atomically).
pub fn save_png(img: &egui::ColorImage, path: &Path) -> Result<(), String> {
    let [w, h] = img.size;
    let mut rgba = Vec::with_capacity(w * h * 4);
    for c in &img.pixels {
        let [r, g, b, a] = c.to_srgba_unmultiplied();
        rgba.extend_from_slice(&[r, g, b, a]);
    }
    let buf = image::RgbaImage::from_raw(w as u32, h as u32, rgba).ok_or("bad screenshot size")?;
    let mut bytes = Vec::new();
    buf.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    harmseg::io::write_atomic(path, |w| w.write_all(&bytes)).map_err(|e| e.to_string())
}

impl eframe::App for ViewerApp {
    // Runs every frame, also while the window is minimized (when `ui` does not).
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.write_session_on_close(ctx);
    }

    // A close that never went through a close request (none seen): write the session anyway.
    fn on_exit(&mut self) {
        if let (Some(out), false, true) =
            (self.start.session_out.clone(), self.session_out_tried, self.state.data.is_some())
        {
            if let Err(e) = self.state.save_session(&out) {
                eprintln!("harmseg-viewer: could not write the session to {}: {e}", out.display());
                std::process::exit(2);
            }
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let frame_start = Instant::now();
        self.state.poll();
        let t_poll = frame_start.elapsed();
        while let Ok((kind, path)) = self.dialog_rx.try_recv() {
            self.dialog_open = false;
            match path {
                Some(p) => self.run_file_action(&ctx, kind, p),
                None => {
                    self.state.status =
                        "no file chosen (if no dialog appeared, type a path in the panel's Path field)".into()
                }
            }
        }
        // Drag and drop.
        let dropped: Vec<PathBuf> = ctx.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
        if let Some(p) = dropped.into_iter().next() {
            self.request_open(Some(p));
        }
        self.handle_screenshot_events(&ctx);
        self.handle_keys(&ctx);
        self.handle_close(&ctx);
        self.handle_pending_open(&ctx);
        self.help_ui(&ctx);

        let title = format!(
            "harmseg viewer: {}{}",
            self.state.data.as_ref().map_or("loading", |d| d.name.as_str()),
            if self.state.dirty { " *" } else { "" }
        );
        if title != self.last_title {
            self.last_title = title.clone();
            ctx.send_viewport_cmd(ViewportCommand::Title(title));
        }

        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(format!("{} parts", self.state.n_parts()));
                ui.separator();
                if self.state.busy() {
                    ui.spinner();
                }
                ui.label(&self.state.status);
                if let Some(l) = self.state.last_latency() {
                    ui.separator();
                    ui.label(format!("last: {}", l.text())).on_hover_text(
                        "the viewer's own timing, from the stroke's release to the frame that shows the proposal",
                    );
                }
                if let (true, Some(f)) = (self.state.busy(), self.frames.recent_fps()) {
                    ui.separator();
                    ui.label(format!("{f:.0} fps"));
                }
                if let Some(g) = &self.gpu {
                    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                        ui.label(RichText::new(&g.adapter_info).weak().small());
                    });
                }
            });
        });
        let t_panel = Instant::now();
        egui::Panel::right("panel")
            .default_size(360.0)
            .show(ui, |ui| self.panel_ui(ui));
        let t_panel = t_panel.elapsed();
        egui::CentralPanel::no_frame().show(ui, |ui| self.view_ui(ui));
        self.state.frame_shown();
        if self.frame_log && frame_start.elapsed() > Duration::from_millis(100) {
            eprintln!(
                "harmseg-viewer frame: {:.1} ms in the app (poll {:.1}, panel {:.1}, 3D view {:.1}); {:.1} ms since the last frame's end",
                frame_start.elapsed().as_secs_f64() * 1e3,
                t_poll.as_secs_f64() * 1e3,
                t_panel.as_secs_f64() * 1e3,
                self.view_time.as_secs_f64() * 1e3,
                self.frames.last.map_or(0.0, |l| (frame_start - l).as_secs_f64() * 1e3),
            );
        }
        self.frames.frame(
            self.state.is_solving() || self.state.is_preparing(),
            frame_start.elapsed(),
            std::mem::take(&mut self.view_time),
        );
        self.run_script(&ctx);
    }
}
