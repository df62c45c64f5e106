//! Python bindings of `harmseg::eval::metrics` (METHOD.md section 9): `_core.metrics_*` functions,
//! wrapped by `python/harmseg_rs/metrics.py`. Labels are 1-D integer arrays (or sequences), one
//! per face, 0-based and contiguous; areas a 1-D float array. Every bad input raises
//! `harmseg_rs.HarmsegError`.

use crate::err;
use crate::mesh::PyMesh;
use harmseg::{eval::metrics as hm, HarmsegError};
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn invalid(msg: String) -> PyErr {
    err(HarmsegError::InvalidParameter(msg))
}

/// `numpy.asarray(x)` as a 1-D array of non-negative integers -> labels, else HarmsegError.
fn labels_from(py: Python<'_>, x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<usize>> {
    let np = py.import("numpy")?;
    let a = np
        .call_method1("asarray", (x,))
        .map_err(|e| invalid(format!("{what} must be a 1-D array of integer labels: {e}")))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let size: usize = a.getattr("size")?.extract()?;
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(invalid(format!("{what} must be a 1-D array (one label per face), got {ndim} dimensions")));
    }
    if !(kind == "i" || kind == "u" || size == 0) {
        return Err(invalid(format!("{what} must be integer labels, got dtype kind '{kind}'")));
    }
    if kind == "u" {
        let a = np.call_method1("ascontiguousarray", (a, np.getattr("uint64")?))?;
        let arr = a.cast::<PyArrayDyn<u64>>().map_err(|e| invalid(format!("{what}: {e}")))?;
        let ro = arr.readonly();
        let s = ro.as_slice().map_err(|e| invalid(format!("{what}: {e}")))?;
        return s
            .iter()
            .enumerate()
            .map(|(f, &l)| usize::try_from(l).map_err(|_| invalid(format!("{what}: label {l} of face {f} is too large"))))
            .collect();
    }
    let a = np.call_method1("ascontiguousarray", (a, np.getattr("int64")?))?;
    let arr = a.cast::<PyArrayDyn<i64>>().map_err(|e| invalid(format!("{what}: {e}")))?;
    let ro = arr.readonly();
    let s = ro.as_slice().map_err(|e| invalid(format!("{what}: {e}")))?;
    s.iter()
        .enumerate()
        .map(|(f, &l)| {
            usize::try_from(l).map_err(|_| invalid(format!("{what}: face {f} has negative label {l} (labels are 0-based)")))
        })
        .collect()
}

/// `numpy.asarray(x, float64)` as a 1-D array -> per-face areas, else HarmsegError.
fn areas_from(py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let np = py.import("numpy")?;
    let a = np
        .call_method1("asarray", (x, np.getattr("float64")?))
        .map_err(|e| invalid(format!("areas must be a 1-D array of numbers: {e}")))?;
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(invalid(format!("areas must be a 1-D array (one area per face), got {ndim} dimensions")));
    }
    let a = np.call_method1("ascontiguousarray", (a,))?;
    let arr = a.cast::<PyArrayDyn<f64>>().map_err(|e| invalid(format!("areas: {e}")))?;
    let ro = arr.readonly();
    Ok(ro.as_slice().map_err(|e| invalid(format!("areas: {e}")))?.to_vec())
}

/// Labels per file triangle -> per face of the repaired mesh the metrics run on (set-aside
/// triangles have no area and no edges, so they drop out).
fn on_mesh(m: &harmseg::Mesh, l: Vec<usize>) -> PyResult<Vec<usize>> {
    if m.origin().is_some() {
        m.labels_from_file(&l).map_err(err)
    } else {
        Ok(l)
    }
}

/// Cut Discrepancy, or None when either segmentation has no cut.
#[pyfunction]
fn metrics_cut_discrepancy(py: Python<'_>, mesh: &PyMesh, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    let m = mesh.inner.clone();
    let (a, b) = (on_mesh(&m, labels_from(py, a, "a")?)?, on_mesh(&m, labels_from(py, b, "b")?)?);
    py.detach(|| hm::cut_discrepancy(&m, &a, &b)).map_err(err)
}

/// (HD, Rm, Rf) by area; Rm sums over the segments of `human`.
#[pyfunction]
fn metrics_hamming(py: Python<'_>, mesh: &PyMesh, test: &Bound<'_, PyAny>, human: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64)> {
    let m = mesh.inner.clone();
    let (t, h) = (on_mesh(&m, labels_from(py, test, "test")?)?, on_mesh(&m, labels_from(py, human, "human")?)?);
    py.detach(|| hm::hamming(&m, &t, &h)).map_err(err)
}

/// 1 - Rand index over unordered face pairs.
#[pyfunction]
fn metrics_rand_index_error(py: Python<'_>, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<f64> {
    let (a, b) = (labels_from(py, a, "a")?, labels_from(py, b, "b")?);
    py.detach(|| hm::rand_index_error(&a, &b)).map_err(err)
}

/// (GCE, LCE); set sizes in face counts, or in `areas` when given.
#[pyfunction]
#[pyo3(signature = (a, b, areas=None))]
fn metrics_consistency_error(
    py: Python<'_>,
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    areas: Option<&Bound<'_, PyAny>>,
) -> PyResult<(f64, f64)> {
    let (a, b) = (labels_from(py, a, "a")?, labels_from(py, b, "b")?);
    let w = areas.map(|x| areas_from(py, x)).transpose()?;
    py.detach(|| hm::consistency_error(&a, &b, w.as_deref())).map_err(err)
}

/// Every score as a dict: cd (None when undefined), hd, rm, rf, rand_index_error, gce, lce,
/// gce_area, lce_area.
#[pyfunction]
fn metrics_evaluate<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    test: &Bound<'py, PyAny>,
    human: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = mesh.inner.clone();
    let (t, h) = (on_mesh(&m, labels_from(py, test, "test")?)?, on_mesh(&m, labels_from(py, human, "human")?)?);
    let s = py.detach(|| hm::evaluate(&m, &t, &h)).map_err(err)?;
    let d = PyDict::new(py);
    d.set_item("cd", s.cd)?;
    d.set_item("hd", s.hd)?;
    d.set_item("rm", s.rm)?;
    d.set_item("rf", s.rf)?;
    d.set_item("rand_index_error", s.rand_index_error)?;
    d.set_item("gce", s.gce)?;
    d.set_item("lce", s.lce)?;
    d.set_item("gce_area", s.gce_area)?;
    d.set_item("lce_area", s.lce_area)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(metrics_cut_discrepancy, m)?)?;
    m.add_function(wrap_pyfunction!(metrics_hamming, m)?)?;
    m.add_function(wrap_pyfunction!(metrics_rand_index_error, m)?)?;
    m.add_function(wrap_pyfunction!(metrics_consistency_error, m)?)?;
    m.add_function(wrap_pyfunction!(metrics_evaluate, m)?)?;
    Ok(())
}
