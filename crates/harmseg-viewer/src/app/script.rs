//! The scripted runs: `--screenshot` (with `--demo-cut`), the latency run of `--stroke`
//! (with `--inside` / `--outside` marks and `--accept`), and the demo stroke.

use super::*;
use crate::state::{dedup_mark, Marks};

impl ViewerApp {
    /// The scripted run of `--screenshot` (and `--demo-cut`), and the latency run of `--stroke`.
    pub(super) fn run_script(&mut self, ctx: &egui::Context) {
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
            Script::Stroke(i) | Script::Marks(i) => {
                let marks = matches!(self.script, Script::Marks(_));
                // A preview is printed once shown; its exact proposal ends the step.
                while let Some(l) = self.state.latencies.get(self.script_seen).copied().filter(|l| l.preview) {
                    self.script_seen += 1;
                    let what = if marks { "preview of the marks of stroke" } else { "preview of stroke" };
                    println!("harmseg-viewer latency: {what} {}: {}", i + 1, l.text());
                    println!("harmseg-viewer latency-json: {}", l.json());
                }
                if self.state.is_solving() {
                    return;
                }
                if marks && self.state.pending_marks() != &self.script_marks() {
                    // The library refused a mark: the previous cut stays, without it.
                    eprintln!("harmseg-viewer: the marks of scripted stroke {}: {}", i + 1, self.state.status);
                    std::process::exit(2);
                }
                let Some(l) = self.state.latencies.get(self.script_seen).copied() else {
                    if self.state.error.is_some() || self.state.proposal().is_none() {
                        eprintln!(
                            "harmseg-viewer: scripted stroke {}{} gave no cut: {}",
                            i + 1,
                            if marks { " with its marks" } else { "" },
                            self.state.error.as_deref().unwrap_or("")
                        );
                        std::process::exit(2);
                    }
                    // The proposal is in; its latency is recorded once the frame is shown.
                    return;
                };
                self.script_seen += 1;
                if marks {
                    println!("harmseg-viewer latency: marks of stroke {}: {}", i + 1, l.text());
                } else {
                    println!("harmseg-viewer latency: stroke {}: {}", i + 1, l.text());
                }
                println!("harmseg-viewer latency-json: {}", l.json());
                let has_marks = !self.start.inside.is_empty() || !self.start.outside.is_empty();
                if !marks && has_marks {
                    if !self.scripted_marks() {
                        std::process::exit(2);
                    }
                    self.script = Script::Marks(i);
                } else if i + 1 < self.start.repeat.max(1) {
                    let (a, b) = self.start.stroke.unwrap_or_default();
                    if !self.scripted_stroke(a, b) {
                        std::process::exit(2);
                    }
                    self.script = Script::Stroke(i + 1);
                } else {
                    println!("harmseg-viewer fps: {}", self.frames.text());
                    println!("harmseg-viewer fps-json: {}", self.frames.json());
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

    /// The scripted marks in mesh vertex ids (the file's ids mapped; unknown ids are dropped,
    /// [`ViewerApp::scripted_marks`] reports them).
    fn script_marks(&self) -> Marks {
        let Some(m) = self.state.mesh() else { return Marks::default() };
        let map = |lists: &[Vec<usize>]| -> Vec<Vec<usize>> {
            lists
                .iter()
                .map(|l| dedup_mark(&l.iter().filter_map(|&v| m.vertex_from_file(v).ok()).collect::<Vec<_>>()))
                .collect()
        };
        Marks { inside: map(&self.start.inside), outside: map(&self.start.outside) }
    }

    /// Adds the scripted side marks (`--inside`, `--outside`) to the proposed cut, one after
    /// another as a user paints them (each proposes again; the last one's proposal is waited for).
    pub(super) fn scripted_marks(&mut self) -> bool {
        let Some(m) = self.state.mesh().cloned() else { return false };
        for (flag, lists) in [("--inside", &self.start.inside), ("--outside", &self.start.outside)] {
            for l in lists {
                if let Some(&v) = l.iter().find(|&&v| m.vertex_from_file(v).is_err()) {
                    eprintln!("harmseg-viewer: {flag}: vertex {v} is not in the mesh ({} vertices)", m.n_file_vertices());
                    return false;
                }
            }
        }
        let marks = self.script_marks();
        for (side, lists) in [(Side::Inside, &marks.inside), (Side::Outside, &marks.outside)] {
            for mark in lists {
                if !self.state.add_mark(side, mark) {
                    eprintln!("harmseg-viewer: the scripted mark {mark:?} was not added: {}", self.state.status);
                    return false;
                }
            }
        }
        true
    }

    /// Draws the scripted stroke from vertex `a` to `b` (along their shortest path).
    /// `a` and `b` are vertex ids of the mesh file, as in the CLI, Python and sessions.
    pub(super) fn scripted_stroke(&mut self, a: usize, b: usize) -> bool {
        let Some(m) = self.state.mesh().cloned() else { return false };
        let (a, b) = match (m.vertex_from_file(a), m.vertex_from_file(b)) {
            (Ok(a), Ok(b)) => (a, b),
            _ => {
                eprintln!("harmseg-viewer: --stroke {a},{b}: the mesh has {} vertices", m.n_file_vertices());
                return false;
            }
        };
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
}
