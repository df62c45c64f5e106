//! The results of one cut: `Isoline`, `Segmentation` and `Refinement`.

use harmseg::{self as hs};
use numpy::{PyArray1, PyArray2, PyArray3, IntoPyArray};
use pyo3::prelude::*;
use std::sync::Arc;
use crate::{bad, err};
use crate::convert::*;
use crate::mesh::PyMesh;

/// One component of a level set.
#[pyclass(name = "Isoline", module = "harmseg_rs", frozen)]
pub(crate) struct PyIsoline {
    #[pyo3(get)]
    pub(crate) value: f64,
    pub(crate) points: Vec<[f64; 3]>,
    #[pyo3(get)]
    pub(crate) closed: bool,
    #[pyo3(get)]
    pub(crate) length: f64,
    #[pyo3(get)]
    pub(crate) component: usize,
    #[pyo3(get)]
    pub(crate) faces: Vec<usize>,
}

#[pymethods]
impl PyIsoline {
    /// (k, 3) crossing points in chain order (a loop does not repeat its first point).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        readonly(arr2(py, &self.points)?)
    }
    fn __repr__(&self) -> String {
        format!(
            "Isoline(value={}, component={}, closed={}, length={}, points={})",
            self.value,
            self.component,
            if self.closed { "True" } else { "False" },
            self.length,
            self.points.len()
        )
    }
}

impl PyIsoline {
    /// With its faces as file triangle ids.
    pub(crate) fn on_file(l: hs::Isoline, m: &hs::Mesh) -> Self {
        let faces = l.faces.iter().map(|&f| m.face_to_file(f)).collect();
        PyIsoline { value: l.value, points: l.points, closed: l.closed, length: l.length, component: l.component, faces }
    }
}

/// A cut: labels, the field, and the candidates' table.
#[pyclass(name = "Segmentation", module = "harmseg_rs", frozen)]
pub(crate) struct PySegmentation {
    pub(crate) inner: hs::Segmentation,
    /// The mesh it was computed on: its arrays are turned into the file's ids on the way out.
    pub(crate) mesh: Arc<hs::Mesh>,
}

#[pymethods]
impl PySegmentation {
    /// (m,) int64 labels, one per triangle of the file, 0-based, contiguous.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        labels_arr(py, &self.mesh.labels_to_file(&self.inner.labels))
    }
    /// 0-based index of the candidate that makes the cut (the score's choice or the picked row).
    /// True for `Segmenter.preview`'s cuts from a coarse proxy (which `accept` refuses).
    #[getter]
    fn is_preview(&self) -> bool {
        self.inner.preview
    }
    #[getter]
    fn chosen(&self) -> usize {
        self.inner.chosen
    }
    /// 0-based index of the candidate the score chose.
    #[getter]
    fn best(&self) -> usize {
        self.inner.best
    }
    /// The row picked with `Segmenter.choose_row`, or None.
    #[getter]
    fn picked(&self) -> Option<usize> {
        self.inner.picked
    }
    /// The level set of every candidate as line segments, one (k, 2, 3) float64 array per row.
    fn candidate_segments<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyArray3<f64>>>> {
        let segs = self.inner.candidate_segments().map_err(err)?;
        segs.into_iter()
            .map(|row| {
                let flat: Vec<f64> = row.iter().flat_map(|s| s.iter().flatten().copied()).collect();
                numpy::ndarray::Array3::from_shape_vec((row.len(), 2, 3), flat)
                    .map(|a| a.into_pyarray(py))
                    .map_err(|e| bad(format!("internal: {e}")))
            })
            .collect()
    }
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.values.clone().into_pyarray(py)
    }
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.radii.clone().into_pyarray(py)
    }
    #[getter]
    fn centreness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.centreness.clone().into_pyarray(py)
    }
    #[getter]
    fn concavity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.concavity.clone().into_pyarray(py)
    }
    #[getter]
    fn score<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.score.clone().into_pyarray(py)
    }
    /// (n,) float64 field (0 outside the part that was cut, for a Segmenter's cut).
    #[getter]
    fn field<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.mesh.vertex_values_to_file(&self.inner.field, 0.0).into_pyarray(py)
    }
    /// The value of the chosen isoline.
    #[getter]
    fn tau(&self) -> f64 {
        self.inner.values[self.inner.chosen]
    }
    /// The chosen level set's components that cross a stroke path.
    #[getter]
    fn cut(&self) -> Vec<PyIsoline> {
        self.inner.cut.iter().cloned().map(|l| PyIsoline::on_file(l, &self.mesh)).collect()
    }
    #[getter]
    fn n_parts(&self) -> usize {
        self.inner.labels.iter().max().map_or(0, |m| m + 1)
    }
    /// The strokes that made this cut (file vertex ids).
    #[getter]
    fn strokes(&self) -> Vec<Vec<usize>> {
        file_strokes(&self.mesh, &self.inner.strokes)
    }
    /// The side marks of this cut whose faces went to the new part (file vertex ids, one list per
    /// mark).
    #[getter]
    fn inside(&self) -> Vec<Vec<usize>> {
        file_strokes(&self.mesh, &self.inner.inside)
    }
    /// The side marks of this cut whose faces stayed in the rest (file vertex ids, one list per
    /// mark).
    #[getter]
    fn outside(&self) -> Vec<Vec<usize>> {
        file_strokes(&self.mesh, &self.inner.outside)
    }
    /// The optimized or exactly split boundary, when the Segmenter was asked for one.
    #[getter]
    fn refinement(&self, py: Python<'_>) -> PyResult<Option<PyRefinement>> {
        self.inner.refinement.clone().map(|r| wrap_refinement(py, r, &self.mesh)).transpose()
    }
    /// Density enhancement and the minimum-cut boundary (METHOD.md 8.1-8.2).
    #[pyo3(signature = (levels=None, eta=0.5, lam=1.0))]
    fn optimize_boundary(&self, py: Python<'_>, levels: Option<&Bound<'_, PyAny>>, eta: f64, lam: f64) -> PyResult<PyRefinement> {
        let levels = opt_count("levels", levels)?.unwrap_or(1);
        let r = py.detach(|| self.inner.optimize_boundary(levels, eta, lam)).map_err(err)?;
        wrap_refinement(py, Arc::new(r), &self.mesh)
    }
    /// Splits the triangles along the chosen isoline (METHOD.md 8.3).
    fn split_exact(&self, py: Python<'_>) -> PyResult<PyRefinement> {
        let r = py.detach(|| self.inner.split_exact()).map_err(err)?;
        wrap_refinement(py, Arc::new(r), &self.mesh)
    }
    fn __repr__(&self) -> String {
        format!(
            "Segmentation(n_parts={}, chosen={}, tau={}, n_candidates={})",
            self.n_parts(),
            self.inner.chosen,
            self.tau(),
            self.inner.values.len()
        )
    }
}

/// A cut's boundary after optimization or the exact split (METHOD.md 8).
#[pyclass(name = "Refinement", module = "harmseg_rs", frozen)]
pub(crate) struct PyRefinement {
    pub(crate) inner: Arc<hs::Refinement>,
    pub(crate) mesh: Py<PyMesh>,
    /// The mesh that was cut (for labels in the file's triangles).
    pub(crate) original: Arc<hs::Mesh>,
}

#[pymethods]
impl PyRefinement {
    /// The refined mesh of the part that was cut (the whole mesh for a first cut).
    #[getter]
    fn mesh(&self, py: Python<'_>) -> Py<PyMesh> {
        self.mesh.clone_ref(py)
    }
    /// (m',) int64 labels of the refined faces.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        labels_arr(py, &self.inner.labels)
    }
    /// (n',) float64 field on the refined mesh.
    #[getter]
    fn field<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.field.clone().into_pyarray(py)
    }
    /// (m',) int64: the original face each refined face lies in.
    #[getter]
    fn parent_face<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        labels_arr(py, &self.inner.parent_face)
    }
    /// (m,) int64 labels of the original mesh's file triangles (majority of area).
    #[getter]
    fn original_labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        labels_arr(py, &self.original.labels_to_file(&self.inner.original_labels))
    }
    fn __repr__(&self) -> String {
        format!("Refinement(n_vertices={}, n_faces={})", self.inner.mesh.n_vertices(), self.inner.mesh.n_faces())
    }
}

pub(crate) fn wrap_refinement(py: Python<'_>, r: Arc<hs::Refinement>, original: &Arc<hs::Mesh>) -> PyResult<PyRefinement> {
    let mesh = Py::new(py, PyMesh::wrap(r.mesh.clone()))?;
    Ok(PyRefinement { inner: r, mesh, original: original.clone() })
}
