//! Label files and part exports.

use harmseg::{self as hs};
use numpy::PyArray1;
use pyo3::prelude::*;
use std::path::PathBuf;
use crate::{bad, err};
use crate::convert::*;
use crate::mesh::PyMesh;

#[pyfunction]
pub(crate) fn read_seg<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let l = py.detach(|| hs::io::read_seg(&path)).map_err(err)?;
    Ok(labels_arr(py, &l))
}

#[pyfunction]
pub(crate) fn write_seg(py: Python<'_>, path: PathBuf, labels: &Bound<'_, PyAny>) -> PyResult<()> {
    let l = index_list(labels, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
    py.detach(|| hs::io::write_seg(&path, &l)).map_err(err)
}

/// Writes each part as `dir/part_<k>.<ext>` (obj, ply or off); returns the paths.
#[pyfunction]
#[pyo3(signature = (mesh, labels, directory, ext="obj"))]
pub(crate) fn write_parts(py: Python<'_>, mesh: &PyMesh, labels: &Bound<'_, PyAny>, directory: PathBuf, ext: &str) -> PyResult<Vec<PathBuf>> {
    let l = index_list(labels, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
    py.detach(|| hs::export::write_parts(&mesh.inner, &l, &directory, ext)).map_err(err)
}

/// Writes the whole mesh as PLY with one colour per face from its label.
#[pyfunction]
pub(crate) fn write_colored_ply(py: Python<'_>, mesh: &PyMesh, labels: &Bound<'_, PyAny>, path: PathBuf) -> PyResult<()> {
    let l = index_list(labels, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
    py.detach(|| hs::export::write_colored_ply(&mesh.inner, &l, &path)).map_err(err)
}
