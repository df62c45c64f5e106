//! Which route solves a stroke's field (METHOD.md 4): the one place that picks between the
//! two-ring update, the fresh direct solve and the one-ring factor.

use crate::error::{HarmsegError, Result};
use super::formulation::Formulation;
use super::onering::OneRingSolver;
use super::weights::WeightKind;

/// How a stroke's field is solved. The Segmenter takes [`SolveMethod::Auto`] by default; a bare
/// [`super::FieldSolver`] takes [`SolveMethod::Fresh`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SolveMethod {
    /// [`SolveMethod::OneRing`] where it applies and pays (the least-squares field, symmetric
    /// weights, parts of at least [`ONE_RING_FROM`] vertices), [`SolveMethod::Update`] elsewhere
    /// (the Segmenter's default; see [`SolveMethod::route`]).
    #[default]
    Auto,
    /// Factor the stroke-independent base matrix (the two-ring `L^T L`) once, then each stroke is
    /// a low-rank update (exact to rounding).
    Update,
    /// The fresh direct path: add the strokes' penalties (or eliminate the fixed vertices), factor
    /// numerically and solve, every time (the reference for tests and comparisons; the default of
    /// a bare [`super::FieldSolver`]).
    Fresh,
    /// The exact one-ring route of [`OneRingSolver`]: a factor of the one-ring
    /// `K = D - W` (a third of the two-ring factor) and the same low-rank update; least squares
    /// with uniform or cotangent weights only.
    OneRing,
}

/// Parts with at least this many vertices take the one-ring route under [`SolveMethod::Auto`]
/// (least squares, symmetric weights). Measured with the Segmenter's default parameters on PSB
/// 161 loop-subdivided (docs/BENCHMARKS.md, "The automatic choice"): at 221k vertices the one-ring
/// route's cold first stroke takes 1.4 s against 2.6 s, its cache 187 against 540 MiB, and its
/// later stroke as long (406 against 381 ms); at 885k it wins all three. At 55k its later stroke
/// takes twice as long (92 against 49 ms: it needs full solves for the constraints' columns where
/// the two-ring update has sparse ones), so smaller parts keep the two-ring update.
pub const ONE_RING_FROM: usize = 200_000;

impl SolveMethod {
    /// The route a part of `n` vertices takes for `kind` weights and `formulation`: `Update`,
    /// `Fresh` or `OneRing` (never `Auto`). An explicit `OneRing` the route cannot serve (the
    /// dirichlet formulation, concavity weights) is an error.
    pub fn route(self, n: usize, kind: WeightKind, formulation: Formulation) -> Result<SolveMethod> {
        self.route_from(n, kind, formulation, ONE_RING_FROM)
    }

    /// [`SolveMethod::route`] with `Auto`'s threshold `one_ring_from` instead of [`ONE_RING_FROM`].
    pub fn route_from(self, n: usize, kind: WeightKind, formulation: Formulation, one_ring_from: usize) -> Result<SolveMethod> {
        let one_ring = OneRingSolver::supports(kind, formulation);
        match self {
            SolveMethod::Auto if one_ring && n >= one_ring_from => Ok(SolveMethod::OneRing),
            SolveMethod::Auto => Ok(SolveMethod::Update),
            SolveMethod::OneRing if !one_ring => Err(HarmsegError::InvalidParameter(format!(
                "the one-ring solve method needs the least-squares formulation and uniform or cotangent weights \
                 (got {formulation:?} with {kind:?}); use 'auto', 'update' or 'fresh'"
            ))),
            m => Ok(m),
        }
    }

    /// Parses `auto`, `update`, `fresh` or `onering`.
    pub fn parse(name: &str) -> Result<Self> {
        Ok(match name {
            "auto" => SolveMethod::Auto,
            "update" => SolveMethod::Update,
            "fresh" => SolveMethod::Fresh,
            "onering" | "one_ring" => SolveMethod::OneRing,
            other => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "unknown solve method '{other}' (expected 'auto', 'update', 'fresh' or 'onering')"
                )))
            }
        })
    }

    /// The name [`SolveMethod::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            SolveMethod::Auto => "auto",
            SolveMethod::Update => "update",
            SolveMethod::Fresh => "fresh",
            SolveMethod::OneRing => "onering",
        }
    }
}
