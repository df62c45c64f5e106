//! The egui app, one module per job: `panels` (the side panel, the candidates' table, parts,
//! help), `input` (keys, mouse and the 3D view), `dialogs` (files, unsaved work, quitting,
//! screenshots), `script` (the scripted runs); this module holds the app and its frame.

mod demo;
mod dialogs;
mod input;
mod panels;
mod param_memory;
mod png;
mod script;

pub use demo::demo_stroke;
use param_memory::ParamMemory;
pub use png::save_png;

use crate::render::{GpuView, ViewOptions};
use crate::palette;
use crate::state::{CutParams, Side, Tool, ViewerState};
use eframe::egui::{self, Color32, Key, Modifiers, PointerButton, Pos2, Rect, RichText, Sense, ViewportCommand};
use glam::Vec3;
use std::path::PathBuf;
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
    /// Side marks of the scripted stroke's cut (`--inside`, `--outside`: file vertex ids, one
    /// list per mark), added once its proposal is shown, as a user paints them.
    pub inside: Vec<Vec<usize>>,
    pub outside: Vec<Vec<usize>>,
    pub repeat: usize,
    /// Draw the first scripted stroke as soon as the mesh is shown, while it is being prepared.
    pub cold: bool,
    /// With `stroke`: accept the (last) scripted stroke's proposal once it is shown, as Enter
    /// does, then finish the script.
    pub accept: bool,
    /// When the window closes (by the user or a script), write the session here (atomically,
    /// also with no cuts) instead of asking to save; a failed write asks (or, scripted, exits 2).
    pub session_out: Option<PathBuf>,
    /// Parts of at least this many vertices preview on a coarse proxy first (`None`: the
    /// library's default, [`harmseg::field::proxy::PREVIEW_FROM`]).
    pub preview_from: Option<usize>,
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
    /// Every frame of the run, busy or idle: count, summed and longest interval, and the
    /// longest app work in any frame (the `fps-json` line).
    pub frames: usize,
    pub time: Duration,
    pub slowest_any: Duration,
    pub app_slowest_any: Duration,
    /// The longest app work in any frame (or pass of one) since [`FrameStats::take_worst`]:
    /// outside the 3D view's render call (the worker's messages, input, panels), in the UI
    /// thread's CPU time (a frame the scheduler held back while the worker and the driver used
    /// both cores does not count); and the render call's wall time less the draw's submission
    /// (the uploads; the driver may block a submission while it rasterizes). Tests bound them
    /// frame by frame.
    worst: [Duration; 2],
}

impl FrameStats {
    fn frame(&mut self, busy: bool, app_time: Duration, view_time: Duration, submit_time: Duration, cpu_outside_view: Duration) {
        let now = Instant::now();
        self.app_slowest_any = self.app_slowest_any.max(app_time);
        let split = [cpu_outside_view, view_time.saturating_sub(submit_time)];
        for (w, d) in self.worst.iter_mut().zip(split) {
            *w = (*w).max(d);
        }
        if let Some(prev) = self.last {
            self.frames += 1;
            self.time += now - prev;
            self.slowest_any = self.slowest_any.max(now - prev);
        }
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

    /// The whole run as one JSON object: `{"frames": N, "fps": F, "slowest_frame_ms": S,
    /// "slowest_app_ms": A}`, A the largest app work in any frame (busy or idle).
    pub fn json(&self) -> String {
        let fps = if self.frames > 0 { self.frames as f64 / self.time.as_secs_f64().max(1e-9) } else { 0.0 };
        format!(
            "{{\"frames\": {}, \"fps\": {:.2}, \"slowest_frame_ms\": {:.3}, \"slowest_app_ms\": {:.3}}}",
            self.frames,
            fps,
            self.slowest_any.as_secs_f64() * 1e3,
            self.app_slowest_any.as_secs_f64() * 1e3
        )
    }

    /// The longest app work since the last call, outside the 3D view and in it besides the
    /// submission (see the field), and starts over.
    pub fn take_worst(&mut self) -> [Duration; 2] {
        std::mem::take(&mut self.worst)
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

/// The calling thread's CPU time (Linux; elsewhere the wall time since the first call).
pub fn thread_cpu_time() -> Duration {
    #[cfg(target_os = "linux")]
    {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: the system call writes only the one struct it is given.
        if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0 {
            return Duration::new(ts.tv_sec.max(0) as u64, ts.tv_nsec.clamp(0, 999_999_999) as u32);
        }
    }
    static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    START.get_or_init(Instant::now).elapsed()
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
    (
        "2 / 3",
        "paint inside (green) / outside (orange) marks of the proposed cut: click a vertex or drag a path; the cut is proposed again at once",
    ),
    ("1 (or 2 / 3 again)", "back to strokes"),
    ("Left-drag off the surface, right-drag", "orbit"),
    ("Middle-drag, Shift + right-drag", "pan"),
    ("Wheel", "zoom"),
    ("Double-click", "centre the view on the point"),
    ("Enter / Esc", "accept / discard the proposed cut"),
    ("Ctrl+Z / Ctrl+Shift+Z (Ctrl+Y)", "undo / redo strokes, marks and cuts"),
    ("F / R", "fit to view / reset the view"),
    ("W / C / I", "wireframe / field colormap / candidate isolines"),
    ("Ctrl+O / Ctrl+S", "open / save the session"),
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Drag {
    None,
    Stroke { add: bool },
    /// Painting a side mark (a paint mode).
    Mark,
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
    /// Waiting for the proposal of scripted stroke `i` with its side marks.
    Marks(usize),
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
    /// This frame's time in the 3D view's render call, wall and the UI thread's CPU.
    view_time: Duration,
    view_cpu: Duration,
    /// The scripted stroke's path (computed once).
    script_path: Option<Vec<usize>>,
    /// The measured latencies the script has printed.
    script_seen: usize,
    /// `HARMSEG_VIEWER_FRAME_LOG=1`: print every frame whose app part takes over 100 ms.
    frame_log: bool,
    /// `--session-out`: whether a write was tried, and the error of a failed one.
    session_out_tried: bool,
    /// A close waits for the worker to publish the document (the session must have it).
    close_when_settled: bool,
    session_out_error: Option<String>,
    /// The panel's memory of sigma, W and the boundary levels.
    param_memory: ParamMemory,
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
        state.preview_from = start.preview_from;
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
            view_cpu: Duration::ZERO,
            script_path: None,
            script_seen: 0,
            frame_log: std::env::var_os("HARMSEG_VIEWER_FRAME_LOG").is_some_and(|v| v == "1"),
            session_out_tried: false,
            close_when_settled: false,
            session_out_error: None,
            param_memory: Default::default(),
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
}

impl eframe::App for ViewerApp {
    // Runs every frame, also while the window is minimized (when `ui` does not).
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.write_session_on_close(ctx);
        if self.close_when_settled && !self.state.document_pending() {
            self.close_when_settled = false;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    // A close that never went through a close request (none seen): write the session anyway.
    fn on_exit(&mut self) {
        if let (Some(out), false, true) =
            (self.start.session_out.clone(), self.session_out_tried, self.state.data.is_some())
        {
            // The window is gone: waiting for the worker's last change blocks nothing now.
            self.state.settle_document(Duration::from_secs(60));
            if let Err(e) = self.state.save_session(&out).and_then(|_| match self.state.document_pending() {
                true => Err("the worker did not apply the last change in time".into()),
                false => Ok(()),
            }) {
                eprintln!("harmseg-viewer: could not write the session to {}: {e}", out.display());
                std::process::exit(2);
            }
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let frame_start = Instant::now();
        let cpu_start = thread_cpu_time();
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
            if let Some(g) = &self.gpu {
                let [l, f, lines, draw] = g.timing.map(|d| d.as_secs_f64() * 1e3);
                eprintln!("harmseg-viewer frame: of the 3D view: labels {l:.1} ms, field {f:.1}, lines {lines:.1}, draw and submit {draw:.1}");
            }
        }
        let cpu_outside_view = (thread_cpu_time() - cpu_start).saturating_sub(std::mem::take(&mut self.view_cpu));
        let view_time = std::mem::take(&mut self.view_time);
        let submit_time = match &self.gpu {
            Some(g) if !view_time.is_zero() => g.timing[3],
            _ => Duration::ZERO,
        };
        self.frames.frame(
            self.state.is_solving() || self.state.is_preparing(),
            frame_start.elapsed(),
            view_time,
            submit_time,
            cpu_outside_view,
        );
        self.run_script(&ctx);
    }
}
