//! Checks of the boundary optimization (METHOD.md 8.2): the graph's terms against an independent
//! evaluation of the energy, the minimum cut against brute force, parameter validation, and a
//! timing on a 50k-face band. One test writes a graph to the temp dir for the scipy comparison.

use harmseg::cut::boundary::*;
use harmseg::mesh::NO_FACE;
use harmseg::mesh::shapes::{grid_plane, tube};
use harmseg::{HarmsegError, Mesh};
use std::time::Instant;

/// Deterministic pseudo-random numbers (64-bit LCG, high bits).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    /// Uniform in [0, 1).
    fn f(&mut self) -> f64 {
        self.next() as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn neck_tube() -> Mesh {
    tube(16, 30, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp())
}

/// Field `z / length` (clamped, so the caps' apexes get 0 and 1) plus `noise * uniform(-1, 1)`.
fn z_field(m: &Mesh, length: f64, noise: f64, rng: &mut Lcg) -> Vec<f64> {
    m.vertices().iter().map(|v| ((v[2] / length) + noise * (2.0 * rng.f() - 1.0)).clamp(0.0, 1.0)).collect()
}

fn face_mean(m: &Mesh, u: &[f64], f: usize) -> f64 {
    m.faces()[f].iter().map(|&v| u[v]).sum::<f64>() / 3.0
}

/// Band: faces whose mean field is within `width` of tau; start side: mean >= tau (METHOD 7).
fn band_and_sides(m: &Mesh, u: &[f64], tau: f64, width: f64) -> (Vec<bool>, Vec<bool>) {
    let band = (0..m.n_faces()).map(|f| (face_mean(m, u, f) - tau).abs() < width).collect();
    let start = (0..m.n_faces()).map(|f| face_mean(m, u, f) >= tau).collect();
    (band, start)
}

fn brute_force(g: &BoundaryGraph) -> f64 {
    let n = g.faces.len();
    assert!(n <= 20);
    let mut best = f64::INFINITY;
    let mut labels = vec![false; n];
    for mask in 0u32..(1 << n) {
        for (k, l) in labels.iter_mut().enumerate() {
            *l = mask >> k & 1 == 1;
        }
        best = best.min(energy(g, &labels));
    }
    best
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// Unit normal computed the plain way, for the independent energy below.
fn normal(m: &Mesh, f: usize) -> [f64; 3] {
    let [a, b, c] = m.faces()[f].map(|i| m.vertices()[i]);
    let (e1, e2) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
    let n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    [n[0] / l, n[1] / l, n[2] / l]
}

/// The energy of METHOD.md 8.2 written out directly over the whole mesh's face labelling (band faces
/// from `labels`, the others from `start_side`): sum over band faces of E1 + lambda * sum of E2 over
/// the edges with at least one band face whose two faces differ.
#[allow(clippy::too_many_arguments)]
fn direct_energy(m: &Mesh, u: &[f64], tau: f64, band: &[bool], side: &[bool], eta: f64, lambda: f64) -> f64 {
    let ut = |x: f64| if x < tau { 0.5 * x / tau } else { 0.5 + 0.5 * (x - tau) / (1.0 - tau) };
    let mut e = 0.0;
    for f in 0..m.n_faces() {
        if band[f] {
            let uf = m.faces()[f].iter().map(|&v| ut(u[v])).sum::<f64>() / 3.0;
            e += if side[f] { 1.0 - uf } else { uf };
        }
    }
    let mut terms = Vec::new(); // (d_ang, len, interior)
    for (ed, &[a, b]) in m.edge_faces().iter().enumerate() {
        if b == NO_FACE || !(band[a] || band[b]) {
            continue;
        }
        let (na, nb) = (normal(m, a), normal(m, b));
        let d = 1.0 - (na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2]);
        let [p, q] = m.edges()[ed].map(|i| m.vertices()[i]);
        let len = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        terms.push((d, len, band[a] && band[b], side[a] != side[b]));
    }
    let interior: Vec<_> = terms.iter().filter(|t| t.2).collect();
    let avg_d = interior.iter().map(|t| t.0).sum::<f64>() / interior.len() as f64;
    let avg_l = interior.iter().map(|t| t.1).sum::<f64>() / interior.len() as f64;
    for t in terms.iter().filter(|t| t.3) {
        let e_ang = if avg_d > 1e-12 { 1.0 / (1.0 + t.0 / avg_d) } else { 1.0 };
        e += lambda * (eta * e_ang + (1.0 - eta) * t.1 / (t.1 + avg_l));
    }
    e
}

#[test]
fn graph_energy_matches_the_direct_formula() {
    let mut rng = Lcg(7);
    let m = neck_tube();
    for trial in 0..6 {
        let u = z_field(&m, 4.0, 0.05, &mut rng);
        let tau = 0.3 + 0.4 * rng.f();
        let (band, start) = band_and_sides(&m, &u, tau, 0.12);
        let (eta, lambda) = (rng.f(), 3.0 * rng.f());
        let g = boundary_graph(&m, &u, tau, &band, &start, eta, lambda).unwrap();
        assert!(g.faces.len() > 20, "trial {trial}: band of {}", g.faces.len());
        for _ in 0..10 {
            let labels: Vec<bool> = (0..g.faces.len()).map(|_| rng.f() < 0.5).collect();
            let mut side = start.clone();
            for (k, &f) in g.faces.iter().enumerate() {
                side[f] = labels[k];
            }
            let (a, b) = (energy(&g, &labels), direct_energy(&m, &u, tau, &band, &side, eta, lambda));
            assert!(close(a, b, 1e-12), "trial {trial}: graph energy {a} vs direct {b}");
        }
    }
}

#[test]
fn min_cut_equals_brute_force_on_mesh_bands() {
    let mut rng = Lcg(11);
    let meshes = [grid_plane(5, 3, 2.0, 1.0), neck_tube(), tube(8, 4, 2.0, false, |z| 1.0 + 0.3 * z)];
    let mut checked = 0;
    for trial in 0..36 {
        let m = &meshes[trial % meshes.len()];
        let u: Vec<f64> = m.vertices().iter().map(|_| rng.f()).collect();
        let tau = 0.2 + 0.6 * rng.f();
        // A random band of up to 14 faces, grown from a seed so it is mostly connected.
        let mut band = vec![false; m.n_faces()];
        let mut members = vec![rng.below(m.n_faces())];
        band[members[0]] = true;
        let target = 4 + rng.below(11);
        for _ in 0..200 {
            if members.len() >= target {
                break;
            }
            let f = members[rng.below(members.len())];
            let nb: Vec<usize> = m.face_neighbours(f).collect();
            let g = nb[rng.below(nb.len())];
            if !band[g] {
                band[g] = true;
                members.push(g);
            }
        }
        let start: Vec<bool> = (0..m.n_faces()).map(|_| rng.f() < 0.5).collect();
        let (eta, lambda) = (rng.f(), [0.0, 0.3, 1.0, 4.0][trial % 4]);
        let g = boundary_graph(m, &u, tau, &band, &start, eta, lambda).unwrap();
        assert!(g.faces.len() <= 16);
        let best = brute_force(&g);
        for algo in [MaxFlow::BoykovKolmogorov, MaxFlow::Dinic] {
            let (labels, e) = min_cut_by(&g, algo);
            assert!(close(e, best, 1e-12), "trial {trial}, {algo:?}: min cut {e} vs brute force {best}");
            assert_eq!(energy(&g, &labels), e, "trial {trial}: labels do not achieve the returned energy");
        }
        checked += 1;
    }
    assert_eq!(checked, 36);
}

#[test]
fn min_cut_equals_brute_force_on_random_graphs() {
    let mut rng = Lcg(2024);
    for trial in 0..60 {
        let n = 1 + rng.below(16);
        let scale = [1.0, 1e-6, 1e6][trial % 3];
        let g = BoundaryGraph {
            faces: (0..n).map(|k| 3 * k).collect(),
            // Negative and unequal costs too: the cut only sees differences.
            cost_start: (0..n).map(|_| scale * (2.0 * rng.f() - 0.5)).collect(),
            cost_end: (0..n).map(|_| scale * (2.0 * rng.f() - 0.5)).collect(),
            pairs: {
                let mut p = Vec::new();
                for k in 0..n {
                    for l in k + 1..n {
                        if rng.f() < 0.35 {
                            p.push((k, l, scale * 1.5 * rng.f()));
                        }
                    }
                }
                p
            },
        };
        let best = brute_force(&g);
        for algo in [MaxFlow::BoykovKolmogorov, MaxFlow::Dinic] {
            let (labels, e) = min_cut_by(&g, algo);
            assert!(close(e, best, 1e-12), "trial {trial} (n = {n}), {algo:?}: min cut {e} vs brute force {best}");
            assert_eq!(energy(&g, &labels), e);
        }
    }
}

#[test]
fn min_cut_beats_the_unoptimized_and_random_labellings() {
    let mut rng = Lcg(5);
    let m = tube(40, 80, 4.0, false, |_| 1.0);
    let u = z_field(&m, 4.0, 0.08, &mut rng);
    let (band, start) = band_and_sides(&m, &u, 0.5, 0.15);
    let g = boundary_graph(&m, &u, 0.5, &band, &start, 0.5, 1.0).unwrap();
    assert!(g.faces.len() > 500);
    let (labels, e) = min_cut(&g);
    let initial: Vec<bool> = g.faces.iter().map(|&f| start[f]).collect();
    assert!(e <= energy(&g, &initial) + 1e-9, "{e} vs unoptimized {}", energy(&g, &initial));
    assert!(e < energy(&g, &initial) - 1.0, "a noisy isoline should improve a lot");
    for _ in 0..50 {
        let r: Vec<bool> = (0..g.faces.len()).map(|_| rng.f() < 0.5).collect();
        assert!(e <= energy(&g, &r));
    }
    // Single flips of the optimum never lower the energy (a necessary condition).
    let mut l2 = labels.clone();
    for k in 0..labels.len() {
        l2[k] = !l2[k];
        assert!(energy(&g, &l2) >= e - 1e-9);
        l2[k] = !l2[k];
    }
    // optimize_boundary: the same labels on the band, the rest untouched.
    let side = optimize_boundary(&m, &u, 0.5, &band, &start, 0.5, 1.0).unwrap();
    for f in 0..m.n_faces() {
        if !band[f] {
            assert_eq!(side[f], start[f]);
        }
    }
    for (k, &f) in g.faces.iter().enumerate() {
        assert_eq!(side[f], labels[k]);
    }
    // The optimized boundary is shorter (fewer edges between different sides).
    let cut = |s: &[bool]| m.edge_faces().iter().filter(|[a, b]| *b != NO_FACE && s[*a] != s[*b]).count();
    assert!(cut(&side) < cut(&start), "{} vs {}", cut(&side), cut(&start));
}

#[test]
fn lambda_zero_gives_the_unary_optimum() {
    let mut rng = Lcg(99);
    let m = neck_tube();
    for _ in 0..5 {
        let u = z_field(&m, 4.0, 0.1, &mut rng);
        let tau = 0.25 + 0.5 * rng.f();
        let (band, start) = band_and_sides(&m, &u, tau, 0.2);
        let g = boundary_graph(&m, &u, tau, &band, &start, 0.5, 0.0).unwrap();
        assert!(g.pairs.iter().all(|p| p.2 == 0.0));
        let (labels, e) = min_cut(&g);
        for (k, &l) in labels.iter().enumerate() {
            // Ties go to the start side.
            assert_eq!(l, g.cost_start[k] <= g.cost_end[k], "node {k}");
        }
        let sum: f64 = (0..labels.len()).map(|k| g.cost_start[k].min(g.cost_end[k])).sum();
        assert!(close(e, sum, 1e-12));
    }
}

#[test]
fn unary_costs_follow_the_remapped_field() {
    let mut rng = Lcg(3);
    let m = neck_tube();
    let u = z_field(&m, 4.0, 0.05, &mut rng);
    for tau in [0.1, 0.37, 0.5, 0.9] {
        let (band, start) = band_and_sides(&m, &u, tau, 0.1);
        let g0 = boundary_graph(&m, &u, tau, &band, &start, 0.5, 0.0).unwrap();
        assert!(!g0.faces.is_empty());
        for (k, &f) in g0.faces.iter().enumerate() {
            let uf = m.faces()[f].iter().map(|&v| remap(u[v], tau)).sum::<f64>() / 3.0;
            assert!((0.0..=1.0).contains(&g0.cost_start[k]) && (0.0..=1.0).contains(&g0.cost_end[k]));
            assert!(close(g0.cost_end[k], uf, 1e-15) && close(g0.cost_start[k], 1.0 - uf, 1e-15));
        }
        // With lambda > 0 the folded terms add lambda * E2 of the edges to outside faces.
        let lambda = 2.0;
        let g = boundary_graph(&m, &u, tau, &band, &start, 0.5, lambda).unwrap();
        assert_eq!(g.faces, g0.faces);
        for (k, &f) in g.faces.iter().enumerate() {
            let outside: Vec<usize> = m.face_neighbours(f).filter(|&o| !band[o]).collect();
            let (ds, de) = (g.cost_start[k] - g0.cost_start[k], g.cost_end[k] - g0.cost_end[k]);
            assert!(ds >= 0.0 && de >= 0.0);
            if outside.iter().all(|&o| start[o]) {
                assert_eq!(ds, 0.0);
            }
            if outside.iter().all(|&o| !start[o]) {
                assert_eq!(de, 0.0);
            }
            assert!(ds + de <= lambda * outside.len() as f64 + 1e-12);
            assert_eq!(ds + de > 0.0, !outside.is_empty());
        }
    }
    // The remap itself.
    for tau in [0.01, 0.3, 0.5, 0.99] {
        assert_eq!(remap(tau, tau), 0.5);
        assert_eq!(remap(0.0, tau), 0.0);
        assert_eq!(remap(1.0, tau), 1.0);
        assert_eq!(remap(-0.2, tau), 0.0);
        assert_eq!(remap(1.5, tau), 1.0);
        let mut prev = -1.0;
        for i in 0..=100 {
            let r = remap(i as f64 / 100.0, tau);
            assert!(r >= prev && (0.0..=1.0).contains(&r));
            prev = r;
        }
    }
}

#[test]
fn e2_terms_are_symmetric_and_in_range() {
    let mut rng = Lcg(17);
    let m = neck_tube();
    let u = z_field(&m, 4.0, 0.02, &mut rng);
    let (band, start) = band_and_sides(&m, &u, 0.5, 0.2);
    for eta in [0.0, 0.5, 1.0] {
        let g = boundary_graph(&m, &u, 0.5, &band, &start, eta, 1.0).unwrap();
        assert!(!g.pairs.is_empty());
        for w in g.pairs.windows(2) {
            assert!((w[0].0, w[0].1) < (w[1].0, w[1].1), "pairs sorted and unique");
        }
        for &(k, l, w) in &g.pairs {
            assert!(k < l && l < g.faces.len());
            assert!(w > 0.0 && w <= 1.0, "E2 = {w}");
        }
        // Lambda scales the pairs linearly.
        let g3 = boundary_graph(&m, &u, 0.5, &band, &start, eta, 3.0).unwrap();
        for (a, b) in g.pairs.iter().zip(&g3.pairs) {
            assert!(close(3.0 * a.2, b.2, 1e-15));
        }
    }
    // Symmetry: the same mesh with its faces listed in reverse order gives the same weight to each
    // pair of mesh faces.
    let rev_faces: Vec<[usize; 3]> = m.faces().iter().rev().copied().collect();
    let nf = m.n_faces();
    let m2 = Mesh::new(m.vertices().to_vec(), rev_faces).unwrap();
    let band2: Vec<bool> = (0..nf).map(|f| band[nf - 1 - f]).collect();
    let start2: Vec<bool> = (0..nf).map(|f| start[nf - 1 - f]).collect();
    let g = boundary_graph(&m, &u, 0.5, &band, &start, 0.5, 1.0).unwrap();
    let g2 = boundary_graph(&m2, &u, 0.5, &band2, &start2, 0.5, 1.0).unwrap();
    let key = |g: &BoundaryGraph, flip: bool| {
        let id = |f: usize| if flip { nf - 1 - f } else { f };
        let mut v: Vec<(usize, usize, f64)> = g
            .pairs
            .iter()
            .map(|&(k, l, w)| {
                let (a, b) = (id(g.faces[k]), id(g.faces[l]));
                (a.min(b), a.max(b), w)
            })
            .collect();
        v.sort_by_key(|p| (p.0, p.1));
        v
    };
    let (p1, p2) = (key(&g, false), key(&g2, true));
    assert_eq!(p1.len(), p2.len());
    for (a, b) in p1.iter().zip(&p2) {
        assert_eq!((a.0, a.1), (b.0, b.1));
        assert!(close(a.2, b.2, 1e-14), "{a:?} vs {b:?}");
    }
    // The formula itself is symmetric in its data and in (0, 1].
    for _ in 0..200 {
        let (d, len, ad, al, eta) = (2.0 * rng.f(), 0.01 + rng.f(), rng.f(), 0.01 + rng.f(), rng.f());
        let e = smoothness(d, len, ad, al, eta);
        assert!(e > 0.0 && e <= 1.0);
    }
    assert_eq!(smoothness(0.0, 1.0, 0.0, 1.0, 1.0), 1.0);
}

#[test]
fn flat_band_uses_e_ang_one() {
    // grid plane: every normal is (0, 0, 1), avg(d_ang) = 0.
    let m = grid_plane(12, 8, 3.0, 2.0);
    let u: Vec<f64> = m.vertices().iter().map(|v| v[0] / 3.0).collect();
    let (band, start) = band_and_sides(&m, &u, 0.5, 0.2);
    let g = boundary_graph(&m, &u, 0.5, &band, &start, 0.4, 1.0).unwrap();
    // Interior edge lengths: 0.25 (x), 0.25 (y), diagonal sqrt(2) * 0.25.
    let lens: Vec<f64> = g.pairs.iter().map(|&(_, _, w)| (w - 0.4) / 0.6).collect(); // E_edge
    for &e in &lens {
        assert!(e > 0.0 && e < 1.0);
    }
    let avg = {
        // Recover avg(len) from any axis-aligned edge: e = len / (len + avg).
        let e_min = lens.iter().cloned().fold(f64::INFINITY, f64::min);
        0.25 * (1.0 - e_min) / e_min
    };
    assert!(avg > 0.25 && avg < 0.25 * 2f64.sqrt());
    for &e in &lens {
        let axis = 0.25 / (0.25 + avg);
        let diag = 0.25 * 2f64.sqrt() / (0.25 * 2f64.sqrt() + avg);
        assert!(close(e, axis, 1e-12) || close(e, diag, 1e-12), "{e}");
    }
    // The averages (tilted copy, same geometry): a rotation changes no term, up to round-off.
    let (c, s) = (0.6f64, 0.8f64);
    let vr: Vec<[f64; 3]> = m.vertices().iter().map(|v| [v[0], c * v[1], s * v[1]]).collect();
    let mr = Mesh::new(vr, m.faces().to_vec()).unwrap();
    let gr = boundary_graph(&mr, &u, 0.5, &band, &start, 0.4, 1.0).unwrap();
    for (a, b) in g.pairs.iter().zip(&gr.pairs) {
        assert!(close(a.2, b.2, 1e-9), "tilted plane: {} vs {}", a.2, b.2);
    }
}

#[test]
fn degenerate_geometry_gives_no_nan() {
    // Huge coordinates: cross products overflow in plain arithmetic.
    let s = 1e200;
    let m0 = tube(8, 6, 2.0, true, |_| 1.0);
    let v: Vec<[f64; 3]> = m0.vertices().iter().map(|p| [p[0] * s, p[1] * s, p[2] * s]).collect();
    let m = Mesh::new(v, m0.faces().to_vec()).unwrap();
    let u: Vec<f64> = m0.vertices().iter().map(|p| (p[2] / 2.0).clamp(0.0, 1.0)).collect();
    let band = vec![true; m.n_faces()];
    let start: Vec<bool> = (0..m.n_faces()).map(|f| face_mean(&m, &u, f) >= 0.5).collect();
    let g = boundary_graph(&m, &u, 0.5, &band, &start, 0.5, 1.0).unwrap();
    let g0 = boundary_graph(&m0, &u, 0.5, &band, &start, 0.5, 1.0).unwrap();
    for (a, b) in g.pairs.iter().zip(&g0.pairs) {
        assert!(a.2.is_finite() && close(a.2, b.2, 1e-9), "{} vs {}", a.2, b.2);
    }
    // A tiny sliver face (almost zero area).
    let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1e-160, 0.0], [0.5, -1.0, 0.0], [0.5, 1.0, 1.0]];
    let f = vec![[0, 1, 2], [1, 0, 3], [0, 2, 4], [2, 1, 4]];
    let m = Mesh::new(v, f).unwrap();
    let u = [0.0, 1.0, 0.5, 0.4, 0.6];
    let g = boundary_graph(&m, &u, 0.5, &[true; 4], &[false; 4], 0.5, 1.0).unwrap();
    assert!(g.cost_start.iter().chain(&g.cost_end).all(|c| c.is_finite()));
    assert!(g.pairs.iter().all(|p| p.2.is_finite() && p.2 > 0.0));
    let (l, e) = min_cut(&g);
    assert!(e.is_finite() && l.len() == 4);
}

#[test]
fn small_and_empty_bands() {
    let m = grid_plane(4, 4, 1.0, 1.0);
    let u: Vec<f64> = m.vertices().iter().map(|v| v[0]).collect();
    let start: Vec<bool> = (0..m.n_faces()).map(|f| face_mean(&m, &u, f) >= 0.5).collect();
    // Empty band: nothing changes.
    let none = vec![false; m.n_faces()];
    let g = boundary_graph(&m, &u, 0.5, &none, &start, 0.5, 1.0).unwrap();
    assert!(g.faces.is_empty() && g.pairs.is_empty());
    assert_eq!(min_cut(&g), (vec![], 0.0));
    assert_eq!(optimize_boundary(&m, &u, 0.5, &none, &start, 0.5, 1.0).unwrap(), start);
    // One face: no interior edge, the averages come from its edges to outside faces.
    let mut one = none.clone();
    one[12] = true;
    let g = boundary_graph(&m, &u, 0.5, &one, &start, 0.5, 1.0).unwrap();
    assert_eq!(g.faces, vec![12]);
    assert!(g.pairs.is_empty());
    assert!(g.cost_start[0].is_finite() && g.cost_end[0].is_finite());
    assert!(g.cost_start[0] + g.cost_end[0] > 1.0);
    // The whole mesh as band: no folded term, costs sum to 1.
    let all = vec![true; m.n_faces()];
    let g = boundary_graph(&m, &u, 0.5, &all, &start, 0.5, 1.0).unwrap();
    for k in 0..g.faces.len() {
        assert!(close(g.cost_start[k] + g.cost_end[k], 1.0, 1e-15));
    }
}

#[test]
fn invalid_parameters_are_errors() {
    let m = grid_plane(3, 3, 1.0, 1.0);
    let u: Vec<f64> = m.vertices().iter().map(|v| v[0]).collect();
    let (band, start) = (vec![true; m.n_faces()], vec![false; m.n_faces()]);
    let check = |r: harmseg::Result<BoundaryGraph>, what: &str| match r {
        Err(HarmsegError::InvalidParameter(msg)) => assert!(msg.contains(what), "{msg}"),
        other => panic!("expected an InvalidParameter error about {what}, got {other:?}"),
    };
    for eta in [-0.1, 1.1, f64::NAN, f64::INFINITY] {
        check(boundary_graph(&m, &u, 0.5, &band, &start, eta, 1.0), "eta");
    }
    for lambda in [-1.0, f64::INFINITY, f64::NAN] {
        check(boundary_graph(&m, &u, 0.5, &band, &start, 0.5, lambda), "lambda");
    }
    for tau in [0.0, 1.0, -0.5, 2.0, f64::NAN] {
        check(boundary_graph(&m, &u, tau, &band, &start, 0.5, 1.0), "tau");
    }
    check(boundary_graph(&m, &u[1..], 0.5, &band, &start, 0.5, 1.0), "field");
    let mut bad = u.clone();
    bad[3] = f64::NAN;
    check(boundary_graph(&m, &bad, 0.5, &band, &start, 0.5, 1.0), "vertex 3");
    check(boundary_graph(&m, &u, 0.5, &band[1..], &start, 0.5, 1.0), "band");
    check(boundary_graph(&m, &u, 0.5, &band, &start[1..], 0.5, 1.0), "start-side");
    assert!(optimize_boundary(&m, &u, 0.5, &band, &start, 2.0, 1.0).is_err());
    // Edge values are accepted.
    assert!(boundary_graph(&m, &u, 0.5, &band, &start, 0.0, 0.0).is_ok());
    assert!(boundary_graph(&m, &u, 0.5, &band, &start, 1.0, 1e6).is_ok());
    // energy on a labelling of the wrong length, and malformed hand-made graphs: no panic.
    let g = boundary_graph(&m, &u, 0.5, &band, &start, 0.5, 1.0).unwrap();
    assert_eq!(energy(&g, &[true]), f64::INFINITY);
    let odd = BoundaryGraph {
        faces: vec![0, 1, 2],
        cost_start: vec![f64::NAN, 1.0],
        cost_end: vec![0.5, f64::INFINITY, 0.2],
        pairs: vec![(0, 5, 1.0), (1, 1, 1.0), (0, 1, -2.0), (1, 2, f64::NAN), (0, 2, 0.3)],
    };
    for algo in [MaxFlow::BoykovKolmogorov, MaxFlow::Dinic] {
        let (l, e) = min_cut_by(&odd, algo);
        assert_eq!(l.len(), 3);
        assert!(e.is_finite() && e == energy(&odd, &l));
        assert!(close(e, brute_force(&odd), 1e-12));
    }
}

/// Boykov-Kolmogorov and Dinic return the same labels (the nodes that cannot reach the sink in
/// the residual graph, the same for every maximum flow) on graphs too large for brute force:
/// noisy bands on a grid and on a tube, at three scales, with ties (a quarter of the nodes
/// without a terminal link).
#[test]
fn boykov_kolmogorov_and_dinic_agree_on_large_graphs() {
    let mut rng = Lcg(77);
    let meshes = [grid_plane(60, 40, 2.5, 2.0), tube(40, 60, 4.0, true, |z| 1.0 + 0.2 * z)];
    for trial in 0..12 {
        let m = &meshes[trial % 2];
        let u = z_field(m, if trial % 2 == 0 { 2.0 } else { 4.0 }, 0.15, &mut rng);
        let u: Vec<f64> = if trial % 2 == 0 {
            m.vertices().iter().map(|v| (v[0] / 2.5 + 0.15 * (2.0 * rng.f() - 1.0)).clamp(0.0, 1.0)).collect()
        } else {
            u
        };
        let (band, start) = band_and_sides(m, &u, 0.5, 0.3);
        let mut g = boundary_graph(m, &u, 0.5, &band, &start, 0.5, [0.3, 1.0, 3.0][trial % 3]).unwrap();
        let scale = [1.0, 1e-5, 1e5][trial % 3];
        for k in 0..g.faces.len() {
            if rng.f() < 0.25 {
                g.cost_start[k] = g.cost_end[k];
            }
            g.cost_start[k] *= scale;
            g.cost_end[k] *= scale;
        }
        g.pairs.iter_mut().for_each(|p| p.2 *= scale);
        assert!(g.faces.len() > 500, "{}", g.faces.len());
        let (a, ea) = min_cut_by(&g, MaxFlow::BoykovKolmogorov);
        let (b, eb) = min_cut_by(&g, MaxFlow::Dinic);
        assert!(close(ea, eb, 1e-12), "trial {trial}: {ea} vs {eb}");
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(differ, 0, "trial {trial}: {differ} of {} labels differ", a.len());
        let initial: Vec<bool> = g.faces.iter().map(|&f| start[f]).collect();
        assert!(ea <= energy(&g, &initial));
    }
}

#[test]
fn large_band_solves_fast_and_writes_a_graph() {
    // 100k faces, band of about 50k faces with about 75k pairs.
    let (nx, ny) = (250, 200);
    let m = grid_plane(nx, ny, 2.5, 2.0);
    let mut rng = Lcg(42);
    let u: Vec<f64> = m.vertices().iter().map(|v| (v[0] / 2.5 + 0.1 * (2.0 * rng.f() - 1.0)).clamp(0.0, 1.0)).collect();
    let (band, start) = band_and_sides(&m, &u, 0.5, 0.25);
    let t0 = Instant::now();
    let g = boundary_graph(&m, &u, 0.5, &band, &start, 0.5, 1.0).unwrap();
    let t1 = Instant::now();
    let (labels, e) = min_cut(&g);
    let t2 = Instant::now();
    eprintln!(
        "large band: {} nodes, {} pairs; graph {:.3} s, min cut {:.3} s; energy {e:.6}",
        g.faces.len(),
        g.pairs.len(),
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64()
    );
    assert!(g.faces.len() > 45_000 && g.pairs.len() > 65_000);
    let initial: Vec<bool> = g.faces.iter().map(|&f| start[f]).collect();
    assert!(e < energy(&g, &initial));
    assert_eq!(energy(&g, &labels), e);
    // Lenient bound: tests build without optimization of this crate; release is far faster.
    assert!((t2 - t1).as_secs_f64() < 20.0);

    // A band of a few thousand nodes written in the graph's text form and read back exactly (the
    // comparison with scipy's maximum flow is tests/test_boundary.py, through the binding).
    let m = tube(48, 120, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp());
    let mut rng = Lcg(8);
    let u = z_field(&m, 4.0, 0.06, &mut rng);
    let (band, start) = band_and_sides(&m, &u, 0.5, 0.2);
    let g = boundary_graph(&m, &u, 0.5, &band, &start, 0.5, 1.0).unwrap();
    assert!(g.faces.len() > 2000, "{}", g.faces.len());
    let dir = std::env::temp_dir();
    let path = dir.join("harmseg_boundary_graph.txt");
    write_graph(&path, &g).unwrap();
    let (labels, e) = min_cut(&g);
    let n_start = labels.iter().filter(|&&l| l).count();
    std::fs::write(dir.join("harmseg_boundary_graph.energy.txt"), format!("{e:e}\n{n_start}\n")).unwrap();
    // Read it back: exact round trip.
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<usize> = lines.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
    assert_eq!(head, vec![g.faces.len(), g.pairs.len()]);
    let mut back = BoundaryGraph::default();
    for _ in 0..head[0] {
        let t: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        back.faces.push(t[0].parse().unwrap());
        back.cost_start.push(t[1].parse().unwrap());
        back.cost_end.push(t[2].parse().unwrap());
    }
    for _ in 0..head[1] {
        let t: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        back.pairs.push((t[0].parse().unwrap(), t[1].parse().unwrap(), t[2].parse().unwrap()));
    }
    assert!(lines.next().is_none());
    assert_eq!(back, g);
}
