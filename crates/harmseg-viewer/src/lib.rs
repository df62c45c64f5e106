//! harmseg-viewer: the native egui/wgpu app where users draw strokes and cut meshes.
//!
//! * [`state`]: the viewer's state and logic (mesh, strokes, proposals, undo, worker jobs,
//!   sessions, exports), testable without a GPU; it owns the document and never waits;
//! * [`worker`]: the background thread that owns the Segmenter: prepares parts ahead, proposes
//!   and re-scores cuts, with job ids and cancel flags (a cancelled job never publishes);
//! * [`render`]: wgpu renders the 3D view into the app's own textures, shown as an egui image;
//! * [`app`]: the eframe app (panel, keys and mouse, dialogs, quitting);
//! * [`bvh`]: CPU picking; [`camera`]: the orbit camera; [`sample`]: the generated teddy.

pub mod app;
pub mod bvh;
pub mod camera;
pub mod palette;
pub mod render;
pub mod sample;
pub mod session;
pub mod state;
pub mod worker;

pub use app::{StartOptions, ViewerApp};
pub use state::ViewerState;

use eframe::egui;

/// The native options the binary uses (wgpu renderer, window size, drag and drop).
pub fn native_options() -> eframe::NativeOptions {
    eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("harmseg viewer")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([480.0, 320.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    }
}

/// Runs the viewer window until it is closed.
pub fn run(start: StartOptions) -> eframe::Result {
    eframe::run_native("harmseg viewer", native_options(), Box::new(move |cc| Ok(Box::new(ViewerApp::new(cc, start)))))
}
