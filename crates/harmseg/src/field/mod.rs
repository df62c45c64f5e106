//! The harmonic field constrained by the strokes' ends (METHOD.md 2-4): the edge weights
//! (`weights`, METHOD 2), the Laplacian (`laplacian`, METHOD 3), the strokes and their paths
//! (`strokes`) and the constrained vertices they give (`constraints`), the system
//! (`formulation`: least squares or Dirichlet, METHOD 4) and its solvers: the two-ring factor with
//! its low-rank update per stroke (`solver`), the one-ring factor (`onering`) and its threaded
//! numeric factorization (`factor`) and fill-reducing ordering (`ordering`, nested dissection on
//! large parts), the kernels they share (`kernels`) and the one place that picks the route
//! (`route`); `proxy` is a part's coarse copy whose field previews a cut.
//!
//! With the `experiments` feature, `multilevel` holds a measured alternative (docs/BENCHMARKS.md,
//! "A million vertices: routes measured").

pub mod constraints;
/// Public with the `experiments` feature, for `examples/ordering_fill.rs`.
#[cfg(feature = "experiments")]
pub mod factor;
#[cfg(not(feature = "experiments"))]
mod factor;
pub mod formulation;
mod kernels;
pub mod laplacian;
/// Experiment (feature `experiments`): multilevel PCG, measured in docs/BENCHMARKS.md.
#[cfg(feature = "experiments")]
pub mod multilevel;
pub mod onering;
pub mod ordering;
pub mod proxy;
pub mod route;
pub mod solver;
pub mod strokes;
pub mod weights;

pub(crate) use constraints::constraints_of_paths;
pub use constraints::{path_constraints, stroke_constraints, validate_end_fraction, Constraint};
pub use formulation::{FieldSolve, Formulation, FormulationKind};
pub use laplacian::laplacian;
pub use onering::OneRingSolver;
pub use proxy::{Proxy, ProxySolver};
pub use route::{SolveMethod, ONE_RING_FROM};
pub use solver::{harmonic_field, FieldSolver, SymbolicSystem};
pub use strokes::{stroke_path, stroke_path_edges, validate_strokes};
pub use weights::{edge_weights, WeightKind};
