//! The one error type of the library. Every fallible public function returns [`Result`].
//! The Python binding turns each variant into `harmseg_rs.HarmsegError` (a `ValueError`) with the
//! same message.

use std::path::PathBuf;

/// Everything that can go wrong, each with a message that names the problem.
#[derive(Debug, thiserror::Error)]
pub enum HarmsegError {
    /// A file could not be opened, read or written.
    #[error("cannot access '{path}': {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file was read but its contents are not a valid file of its format.
    #[error("cannot parse '{path}': {message}")]
    Parse { path: PathBuf, message: String },
    /// The file extension names no format the library reads or writes.
    #[error("unsupported file format '{path}': {message}")]
    UnsupportedFormat { path: PathBuf, message: String },
    /// The mesh itself is unusable (out-of-range index, NaN coordinate, degenerate or
    /// non-manifold face, ...).
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A stroke is unusable (too short, index out of range, ends coincide, ends on different
    /// components, a vertex both a start and an end, ...).
    #[error("invalid stroke: {0}")]
    InvalidStroke(String),
    /// A side mark is unusable (no vertex, an id out of range, a vertex marked both inside and
    /// outside, a mark off the part that the cut's strokes cut, ...); the message names the mark.
    #[error("invalid mark: {0}")]
    InvalidMark(String),
    /// A parameter is out of its range (sigma, W, number of isolines, field length, ...).
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// The method has no answer for this input (no isoline crosses the strokes, the cut leaves
    /// one side empty, the linear system is not positive definite, ...).
    #[error("segmentation failed: {0}")]
    Failed(String),
    /// The work was cancelled through [`crate::progress::Progress::cancel`].
    #[error("cancelled")]
    Cancelled,
}

/// Shorthand used across the crate.
pub type Result<T> = std::result::Result<T, HarmsegError>;

impl HarmsegError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        HarmsegError::Io { path: path.into(), source }
    }
    pub(crate) fn parse(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        HarmsegError::Parse { path: path.into(), message: message.into() }
    }
}
