//! The stroke simulator: from a human segmentation, the strokes a user would draw to reproduce
//! it, one per segment to cut off. The protocol is written in `docs/EVALUATION.md`.
//!
//! Deterministic: it depends only on the mesh and the labels.

use crate::mesh::{Mesh, distances, face_areas, norm, sub};
use crate::error::{HarmsegError, Result};
use crate::export::check_labels;
use crate::cut::CutInput;

/// One simulated stroke: cut `segment` off, drawn from inside it to inside `neighbour`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedStroke {
    pub segment: usize,
    pub neighbour: usize,
    /// `[start, end]`: start inside `segment`, end inside `neighbour`.
    pub stroke: Vec<usize>,
}

/// Areas of the segments and the shared boundary length between each pair.
fn segment_geometry(
    mesh: &Mesh,
    labels: &[usize],
    k: usize,
    face_area: &[f64],
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let vx = mesh.vertices();
    let mut area = vec![0.0; k];
    for (f, &a) in face_area.iter().enumerate() {
        area[labels[f]] += a;
    }
    let mut shared = vec![vec![0.0f64; k]; k];
    for (e, [f, g]) in mesh.label_boundary_edges(labels) {
        let (a, b) = (labels[f], labels[g]);
        let [p, q] = mesh.edges()[e];
        let len = norm(sub(vx[p], vx[q]));
        shared[a][b] += len;
        shared[b][a] += len;
    }
    (area, shared)
}

/// One stroke from inside the faces `s_faces` to inside the faces `n_faces`, both within the faces
/// `part` (flags per face). Start: the vertex of `s` deepest from its border (ties: lower id); a
/// segment too thin to have a vertex off its border starts at its deepest border vertex. End: in
/// `n`, at least as deep from the shared border as the start is from its own (or as deep as `n`
/// allows), and of those the nearest to the start along mesh edges inside `part`.
fn place_stroke(
    mesh: &Mesh,
    s_faces: &[bool],
    n_faces: &[bool],
    part: &[bool],
) -> Option<Vec<usize>> {
    let n = mesh.n_vertices();
    let mut in_s = vec![false; n];
    let mut in_other_than_s = vec![false; n];
    let mut in_n = vec![false; n];
    let mut in_other_than_n = vec![false; n];
    let mut in_part = vec![false; n];
    for (f, t) in mesh.faces().iter().enumerate() {
        for &v in t {
            if s_faces[f] {
                in_s[v] = true
            } else {
                in_other_than_s[v] = true
            }
            if n_faces[f] {
                in_n[v] = true
            } else {
                in_other_than_n[v] = true
            }
            if part[f] {
                in_part[v] = true;
            }
        }
    }
    let s_border: Vec<usize> = (0..n).filter(|&v| in_s[v] && in_other_than_s[v]).collect();
    let ds = distances(mesh, &s_border, Some(&in_s));
    let deepest = |only_interior: bool| {
        (0..n)
            .filter(|&v| in_s[v] && ds[v].is_finite() && (!only_interior || !in_other_than_s[v]))
            .max_by(|&a, &b| ds[a].total_cmp(&ds[b]).then(b.cmp(&a)))
    };
    let start = deepest(true).or_else(|| deepest(false))?;
    let depth = ds[start];
    let interior_n: Vec<usize> = (0..n).filter(|&v| in_n[v] && !in_other_than_n[v]).collect();
    if interior_n.is_empty() {
        return None;
    }
    // Depth inside n from the border it shares with s (if they touch).
    let n_border: Vec<usize> = (0..n).filter(|&v| in_n[v] && in_s[v]).collect();
    let candidates: Vec<usize> = if n_border.is_empty() {
        interior_n
    } else {
        let dn = distances(mesh, &n_border, Some(&in_n));
        let max_depth = interior_n
            .iter()
            .map(|&v| dn[v])
            .filter(|d| d.is_finite())
            .fold(0.0, f64::max);
        let want = depth.min(max_depth);
        interior_n
            .into_iter()
            .filter(|&v| dn[v].is_finite() && dn[v] >= want)
            .collect()
    };
    let from_start = distances(mesh, &[start], Some(&in_part));
    let end = candidates
        .into_iter()
        .filter(|&v| from_start[v].is_finite())
        .min_by(|&a, &b| from_start[a].total_cmp(&from_start[b]).then(a.cmp(&b)))?;
    (end != start).then(|| vec![start, end])
}

/// The strokes that reproduce `labels` (one label per face, contiguous) on an untouched mesh, in
/// the order they are drawn: the first step of the protocol of `docs/EVALUATION.md` for every
/// segment, as if every earlier cut had been perfect.
pub fn simulate_strokes(mesh: &Mesh, labels: &[usize]) -> Result<Vec<SimulatedStroke>> {
    let k = check_labels(mesh, labels)?;
    let (area, shared) = segment_geometry(mesh, labels, k, &face_areas(mesh));
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| area[a].total_cmp(&area[b]).then(a.cmp(&b)));
    let mut remaining = vec![true; k];
    let mut out = Vec::new();
    for &s in order.iter().take(k.saturating_sub(1)) {
        let Some(nb) = best_neighbour(&shared, &remaining, s) else {
            continue;
        };
        remaining[s] = false;
        let s_faces: Vec<bool> = labels.iter().map(|&l| l == s).collect();
        let n_faces: Vec<bool> = labels.iter().map(|&l| l == nb).collect();
        if let Some(stroke) = place_stroke(mesh, &s_faces, &n_faces, &vec![true; labels.len()]) {
            out.push(SimulatedStroke {
                segment: s,
                neighbour: nb,
                stroke,
            });
        }
    }
    if k > 1 && out.is_empty() {
        return Err(HarmsegError::Failed(
            "no stroke could be placed for this segmentation".into(),
        ));
    }
    Ok(out)
}

/// The still-attached neighbour of `s` sharing the longest boundary with it (ties: lower label).
fn best_neighbour(shared: &[Vec<f64>], remaining: &[bool], s: usize) -> Option<usize> {
    (0..shared.len())
        .filter(|&j| j != s && remaining[j] && shared[s][j] > 0.0)
        .max_by(|&a, &b| shared[s][a].total_cmp(&shared[s][b]).then(b.cmp(&a)))
}

/// The outcome of [`reproduce`].
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// The labels the simulated user's cuts gave.
    pub labels: Vec<usize>,
    /// The strokes that were drawn, in order (including those whose cut failed).
    pub strokes: Vec<SimulatedStroke>,
    /// How many strokes gave no cut (the method's error), and how many segments got no stroke.
    pub failed: usize,
    pub skipped: usize,
}

/// Plays the one-stroke simulated user of `docs/EVALUATION.md` against `segmenter` (the
/// corrective user of [`reproduce_corrective`] with one stroke per target): segments are cut off
/// one at a time, smallest first, each stroke placed inside the piece of the current part that
/// holds most of the segment.
pub fn reproduce(segmenter: &mut crate::Segmenter, human: &[usize]) -> Result<Reproduction> {
    let run = reproduce_corrective(
        &mut SegmenterCutter::new(segmenter),
        human,
        &CorrectiveOptions {
            max_strokes: 1,
            target_iou: 1.0,
        },
    )?;
    let mesh = segmenter.mesh();
    let strokes = run
        .targets
        .iter()
        .flat_map(|t| {
            t.strokes.iter().map(|st| {
                // With no attached neighbour left the stroke ends in the rest of the part: name
                // the segment it ends in.
                let end = st[st.len() - 1];
                let nb = t.neighbour.unwrap_or_else(|| {
                    mesh.faces()
                        .iter()
                        .position(|f| f.contains(&end))
                        .map_or(t.segment, |f| human[f])
                });
                SimulatedStroke {
                    segment: t.segment,
                    neighbour: nb,
                    stroke: st.clone(),
                }
            })
        })
        .collect();
    Ok(Reproduction {
        labels: run.labels,
        strokes,
        failed: run.failed,
        skipped: run.skipped,
    })
}

// ---------------------------------------------------------------------------------------------
// The corrective simulated user (docs/EVALUATION.md, "The corrective user").

/// What the corrective user plays against: a state of parts, and cuts proposed from strokes and
/// then accepted. [`SegmenterCutter`] is the real method; a test may give a perfect or a useless
/// proposer.
pub trait Cutter {
    fn mesh(&self) -> &Mesh;
    /// Current labels, one per face, 0-based and contiguous.
    fn labels(&self) -> &[usize];
    fn n_parts(&self) -> usize;
    /// The labels after the cut `strokes` (all in one part) would make: the start side gets the
    /// new label `n_parts()`. Not applied.
    fn propose(&mut self, strokes: &[Vec<usize>]) -> Result<Vec<usize>>;
    /// [`Cutter::propose`] with side marks (the corrective user with marks). A cutter that
    /// takes no marks refuses them.
    fn propose_input(&mut self, input: &CutInput) -> Result<Vec<usize>> {
        if input.has_marks() {
            return Err(HarmsegError::Failed("this cutter takes no side marks".into()));
        }
        self.propose(&input.strokes)
    }
    /// Applies the last successful proposal.
    fn accept(&mut self) -> Result<()>;
}

/// The method itself as a [`Cutter`].
pub struct SegmenterCutter<'a> {
    pub segmenter: &'a mut crate::Segmenter,
    last: Option<crate::Segmentation>,
}

impl<'a> SegmenterCutter<'a> {
    pub fn new(segmenter: &'a mut crate::Segmenter) -> Self {
        SegmenterCutter {
            segmenter,
            last: None,
        }
    }
}

impl Cutter for SegmenterCutter<'_> {
    fn mesh(&self) -> &Mesh {
        self.segmenter.mesh()
    }
    fn labels(&self) -> &[usize] {
        self.segmenter.labels()
    }
    fn n_parts(&self) -> usize {
        self.segmenter.n_parts()
    }
    fn propose(&mut self, strokes: &[Vec<usize>]) -> Result<Vec<usize>> {
        self.propose_input(&CutInput::new(strokes.to_vec()))
    }
    fn propose_input(&mut self, input: &CutInput) -> Result<Vec<usize>> {
        let seg = self.segmenter.propose(input)?;
        let labels = seg.labels.clone();
        self.last = Some(seg);
        Ok(labels)
    }
    fn accept(&mut self) -> Result<()> {
        match self.last.take() {
            Some(seg) => self.segmenter.accept(&seg),
            None => Err(HarmsegError::Failed("no proposal to accept".into())),
        }
    }
}

/// The corrective user's limits: at most `max_strokes` strokes per target segment, stopping as
/// soon as the proposal's IoU with the target reaches `target_iou`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrectiveOptions {
    pub max_strokes: usize,
    pub target_iou: f64,
}

impl Default for CorrectiveOptions {
    fn default() -> Self {
        CorrectiveOptions {
            max_strokes: 5,
            target_iou: 0.9,
        }
    }
}

/// Why the method refused a stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// No candidate level set crosses every stroke's path (METHOD.md 5).
    NoIsoline,
    /// The stroke's ends lie in different parts, or off the piece that holds its start.
    DifferentParts,
    /// Anything else (an empty side, an invalid stroke).
    Other,
}

impl Refusal {
    pub fn of(e: &HarmsegError) -> Refusal {
        let msg = e.to_string();
        if msg.contains("isolines crosses every stroke") {
            Refusal::NoIsoline
        } else if msg.contains("different parts") || msg.contains("is not on the connected piece") {
            Refusal::DifferentParts
        } else {
            Refusal::Other
        }
    }
}

/// One target segment as the corrective user went through it.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetTrace {
    pub segment: usize,
    /// The segment the first stroke ends in (`None`: the rest of the part, no neighbour left).
    pub neighbour: Option<usize>,
    /// Every stroke drawn for this target, in order (refused ones included).
    pub strokes: Vec<Vec<usize>>,
    /// The corrective user with marks: every click after the first stroke, in order, as
    /// (`inside`, vertex); empty under the other protocols.
    pub clicks: Vec<(bool, usize)>,
    /// IoU (by area, within the part that was cut) of the proposal after each input (stroke or
    /// click, in order); a refused input repeats the previous value (0 before any proposal).
    pub ious: Vec<f64>,
    /// Which inputs the method refused, and why.
    pub refused: Vec<Option<Refusal>>,
    /// Whether a cut was accepted for this target.
    pub accepted: bool,
}

impl TargetTrace {
    /// Inputs given for this target: strokes and clicks.
    pub fn n_inputs(&self) -> usize {
        self.strokes.len() + self.clicks.len()
    }
    /// Inputs (strokes, or the first stroke and clicks) needed to reach `iou`, or `cap` when it
    /// was not reached within them.
    pub fn strokes_to(&self, iou: f64, cap: usize) -> usize {
        self.ious
            .iter()
            .position(|&x| x >= iou)
            .map_or(cap, |i| (i + 1).min(cap))
    }
    /// The IoU after `k` strokes (the last one when fewer were drawn).
    pub fn iou_after(&self, k: usize) -> f64 {
        if self.ious.is_empty() || k == 0 {
            return 0.0;
        }
        self.ious[k.min(self.ious.len()) - 1]
    }
}

/// The outcome of [`reproduce_corrective`].
#[derive(Debug, Clone, PartialEq)]
pub struct CorrectiveRun {
    pub labels: Vec<usize>,
    /// One trace per target that got a stroke, in the order they were cut.
    pub targets: Vec<TargetTrace>,
    /// Targets whose strokes were all refused (no cut was made for them).
    pub failed: usize,
    /// Targets that got no stroke (no place for one inside the part).
    pub skipped: usize,
}

impl CorrectiveRun {
    /// Strokes the method refused, by reason: (no isoline, different parts, other).
    pub fn refusals(&self) -> (usize, usize, usize) {
        let mut r = (0, 0, 0);
        for t in &self.targets {
            for x in t.refused.iter().flatten() {
                match x {
                    Refusal::NoIsoline => r.0 += 1,
                    Refusal::DifferentParts => r.1 += 1,
                    Refusal::Other => r.2 += 1,
                }
            }
        }
        r
    }
    pub fn n_strokes(&self) -> usize {
        self.targets.iter().map(|t| t.strokes.len()).sum()
    }
    /// Inputs given: strokes and clicks.
    pub fn n_inputs(&self) -> usize {
        self.targets.iter().map(|t| t.n_inputs()).sum()
    }
}

/// Face-connected pieces of the faces with `set[f]`, each sorted, in order of their lowest face.
fn face_pieces(mesh: &Mesh, set: &[bool]) -> Vec<Vec<usize>> {
    mesh.face_pieces(|f| set[f])
}

fn flags(n: usize, faces: &[usize]) -> Vec<bool> {
    let mut x = vec![false; n];
    for &f in faces {
        x[f] = true;
    }
    x
}

/// IoU by area of the faces `a` and `b` (flags).
fn iou(a: &[bool], b: &[bool], area: &[f64]) -> f64 {
    let (mut i, mut u) = (0.0, 0.0);
    for f in 0..a.len() {
        if a[f] && b[f] {
            i += area[f];
        }
        if a[f] || b[f] {
            u += area[f];
        }
    }
    if u > 0.0 {
        i / u
    } else {
        1.0
    }
}

/// The error regions of a proposal inside `piece`: the face-connected pieces of the missed target
/// area and of the wrongly included area, largest first (ties: lowest face).
fn error_regions(
    mesh: &Mesh,
    target: &[bool],
    proposed: &[bool],
    piece: &[bool],
    area: &[f64],
) -> Vec<Vec<usize>> {
    let m = target.len();
    let missed: Vec<bool> = (0..m)
        .map(|f| piece[f] && target[f] && !proposed[f])
        .collect();
    let extra: Vec<bool> = (0..m)
        .map(|f| piece[f] && !target[f] && proposed[f])
        .collect();
    let mut regions: Vec<(f64, Vec<usize>)> = Vec::new();
    for set in [&missed, &extra] {
        for p in face_pieces(mesh, set) {
            regions.push((p.iter().map(|&f| area[f]).sum(), p));
        }
    }
    regions.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1[0].cmp(&b.1[0])));
    regions.into_iter().map(|r| r.1).collect()
}

/// A corrective stroke across the target's border at the error region `region`: from inside the
/// target to inside the rest of the piece, both ends at least `depth` deep from the target's
/// border (or as deep as each side allows), each the nearest such vertex to the region's deepest
/// vertex.
fn corrective_stroke(
    mesh: &Mesh,
    target: &[bool],
    piece: &[bool],
    region: &[usize],
    depth: f64,
) -> Option<Vec<usize>> {
    let n = mesh.n_vertices();
    let m = target.len();
    let region = flags(m, region);
    let other: Vec<bool> = (0..m).map(|f| piece[f] && !target[f]).collect();
    let inside: Vec<bool> = (0..m).map(|f| piece[f] && target[f]).collect();
    let (mut in_r, mut out_r) = (vec![false; n], vec![false; n]);
    let (mut in_t, mut in_o, mut out_t, mut out_o, mut in_piece) = (
        vec![false; n],
        vec![false; n],
        vec![false; n],
        vec![false; n],
        vec![false; n],
    );
    for (f, t) in mesh.faces().iter().enumerate() {
        for &v in t {
            if region[f] {
                in_r[v] = true
            } else {
                out_r[v] = true
            }
            if inside[f] {
                in_t[v] = true
            } else {
                out_t[v] = true
            }
            if other[f] {
                in_o[v] = true
            } else {
                out_o[v] = true
            }
            if piece[f] {
                in_piece[v] = true;
            }
        }
    }
    let centre = deepest_vertex(mesh, &in_r, &out_r)?;
    let border: Vec<usize> = (0..n).filter(|&v| in_t[v] && in_o[v]).collect();
    if border.is_empty() {
        return None;
    }
    let from_centre = distances(mesh, &[centre], Some(&in_piece));
    let pick = |in_s: &[bool], out_s: &[bool]| -> Option<usize> {
        let ds = distances(mesh, &border, Some(in_s));
        let interior: Vec<usize> = (0..n)
            .filter(|&v| in_s[v] && !out_s[v] && ds[v].is_finite())
            .collect();
        let max_depth = interior.iter().map(|&v| ds[v]).fold(0.0, f64::max);
        let want = depth.min(max_depth);
        interior
            .into_iter()
            .filter(|&v| ds[v] >= want && from_centre[v].is_finite())
            .min_by(|&a, &b| from_centre[a].total_cmp(&from_centre[b]).then(a.cmp(&b)))
    };
    let (p, q) = (pick(&in_t, &out_t)?, pick(&in_o, &out_o)?);
    (p != q).then(|| vec![p, q])
}

/// A region's deepest vertex: the one farthest (along edges, inside the region) from its border,
/// ties to the lowest id (a border vertex when every vertex is on the border).
/// `in_r[v]`: v is on a face of the region; `out_r[v]`: on a face outside it.
fn deepest_vertex(mesh: &Mesh, in_r: &[bool], out_r: &[bool]) -> Option<usize> {
    let n = mesh.n_vertices();
    let r_border: Vec<usize> = (0..n).filter(|&v| in_r[v] && out_r[v]).collect();
    let dr = distances(mesh, &r_border, Some(in_r));
    (0..n)
        .filter(|&v| in_r[v] && dr[v].is_finite())
        .max_by(|&a, &b| dr[a].total_cmp(&dr[b]).then(b.cmp(&a)))
}

/// The corrective click of the user with marks at the error region `region`: its deepest vertex,
/// `inside` when the region is target area the proposal missed, `outside` when the proposal took
/// it wrongly.
fn corrective_click(mesh: &Mesh, target: &[bool], region: &[usize]) -> Option<(bool, usize)> {
    let n = mesh.n_vertices();
    let flag = flags(target.len(), region);
    let (mut in_r, mut out_r) = (vec![false; n], vec![false; n]);
    for (f, t) in mesh.faces().iter().enumerate() {
        for &v in t {
            if flag[f] {
                in_r[v] = true
            } else {
                out_r[v] = true
            }
        }
    }
    let v = deepest_vertex(mesh, &in_r, &out_r)?;
    Some((target[*region.first()?], v))
}

/// Depth of a stroke's start from the target's border (inside the target).
fn start_depth(mesh: &Mesh, target: &[bool], piece: &[bool], start: usize) -> f64 {
    let n = mesh.n_vertices();
    let (mut in_t, mut in_o) = (vec![false; n], vec![false; n]);
    for (f, t) in mesh.faces().iter().enumerate() {
        for &v in t {
            if piece[f] && target[f] {
                in_t[v] = true;
            } else if piece[f] {
                in_o[v] = true;
            }
        }
    }
    let border: Vec<usize> = (0..n).filter(|&v| in_t[v] && in_o[v]).collect();
    let d = distances(mesh, &border, Some(&in_t));
    if d[start].is_finite() {
        d[start]
    } else {
        0.0
    }
}

/// One input of the simulated user.
enum Input {
    Stroke(Vec<usize>),
    /// A click: (`inside`, vertex).
    Click(bool, usize),
}

/// Whether `stroke` can join `strokes` in one cut: no vertex both a start and an end, and not
/// drawn already.
fn compatible(strokes: &[Vec<usize>], stroke: &[usize]) -> bool {
    let (p, q) = (stroke[0], stroke[stroke.len() - 1]);
    !strokes
        .iter()
        .any(|s| s == stroke || s[0] == q || s[s.len() - 1] == p)
}

/// The corrective simulated user of `docs/EVALUATION.md` against `cutter`, reproducing `human`:
/// targets are cut off one at a time, smallest first; each gets a first stroke from deep inside it
/// to about as deep inside its main neighbour, then, while the proposal's IoU with the target is
/// below `opts.target_iou` and fewer than `opts.max_strokes` strokes were drawn, one more stroke
/// in the same cut where the error is largest; the last proposal the method gave is accepted.
/// Deterministic: it depends only on the mesh, the labels and the cutter's answers.
pub fn reproduce_corrective(
    cutter: &mut dyn Cutter,
    human: &[usize],
    opts: &CorrectiveOptions,
) -> Result<CorrectiveRun> {
    play_corrective(cutter, human, opts, false)
}

/// The corrective user with side marks (docs/EVALUATION.md, "The corrective user with marks"):
/// as [`reproduce_corrective`], but after the first stroke each correction is one click at the
/// deepest vertex of the largest error region, an `inside` mark where the proposal missed target
/// area and an `outside` mark where it took too much; each click counts as one input
/// (`opts.max_strokes` caps the inputs). A click that does not raise the IoU is taken back and
/// the next region is tried.
pub fn reproduce_corrective_marks(
    cutter: &mut dyn Cutter,
    human: &[usize],
    opts: &CorrectiveOptions,
) -> Result<CorrectiveRun> {
    play_corrective(cutter, human, opts, true)
}

fn play_corrective(
    cutter: &mut dyn Cutter,
    human: &[usize],
    opts: &CorrectiveOptions,
    clicks: bool,
) -> Result<CorrectiveRun> {
    if opts.max_strokes == 0 {
        return Err(HarmsegError::InvalidParameter(
            "max_strokes must be at least 1".into(),
        ));
    }
    let mesh = cutter.mesh().clone();
    let k = check_labels(&mesh, human)?;
    let m = human.len();
    let area = face_areas(&mesh);
    let (seg_area, shared) = segment_geometry(&mesh, human, k, &area);
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| seg_area[a].total_cmp(&seg_area[b]).then(a.cmp(&b)));
    let mut remaining = vec![true; k];
    let (mut targets, mut failed, mut skipped) = (Vec::new(), 0, 0);
    for &s in order.iter().take(k.saturating_sub(1)) {
        let nb = best_neighbour(&shared, &remaining, s);
        remaining[s] = false;
        // The piece (edge-connected, of one part) that holds most of s.
        let cur = cutter.labels().to_vec();
        let n_parts = cutter.n_parts();
        let mut best: Option<(f64, Vec<usize>)> = None;
        for part in 0..n_parts {
            let in_part: Vec<bool> = cur.iter().map(|&l| l == part).collect();
            for p in face_pieces(&mesh, &in_part) {
                let a: f64 = p.iter().filter(|&&f| human[f] == s).map(|&f| area[f]).sum();
                if a > 0.0 && best.as_ref().is_none_or(|b| a > b.0) {
                    best = Some((a, p));
                }
            }
        }
        let Some((_, piece)) = best else {
            skipped += 1;
            continue;
        };
        let piece = flags(m, &piece);
        let target: Vec<bool> = (0..m).map(|f| piece[f] && human[f] == s).collect();
        let rest: Vec<bool> = (0..m).map(|f| piece[f] && human[f] != s).collect();
        let first = nb
            .and_then(|nb| {
                let n_faces: Vec<bool> = (0..m).map(|f| piece[f] && human[f] == nb).collect();
                place_stroke(&mesh, &target, &n_faces, &piece)
            })
            .or_else(|| place_stroke(&mesh, &target, &rest, &piece));
        let Some(first) = first else {
            skipped += 1;
            continue;
        };
        let mut trace = TargetTrace {
            segment: s,
            neighbour: nb,
            strokes: Vec::new(),
            clicks: Vec::new(),
            ious: Vec::new(),
            refused: Vec::new(),
            accepted: false,
        };
        let depth = 0.5 * start_depth(&mesh, &target, &piece, first[0]);
        let mut good = CutInput::default();
        let mut proposed: Option<Vec<bool>> = None;
        let mut best_iou = 0.0;
        let mut last_kept = 0;
        let mut next = Some(Input::Stroke(first));
        while let Some(input) = next.take() {
            let mut with = good.clone();
            match input {
                Input::Stroke(stroke) => {
                    trace.strokes.push(stroke.clone());
                    with.strokes.push(stroke);
                }
                Input::Click(inside, v) => {
                    trace.clicks.push((inside, v));
                    if inside { &mut with.inside } else { &mut with.outside }.push(vec![v]);
                }
            }
            match cutter.propose_input(&with) {
                Ok(labels) => {
                    let side: Vec<bool> = labels.iter().map(|&l| l == n_parts).collect();
                    let x = iou(&side, &target, &area);
                    if proposed.is_none() || x > best_iou {
                        // Better: the stroke stays in the cut.
                        trace.ious.push(x);
                        trace.refused.push(None);
                        best_iou = x;
                        good = with;
                        last_kept = trace.n_inputs();
                        proposed = Some(side);
                    } else {
                        // No better: the user undoes the stroke and tries the next error region.
                        trace.ious.push(best_iou);
                        trace.refused.push(None);
                    }
                }
                Err(e) => {
                    trace.ious.push(best_iou);
                    trace.refused.push(Some(Refusal::of(&e)));
                }
            }
            if best_iou >= opts.target_iou || trace.n_inputs() >= opts.max_strokes {
                break;
            }
            let Some(side) = proposed.clone() else { break };
            let regions = error_regions(&mesh, &target, &side, &piece, &area);
            next = if clicks {
                regions
                    .iter()
                    .filter_map(|r| corrective_click(&mesh, &target, r))
                    .find(|c| !trace.clicks.contains(c) && !good.inside.iter().chain(&good.outside).any(|m| m.contains(&c.1)))
                    .map(|(inside, v)| Input::Click(inside, v))
            } else {
                regions
                    .iter()
                    .filter_map(|r| corrective_stroke(&mesh, &target, &piece, r, depth))
                    .find(|st| compatible(&good.strokes, st) && !trace.strokes.contains(st))
                    .map(Input::Stroke)
            };
        }
        if proposed.is_some() {
            // The cutter's latest proposal is the last successful one only if the last input
            // was kept; otherwise propose the kept inputs again.
            let kept = good.strokes.len() + good.inside.len() + good.outside.len();
            if trace.ious.len() > 1 && kept < trace.n_inputs() && last_kept != trace.n_inputs() {
                cutter.propose_input(&good)?;
            }
            cutter.accept()?;
            trace.accepted = true;
        } else {
            failed += 1;
        }
        targets.push(trace);
    }
    Ok(CorrectiveRun {
        labels: cutter.labels().to_vec(),
        targets,
        failed,
        skipped,
    })
}
