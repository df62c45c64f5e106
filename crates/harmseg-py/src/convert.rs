//! Python arguments to the library's types (numpy arrays, strokes, marks, parameters) and results back to numpy: every bad argument becomes a `HarmsegError` with a message.

use harmseg::{self as hs, Formulation, Params, WeightKind};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods, IntoPyArray};
use pyo3::prelude::*;
use crate::{bad, err};

/// `numpy.asarray(x, dtype=float64)` as an (n,3) array, else HarmsegError.
pub(crate) fn points_from(py: Python<'_>, x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f64; 3]>> {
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
pub(crate) fn faces_from(py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<Vec<[usize; 3]>> {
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

pub(crate) fn index_list(x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<usize>> {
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
pub(crate) fn opt_count(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    v.filter(|x| !x.is_none()).map(|x| count(name, x)).transpose()
}

/// Parts or rows as a list of [`count`]s.
pub(crate) fn counts(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<usize>>> {
    let Some(v) = v.filter(|x| !x.is_none()) else { return Ok(None) };
    let items: Vec<Bound<'_, PyAny>> = v
        .try_iter()
        .map_err(|_| bad(format!("invalid parameter: {name} must be a list of non-negative integers")))?
        .collect::<PyResult<_>>()?;
    items.iter().map(|x| count(name, x)).collect::<PyResult<Vec<_>>>().map(Some)
}

pub(crate) fn strokes_from(x: &Bound<'_, PyAny>) -> PyResult<Vec<Vec<usize>>> {
    let list: Vec<Bound<'_, PyAny>> = x
        .try_iter()
        .map_err(|_| bad("invalid stroke: strokes must be a list of strokes (each a list of vertex ids)".into()))?
        .collect::<PyResult<_>>()?;
    list.iter().enumerate().map(|(i, s)| index_list(s, &format!("stroke {i}"))).collect()
}

/// `inside` / `outside` of a cut: None (no marks), a list of marks, each mark one vertex id (a
/// click) or a sequence of ids (a painted stroke), Python or numpy integers; a bare integer is
/// one click. File vertex ids; bad values are HarmsegErrors naming the mark.
pub(crate) fn marks_from(x: Option<&Bound<'_, PyAny>>, inside: bool) -> PyResult<Vec<Vec<usize>>> {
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
pub(crate) fn cut_input(
    mesh: &hs::Mesh,
    strokes: &Bound<'_, PyAny>,
    inside: Option<&Bound<'_, PyAny>>,
    outside: Option<&Bound<'_, PyAny>>,
) -> PyResult<hs::CutInput> {
    let input = hs::CutInput::new(strokes_from(strokes)?).with_marks(marks_from(inside, true)?, marks_from(outside, false)?);
    input.from_file(mesh).map_err(err)
}

/// A cut's input in `mesh`'s own ids (no file mapping), for the plain-array functions.
pub(crate) fn cut_input_raw(
    strokes: &Bound<'_, PyAny>,
    inside: Option<&Bound<'_, PyAny>>,
    outside: Option<&Bound<'_, PyAny>>,
) -> PyResult<hs::CutInput> {
    Ok(hs::CutInput::new(strokes_from(strokes)?).with_marks(marks_from(inside, true)?, marks_from(outside, false)?))
}

/// The snapping cut's parameters: each None takes `SnapParams::default()`'s value.
pub(crate) fn snap_params(lambda: Option<f64>, band: Option<f64>, reach: Option<f64>, crease: Option<f64>, wall: Option<f64>) -> hs::SnapParams {
    let d = hs::SnapParams::default();
    hs::SnapParams {
        lambda: lambda.unwrap_or(d.lambda),
        band: band.unwrap_or(d.band),
        reach: reach.unwrap_or(d.reach),
        crease: crease.unwrap_or(d.crease),
        wall: wall.unwrap_or(d.wall),
    }
}

pub(crate) fn params(kind: &str, sigma: f64, formulation: &str, weight: f64) -> PyResult<(WeightKind, Formulation)> {
    if !sigma.is_finite() {
        return Err(bad(format!("invalid parameter: sigma must be finite, got {sigma}")));
    }
    Ok((WeightKind::parse(kind, sigma).map_err(err)?, Formulation::parse(formulation, weight).map_err(err)?))
}

pub(crate) fn arr2<'py>(py: Python<'py>, rows: &[[f64; 3]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let a = PyArray1::from_vec(py, flat).reshape([rows.len(), 3])?;
    Ok(a)
}
pub(crate) fn readonly<'py, T>(a: Bound<'py, T>) -> PyResult<Bound<'py, T>> {
    a.as_any().call_method1("setflags", (false,))?;
    Ok(a)
}
pub(crate) fn labels_arr<'py>(py: Python<'py>, l: &[usize]) -> Bound<'py, PyArray1<i64>> {
    l.iter().map(|&x| x as i64).collect::<Vec<_>>().into_pyarray(py)
}

/// Strokes in the repaired mesh's ids -> file vertex ids.
pub(crate) fn file_strokes(m: &hs::Mesh, s: &[Vec<usize>]) -> Vec<Vec<usize>> {
    s.iter().map(|st| st.iter().map(|&v| m.vertex_to_file(v)).collect()).collect()
}

/// The boundary mode named `boundary` (`None`: the preset's, the snapping cut for "default" and
/// the isoline for "paper"); `snap` takes the snapping cut's parameters (the others ignore them).
pub(crate) fn boundary_from(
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
pub(crate) fn make_params(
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
