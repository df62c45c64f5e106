//! Side marks (beyond the paper, issue 19): the input of one cut, its strokes and the user's
//! "this side" marks, and their checks.
//!
//! A mark is a list of one or more vertex ids: a click is one id, a painted stroke is a path.
//! The faces around an `inside` mark's vertices go to the new part (the strokes' start side),
//! those around an `outside` mark's vertices stay in the rest; every proposal honours them
//! ([`crate::cut::snap`] is the cut that does).

use crate::error::{HarmsegError, Result};
use crate::mesh::Mesh;

/// What one cut is made from: cross-boundary strokes (METHOD.md 4) and side marks.
///
/// `Segmenter::propose` takes anything that converts into it, so a plain list of strokes still
/// works: `seg.propose(&[vec![a, b]])`.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CutInput {
    /// Each stroke: vertex ids from its start (inside the new part) to its end (outside).
    pub strokes: Vec<Vec<usize>>,
    /// Marks whose faces go to the new part.
    #[serde(default)]
    pub inside: Vec<Vec<usize>>,
    /// Marks whose faces stay in the rest of the part.
    #[serde(default)]
    pub outside: Vec<Vec<usize>>,
}

impl CutInput {
    /// Strokes with no marks.
    pub fn new(strokes: Vec<Vec<usize>>) -> Self {
        CutInput { strokes, inside: Vec::new(), outside: Vec::new() }
    }
    /// The same strokes with these marks.
    pub fn with_marks(mut self, inside: Vec<Vec<usize>>, outside: Vec<Vec<usize>>) -> Self {
        self.inside = inside;
        self.outside = outside;
        self
    }
    /// Whether any side mark is given.
    pub fn has_marks(&self) -> bool {
        !self.inside.is_empty() || !self.outside.is_empty()
    }
}

/// `marks` with every vertex id mapped by `f`; `f`'s error is the rest of a message that starts
/// with the mark's name, and becomes an [`HarmsegError::InvalidMark`].
pub(crate) fn map_marks(
    marks: &[Vec<usize>],
    inside: bool,
    f: impl Fn(usize) -> std::result::Result<usize, String>,
) -> Result<Vec<Vec<usize>>> {
    marks
        .iter()
        .enumerate()
        .map(|(k, mk)| {
            mk.iter()
                .map(|&v| f(v).map_err(|tail| HarmsegError::InvalidMark(format!("{}{tail}", mark_name(inside, k)))))
                .collect()
        })
        .collect()
}

impl CutInput {
    /// This input in `mesh`'s vertex ids, from the ids of the file it was read from (what the
    /// CLI, Python and sessions give): the strokes by [`Mesh::strokes_from_file`], each mark's ids
    /// the same way, with errors that name the mark.
    pub fn from_file(&self, mesh: &Mesh) -> Result<CutInput> {
        let marks = |inside: bool, marks: &[Vec<usize>]| {
            map_marks(marks, inside, |v| {
                mesh.vertex_from_file(v).map_err(|e| {
                    let msg = e.to_string();
                    format!(": {}", msg.strip_prefix("invalid stroke: ").unwrap_or(&msg))
                })
            })
        };
        Ok(CutInput {
            strokes: mesh.strokes_from_file(&self.strokes)?,
            inside: marks(true, &self.inside)?,
            outside: marks(false, &self.outside)?,
        })
    }
}

impl From<Vec<Vec<usize>>> for CutInput {
    fn from(strokes: Vec<Vec<usize>>) -> Self {
        CutInput::new(strokes)
    }
}
impl From<&Vec<Vec<usize>>> for CutInput {
    fn from(strokes: &Vec<Vec<usize>>) -> Self {
        CutInput::new(strokes.clone())
    }
}
impl From<&[Vec<usize>]> for CutInput {
    fn from(strokes: &[Vec<usize>]) -> Self {
        CutInput::new(strokes.to_vec())
    }
}
impl<const N: usize> From<&[Vec<usize>; N]> for CutInput {
    fn from(strokes: &[Vec<usize>; N]) -> Self {
        CutInput::new(strokes.to_vec())
    }
}
impl From<&CutInput> for CutInput {
    fn from(input: &CutInput) -> Self {
        input.clone()
    }
}

/// `inside mark 2` / `outside mark 0`: how errors name a mark.
pub(crate) fn mark_name(inside: bool, k: usize) -> String {
    format!("{} mark {k}", if inside { "inside" } else { "outside" })
}

/// Checks the marks of `input` on `mesh`: each mark has at least one vertex, every id is in
/// range, no vertex is marked both inside and outside, no inside mark is on a stroke's end and no
/// outside mark on a stroke's start. Errors name the mark ([`HarmsegError::InvalidMark`]).
pub fn validate_marks(mesh: &Mesh, input: &CutInput) -> Result<()> {
    let n = mesh.n_vertices();
    let bad = |m: String| Err(HarmsegError::InvalidMark(m));
    let mut side: Vec<Option<(bool, usize)>> = Vec::new();
    let mut seen = |v: usize, inside: bool, k: usize| -> Result<()> {
        if side.is_empty() {
            side = vec![None; n];
        }
        match side[v] {
            Some((other, j)) if other != inside => {
                let (a, b) = if inside { (mark_name(false, j), mark_name(true, k)) } else { (mark_name(true, j), mark_name(false, k)) };
                bad(format!("vertex {v} is in both {a} and {b}: a vertex is marked inside or outside, not both"))
            }
            _ => {
                side[v] = Some((inside, k));
                Ok(())
            }
        }
    };
    for (inside, marks) in [(true, &input.inside), (false, &input.outside)] {
        for (k, mark) in marks.iter().enumerate() {
            if mark.is_empty() {
                return bad(format!("{} has no vertex id; a mark needs at least one", mark_name(inside, k)));
            }
            for &v in mark {
                if v >= n {
                    return bad(format!(
                        "{} has vertex {v}, out of range (the mesh has {n} vertices)",
                        mark_name(inside, k)
                    ));
                }
                seen(v, inside, k)?;
            }
        }
    }
    for (s, st) in input.strokes.iter().enumerate() {
        let (Some(&p), Some(&q)) = (st.first(), st.last()) else { continue };
        for (k, mark) in input.inside.iter().enumerate() {
            if mark.contains(&q) {
                return bad(format!(
                    "{} has vertex {q}, the end of stroke {s}: a stroke's end stays outside the new part",
                    mark_name(true, k)
                ));
            }
        }
        for (k, mark) in input.outside.iter().enumerate() {
            if mark.contains(&p) {
                return bad(format!(
                    "{} has vertex {p}, the start of stroke {s}: a stroke's start goes to the new part",
                    mark_name(false, k)
                ));
            }
        }
    }
    Ok(())
}
