//! The cut and successive cuts, by job: [`crate::params`] (the parameters and boundary modes),
//! [`crate::cut`] (one binary cut, METHOD.md 5-8) and [`crate::segmenter`] (the Segmenter,
//! METHOD.md 7). This module keeps the paths `harmseg::segment::*` that callers use.

pub use crate::cut::{segment, Refinement, Segmentation};
pub use crate::params::{Boundary, Params};
pub use crate::progress::Progress;
pub use crate::segmenter::{CutRecord, PartInfo, Segmenter};
