//! `harmseg_rs.Mesh`: a mesh from arrays or a file, repaired and reported, with its file-id maps.

use harmseg::{self as hs, FieldSolver, Formulation, WeightKind};
use numpy::{PyArray1, PyArray2, PyArrayMethods, IntoPyArray};
use pyo3::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use crate::{bad, err};
use crate::convert::*;

/// A validated triangle mesh.
#[pyclass(name = "Mesh", module = "harmseg_rs", frozen)]
pub(crate) struct PyMesh {
    pub(crate) inner: Arc<hs::Mesh>,
    pub(crate) solvers: Mutex<HashMap<String, Arc<FieldSolver>>>,
}

impl PyMesh {
    /// Strokes in file vertex ids -> the repaired mesh's ids.
    pub(crate) fn strokes_in(&self, s: &[Vec<usize>]) -> PyResult<Vec<Vec<usize>>> {
        self.inner.strokes_from_file(s).map_err(err)
    }
    pub(crate) fn wrap(m: hs::Mesh) -> Self {
        PyMesh::of(Arc::new(m))
    }
    /// A Python mesh over a mesh the library already holds (a Segmenter's), no solver cached yet.
    pub(crate) fn of(m: Arc<hs::Mesh>) -> Self {
        PyMesh { inner: m, solvers: Mutex::new(HashMap::new()) }
    }
    /// The cached solver for these parameters (assembly + symbolic analysis once per mesh).
    pub(crate) fn solver(&self, kind: WeightKind, f: Formulation) -> hs::Result<Arc<FieldSolver>> {
        let key = format!("{kind:?}/{f:?}");
        if let Some(s) = self.solvers.lock().unwrap_or_else(|p| p.into_inner()).get(&key) {
            return Ok(s.clone());
        }
        let s = Arc::new(FieldSolver::new(&self.inner, kind, f)?);
        self.solvers.lock().unwrap_or_else(|p| p.into_inner()).insert(key, s.clone());
        Ok(s)
    }
}

#[pymethods]
impl PyMesh {
    #[new]
    #[pyo3(signature = (vertices, faces, *, strict=false, weld=true))]
    fn new(py: Python<'_>, vertices: &Bound<'_, PyAny>, faces: &Bound<'_, PyAny>, strict: bool, weld: bool) -> PyResult<Self> {
        let v = points_from(py, vertices, "vertices")?;
        let f = faces_from(py, faces)?;
        let m = py.detach(|| hs::Mesh::from_arrays(v, f, &hs::LoadOptions { strict, weld })).map_err(err)?;
        Ok(PyMesh::wrap(m))
    }
    /// Reads an OBJ, OFF, PLY, STL, glTF or GLB file, repaired unless `strict`.
    #[staticmethod]
    #[pyo3(signature = (path, *, strict=false, weld=true))]
    fn load(py: Python<'_>, path: PathBuf, strict: bool, weld: bool) -> PyResult<Self> {
        let m = py.detach(|| hs::Mesh::load_with(&path, &hs::LoadOptions { strict, weld })).map_err(err)?;
        Ok(PyMesh::wrap(m))
    }
    /// Writes the file's vertices and triangles (`vertices`, `faces`) as OBJ, OFF or PLY (by
    /// extension), atomically; `mesh.repaired.save(path)` writes the repaired mesh.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let m = &self.inner;
        py.detach(|| hs::io::write_mesh(&path, m.file_vertices(), m.file_faces())).map_err(err)
    }
    /// (n, 3) float64: the file's vertices, in file order.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        readonly(arr2(py, self.inner.file_vertices())?)
    }
    /// (m, 3) int64: the file's triangles, in file order (a k-gon gives k-2 in fan order).
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let f = self.inner.file_faces();
        let flat: Vec<i64> = f.iter().flatten().map(|&x| x as i64).collect();
        readonly(PyArray1::from_vec(py, flat).reshape([f.len(), 3])?)
    }
    #[getter]
    fn n_vertices(&self) -> usize {
        self.inner.n_file_vertices()
    }
    #[getter]
    fn n_faces(&self) -> usize {
        self.inner.n_file_faces()
    }
    /// A mesh from a `trimesh.Trimesh` (its `vertices` and `faces`), repaired unless `strict`.
    #[staticmethod]
    #[pyo3(signature = (tm, *, strict=false, weld=true))]
    fn from_trimesh(py: Python<'_>, tm: &Bound<'_, PyAny>, strict: bool, weld: bool) -> PyResult<Self> {
        let v = tm.getattr("vertices").map_err(|_| bad("from_trimesh needs an object with .vertices and .faces (a trimesh.Trimesh)".into()))?;
        let f = tm.getattr("faces").map_err(|_| bad("from_trimesh needs an object with .vertices and .faces (a trimesh.Trimesh)".into()))?;
        PyMesh::new(py, &v, &f, strict, weld)
    }
    /// The file's vertices and triangles as a `trimesh.Trimesh` (not processed, so ids stay),
    /// with `labels` (one per file triangle), if given, as the face attribute `label`.
    #[pyo3(signature = (labels=None))]
    fn to_trimesh<'py>(&self, py: Python<'py>, labels: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        let trimesh = py.import("trimesh").map_err(|_| {
            bad("to_trimesh needs the trimesh package: pip install 'harmseg_rs[trimesh]'".into())
        })?;
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("vertices", self.vertices(py)?.call_method0("copy")?)?;
        kwargs.set_item("faces", self.faces(py)?.call_method0("copy")?)?;
        kwargs.set_item("process", false)?;
        if let Some(l) = labels {
            let l = index_list(l, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
            if l.len() != self.inner.n_file_faces() {
                return Err(bad(format!("{} labels for a mesh of {} faces", l.len(), self.inner.n_file_faces())));
            }
            let attrs = pyo3::types::PyDict::new(py);
            attrs.set_item("label", labels_arr(py, &l))?;
            kwargs.set_item("face_attributes", attrs)?;
        }
        trimesh.getattr("Trimesh")?.call((), Some(&kwargs))
    }
    /// What the repair on load changed: a count per repair (all 0 but `components` when nothing).
    #[getter]
    fn repairs(&self) -> HashMap<String, usize> {
        self.inner.repairs().entries().iter().map(|(k, n)| (k.to_string(), *n)).collect()
    }
    /// The repaired mesh (what the method runs on) as a mesh of its own; the mesh itself when
    /// nothing was repaired and it was not renumbered along space (a clean file of at least
    /// 100,000 vertices is).
    #[getter]
    fn repaired(&self) -> PyMesh {
        PyMesh::wrap(self.inner.without_origin())
    }
    /// (n,) int64: the repaired mesh's vertex for each file vertex (-1 when dropped; the first
    /// copy when split).
    #[getter]
    fn file_to_repaired_vertex<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let m = &self.inner;
        let map: Vec<i64> = match m.origin() {
            Some(o) => o.vertex_to_mesh.iter().map(|&v| if v == hs::mesh::NONE { -1 } else { v as i64 }).collect(),
            None => (0..m.n_vertices() as i64).collect(),
        };
        map.into_pyarray(py)
    }
    /// (m,) int64: the repaired mesh's face for each file triangle (-1 when set aside).
    #[getter]
    fn file_to_repaired_face<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let m = &self.inner;
        let map: Vec<i64> = match m.origin() {
            Some(o) => o.face_to_mesh.iter().map(|&f| if f == hs::mesh::NONE { -1 } else { f as i64 }).collect(),
            None => (0..m.n_faces() as i64).collect(),
        };
        map.into_pyarray(py)
    }
    /// (n',) int64: the file vertex of each vertex of the repaired mesh.
    #[getter]
    fn repaired_to_file_vertex<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let m = &self.inner;
        labels_arr(py, &(0..m.n_vertices()).map(|v| m.vertex_to_file(v)).collect::<Vec<_>>())
    }
    /// (m',) int64: the file triangle of each face of the repaired mesh.
    #[getter]
    fn repaired_to_file_face<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let m = &self.inner;
        labels_arr(py, &(0..m.n_faces()).map(|f| m.face_to_file(f)).collect::<Vec<_>>())
    }
    /// Number of edge-connected components.
    #[getter]
    fn n_components(&self) -> usize {
        self.inner.n_components()
    }
    /// Number of boundary edges (0 for a closed mesh).
    #[getter]
    fn n_boundary_edges(&self) -> usize {
        self.inner.n_boundary_edges()
    }
    fn __repr__(&self) -> String {
        let r = self.inner.repairs();
        if r.changed() {
            format!("Mesh(n_vertices={}, n_faces={}, repaired: {r})", self.inner.n_file_vertices(), self.inner.n_file_faces())
        } else {
            format!("Mesh(n_vertices={}, n_faces={})", self.inner.n_vertices(), self.inner.n_faces())
        }
    }
}
