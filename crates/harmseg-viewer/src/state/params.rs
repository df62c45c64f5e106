//! The panel's parameters: every field of the library's `Params`, and the boundary mode.

use super::*;

/// The weight kinds the panel offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KindChoice {
    Uniform,
    Cotangent,
    Concavity,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FormulationChoice {
    LeastSquares,
    Dirichlet,
}

/// The parameters as the panel edits them. Every field of the library's [`Params`] is here, so
/// the viewer's configuration is exactly the library's: the default is `Params::default()` (the
/// best measured, docs/EVALUATION.md), [`UiParams::paper`] the paper's exact configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UiParams {
    pub kind: KindChoice,
    /// Sigma of the concavity weights (mix of the normal and curvature terms), in [0, 1].
    pub sigma: f64,
    pub formulation: FormulationChoice,
    /// The constraint weight W of the least-squares formulation.
    pub weight: f64,
    pub n_isolines: usize,
    /// Sigma of the concavity kernel of the score.
    pub score_sigma: f64,
    /// Boundary optimization of every cut (METHOD.md 8.1-8.2), with its density levels.
    pub optimize_boundary: bool,
    pub boundary_levels: usize,
    /// Never choose the first or last candidate (sessions from before it was kept: false).
    #[serde(default)]
    pub exclude_ends: bool,
    /// Constrain this fraction of each stroke's path near its ends (older sessions: 0).
    #[serde(default)]
    pub end_fraction: f64,
}

impl Default for UiParams {
    fn default() -> Self {
        UiParams::from_params(&Params::default())
    }
}

impl UiParams {
    /// The panel's settings for library parameters (boundary optimization off).
    pub fn from_params(p: &Params) -> Self {
        let (kind, sigma) = match p.kind {
            WeightKind::Uniform => (KindChoice::Uniform, 0.5),
            WeightKind::Cotangent => (KindChoice::Cotangent, 0.5),
            WeightKind::Concavity { sigma } => (KindChoice::Concavity, sigma),
        };
        let (formulation, weight) = match p.formulation {
            Formulation::LeastSquares { weight } => (FormulationChoice::LeastSquares, weight),
            Formulation::Dirichlet => (FormulationChoice::Dirichlet, 1000.0),
        };
        UiParams {
            kind,
            sigma,
            formulation,
            weight,
            n_isolines: p.n_isolines,
            score_sigma: p.score_sigma,
            optimize_boundary: false,
            boundary_levels: 1,
            exclude_ends: p.exclude_ends,
            end_fraction: p.end_fraction,
        }
    }

    /// The panel's settings for library parameters and a boundary mode (the panel offers the
    /// cut as it is and boundary optimization; an exact split shows as the cut as it is).
    pub fn from_lib(p: &Params, b: Boundary) -> Self {
        let mut u = UiParams::from_params(p);
        if let Boundary::Optimize { levels, .. } = b {
            u.optimize_boundary = true;
            u.boundary_levels = levels;
        }
        u
    }

    /// The paper's exact configuration (`Params::paper()`).
    pub fn paper() -> Self {
        UiParams::from_params(&Params::paper())
    }

    /// The library's boundary mode for these settings.
    pub fn boundary(&self) -> harmseg::Boundary {
        if self.optimize_boundary {
            harmseg::Boundary::Optimize {
                levels: self.boundary_levels,
                eta: 0.5,
                lambda: 1.0,
            }
        } else {
            harmseg::Boundary::AsCut
        }
    }

    // `..Params::default()` keeps this compiling when the library adds parameters.
    #[allow(clippy::needless_update)]
    /// Whether `other` gives the same field (weights and formulation): then only the candidates
    /// and their scores can differ, and a proposal is re-scored without a solve.
    pub fn same_field(&self, other: &UiParams) -> bool {
        let (a, b) = (self.to_params(), other.to_params());
        // end_fraction changes the constrained vertices, so the field.
        a.kind == b.kind && a.formulation == b.formulation && a.end_fraction == b.end_fraction
    }

    /// Whether `other` gives the same cut from the same field: the same isolines, scores and
    /// boundary mode.
    pub fn same_cut(&self, other: &UiParams) -> bool {
        self.same_field(other) && self.to_params() == other.to_params() && self.boundary() == other.boundary()
    }

    pub fn to_params(&self) -> Params {
        Params {
            n_isolines: self.n_isolines,
            kind: match self.kind {
                KindChoice::Uniform => WeightKind::Uniform,
                KindChoice::Cotangent => WeightKind::Cotangent,
                KindChoice::Concavity => WeightKind::Concavity { sigma: self.sigma },
            },
            formulation: match self.formulation {
                FormulationChoice::LeastSquares => Formulation::LeastSquares { weight: self.weight },
                FormulationChoice::Dirichlet => Formulation::Dirichlet,
            },
            t: None,
            score_sigma: self.score_sigma,
            exclude_ends: self.exclude_ends,
            end_fraction: self.end_fraction,
            ..Params::paper()
        }
    }
}
