//! File dialogs and their actions, asking before unsaved cuts are dropped (open, quit),
//! `--session-out` on close, screenshots.

use super::*;

impl ViewerApp {
    /// Requests a screenshot of the window, saved as PNG to `path`.
    pub fn request_screenshot(&mut self, ctx: &egui::Context, path: PathBuf) {
        self.screenshot_to = Some(path);
        ctx.send_viewport_cmd(ViewportCommand::Screenshot(egui::UserData::default()));
    }

    pub(super) fn file_dialog(&mut self, kind: DialogKind) {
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

    pub(super) fn run_file_action(&mut self, ctx: &egui::Context, kind: DialogKind, path: PathBuf) {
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

    /// `--session-out`: on a close request, write the session there. On failure the close is
    /// cancelled and the quit dialog shows the error (a script exits with 2 instead), unless the
    /// user already chose "Quit without saving".
    pub(super) fn write_session_on_close(&mut self, ctx: &egui::Context) {
        let Some(out) = self.start.session_out.clone() else { return };
        if !ctx.input(|i| i.viewport().close_requested()) {
            return;
        }
        if self.state.document_pending() {
            // The worker is still applying a change: close once it has published it, so the
            // session has it.
            ctx.send_viewport_cmd(ViewportCommand::CancelClose);
            self.close_when_settled = true;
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

    pub(super) fn handle_close(&mut self, ctx: &egui::Context) {
        if self.close_when_settled {
            return; // `logic` closes once the worker has published the document
        }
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

    pub(super) fn open_now(&mut self, target: Option<PathBuf>) {
        match target {
            Some(p) => self.state.open_path(&p),
            None => self.state.open_sample(),
        }
    }

    pub(super) fn handle_pending_open(&mut self, ctx: &egui::Context) {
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

    pub(super) fn handle_screenshot_events(&mut self, ctx: &egui::Context) {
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
}
