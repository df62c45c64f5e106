//! The native viewer from Python: `_core.run_viewer(args)` runs the `harmseg-viewer` command line
//! (`harmseg_viewer::main_with_args`) in this process, GIL released, and returns its exit status.
//! winit allows one event loop per process, so `harmseg_rs.view` runs it in a child process
//! (`python -m harmseg_rs.viewer`) on temporary files; the helpers below write the session the
//! viewer opens and replay the one it writes back onto the caller's mesh.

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

/// The viewer's panel settings for the Segmenter's parameters and boundary mode, or why the
/// viewer cannot show them.
fn ui_params(s: &hs::Segmenter) -> PyResult<UiParams> {
    let mut p = UiParams::from_params(&s.params);
    if p.to_params() != s.params {
        return Err(invalid(format!(
            "the viewer cannot use these parameters ({:?}): it has no isoline values t",
            s.params
        )));
    }
    match s.boundary {
        hs::Boundary::AsCut => {}
        hs::Boundary::Optimize { levels, .. } => {
            p.optimize_boundary = true;
            p.boundary_levels = levels;
        }
        hs::Boundary::Exact => {}
    }
    if p.boundary() != s.boundary {
        return Err(invalid(format!(
            "the viewer cannot use the boundary mode {:?} (it offers as_cut, and optimize with eta 0.5, lambda 1)",
            s.boundary
        )));
    }
    Ok(p)
}

/// Writes the viewer's session for the Segmenter (its mesh at `mesh_path`, its cuts with the
/// candidate each cut chose, its parameters for the next stroke), so the viewer opens with the
/// cuts shown and undoable. The chosen rows come from replaying the cuts on a fresh Segmenter.
#[pyfunction]
fn _write_viewer_session(py: Python<'_>, seg: &PySegmenter, mesh_path: PathBuf, out: PathBuf) -> PyResult<()> {
    let s = &seg.inner;
    let params = ui_params(s)?;
    let mesh_path = std::fs::canonicalize(&mesh_path).map_err(|e| err(HarmsegError::Io { path: mesh_path.clone(), source: e }))?;
    py.detach(|| -> PyResult<()> {
        let mut r = hs::Segmenter::new(s.mesh().clone(), s.params.clone()).map_err(err)?;
        r.boundary = s.boundary;
        let mut cuts = Vec::new();
        for (i, strokes) in s.cuts().iter().enumerate() {
            let cut = r.add_strokes(strokes).map_err(|e| invalid(format!("replaying cut {}: {e}", i + 1)))?;
            cuts.push(CutFile { strokes: strokes.clone(), params: params.clone(), row: cut.chosen });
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
            parts: (0..s.n_parts()).map(|l| PartFile { name: format!("part {l}"), visible: true }).collect(),
        };
        let json = serde_json::to_string_pretty(&file).map_err(|e| invalid(e.to_string()))?;
        hs::io::write_atomic(&out, |w| w.write_all(json.as_bytes())).map_err(err)
    })
}

/// Replays the viewer's session file onto `mesh` (the mesh the viewer opened, or the caller's
/// mesh it was written from): a Segmenter with every cut accepted in order, so `undo()` undoes
/// them, and the session's parameters for the next stroke.
#[pyfunction]
fn _replay_viewer_session(py: Python<'_>, path: PathBuf, mesh: &PyMesh) -> PyResult<PySegmenter> {
    let m = mesh.inner.clone();
    py.detach(|| -> PyResult<PySegmenter> {
        let text = std::fs::read_to_string(&path).map_err(|e| err(HarmsegError::Io { path: path.clone(), source: e }))?;
        let f: SessionFile = serde_json::from_str(&text)
            .map_err(|e| invalid(format!("'{}' is not a viewer session: {e}", path.display())))?;
        let mut s = hs::Segmenter::new(m, f.params.to_params()).map_err(err)?;
        for (i, c) in f.cuts.iter().enumerate() {
            s.params = c.params.to_params();
            s.boundary = c.params.boundary();
            let cut = s.propose(&c.strokes).map_err(|e| invalid(format!("replaying cut {}: {e}", i + 1)))?;
            if c.row != cut.chosen {
                return Err(invalid(format!(
                    "replaying cut {}: the viewer's session picks candidate {} where the score chose {}; \
                     replaying a picked row needs the library's session v2",
                    i + 1,
                    c.row + 1,
                    cut.chosen + 1
                )));
            }
            s.accept(&cut).map_err(err)?;
        }
        s.params = f.params.to_params();
        s.boundary = f.params.boundary();
        Ok(PySegmenter { inner: s })
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_viewer, m)?)?;
    m.add_function(wrap_pyfunction!(_segmenter_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(_write_viewer_session, m)?)?;
    m.add_function(wrap_pyfunction!(_replay_viewer_session, m)?)?;
    Ok(())
}
