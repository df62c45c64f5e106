//! `harmseg eval`: the method scored on the Princeton Segmentation Benchmark with a simulated user
//! (the protocols of `docs/EVALUATION.md`). One implementation for the command line, Python's
//! `hs.eval_benchmark` (locally or one task per model on a Dask cluster) and
//! `benchmarks/eval.py`.
//!
//! The unit of work is one model ([`eval_model`]): every variant on every human segmentation of
//! it. [`report`] turns the models' results into the tables (CSV and Markdown); it depends only on
//! the results, so a run split over machines gives the same files as a local one.

use crate::error::{HarmsegError, Result};
use crate::progress::{Progress, TextBar};
use crate::field::{Formulation, WeightKind};
use super::metrics::{evaluate, rand_index_error};
use crate::cut::{Boundary, Params};
use crate::segmenter::Segmenter;
use super::simulate::{reproduce_corrective, reproduce_corrective_marks, CorrectiveOptions, CorrectiveRun, SegmenterCutter};
use crate::Mesh;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// The benchmark's categories, 20 model ids each (ids 1-20 are Human, ...).
pub const CATEGORIES: [&str; 20] = [
    "Human",
    "Cup",
    "Glasses",
    "Airplane",
    "Ant",
    "Chair",
    "Octopus",
    "Table",
    "Teddy",
    "Hand",
    "Plier",
    "Fish",
    "Bird",
    "Spring",
    "Armadillo",
    "Bust",
    "Mech",
    "Bearing",
    "Vase",
    "FourLeg",
];

pub fn category(model: usize) -> &'static str {
    CATEGORIES[(model.max(1) - 1) / 20 % 20]
}

/// How the simulated user plays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Protocol {
    /// One stroke per target segment, no corrections.
    OneStroke,
    /// The corrective user: up to `max_strokes` strokes per target until the IoU reaches
    /// `target_iou`; 1 - RI is also measured with the cap at 1, 2 and 3 strokes.
    Corrective(CorrectiveOptions),
    /// The corrective user with side marks: the first stroke, then one click per correction
    /// (each click one input, up to `max_strokes` inputs per target).
    CorrectiveMarks(CorrectiveOptions),
}

impl Protocol {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "one-stroke" | "one_stroke" => Ok(Protocol::OneStroke),
            "corrective" => Ok(Protocol::Corrective(CorrectiveOptions::default())),
            "corrective-marks" | "corrective_marks" => Ok(Protocol::CorrectiveMarks(CorrectiveOptions::default())),
            other => Err(HarmsegError::InvalidParameter(format!(
                "unknown protocol '{other}' (expected 'one-stroke', 'corrective' or 'corrective-marks')"
            ))),
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Protocol::OneStroke => "one-stroke",
            Protocol::Corrective(_) => "corrective",
            Protocol::CorrectiveMarks(_) => "corrective-marks",
        }
    }
    /// The most inputs per target.
    pub fn cap(&self) -> usize {
        match self {
            Protocol::OneStroke => 1,
            Protocol::Corrective(c) | Protocol::CorrectiveMarks(c) => c.max_strokes,
        }
    }
}

/// The named variants (docs/EVALUATION.md has what each measures).
pub const VARIANTS: &[&str] = &[
    "default",
    "paper",
    "cotangent",
    "dirichlet",
    "isolines30",
    "isolines30_s4",
    "optimized",
    "exact",
    "interior",
    "cotangent_interior",
    "snap",
    "as_cut",
];

/// The parameters of a variant: one of [`VARIANTS`], or `BASE:key=value:key=value...` with BASE a
/// named variant and keys `kind`, `sigma`, `formulation`, `weight`, `n_isolines`, `t`,
/// `score_sigma`, `exclude_ends`, `end_fraction`, `marks_in_field`, `boundary` (`as_cut`,
/// `optimize`, `exact`, `snap`), `levels`, `eta`, `lambda` (optimize), `snap_lambda`, `band`,
/// `reach`, `crease`, `wall` (snap).
pub fn variant(spec: &str) -> Result<(Params, Boundary)> {
    let mut parts = spec.split(':');
    let base = parts.next().unwrap_or("");
    let paper = Params::paper();
    let (mut p, mut b) = match base {
        "default" => (Params::default(), Boundary::default()),
        "as_cut" => (Params::default(), Boundary::AsCut),
        "paper" => (paper, Boundary::AsCut),
        "cotangent" => (
            Params {
                kind: WeightKind::Cotangent,
                ..paper
            },
            Boundary::AsCut,
        ),
        "dirichlet" => (
            Params {
                formulation: Formulation::Dirichlet,
                ..paper
            },
            Boundary::AsCut,
        ),
        "isolines30" => (
            Params {
                n_isolines: 30,
                ..paper
            },
            Boundary::AsCut,
        ),
        "isolines30_s4" => (
            Params {
                n_isolines: 30,
                score_sigma: 4.0,
                ..paper
            },
            Boundary::AsCut,
        ),
        "optimized" => (
            paper,
            Boundary::Optimize {
                levels: 1,
                eta: 0.5,
                lambda: 1.0,
            },
        ),
        "exact" => (paper, Boundary::Exact),
        "interior" => (
            Params {
                exclude_ends: true,
                ..paper
            },
            Boundary::AsCut,
        ),
        "cotangent_interior" => (
            Params {
                kind: WeightKind::Cotangent,
                exclude_ends: true,
                ..paper
            },
            Boundary::AsCut,
        ),
        "snap" => (Params::default(), Boundary::snap()),
        other => {
            return Err(HarmsegError::InvalidParameter(format!(
                "unknown variant '{other}' (known: {})",
                VARIANTS.join(", ")
            )))
        }
    };
    let (mut levels, mut eta, mut lambda) = (1usize, 0.5f64, 1.0f64);
    let mut snap = match b {
        Boundary::Snap(sp) => sp,
        _ => crate::cut::SnapParams::default(),
    };
    let mut boundary_name: Option<String> = None;
    let mut sigma: Option<f64> = None;
    let mut kind_name: Option<String> = None;
    let mut weight: Option<f64> = None;
    let mut formulation_name: Option<String> = None;
    for kv in parts {
        let (k, v) = kv.split_once('=').ok_or_else(|| {
            HarmsegError::InvalidParameter(format!("variant '{spec}': '{kv}' is not key=value"))
        })?;
        let num = |v: &str| -> Result<f64> {
            v.parse::<f64>().map_err(|_| {
                HarmsegError::InvalidParameter(format!("variant '{spec}': {k}={v} is not a number"))
            })
        };
        match k {
            "kind" => kind_name = Some(v.into()),
            "sigma" => sigma = Some(num(v)?),
            "formulation" => formulation_name = Some(v.into()),
            "weight" => weight = Some(num(v)?),
            "n_isolines" => p.n_isolines = num(v)? as usize,
            "t" => p.t = if v == "none" { None } else { Some(num(v)?) },
            "score_sigma" => p.score_sigma = num(v)?,
            "exclude_ends" => p.exclude_ends = matches!(v, "1" | "true" | "yes"),
            "end_fraction" => p.end_fraction = num(v)?,
            "boundary" => boundary_name = Some(v.into()),
            "levels" => levels = num(v)? as usize,
            "eta" => eta = num(v)?,
            "lambda" => lambda = num(v)?,
            "marks_in_field" => p.marks_in_field = matches!(v, "1" | "true" | "yes"),
            "snap_lambda" => snap.lambda = num(v)?,
            "band" => snap.band = num(v)?,
            "reach" => snap.reach = num(v)?,
            "crease" => snap.crease = num(v)?,
            "wall" => snap.wall = num(v)?,
            other => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "variant '{spec}': unknown key '{other}'"
                )))
            }
        }
    }
    if kind_name.is_some() || sigma.is_some() {
        let cur_sigma = match p.kind {
            WeightKind::Concavity { sigma } => sigma,
            _ => 0.5,
        };
        let name = kind_name.unwrap_or_else(|| p.kind.name().into());
        p.kind = WeightKind::parse(&name, sigma.unwrap_or(cur_sigma))?;
    }
    if formulation_name.is_some() || weight.is_some() {
        let cur_w = match p.formulation {
            Formulation::LeastSquares { weight } => weight,
            Formulation::Dirichlet => 1000.0,
        };
        let name = formulation_name.unwrap_or_else(|| p.formulation.name().into());
        p.formulation = Formulation::parse(&name, weight.unwrap_or(cur_w))?;
    }
    if let Some(bn) = boundary_name {
        b = Boundary::parse(&bn, levels, eta, lambda, snap)
            .map_err(|e| HarmsegError::InvalidParameter(format!("variant '{spec}': {e}")))?;
    } else if let Boundary::Optimize { .. } = b {
        b = Boundary::Optimize {
            levels,
            eta,
            lambda,
        };
    } else if let Boundary::Snap(_) = b {
        b = Boundary::Snap(snap);
    }
    Ok((p, b))
}

/// How a column is combined over a model's human segmentations and over models.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Agg {
    Mean,
    Sum,
}

/// The value columns of a result row, in CSV order. Means: the METHOD.md 9 scores of the final
/// labels; `nos85`/`nos90` strokes per target to reach IoU 0.85/0.9 (capped, the cap when not
/// reached); `reached1` the share of targets at IoU 0.9 after one input and `never90` the share
/// that never reach it within the cap (corrective protocols only);
/// reached); `iou1..3` the mean IoU of the targets after 1/2/3 strokes; `ri1..3` 1 - RI of the
/// whole run with the cap at 1/2/3 strokes per target. Sums: the counts.
const COLUMNS: &[(&str, Agg)] = &[
    ("rand_index_error", Agg::Mean),
    ("hd", Agg::Mean),
    ("rm", Agg::Mean),
    ("rf", Agg::Mean),
    ("cd", Agg::Mean),
    ("gce", Agg::Mean),
    ("lce", Agg::Mean),
    ("gce_area", Agg::Mean),
    ("lce_area", Agg::Mean),
    ("nos85", Agg::Mean),
    ("nos90", Agg::Mean),
    ("reached1", Agg::Mean),
    ("never90", Agg::Mean),
    ("iou1", Agg::Mean),
    ("iou2", Agg::Mean),
    ("iou3", Agg::Mean),
    ("ri1", Agg::Mean),
    ("ri2", Agg::Mean),
    ("ri3", Agg::Mean),
    ("strokes_per_target", Agg::Mean),
    ("parts", Agg::Mean),
    ("human_parts", Agg::Mean),
    ("targets", Agg::Sum),
    ("strokes", Agg::Sum),
    ("failed", Agg::Sum),
    ("skipped", Agg::Sum),
    ("refused_no_isoline", Agg::Sum),
    ("refused_parts", Agg::Sum),
    ("refused_other", Agg::Sum),
];

/// The column names of [`Row::values`].
pub fn columns() -> Vec<&'static str> {
    COLUMNS.iter().map(|c| c.0).collect()
}

fn col(name: &str) -> usize {
    COLUMNS
        .iter()
        .position(|c| c.0 == name)
        .expect("known column")
}

/// Exact f64 through JSON (the bits), so results sent over a cluster are identical.
mod bits {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    pub fn serialize<S: Serializer>(v: &[Option<f64>], s: S) -> Result<S::Ok, S::Error> {
        v.iter()
            .map(|x| x.map(f64::to_bits))
            .collect::<Vec<_>>()
            .serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Option<f64>>, D::Error> {
        Ok(Vec::<Option<u64>>::deserialize(d)?
            .into_iter()
            .map(|x| x.map(f64::from_bits))
            .collect())
    }
    pub fn ser1<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        v.map(f64::to_bits).serialize(s)
    }
    pub fn de1<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Ok(Option::<u64>::deserialize(d)?.map(f64::from_bits))
    }
}

/// One human segmentation of one model under one variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub model: usize,
    /// The segmentation's index k (file `<model>_<k>.seg`).
    pub seg: usize,
    pub variant: String,
    /// One value per [`columns`]; `None` where undefined (Cut Discrepancy against one segment,
    /// NoS under the one-stroke protocol).
    #[serde(with = "bits")]
    pub values: Vec<Option<f64>>,
}

impl Row {
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values[col(name)]
    }
}

/// Every row of one model, and the human-vs-human consistency on it (mean 1 - RI over pairs of
/// its human segmentations).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelResult {
    pub model: usize,
    pub rows: Vec<Row>,
    #[serde(serialize_with = "bits::ser1", deserialize_with = "bits::de1")]
    pub human_consistency: Option<f64>,
}

impl ModelResult {
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("serializable")
    }
    pub fn from_json(s: &str) -> Result<Self> {
        serde_json::from_str(s)
            .map_err(|e| HarmsegError::InvalidParameter(format!("not a model result: {e}")))
    }
}

/// What to evaluate.
#[derive(Debug, Clone)]
pub struct EvalOptions {
    pub variants: Vec<String>,
    pub protocol: Protocol,
    /// At most this many human segmentations per model (0: all).
    pub max_segs: usize,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            variants: vec!["default".into()],
            protocol: Protocol::OneStroke,
            max_segs: 0,
        }
    }
}

/// The model ids in `psb/off` (`<id>.off`), sorted.
pub fn model_ids(psb: &Path) -> Result<Vec<usize>> {
    let dir = psb.join("off");
    let mut ids: Vec<usize> = std::fs::read_dir(&dir)
        .map_err(|e| HarmsegError::io(&dir, e))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let p = e.path();
            (p.extension()? == "off").then_some(())?;
            p.file_stem()?.to_str()?.parse().ok()
        })
        .collect();
    ids.sort_unstable();
    Ok(ids)
}

/// The human segmentations of a model: `seg/<id>/<id>_<k>.seg`, k = 0, 1, ... until one is
/// missing.
fn human_files(psb: &Path, model: usize) -> Vec<PathBuf> {
    (0..)
        .map(|k| {
            psb.join("seg")
                .join(model.to_string())
                .join(format!("{model}_{k}.seg"))
        })
        .take_while(|p| p.is_file())
        .collect()
}

fn mean(xs: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in xs {
        if x.is_finite() {
            s += x;
            n += 1;
        }
    }
    (n > 0).then(|| s / n as f64)
}

/// The user's play for one segmentation: the final run and 1 - RI with the cap at 1, 2 and 3.
fn play(
    seg: &mut Segmenter,
    human: &[usize],
    protocol: Protocol,
) -> Result<(CorrectiveRun, [Option<f64>; 3])> {
    let marks = matches!(protocol, Protocol::CorrectiveMarks(_));
    let run_with = |seg: &mut Segmenter, opts: &CorrectiveOptions| -> Result<CorrectiveRun> {
        seg.reset();
        if marks {
            reproduce_corrective_marks(&mut SegmenterCutter::new(seg), human, opts)
        } else {
            reproduce_corrective(&mut SegmenterCutter::new(seg), human, opts)
        }
    };
    match protocol {
        Protocol::OneStroke => {
            let run = run_with(
                seg,
                &CorrectiveOptions {
                    max_strokes: 1,
                    target_iou: 0.9,
                },
            )?;
            let ri = rand_index_error(&run.labels, human)?;
            Ok((run, [Some(ri), None, None]))
        }
        Protocol::Corrective(opts) | Protocol::CorrectiveMarks(opts) => {
            let run = run_with(seg, &opts)?;
            let used = run
                .targets
                .iter()
                .map(|t| t.n_inputs())
                .max()
                .unwrap_or(0);
            let mut ri = [None; 3];
            for (i, cap) in [1usize, 2, 3].into_iter().enumerate() {
                ri[i] = Some(if used <= cap || cap >= opts.max_strokes {
                    rand_index_error(&run.labels, human)?
                } else {
                    let r = run_with(
                        seg,
                        &CorrectiveOptions {
                            max_strokes: cap,
                            ..opts
                        },
                    )?;
                    rand_index_error(&r.labels, human)?
                });
            }
            Ok((run, ri))
        }
    }
}

/// Every variant of `opts` on every human segmentation of model `model` in `psb`.
pub fn eval_model(psb: &Path, model: usize, opts: &EvalOptions) -> Result<ModelResult> {
    let mesh = Arc::new(Mesh::load(psb.join("off").join(format!("{model}.off")))?);
    let mut files = human_files(psb, model);
    if files.is_empty() {
        return Err(HarmsegError::InvalidParameter(format!(
            "model {model} has no human segmentation in {}",
            psb.display()
        )));
    }
    if opts.max_segs > 0 {
        files.truncate(opts.max_segs);
    }
    let humans = files
        .iter()
        .map(|p| mesh.labels_from_file(&crate::io::read_seg(p)?))
        .collect::<Result<Vec<_>>>()?;
    let mut pairs = Vec::new();
    for i in 0..humans.len() {
        for j in i + 1..humans.len() {
            pairs.push(rand_index_error(&humans[i], &humans[j])?);
        }
    }
    let human_consistency = mean(pairs);
    let cap = opts.protocol.cap();
    let mut rows = Vec::new();
    for name in &opts.variants {
        let (params, boundary) = variant(name)?;
        let mut seg = Segmenter::new(mesh.clone(), params)?;
        seg.boundary = boundary;
        // Enough for every part of a benchmark mesh; bounded so parallel models fit in memory.
        seg.set_cache_budget(seg.cache_budget().min(1 << 30));
        for (k, human) in humans.iter().enumerate() {
            let (run, ri) = play(&mut seg, human, opts.protocol)?;
            let sc = evaluate(&mesh, &run.labels, human)?;
            let n_t = run.targets.len();
            let over =
                |f: &dyn Fn(&super::simulate::TargetTrace) -> f64| mean(run.targets.iter().map(f));
            let corrective = !matches!(opts.protocol, Protocol::OneStroke);
            let nos = |iou: f64| {
                if corrective {
                    over(&|t| t.strokes_to(iou, cap) as f64)
                } else {
                    None
                }
            };
            let iou_k = |k: usize| {
                if k <= cap {
                    over(&|t| t.iou_after(k))
                } else {
                    None
                }
            };
            let (r_iso, r_parts, r_other) = run.refusals();
            let mut v: Vec<Option<f64>> = vec![None; COLUMNS.len()];
            let mut set = |name: &str, x: Option<f64>| v[col(name)] = x;
            set("rand_index_error", Some(sc.rand_index_error));
            set("hd", Some(sc.hd));
            set("rm", Some(sc.rm));
            set("rf", Some(sc.rf));
            set("cd", sc.cd);
            set("gce", Some(sc.gce));
            set("lce", Some(sc.lce));
            set("gce_area", Some(sc.gce_area));
            set("lce_area", Some(sc.lce_area));
            set("nos85", nos(0.85));
            set("nos90", nos(0.9));
            let share = |f: &dyn Fn(&super::simulate::TargetTrace) -> bool| {
                (n_t > 0).then(|| run.targets.iter().filter(|t| f(t)).count() as f64 / n_t as f64)
            };
            set("reached1", share(&|t| t.iou_after(1) >= 0.9));
            set("never90", if corrective { share(&|t| t.strokes_to(0.9, cap + 1) > cap) } else { None });
            set("iou1", iou_k(1));
            set("iou2", iou_k(2));
            set("iou3", iou_k(3));
            set("ri1", ri[0]);
            set("ri2", ri[1]);
            set("ri3", ri[2]);
            set(
                "strokes_per_target",
                (n_t > 0).then(|| run.n_inputs() as f64 / n_t as f64),
            );
            set(
                "parts",
                Some((run.labels.iter().max().map_or(0, |m| m + 1)) as f64),
            );
            set(
                "human_parts",
                Some((human.iter().max().map_or(0, |m| m + 1)) as f64),
            );
            set("targets", Some(n_t as f64));
            set("strokes", Some(run.n_inputs() as f64));
            set("failed", Some(run.failed as f64));
            set("skipped", Some(run.skipped as f64));
            set("refused_no_isoline", Some(r_iso as f64));
            set("refused_parts", Some(r_parts as f64));
            set("refused_other", Some(r_other as f64));
            rows.push(Row {
                model,
                seg: k,
                variant: name.clone(),
                values: v,
            });
        }
    }
    Ok(ModelResult {
        model,
        rows,
        human_consistency,
    })
}

/// [`eval_model`] for every id, on `jobs` threads; results in id order. Reports the stage
/// "models" to `progress` (the fraction of models done) and stops with
/// [`HarmsegError::Cancelled`] when it is cancelled (the models running finish first).
pub fn eval_models(
    psb: &Path,
    ids: &[usize],
    opts: &EvalOptions,
    jobs: usize,
    progress: &Progress,
) -> Result<Vec<ModelResult>> {
    let total = ids.len().max(1) as f32;
    progress.stage("models", 0.0)?;
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<Result<ModelResult>>>> =
        Mutex::new((0..ids.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, ids.len().max(1)) {
            s.spawn(|| loop {
                if progress.check().is_err() {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= ids.len() {
                    break;
                }
                let r = eval_model(psb, ids[i], opts);
                out.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(r);
                let _ = progress.stage("models", (done.fetch_add(1, Ordering::Relaxed) + 1) as f32 / total);
            });
        }
    });
    progress.check()?;
    out.into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .into_iter()
        .zip(ids)
        .map(|(r, id)| r.unwrap_or_else(|| Err(HarmsegError::Failed(format!("model {id} did not run")))))
        .collect()
}

/// [`eval_models`] with a [`TextBar`] on stderr when `bar` is set (the command line's and
/// Python's `progress=True`).
pub fn eval_models_with_bar(psb: &Path, ids: &[usize], opts: &EvalOptions, jobs: usize, bar: bool) -> Result<Vec<ModelResult>> {
    if !bar {
        return eval_models(psb, ids, opts, jobs, &Progress::none());
    }
    let bar = TextBar::new("models");
    let report = |stage: &str, f: f32| bar.report(stage, f);
    let never = std::sync::atomic::AtomicBool::new(false);
    eval_models(psb, ids, opts, jobs, &Progress { report: &report, cancel: &never })
}

/// The tables of a run, from the models' results alone.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub results_csv: String,
    pub models_csv: String,
    pub categories_csv: String,
    pub summary_md: String,
    /// Per variant, the overall value of every column (means over models; sums for counts).
    pub overall: Vec<(String, Vec<Option<f64>>)>,
}

fn fmt(x: Option<f64>) -> String {
    match x {
        Some(v) if v.fract() == 0.0 && v.abs() < 1e15 => format!("{v:.0}"),
        Some(v) => format!("{v:.6}"),
        None => String::new(),
    }
}

fn aggregate(rows: &[&[Option<f64>]]) -> Vec<Option<f64>> {
    COLUMNS
        .iter()
        .enumerate()
        .map(|(c, (_, agg))| {
            let xs = rows.iter().filter_map(|r| r[c]);
            match agg {
                Agg::Mean => mean(xs),
                Agg::Sum => {
                    let v: Vec<f64> = xs.collect();
                    (!v.is_empty()).then(|| v.iter().sum())
                }
            }
        })
        .collect()
}

/// Model means (over its human segmentations), category means (over models) and the overall
/// means (over models, the benchmark's averaging), as CSV and Markdown.
pub fn report(results: &[ModelResult], protocol: &str) -> Report {
    let mut results: Vec<&ModelResult> = results.iter().collect();
    results.sort_by_key(|r| r.model);
    let mut variants: Vec<String> = Vec::new();
    for r in &results {
        for row in &r.rows {
            if !variants.contains(&row.variant) {
                variants.push(row.variant.clone());
            }
        }
    }
    let cols = columns().join(",");
    let mut results_csv = format!("model,category,seg,variant,protocol,{cols}\n");
    for r in &results {
        for row in &r.rows {
            let vals: Vec<String> = row.values.iter().map(|&x| fmt(x)).collect();
            results_csv += &format!(
                "{},{},{},{},{protocol},{}\n",
                row.model,
                category(row.model),
                row.seg,
                row.variant,
                vals.join(",")
            );
        }
    }
    // Per model and variant.
    let mut model_vals: Vec<(usize, String, Vec<Option<f64>>, Option<f64>)> = Vec::new();
    let mut models_csv = format!("model,category,variant,protocol,{cols},human_consistency\n");
    for v in &variants {
        for r in &results {
            let rs: Vec<&[Option<f64>]> = r
                .rows
                .iter()
                .filter(|x| &x.variant == v)
                .map(|x| x.values.as_slice())
                .collect();
            if rs.is_empty() {
                continue;
            }
            let a = aggregate(&rs);
            let vals: Vec<String> = a.iter().map(|&x| fmt(x)).collect();
            models_csv += &format!(
                "{},{},{v},{protocol},{},{}\n",
                r.model,
                category(r.model),
                vals.join(","),
                fmt(r.human_consistency)
            );
            model_vals.push((r.model, v.clone(), a, r.human_consistency));
        }
    }
    let cats: Vec<&str> = CATEGORIES
        .iter()
        .copied()
        .filter(|c| results.iter().any(|r| category(r.model) == *c))
        .collect();
    let mut categories_csv = format!("category,variant,protocol,{cols},human_consistency\n");
    let mut cat_vals: Vec<(&str, String, Vec<Option<f64>>, Option<f64>)> = Vec::new();
    for v in &variants {
        for c in &cats {
            let ms: Vec<&(usize, String, Vec<Option<f64>>, Option<f64>)> = model_vals
                .iter()
                .filter(|m| &m.1 == v && category(m.0) == *c)
                .collect();
            if ms.is_empty() {
                continue;
            }
            let rs: Vec<&[Option<f64>]> = ms.iter().map(|m| m.2.as_slice()).collect();
            let a = aggregate(&rs);
            let hc = mean(ms.iter().filter_map(|m| m.3));
            let vals: Vec<String> = a.iter().map(|&x| fmt(x)).collect();
            categories_csv += &format!("{c},{v},{protocol},{},{}\n", vals.join(","), fmt(hc));
            cat_vals.push((c, v.clone(), a, hc));
        }
    }
    let overall: Vec<(String, Vec<Option<f64>>)> = variants
        .iter()
        .map(|v| {
            let rs: Vec<&[Option<f64>]> = model_vals
                .iter()
                .filter(|m| &m.1 == v)
                .map(|m| m.2.as_slice())
                .collect();
            (v.clone(), aggregate(&rs))
        })
        .collect();
    let human = mean(results.iter().filter_map(|r| r.human_consistency));
    let n_segs = results
        .iter()
        .flat_map(|r| &r.rows)
        .filter(|r| variants.first() == Some(&r.variant))
        .count();
    let f4 = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.4}"));
    let f0 = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.0}"));
    let g = |o: &[Option<f64>], n: &str| o[col(n)];
    let mut md = format!(
        "{} models, {n_segs} human segmentations, protocol `{protocol}`; means over models (each the mean over its \
         human segmentations).\n\n",
        results.len()
    );
    md += "| variant | 1 - RI | HD | CD | GCE | LCE | NoS@85 | NoS@90 | at 0.9 with 1 | never 0.9 | IoU@1 | IoU@2 | IoU@3 | \
           1-RI@1 | 1-RI@2 | 1-RI@3 | inputs | refused (no isoline) | refused (parts) | refused (other) | failed | skipped |\n|---|";
    md += &"---:|".repeat(21);
    md += "\n";
    for (v, o) in &overall {
        md += &format!(
            "| {v} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            f4(g(o, "rand_index_error")),
            f4(g(o, "hd")),
            f4(g(o, "cd")),
            f4(g(o, "gce")),
            f4(g(o, "lce")),
            f4(g(o, "nos85")),
            f4(g(o, "nos90")),
            f4(g(o, "reached1")),
            f4(g(o, "never90")),
            f4(g(o, "iou1")),
            f4(g(o, "iou2")),
            f4(g(o, "iou3")),
            f4(g(o, "ri1")),
            f4(g(o, "ri2")),
            f4(g(o, "ri3")),
            f0(g(o, "strokes")),
            f0(g(o, "refused_no_isoline")),
            f0(g(o, "refused_parts")),
            f0(g(o, "refused_other")),
            f0(g(o, "failed")),
            f0(g(o, "skipped")),
        );
    }
    md += &format!(
        "\nHuman vs human (mean 1 - RI between a model's human segmentations): {}\n",
        f4(human)
    );
    for (title, name) in [("1 - RI", "rand_index_error"), ("NoS@90", "nos90")] {
        if overall.iter().all(|(_, o)| g(o, name).is_none()) {
            continue;
        }
        md += &format!(
            "\n{title} by category:\n\n| category | {} | human 1 - RI |\n|---|",
            variants.join(" | ")
        );
        md += &"---:|".repeat(variants.len() + 1);
        md += "\n";
        for c in &cats {
            let vals: Vec<String> = variants
                .iter()
                .map(|v| {
                    f4(cat_vals
                        .iter()
                        .find(|x| x.0 == *c && &x.1 == v)
                        .and_then(|x| g(&x.2, name)))
                })
                .collect();
            let hc = cat_vals.iter().find(|x| x.0 == *c).and_then(|x| x.3);
            md += &format!("| {c} | {} | {} |\n", vals.join(" | "), f4(hc));
        }
    }
    Report {
        results_csv,
        models_csv,
        categories_csv,
        summary_md: md,
        overall,
    }
}

impl Report {
    /// Writes results.csv, models.csv, categories.csv and summary.md into `out` (created).
    pub fn write(&self, out: &Path) -> Result<()> {
        std::fs::create_dir_all(out).map_err(|e| HarmsegError::io(out, e))?;
        for (name, text) in [
            ("results.csv", &self.results_csv),
            ("models.csv", &self.models_csv),
            ("categories.csv", &self.categories_csv),
            ("summary.md", &self.summary_md),
        ] {
            let p = out.join(name);
            std::fs::write(&p, text).map_err(|e| HarmsegError::io(&p, e))?;
        }
        Ok(())
    }
}

/// The whole evaluation: models `ids` (all of `psb/off` when `None`), on `jobs` threads, the
/// report written to `out` when given.
pub fn run(
    psb: &Path,
    ids: Option<&[usize]>,
    opts: &EvalOptions,
    jobs: usize,
    progress: bool,
    out: Option<&Path>,
) -> Result<Report> {
    for v in &opts.variants {
        variant(v)?;
    }
    let ids = match ids {
        Some(i) => i.to_vec(),
        None => model_ids(psb)?,
    };
    if ids.is_empty() {
        return Err(HarmsegError::InvalidParameter(format!(
            "no model to evaluate in {}",
            psb.display()
        )));
    }
    let results = eval_models_with_bar(psb, &ids, opts, jobs, progress)?;
    let rep = report(&results, opts.protocol.name());
    if let Some(out) = out {
        rep.write(out)?;
    }
    Ok(rep)
}
