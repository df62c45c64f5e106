//! harmseg-viewer: the native egui/wgpu app where users draw strokes and cut meshes.
//!
//! * [`state`]: the viewer's state and logic without a GPU or window, one module per job: the
//!   panel's parameters, the mesh's precomputation, strokes, side marks and proposals, the
//!   document with undo and redo, the jobs as the UI tracks them, loading, exports and sessions
//!   (the library's format, `harmseg::session`); it owns the document and never waits;
//! * [`worker`]: the background thread that owns the Segmenter: prepares parts ahead, proposes
//!   (strokes and side marks, one `harmseg::CutInput`), re-scores and cuts another row (the
//!   library decides every cut and line), with job ids and cancel flags (a cancelled job never
//!   publishes);
//! * [`render`]: wgpu renders the 3D view into the app's own textures, shown as an egui image;
//! * [`app`]: the eframe app (panels, keys and mouse, dialogs, scripted runs);
//! * [`bvh`]: CPU picking; [`camera`]: the orbit camera; [`sample`]: the generated teddy.

pub mod app;
pub mod bvh;
pub mod camera;
pub mod palette;
pub mod render;
pub mod sample;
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

/// The command line's usage text.
pub const USAGE: &str = "usage: harmseg-viewer [MESH | SESSION.json] [--screenshot OUT.png] [--demo-cut]
                      [--stroke A,B [--inside ID[,ID...]] [--outside ID[,ID...]] [--repeat K] [--cold]
                      [--accept]] [--session-out OUT.json] [--preview-from N]

  --screenshot OUT.png    save a PNG of the window once the mesh is shown, then quit
  --demo-cut              first cut the sample's head off (with --screenshot)
  --stroke A,B            latency run: draw a stroke along the shortest path from file vertex A to
                          vertex B once the mesh is shown and prepared, print the latency from its
                          release to the shown proposal and the frame rate while the worker ran,
                          then quit (or take the screenshot)
  --inside ID[,ID...]     a side mark of the cut of the --stroke before it: these file vertex ids (one
                          for a click, several for a painted path) go to the new part; once the
                          stroke's cut is shown the marks are added as a user paints them, the cut
                          is proposed again and that latency printed (repeatable: one mark each)
  --outside ID[,ID...]    the same for a mark whose faces stay out of the new part
  --repeat K              draw that stroke K times (the later ones are later strokes on the part)
  --cold                  draw the first stroke as soon as the mesh is shown, while it is prepared
  --accept                with --stroke: accept the (last) stroke's proposal, as Enter does, then
                          quit (or take the screenshot)
  --preview-from N        parts of at least N vertices show a preview from a coarse proxy before
                          the exact cut (default 100000; 0: every part)
  --session-out OUT.json  when the window closes, write the session to OUT.json (atomically, also
                          with no cuts) instead of asking to save; if that fails the viewer asks
                          (a scripted run exits with status 2)";

/// The `harmseg-viewer` command line: `args` are the arguments without the program name. Prints
/// the usage or an error and returns the process's exit status (0 on success). The scripted runs
/// exit the process themselves on a failure (status 2, 3 or 4).
pub fn main_with_args(args: Vec<String>) -> i32 {
    tune_malloc();
    let start = match parse_args(args) {
        Ok(Some(start)) => start,
        Ok(None) => {
            println!("{USAGE}");
            return 0;
        }
        Err(msg) => {
            eprintln!("{msg}\n{USAGE}");
            return 1;
        }
    };
    match run(start) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("harmseg-viewer: {e}");
            1
        }
    }
}

/// Keeps the proposals' arrays of the mesh's size in glibc's heap (the viewer owns its process).
/// By default glibc maps each allocation over its dynamic threshold afresh and trims the heap's
/// free top past twice that, so every preview at 885k vertices faulted in about 53 MB of new
/// pages: 13k page faults. With allocations up to 32 MiB from the heap, and up to 256 MiB of its
/// free top kept, 30 previews made 5k page faults instead of 400k, in 73-81 against 102-108 ms
/// (median), for 28 MB more at the peak (docs/BENCHMARKS.md, "Later strokes, previews and
/// prepare at 885k, second round"). Only with glibc; elsewhere the allocator is left as it is.
fn tune_malloc() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt sets two of glibc's malloc parameters, under its own lock.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
    }
}

/// Reads the command line (without the program name) into the start options; `None` for
/// `--help`, the error's message for a bad command line.
pub fn parse_args(args: Vec<String>) -> Result<Option<StartOptions>, String> {
    use std::path::PathBuf;
    let mut start = StartOptions::default();
    let mut args = args.into_iter();
    let fail = |msg: &str| Err(msg.to_string());
    while let Some(a) = args.next() {
        match a.as_str() {
            "-h" | "--help" => return Ok(None),
            "--screenshot" => match args.next() {
                Some(p) => start.screenshot = Some(PathBuf::from(p)),
                None => return fail("--screenshot needs a path"),
            },
            "--session-out" => match args.next() {
                Some(p) => start.session_out = Some(PathBuf::from(p)),
                None => return fail("--session-out needs a path"),
            },
            "--demo-cut" => start.demo_cut = true,
            "--cold" => start.cold = true,
            "--accept" => start.accept = true,
            "--stroke" => {
                let ab = args.next().and_then(|s| {
                    let (a, b) = s.split_once(',')?;
                    Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
                });
                match ab {
                    Some(ab) => start.stroke = Some(ab),
                    None => return fail("--stroke needs two vertex ids A,B"),
                }
            }
            "--inside" | "--outside" => {
                if start.stroke.is_none() {
                    return fail(&format!("{a} applies to the cut of the --stroke before it: give --stroke A,B first"));
                }
                let ids: Option<Vec<usize>> =
                    args.next().and_then(|s| s.split(',').map(|x| x.trim().parse().ok()).collect());
                match ids {
                    Some(ids) if !ids.is_empty() => {
                        if a == "--inside" {
                            start.inside.push(ids)
                        } else {
                            start.outside.push(ids)
                        }
                    }
                    _ => return fail(&format!("{a} needs vertex ids ID[,ID...]")),
                }
            }
            "--preview-from" => match args.next().and_then(|s| s.parse().ok()) {
                Some(n) => start.preview_from = Some(n),
                None => return fail("--preview-from needs a vertex count"),
            },
            "--repeat" => match args.next().and_then(|s| s.parse().ok()) {
                Some(k) => start.repeat = k,
                None => return fail("--repeat needs a count"),
            },
            s if s.starts_with("--") => return fail(&format!("unknown option {s}")),
            _ if start.path.is_none() => start.path = Some(PathBuf::from(a)),
            _ => return fail("only one mesh can be given"),
        }
    }
    if start.accept && start.stroke.is_none() {
        return fail("--accept needs --stroke A,B");
    }
    Ok(Some(start))
}

/// Runs the viewer window until it is closed.
pub fn run(start: StartOptions) -> eframe::Result {
    eframe::run_native("harmseg viewer", native_options(), Box::new(move |cc| Ok(Box::new(ViewerApp::new(cc, start)))))
}
