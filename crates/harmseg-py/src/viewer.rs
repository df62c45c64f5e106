//! The native viewer from Python: `_core.run_viewer(args)` runs the `harmseg-viewer` command line
//! (`harmseg_viewer::main_with_args`) in this process, GIL released, and returns its exit status.
//! winit allows one event loop per process, so `harmseg_rs.view` runs it in a child process
//! (`python -m harmseg_rs.viewer`) on temporary files: the helpers below give a Segmenter's mesh
//! and write the session the viewer opens; `Segmenter.load_session(out, mesh=...)` (session v2,
//! which reads the viewer's files) replays the one it writes back onto the caller's mesh.

use crate::{err, PyMesh, PySegmenter};
use harmseg::{self as hs, HarmsegError};
use harmseg_viewer::session::{CutFile, PartFile, SessionFile};
use harmseg_viewer::state::UiParams;
use pyo3::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Mutex;

fn invalid(msg: String) -> PyErr {
    err(HarmsegError::InvalidParameter(msg))
}

/// Runs the viewer with these command-line arguments (without the program name) until its window
/// closes; returns the exit status. It must run on the process's main thread, once per process
/// (winit): `harmseg_rs.view` runs it in a child process.
#[pyfunction]
fn run_viewer(py: Python<'_>, args: Vec<String>) -> i32 {
    py.detach(|| harmseg_viewer::main_with_args(args))
}

/// The Segmenter's mesh (the same object in Rust: labels and stroke ids are its own).
#[pyfunction]
fn _segmenter_mesh(seg: &PySegmenter) -> PyMesh {
    PyMesh { inner: seg.inner.mesh().clone(), solvers: Mutex::new(HashMap::new()) }
}

/// The viewer's panel settings for parameters and a boundary mode, or why the viewer cannot
/// show them.
fn ui_params(params: &hs::Params, boundary: hs::Boundary) -> PyResult<UiParams> {
    let mut p = UiParams::from_params(params);
    if &p.to_params() != params {
        return Err(invalid(format!(
            "the viewer cannot use these parameters ({params:?}): it has no isoline values t"
        )));
    }
    if let hs::Boundary::Optimize { levels, .. } = boundary {
        p.optimize_boundary = true;
        p.boundary_levels = levels;
    }
    if p.boundary() != boundary {
        return Err(invalid(format!(
            "the viewer cannot use the boundary mode {boundary:?} (it offers as_cut, and optimize with eta 0.5, lambda 1)"
        )));
    }
    Ok(p)
}

/// Writes the viewer's own session file (the format it opens; version 1 of docs/SESSION.md)
/// for the Segmenter, its mesh at `mesh_path`: each cut's strokes, parameters and candidate row,
/// the parts' names and visibility, the parameters for the next stroke, so the viewer opens with
/// the cuts shown and undoable. The viewer needs the row of every cut, also where the score
/// chose it: the cuts are replayed on a fresh Segmenter for those.
#[pyfunction]
fn _write_viewer_session(py: Python<'_>, seg: &PySegmenter, mesh_path: PathBuf, out: PathBuf) -> PyResult<()> {
    let s = &seg.inner;
    let params = ui_params(&s.params, s.boundary)?;
    let cut_params = s.cuts().iter().map(|c| ui_params(&c.params, c.boundary)).collect::<PyResult<Vec<_>>>()?;
    let mesh_path = std::fs::canonicalize(&mesh_path).map_err(|e| err(HarmsegError::Io { path: mesh_path.clone(), source: e }))?;
    py.detach(|| -> PyResult<()> {
        let mut r = hs::Segmenter::new(s.mesh().clone(), s.params.clone()).map_err(err)?;
        let mut cuts = Vec::new();
        for (i, (c, p)) in s.cuts().iter().zip(cut_params).enumerate() {
            let replaying = |e: HarmsegError| invalid(format!("replaying cut {}: {e}", i + 1));
            r.params = c.params.clone();
            r.boundary = c.boundary;
            let mut cut = r.propose(&c.strokes).map_err(replaying)?;
            if c.row.is_some() {
                cut = r.choose_row(&cut, c.row).map_err(replaying)?;
            }
            r.accept(&cut).map_err(replaying)?;
            cuts.push(CutFile { strokes: c.strokes.clone(), params: p, row: c.row.unwrap_or(cut.best) });
        }
        if r.labels() != s.labels() {
            return Err(invalid("the Segmenter's cuts do not replay to its labels".into()));
        }
        let file = SessionFile {
            format: "harmseg-session".into(),
            version: 1,
            mesh: Some(mesh_path.display().to_string()),
            params,
            cuts,
            parts: s.parts().iter().map(|p| PartFile { name: p.name.clone(), visible: p.visible }).collect(),
        };
        let json = serde_json::to_string_pretty(&file).map_err(|e| invalid(e.to_string()))?;
        hs::io::write_atomic(&out, |w| w.write_all(json.as_bytes())).map_err(err)
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_viewer, m)?)?;
    m.add_function(wrap_pyfunction!(_segmenter_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(_write_viewer_session, m)?)?;
    Ok(())
}
