//! Which system defines the field (METHOD.md 4): the paper's least squares or the Dirichlet
//! problem, and [`FieldSolve`], what every route that solves it offers.

use crate::error::{HarmsegError, Result};
use crate::progress::Progress;
use super::constraints::Constraint;

/// Which system defines the field (METHOD.md 4).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// The paper's: minimize `|L u|^2 + W^2 sum_s ((u_p - 1)^2 + u_q^2)` (default, `weight` = 1000).
    LeastSquares { weight: f64 },
    /// The classic harmonic field of the symmetrized Laplacian with `u` fixed at the strokes' ends.
    Dirichlet,
}

impl Default for Formulation {
    fn default() -> Self {
        Formulation::LeastSquares { weight: 1000.0 }
    }
}

/// The formulation without its parameter: what the system's pattern and factor depend on
/// (the least-squares weight W enters only the per-stroke update).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FormulationKind {
    LeastSquares,
    Dirichlet,
}

/// A solver of a stroke's field on one mesh (METHOD.md 4), by any route: the two-ring
/// [`super::FieldSolver`] or the one-ring [`super::OneRingSolver`].
pub trait FieldSolve: Send + Sync {
    /// The field under `constraints` with `formulation` (of the kind the solver was built for),
    /// reporting "factorization" (when it factors) and "solve" to `progress`.
    fn solve_with(&self, constraints: &[Constraint], formulation: Formulation, progress: &Progress) -> Result<Vec<f64>>;
}

impl Formulation {
    /// The formulation's kind (what the factor depends on).
    pub fn kind(&self) -> FormulationKind {
        match self {
            Formulation::LeastSquares { .. } => FormulationKind::LeastSquares,
            Formulation::Dirichlet => FormulationKind::Dirichlet,
        }
    }

    /// The names [`Formulation::parse`] takes and [`Formulation::name`] gives.
    pub const NAMES: [&'static str; 2] = ["least_squares", "dirichlet"];

    /// `least_squares` or `dirichlet`.
    pub fn name(&self) -> &'static str {
        match self {
            Formulation::LeastSquares { .. } => "least_squares",
            Formulation::Dirichlet => "dirichlet",
        }
    }

    /// Parses `least_squares` (with `weight`) or `dirichlet`.
    pub fn parse(name: &str, weight: f64) -> Result<Self> {
        let f = match name {
            "least_squares" | "lsq" => Formulation::LeastSquares { weight },
            "dirichlet" => Formulation::Dirichlet,
            other => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "unknown formulation '{other}' (expected 'least_squares' or 'dirichlet')"
                )))
            }
        };
        f.validate()?;
        Ok(f)
    }

    pub(crate) fn validate(&self) -> Result<()> {
        if let Formulation::LeastSquares { weight } = *self {
            if !(weight.is_finite() && weight > 0.0) {
                return Err(HarmsegError::InvalidParameter(format!(
                    "the constraint weight W must be a positive finite number, got {weight}"
                )));
            }
        }
        Ok(())
    }
}

