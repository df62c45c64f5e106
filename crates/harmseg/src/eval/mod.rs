//! Judging a segmentation: the metrics of METHOD.md 9 against a human one (`metrics`), the
//! simulated user who draws the strokes and marks (`simulate`), and `harmseg eval`, the method
//! scored on the Princeton Segmentation Benchmark (`benchmark`, docs/EVALUATION.md).

pub mod benchmark;
pub mod metrics;
pub mod simulate;

pub use benchmark::{category, eval_model, eval_models, eval_models_with_bar, model_ids, report, run, variant, EvalOptions, ModelResult, Protocol, Report, Row, CATEGORIES, VARIANTS};
pub use metrics::{boundary_fit, consistency_error, cut_discrepancy, evaluate, hamming, rand_index_error};
pub use simulate::{simulate_strokes, SimulatedStroke};
