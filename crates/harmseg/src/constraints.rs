//! Beyond the paper: constraints along a stroke's path near its ends (issue 10, "constraints
//! along the stroke's path near its ends"). METHOD.md 4 constrains only the two ends of each
//! stroke (`u(p) = 1`, `u(q) = 0`); with `end_fraction = f > 0` the first and the last
//! `floor(f * n)` further vertices of its path (n vertices, METHOD.md 5) are constrained too, to 1
//! and 0. The field then stays flat near the ends, so the candidates concentrate where the stroke
//! crosses the boundary. Measured in docs/EVALUATION.md.

use crate::error::{HarmsegError, Result};
use crate::field::{stroke_constraints, Constraint};
use crate::mesh::Mesh;
use crate::strokes::stroke_path;
use std::collections::BTreeMap;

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
    let ends = stroke_constraints(strokes);
    if end_fraction == 0.0 {
        return Ok(ends);
    }
    let mut value: BTreeMap<usize, Option<f64>> = BTreeMap::new();
    for st in strokes {
        let path = stroke_path(mesh, st)?;
        let n = path.len();
        let k = ((end_fraction * n as f64).floor() as usize).min(n.saturating_sub(2) / 2);
        for (i, &v) in path.iter().enumerate() {
            let x = if i <= k {
                1.0
            } else if i + k + 1 >= n {
                0.0
            } else {
                continue;
            };
            let e = value.entry(v).or_insert(Some(x));
            if *e != Some(x) {
                *e = None;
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
