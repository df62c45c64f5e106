//! The steps of the viewer's undo history.

use super::proposal::{Draft, Proposal};
use std::sync::Arc;

#[derive(Debug, Clone)]
pub(crate) enum Action {
    /// The pending strokes or marks changed (a stroke was drawn, a mark painted). `shown`: the
    /// proposal that was shown for `before`, which undo shows again at once (no solve).
    Input { before: Draft, after: Draft, shown: Option<Arc<Proposal>> },
    /// A proposal was discarded (Esc).
    Discard { proposal: Arc<Proposal> },
    /// A proposal was accepted: undo shows it again at once (the Segmenter undoes the cut), redo
    /// shows its labels at once (the Segmenter redoes it).
    Accept { proposal: Arc<Proposal> },
}
