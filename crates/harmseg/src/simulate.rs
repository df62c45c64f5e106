//! The stroke simulator: from a human segmentation, the strokes a user would draw to reproduce
//! it, one per segment to cut off. The protocol is written in `docs/EVALUATION.md`.
//!
//! Deterministic: it depends only on the mesh and the labels.

use crate::dijkstra::distances;
use crate::error::{HarmsegError, Result};
use crate::export::check_labels;
use crate::mesh::{face_areas, norm, sub, Mesh, NO_FACE};

/// One simulated stroke: cut `segment` off, drawn from inside it to inside `neighbour`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedStroke {
    pub segment: usize,
    pub neighbour: usize,
    /// `[start, end]`: start inside `segment`, end inside `neighbour`.
    pub stroke: Vec<usize>,
}

/// Areas of the segments and the shared boundary length between each pair.
fn segment_geometry(mesh: &Mesh, labels: &[usize], k: usize, face_area: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let vx = mesh.vertices();
    let mut area = vec![0.0; k];
    for (f, &a) in face_area.iter().enumerate() {
        area[labels[f]] += a;
    }
    let mut shared = vec![vec![0.0f64; k]; k];
    for (e, ef) in mesh.edge_faces().iter().enumerate() {
        if ef[1] == NO_FACE {
            continue;
        }
        let (a, b) = (labels[ef[0]], labels[ef[1]]);
        if a != b {
            let [p, q] = mesh.edges()[e];
            let len = norm(sub(vx[p], vx[q]));
            shared[a][b] += len;
            shared[b][a] += len;
        }
    }
    (area, shared)
}

/// One stroke from inside the faces `s_faces` to inside the faces `n_faces`, both within the faces
/// `part` (flags per face). Start: the vertex of `s` deepest from its border (ties: lower id); a
/// segment too thin to have a vertex off its border starts at its deepest border vertex. End: in
/// `n`, at least as deep from the shared border as the start is from its own (or as deep as `n`
/// allows), and of those the nearest to the start along mesh edges inside `part`.
fn place_stroke(mesh: &Mesh, s_faces: &[bool], n_faces: &[bool], part: &[bool]) -> Option<Vec<usize>> {
    let n = mesh.n_vertices();
    let mut in_s = vec![false; n];
    let mut in_other_than_s = vec![false; n];
    let mut in_n = vec![false; n];
    let mut in_other_than_n = vec![false; n];
    let mut in_part = vec![false; n];
    for (f, t) in mesh.faces().iter().enumerate() {
        for &v in t {
            if s_faces[f] { in_s[v] = true } else { in_other_than_s[v] = true }
            if n_faces[f] { in_n[v] = true } else { in_other_than_n[v] = true }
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
        let max_depth = interior_n.iter().map(|&v| dn[v]).filter(|d| d.is_finite()).fold(0.0, f64::max);
        let want = depth.min(max_depth);
        interior_n.into_iter().filter(|&v| dn[v].is_finite() && dn[v] >= want).collect()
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
        let Some(nb) = best_neighbour(&shared, &remaining, s) else { continue };
        remaining[s] = false;
        let s_faces: Vec<bool> = labels.iter().map(|&l| l == s).collect();
        let n_faces: Vec<bool> = labels.iter().map(|&l| l == nb).collect();
        if let Some(stroke) = place_stroke(mesh, &s_faces, &n_faces, &vec![true; labels.len()]) {
            out.push(SimulatedStroke { segment: s, neighbour: nb, stroke });
        }
    }
    if k > 1 && out.is_empty() {
        return Err(HarmsegError::Failed("no stroke could be placed for this segmentation".into()));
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

/// Plays the simulated user of `docs/EVALUATION.md` against `segmenter`: segments are cut off
/// one at a time, smallest first, each stroke placed inside the current part that holds most of
/// the segment, so it always lies in one part.
pub fn reproduce(segmenter: &mut crate::Segmenter, human: &[usize]) -> Result<Reproduction> {
    let mesh = segmenter.mesh().clone();
    let k = check_labels(&mesh, human)?;
    let face_area = face_areas(&mesh);
    let (area, shared) = segment_geometry(&mesh, human, k, &face_area);
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| area[a].total_cmp(&area[b]).then(a.cmp(&b)));
    let mut remaining = vec![true; k];
    let (mut strokes, mut failed, mut skipped) = (Vec::new(), 0, 0);
    for &s in order.iter().take(k.saturating_sub(1)) {
        let Some(nb) = best_neighbour(&shared, &remaining, s) else {
            skipped += 1;
            continue;
        };
        remaining[s] = false;
        // The current part holding most of s.
        let cur = segmenter.labels();
        let mut by_part = vec![0.0; segmenter.n_parts()];
        for f in 0..human.len() {
            if human[f] == s {
                by_part[cur[f]] += face_area[f];
            }
        }
        let part = (0..by_part.len()).max_by(|&a, &b| by_part[a].total_cmp(&by_part[b]).then(b.cmp(&a))).unwrap_or(0);
        let s_faces: Vec<bool> = (0..human.len()).map(|f| human[f] == s && cur[f] == part).collect();
        let n_faces: Vec<bool> = (0..human.len()).map(|f| human[f] == nb && cur[f] == part).collect();
        let part_faces: Vec<bool> = cur.iter().map(|&l| l == part).collect();
        let Some(stroke) = place_stroke(&mesh, &s_faces, &n_faces, &part_faces) else {
            skipped += 1;
            continue;
        };
        if segmenter.add_stroke(&stroke).is_err() {
            failed += 1;
        }
        strokes.push(SimulatedStroke { segment: s, neighbour: nb, stroke });
    }
    Ok(Reproduction { labels: segmenter.labels().to_vec(), strokes, failed, skipped })
}
