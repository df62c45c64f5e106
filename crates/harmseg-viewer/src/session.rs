//! The session file: JSON that reopens a mesh with its strokes and cuts.
//!
//! ```json
//! { "format": "harmseg-session", "version": 1, "mesh": "/abs/path/161.off",
//!   "params": { ... }, "cuts": [ { "strokes": [[12, 40, 3400]], "params": { ... }, "row": 7 } ],
//!   "parts": [ { "name": "body", "visible": true }, { "name": "head", "visible": true } ] }
//! ```
//! `mesh` is `null` for the generated sample. Reopening loads the mesh and replays every cut
//! (strokes with their parameters, and the candidate row that was accepted).

use crate::state::UiParams;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionFile {
    pub format: String,
    pub version: u32,
    pub mesh: Option<String>,
    pub params: UiParams,
    pub cuts: Vec<CutFile>,
    pub parts: Vec<PartFile>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CutFile {
    /// Each stroke's vertex ids (0-based), as handed to the library.
    pub strokes: Vec<Vec<usize>>,
    pub params: UiParams,
    /// The accepted row of the candidates' table (0-based).
    pub row: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartFile {
    pub name: String,
    pub visible: bool,
}
