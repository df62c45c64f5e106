//! The side panel: file, view, parameters, the cut with the candidates' table, the parts;
//! the help window.

use super::*;
use harmseg::{Boundary, Formulation, WeightKind};

impl ViewerApp {
    pub(super) fn panel_ui(&mut self, ui: &mut egui::Ui) {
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
                // What the repair on load changed (harmseg::mesh::repair), one line per repair.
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
                    let mem = &mut self.param_memory;
                    let p = &mut self.state.params;
                    ui.horizontal(|ui| {
                        ui.label("preset");
                        let (measured, paper) = (CutParams::default(), CutParams::paper());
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
                    // The widgets edit the library's Params and Boundary in place; the values of
                    // a variant that is not selected (sigma, W, levels) are remembered here.
                    mem.remember(p);
                    let (lp, boundary) = (&mut p.params, &mut p.boundary);
                    egui::Grid::new("params").num_columns(2).show(ui, |ui| {
                        ui.label("weights");
                        let concavity = WeightKind::Concavity { sigma: mem.sigma };
                        egui::ComboBox::from_id_salt("kind")
                            .selected_text(lp.kind.name())
                            .show_ui(ui, |ui| {
                                let is_concavity = matches!(lp.kind, WeightKind::Concavity { .. });
                                if ui.selectable_label(is_concavity, "concavity").clicked() && !is_concavity {
                                    lp.kind = concavity;
                                }
                                ui.selectable_value(&mut lp.kind, WeightKind::Cotangent, "cotangent");
                                ui.selectable_value(&mut lp.kind, WeightKind::Uniform, "uniform");
                            });
                        ui.end_row();
                        ui.label("sigma");
                        let mut sigma = mem.sigma;
                        let sigma_slider = match &mut lp.kind {
                            WeightKind::Concavity { sigma } => ui.add(egui::Slider::new(sigma, 0.0..=1.0)),
                            _ => ui.add_enabled(false, egui::Slider::new(&mut sigma, 0.0..=1.0)),
                        };
                        sigma_slider.on_hover_text("mix of the normal and curvature terms of the concavity weights");
                        ui.end_row();
                        ui.label("formulation");
                        let least_squares = Formulation::LeastSquares { weight: mem.weight };
                        egui::ComboBox::from_id_salt("formulation")
                            .selected_text(match lp.formulation {
                                Formulation::LeastSquares { .. } => "least squares",
                                Formulation::Dirichlet => "dirichlet",
                            })
                            .show_ui(ui, |ui| {
                                let is_ls = matches!(lp.formulation, Formulation::LeastSquares { .. });
                                if ui.selectable_label(is_ls, "least squares").clicked() && !is_ls {
                                    lp.formulation = least_squares;
                                }
                                ui.selectable_value(&mut lp.formulation, Formulation::Dirichlet, "dirichlet");
                            });
                        ui.end_row();
                        ui.label("W");
                        let mut weight = mem.weight;
                        let w = match &mut lp.formulation {
                            Formulation::LeastSquares { weight } => {
                                ui.add(egui::DragValue::new(weight).range(1e-3..=1e9).speed(10.0))
                            }
                            _ => ui.add_enabled(false, egui::DragValue::new(&mut weight).range(1e-3..=1e9)),
                        };
                        w.on_hover_text("weight of the stroke constraints");
                        ui.end_row();
                        ui.label("isolines");
                        ui.add(egui::Slider::new(&mut lp.n_isolines, 1..=60));
                        ui.end_row();
                        ui.label("score sigma");
                        ui.add(egui::Slider::new(&mut lp.score_sigma, 0.1..=10.0));
                        ui.end_row();
                        ui.label("candidates");
                        ui.checkbox(&mut lp.exclude_ends, "skip the first and last")
                            .on_hover_text("never choose the first or last candidate isoline");
                        ui.end_row();
                        ui.label("end fraction");
                        ui.add(egui::Slider::new(&mut lp.end_fraction, 0.0..=0.4))
                            .on_hover_text("also constrain this fraction of each stroke's path near its ends");
                        ui.end_row();
                        ui.label("boundary");
                        let optimize = Boundary::Optimize { levels: mem.levels, eta: mem.eta, lambda: mem.lambda };
                        let snap = Boundary::Snap(mem.snap);
                        egui::ComboBox::from_id_salt("boundary")
                            .selected_text(match boundary {
                                Boundary::AsCut => "as cut",
                                Boundary::Optimize { .. } => "optimize",
                                Boundary::Exact => "exact split",
                                Boundary::Snap(_) => "snap",
                            })
                            .show_ui(ui, |ui| {
                                ui.selectable_value(boundary, Boundary::AsCut, "as cut")
                                    .on_hover_text("the isoline's cut as it is (METHOD.md 7)");
                                let is_opt = matches!(boundary, Boundary::Optimize { .. });
                                if ui
                                    .selectable_label(is_opt, "optimize")
                                    .on_hover_text("density enhancement, then the minimum-cut boundary (METHOD.md 8.1-8.2)")
                                    .clicked()
                                    && !is_opt
                                {
                                    *boundary = optimize;
                                }
                                ui.selectable_value(boundary, Boundary::Exact, "exact split")
                                    .on_hover_text("split the triangles along the isoline (METHOD.md 8.3)");
                                let is_snap = matches!(boundary, Boundary::Snap(_));
                                if ui
                                    .selectable_label(is_snap, "snap")
                                    .on_hover_text(
                                        "the snapping minimum cut (beyond the paper): the boundary may leave the isoline \
                                         for a nearby crease; a cut with side marks always takes it",
                                    )
                                    .clicked()
                                    && !is_snap
                                {
                                    *boundary = snap;
                                }
                            });
                        ui.end_row();
                        ui.label("levels");
                        let mut levels = mem.levels;
                        let l = match boundary {
                            Boundary::Optimize { levels, .. } => ui.add(egui::Slider::new(levels, 0..=4)),
                            _ => ui.add_enabled(false, egui::Slider::new(&mut levels, 0..=4)),
                        };
                        l.on_hover_text("levels of 1-to-4 refinement of the band around the cut");
                        ui.end_row();
                        ui.label("snap lambda");
                        let mut snap_lambda = mem.snap.lambda;
                        let l = match boundary {
                            Boundary::Snap(sp) => ui.add(egui::Slider::new(&mut sp.lambda, 0.0..=4.0)),
                            _ => ui.add_enabled(false, egui::Slider::new(&mut snap_lambda, 0.0..=4.0)),
                        };
                        l.on_hover_text("the snapping cut's weight of the creases against the field (snap)");
                        ui.end_row();
                    });
                    mem.remember(p);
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
                self.tool_ui(ui);
                self.candidates_ui(ui);
            });

            egui::CollapsingHeader::new("Parts")
                .default_open(true)
                .show(ui, |ui| self.parts_ui(ui));
        });
    }

    /// The paint modes: strokes, inside marks, outside marks (keys 1, 2, 3), and the proposed
    /// cut's marks.
    pub(super) fn tool_ui(&mut self, ui: &mut egui::Ui) {
        let mut tool = self.state.tool;
        ui.horizontal_wrapped(|ui| {
            ui.label("draw:");
            ui.selectable_value(&mut tool, Tool::Stroke, "stroke (1)")
                .on_hover_text("left-drag across a boundary: a cut (Shift: add to the proposed cut)");
            for (side, label, hint, c) in [
                (Side::Inside, "inside mark (2)", "click or drag: these faces go to the new part", palette::INSIDE_MARK),
                (Side::Outside, "outside mark (3)", "click or drag: these faces stay out of the new part", palette::OUTSIDE_MARK),
            ] {
                let c = Color32::from_rgb((c[0] * 255.0) as u8, (c[1] * 255.0) as u8, (c[2] * 255.0) as u8);
                ui.selectable_value(&mut tool, Tool::Mark(side), RichText::new(label).color(c))
                    .on_hover_text(format!("{hint} (the proposed cut is computed again at once)"));
            }
        });
        if tool != self.state.tool {
            self.set_tool(tool);
        }
        let m = self.state.pending_marks();
        if !m.is_empty() {
            ui.label(format!("marks: {} inside, {} outside (Ctrl+Z undoes the last)", m.inside.len(), m.outside.len()));
        }
    }

    pub(super) fn candidates_ui(&mut self, ui: &mut egui::Ui) {
        let Some(p) = self.state.proposal() else {
            ui.label(RichText::new("No proposed cut: draw a stroke.").weak());
            return;
        };
        let s = &p.seg;
        let (chosen, row) = (s.chosen, p.row);
        let mut clicked = None;
        if s.preview {
            ui.label(
                RichText::new("PREVIEW (coarse proxy): the exact cut follows")
                    .strong()
                    .color(egui::Color32::from_rgb(230, 170, 40)),
            )
            .on_hover_text("solved on a coarse copy of the part; Enter waits for the exact cut and accepts that");
        }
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

    pub(super) fn parts_ui(&mut self, ui: &mut egui::Ui) {
        let counts = self.state.part_face_counts();
        let mut vis_change = None;
        let mut rename_done = None;
        egui::Grid::new("parts").striped(true).num_columns(4).show(ui, |ui| {
            for h in ["", "name", "faces", "visible"] {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (l, count) in counts.iter().enumerate() {
                let c = self.state.part_color_u8(l);
                let (r, _) = ui.allocate_exact_size(egui::vec2(14.0, 14.0), Sense::hover());
                ui.painter().rect_filled(r, 3.0, Color32::from_rgb(c[0], c[1], c[2]));
                let name = self.state.part_name(l);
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
            self.state.rename_part(l, &name);
            self.rename = None;
        }
    }

    pub(super) fn help_ui(&mut self, ctx: &egui::Context) {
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
