//! The method's parameters and the boundary modes (METHOD.md 4-8 name them; the defaults follow
//! the measurements in docs/EVALUATION.md).

use crate::error::{HarmsegError, Result};
use crate::field::{Formulation, WeightKind};
use super::snap::SnapParams;

/// The method's parameters. `Params::default()` is the best configuration measured on the
/// benchmark (docs/EVALUATION.md: cotangent weights, `exclude_ends`, `end_fraction` 0.1);
/// [`Params::paper`] is the paper's exact one.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// Number of candidate isolines N (15).
    pub n_isolines: usize,
    pub kind: WeightKind,
    pub formulation: Formulation,
    /// Centre of the centre-ness term; `None` means N'/2 over the N' candidates.
    pub t: Option<f64>,
    /// Sigma of the concavity kernel f(k) (2).
    pub score_sigma: f64,
    /// Beyond the paper: never choose the first or last candidate. Their concavity uses clamped
    /// neighbours (METHOD.md 6), which makes a radius that merely grows towards the stroke's middle
    /// look concave at the ends (docs/eval/summary.md, variant `interior`). True in [`Params::default`], false in [`Params::paper`].
    pub exclude_ends: bool,
    /// Beyond the paper: also constrain this fraction of each stroke's path vertices next to each
    /// end (to 1 near the start, 0 near the end; `crate::field::constraints`). 0 in the paper.
    pub end_fraction: f64,
    /// Beyond the paper: side marks also constrain the field (`inside` vertices to 1, `outside`
    /// to 0, like stroke ends; issue 19). Default false (docs/EVALUATION.md, "Side marks").
    #[serde(default)]
    pub marks_in_field: bool,
}

impl Default for Params {
    /// The best measured configuration (docs/EVALUATION.md): one stroke per segment on the 57
    /// development models, 1 - RI 0.1076 against the paper's 0.1464.
    fn default() -> Self {
        Params { kind: WeightKind::Cotangent, exclude_ends: true, end_fraction: 0.1, ..Params::paper() }
    }
}

impl Params {
    /// The paper's exact configuration (METHOD.md): concavity weights (sigma 0.5), the
    /// least-squares field (W = 1000), 15 isolines, t = N'/2, sigma 2, every candidate allowed;
    /// with the isoline cut, [`Boundary::AsCut`] ([`crate::Segmenter::paper`] sets both).
    pub fn paper() -> Self {
        Params {
            n_isolines: 15,
            kind: WeightKind::default(),
            formulation: Formulation::default(),
            t: None,
            score_sigma: 2.0,
            exclude_ends: false,
            end_fraction: 0.0,
            marks_in_field: false,
        }
    }

    pub(crate) fn validate(&self) -> Result<()> {
        crate::field::validate_end_fraction(self.end_fraction)?;
        if self.n_isolines == 0 || self.n_isolines > 10_000 {
            return Err(HarmsegError::InvalidParameter(format!(
                "n_isolines must be between 1 and 10000, got {}",
                self.n_isolines
            )));
        }
        if !(self.score_sigma.is_finite() && self.score_sigma > 0.0) {
            return Err(HarmsegError::InvalidParameter(format!("score_sigma must be positive and finite, got {}", self.score_sigma)));
        }
        if let Some(t) = self.t.filter(|t| !t.is_finite()) {
            return Err(HarmsegError::InvalidParameter(format!("t must be finite, got {t}")));
        }
        self.kind.validate()?;
        self.formulation.validate()
    }
}

/// What happens to the boundary of each accepted cut (METHOD.md 8). The default is the measured
/// best, [`Boundary::snap`] (docs/EVALUATION.md, "Side marks"); the paper's configuration is
/// [`Boundary::AsCut`] with [`Params::paper`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Boundary {
    /// The cut as the isoline rule gives it (METHOD.md 7).
    AsCut,
    /// Density enhancement for `levels` levels, then the minimum-cut labelling (METHOD.md 8.1-8.2);
    /// the labels are carried back to the original faces by majority of area.
    Optimize { levels: usize, eta: f64, lambda: f64 },
    /// Split the triangles along the chosen isoline (METHOD.md 8.3); the labels are carried back
    /// to the original faces by majority of area.
    Exact,
    /// Beyond the paper (issue 19): the snapping minimum cut of [`crate::cut::snap`] on the part's face
    /// graph: the boundary may leave the chosen isoline for a nearby crease, and side marks are
    /// honoured. A proposal with marks always takes it (with these parameters, or
    /// [`SnapParams::default`] under another mode).
    Snap(SnapParams),
}

impl Default for Boundary {
    /// The snapping cut with its measured parameters: on the 57 development models it beats the
    /// isoline with one stroke (1 - RI 0.0988 against 0.1051) and with corrective strokes
    /// (NoS@90 3.01 against 3.10), at the same cost (docs/EVALUATION.md, docs/BENCHMARKS.md).
    fn default() -> Self {
        Boundary::snap()
    }
}

impl Boundary {
    /// The names [`Boundary::parse`] takes and [`Boundary::name`] gives (every client's option).
    pub const NAMES: [&'static str; 4] = ["as_cut", "optimize", "exact", "snap"];

    /// `as_cut`, `optimize`, `exact` or `snap`.
    pub fn name(&self) -> &'static str {
        match self {
            Boundary::AsCut => "as_cut",
            Boundary::Optimize { .. } => "optimize",
            Boundary::Exact => "exact",
            Boundary::Snap(_) => "snap",
        }
    }

    /// The mode named `name`, with the parameters of the modes that take them (`levels`, `eta`,
    /// `lambda` for `optimize`, `snap` for `snap`); checked by [`Boundary::validate`] where used.
    pub fn parse(name: &str, levels: usize, eta: f64, lambda: f64, snap: SnapParams) -> Result<Self> {
        Ok(match name {
            "as_cut" => Boundary::AsCut,
            "optimize" => Boundary::Optimize { levels, eta, lambda },
            "exact" => Boundary::Exact,
            "snap" => Boundary::Snap(snap),
            other => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "unknown boundary mode '{other}' (expected 'as_cut', 'optimize', 'exact' or 'snap')"
                )))
            }
        })
    }

    /// [`Boundary::Snap`] with the measured parameters.
    pub fn snap() -> Self {
        Boundary::Snap(SnapParams::default())
    }
}

impl Boundary {
    pub fn validate(&self) -> Result<()> {
        if let Boundary::Optimize { eta, lambda, levels } = *self {
            if !(0.0..=1.0).contains(&eta) {
                return Err(HarmsegError::InvalidParameter(format!("eta must lie in [0, 1], got {eta}")));
            }
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(HarmsegError::InvalidParameter(format!("lambda must be >= 0 and finite, got {lambda}")));
            }
            if levels > 8 {
                return Err(HarmsegError::InvalidParameter(format!(
                    "levels = {levels} would multiply the band's faces by 4^{levels}; use at most 8"
                )));
            }
        }
        if let Boundary::Snap(p) = self {
            p.validate()?;
        }
        Ok(())
    }
}
