//! `harmseg_rs.Segmenter`, the document every client edits, and `Cancel`, the token that stops its long work.

use harmseg::{self as hs, Params};
use numpy::PyArray1;
use pyo3::prelude::*;
use std::path::PathBuf;
use crate::{bad, err};
use crate::convert::*;
use crate::mesh::PyMesh;
use crate::segmentation::*;

/// A cancellation token for long work (`Segmenter.propose`, `Segmenter.prepare`): set it from
/// any thread with `cancel()` and the work stops at its next check with `harmseg_rs.Cancelled`.
/// A client running the Segmenter on a worker thread (Blender, a notebook) drops superseded work
/// with it, like the viewer's worker.
#[pyclass(name = "Cancel", module = "harmseg_rs._core", frozen)]
pub struct PyCancel {
    pub(crate) flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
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
pub(crate) fn with_cancel<T>(cancel: Option<&PyCancel>, f: impl FnOnce(&hs::Progress) -> T) -> T {
    let never = std::sync::atomic::AtomicBool::new(false);
    let flag = cancel.map_or(&never, |c| &*c.flag);
    f(&hs::Progress { report: &|_: &str, _: f32| {}, cancel: flag })
}

/// Successive cuts on one mesh, factorizations cached.
#[pyclass(name = "Segmenter", module = "harmseg_rs")]
pub(crate) struct PySegmenter {
    pub(crate) inner: hs::Segmenter,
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
    /// The session as JSON text (what `save_session` writes, with the mesh path absolute), for
    /// a client that keeps it in memory rather than in a file (Blender stores it on the mesh).
    #[pyo3(signature = (mesh_path=None))]
    fn session_json(&self, py: Python<'_>, mesh_path: Option<PathBuf>) -> PyResult<String> {
        let inner = &self.inner;
        py.detach(|| hs::session::Session::from_segmenter(mesh_path.as_deref(), inner)?.to_json_absolute()).map_err(err)
    }
    /// Replays a session from its JSON text (`session_json`, or a session file's contents; a
    /// relative mesh path is taken from the current folder), as `load_session` does.
    #[staticmethod]
    #[pyo3(signature = (text, mesh=None, *, strict=false))]
    fn from_session_json(py: Python<'_>, text: &str, mesh: Option<&PyMesh>, strict: bool) -> PyResult<Self> {
        let here = std::env::current_dir().unwrap_or_default();
        let session = hs::session::Session::from_json(text.as_bytes(), &here).map_err(err)?;
        replay(py, session, mesh, strict)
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
        let session = py.detach(|| hs::session::Session::load(&path)).map_err(err)?;
        replay(py, session, mesh, strict)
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
        self.cut(py, strokes, inside, outside, cancel, false)
    }
    /// A quick look at the cut `propose` would make, with the same arguments: the field is
    /// solved on the part's coarse proxy and prolonged (parts of at least `preview_sizes[0]`
    /// vertices; smaller ones get the exact proposal). The result's `is_preview` says which it
    /// is; `accept` refuses a preview.
    #[pyo3(signature = (strokes, inside=None, outside=None, *, cancel=None))]
    fn preview(
        &mut self,
        py: Python<'_>,
        strokes: &Bound<'_, PyAny>,
        inside: Option<&Bound<'_, PyAny>>,
        outside: Option<&Bound<'_, PyAny>>,
        cancel: Option<PyRef<'_, PyCancel>>,
    ) -> PyResult<PySegmentation> {
        self.cut(py, strokes, inside, outside, cancel, true)
    }
    /// `(from_vertices, proxy_vertices)`: parts of at least `from_vertices` vertices preview on a
    /// proxy of about `proxy_vertices` vertices.
    #[getter]
    fn preview_sizes(&self) -> (usize, usize) {
        self.inner.preview_sizes()
    }
    #[setter]
    fn set_preview_sizes(&mut self, sizes: (Bound<'_, PyAny>, Bound<'_, PyAny>)) -> PyResult<()> {
        let from = count("preview_sizes[0]", &sizes.0)?;
        let vertices = count("preview_sizes[1]", &sizes.1)?;
        self.inner.set_preview(from, vertices);
        Ok(())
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
        let r = py.detach(|| hs::eval::simulate::reproduce(inner, &h)).map_err(err)?;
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
    /// The mesh this Segmenter cuts (the same mesh in Rust: its ids are the Segmenter's).
    #[getter]
    fn mesh(&self) -> PyMesh {
        PyMesh::of(self.inner.mesh().clone())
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

/// Replays a session (onto `mesh` if given): a replay whose labels differ in a few triangles
/// opens with a `UserWarning` that counts them; `strict` refuses any difference.
fn replay(py: Python<'_>, session: hs::session::Session, mesh: Option<&PyMesh>, strict: bool) -> PyResult<PySegmenter> {
    let m = mesh.map(|m| m.inner.clone());
    let check = if strict { hs::session::ReplayCheck::Strict } else { hs::session::ReplayCheck::Tolerant };
    let r = py.detach(|| session.replay_checked(m, check, &hs::Progress::none())).map_err(err)?;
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

impl PySegmenter {
    /// `propose` (or, with `preview`, `preview`) with the GIL released.
    fn cut(
        &mut self,
        py: Python<'_>,
        strokes: &Bound<'_, PyAny>,
        inside: Option<&Bound<'_, PyAny>>,
        outside: Option<&Bound<'_, PyAny>>,
        cancel: Option<PyRef<'_, PyCancel>>,
        preview: bool,
    ) -> PyResult<PySegmentation> {
        let input = cut_input(self.inner.mesh(), strokes, inside, outside)?;
        let inner = &mut self.inner;
        let cancel = cancel.as_deref();
        let seg = py
            .detach(|| {
                with_cancel(cancel, |p| if preview { inner.preview_with(input, p) } else { inner.propose_with(input, p) })
            })
            .map_err(err)?;
        Ok(PySegmentation { inner: seg, mesh: self.inner.mesh().clone() })
    }
}
