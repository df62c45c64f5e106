//! Keys and mouse: the shortcuts, and the 3D view (strokes, side marks, orbit, pan, zoom,
//! picking).

use super::*;

impl ViewerApp {
    pub(super) fn handle_keys(&mut self, ctx: &egui::Context) {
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
        // The paint modes: 2 and 3 toggle inside and outside marks, 1 goes back to strokes.
        if pressed(Key::Num1) {
            self.set_tool(Tool::Stroke);
        }
        for (key, side) in [(Key::Num2, Side::Inside), (Key::Num3, Side::Outside)] {
            if pressed(key) {
                let t = if self.state.tool == Tool::Mark(side) { Tool::Stroke } else { Tool::Mark(side) };
                self.set_tool(t);
            }
        }
    }

    /// Switches what a left-drag or click on the surface does, with a status message.
    pub(super) fn set_tool(&mut self, tool: Tool) {
        if self.state.tool == tool {
            return;
        }
        self.state.tool = tool;
        self.state.status = match tool {
            Tool::Stroke => "stroke mode: left-drag across a boundary to cut".into(),
            Tool::Mark(side) => format!(
                "{} marks ({}): click a vertex or drag a path on the surface to put it {} the proposed cut's new part; 1 goes back to strokes",
                side.name(),
                if side == Side::Inside { "green" } else { "orange" },
                if side == Side::Inside { "in" } else { "out of" }
            ),
        };
    }

    pub(super) fn view_ui(&mut self, ui: &mut egui::Ui) {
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
                    Some(hit) if self.state.data.is_some() && !self.state.is_loading() => match self.state.tool {
                        Tool::Stroke => {
                            self.state.begin_stroke(&hit);
                            Drag::Stroke { add: mods.shift }
                        }
                        Tool::Mark(side) => {
                            self.state.begin_mark(side, &hit);
                            Drag::Mark
                        }
                    },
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
                Drag::Stroke { .. } | Drag::Mark => {
                    if let (Some(prev), Some(cur)) = (self.last_pointer, latest) {
                        // Sample the segment every few pixels so fast strokes stay on the surface
                        // (and a painted mark takes the vertices along the whole drag).
                        let n = ((cur - prev).length() / 4.0).ceil().max(1.0) as usize;
                        for k in 1..=n {
                            let p = prev + (cur - prev) * (k as f32 / n as f32);
                            if let Some(hit) = self.ray_at(p).and_then(|r| self.state.pick(&r)) {
                                if self.drag == Drag::Mark {
                                    self.state.extend_mark(&hit);
                                } else {
                                    self.state.extend_stroke(&hit);
                                }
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
            match self.drag {
                Drag::Stroke { add } => self.state.end_stroke(add),
                Drag::Mark => {
                    self.state.end_mark();
                }
                _ => {}
            }
            self.drag = Drag::None;
            self.last_pointer = None;
        }
        // A click in a paint mode marks the vertex under the pointer (a double click's second
        // click centres the view instead).
        if let Tool::Mark(side) = self.state.tool {
            if resp.clicked_by(PointerButton::Primary) && !resp.double_clicked() && !mods.alt && !self.state.is_loading() {
                let at = resp.interact_pointer_pos().or(latest);
                if let Some(hit) = at.and_then(|p| self.ray_at(p)).and_then(|r| self.state.pick(&r)) {
                    self.state.begin_mark(side, &hit);
                    self.state.end_mark();
                }
            }
            if resp.hovered() {
                ctx.set_cursor_icon(egui::CursorIcon::Crosshair);
            }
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
        let cpu_view = super::thread_cpu_time();
        let tex = match &mut self.gpu {
            Some(g) if size[0] > 0 && size[1] > 0 => g.render(&self.state, &self.view, size, ppp),
            _ => None,
        };
        self.view_time = t_view.elapsed();
        self.view_cpu = super::thread_cpu_time().saturating_sub(cpu_view);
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
        if let Tool::Mark(side) = self.state.tool {
            let c = if side == Side::Inside { palette::INSIDE_MARK } else { palette::OUTSIDE_MARK };
            let c = Color32::from_rgb((c[0] * 255.0) as u8, (c[1] * 255.0) as u8, (c[2] * 255.0) as u8);
            painter.text(
                rect.left_bottom() + egui::vec2(12.0, -14.0),
                egui::Align2::LEFT_BOTTOM,
                format!("painting {} marks ({}; 1: strokes)", side.name(), if side == Side::Inside { "2" } else { "3" }),
                egui::FontId::proportional(14.0),
                c,
            );
        } else if self.state.data.is_some()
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
}
