//! The simulated user and the benchmark run (`harmseg eval` from Python, locally or one model per task).

use harmseg::{self as hs};
use pyo3::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
use crate::{bad, err};
use crate::convert::*;
use crate::mesh::PyMesh;

/// The simulated user's strokes for a human segmentation: (segment, neighbour, [start, end]).
#[pyfunction]
pub(crate) fn simulate_strokes(py: Python<'_>, mesh: &PyMesh, labels: &Bound<'_, PyAny>) -> PyResult<Vec<(usize, usize, Vec<usize>)>> {
    let l = index_list(labels, "labels").map_err(|_| bad("labels must be a sequence of non-negative integers".into()))?;
    let l = mesh.inner.labels_from_file(&l).map_err(err)?;
    let s = py.detach(|| hs::eval::simulate::simulate_strokes(&mesh.inner, &l)).map_err(err)?;
    let m = &mesh.inner;
    Ok(s.into_iter().map(|x| (x.segment, x.neighbour, x.stroke.iter().map(|&v| m.vertex_to_file(v)).collect())).collect())
}

/// The benchmark evaluation of docs/EVALUATION.md on this machine (`jobs` threads): returns
/// (one JSON model result per model, the report as a dict of CSV/Markdown texts), written to
/// `out` when given. The same code as `harmseg eval`.
#[pyfunction]
#[pyo3(signature = (psb, ids=None, variants=None, protocol="one-stroke", jobs=1, max_segs=0, out=None, progress=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn eval_benchmark(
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
            let results = hs::eval::eval_models_with_bar(&psb, &ids, &opts, jobs, progress)?;
            let rep = hs::eval::report(&results, opts.protocol.name());
            if let Some(o) = &out {
                rep.write(o)?;
            }
            Ok((results, rep))
        })
        .map_err(err)?;
    Ok((results.iter().map(|r| r.to_json()).collect(), report_dict(rep)))
}

pub(crate) fn report_dict(rep: hs::eval::Report) -> HashMap<String, String> {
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
pub(crate) fn eval_model(py: Python<'_>, psb: PathBuf, model: usize, variants: Option<Vec<String>>, protocol: &str, max_segs: usize) -> PyResult<String> {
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
pub(crate) fn eval_report(py: Python<'_>, results: Vec<String>, protocol: &str, out: Option<PathBuf>) -> PyResult<HashMap<String, String>> {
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
pub(crate) fn eval_variants() -> Vec<&'static str> {
    hs::eval::VARIANTS.to_vec()
}
