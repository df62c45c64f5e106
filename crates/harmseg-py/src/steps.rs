//! One function per step of METHOD.md (normals, weights, Laplacian, paths, field, isolines, scores, the cut, the boundary, the snapping cut), on plain arrays, for the reference tests and for users who compose their own pipeline.

use harmseg::{self as hs};
use numpy::{PyArray1, PyArray2, IntoPyArray};
use pyo3::prelude::*;
use crate::{bad, err};
use crate::convert::*;
use crate::mesh::PyMesh;
use crate::segmentation::*;

/// METHOD.md 1's normals, one row per file vertex like `Mesh.vertices` (a vertex the repair
/// welded shares its twin's normal; one it dropped gets zeros).
#[pyfunction]
pub(crate) fn vertex_normals<'py>(py: Python<'py>, mesh: &PyMesh) -> PyResult<Bound<'py, PyArray2<f64>>> {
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
pub(crate) fn edge_weights_csr<'py>(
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
pub(crate) fn laplacian_csr<'py>(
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
pub(crate) fn csr_parts(py: Python<'_>, m: nalgebra_sparse::CsrMatrix<f64>) -> CsrParts<'_> {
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
pub(crate) fn stroke_path<'py>(py: Python<'py>, mesh: &PyMesh, stroke: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<i64>>> {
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
pub(crate) fn harmonic_field<'py>(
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
            hs::field::strokes::validate_strokes(&mesh.inner, &s)?;
            let constraints = hs::field::constraints::path_constraints(&mesh.inner, &s, p.end_fraction)?;
            mesh.solver(p.kind, p.formulation)?.solve(&constraints)
        })
        .map_err(err)?;
    Ok(mesh.inner.vertex_values_to_file(&u, 0.0).into_pyarray(py))
}

#[pyfunction]
pub(crate) fn isolines(py: Python<'_>, mesh: &PyMesh, u: &Bound<'_, PyAny>, values: &Bound<'_, PyAny>) -> PyResult<Vec<PyIsoline>> {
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
    let lines = py.detach(|| hs::cut::isolines::isolines_many(&mesh.inner, &u, &values)).map_err(err)?;
    Ok(lines.into_iter().map(|l| PyIsoline::on_file(l, &mesh.inner)).collect())
}

#[pyfunction]
#[pyo3(signature = (radii, t=None, sigma=2.0))]
#[allow(clippy::type_complexity)]
pub(crate) fn score_isolines<'py>(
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
pub(crate) fn segment(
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

/// The labelling problem of METHOD.md 8.2 on a band, and its exact minimum: returns
/// (faces, cost_start, cost_end, pairs (k, l, weight), min_energy, start labels of the band faces).
#[pyfunction]
#[pyo3(signature = (mesh, field, tau, band, start_side, eta=0.5, lam=1.0))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn boundary_min_cut(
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
            let g = hs::cut::boundary::boundary_graph(&mesh.inner, &field, tau, &band, &start_side, eta, lam)?;
            let (labels, e) = hs::cut::boundary::min_cut(&g);
            Ok((g, labels, e))
        })
        .map_err(err)?;
    Ok((g.faces, g.cost_start, g.cost_end, g.pairs, e, labels))
}

type SnapGraphParts = (Vec<usize>, Vec<f64>, Vec<f64>, Vec<(usize, usize, f64)>, Vec<bool>, Vec<usize>, f64, Vec<bool>);

/// The snapping cut's labelling problem (the `harmseg::cut::snap` module doc) and its exact minimum, on
/// `mesh.repaired`'s ids: returns (free faces, cost_start, cost_end, pairs (k, l, weight), side of
/// every face (free faces: their field side), seed faces, min energy of the free faces' graph,
/// start labels of the free faces at that minimum).
#[pyfunction]
#[pyo3(signature = (mesh, field, tau, half_width, strokes, inside=None, outside=None, lam=None, band=None, reach=None, crease=None, wall=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn snap_graph(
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
            let g = hs::cut::snap::snap_graph(&mesh.inner, &field, tau, half_width, &input, &p)?;
            let (labels, e) = hs::cut::boundary::min_cut(&g.graph);
            Ok((g, labels, e))
        })
        .map_err(err)?;
    let hs::cut::snap::SnapGraph { graph, side, seeds } = g;
    Ok((graph.faces, graph.cost_start, graph.cost_end, graph.pairs, side, seeds, e, labels))
}

/// The snapping cut (the `harmseg::cut::snap` module doc) on `mesh.repaired`'s ids: the start side,
/// one flag per face.
#[pyfunction]
#[pyo3(signature = (mesh, field, tau, half_width, strokes, inside=None, outside=None, lam=None, band=None, reach=None, crease=None, wall=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn snap_cut<'py>(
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
    let side = py.detach(|| hs::cut::snap::snap_cut(&mesh.inner, &field, tau, half_width, &input, &p)).map_err(err)?;
    Ok(side.into_pyarray(py))
}

/// The band of METHOD.md 8.1 around the level set `u = tau` (one flag per face).
#[pyfunction]
pub(crate) fn refinement_band(mesh: &PyMesh, field: Vec<f64>, tau: f64) -> PyResult<Vec<bool>> {
    if field.len() != mesh.inner.n_vertices() {
        return Err(bad(format!("the field has {} values for {} vertices", field.len(), mesh.inner.n_vertices())));
    }
    Ok(hs::cut::refine::band(&mesh.inner, &field, tau))
}
