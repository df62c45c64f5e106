//! `harmseg_rs._core`: the PyO3 binding of the `harmseg` library. Thin: it converts numpy arrays
//! to plain vectors, releases the GIL while Rust computes, and turns every `HarmsegError` into the
//! Python exception `harmseg_rs.HarmsegError` (a `ValueError`). The Python package
//! `python/harmseg_rs` wraps sparse results into scipy matrices.

use harmseg::HarmsegError;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use crate::eval::*;
use crate::files::*;
use crate::mesh::PyMesh;
use crate::segmentation::*;
use crate::segmenter::*;
use crate::steps::*;

mod convert;
mod eval;
mod files;
mod mesh;
mod metrics;
mod segmentation;
mod segmenter;
mod steps;
mod viewer;

create_exception!(_core, PyHarmsegError, PyValueError, "Every bad input to harmseg: the message names the problem.");
create_exception!(_core, PyCancelled, PyHarmsegError, "Work stopped because its Cancel token was set (nothing it would have changed changed).");

pub(crate) fn err(e: HarmsegError) -> PyErr {
    if matches!(e, HarmsegError::Cancelled) {
        return PyCancelled::new_err(e.to_string());
    }
    PyHarmsegError::new_err(e.to_string())
}
pub(crate) fn bad(msg: String) -> PyErr {
    PyHarmsegError::new_err(msg)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HarmsegError", m.py().get_type::<PyHarmsegError>())?;
    m.add("Cancelled", m.py().get_type::<PyCancelled>())?;
    m.add_class::<PyCancel>()?;
    m.add_class::<PyMesh>()?;
    m.add_class::<PyIsoline>()?;
    m.add_class::<PySegmentation>()?;
    m.add_class::<PySegmenter>()?;
    m.add_function(wrap_pyfunction!(vertex_normals, m)?)?;
    m.add_function(wrap_pyfunction!(edge_weights_csr, m)?)?;
    m.add_function(wrap_pyfunction!(laplacian_csr, m)?)?;
    m.add_function(wrap_pyfunction!(stroke_path, m)?)?;
    m.add_function(wrap_pyfunction!(harmonic_field, m)?)?;
    m.add_function(wrap_pyfunction!(isolines, m)?)?;
    m.add_function(wrap_pyfunction!(score_isolines, m)?)?;
    m.add_function(wrap_pyfunction!(segment, m)?)?;
    m.add_function(wrap_pyfunction!(read_seg, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_strokes, m)?)?;
    m.add_function(wrap_pyfunction!(write_parts, m)?)?;
    m.add_function(wrap_pyfunction!(boundary_min_cut, m)?)?;
    m.add_function(wrap_pyfunction!(refinement_band, m)?)?;
    m.add_function(wrap_pyfunction!(snap_graph, m)?)?;
    m.add_function(wrap_pyfunction!(snap_cut, m)?)?;
    m.add_function(wrap_pyfunction!(write_colored_ply, m)?)?;
    m.add_class::<PyRefinement>()?;
    m.add_function(wrap_pyfunction!(write_seg, m)?)?;
    m.add_function(wrap_pyfunction!(eval_benchmark, m)?)?;
    m.add_function(wrap_pyfunction!(eval_model, m)?)?;
    m.add_function(wrap_pyfunction!(eval_report, m)?)?;
    m.add_function(wrap_pyfunction!(eval_variants, m)?)?;
    metrics::register(m)?;
    viewer::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
