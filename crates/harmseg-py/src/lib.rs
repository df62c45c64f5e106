//! `harmseg_rs._core`: the PyO3 binding of the `harmseg` library. Thin: it converts numpy arrays
//! to plain vectors, releases the GIL while Rust computes, and turns every `HarmsegError` into the
//! Python exception `harmseg_rs.HarmsegError` (a `ValueError`). The Python package
//! `python/harmseg_rs` wraps sparse results into scipy matrices.

use harmseg::{self as hs, FieldSolver, Formulation, HarmsegError, Params, WeightKind};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods, IntoPyArray};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

mod metrics;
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

/// `numpy.asarray(x, dtype=float64)` as an (n,3) array, else HarmsegError.
fn points_from(py: Python<'_>, x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f64; 3]>> {
    let np = py.import("numpy")?;
    let a = np
        .call_method1("asarray", (x, np.getattr("float64")?))
        .map_err(|e| bad(format!("{what} must be an (n, 3) array of numbers: {e}")))?;
    let a = np.call_method1("ascontiguousarray", (a,))?;
    let arr = a.cast::<numpy::PyArrayDyn<f64>>().map_err(|e| bad(format!("{what}: {e}")))?;
    let shape = arr.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(bad(format!("{what} must have shape (n, 3), got {shape:?}")));
    }
    let ro = arr.readonly();
    let s = ro.as_slice().map_err(|e| bad(format!("{what}: {e}")))?;
    Ok(s.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// An integer array of shape (m,3) -> faces, else HarmsegError.
fn faces_from(py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<Vec<[usize; 3]>> {
    let np = py.import("numpy")?;
    let a = np.call_method1("asarray", (x,)).map_err(|e| bad(format!("faces must be an (m, 3) integer array: {e}")))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let size: usize = a.getattr("size")?.extract()?;
    if !(kind == "i" || kind == "u" || size == 0) {
        return Err(bad(format!("faces must be integers, got dtype kind '{kind}'")));
    }
    let a = np.call_method1("ascontiguousarray", (a, np.getattr("int64")?))?;
    let arr = a.cast::<numpy::PyArrayDyn<i64>>().map_err(|e| bad(format!("faces: {e}")))?;
    let shape = arr.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(bad(format!("faces must have shape (m, 3) (triangles), got {shape:?}")));
    }
    let ro = arr.readonly();
    let s = ro.as_slice().map_err(|e| bad(format!("faces: {e}")))?;
    s.chunks_exact(3)
        .enumerate()
        .map(|(f, c)| {
            let mut t = [0usize; 3];
            for k in 0..3 {
                if c[k] < 0 {
                    return Err(bad(format!("invalid mesh: face {f} has negative vertex index {}", c[k])));
                }
                t[k] = c[k] as usize;
            }
            Ok(t)
        })
        .collect()
}

fn index_list(x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<usize>> {
    let v: Vec<i64> = x
        .extract()
        .or_else(|_| x.call_method0("tolist").and_then(|l| l.extract()))
        .map_err(|_| bad(format!("invalid stroke: {what} must be a sequence of vertex ids (integers)")))?;
    v.into_iter()
        .map(|i| {
            usize::try_from(i).map_err(|_| bad(format!("invalid stroke: {what} has negative vertex id {i}")))
        })
        .collect()
}

/// A non-negative integer argument `name`: a negative, huge or non-integer value is a
/// `HarmsegError` naming the argument (PyO3's own `usize` extraction raises `OverflowError`).
pub(crate) fn count(name: &str, v: &Bound<'_, PyAny>) -> PyResult<usize> {
    let refuse = || bad(format!("invalid parameter: {name} must be a non-negative integer, got {v}"));
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(refuse());
    }
    let i: i128 = v.extract().map_err(|_| refuse())?;
    usize::try_from(i).map_err(|_| refuse())
}

/// [`count`] for an optional argument (None stays None).
fn opt_count(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    v.filter(|x| !x.is_none()).map(|x| count(name, x)).transpose()
}

/// Parts or rows as a list of [`count`]s.
fn counts(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<usize>>> {
    let Some(v) = v.filter(|x| !x.is_none()) else { return Ok(None) };
    let items: Vec<Bound<'_, PyAny>> = v
        .try_iter()
        .map_err(|_| bad(format!("invalid parameter: {name} must be a list of non-negative integers")))?
        .collect::<PyResult<_>>()?;
    items.iter().map(|x| count(name, x)).collect::<PyResult<Vec<_>>>().map(Some)
}

fn strokes_from(x: &Bound<'_, PyAny>) -> PyResult<Vec<Vec<usize>>> {
    let list: Vec<Bound<'_, PyAny>> = x
        .try_iter()
        .map_err(|_| bad("invalid stroke: strokes must be a list of strokes (each a list of vertex ids)".into()))?
        .collect::<PyResult<_>>()?;
    list.iter().enumerate().map(|(i, s)| index_list(s, &format!("stroke {i}"))).collect()
}

/// `inside` / `outside` of a cut: None (no marks), a list of marks, each mark one vertex id (a
/// click) or a sequence of ids (a painted stroke), Python or numpy integers; a bare integer is
/// one click. File vertex ids; bad values are HarmsegErrors naming the mark.
fn marks_from(x: Option<&Bound<'_, PyAny>>, inside: bool) -> PyResult<Vec<Vec<usize>>> {
    let side = if inside { "inside" } else { "outside" };
    let Some(x) = x.filter(|x| !x.is_none()) else { return Ok(Vec::new()) };
    let id = |v: &Bound<'_, PyAny>, what: &str| -> PyResult<usize> {
        if v.is_instance_of::<pyo3::types::PyBool>() {
            return Err(bad(format!("invalid mark: {what} has {v}, not a vertex id (an integer)")));
        }
        let i: i64 = v.extract().map_err(|_| {
            let r = v.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
            bad(format!("invalid mark: {what} has {r}, not a vertex id (an integer)"))
        })?;
        usize::try_from(i).map_err(|_| bad(format!("invalid mark: {what} has negative vertex id {i}")))
    };
    let is_seq = |v: &Bound<'_, PyAny>| !v.is_instance_of::<pyo3::types::PyString>() && v.try_iter().is_ok();
    if !is_seq(x) {
        return Ok(vec![vec![id(x, &format!("{side} mark 0"))?]]);
    }
    let marks: Vec<Bound<'_, PyAny>> = x.try_iter()?.collect::<PyResult<_>>()?;
    marks
        .iter()
        .enumerate()
        .map(|(k, mk)| {
            let what = format!("{side} mark {k}");
            if is_seq(mk) {
                let vs: Vec<Bound<'_, PyAny>> = mk.try_iter()?.collect::<PyResult<_>>()?;
                vs.iter().map(|v| id(v, &what)).collect()
            } else {
                Ok(vec![id(mk, &what)?])
            }
        })
        .collect()
}

/// A cut's input in file ids -> in `mesh`'s ids (`CutInput::from_file`: errors name the mark).
fn cut_input(
    mesh: &hs::Mesh,
    strokes: &Bound<'_, PyAny>,
    inside: Option<&Bound<'_, PyAny>>,
    outside: Option<&Bound<'_, PyAny>>,
) -> PyResult<hs::CutInput> {
    let input = hs::CutInput::new(strokes_from(strokes)?).with_marks(marks_from(inside, true)?, marks_from(outside, false)?);
    input.from_file(mesh).map_err(err)
}

/// A cut's input in `mesh`'s own ids (no file mapping), for the plain-array functions.
fn cut_input_raw(
    strokes: &Bound<'_, PyAny>,
    inside: Option<&Bound<'_, PyAny>>,
    outside: Option<&Bound<'_, PyAny>>,
) -> PyResult<hs::CutInput> {
    Ok(hs::CutInput::new(strokes_from(strokes)?).with_marks(marks_from(inside, true)?, marks_from(outside, false)?))
}

/// The snapping cut's parameters: each None takes `SnapParams::default()`'s value.
fn snap_params(lambda: Option<f64>, band: Option<f64>, reach: Option<f64>, crease: Option<f64>, wall: Option<f64>) -> hs::SnapParams {
    let d = hs::SnapParams::default();
    hs::SnapParams {
        lambda: lambda.unwrap_or(d.lambda),
        band: band.unwrap_or(d.band),
        reach: reach.unwrap_or(d.reach),
        crease: crease.unwrap_or(d.crease),
        wall: wall.unwrap_or(d.wall),
    }
}

fn params(kind: &str, sigma: f64, formulation: &str, weight: f64) -> PyResult<(WeightKind, Formulation)> {
    if !sigma.is_finite() {
        return Err(bad(format!("invalid parameter: sigma must be finite, got {sigma}")));
    }
    Ok((WeightKind::parse(kind, sigma).map_err(err)?, Formulation::parse(formulation, weight).map_err(err)?))
}

fn arr2<'py>(py: Python<'py>, rows: &[[f64; 3]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let a = PyArray1::from_vec(py, flat).reshape([rows.len(), 3])?;
    Ok(a)
}
fn readonly<'py, T>(a: Bound<'py, T>) -> PyResult<Bound<'py, T>> {
    a.as_any().call_method1("setflags", (false,))?;
    Ok(a)
}
fn labels_arr<'py>(py: Python<'py>, l: &[usize]) -> Bound<'py, PyArray1<i64>> {
    l.iter().map(|&x| x as i64).collect::<Vec<_>>().into_pyarray(py)
}

/// A validated triangle mesh.
#[pyclass(name = "Mesh", module = "harmseg_rs", frozen)]
pub(crate) struct PyMesh {
    pub(crate) inner: Arc<hs::Mesh>,
    solvers: Mutex<HashMap<String, Arc<FieldSolver>>>,
}

impl PyMesh {
    /// Strokes in file vertex ids -> the repaired mesh's ids.
    fn strokes_in(&self, s: &[Vec<usize>]) -> PyResult<Vec<Vec<usize>>> {
        self.inner.strokes_from_file(s).map_err(err)
    }
    fn wrap(m: hs::Mesh) -> Self {
        PyMesh::of(Arc::new(m))
    }
    /// A Python mesh over a mesh the library already holds (a Segmenter's), no solver cached yet.
    pub(crate) fn of(m: Arc<hs::Mesh>) -> Self {
        PyMesh { inner: m, solvers: Mutex::new(HashMap::new()) }
    }
    /// The cached solver for these parameters (assembly + symbolic analysis once per mesh).
    fn solver(&self, kind: WeightKind, f: Formulation) -> hs::Result<Arc<FieldSolver>> {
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
    /// nothing was repaired.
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
            Some(o) => o.vertex_to_mesh.iter().map(|&v| if v == hs::repair::NONE { -1 } else { v as i64 }).collect(),
            None => (0..m.n_vertices() as i64).collect(),
        };
        map.into_pyarray(py)
    }
    /// (m,) int64: the repaired mesh's face for each file triangle (-1 when set aside).
    #[getter]
    fn file_to_repaired_face<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let m = &self.inner;
        let map: Vec<i64> = match m.origin() {
            Some(o) => o.face_to_mesh.iter().map(|&f| if f == hs::repair::NONE { -1 } else { f as i64 }).collect(),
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

/// One component of a level set.
#[pyclass(name = "Isoline", module = "harmseg_rs", frozen)]
struct PyIsoline {
    #[pyo3(get)]
    value: f64,
    points: Vec<[f64; 3]>,
    #[pyo3(get)]
    closed: bool,
    #[pyo3(get)]
    length: f64,
    #[pyo3(get)]
    component: usize,
    #[pyo3(get)]
    faces: Vec<usize>,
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
    fn on_file(l: hs::Isoline, m: &hs::Mesh) -> Self {
        let faces = l.faces.iter().map(|&f| m.face_to_file(f)).collect();
        PyIsoline { value: l.value, points: l.points, closed: l.closed, length: l.length, component: l.component, faces }
    }
}

/// A cut: labels, the field, and the candidates' table.
#[pyclass(name = "Segmentation", module = "harmseg_rs", frozen)]
struct PySegmentation {
    inner: hs::Segmentation,
    /// The mesh it was computed on: its arrays are turned into the file's ids on the way out.
    mesh: Arc<hs::Mesh>,
}

#[pymethods]
impl PySegmentation {
    /// (m,) int64 labels, one per triangle of the file, 0-based, contiguous.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        labels_arr(py, &self.mesh.labels_to_file(&self.inner.labels))
    }
    /// 0-based index of the candidate that makes the cut (the score's choice or the picked row).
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
struct PyRefinement {
    inner: Arc<hs::Refinement>,
    mesh: Py<PyMesh>,
    /// The mesh that was cut (for labels in the file's triangles).
    original: Arc<hs::Mesh>,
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

fn wrap_refinement(py: Python<'_>, r: Arc<hs::Refinement>, original: &Arc<hs::Mesh>) -> PyResult<PyRefinement> {
    let mesh = Py::new(py, PyMesh::wrap(r.mesh.clone()))?;
    Ok(PyRefinement { inner: r, mesh, original: original.clone() })
}

/// Strokes in the repaired mesh's ids -> file vertex ids.
fn file_strokes(m: &hs::Mesh, s: &[Vec<usize>]) -> Vec<Vec<usize>> {
    s.iter().map(|st| st.iter().map(|&v| m.vertex_to_file(v)).collect()).collect()
}

/// The boundary mode named `boundary` (`None`: the preset's, the snapping cut for "default" and
/// the isoline for "paper"); `snap` takes the snapping cut's parameters (the others ignore them).
fn boundary_from(
    boundary: Option<&str>,
    preset: &str,
    levels: usize,
    eta: f64,
    lam: f64,
    snap: hs::SnapParams,
) -> PyResult<hs::Boundary> {
    let boundary = boundary.unwrap_or(if preset == "paper" { "as_cut" } else { "snap" });
    // The parameters are checked by each proposal (the library's `Boundary::validate`).
    hs::Boundary::parse(boundary, levels, eta, lam, snap).map_err(err)
}

/// The parameters of `preset` ("default": the best measured configuration, docs/EVALUATION.md;
/// "paper": the paper's exact one), each argument given overriding it.
#[allow(clippy::too_many_arguments)]
fn make_params(
    preset: &str,
    n_isolines: Option<usize>,
    formulation: Option<&str>,
    weight: f64,
    kind: Option<&str>,
    sigma: f64,
    t: Option<f64>,
    score_sigma: Option<f64>,
    exclude_ends: Option<bool>,
    end_fraction: Option<f64>,
    marks_in_field: Option<bool>,
) -> PyResult<Params> {
    let base = match preset {
        "default" => Params::default(),
        "paper" => Params::paper(),
        other => return Err(bad(format!("invalid parameter: unknown preset '{other}' (expected 'default' or 'paper')"))),
    };
    let kind_name = kind.unwrap_or(base.kind.name());
    let formulation_name = formulation.unwrap_or(base.formulation.name());
    // sigma is checked even when the weights do not use it (a bad value is a bad input).
    WeightKind::parse("concavity", sigma).map_err(err)?;
    let (kind, formulation) = params(kind_name, sigma, formulation_name, weight)?;
    Ok(Params {
        n_isolines: n_isolines.unwrap_or(base.n_isolines),
        kind,
        formulation,
        t: t.or(base.t),
        score_sigma: score_sigma.unwrap_or(base.score_sigma),
        exclude_ends: exclude_ends.unwrap_or(base.exclude_ends),
        end_fraction: end_fraction.unwrap_or(base.end_fraction),
        marks_in_field: marks_in_field.unwrap_or(base.marks_in_field),
    })
}

/// A cancellation token for long work (`Segmenter.propose`, `Segmenter.prepare`): set it from
/// any thread with `cancel()` and the work stops at its next check with `harmseg_rs.Cancelled`.
/// A client running the Segmenter on a worker thread (Blender, a notebook) drops superseded work
/// with it, like the viewer's worker.
#[pyclass(name = "Cancel", module = "harmseg_rs._core", frozen)]
pub struct PyCancel {
    flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

#[pymethods]
impl PyCancel {
    #[new]
    fn new() -> Self {
        PyCancel { flag: Default::default() }
    }
    /// Asks the work holding this token to stop.
    fn cancel(&self) {
        self.flag.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    /// Whether `cancel()` was called.
    #[getter]
    fn cancelled(&self) -> bool {
        self.flag.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// The library's progress hook over an optional token (never cancelled without one).
fn with_cancel<T>(cancel: Option<&PyCancel>, f: impl FnOnce(&hs::Progress) -> T) -> T {
    let never = std::sync::atomic::AtomicBool::new(false);
    let flag = cancel.map_or(&never, |c| &*c.flag);
    f(&hs::Progress { report: &|_: &str, _: f32| {}, cancel: flag })
}

/// Successive cuts on one mesh, factorizations cached.
#[pyclass(name = "Segmenter", module = "harmseg_rs")]
struct PySegmenter {
    inner: hs::Segmenter,
}

#[pymethods]
impl PySegmenter {
    #[new]
    #[pyo3(signature = (mesh, n_isolines=None, formulation=None, weight=1000.0, kind=None, sigma=0.5, t=None, score_sigma=None, boundary=None, levels=None, eta=0.5, lam=1.0, exclude_ends=None, preset="default", end_fraction=None, marks_in_field=None, snap_lambda=None, band=None, reach=None, crease=None, wall=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        mesh: &PyMesh,
        n_isolines: Option<&Bound<'_, PyAny>>,
        formulation: Option<&str>,
        weight: f64,
        kind: Option<&str>,
        sigma: f64,
        t: Option<f64>,
        score_sigma: Option<f64>,
        boundary: Option<&str>,
        levels: Option<&Bound<'_, PyAny>>,
        eta: f64,
        lam: f64,
        exclude_ends: Option<bool>,
        preset: &str,
        end_fraction: Option<f64>,
        marks_in_field: Option<bool>,
        snap_lambda: Option<f64>,
        band: Option<f64>,
        reach: Option<f64>,
        crease: Option<f64>,
        wall: Option<f64>,
    ) -> PyResult<Self> {
        let n_isolines = opt_count("n_isolines", n_isolines)?;
        let levels = opt_count("levels", levels)?.unwrap_or(1);
        let p = make_params(preset, n_isolines, formulation, weight, kind, sigma, t, score_sigma, exclude_ends, end_fraction, marks_in_field)?;
        let b = boundary_from(boundary, preset, levels, eta, lam, snap_params(snap_lambda, band, reach, crease, wall))?;
        let mut inner = hs::Segmenter::new(mesh.inner.clone(), p).map_err(err)?;
        inner.boundary = b;
        Ok(PySegmenter { inner })
    }
    /// Sets the parameters and boundary mode of the next cuts, with the arguments and defaults of
    /// the constructor (accepted cuts keep their own; sessions record each cut's). A client's
    /// parameter panel (Blender's) calls it instead of making a new Segmenter, so the history,
    /// undo and the cached factorizations stay. The arguments go through the constructor itself,
    /// so both take the same names, defaults and checks.
    #[pyo3(signature = (**kwargs))]
    fn configure(&mut self, py: Python<'_>, kwargs: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<()> {
        let mesh = PyMesh::of(self.inner.mesh().clone());
        let made = py.get_type::<PySegmenter>().call((mesh,), kwargs)?;
        let made = made.cast::<PySegmenter>()?.borrow();
        self.inner.params = made.inner.params.clone();
        self.inner.boundary = made.inner.boundary;
        Ok(())
    }
    /// The strokes of every accepted cut, in order.
    #[getter]
    fn cuts(&self) -> Vec<Vec<Vec<usize>>> {
        self.inner.cuts().iter().map(|c| file_strokes(self.inner.mesh(), &c.strokes)).collect()
    }
    /// The candidate row picked for each accepted cut (None: the score's choice).
    #[getter]
    fn cut_rows(&self) -> Vec<Option<usize>> {
        self.inner.cuts().iter().map(|c| c.row).collect()
    }
    /// The side marks of each accepted cut, in order: (inside, outside), each a list of marks of
    /// file vertex ids (both empty for a cut without marks).
    #[getter]
    fn cut_marks(&self) -> Vec<(Vec<Vec<usize>>, Vec<Vec<usize>>)> {
        let m = self.inner.mesh();
        self.inner.cuts().iter().map(|c| (file_strokes(m, &c.inside), file_strokes(m, &c.outside))).collect()
    }
    /// The boundary mode of the next cut: "as_cut", "optimize", "exact" or "snap".
    #[getter]
    fn boundary(&self) -> &'static str {
        self.inner.boundary.name()
    }
    /// Each part's name, one per label.
    #[getter]
    fn part_names(&self) -> Vec<String> {
        self.inner.parts().iter().map(|p| p.name.clone()).collect()
    }
    /// Each part's colour as (r, g, b) bytes, or None for the viewer's palette.
    #[getter]
    fn part_colors(&self) -> Vec<Option<(u8, u8, u8)>> {
        self.inner.parts().iter().map(|p| p.color.map(|[r, g, b]| (r, g, b))).collect()
    }
    /// Names part `label` and, optionally, gives it a colour (r, g, b bytes); saved in sessions.
    #[pyo3(signature = (label, name, color=None))]
    fn set_part(&mut self, label: &Bound<'_, PyAny>, name: String, color: Option<[u8; 3]>) -> PyResult<()> {
        let label = count("label", label)?;
        let visible = self.inner.parts().get(label).is_none_or(|p| p.visible);
        self.inner.set_part(label, hs::PartInfo { name, color, visible }).map_err(err)
    }
    /// Saves the session (docs/SESSION.md: the mesh path relative to the session file and its
    /// hash, each cut's strokes, parameters and row, the parts, the labels) as JSON, atomically.
    /// `mesh_path` is the file the mesh was read from (None for a mesh made from arrays: then the
    /// session replays only with `load_session(path, mesh=...)`).
    #[pyo3(signature = (path, mesh_path=None))]
    fn save_session(&self, py: Python<'_>, path: PathBuf, mesh_path: Option<PathBuf>) -> PyResult<()> {
        let inner = &self.inner;
        py.detach(|| hs::session::Session::from_segmenter(mesh_path.as_deref(), inner)?.save(&path)).map_err(err)
    }
    /// Loads a session file (any version, from the CLI, Python or the viewer) and replays it: the
    /// Segmenter with the same cuts (undo history included), parts and labels. With `mesh`, the
    /// cuts are replayed on that mesh instead of the session's mesh file.
    /// A replay whose labels differ from the session's in a few triangles (a tie broken
    /// differently, up to 1%) opens with a `UserWarning` that counts them; `strict=True` refuses
    /// any difference.
    #[staticmethod]
    #[pyo3(signature = (path, mesh=None, *, strict=false))]
    fn load_session(py: Python<'_>, path: PathBuf, mesh: Option<&PyMesh>, strict: bool) -> PyResult<Self> {
        let m = mesh.map(|m| m.inner.clone());
        let check = if strict { hs::session::ReplayCheck::Strict } else { hs::session::ReplayCheck::Tolerant };
        let r = py
            .detach(|| hs::session::Session::load(&path)?.replay_checked(m, check, &hs::Progress::none()))
            .map_err(err)?;
        if r.differing > 0 {
            let msg = std::ffi::CString::new(format!(
                "{} of {} triangles got another label than the session saved (a tie broken differently); the replayed \
                 labels are kept (strict=True refuses)",
                r.differing, r.total
            ))
            .unwrap_or_default();
            PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &msg, 1)?;
        }
        Ok(PySegmenter { inner: r.segmenter })
    }
    /// The cut candidate `row` of a proposal would make (None: the score's choice), from its
    /// kept field and with this Segmenter's boundary mode; `accept` records the row.
    #[pyo3(signature = (seg, row))]
    fn choose_row(&self, py: Python<'_>, seg: &PySegmentation, row: Option<&Bound<'_, PyAny>>) -> PyResult<PySegmentation> {
        let row = opt_count("row", row)?;
        let inner = &self.inner;
        let s = &seg.inner;
        let r = py.detach(|| inner.choose_row(s, row)).map_err(err)?;
        Ok(PySegmentation { inner: r, mesh: self.inner.mesh().clone() })
    }
    /// Cuts the part holding `stroke` (>= 2 vertex ids) and applies the cut.
    fn add_stroke(&mut self, py: Python<'_>, stroke: &Bound<'_, PyAny>) -> PyResult<PySegmentation> {
        let s = self.inner.mesh().strokes_from_file(&[index_list(stroke, "stroke")?]).map_err(err)?;
        let inner = &mut self.inner;
        let seg = py.detach(|| inner.add_strokes(&s)).map_err(err)?;
        Ok(PySegmentation { inner: seg, mesh: self.inner.mesh().clone() })
    }
    /// One cut constrained by several strokes in the same part, applied.
    fn add_strokes(&mut self, py: Python<'_>, strokes: &Bound<'_, PyAny>) -> PyResult<PySegmentation> {
        let s = self.inner.mesh().strokes_from_file(&strokes_from(strokes)?).map_err(err)?;
        let inner = &mut self.inner;
        let seg = py.detach(|| inner.add_strokes(&s)).map_err(err)?;
        Ok(PySegmentation { inner: seg, mesh: self.inner.mesh().clone() })
    }
    /// The cut that strokes (and side marks) would make, not applied. `inside` / `outside`: marks
    /// (each one file vertex id, a click, or a list of ids, a painted stroke) whose faces go to the
    /// new part / stay in the rest; a cut with marks takes the snapping cut ("snap", with this
    /// Segmenter's parameters when that is its boundary mode, else the defaults).
    #[pyo3(signature = (strokes, inside=None, outside=None, *, cancel=None))]
    fn propose(
        &mut self,
        py: Python<'_>,
        strokes: &Bound<'_, PyAny>,
        inside: Option<&Bound<'_, PyAny>>,
        outside: Option<&Bound<'_, PyAny>>,
        cancel: Option<PyRef<'_, PyCancel>>,
    ) -> PyResult<PySegmentation> {
        let input = cut_input(self.inner.mesh(), strokes, inside, outside)?;
        let inner = &mut self.inner;
        let cancel = cancel.as_deref();
        let seg = py.detach(|| with_cancel(cancel, |p| inner.propose_with(input, p))).map_err(err)?;
        Ok(PySegmentation { inner: seg, mesh: self.inner.mesh().clone() })
    }
    /// Applies a cut returned by `propose`.
    fn accept(&mut self, seg: &PySegmentation) -> PyResult<()> {
        self.inner.accept(&seg.inner).map_err(err)
    }
    /// Works ahead: the weights, assembly and factorization of every connected piece of `parts`
    /// (all parts when None), so that the first stroke on each is a low-rank update.
    #[pyo3(signature = (parts=None, *, cancel=None))]
    fn prepare(&mut self, py: Python<'_>, parts: Option<&Bound<'_, PyAny>>, cancel: Option<PyRef<'_, PyCancel>>) -> PyResult<()> {
        let parts = counts("parts", parts)?;
        let inner = &mut self.inner;
        let cancel = cancel.as_deref();
        py.detach(|| with_cancel(cancel, |p| inner.prepare(parts.as_deref(), p))).map_err(err)
    }
    /// Re-scores a proposal for parameters that do not change the field, without solving.
    #[pyo3(signature = (seg, n_isolines=None, t=None, score_sigma=None, exclude_ends=None))]
    fn rescore(
        &self,
        py: Python<'_>,
        seg: &PySegmentation,
        n_isolines: Option<&Bound<'_, PyAny>>,
        t: Option<f64>,
        score_sigma: Option<f64>,
        exclude_ends: Option<bool>,
    ) -> PyResult<PySegmentation> {
        let n_isolines = opt_count("n_isolines", n_isolines)?;
        let cur = &self.inner.params;
        let p = Params {
            n_isolines: n_isolines.unwrap_or(cur.n_isolines),
            t: t.or(cur.t),
            score_sigma: score_sigma.unwrap_or(cur.score_sigma),
            exclude_ends: exclude_ends.unwrap_or(cur.exclude_ends),
            ..cur.clone()
        };
        let inner = &self.inner;
        let s = &seg.inner;
        let r = py.detach(|| inner.rescore(s, &p)).map_err(err)?;
        Ok(PySegmentation { inner: r, mesh: self.inner.mesh().clone() })
    }
    /// Bytes held by the cache of prepared parts (submeshes, analyses, factors).
    #[getter]
    fn cache_bytes(&self) -> usize {
        self.inner.cache_bytes()
    }
    /// The cache's byte budget (default: a quarter of the machine's memory).
    #[getter]
    fn cache_budget(&self) -> usize {
        self.inner.cache_budget()
    }
    /// Sets the cache's byte budget (`s.cache_budget = n`, like every setting: a property).
    #[setter]
    fn set_cache_budget(&mut self, bytes: &Bound<'_, PyAny>) -> PyResult<()> {
        self.inner.set_cache_budget(count("cache_budget", bytes)?);
        Ok(())
    }
    /// "auto" (default: "onering" on parts of at least 200,000 vertices where it applies, else
    /// "update"), "update" (a kept two-ring factor per part, each stroke a low-rank update),
    /// "onering" (a kept one-ring factor; least squares with uniform or cotangent weights) or
    /// "fresh" (factor every stroke: the exact direct path, for comparison).
    #[getter]
    fn solve_method(&self) -> &'static str {
        self.inner.solve_method().name()
    }
    #[setter]
    fn set_solve_method(&mut self, method: &str) -> PyResult<()> {
        let m = hs::SolveMethod::parse(method).map_err(err)?;
        self.inner.set_solve_method(m);
        Ok(())
    }
    /// Parts of at least this many vertices take "onering" under "auto" (where it applies).
    #[getter]
    fn one_ring_from(&self) -> usize {
        self.inner.one_ring_from()
    }
    #[setter]
    fn set_one_ring_from(&mut self, n_vertices: &Bound<'_, PyAny>) -> PyResult<()> {
        self.inner.set_one_ring_from(count("one_ring_from", n_vertices)?);
        Ok(())
    }
    /// The route the last proposal's field took ("update", "onering" or "fresh"; None before any).
    #[getter]
    fn last_route(&self) -> Option<&'static str> {
        self.inner.last_route().map(|m| m.name())
    }
    /// Plays the simulated user of docs/EVALUATION.md to reproduce a human segmentation on this
    /// Segmenter's mesh. Returns (labels, strokes, failed, skipped): strokes as
    /// (segment, neighbour, [start, end]).
    fn reproduce<'py>(
        &mut self,
        py: Python<'py>,
        human: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Vec<(usize, usize, Vec<usize>)>, usize, usize)> {
        let h = index_list(human, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
        let m = self.inner.mesh().clone();
        let h = m.labels_from_file(&h).map_err(err)?;
        let inner = &mut self.inner;
        let r = py.detach(|| hs::simulate::reproduce(inner, &h)).map_err(err)?;
        let strokes =
            r.strokes.into_iter().map(|x| (x.segment, x.neighbour, x.stroke.iter().map(|&v| m.vertex_to_file(v)).collect())).collect();
        Ok((labels_arr(py, &m.labels_to_file(&r.labels)), strokes, r.failed, r.skipped))
    }
    /// Back to one part with no history; cached factorizations are kept.
    fn reset(&mut self) {
        self.inner.reset()
    }
    fn undo(&mut self) -> bool {
        self.inner.undo()
    }
    fn redo(&mut self) -> bool {
        self.inner.redo()
    }
    /// (m,) int64 labels, one per triangle of the file.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        labels_arr(py, &self.inner.mesh().labels_to_file(self.inner.labels()))
    }
    #[getter]
    fn n_parts(&self) -> usize {
        self.inner.n_parts()
    }
}

/// METHOD.md 1's normals, one row per file vertex like `Mesh.vertices` (a vertex the repair
/// welded shares its twin's normal; one it dropped gets zeros).
#[pyfunction]
fn vertex_normals<'py>(py: Python<'py>, mesh: &PyMesh) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = &mesh.inner;
    let n = py.detach(|| {
        let n = hs::vertex_normals(m);
        let col = |c: usize| m.vertex_values_to_file(&n.iter().map(|p| p[c]).collect::<Vec<_>>(), 0.0);
        let (x, y, z) = (col(0), col(1), col(2));
        (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect::<Vec<[f64; 3]>>()
    });
    arr2(py, &n)
}

/// Returns (data, indices, indptr, n) of the CSR weight matrix.
#[pyfunction]
#[pyo3(signature = (mesh, kind="concavity", sigma=0.5))]
fn edge_weights_csr<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    kind: &str,
    sigma: f64,
) -> PyResult<CsrParts<'py>> {
    let (k, _) = params(kind, sigma, "dirichlet", 1.0)?;
    let w = py.detach(|| hs::edge_weights(&mesh.inner, k)).map_err(err)?;
    Ok(csr_parts(py, w))
}

#[pyfunction]
#[pyo3(signature = (mesh, kind="concavity", sigma=0.5))]
fn laplacian_csr<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    kind: &str,
    sigma: f64,
) -> PyResult<CsrParts<'py>> {
    let (k, _) = params(kind, sigma, "dirichlet", 1.0)?;
    let l = py.detach(|| hs::laplacian(&mesh.inner, k)).map_err(err)?;
    Ok(csr_parts(py, l))
}

type CsrParts<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>, usize);
fn csr_parts(py: Python<'_>, m: nalgebra_sparse::CsrMatrix<f64>) -> CsrParts<'_> {
    let n = m.nrows();
    let (offs, cols, vals) = m.disassemble();
    (
        vals.into_pyarray(py),
        cols.into_iter().map(|x| x as i64).collect::<Vec<_>>().into_pyarray(py),
        offs.into_iter().map(|x| x as i64).collect::<Vec<_>>().into_pyarray(py),
        n,
    )
}

#[pyfunction]
fn stroke_path<'py>(py: Python<'py>, mesh: &PyMesh, stroke: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let s = mesh.strokes_in(&[index_list(stroke, "stroke")?])?.remove(0);
    let p = py.detach(|| hs::stroke_path(&mesh.inner, &s)).map_err(err)?;
    Ok(labels_arr(py, &p.iter().map(|&v| mesh.inner.vertex_to_file(v)).collect::<Vec<_>>()))
}

/// The harmonic field of `strokes` (METHOD.md 4) with the defaults of `segment` and the
/// Segmenter: the preset's weights, formulation and constraints (`end_fraction`: under
/// "default", the path near each end; under "paper", the ends only), so that
/// `harmonic_field(mesh, s)` is `segment(mesh, s).field`.
#[pyfunction]
#[pyo3(signature = (mesh, strokes, formulation=None, weight=1000.0, kind=None, sigma=0.5, preset="default", end_fraction=None))]
#[allow(clippy::too_many_arguments)]
fn harmonic_field<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    strokes: &Bound<'py, PyAny>,
    formulation: Option<&str>,
    weight: f64,
    kind: Option<&str>,
    sigma: f64,
    preset: &str,
    end_fraction: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let s = mesh.strokes_in(&strokes_from(strokes)?)?;
    let p = make_params(preset, None, formulation, weight, kind, sigma, None, None, None, end_fraction, None)?;
    let u = py
        .detach(|| -> hs::Result<Vec<f64>> {
            hs::strokes::validate_strokes(&mesh.inner, &s)?;
            let constraints = hs::constraints::path_constraints(&mesh.inner, &s, p.end_fraction)?;
            mesh.solver(p.kind, p.formulation)?.solve(&constraints)
        })
        .map_err(err)?;
    Ok(mesh.inner.vertex_values_to_file(&u, 0.0).into_pyarray(py))
}

#[pyfunction]
fn isolines(py: Python<'_>, mesh: &PyMesh, u: &Bound<'_, PyAny>, values: &Bound<'_, PyAny>) -> PyResult<Vec<PyIsoline>> {
    let np = py.import("numpy")?;
    let u: Vec<f64> = np
        .call_method1("asarray", (u, np.getattr("float64")?))?
        .call_method0("ravel")?
        .call_method0("tolist")?
        .extract()?;
    let values: Vec<f64> = np
        .call_method1("atleast_1d", (np.call_method1("asarray", (values, np.getattr("float64")?))?,))?
        .call_method0("ravel")?
        .call_method0("tolist")?
        .extract()?;
    let u = mesh.inner.vertex_values_from_file(&u).map_err(err)?;
    let lines = py.detach(|| hs::isolines::isolines_many(&mesh.inner, &u, &values)).map_err(err)?;
    Ok(lines.into_iter().map(|l| PyIsoline::on_file(l, &mesh.inner)).collect())
}

#[pyfunction]
#[pyo3(signature = (radii, t=None, sigma=2.0))]
#[allow(clippy::type_complexity)]
fn score_isolines<'py>(
    py: Python<'py>,
    radii: Vec<f64>,
    t: Option<f64>,
    sigma: f64,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
    let s = hs::score_isolines(&radii, t, sigma).map_err(err)?;
    Ok((s.centreness.into_pyarray(py), s.concavity.into_pyarray(py), s.score.into_pyarray(py)))
}

#[pyfunction]
#[pyo3(signature = (mesh, strokes, n_isolines=None, formulation=None, weight=1000.0, kind=None, sigma=0.5, t=None, score_sigma=None, exclude_ends=None, preset="default", end_fraction=None, inside=None, outside=None, marks_in_field=None, boundary=None))]
#[allow(clippy::too_many_arguments)]
fn segment(
    py: Python<'_>,
    mesh: &PyMesh,
    strokes: &Bound<'_, PyAny>,
    n_isolines: Option<&Bound<'_, PyAny>>,
    formulation: Option<&str>,
    weight: f64,
    kind: Option<&str>,
    sigma: f64,
    t: Option<f64>,
    score_sigma: Option<f64>,
    exclude_ends: Option<bool>,
    preset: &str,
    end_fraction: Option<f64>,
    inside: Option<&Bound<'_, PyAny>>,
    outside: Option<&Bound<'_, PyAny>>,
    marks_in_field: Option<bool>,
    boundary: Option<&str>,
) -> PyResult<PySegmentation> {
    let input = cut_input(&mesh.inner, strokes, inside, outside)?;
    let n_isolines = opt_count("n_isolines", n_isolines)?;
    let p = make_params(preset, n_isolines, formulation, weight, kind, sigma, t, score_sigma, exclude_ends, end_fraction, marks_in_field)?;
    let b = boundary_from(boundary, preset, 1, 0.5, 1.0, hs::SnapParams::default())?;
    let m = &mesh.inner;
    let seg = py
        .detach(|| {
            if input.has_marks() || b != hs::Boundary::AsCut {
                // The Segmenter's first cut on the whole mesh (the start side labelled 1, as
                // `segment` labels it), with the preset's boundary mode.
                let mut s = hs::Segmenter::new(m.clone(), p)?;
                s.boundary = b;
                s.propose(input)
            } else {
                hs::segment(m, &input.strokes, &p)
            }
        })
        .map_err(err)?;
    Ok(PySegmentation { inner: seg, mesh: mesh.inner.clone() })
}

#[pyfunction]
fn read_seg<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let l = py.detach(|| hs::io::read_seg(&path)).map_err(err)?;
    Ok(labels_arr(py, &l))
}

#[pyfunction]
fn write_seg(py: Python<'_>, path: PathBuf, labels: &Bound<'_, PyAny>) -> PyResult<()> {
    let l = index_list(labels, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
    py.detach(|| hs::io::write_seg(&path, &l)).map_err(err)
}

/// Writes each part as `dir/part_<k>.<ext>` (obj, ply or off); returns the paths.
#[pyfunction]
#[pyo3(signature = (mesh, labels, directory, ext="obj"))]
fn write_parts(py: Python<'_>, mesh: &PyMesh, labels: &Bound<'_, PyAny>, directory: PathBuf, ext: &str) -> PyResult<Vec<PathBuf>> {
    let l = index_list(labels, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
    py.detach(|| hs::export::write_parts(&mesh.inner, &l, &directory, ext)).map_err(err)
}

/// Writes the whole mesh as PLY with one colour per face from its label.
#[pyfunction]
fn write_colored_ply(py: Python<'_>, mesh: &PyMesh, labels: &Bound<'_, PyAny>, path: PathBuf) -> PyResult<()> {
    let l = index_list(labels, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
    py.detach(|| hs::export::write_colored_ply(&mesh.inner, &l, &path)).map_err(err)
}

/// The labelling problem of METHOD.md 8.2 on a band, and its exact minimum: returns
/// (faces, cost_start, cost_end, pairs (k, l, weight), min_energy, start labels of the band faces).
#[pyfunction]
#[pyo3(signature = (mesh, field, tau, band, start_side, eta=0.5, lam=1.0))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn boundary_min_cut(
    py: Python<'_>,
    mesh: &PyMesh,
    field: Vec<f64>,
    tau: f64,
    band: Vec<bool>,
    start_side: Vec<bool>,
    eta: f64,
    lam: f64,
) -> PyResult<(Vec<usize>, Vec<f64>, Vec<f64>, Vec<(usize, usize, f64)>, f64, Vec<bool>)> {
    let (g, labels, e) = py
        .detach(|| -> hs::Result<_> {
            let g = hs::boundary::boundary_graph(&mesh.inner, &field, tau, &band, &start_side, eta, lam)?;
            let (labels, e) = hs::boundary::min_cut(&g);
            Ok((g, labels, e))
        })
        .map_err(err)?;
    Ok((g.faces, g.cost_start, g.cost_end, g.pairs, e, labels))
}

type SnapGraphParts = (Vec<usize>, Vec<f64>, Vec<f64>, Vec<(usize, usize, f64)>, Vec<bool>, Vec<usize>, f64, Vec<bool>);

/// The snapping cut's labelling problem (the `harmseg::snap` module doc) and its exact minimum, on
/// `mesh.repaired`'s ids: returns (free faces, cost_start, cost_end, pairs (k, l, weight), side of
/// every face (free faces: their field side), seed faces, min energy of the free faces' graph,
/// start labels of the free faces at that minimum).
#[pyfunction]
#[pyo3(signature = (mesh, field, tau, half_width, strokes, inside=None, outside=None, lam=None, band=None, reach=None, crease=None, wall=None))]
#[allow(clippy::too_many_arguments)]
fn snap_graph(
    py: Python<'_>,
    mesh: &PyMesh,
    field: Vec<f64>,
    tau: f64,
    half_width: f64,
    strokes: &Bound<'_, PyAny>,
    inside: Option<&Bound<'_, PyAny>>,
    outside: Option<&Bound<'_, PyAny>>,
    lam: Option<f64>,
    band: Option<f64>,
    reach: Option<f64>,
    crease: Option<f64>,
    wall: Option<f64>,
) -> PyResult<SnapGraphParts> {
    let input = cut_input_raw(strokes, inside, outside)?;
    let p = snap_params(lam, band, reach, crease, wall);
    let (g, labels, e) = py
        .detach(|| -> hs::Result<_> {
            let g = hs::snap::snap_graph(&mesh.inner, &field, tau, half_width, &input, &p)?;
            let (labels, e) = hs::boundary::min_cut(&g.graph);
            Ok((g, labels, e))
        })
        .map_err(err)?;
    let hs::snap::SnapGraph { graph, side, seeds } = g;
    Ok((graph.faces, graph.cost_start, graph.cost_end, graph.pairs, side, seeds, e, labels))
}

/// The snapping cut (the `harmseg::snap` module doc) on `mesh.repaired`'s ids: the start side,
/// one flag per face.
#[pyfunction]
#[pyo3(signature = (mesh, field, tau, half_width, strokes, inside=None, outside=None, lam=None, band=None, reach=None, crease=None, wall=None))]
#[allow(clippy::too_many_arguments)]
fn snap_cut<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    field: Vec<f64>,
    tau: f64,
    half_width: f64,
    strokes: &Bound<'py, PyAny>,
    inside: Option<&Bound<'py, PyAny>>,
    outside: Option<&Bound<'py, PyAny>>,
    lam: Option<f64>,
    band: Option<f64>,
    reach: Option<f64>,
    crease: Option<f64>,
    wall: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    let input = cut_input_raw(strokes, inside, outside)?;
    let p = snap_params(lam, band, reach, crease, wall);
    let side = py.detach(|| hs::snap::snap_cut(&mesh.inner, &field, tau, half_width, &input, &p)).map_err(err)?;
    Ok(side.into_pyarray(py))
}

/// The band of METHOD.md 8.1 around the level set `u = tau` (one flag per face).
#[pyfunction]
fn refinement_band(mesh: &PyMesh, field: Vec<f64>, tau: f64) -> PyResult<Vec<bool>> {
    if field.len() != mesh.inner.n_vertices() {
        return Err(bad(format!("the field has {} values for {} vertices", field.len(), mesh.inner.n_vertices())));
    }
    Ok(hs::refine::band(&mesh.inner, &field, tau))
}

/// The simulated user's strokes for a human segmentation: (segment, neighbour, [start, end]).
#[pyfunction]
fn simulate_strokes(py: Python<'_>, mesh: &PyMesh, labels: &Bound<'_, PyAny>) -> PyResult<Vec<(usize, usize, Vec<usize>)>> {
    let l = index_list(labels, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
    let l = mesh.inner.labels_from_file(&l).map_err(err)?;
    let s = py.detach(|| hs::simulate::simulate_strokes(&mesh.inner, &l)).map_err(err)?;
    let m = &mesh.inner;
    Ok(s.into_iter().map(|x| (x.segment, x.neighbour, x.stroke.iter().map(|&v| m.vertex_to_file(v)).collect())).collect())
}

/// The benchmark evaluation of docs/EVALUATION.md on this machine (`jobs` threads): returns
/// (one JSON model result per model, the report as a dict of CSV/Markdown texts), written to
/// `out` when given. The same code as `harmseg eval`.
#[pyfunction]
#[pyo3(signature = (psb, ids=None, variants=None, protocol="one-stroke", jobs=1, max_segs=0, out=None, progress=true))]
#[allow(clippy::too_many_arguments)]
fn eval_benchmark(
    py: Python<'_>,
    psb: PathBuf,
    ids: Option<Vec<usize>>,
    variants: Option<Vec<String>>,
    protocol: &str,
    jobs: usize,
    max_segs: usize,
    out: Option<PathBuf>,
    progress: bool,
) -> PyResult<(Vec<String>, HashMap<String, String>)> {
    use hs::eval::{EvalOptions, Protocol};
    let opts = EvalOptions {
        variants: variants.unwrap_or_else(|| vec!["default".into()]),
        protocol: Protocol::parse(protocol).map_err(err)?,
        max_segs,
    };
    let (results, rep) = py
        .detach(|| -> hs::Result<_> {
            for v in &opts.variants {
                hs::eval::variant(v)?;
            }
            let ids = match ids {
                Some(i) => i,
                None => hs::eval::model_ids(&psb)?,
            };
            let results = hs::eval::eval_models(&psb, &ids, &opts, jobs, progress)?;
            let rep = hs::eval::report(&results, opts.protocol.name());
            if let Some(o) = &out {
                rep.write(o)?;
            }
            Ok((results, rep))
        })
        .map_err(err)?;
    Ok((results.iter().map(|r| r.to_json()).collect(), report_dict(rep)))
}

fn report_dict(rep: hs::eval::Report) -> HashMap<String, String> {
    HashMap::from([
        ("results.csv".to_string(), rep.results_csv),
        ("models.csv".to_string(), rep.models_csv),
        ("categories.csv".to_string(), rep.categories_csv),
        ("summary.md".to_string(), rep.summary_md),
    ])
}

/// One model of the benchmark evaluation (one Dask task): its result as JSON.
#[pyfunction]
#[pyo3(signature = (psb, model, variants=None, protocol="one-stroke", max_segs=0))]
fn eval_model(py: Python<'_>, psb: PathBuf, model: usize, variants: Option<Vec<String>>, protocol: &str, max_segs: usize) -> PyResult<String> {
    use hs::eval::{EvalOptions, Protocol};
    let opts = EvalOptions {
        variants: variants.unwrap_or_else(|| vec!["default".into()]),
        protocol: Protocol::parse(protocol).map_err(err)?,
        max_segs,
    };
    py.detach(|| hs::eval::eval_model(&psb, model, &opts)).map(|r| r.to_json()).map_err(err)
}

/// The report (CSV and Markdown texts) of model results given as JSON, written to `out` when
/// given.
#[pyfunction]
#[pyo3(signature = (results, protocol="one-stroke", out=None))]
fn eval_report(py: Python<'_>, results: Vec<String>, protocol: &str, out: Option<PathBuf>) -> PyResult<HashMap<String, String>> {
    let protocol = hs::eval::Protocol::parse(protocol).map_err(err)?;
    let rep = py
        .detach(|| -> hs::Result<_> {
            let r = results.iter().map(|s| hs::eval::ModelResult::from_json(s)).collect::<hs::Result<Vec<_>>>()?;
            let rep = hs::eval::report(&r, protocol.name());
            if let Some(o) = &out {
                rep.write(o)?;
            }
            Ok(rep)
        })
        .map_err(err)?;
    Ok(report_dict(rep))
}

/// The named evaluation variants.
#[pyfunction]
fn eval_variants() -> Vec<&'static str> {
    hs::eval::VARIANTS.to_vec()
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
