//! Evaluation metrics of a segmentation against a human one, exactly as `METHOD.md` section 9
//! defines them (after the Princeton Segmentation Benchmark's own `segEval`): Cut Discrepancy,
//! Hamming distance (with its two directional parts Rm and Rf), Rand index (reported as
//! `1 - RI`) and the global / local consistency errors, by face counts and by areas.
//!
//! A segmentation is one label per face, **0-based and contiguous**: with `k` segments it uses
//! every label `0..k-1`. The benchmark's tools depend on this (`.seg` files are written that way),
//! so every function here checks it and returns [`HarmsegError::InvalidParameter`] otherwise;
//! nothing is relabelled silently.
//!
//! Roles follow METHOD.md 9: `S1` is the segmentation being tested, `S2` the human one. Only
//! the Hamming parts depend on the order (`hamming(a, b)` has Rm and Rf swapped relative to
//! `hamming(b, a)`); every other metric is symmetric.
//!
//! ```
//! use harmseg::{eval::metrics, mesh::shapes};
//! let mesh = shapes::grid_plane(3, 1, 3.0, 1.0); // 6 faces of equal area
//! let s = metrics::evaluate(&mesh, &[0, 0, 1, 1, 2, 2], &[0, 1, 3, 2, 2, 2])?;
//! assert!((s.hd - 0.25).abs() < 1e-15);
//! # Ok::<(), harmseg::HarmsegError>(())
//! ```

use crate::error::{HarmsegError, Result};
use crate::mesh::{distances, dot, face_areas, norm, sub, Mesh};

/// Every score of one test segmentation against one human segmentation (METHOD.md 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scores {
    /// Cut Discrepancy; `None` when either segmentation has no cut (a single segment).
    pub cd: Option<f64>,
    /// Hamming distance by area, `(rm + rf) / 2`.
    pub hd: f64,
    /// Missing rate: `sum_j (area(S2_j) - max_i area(S2_j & S1_i)) / total area`, S2 = human.
    pub rm: f64,
    /// False-alarm rate: Rm with the roles of the two segmentations swapped.
    pub rf: f64,
    /// `1 - RI`, Rand index over unordered face pairs (not area weighted).
    pub rand_index_error: f64,
    /// Global consistency error, set sizes in face counts.
    pub gce: f64,
    /// Local consistency error, set sizes in face counts.
    pub lce: f64,
    /// Global consistency error, set sizes in areas (the benchmark's published GCE).
    pub gce_area: f64,
    /// Local consistency error, set sizes in areas (the benchmark's published LCE).
    pub lce_area: f64,
}

/// Checks one label vector: its length (when `n` is given) and that it is 0-based contiguous.
/// Returns its number of segments `k`.
fn check_labels(what: &str, l: &[usize], n: Option<usize>) -> Result<usize> {
    let bad = |m: String| Err(HarmsegError::InvalidParameter(m));
    if let Some(n) = n {
        if l.len() != n {
            return bad(format!("{what} has {} labels but the mesh has {n} faces (one label per face is needed)", l.len()));
        }
    }
    if l.is_empty() {
        return bad(format!("{what} is empty (one label per face is needed)"));
    }
    contiguous_labels(what, l, "the benchmark's evaluation tools require labels 0..k-1 with every label used")
}

/// That `l` uses every label `0..k-1` (`why` ends the message); returns `k` (0 for no labels). A
/// label at or above the count is refused before anything is allocated for it.
pub(crate) fn contiguous_labels(what: &str, l: &[usize], why: &str) -> Result<usize> {
    let bad = |m: String| Err(HarmsegError::InvalidParameter(m));
    let Some(&max) = l.iter().max() else { return Ok(0) };
    if max >= l.len() {
        return bad(format!(
            "{what} is not contiguous: it uses label {max} but has only {} faces, so some label below {max} is unused ({why})",
            l.len()
        ));
    }
    let mut used = vec![false; max + 1];
    for &x in l {
        used[x] = true;
    }
    if let Some(gap) = used.iter().position(|u| !u) {
        return bad(format!("{what} is not contiguous: label {gap} is unused but label {max} is used ({why})"));
    }
    Ok(max + 1)
}

/// Checks a pair of label vectors on the same faces; returns their segment counts.
fn check_pair(a: &[usize], b: &[usize], n: Option<usize>, names: [&str; 2]) -> Result<(usize, usize)> {
    if n.is_none() && a.len() != b.len() {
        return Err(HarmsegError::InvalidParameter(format!(
            "the two segmentations label different numbers of faces ({} and {})",
            a.len(),
            b.len()
        )));
    }
    Ok((check_labels(names[0], a, n)?, check_labels(names[1], b, n)?))
}

/// Checks per-face areas: one per face, finite and positive.
fn check_areas(areas: &[f64], n: usize) -> Result<()> {
    if areas.len() != n {
        return Err(HarmsegError::InvalidParameter(format!(
            "areas has {} values but the segmentations label {n} faces",
            areas.len()
        )));
    }
    if let Some((f, &x)) = areas.iter().enumerate().find(|(_, &x)| !(x.is_finite() && x > 0.0)) {
        return Err(HarmsegError::InvalidParameter(format!(
            "areas must be finite and positive, but face {f} has area {x}"
        )));
    }
    Ok(())
}

/// Compensated (Neumaier) sum, so that area sums over large meshes keep full precision.
#[derive(Clone, Copy, Default)]
struct Sum {
    s: f64,
    c: f64,
}
impl Sum {
    #[inline]
    fn add(&mut self, x: f64) {
        let t = self.s + x;
        if self.s.abs() >= x.abs() {
            self.c += (self.s - t) + x;
        } else {
            self.c += (x - t) + self.s;
        }
        self.s = t;
    }
    #[inline]
    fn get(self) -> f64 {
        // An infinite term (an unreachable cut vertex) leaves the correction NaN: the sum is s.
        if self.s.is_finite() {
            self.s + self.c
        } else {
            self.s
        }
    }
}

/// The contingency table of two contiguous labelings: the non-empty intersections ("cells")
/// `S1_i & S2_j`, numbered in increasing `(i, j)`.
struct Table {
    ka: usize,
    kb: usize,
    /// Cell of each face.
    cell_of: Vec<usize>,
    /// `i` and `j` of each cell.
    cell_a: Vec<usize>,
    cell_b: Vec<usize>,
}

impl Table {
    fn new(a: &[usize], b: &[usize], ka: usize, kb: usize) -> Self {
        let mut order: Vec<usize> = (0..a.len()).collect();
        order.sort_unstable_by_key(|&f| (a[f], b[f]));
        let mut cell_of = vec![0usize; a.len()];
        let (mut cell_a, mut cell_b) = (Vec::new(), Vec::new());
        for &f in &order {
            if cell_a.last() != Some(&a[f]) || cell_b.last() != Some(&b[f]) {
                cell_a.push(a[f]);
                cell_b.push(b[f]);
            }
            cell_of[f] = cell_a.len() - 1;
        }
        Table { ka, kb, cell_of, cell_a, cell_b }
    }
    fn n_cells(&self) -> usize {
        self.cell_a.len()
    }
    /// Face counts of the segments of `a`, of `b`, and of the cells.
    fn counts(&self, a: &[usize], b: &[usize]) -> (Vec<u64>, Vec<u64>, Vec<u64>) {
        let (mut na, mut nb, mut nc) = (vec![0u64; self.ka], vec![0u64; self.kb], vec![0u64; self.n_cells()]);
        for f in 0..a.len() {
            na[a[f]] += 1;
            nb[b[f]] += 1;
            nc[self.cell_of[f]] += 1;
        }
        (na, nb, nc)
    }
    /// Areas of the segments of `a`, of `b`, and of the cells (summed in face order).
    fn areas(&self, a: &[usize], b: &[usize], w: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut sa, mut sb, mut sc) =
            (vec![Sum::default(); self.ka], vec![Sum::default(); self.kb], vec![Sum::default(); self.n_cells()]);
        for f in 0..a.len() {
            sa[a[f]].add(w[f]);
            sb[b[f]].add(w[f]);
            sc[self.cell_of[f]].add(w[f]);
        }
        let g = |v: Vec<Sum>| v.into_iter().map(Sum::get).collect::<Vec<f64>>();
        (g(sa), g(sb), g(sc))
    }
}

/// `avgRadius` of METHOD.md 9: the area-weighted mean distance from the face centroids to the
/// area-weighted centroid of the surface.
fn average_radius(mesh: &Mesh, areas: &[f64]) -> f64 {
    let v = mesh.vertices();
    let centroids: Vec<[f64; 3]> = mesh
        .faces()
        .iter()
        .map(|t| {
            let (p, q, r) = (v[t[0]], v[t[1]], v[t[2]]);
            [(p[0] + q[0] + r[0]) / 3.0, (p[1] + q[1] + r[1]) / 3.0, (p[2] + q[2] + r[2]) / 3.0]
        })
        .collect();
    let mut total = Sum::default();
    let mut c = [Sum::default(); 3];
    for (g, &w) in centroids.iter().zip(areas) {
        total.add(w);
        for k in 0..3 {
            c[k].add(w * g[k]);
        }
    }
    let total = total.get();
    let c = [c[0].get() / total, c[1].get() / total, c[2].get() / total];
    let mut r = Sum::default();
    for (g, &w) in centroids.iter().zip(areas) {
        r.add(w * norm(sub(*g, c)));
    }
    r.get() / total
}

/// Cut vertices of a labeling: both ends of every interior edge whose two faces have different
/// labels (boundary edges are never cut). Returns a per-vertex mask.
fn cut_vertices(mesh: &Mesh, l: &[usize]) -> Vec<bool> {
    let mut cut = vec![false; mesh.n_vertices()];
    for (e, _) in mesh.label_boundary_edges(l) {
        let [p, q] = mesh.edges()[e];
        cut[p] = true;
        cut[q] = true;
    }
    cut
}

fn cd_checked(mesh: &Mesh, a: &[usize], b: &[usize], areas: &[f64]) -> Option<f64> {
    let (ca, cb) = (cut_vertices(mesh, a), cut_vertices(mesh, b));
    let (na, nb) = (ca.iter().filter(|&&c| c).count(), cb.iter().filter(|&&c| c).count());
    if na == 0 || nb == 0 {
        return None;
    }
    let sources = |c: &[bool]| -> Vec<usize> { (0..c.len()).filter(|&x| c[x]).collect() };
    let (da, db) = (distances(mesh, &sources(&ca), None), distances(mesh, &sources(&cb), None));
    let mut s = Sum::default();
    for x in 0..mesh.n_vertices() {
        if ca[x] {
            s.add(db[x]);
        }
    }
    for x in 0..mesh.n_vertices() {
        if cb[x] {
            s.add(da[x]);
        }
    }
    Some(s.get() / (na + nb) as f64 / average_radius(mesh, areas))
}

/// Cut Discrepancy (METHOD.md 9) of two segmentations of `mesh`:
/// `CD = (sum_{v in C1} d(v, C2) + sum_{v in C2} d(v, C1)) / (|C1| + |C2|) / avgRadius`.
///
/// `C` is the set of cut vertices (both ends of every edge whose two faces have different labels),
/// `d` the shortest path along mesh edges with Euclidean edge lengths (multi-source Dijkstra from
/// the other set), `avgRadius` the area-weighted mean distance from the face centroids to the
/// area-weighted centroid of the surface. The mean is pooled over both cut sets, as METHOD.md (and
/// `segEval`) define it, not the mean of the two directed means. Symmetric in `a` and `b`.
///
/// Returns `Ok(None)` when either segmentation has no cut (one segment): CD is undefined there and
/// the benchmark skips it. On a mesh with several components, a cut vertex on a component where
/// the other segmentation has no cut is infinitely far from it, and CD is `f64::INFINITY`.
///
/// # Errors
/// [`HarmsegError::InvalidParameter`] when a label vector's length is not the face count or its
/// labels are not contiguous `0..k-1`.
pub fn cut_discrepancy(mesh: &Mesh, a: &[usize], b: &[usize]) -> Result<Option<f64>> {
    check_pair(a, b, Some(mesh.n_faces()), ["a", "b"])?;
    Ok(cd_checked(mesh, a, b, &face_areas(mesh)))
}

/// `(Rm, Rf)` of checked labelings.
fn hamming_checked(t: &Table, test: &[usize], human: &[usize], areas: &[f64]) -> (f64, f64) {
    let (area_test, area_human, area_cell) = t.areas(test, human, areas);
    let mut best_test = vec![0.0f64; t.ka];
    let mut best_human = vec![0.0f64; t.kb];
    for (c, &ac) in area_cell.iter().enumerate() {
        let (i, j) = (t.cell_a[c], t.cell_b[c]);
        best_test[i] = best_test[i].max(ac);
        best_human[j] = best_human[j].max(ac);
    }
    let mut total = Sum::default();
    for &w in areas {
        total.add(w);
    }
    let total = total.get();
    let directed = |area: &[f64], best: &[f64]| {
        let mut s = Sum::default();
        for (x, m) in area.iter().zip(best) {
            s.add(x - m);
        }
        s.get() / total
    };
    (directed(&area_human, &best_human), directed(&area_test, &best_test))
}

/// Hamming distance by area (METHOD.md 9): returns `(HD, Rm, Rf)` with
/// `Rm = sum_j (area(S2_j) - max_i area(S2_j & S1_i)) / total area` over the segments `S2_j` of
/// `human`, `Rf` the same with the roles swapped (over the segments `S1_i` of `test`), and
/// `HD = (Rm + Rf) / 2`. Swapping the arguments swaps Rm and Rf.
///
/// # Errors
/// [`HarmsegError::InvalidParameter`] when a label vector's length is not the face count or its
/// labels are not contiguous `0..k-1`.
pub fn hamming(mesh: &Mesh, test: &[usize], human: &[usize]) -> Result<(f64, f64, f64)> {
    let (ka, kb) = check_pair(test, human, Some(mesh.n_faces()), ["test", "human"])?;
    let t = Table::new(test, human, ka, kb);
    let (rm, rf) = hamming_checked(&t, test, human, &face_areas(mesh));
    Ok(((rm + rf) / 2.0, rm, rf))
}

fn pairs(n: u64) -> u128 {
    let n = n as u128;
    n * n.saturating_sub(1) / 2
}

fn rand_checked(t: &Table, a: &[usize], b: &[usize]) -> Result<f64> {
    let n = a.len() as u64;
    if n < 2 {
        return Err(HarmsegError::InvalidParameter(format!(
            "the Rand index needs at least 2 faces (face pairs), got {n}"
        )));
    }
    let (na, nb, nc) = t.counts(a, b);
    let same_a: u128 = na.iter().map(|&x| pairs(x)).sum();
    let same_b: u128 = nb.iter().map(|&x| pairs(x)).sum();
    let same_both: u128 = nc.iter().map(|&x| pairs(x)).sum();
    // Pairs together in exactly one of the two segmentations.
    let disagree = same_a + same_b - 2 * same_both;
    Ok(disagree as f64 / pairs(n) as f64)
}

/// Rand index reported as `1 - RI` (METHOD.md 9): the fraction of unordered face pairs that one
/// segmentation puts in the same segment and the other does not (face counts, not areas),
/// computed exactly in integers from the contingency table. Symmetric.
///
/// # Errors
/// [`HarmsegError::InvalidParameter`] when the lengths differ, there are fewer than 2 faces, or
/// the labels are not contiguous `0..k-1`.
pub fn rand_index_error(a: &[usize], b: &[usize]) -> Result<f64> {
    let (ka, kb) = check_pair(a, b, None, ["a", "b"])?;
    rand_checked(&Table::new(a, b, ka, kb), a, b)
}

/// `(GCE, LCE)` of checked labelings; sizes by counts when `areas` is `None`.
fn consistency_checked(t: &Table, a: &[usize], b: &[usize], areas: Option<&[f64]>) -> (f64, f64) {
    let (na, nb, nc) = t.counts(a, b);
    let (sa, sb, sc): (Vec<f64>, Vec<f64>, Vec<f64>) = match areas {
        Some(w) => t.areas(a, b, w),
        None => {
            let f = |v: &[u64]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
            (f(&na), f(&nb), f(&nc))
        }
    };
    // E12 and E21 are constant over the faces of one cell: sum them cell by cell, weighted by the
    // cell's face count (the average stays per face).
    let (mut e12, mut e21, mut emin) = (Sum::default(), Sum::default(), Sum::default());
    for c in 0..t.n_cells() {
        let (i, j) = (t.cell_a[c], t.cell_b[c]);
        let x12 = (sa[i] - sc[c]) / sa[i];
        let x21 = (sb[j] - sc[c]) / sb[j];
        let m = nc[c] as f64;
        e12.add(m * x12);
        e21.add(m * x21);
        emin.add(m * x12.min(x21));
    }
    let n = a.len() as f64;
    (e12.get().min(e21.get()) / n, emin.get() / n)
}

/// Global and local consistency errors (METHOD.md 9): returns `(GCE, LCE)` with
/// `E12(f) = |R1(f) \ R2(f)| / |R1(f)|`, `R(f)` the segment holding face `f`,
/// `GCE = min(sum_f E12, sum_f E21) / m` and `LCE = sum_f min(E12, E21) / m`.
///
/// With `areas = None` the set sizes are face counts; with `Some(areas)` (one finite, positive
/// value per face) they are areas, as the benchmark's published GCE/LCE: the average stays per
/// face either way. Symmetric in `a` and `b`.
///
/// # Errors
/// [`HarmsegError::InvalidParameter`] when the lengths differ, the labels are not contiguous
/// `0..k-1`, or an area is missing, not finite or not positive.
pub fn consistency_error(a: &[usize], b: &[usize], areas: Option<&[f64]>) -> Result<(f64, f64)> {
    let (ka, kb) = check_pair(a, b, None, ["a", "b"])?;
    if let Some(w) = areas {
        check_areas(w, a.len())?;
    }
    Ok(consistency_checked(&Table::new(a, b, ka, kb), a, b, areas))
}

/// Every METHOD.md 9 score of `test` against `human` on `mesh` (areas from the mesh's faces).
///
/// # Errors
/// [`HarmsegError::InvalidParameter`] when a label vector's length is not the face count or its
/// labels are not contiguous `0..k-1`, or the mesh has a single face (no face pairs).
pub fn evaluate(mesh: &Mesh, test: &[usize], human: &[usize]) -> Result<Scores> {
    let (ka, kb) = check_pair(test, human, Some(mesh.n_faces()), ["test", "human"])?;
    let areas = face_areas(mesh);
    let t = Table::new(test, human, ka, kb);
    let rand_index_error = rand_checked(&t, test, human)?;
    let (rm, rf) = hamming_checked(&t, test, human, &areas);
    let (gce, lce) = consistency_checked(&t, test, human, None);
    let (gce_area, lce_area) = consistency_checked(&t, test, human, Some(&areas));
    Ok(Scores {
        cd: cd_checked(mesh, test, human, &areas),
        hd: (rm + rf) / 2.0,
        rm,
        rf,
        rand_index_error,
        gce,
        lce,
        gce_area,
        lce_area,
    })
}

/// How closely a part boundary follows an isoline (the paper's Fig. 7 claim, measured): the mean
/// distance from the midpoints of the boundary edges (edges whose two faces have different labels)
/// to the isoline polylines, and the ratio of the boundary's length to the isolines' length.
/// Returns `None` when there is no boundary edge or no isoline.
pub fn boundary_fit(mesh: &Mesh, labels: &[usize], isolines: &[crate::Isoline]) -> Result<Option<(f64, f64)>> {
    if labels.len() != mesh.n_faces() {
        return Err(HarmsegError::InvalidParameter(format!(
            "{} labels for a mesh of {} faces",
            labels.len(),
            mesh.n_faces()
        )));
    }
    let mut segs = Vec::new();
    for l in isolines {
        for w in l.points.windows(2) {
            segs.push((w[0], w[1]));
        }
        if l.closed && l.points.len() > 1 {
            segs.push((l.points[l.points.len() - 1], l.points[0]));
        }
    }
    let iso_len: f64 = isolines.iter().map(|l| l.length).sum();
    let dist = |p: [f64; 3], a: [f64; 3], b: [f64; 3]| {
        let ab = sub(b, a);
        let ap = sub(p, a);
        let l2 = dot(ab, ab);
        let t = if l2 > 0.0 { (dot(ap, ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
        norm(sub(ap, [t * ab[0], t * ab[1], t * ab[2]]))
    };
    let v = mesh.vertices();
    let (mut sum, mut n, mut len) = (0.0, 0usize, 0.0);
    for (e, _) in mesh.label_boundary_edges(labels) {
        let [a, b] = mesh.edges()[e];
        let mid = [(v[a][0] + v[b][0]) / 2.0, (v[a][1] + v[b][1]) / 2.0, (v[a][2] + v[b][2]) / 2.0];
        sum += segs.iter().map(|&(p, q)| dist(mid, p, q)).fold(f64::INFINITY, f64::min);
        n += 1;
        len += norm(sub(v[a], v[b]));
    }
    if n == 0 || segs.is_empty() || iso_len <= 0.0 {
        return Ok(None);
    }
    Ok(Some((sum / n as f64, len / iso_len)))
}
