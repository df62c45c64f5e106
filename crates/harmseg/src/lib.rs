//! harmseg: interactive mesh segmentation from cross-boundary strokes.
//!
//! The method is Lian et al.'s "A semi-automatic 3D mesh segmentation based on cross-boundary
//! strokes", made exact by `METHOD.md`. One module per step, named after it:
//! [`normals`] (METHOD 1), [`weights`] (2), [`laplacian`] (3), [`field`] (4), [`strokes`] and
//! [`isolines`] (5), [`select`] (6), [`segment`] (7), [`refine`] and [`boundary`] (8, its max
//! flow in [`maxflow`]),
//! [`marks`] and [`snap`] (side marks and the snapping cut, beyond the paper),
//! [`metrics`] (9). [`mesh`] validates input, [`io`] reads and writes files, [`export`] and
//! [`session`] get results out, [`simulate`] plays the user for evaluation.
//!
//! ```no_run
//! use harmseg::{Mesh, Params, segment};
//! use std::sync::Arc;
//! let mesh = Arc::new(Mesh::load("161.off")?);
//! let seg = segment(&mesh, &[vec![12, 3400]], &Params::default())?;
//! println!("{} faces on the start side", seg.labels.iter().filter(|&&l| l == 1).count());
//! # Ok::<(), harmseg::HarmsegError>(())
//! ```

pub mod boundary;
pub mod cache;
pub mod constraints;
pub mod cut;
mod dijkstra;
pub mod error;
pub mod eval;
pub mod export;
pub mod field;
pub mod io;
pub mod isolines;
pub mod laplacian;
pub mod marks;
pub mod maxflow;
pub mod mesh;
pub mod metrics;
/// Experiment (feature `experiments`): multilevel PCG, measured in docs/BENCHMARKS.md.
#[cfg(feature = "experiments")]
pub mod multilevel;
pub mod normals;
pub mod onering;
/// Experiment (feature `experiments`): orderings measured against AMD.
#[cfg(feature = "experiments")]
pub mod ordering;
pub mod params;
pub mod progress;
pub mod refine;
pub mod repair;
pub mod segment;
pub mod segmenter;
pub mod session;
pub mod select;
pub mod shapes;
pub mod snap;
pub mod simulate;
pub mod strokes;
pub mod weights;

pub use error::{HarmsegError, Result};
pub use field::{harmonic_field, FieldSolver, Formulation, FormulationKind, SolveMethod, SymbolicSystem};
pub use progress::Progress;
pub use isolines::{isolines, Isoline};
pub use laplacian::laplacian;
pub use marks::CutInput;
pub use mesh::Mesh;
pub use snap::SnapParams;
pub use repair::{LoadOptions, Origin, RepairReport};
pub use normals::vertex_normals;
pub use segment::{segment, Boundary, CutRecord, Params, PartInfo, Refinement, Segmentation, Segmenter};
pub use cache::default_budget;
pub use select::{score_isolines, Scores};
pub use strokes::stroke_path;
pub use weights::{edge_weights, WeightKind};
