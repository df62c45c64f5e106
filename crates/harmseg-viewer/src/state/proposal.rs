//! Strokes, side marks and proposals: what a stroke hands the library, the marks of the
//! proposed cut, the proposed cut with its candidates' lines (the library's level sets, as f32
//! for drawing), the accepted cuts' outline.

use super::params::CutParams;
use harmseg::{Document, Mesh, Segmentation};
use std::sync::Arc;

/// Which side a side mark puts its faces on (issue 19, `harmseg::CutInput`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The faces go to the new part (the strokes' start side).
    Inside,
    /// The faces stay in the rest of the part.
    Outside,
}

impl Side {
    pub fn name(self) -> &'static str {
        match self {
            Side::Inside => "inside",
            Side::Outside => "outside",
        }
    }
}

/// What a left-drag or click on the surface does: draw a stroke, or paint a side mark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tool {
    #[default]
    Stroke,
    /// Paint marks of this side (a click: one vertex; a drag: the vertices along it).
    Mark(Side),
}

/// The side marks of one cut: each mark a list of mesh vertex ids (the Segmenter's mesh, as
/// `harmseg::CutInput` takes them), in the order they were painted.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Marks {
    pub inside: Vec<Vec<usize>>,
    pub outside: Vec<Vec<usize>>,
}

impl Marks {
    pub fn is_empty(&self) -> bool {
        self.inside.is_empty() && self.outside.is_empty()
    }
    pub fn side(&self, side: Side) -> &Vec<Vec<usize>> {
        match side {
            Side::Inside => &self.inside,
            Side::Outside => &self.outside,
        }
    }
    pub fn side_mut(&mut self, side: Side) -> &mut Vec<Vec<usize>> {
        match side {
            Side::Inside => &mut self.inside,
            Side::Outside => &mut self.outside,
        }
    }
    /// The library's input of a cut: these strokes (vertex lists) with these marks.
    pub fn cut_input(&self, strokes: Vec<Vec<usize>>) -> harmseg::CutInput {
        harmseg::CutInput::new(strokes).with_marks(self.inside.clone(), self.outside.clone())
    }
}

/// A mark's vertices from the vertices a click or drag went through: each once, in the order
/// they were first reached.
pub fn dedup_mark(vertices: &[usize]) -> Vec<usize> {
    let mut seen = std::collections::HashSet::with_capacity(vertices.len());
    vertices.iter().copied().filter(|v| seen.insert(*v)).collect()
}

/// What one proposal is made from: the strokes and the side marks (the document's pending cut;
/// one step of undo and redo changes it).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Draft {
    pub strokes: Vec<Stroke>,
    pub marks: Marks,
}

impl Draft {
    pub fn is_empty(&self) -> bool {
        self.strokes.is_empty() && self.marks.is_empty()
    }
}

/// One stroke: the mesh vertices it went through and the surface points it was drawn at.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stroke {
    pub vertices: Vec<usize>,
    pub points: Vec<[f32; 3]>,
}

impl Stroke {
    /// At most this many vertices of a stroke go to the library ([`Stroke::for_library`]).
    pub const MAX_LIBRARY_VERTICES: usize = 256;

    /// The vertex list handed to the library: the drawn vertices in order, consecutive
    /// duplicates removed, so the library's stroke path (shortest paths between consecutive
    /// vertices) follows the drawn path. Only a very long stroke (more than
    /// [`Stroke::MAX_LIBRARY_VERTICES`] vertices) is resampled: that many vertices at even arc
    /// length along the drawn vertices (`positions`, the mesh's vertex positions), the first and
    /// last kept.
    pub fn for_library(&self, positions: &[[f64; 3]]) -> Vec<usize> {
        let mut v: Vec<usize> = Vec::with_capacity(self.vertices.len());
        for &x in &self.vertices {
            if v.last() != Some(&x) {
                v.push(x);
            }
        }
        let max = Self::MAX_LIBRARY_VERTICES;
        if v.len() <= max {
            return v;
        }
        // Arc length at each drawn vertex (an unknown vertex adds no length; the library
        // rejects it with a message).
        let pos = |i: usize| positions.get(v[i]).copied();
        let mut s = vec![0.0f64; v.len()];
        for i in 1..v.len() {
            let d = match (pos(i - 1), pos(i)) {
                (Some(a), Some(b)) => ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt(),
                _ => 0.0,
            };
            s[i] = s[i - 1] + if d.is_finite() { d } else { 0.0 };
        }
        let total = s[v.len() - 1];
        let n = v.len();
        let mut out: Vec<usize> = Vec::with_capacity(max);
        let mut j = 0;
        for k in 0..max {
            let i = if k + 1 == max {
                n - 1
            } else if total > 0.0 {
                let t = total * k as f64 / (max - 1) as f64;
                while j + 1 < n && s[j + 1] <= t {
                    j += 1;
                }
                // The nearer of the two drawn vertices around t.
                if j + 1 < n && s[j + 1] - t < t - s[j] { j + 1 } else { j }
            } else {
                k * (n - 1) / (max - 1)
            };
            if out.last() != Some(&v[i]) {
                out.push(v[i]);
            }
        }
        out
    }
}

/// A proposed cut, previewed until it is accepted or discarded.
#[derive(Debug, Clone)]
pub struct Proposal {
    pub strokes: Vec<Stroke>,
    /// The side marks it honours (mesh vertex ids; the library's `seg.inside` / `seg.outside`).
    pub marks: Marks,
    pub params: CutParams,
    /// Shared: the worker accepts it, the UI only reads it (no copy of its arrays per click).
    pub seg: Arc<Segmentation>,
    /// The label of the part the cut splits, and the label its start side gets.
    pub part: usize,
    pub new_label: usize,
    /// Line segments of each candidate isoline (one list per row of the table).
    pub candidate_segments: Vec<Vec<[[f32; 3]; 2]>>,
    /// The row of the table whose isoline makes the cut (`seg.chosen`: the score's choice until
    /// the user picks another, which the library cuts, [`Segmenter::choose_row`]).
    pub row: usize,
    /// The labels and the field as the GPU takes them (u32 per face, f32 per vertex), built on
    /// the worker so that the frame that shows the proposal only copies them.
    pub gpu_labels: Arc<Vec<u32>>,
    pub gpu_field: Arc<Vec<f32>>,
    /// Faces per label of `seg.labels` (the parts list while it is being accepted).
    pub counts: Vec<usize>,
}

impl Proposal {
    /// The labels if the proposal is accepted (the library's cut of the shown row).
    pub fn labels(&self) -> &[usize] {
        &self.seg.labels
    }

    /// Whether it was made from exactly these strokes and marks.
    pub fn is_for(&self, d: &Draft) -> bool {
        self.strokes == d.strokes && self.marks == d.marks
    }
}

/// The document the worker's Segmenter published, with what showing it needs, built on the
/// worker (or the loading thread) so that the UI thread does no pass over the mesh: the labels as
/// the GPU takes them, each part's face count, and the accepted cuts' outline (every edge between
/// faces of different labels, with the two labels, so that hiding a part filters it).
#[derive(Debug, Clone)]
pub struct DocumentView {
    pub document: Document,
    pub gpu_labels: Arc<Vec<u32>>,
    pub counts: Vec<usize>,
    pub outline: Arc<Vec<([[f32; 3]; 2], [usize; 2])>>,
}

impl DocumentView {
    /// The view of `document`, reusing what `previous` derived from the labels when they did not
    /// change (a part renamed or hidden, a refused accept): no second pass over the mesh. `shown`
    /// is the GPU labels the viewer shows meanwhile (an accepted or redone proposal's): when the
    /// document's are the same, the view shares them, and the 3D view, which keeps what it
    /// uploaded, uploads nothing when the document arrives.
    pub fn after(previous: Option<&DocumentView>, mesh: &Mesh, document: Document, shown: Option<&Arc<Vec<u32>>>) -> Self {
        match previous {
            Some(p) if p.document.labels == document.labels && p.document.n_parts == document.n_parts => DocumentView {
                document,
                gpu_labels: p.gpu_labels.clone(),
                counts: p.counts.clone(),
                outline: p.outline.clone(),
            },
            _ => {
                let mut view = DocumentView::of(mesh, document);
                if let Some(s) = shown.filter(|s| s.as_slice() == view.gpu_labels.as_slice()) {
                    view.gpu_labels = s.clone();
                }
                view
            }
        }
    }

    pub fn of(mesh: &Mesh, document: Document) -> Self {
        let labels = &document.labels;
        let outline = if labels.len() == mesh.n_faces() {
            let v = mesh.vertices();
            let p = |i: usize| v[i].map(|c| c as f32);
            mesh.label_boundary_edges(labels)
                .map(|(e, [f, g])| {
                    let [a, b] = mesh.edges()[e];
                    ([p(a), p(b)], [labels[f], labels[g]])
                })
                .collect()
        } else {
            Vec::new()
        };
        DocumentView {
            gpu_labels: Arc::new(gpu_labels(labels)),
            counts: label_counts(labels, document.n_parts),
            outline: Arc::new(outline),
            document,
        }
    }
}

/// Faces per label, for `n` labels.
pub fn label_counts(labels: &[usize], n: usize) -> Vec<usize> {
    let mut c = vec![0usize; n];
    for &l in labels {
        if l < n {
            c[l] += 1;
        }
    }
    c
}

/// The library's candidate level sets ([`Segmentation::candidate_segments`]) as f32 segments
/// for drawing (none when the segmentation carries no field).
pub(crate) fn candidate_lines(seg: &Segmentation) -> Vec<Vec<[[f32; 3]; 2]>> {
    match seg.candidate_segments() {
        Ok(rows) => rows
            .iter()
            .map(|row| row.iter().map(|s| s.map(|p| p.map(|c| c as f32))).collect())
            .collect(),
        Err(_) => vec![Vec::new(); seg.values.len()],
    }
}

/// Labels as the GPU takes them: one u32 per face.
pub fn gpu_labels(labels: &[usize]) -> Vec<u32> {
    labels.iter().map(|&l| l.min(u32::MAX as usize) as u32).collect()
}

/// Builds the proposal from the library's segmentation: the part it cut, and the candidates'
/// lines (`lines`: already known for the same field and candidates, e.g. another row's cut;
/// otherwise asked of the library).
pub(crate) fn build_proposal(
    labels: &[usize],
    n_parts: usize,
    strokes: Vec<Stroke>,
    marks: Marks,
    params: CutParams,
    seg: Segmentation,
    lines: Option<Vec<Vec<[[f32; 3]; 2]>>>,
) -> Proposal {
    // The cut part: the old label of the faces the cut relabels.
    let part = seg
        .labels
        .iter()
        .zip(labels)
        .find(|(n, o)| n != o)
        .map_or(0, |(_, &o)| o);
    let candidate_segments = lines.unwrap_or_else(|| candidate_lines(&seg));
    let gpu_labels = Arc::new(gpu_labels(&seg.labels));
    let gpu_field = Arc::new(seg.field.iter().map(|&x| x as f32).collect());
    let counts = label_counts(&seg.labels, n_parts + 1);
    Proposal {
        counts,
        gpu_labels,
        gpu_field,
        strokes,
        marks,
        params,
        row: seg.chosen,
        seg: Arc::new(seg),
        part,
        new_label: n_parts,
        candidate_segments,
    }
}
