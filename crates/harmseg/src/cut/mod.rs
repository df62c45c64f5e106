//! One binary cut from the field (METHOD.md 5-8): the candidate isolines (`isolines`, METHOD 5),
//! their scores (`select`, METHOD 6), the cut itself (`binary`, METHOD 7: the candidates that
//! cross every stroke, the chosen level, the start side), the refinement around it (`refine`,
//! METHOD 8.1 and 8.3) and the minimum-cut boundary (`boundary`, METHOD 8.2, with its max flow in
//! `maxflow`). Beyond the paper: side marks (`marks`) and the snapping cut that honours them
//! (`snap`). `params` holds the method's parameters and the boundary modes.

pub mod binary;
pub mod boundary;
pub mod isolines;
pub mod marks;
pub mod maxflow;
pub mod params;
pub mod refine;
pub mod select;
pub mod snap;

pub use binary::{cut_of_field, segment, Refinement, Segmentation};
pub use isolines::{isolines, Isoline};
pub use marks::{validate_marks, CutInput};
pub use params::{Boundary, Params};
pub use select::{score_isolines, Scores};
pub use snap::SnapParams;
pub(crate) use binary::{binary_cut, cut_from_field, field_constraints, stroke_paths, BinaryCut, CutContext, Sides};
pub(crate) use marks::map_marks;
pub(crate) use snap::FaceGraph;
