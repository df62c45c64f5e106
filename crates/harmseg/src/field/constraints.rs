//! Beyond the paper: constraints along a stroke's path near its ends (issue 10, "constraints
//! along the stroke's path near its ends"). METHOD.md 4 constrains only the two ends of each
//! stroke (`u(p) = 1`, `u(q) = 0`); with `end_fraction = f > 0` the first and the last
//! `floor(f * n)` further vertices of its path (n vertices, METHOD.md 5) are constrained too, to 1
//! and 0. The field then stays flat near the ends, so the candidates concentrate where the stroke
//! crosses the boundary. Measured in docs/EVALUATION.md.
//!
//! At most [`MAX_PER_END`] path vertices are constrained at each end, spread evenly over those
//! `floor(f * n)` (always the farthest one): on a fine mesh a stroke's path has many vertices, and
//! every constrained vertex is one column of the Segmenter's low-rank update (`field.rs`), which
//! refactors instead past 16 columns. With the cap, a stroke costs at most 8 columns on any mesh.
//! The cap was 6 until issue 18: 3 gives the same quality on the PSB dev set (docs/EVALUATION.md,
//! "Fewer constrained path vertices") and a later stroke 13% faster at 885k vertices.

use crate::error::{HarmsegError, Result};
use crate::mesh::Mesh;
use super::strokes::stroke_path;
use std::collections::BTreeMap;

/// The most path vertices constrained at each end of a stroke (besides the end itself).
pub const MAX_PER_END: usize = 3;

/// Which of the `k` path vertices after an end are constrained: all when `k <= MAX_PER_END`,
/// else `MAX_PER_END` of them evenly spread, the farthest (`k`) included. Positions `1..=k`.
fn kept_positions(k: usize) -> Vec<usize> {
    if k <= MAX_PER_END {
        (1..=k).collect()
    } else {
        (1..=MAX_PER_END).map(|i| (i * k).div_ceil(MAX_PER_END)).collect()
    }
}

/// Checks an `end_fraction`: in [0, 0.5).
pub fn validate_end_fraction(f: f64) -> Result<()> {
    if !(0.0..0.5).contains(&f) {
        return Err(HarmsegError::InvalidParameter(format!(
            "end_fraction must lie in [0, 0.5), got {f}"
        )));
    }
    Ok(())
}

/// The constraints of `strokes` with `end_fraction` (0: METHOD.md 4 exactly). A vertex asked for
/// both values (two strokes' paths crossing near their ends) keeps neither, unless it is a stroke
/// end itself.
pub fn path_constraints(
    mesh: &Mesh,
    strokes: &[Vec<usize>],
    end_fraction: f64,
) -> Result<Vec<Constraint>> {
    validate_end_fraction(end_fraction)?;
    if end_fraction == 0.0 {
        return Ok(stroke_constraints(strokes));
    }
    let paths = strokes.iter().map(|st| stroke_path(mesh, st)).collect::<Result<Vec<_>>>()?;
    constraints_of_paths(strokes, &paths, end_fraction)
}

/// [`path_constraints`] with the strokes' paths ([`stroke_path`]) already found.
pub(crate) fn constraints_of_paths(strokes: &[Vec<usize>], paths: &[Vec<usize>], end_fraction: f64) -> Result<Vec<Constraint>> {
    validate_end_fraction(end_fraction)?;
    let ends = stroke_constraints(strokes);
    if end_fraction == 0.0 {
        return Ok(ends);
    }
    let mut value: BTreeMap<usize, Option<f64>> = BTreeMap::new();
    for path in paths {
        let n = path.len();
        let k = ((end_fraction * n as f64).floor() as usize).min(n.saturating_sub(2) / 2);
        // Path positions 1..=k from the start (u = 1) and from the end (u = 0).
        for i in kept_positions(k) {
            for (pos, x) in [(i, 1.0), (n - 1 - i, 0.0)] {
                let e = value.entry(path[pos]).or_insert(Some(x));
                if *e != Some(x) {
                    *e = None;
                }
            }
        }
    }
    for &(v, x) in &ends {
        value.insert(v, Some(x));
    }
    Ok(value
        .into_iter()
        .filter_map(|(v, x)| x.map(|x| (v, x)))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kept_positions_are_capped_and_reach_the_farthest() {
        assert_eq!(kept_positions(0), Vec::<usize>::new());
        assert_eq!(kept_positions(2), vec![1, 2]);
        assert_eq!(kept_positions(3), vec![1, 2, 3]);
        assert_eq!(kept_positions(4), vec![2, 3, 4]);
        assert_eq!(kept_positions(9), vec![3, 6, 9]);
        let p = kept_positions(60);
        assert_eq!(p.len(), MAX_PER_END);
        assert_eq!(*p.last().unwrap(), 60);
        assert!(p.windows(2).all(|w| w[0] < w[1]));
    }
}

/// A constraint `u(vertex) = value`.
pub type Constraint = (usize, f64);

/// The constraints of a list of strokes: `(p, 1)` and `(q, 0)` for each (METHOD.md 4).
pub fn stroke_constraints(strokes: &[Vec<usize>]) -> Vec<Constraint> {
    strokes
        .iter()
        .filter(|s| s.len() >= 2)
        .flat_map(|s| [(s[0], 1.0), (s[s.len() - 1], 0.0)])
        .collect()
}

/// The constraints checked (vertex in range, finite value, not both 0 and 1) and without
/// repeats, with how often each was given: a vertex that starts two strokes is penalized twice in
/// the least-squares energy (METHOD.md 4), fixed once in the Dirichlet one. Shared by every
/// solver of the field (`FieldSolver`, `onering`).
pub(crate) fn check_constraints(constraints: &[Constraint], n: usize) -> Result<(Vec<Constraint>, Vec<f64>)> {
    if constraints.is_empty() {
        return Err(HarmsegError::InvalidStroke("the field needs at least one stroke".into()));
    }
    let mut out: Vec<Constraint> = Vec::with_capacity(constraints.len());
    let mut mult: Vec<f64> = Vec::with_capacity(constraints.len());
    for &(v, x) in constraints {
        if v >= n {
            return Err(HarmsegError::InvalidStroke(format!(
                "vertex {v} is out of range (the mesh has {n} vertices)"
            )));
        }
        if !x.is_finite() {
            return Err(HarmsegError::InvalidStroke(format!("vertex {v} is constrained to {x}")));
        }
        match out.iter().position(|c| c.0 == v) {
            Some(i) if out[i].1 != x => {
                return Err(HarmsegError::InvalidStroke(format!(
                    "vertex {v} is both a stroke start (u = 1) and a stroke end (u = 0)"
                )))
            }
            Some(i) => mult[i] += 1.0,
            None => {
                out.push((v, x));
                mult.push(1.0);
            }
        }
    }
    Ok((out, mult))
}

