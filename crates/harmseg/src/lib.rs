//! harmseg: interactive mesh segmentation from cross-boundary strokes.
//!
//! The method is Lian et al.'s "A semi-automatic 3D mesh segmentation based on cross-boundary
//! strokes", made exact by `METHOD.md`. The modules follow its pipeline, one folder per stage and
//! one file per step, named after it:
//!
//! | stage | module | METHOD.md |
//! |---|---|---|
//! | the mesh, repaired from the user's file | [`mesh`] (`topology`, `repair`, `origin`, [`mesh::normals`], `shapes`) | 1 |
//! | reading and writing files | [`io`] (one module per format, `.seg`, atomic writes) | |
//! | the harmonic field | [`field`] ([`field::weights`], [`field::laplacian`](mod@field::laplacian), [`field::strokes`], [`field::constraints`], [`field::formulation`], [`field::solver`], [`field::onering`], [`field::route`]; [`field::proxy`], a part's coarse proxy for previews) | 2-4 |
//! | one cut | [`cut`] ([`cut::isolines`](mod@cut::isolines), [`cut::select`], [`cut::binary`], [`cut::refine`], [`cut::boundary`] with [`cut::maxflow`]; [`cut::marks`] and [`cut::snap`] beyond the paper; [`cut::params`]) | 5-8 |
//! | successive cuts, the document | [`segmenter`] (the [`Segmenter`], its cache), [`session`] (saved work) | 7 |
//! | results out | [`export`] (parts, coloured meshes, labels per file triangle) | |
//! | judging it | [`eval`] ([`eval::metrics`], [`eval::simulate`], [`eval::benchmark`]) | 9 |
//!
//! [`progress`] reports progress and carries cancellation; [`error`] is the one error type.
//!
//! ```no_run
//! use harmseg::{Mesh, Params, segment};
//! use std::sync::Arc;
//! let mesh = Arc::new(Mesh::load("161.off")?);
//! let seg = segment(&mesh, &[vec![12, 3400]], &Params::default())?;
//! println!("{} faces on the start side", seg.labels.iter().filter(|&&l| l == 1).count());
//! # Ok::<(), harmseg::HarmsegError>(())
//! ```

pub mod cut;
pub mod error;
pub mod eval;
pub mod export;
pub mod field;
pub mod io;
mod memory;
pub mod mesh;
pub mod progress;
pub mod segmenter;
pub mod session;

pub use cut::{cut_of_field, isolines, score_isolines, segment, Boundary, CutInput, Isoline, Params, Refinement, Scores, Segmentation, SnapParams};
pub use error::{HarmsegError, Result};
pub use field::{edge_weights, harmonic_field, laplacian, stroke_path, FieldSolver, Formulation, FormulationKind, SolveMethod, SymbolicSystem, WeightKind};
pub use mesh::{vertex_normals, LoadOptions, Mesh, Origin, RepairReport};
pub use progress::Progress;
pub use segmenter::{default_budget, CutRecord, Document, PartInfo, Segmenter};
