//! The native viewer from Python: `_core.run_viewer(args)` runs the `harmseg-viewer` command line
//! (`harmseg_viewer::main_with_args`) in this process, GIL released, and returns its exit status.
//! winit allows one event loop per process, so `harmseg_rs.view` runs it in a child process
//! (`python -m harmseg_rs.viewer`) on temporary files: it saves a Segmenter's session (v2, the one
//! schema the viewer reads and writes) for the viewer to open, and `Segmenter.load_session(out,
//! mesh=...)` replays the one the viewer writes back onto the caller's mesh.

use pyo3::prelude::*;

/// Runs the viewer with these command-line arguments (without the program name) until its window
/// closes; returns the exit status. It must run on the process's main thread, once per process
/// (winit): `harmseg_rs.view` runs it in a child process.
#[pyfunction]
fn run_viewer(py: Python<'_>, args: Vec<String>) -> i32 {
    py.detach(|| harmseg_viewer::main_with_args(args))
}

/// The colour of each part `0..n` as (r, g, b) bytes: the viewer's palette, which a part whose
/// colour is None (`Segmenter.part_colors`) takes in every client (the viewer, Blender).
#[pyfunction]
fn part_palette(n: &Bound<'_, PyAny>) -> PyResult<Vec<(u8, u8, u8)>> {
    let n = crate::convert::count("n", n)?;
    if n > 1 << 24 {
        return Err(crate::bad(format!("part_palette: n = {n} is more parts than any mesh holds")));
    }
    Ok((0..n).map(|k| {
        let [r, g, b] = harmseg_viewer::palette::part_color_u8(k);
        (r, g, b)
    }).collect())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_viewer, m)?)?;
    m.add_function(wrap_pyfunction!(part_palette, m)?)?;
    Ok(())
}
