//! The panel's parameters: the library's own [`Params`] and [`Boundary`] (no viewer copy of
//! them), so the viewer's configuration is exactly the library's. The panel maps its widgets onto
//! them (`crate::app`).

use harmseg::{Boundary, Params};

/// The parameters of the next stroke's cut: the method's [`Params`] and the [`Boundary`] mode.
/// The default is `Params::default()` with `Boundary::default()`, the snapping cut (the best
/// measured, docs/EVALUATION.md); [`CutParams::paper`] the paper's exact configuration.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct CutParams {
    pub params: Params,
    pub boundary: Boundary,
}

impl CutParams {
    pub fn new(params: Params, boundary: Boundary) -> Self {
        CutParams { params, boundary }
    }

    /// The paper's exact configuration (`Params::paper()`, the cut as it is).
    pub fn paper() -> Self {
        CutParams::new(Params::paper(), Boundary::AsCut)
    }

    /// Whether `other` gives the same field (weights, formulation and `end_fraction`, which
    /// changes the constrained vertices): then only the candidates and their scores can differ,
    /// and a proposal is re-scored without a solve.
    pub fn same_field(&self, other: &CutParams) -> bool {
        let (a, b) = (&self.params, &other.params);
        a.kind == b.kind && a.formulation == b.formulation && a.end_fraction == b.end_fraction
    }

    /// Whether `other` gives the same cut from the same field: the same isolines, scores and
    /// boundary mode.
    pub fn same_cut(&self, other: &CutParams) -> bool {
        self == other
    }
}
