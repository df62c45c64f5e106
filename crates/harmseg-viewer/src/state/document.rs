//! Editing the document: strokes, side marks and the proposal (the UI's own input), and the
//! accepted cuts and parts, which live in the worker's Segmenter: accept, undo and redo of a cut
//! and part changes are commands to it, and the document it publishes back is what the UI shows.
//! Undo and redo cover every stroke, mark, discard and cut. Never waits.

use super::history::Action;
use super::proposal::{dedup_mark, Draft, Proposal, Side, Stroke};
use super::tickets::TicketKind;
use super::viewer::ViewerState;
use crate::bvh::Hit;
use crate::worker::Command;
use harmseg::PartInfo;
use std::sync::Arc;

impl ViewerState {
    // ---- strokes and cuts ----------------------------------------------------------------

    /// Starts a stroke at a surface hit.
    pub fn begin_stroke(&mut self, hit: &Hit) {
        let Some(d) = &self.data else { return };
        let v = d.hit_vertex(hit);
        self.drawing = Some(Stroke {
            vertices: vec![v],
            points: vec![hit.point],
        });
        self.gen.lines += 1;
    }

    /// Extends the stroke being drawn.
    pub fn extend_stroke(&mut self, hit: &Hit) {
        let Some(d) = &self.data else { return };
        let v = d.hit_vertex(hit);
        if let Some(s) = &mut self.drawing {
            if s.vertices.last() != Some(&v) {
                s.vertices.push(v);
            }
            s.points.push(hit.point);
            self.gen.lines += 1;
        }
    }

    /// Ends the stroke being drawn; with `add` it joins the pending strokes (one cut constrained
    /// by several strokes), otherwise it replaces them. Starts the solve.
    pub fn end_stroke(&mut self, add: bool) {
        let Some(s) = self.drawing.take() else { return };
        self.gen.lines += 1;
        let Some(d) = &self.data else { return };
        let lib = s.for_library(d.mesh.vertices());
        if lib.len() < 2 || lib[0] == lib[lib.len() - 1] {
            self.status = "stroke too short: drag from inside one part to inside another".into();
            return;
        }
        let before = self.pending.clone();
        // A stroke added to the proposed cut keeps its marks; a new cut starts without any.
        let mut after = if add && self.proposal.is_some() {
            before.clone()
        } else {
            Draft::default()
        };
        after.strokes.push(s);
        self.push_input(before, after.clone());
        self.set_pending(after);
    }

    // ---- side marks ----------------------------------------------------------------------

    /// Starts painting a side mark at a surface hit (a paint mode): the hit's vertex, snapped as
    /// a stroke's ends are ([`MeshData::hit_vertex`]).
    pub fn begin_mark(&mut self, side: Side, hit: &Hit) {
        let Some(d) = &self.data else { return };
        let v = d.hit_vertex(hit);
        self.painting = Some((side, vec![v]));
        self.gen.lines += 1;
    }

    /// Extends the mark being painted with the vertex at a surface hit.
    pub fn extend_mark(&mut self, hit: &Hit) {
        let Some(d) = &self.data else { return };
        let v = d.hit_vertex(hit);
        if let Some((_, vs)) = &mut self.painting {
            if vs.last() != Some(&v) {
                vs.push(v);
                self.gen.lines += 1;
            }
        }
    }

    /// Ends the mark being painted: it joins the proposed cut ([`ViewerState::add_mark`]).
    pub fn end_mark(&mut self) -> bool {
        let Some((side, vs)) = self.painting.take() else { return false };
        self.gen.lines += 1;
        self.add_mark(side, &vs)
    }

    /// Adds a side mark on these mesh vertices (deduplicated; one vertex for a click) to the
    /// proposed cut and proposes it again at once, as one undoable step. Refused, with a status
    /// message, when there is no proposed cut (a cut starts from a stroke) or the same mark is
    /// already there. The library checks the rest: a mark it refuses
    /// ([`harmseg::HarmsegError::InvalidMark`], e.g. one in another part) is dropped again and
    /// the previous proposal stays, with the library's message in the status line.
    pub fn add_mark(&mut self, side: Side, vertices: &[usize]) -> bool {
        if self.data.is_none() || self.is_loading() {
            return false;
        }
        let mark = dedup_mark(vertices);
        if mark.is_empty() {
            return false;
        }
        if self.pending.strokes.is_empty() {
            self.status = format!(
                "{} mark refused: there is no proposed cut yet; a cut starts from a stroke (left-drag in stroke mode, key 1)",
                side.name()
            );
            return false;
        }
        if self.pending.marks.side(side).contains(&mark) {
            self.status = format!("already an {} mark there", side.name());
            return false;
        }
        let before = self.pending.clone();
        let mut after = before.clone();
        after.marks.side_mut(side).push(mark);
        self.push_input(before, after.clone());
        self.set_pending_as(after, TicketKind::Mark);
        true
    }

    /// The proposal's job failed with [`harmseg::HarmsegError::InvalidMark`]: when the last step
    /// of the history added the mark the library refused, that step is dropped and the proposal
    /// of the strokes and marks before it stays (or is computed again, when a newer mark had
    /// superseded it); the library's message goes to the status line. Returns false when the
    /// last step added no mark (then the failure is a stroke's).
    pub(crate) fn refuse_mark(&mut self, error: &str) -> bool {
        let added_mark = matches!(
            self.undo_stack.last(),
            Some(Action::Input { before, after, .. })
                if *after == self.pending && before.strokes == after.strokes && before.marks != after.marks
        );
        if !added_mark {
            return false;
        }
        let Some(Action::Input { before, shown, .. }) = self.undo_stack.pop() else { return false };
        self.pending = before;
        self.gen.lines += 1;
        let fits = |p: &Arc<Proposal>| p.is_for(&self.pending) && p.params == self.params;
        let keep = self.proposal.clone().filter(fits).or(shown.filter(fits));
        match keep {
            Some(p) => {
                if self.proposal.as_ref().is_none_or(|q| !Arc::ptr_eq(q, &p)) {
                    self.set_proposal(Some(p));
                }
            }
            None if !self.pending.strokes.is_empty() => self.start_propose_as(TicketKind::Mark),
            None => self.set_proposal(None),
        }
        self.status = format!("mark refused, the cut stays as it was before the mark: {error}");
        if let Some(t) = self.propose_job.as_mut() {
            t.note = Some(self.status.clone());
        }
        true
    }

    /// A whole stroke through the given vertices (for scripted use and tests).
    pub fn add_stroke_vertices(&mut self, vertices: &[usize], add: bool) {
        let Some(d) = &self.data else { return };
        let pts = vertices
            .iter()
            .map(|&v| d.mesh.vertices()[v].map(|c| c as f32))
            .collect();
        self.drawing = Some(Stroke {
            vertices: vertices.to_vec(),
            points: pts,
        });
        self.end_stroke(add);
    }

    pub(crate) fn push_action(&mut self, a: Action) {
        self.undo_stack.push(a);
        self.redo_stack.clear();
    }

    /// Records a change of the pending strokes and marks, with the proposal shown for `before`.
    fn push_input(&mut self, before: Draft, after: Draft) {
        let shown = self.proposal.clone().filter(|p| p.is_for(&before));
        self.push_action(Action::Input { before, after, shown });
    }

    /// Sets the pending strokes and marks and (re)computes their proposal.
    pub(crate) fn set_pending(&mut self, draft: Draft) {
        self.set_pending_as(draft, TicketKind::Propose);
    }

    /// [`ViewerState::set_pending`], the job labelled `kind` (a stroke's or a mark's).
    fn set_pending_as(&mut self, draft: Draft, kind: TicketKind) {
        self.pending = draft;
        self.error = None;
        self.gen.lines += 1;
        if self.pending.strokes.is_empty() {
            self.cancel_propose();
            self.set_proposal(None);
            return;
        }
        self.start_propose_as(kind);
    }

    /// After a parameter change: re-scores the proposal when the field is the same (number of
    /// isolines, score sigma), otherwise solves the pending strokes again; a changed field also
    /// prepares the parts again for the new weights.
    pub fn params_changed(&mut self) {
        // The proposal the pending strokes have (shown, or being re-scored).
        let base = match &self.propose_job {
            Some(t) if matches!(t.kind, TicketKind::Rescore | TicketKind::ChooseRow) => t.base.clone(),
            Some(_) => None,
            None => self.proposal.clone().filter(|p| p.is_for(&self.pending)),
        };
        let field_changed = match &base {
            Some(b) => !b.params.same_field(&self.params),
            None => true,
        };
        if let Some(b) = base.filter(|b| b.params.same_field(&self.params) && b.params.boundary == self.params.boundary)
        {
            if b.params.same_cut(&self.params) {
                // Back to the proposal's own parameters: nothing to compute.
                self.cancel_propose();
                if self.proposal.as_ref().is_none_or(|p| !Arc::ptr_eq(p, &b)) {
                    self.set_proposal(Some(b));
                }
            } else {
                self.start_rescore(b);
            }
            return;
        }
        if !self.pending.strokes.is_empty() {
            self.start_propose();
        }
        if field_changed && self.pending.strokes.is_empty() {
            self.start_prepare(None);
        }
    }

    /// Previews another candidate isoline of the proposal as the cut: the worker asks the
    /// library for that row's cut ([`Segmenter::choose_row`], with the proposal's boundary mode),
    /// as a job that a newer pick, stroke, parameter change or undo supersedes. Ignored while the
    /// proposal itself is being computed.
    pub fn select_row(&mut self, row: usize) {
        let running = self.propose_job.as_ref().map(|t| t.kind);
        if self.showing_preview() {
            self.status = "computing the exact cut: pick a row when it is shown".into();
            return;
        }
        if matches!(running, Some(TicketKind::Propose | TicketKind::Mark | TicketKind::Rescore)) {
            self.status = "still solving: pick a row when the cut is shown".into();
            return;
        }
        // The proposal the rows belong to: the one a running pick started from, or the shown one.
        let base = match &self.propose_job {
            Some(t) => t.base.clone(),
            None => self.proposal.clone(),
        };
        let Some(base) = base else { return };
        if row >= base.seg.values.len() {
            return;
        }
        if self.proposal.as_ref().is_some_and(|p| p.row == row && p.strokes == base.strokes && p.marks == base.marks) {
            // Already shown: a running pick of another row is dropped.
            self.cancel_propose();
            return;
        }
        self.cancel_propose();
        let mut t = self.ticket(TicketKind::ChooseRow, &format!("cutting along isoline {}", row + 1));
        t.base = Some(base.clone());
        let c = Command::ChooseRow {
            job: t.id,
            row: (row != base.seg.best).then_some(row),
            base,
            cancel: t.cancel.clone(),
        };
        if self.send(c) {
            self.status = format!("cutting along isoline {}…", row + 1);
            self.propose_job = Some(t);
        }
    }

    /// Accepts the proposal (Enter). Returns false when there is none (or it is still solving).
    /// The labels change at once; the worker applies the cut after what it is doing, then
    /// prepares both new parts.
    pub fn accept(&mut self) -> bool {
        if self.showing_preview() {
            // The preview is never recorded: accept the exact proposal when it arrives.
            self.accept_when_exact = true;
            self.status = "waiting for the exact cut to accept it…".into();
            return false;
        }
        if self.is_solving() {
            self.status = "still solving: accept when the cut is shown".into();
            return false;
        }
        let Some(p) = self.proposal.clone() else {
            return false;
        };
        if p.seg.labels.len() != self.labels().len() {
            self.error = Some("the proposal is for another mesh".into());
            return false;
        }
        // Exactly the shown segmentation: the library records its strokes, marks, parameters,
        // boundary mode and picked row, and publishes the document with the cut.
        if !self.send_doc(Command::Accept { seg: p.seg.clone(), shown: p.gpu_labels.clone() }) {
            return false;
        }
        let n = p.new_label + 1;
        let parts = vec![p.part, p.new_label];
        self.accepting = Some(p.clone());
        self.gen.accepted += 1;
        self.push_action(Action::Accept { proposal: p });
        self.pending = Draft::default();
        self.gen.lines += 1;
        self.dirty = true;
        self.status = format!("cut accepted: {n} parts");
        self.set_proposal(None);
        self.start_prepare(Some(parts));
        true
    }

    /// Sends a command that changes the Segmenter's document; its [`Reply::Document`] follows.
    fn send_doc(&mut self, c: Command) -> bool {
        let sent = self.send(c);
        if sent {
            self.doc_in_flight += 1;
        }
        sent
    }

    /// Discards the proposal (Esc).
    pub fn discard(&mut self) -> bool {
        if let Some(p) = self.proposal.clone() {
            self.push_action(Action::Discard { proposal: p });
            self.pending = Draft::default();
            self.cancel_propose();
            self.set_proposal(None);
            self.status = "cut discarded".into();
            true
        } else if self.propose_job.is_some() || !self.pending.is_empty() {
            let before = std::mem::take(&mut self.pending);
            self.push_action(Action::Input { before, after: Draft::default(), shown: None });
            self.cancel_propose();
            self.set_proposal(None);
            true
        } else {
            false
        }
    }

    pub(crate) fn restore_proposal(&mut self, p: Arc<Proposal>) {
        self.pending = Draft { strokes: p.strokes.clone(), marks: p.marks.clone() };
        self.cancel_propose();
        self.set_proposal(Some(p));
    }

    /// Undoes the last stroke, mark, discard or cut (Ctrl+Z). Never waits: the document changes at
    /// once, running work is cancelled, the worker follows.
    pub fn undo(&mut self) -> bool {
        if !self.can_undo() {
            return false;
        }
        let Some(a) = self.undo_stack.pop() else { return false };
        let mut restore = None;
        match &a {
            Action::Input { before, shown, .. } => {
                // The proposal shown before the step, at once when it still has the current
                // parameters; otherwise computed again.
                match shown.clone().filter(|p| p.params == self.params) {
                    Some(p) => restore = Some(p),
                    None => self.set_pending(before.clone()),
                }
            }
            Action::Discard { proposal } => self.restore_proposal(proposal.clone()),
            Action::Accept { proposal } => {
                if !self.send_doc(Command::Undo) {
                    self.undo_stack.push(a);
                    return false;
                }
                let proposal = proposal.clone();
                self.accepting = None;
                self.gen.accepted += 1;
                self.gen.labels += 1;
                self.dirty = true;
                self.restore_proposal(proposal.clone());
                self.start_prepare(Some(vec![proposal.part]));
            }
        }
        if let Some(p) = restore {
            self.restore_proposal(p);
        }
        self.redo_stack.push(a);
        self.status = "undone".into();
        true
    }

    /// Redoes the last undone action (Ctrl+Shift+Z).
    pub fn redo(&mut self) -> bool {
        if !self.can_redo() {
            return false;
        }
        let Some(a) = self.redo_stack.pop() else { return false };
        match &a {
            Action::Input { before, after, .. } => {
                let kind = if before.strokes == after.strokes && before.marks != after.marks {
                    TicketKind::Mark
                } else {
                    TicketKind::Propose
                };
                self.set_pending_as(after.clone(), kind);
            }
            Action::Discard { .. } => {
                self.pending = Draft::default();
                self.gen.lines += 1;
                self.cancel_propose();
                self.set_proposal(None);
            }
            Action::Accept { proposal } => {
                if !self.send_doc(Command::Redo { shown: proposal.gpu_labels.clone() }) {
                    self.redo_stack.push(a);
                    return false;
                }
                let parts = vec![proposal.part, proposal.new_label];
                self.accepting = Some(proposal.clone());
                self.gen.accepted += 1;
                self.gen.labels += 1;
                self.pending = Draft::default();
                self.gen.lines += 1;
                self.cancel_propose();
                self.dirty = true;
                self.set_proposal(None);
                self.start_prepare(Some(parts));
            }
        }
        self.undo_stack.push(a);
        self.status = format!("redone: {} parts", self.n_parts());
        true
    }

    /// Shows or hides part `label` (the Segmenter records it; the session saves it).
    pub fn set_part_visible(&mut self, label: usize, visible: bool) {
        self.edit_part(label, |p| p.visible = visible);
    }

    /// Renames part `label` (a blank name is ignored). Unsaved until the session is saved.
    pub fn rename_part(&mut self, label: usize, name: &str) {
        let name = name.trim();
        if name.is_empty() || self.part(label).is_some_and(|p| p.name == name) {
            return;
        }
        self.edit_part(label, |p| p.name = name.to_string());
        self.dirty = true;
    }

    /// Recolours part `label` (`None`: the palette's colour).
    pub fn set_part_color(&mut self, label: usize, color: Option<[u8; 3]>) {
        self.edit_part(label, |p| p.color = color);
        self.dirty = true;
    }

    /// A change to one part, sent to the Segmenter and shown at once until it publishes it.
    fn edit_part(&mut self, label: usize, change: impl FnOnce(&mut PartInfo)) {
        // A part of the cut just accepted may not be published yet: it starts as the library's
        // new part does.
        let Some(mut info) = self.part(label).cloned().or_else(|| (label < self.n_parts()).then(|| PartInfo::new(label))) else {
            return;
        };
        change(&mut info);
        if self.send_doc(Command::SetPart { label, info: info.clone() }) {
            self.part_edits.push((label, info));
            self.gen.palette += 1;
        }
    }
}
