//! The viewer's state and logic, with no GPU and no window, one module per job:
//!
//! * [`params`]: the panel's parameters; [`mesh_data`]: what is precomputed for a mesh;
//! * [`proposal`]: strokes, side marks, proposals and their lines (from the library), the cuts'
//!   outline;
//! * [`viewer`]: the [`ViewerState`] and its queries; [`history`]: the undo history's steps;
//! * [`document`]: strokes, marks and the proposal, and the commands that change the worker's
//!   document (accept, undo, redo, parts);
//! * [`tickets`]: loading threads and the worker's jobs as the UI tracks them (progress, cancel,
//!   latency); [`jobs`]: starting them and reading their replies; [`loading`]: opening meshes
//!   and sessions; [`export`]: labels, parts, sessions.
//!
//! No file here imports this one: each imports the files it uses.
//!
//! The egui app ([`crate::app`]) draws it and feeds it input; tests drive it directly too.

pub mod document;
pub mod export;
pub mod history;
pub mod jobs;
pub mod loading;
pub mod mesh_data;
pub mod params;
pub mod proposal;
pub mod tickets;
pub mod viewer;

pub use harmseg::{CutRecord, PartInfo};
pub use mesh_data::MeshData;
pub use params::CutParams;
pub use proposal::{dedup_mark, DocumentView, Draft, Marks, Proposal, Side, Stroke, Tool};
pub use tickets::{Activity, JobOutput, Latency, Loaded, Progress, TicketKind};
pub use viewer::{Generations, Segments, ViewerState};
