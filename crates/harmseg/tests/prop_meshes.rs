//! Property tests of the repair and of segmentation on random meshes and random strokes (issue 9
//! item 4): triangle soups, Möbius strips, grids with holes (flat, bumpy, rolled into tubes),
//! many components (apart, touching at a vertex, sharing an edge), slivers and collapsed
//! vertices at scales from 1e-150 to 1e150, and any of those with defects added (duplicate and
//! flipped faces, repeated vertices, fins on an edge, cones on a vertex, unreferenced,
//! coincident and non-finite vertices, out-of-range ids, shuffled faces).
//!
//! What must hold:
//! * [`Mesh::from_arrays`] gives a mesh or [`HarmsegError::InvalidMesh`] for one of the reasons it
//!   documents (an id out of range, a non-finite used vertex, nothing but degenerate faces), never
//!   a panic and never "the repaired mesh is still invalid";
//! * the repaired mesh passes strict validation ([`Mesh::new`]), has no vertex it does not use,
//!   is oriented consistently on every component it does not count as non-orientable, and is its
//!   own repair (repairing it again without welding changes nothing);
//! * the maps are consistent: file triangle <-> mesh face, file vertex <-> mesh vertex with the
//!   same positions, a set-aside triangle for every degenerate or duplicate one counted, and
//!   [`Mesh::labels_to_file`] gives one label per file triangle, each a face's own label or its
//!   neighbour's;
//! * [`harmseg::segment`], [`harmseg::harmonic_field`] and the [`Segmenter`] (`propose`,
//!   `add_stroke`, several strokes in turn, every boundary mode) on random strokes give a result or
//!   a typed error, and nothing returned `Ok` holds a NaN or an infinity: not the field, the
//!   candidates' values, radii, centre-ness, concavity and scores, the cut lines, the refinement.
//!
//! Deterministic (fixed seeds, no failure persistence) and bounded: see the `cases` counts.
//! `HARMSEG_PROP_CASES` multiplies them for a longer local run.

mod common;

use harmseg::mesh::NONE;
use harmseg::{
    harmonic_field, segment, Boundary, CutInput, Formulation, HarmsegError, LoadOptions, Mesh, Params, Segmentation, Segmenter, SnapParams, WeightKind,
};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngSeed, TestCaseError};
use std::collections::HashMap;
use std::f64::consts::PI;
use std::sync::Arc;

type V = Vec<[f64; 3]>;
type F = Vec<[usize; 3]>;

fn cases(n: u32) -> Config {
    let scale: u32 = std::env::var("HARMSEG_PROP_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    Config {
        cases: n * scale.max(1),
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x4a52_5345_4739),
        max_shrink_iters: 4000,
        ..Config::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Generators
// ---------------------------------------------------------------------------------------------

/// A generated input: the file's vertices and triangles, and what made it (for messages).
#[derive(Debug, Clone)]
struct Input {
    kind: String,
    v: V,
    f: F,
}

fn grid_coord() -> impl Strategy<Value = f64> {
    prop_oneof![4 => (-3i32..=3).prop_map(|i| f64::from(i) * 0.5), 1 => -2.0f64..2.0]
}

/// Random triangles on few, often coincident, positions: every defect at once.
fn soup() -> impl Strategy<Value = Input> {
    (3usize..30).prop_flat_map(|nv| {
        (
            prop::collection::vec([grid_coord(), grid_coord(), grid_coord()], nv),
            prop::collection::vec([0..nv, 0..nv, 0..nv], 1..40),
        )
            .prop_map(|(v, f)| Input { kind: "soup".into(), v, f })
    })
}

/// A strip of `k` quads closed with `h` half twists (odd: a Möbius strip, not orientable).
fn mobius() -> impl Strategy<Value = Input> {
    (5usize..24, 0usize..4, 0.1f64..0.6, any::<bool>()).prop_map(|(k, h, width, random_flip)| {
        let mut v = Vec::new();
        for i in 0..k {
            let t = 2.0 * PI * i as f64 / k as f64;
            let c = [t.cos(), t.sin(), 0.0];
            let a = h as f64 * t / 2.0;
            let w = [a.cos() * t.cos() * width, a.cos() * t.sin() * width, a.sin() * width];
            v.push([c[0] + w[0], c[1] + w[1], c[2] + w[2]]);
            v.push([c[0] - w[0], c[1] - w[1], c[2] - w[2]]);
        }
        let mut f = Vec::new();
        for i in 0..k {
            let (a0, b0) = (2 * i, 2 * i + 1);
            let (a1, b1) = if i + 1 < k {
                (2 * i + 2, 2 * i + 3)
            } else if h % 2 == 1 {
                (1, 0)
            } else {
                (0, 1)
            };
            f.push([a0, b0, a1]);
            f.push([b0, b1, a1]);
        }
        if random_flip {
            for (i, t) in f.iter_mut().enumerate() {
                if i % 3 == 1 {
                    t.swap(0, 1);
                }
            }
        }
        Input {
            kind: format!("mobius k={k} half_twists={h}"),
            v,
            f,
        }
    })
}

/// An `nx` x `ny` grid, flat or bumpy, or rolled into a tube; faces removed at random (holes,
/// and pieces that hang by a vertex).
fn grid() -> impl Strategy<Value = Input> {
    (2usize..16, 2usize..16, 0u8..3).prop_flat_map(|(nx, ny, shape)| {
        let cells = nx * ny;
        (
            prop::collection::vec(-0.3f64..0.3, (nx + 1) * (ny + 1)),
            prop::collection::vec(prop::bool::weighted(0.2), 2 * cells),
        )
            .prop_map(move |(bump, holes)| {
                let tube = shape == 2 && nx >= 3;
                let cols = if tube { nx } else { nx + 1 };
                let mut v = Vec::new();
                for j in 0..=ny {
                    for i in 0..cols {
                        let z = if shape == 1 { bump[j * (nx + 1) + i] } else { 0.0 };
                        if tube {
                            let t = 2.0 * PI * i as f64 / nx as f64;
                            v.push([t.cos(), t.sin(), j as f64 * 0.5]);
                        } else {
                            v.push([i as f64, j as f64, z]);
                        }
                    }
                }
                let id = |i: usize, j: usize| j * cols + (i % cols);
                let mut f = Vec::new();
                for j in 0..ny {
                    for i in 0..nx {
                        let c = 2 * (j * nx + i);
                        if !holes[c] {
                            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                        }
                        if !holes[c + 1] {
                            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                        }
                    }
                }
                if f.is_empty() {
                    f.push([id(0, 0), id(1, 0), id(1, 1)]);
                }
                Input {
                    kind: format!("grid {nx}x{ny} shape={shape}"),
                    v,
                    f,
                }
            })
    })
}

fn octahedron() -> (V, F) {
    let v = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let f = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    (v, f)
}

fn tetrahedron() -> (V, F) {
    let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let f = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    (v, f)
}

/// 1 to 6 closed pieces in a row: apart, touching at a vertex (a bow tie once welded), or
/// sharing an edge (a non-manifold edge once welded), some turned inside out.
fn components() -> impl Strategy<Value = Input> {
    prop::collection::vec((0u8..3, 0u8..3, any::<bool>()), 1..7).prop_map(|pieces| {
        let (mut v, mut f) = (Vec::new(), Vec::new());
        let mut x = 0.0;
        for (shape, join, inside_out) in &pieces {
            let (pv, pf) = if *shape == 0 { tetrahedron() } else { octahedron() };
            let base = v.len();
            // Octahedra span [-1, 1]: a step of 2 makes them touch at a vertex; tetrahedra span
            // [0, 1]: a step of 1 makes them share the vertex (1,0,0) and, when turned, an edge.
            let step = match (join, shape) {
                (0, _) => 3.0,
                (_, 0) => 1.0,
                _ => 2.0,
            };
            x += step;
            let rot = *join == 2 && *shape == 0;
            for p in pv {
                let p = if rot { [1.0 - p[0], p[1], p[2]] } else { p };
                v.push([p[0] + x, p[1], p[2]]);
            }
            for t in pf {
                let t = t.map(|i| i + base);
                f.push(if *inside_out { [t[0], t[2], t[1]] } else { t });
            }
        }
        Input {
            kind: format!("components {pieces:?}"),
            v,
            f,
        }
    })
}

/// A bumpy grid with vertices collapsed onto neighbours (zero-area and duplicate faces once
/// welded), moved onto a neighbour's edge (slivers, needles), at scales from 1e-150 to 1e150.
fn slivers() -> impl Strategy<Value = Input> {
    (
        grid(),
        prop::collection::vec((any::<usize>(), 0u8..3, 0.0f64..1.0), 1..8),
        prop::sample::select(vec![1.0, 1e-8, 1e8, 1e-150, 1e150, 1e-300]),
    )
        .prop_map(|(mut g, moves, scale)| {
            let n = g.v.len();
            for (k, how, t) in moves {
                let a = k % n;
                let b = (k / n) % n;
                let c = (k / n / n) % n;
                match how {
                    0 => g.v[a] = g.v[b],
                    1 => {
                        let (p, q) = (g.v[b], g.v[c]);
                        g.v[a] = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]), p[2] + t * (q[2] - p[2])];
                    }
                    _ => g.v[a][2] += 1e-9 * t,
                }
            }
            for p in &mut g.v {
                *p = p.map(|c| c * scale);
            }
            g.kind = format!("slivers of {} at scale {scale:e}", g.kind);
            g
        })
}

#[derive(Debug, Clone)]
enum Defect {
    Duplicate(usize, bool),
    RepeatVertex(usize),
    Flip(usize),
    /// A new triangle on an edge of face k: three faces on that edge if it was interior.
    Fin(usize, [f64; 3]),
    /// A cone of three new triangles on vertex k: two fans at that vertex.
    Cone(usize),
    Unreferenced([f64; 3]),
    /// Vertex a moved onto vertex b's position.
    Coincide(usize, usize),
    NonFinite(usize, u8),
    OutOfRange(usize, usize),
    Shuffle(u64),
}

fn defect() -> impl Strategy<Value = Defect> {
    let p = || [grid_coord(), grid_coord(), grid_coord()];
    prop_oneof![
        3 => (any::<usize>(), any::<bool>()).prop_map(|(k, fl)| Defect::Duplicate(k, fl)),
        2 => any::<usize>().prop_map(Defect::RepeatVertex),
        2 => any::<usize>().prop_map(Defect::Flip),
        3 => (any::<usize>(), p()).prop_map(|(k, p)| Defect::Fin(k, p)),
        2 => any::<usize>().prop_map(Defect::Cone),
        1 => p().prop_map(Defect::Unreferenced),
        2 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Defect::Coincide(a, b)),
        1 => (any::<usize>(), 0u8..3).prop_map(|(k, w)| Defect::NonFinite(k, w)),
        1 => (any::<usize>(), 0usize..4).prop_map(|(k, d)| Defect::OutOfRange(k, d)),
        1 => any::<u64>().prop_map(Defect::Shuffle),
    ]
}

fn apply(mut m: Input, defects: &[Defect]) -> Input {
    for d in defects {
        let (nv, nf) = (m.v.len(), m.f.len());
        if nf == 0 || nv == 0 {
            break;
        }
        match *d {
            Defect::Duplicate(k, flip) => {
                let t = m.f[k % nf];
                m.f.push(if flip { [t[0], t[2], t[1]] } else { [t[1], t[2], t[0]] });
            }
            Defect::RepeatVertex(k) => {
                let t = m.f[k % nf];
                m.f.push([t[0], t[1], t[0]]);
            }
            Defect::Flip(k) => m.f[k % nf].swap(1, 2),
            Defect::Fin(k, p) => {
                let t = m.f[k % nf];
                if t.iter().any(|&i| i >= nv) {
                    continue;
                }
                let c = centroid(&m.v, &t);
                m.v.push([c[0] + p[0] * 0.3, c[1] + p[1] * 0.3, c[2] + 0.5 + p[2] * 0.3]);
                m.f.push([t[1], t[0], nv]);
            }
            Defect::Cone(k) => {
                let a = m.f[k % nf][0];
                let Some(&p) = m.v.get(a) else { continue };
                let base = m.v.len();
                for q in [[0.3, 0.0, 0.4], [0.0, 0.3, 0.4], [-0.3, -0.3, 0.4]] {
                    m.v.push([p[0] + q[0], p[1] + q[1], p[2] + q[2]]);
                }
                m.f.extend([[a, base, base + 1], [a, base + 1, base + 2], [a, base + 2, base]]);
            }
            Defect::Unreferenced(p) => m.v.push(p),
            Defect::Coincide(a, b) => m.v[a % nv] = m.v[b % nv],
            Defect::NonFinite(k, w) => m.v[k % nv][(k / nv) % 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][w as usize],
            Defect::OutOfRange(k, d) => m.f[k % nf][(k / nf) % 3] = nv + d,
            Defect::Shuffle(seed) => common::shuffle(&mut m.f, seed | 1),
        }
    }
    if !defects.is_empty() {
        m.kind = format!("{} + {defects:?}", m.kind);
    }
    m
}

fn centroid(v: &[[f64; 3]], t: &[usize; 3]) -> [f64; 3] {
    let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
    [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0, (a[2] + b[2] + c[2]) / 3.0]
}

/// Any of the shapes, with 0 to 5 defects.
fn input() -> impl Strategy<Value = Input> {
    let shape = prop_oneof![2 => soup(), 2 => mobius(), 3 => grid(), 3 => components(), 2 => slivers()];
    (shape, prop::collection::vec(defect(), 0..6)).prop_map(|(m, d)| apply(m, &d))
}

// ---------------------------------------------------------------------------------------------
// The repair's invariants
// ---------------------------------------------------------------------------------------------

/// The reasons the repair may refuse a file.
fn acceptable_refusal(msg: &str) -> bool {
    !msg.contains("still invalid")
        && ["out of range", "non-finite", "degenerate", "no faces", "empty"]
            .iter()
            .any(|r| msg.contains(r))
}

/// What the input gives with `opts`: the mesh, after checking every invariant of the repair.
fn repaired(input: &Input, opts: &LoadOptions) -> Option<Mesh> {
    let what = &input.kind;
    let m = match Mesh::from_arrays(input.v.clone(), input.f.clone(), opts) {
        Ok(m) => m,
        Err(HarmsegError::InvalidMesh(msg)) => {
            assert!(opts.strict || acceptable_refusal(&msg), "{what}: refused for another reason: {msg}");
            return None;
        }
        Err(e) => panic!("{what}: an error that is not InvalidMesh: {e:?}"),
    };
    let r = m.repairs();
    assert_eq!(m.n_file_faces(), input.f.len(), "{what}: file triangles");
    assert_eq!(m.n_file_vertices(), input.v.len(), "{what}: file vertices");
    // Strict validation accepts the result.
    if let Err(e) = Mesh::new(m.vertices().to_vec(), m.faces().to_vec()) {
        panic!("{what}: the repaired mesh fails strict validation: {e}");
    }
    assert_eq!(r.components, m.n_components(), "{what}: components");
    if opts.strict {
        // Strict mode validates; it neither orients nor counts.
        return Some(m);
    }
    // Orientation: an interior edge runs opposite ways in its two faces, except on the
    // components counted as non-orientable.
    let mut bad_components = std::collections::BTreeSet::new();
    for (e, ef) in m.edges().iter().zip(m.edge_faces()) {
        if ef[1] == harmseg::mesh::NO_FACE {
            continue;
        }
        let dir = |f: usize| {
            let t = m.faces()[f];
            (0..3).any(|s| t[s] == e[0] && t[(s + 1) % 3] == e[1])
        };
        if dir(ef[0]) == dir(ef[1]) {
            bad_components.insert(m.face_component()[ef[0]]);
        }
    }
    assert!(
        bad_components.len() <= r.non_orientable_components,
        "{what}: {} components oriented inconsistently, {} counted non-orientable",
        bad_components.len(),
        r.non_orientable_components
    );
    match m.origin() {
        None => {
            assert!(!r.changed(), "{what}: a report of changes without an origin");
            assert_eq!(m.faces(), &input.f[..], "{what}: no origin, yet other faces");
            assert_eq!(m.vertices().len(), input.v.len());
            for (a, b) in m.vertices().iter().zip(&input.v) {
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{what}: no origin, yet other vertices");
            }
        }
        Some(o) => {
            let bits = |p: [f64; 3]| p.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
            // A collapsed side merges two nearly coincident ends into the first: a file vertex
            // may then sit within COLLAPSE_RATIO of the input's extent from its mesh vertex.
            let extent = input.v.iter().flatten().filter(|c| c.is_finite()).fold(0.0f64, |a, &c| a.max(c.abs()));
            let near = |a: [f64; 3], b: [f64; 3]| {
                bits(a) == bits(b)
                    || (r.collapsed_edges > 0
                        && (0..3).all(|k| (a[k] - b[k]).abs() <= 4.0 * harmseg::mesh::repair::COLLAPSE_RATIO * extent))
            };
            assert_eq!(o.face_to_mesh.len(), input.f.len());
            assert_eq!(o.face_to_file.len(), m.n_faces());
            assert_eq!(o.vertex_to_mesh.len(), input.v.len());
            assert_eq!(o.vertex_to_file.len(), m.n_vertices());
            for (mf, &ff) in o.face_to_file.iter().enumerate() {
                assert_eq!(o.face_to_mesh[ff], mf, "{what}: face maps are not inverse");
                if r.collapsed_edges == 0 {
                    let mut a: Vec<_> = m.faces()[mf].iter().map(|&v| bits(m.vertices()[v])).collect();
                    let mut b: Vec<_> = input.f[ff].iter().map(|&v| bits(input.v[v])).collect();
                    a.sort();
                    b.sort();
                    assert_eq!(a, b, "{what}: mesh face {mf} and file triangle {ff} have other corners");
                } else {
                    for &fv in &input.f[ff] {
                        let pv = input.v[fv];
                        assert!(
                            m.faces()[mf].iter().any(|&v| near(m.vertices()[v], pv)),
                            "{what}: mesh face {mf} and file triangle {ff} have other corners"
                        );
                    }
                }
            }
            for (mv, &fv) in o.vertex_to_file.iter().enumerate() {
                assert_eq!(
                    bits(m.vertices()[mv]),
                    bits(input.v[fv]),
                    "{what}: vertex {mv} and its file vertex {fv}"
                );
            }
            for (fv, &mv) in o.vertex_to_mesh.iter().enumerate() {
                if mv != NONE {
                    assert!(near(m.vertices()[mv], input.v[fv]), "{what}: file vertex {fv} -> mesh vertex {mv}");
                }
            }
            let set_aside = o.face_to_mesh.iter().filter(|&&x| x == NONE).count();
            assert_eq!(
                set_aside,
                r.degenerate_faces + r.duplicate_faces,
                "{what}: set-aside triangles and the report"
            );
            assert_eq!(m.n_faces() + set_aside, input.f.len());
            // Labels: with each mesh face labelled by its own id, a file triangle in the operator
            // gets its face, a set-aside one a face.
            let ids: Vec<usize> = (0..m.n_faces()).collect();
            let lab = m.labels_to_file(&ids);
            assert_eq!(lab.len(), input.f.len(), "{what}: labels_to_file");
            for (ff, &l) in lab.iter().enumerate() {
                assert!(l < m.n_faces(), "{what}: file triangle {ff} gets label {l}");
                if o.face_to_mesh[ff] != NONE {
                    assert_eq!(
                        l, o.face_to_mesh[ff],
                        "{what}: file triangle {ff} does not take its own face's label"
                    );
                }
            }
            // Stroke ids: a file vertex a face uses maps to a mesh vertex.
            for t in m.file_faces() {
                for &v in t {
                    if let Ok(mv) = m.vertex_from_file(v) {
                        assert!(mv < m.n_vertices());
                    }
                }
            }
        }
    }
    // The repaired mesh is its own repair (without welding, which would merge the copies that
    // the splits made).
    let again = Mesh::from_arrays(
        m.vertices().to_vec(),
        m.faces().to_vec(),
        &LoadOptions {
            strict: false,
            weld: false,
        },
    )
    .unwrap_or_else(|e| panic!("{what}: the repaired mesh does not repair: {e}"));
    let ar = again.repairs();
    assert!(
        !ar.changed(),
        "{what}: repairing the repaired mesh changes it again: {ar:?} (first: {r:?})"
    );
    Some(m)
}

proptest! {
    #![proptest_config(cases(4000))]

    /// Repair invariants, default options and without welding; strict mode agrees.
    #[test]
    fn repair_invariants(input in input()) {
        let default = repaired(&input, &LoadOptions::default());
        repaired(&input, &LoadOptions { strict: false, weld: false });
        if let Some(strict) = repaired(&input, &LoadOptions::strict()) {
            // What strict mode accepts, the repair leaves alone, but for needles (strict
            // validation refuses only exactly zero areas), orientation (it does not check it) and
            // pinched vertices: a vertex with two fans that the surface joins elsewhere passes
            // strict validation, which only refuses pieces that meet at nothing but a vertex.
            let d = default.expect("strict accepts what the repair refuses");
            let r = d.repairs();
            prop_assert_eq!(r.duplicate_faces + r.non_manifold_edges + r.unreferenced_vertices, 0, "{:?}", r);
            prop_assert_eq!(strict.n_faces(), input.f.len());
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Segmentation on random strokes
// ---------------------------------------------------------------------------------------------

/// One line per outcome with `HARMSEG_PROP_STATS=1` (for docs/RELIABILITY.md's counts).
fn stat(what: &str) {
    if std::env::var_os("HARMSEG_PROP_STATS").is_some() {
        eprintln!("STAT {what}");
    }
}

fn finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

/// Everything a segmentation returns is finite and addresses the mesh it was asked on.
fn check_seg(what: &str, m: &Mesh, s: &Segmentation) {
    assert_eq!(s.labels.len(), m.n_faces(), "{what}: labels");
    assert_eq!(s.field.len(), m.n_vertices(), "{what}: field");
    assert!(finite(&s.field), "{what}: a non-finite field value");
    for (name, xs) in [
        ("values", &s.values),
        ("radii", &s.radii),
        ("centreness", &s.centreness),
        ("concavity", &s.concavity),
        ("score", &s.score),
    ] {
        assert!(finite(xs), "{what}: a non-finite {name}: {xs:?}");
        assert_eq!(xs.len(), s.values.len(), "{what}: {name} has another length than values");
    }
    assert!(
        s.chosen < s.values.len(),
        "{what}: chosen {} of {} candidates",
        s.chosen,
        s.values.len()
    );
    for line in &s.cut {
        assert!(line.value.is_finite() && line.length.is_finite(), "{what}: a non-finite cut line");
        assert!(line.points.iter().all(|p| finite(p)), "{what}: a non-finite cut point");
        assert!(line.faces.iter().all(|&f| f < m.n_faces()), "{what}: a cut line face out of range");
    }
    if let Some(r) = &s.refinement {
        assert!(finite(&r.field), "{what}: a non-finite refined field");
        assert_eq!(r.original_labels.len(), m.n_faces());
        assert!(r.mesh.vertices().iter().all(|p| finite(p)), "{what}: a non-finite refined vertex");
    }
    let n_parts = s.labels.iter().max().map_or(0, |x| x + 1);
    let mut used = vec![false; n_parts];
    for &l in &s.labels {
        used[l] = true;
    }
    assert!(used.iter().all(|&u| u), "{what}: labels are not contiguous");
    assert_eq!(m.labels_to_file(&s.labels).len(), m.n_file_faces());
}

/// The Segmenter's known misfire (segment.rs, see [`segmenter_region_bow_tie`]): a stroke that
/// starts where two pieces of one part touch at a vertex gets InvalidMesh about that vertex. It
/// is a typed error, not a crash; counted apart, and allowed until segment.rs is fixed.
fn known_region_bow_tie(e: &HarmsegError) -> bool {
    matches!(e, HarmsegError::InvalidMesh(m) if m.contains("non-manifold: pieces of the surface meet only at this vertex"))
}

/// The errors a stroke may get.
fn typed_stroke_error(what: &str, e: &HarmsegError) {
    assert!(
        matches!(e, HarmsegError::InvalidStroke(_) | HarmsegError::Failed(_)),
        "{what}: an error of an unexpected kind: {e:?}"
    );
    assert!(!e.to_string().is_empty());
}

#[derive(Debug, Clone)]
struct Setup {
    kind: WeightKind,
    formulation: Formulation,
    n_isolines: usize,
    exclude_ends: bool,
    boundary: Boundary,
}

fn setup() -> impl Strategy<Value = Setup> {
    let kind = prop_oneof![
        3 => Just(WeightKind::default()),
        1 => Just(WeightKind::Cotangent),
        1 => Just(WeightKind::Uniform),
        1 => (0.0f64..=1.0).prop_map(|sigma| WeightKind::Concavity { sigma }),
    ];
    let formulation = prop_oneof![3 => Just(Formulation::default()), 1 => Just(Formulation::Dirichlet), 1 => (1.0f64..1e6).prop_map(|weight| Formulation::LeastSquares { weight })];
    let boundary = prop_oneof![
        6 => Just(Boundary::AsCut),
        1 => (0usize..3, 0.0f64..=1.0, 0.0f64..4.0).prop_map(|(levels, eta, lambda)| Boundary::Optimize { levels, eta, lambda }),
        1 => Just(Boundary::Exact),
        1 => (0.0f64..4.0, 0.1f64..5.0, 0.0f64..5.0).prop_map(|(lambda, band, reach)| Boundary::Snap(SnapParams { lambda, band, reach, ..SnapParams::default() })),
    ];
    (kind, formulation, 1usize..24, any::<bool>(), boundary).prop_map(|(kind, formulation, n_isolines, exclude_ends, boundary)| Setup {
        kind,
        formulation,
        n_isolines,
        exclude_ends,
        boundary,
    })
}

impl Setup {
    fn params(&self) -> Params {
        Params {
            kind: self.kind,
            formulation: self.formulation,
            n_isolines: self.n_isolines,
            exclude_ends: self.exclude_ends,
            ..Params::default()
        }
    }
}

/// A stroke as file vertex ids: 2 to 4 ids, mostly in range.
fn stroke() -> impl Strategy<Value = Vec<usize>> {
    prop::collection::vec(any::<usize>(), 2..5)
}

/// A stroke's ids into the range of `n` file vertices (the occasional id past it stays).
fn in_range(stroke: &[usize], n: usize) -> Vec<usize> {
    stroke.iter().map(|&x| if x % 17 == 0 { n + x % 3 } else { x % n.max(1) }).collect()
}

/// Two file vertices far apart on the same component: the stroke a user would draw.
fn far_stroke(m: &Mesh, pick: usize) -> Option<Vec<usize>> {
    let comp = m.vertex_component();
    let n = m.n_vertices();
    let a = pick % n;
    let b = (0..n).filter(|&b| comp[b] == comp[a] && b != a).max_by(|&x, &y| {
        let d = |v: usize| harmseg::mesh::norm_of(m.vertices()[v], m.vertices()[a]);
        d(x).total_cmp(&d(y))
    })?;
    Some(vec![m.vertex_to_file(a), m.vertex_to_file(b)])
}

proptest! {
    #![proptest_config(cases(1500))]

    /// `segment` and `harmonic_field` on random strokes.
    #[test]
    fn segment_random_strokes(input in input(), setup in setup(), strokes in prop::collection::vec(stroke(), 1..3), pick in any::<usize>()) {
        let Some(m) = repaired(&input, &LoadOptions::default()) else {
            stat("segment input refused");
            return Ok(());
        };
        let m = Arc::new(m);
        let what = &input.kind;
        let mut all: Vec<Vec<usize>> = strokes.iter().map(|s| in_range(s, m.n_file_vertices())).collect();
        if pick % 2 == 0 {
            if let Some(s) = far_stroke(&m, pick) {
                all.insert(0, s);
                all.truncate(1 + pick % 2);
            }
        }
        let strokes = match m.strokes_from_file(&all) {
            Ok(s) => s,
            Err(e) => {
                stat("segment stroke dropped vertex");
                typed_stroke_error(what, &e);
                return Ok(());
            }
        };
        let params = setup.params();
        match segment(&m, &strokes, &params) {
            Ok(s) => {
                stat("segment ok");
                check_seg(what, &m, &s);
                prop_assert!(s.labels.iter().all(|&l| l <= 1));
                // The boundary of a whole-mesh cut, optimized or split exactly.
                match setup.boundary {
                    Boundary::Optimize { levels, eta, lambda } => match s.optimize_boundary(levels, eta, lambda) {
                        Ok(r) => prop_assert!(finite(&r.field) && r.original_labels.len() == m.n_faces()),
                        Err(e) => typed_stroke_error(what, &e),
                    },
                    Boundary::Exact => match s.split_exact() {
                        Ok(r) => prop_assert!(finite(&r.field) && r.original_labels.len() == m.n_faces()),
                        Err(e) => typed_stroke_error(what, &e),
                    },
                    // The snapping cut of the whole-mesh cut, on its own field and level.
                    Boundary::Snap(p) => {
                        let h = p.band / (params.n_isolines + 1) as f64;
                        let input = CutInput::new(strokes.clone());
                        match harmseg::cut::snap::snap_cut(&m, &s.field, s.values[s.chosen], h, &input, &p) {
                            Ok(side) => prop_assert!(side.len() == m.n_faces()),
                            Err(e) => typed_stroke_error(what, &e),
                        }
                    }
                    Boundary::AsCut => {}
                }
            }
            Err(e) => {
                stat(&format!("segment err {}", e.to_string().split(':').next().unwrap_or("")));
                typed_stroke_error(what, &e)
            }
        }
        match harmonic_field(&m, &strokes, setup.kind, setup.formulation) {
            Ok(u) => prop_assert!(u.len() == m.n_vertices() && finite(&u), "{}: harmonic_field", what),
            Err(e) => typed_stroke_error(what, &e),
        }
    }

    /// The Segmenter: 1 to 4 strokes in turn (propose, then add_stroke), every boundary mode,
    /// undo and redo; a result or a typed error each time, the state consistent throughout.
    #[test]
    fn segmenter_random_strokes(input in input(), setup in setup(), strokes in prop::collection::vec((stroke(), any::<bool>()), 1..5), pick in any::<usize>()) {
        segmenter_case(&input, &setup, &strokes, pick)?;
    }
}

/// The body of `segmenter_random_strokes` (also replayed by the regressions below).
fn segmenter_case(input: &Input, setup: &Setup, strokes: &[(Vec<usize>, bool)], pick: usize) -> Result<(), TestCaseError> {
    let Some(m) = repaired(input, &LoadOptions::default()) else {
        return Ok(());
    };
    let m = Arc::new(m);
    let what = &input.kind;
    let mut seg = Segmenter::new(m.clone(), setup.params()).expect("valid parameters");
    seg.boundary = setup.boundary;
    let mut list: Vec<(Vec<usize>, bool)> = strokes.iter().map(|(s, u)| (in_range(s, m.n_file_vertices()), *u)).collect();
    if let Some(s) = far_stroke(&m, pick) {
        list.insert(0, (s, false));
    }
    let mut accepted = 0;
    for (file_stroke, undo) in &list {
        let stroke = match m.strokes_from_file(std::slice::from_ref(file_stroke)) {
            Ok(mut s) => s.remove(0),
            Err(e) => {
                typed_stroke_error(what, &e);
                continue;
            }
        };
        match seg.propose(std::slice::from_ref(&stroke)) {
            Ok(p) => check_seg(what, &m, &p),
            Err(e) if known_region_bow_tie(&e) => stat("segmenter known region bow tie"),
            Err(e) => typed_stroke_error(what, &e),
        }
        match seg.add_stroke(&stroke) {
            Ok(s) => {
                stat("segmenter ok");
                check_seg(what, &m, &s);
                accepted += 1;
                prop_assert_eq!(seg.labels(), &s.labels[..]);
                prop_assert_eq!(seg.n_parts(), s.labels.iter().max().unwrap() + 1);
                if *undo {
                    prop_assert!(seg.undo());
                    prop_assert!(seg.redo());
                    prop_assert_eq!(seg.labels(), &s.labels[..]);
                }
            }
            Err(e) if known_region_bow_tie(&e) => {}
            Err(e) => {
                stat(&format!("segmenter err {}", e.to_string().split(':').next().unwrap_or("")));
                typed_stroke_error(what, &e)
            }
        }
        prop_assert_eq!(seg.labels().len(), m.n_faces());
        prop_assert_eq!(m.labels_to_file(seg.labels()).len(), m.n_file_faces());
    }
    prop_assert_eq!(seg.cuts().len(), accepted);
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Fixed cases: one of each shape that must load and segment
// ---------------------------------------------------------------------------------------------

/// A Möbius strip loads (one non-orientable component, left as it is).
#[test]
fn mobius_strip_loads_and_is_counted() {
    let m = repaired(&mobius_fixed(), &LoadOptions::default()).expect("a Möbius strip loads");
    assert_eq!(m.repairs().non_orientable_components, 1, "{:?}", m.repairs());
}

fn mobius_fixed() -> Input {
    let k = 12;
    let mut v = Vec::new();
    for i in 0..k {
        let t = 2.0 * PI * i as f64 / k as f64;
        let a = t / 2.0;
        let w = [a.cos() * t.cos() * 0.3, a.cos() * t.sin() * 0.3, a.sin() * 0.3];
        v.push([t.cos() + w[0], t.sin() + w[1], w[2]]);
        v.push([t.cos() - w[0], t.sin() - w[1], -w[2]]);
    }
    let mut f = Vec::new();
    for i in 0..k {
        let (a0, b0) = (2 * i, 2 * i + 1);
        let (a1, b1) = if i + 1 < k { (2 * i + 2, 2 * i + 3) } else { (1, 0) };
        f.push([a0, b0, a1]);
        f.push([b0, b1, a1]);
    }
    Input {
        kind: "mobius fixed".into(),
        v,
        f,
    }
}

/// Every part of the report is exercised by the generators (a generator that stopped making a
/// defect would leave that repair untested): run a fixed sample and count.
#[test]
fn generators_cover_every_repair() {
    let mut runner = proptest::test_runner::TestRunner::new(cases(1));
    let strategy = input();
    let mut seen: HashMap<&'static str, usize> = HashMap::new();
    for _ in 0..600 {
        let input = strategy.new_tree(&mut runner).unwrap().current();
        if let Ok(m) = Mesh::from_arrays(input.v, input.f, &LoadOptions::default()) {
            for (name, n) in m.repairs().entries() {
                if n > 0 {
                    *seen.entry(name).or_default() += 1;
                }
            }
        } else {
            *seen.entry("refused").or_default() += 1;
        }
    }
    for name in [
        "welded_vertices",
        "unreferenced_vertices",
        "degenerate_faces",
        "duplicate_faces",
        "non_manifold_edges",
        "non_manifold_vertices",
        "flipped_faces",
        "non_orientable_components",
        "refused",
    ] {
        assert!(
            seen.get(name).copied().unwrap_or(0) >= 5,
            "the generators rarely make '{name}': {seen:?}"
        );
    }
    eprintln!("prop_meshes: repairs seen in 600 generated inputs: {seen:?}");
}

/// Found by `repair_invariants`: five overlapping triangles in a plane where edge (2, 3) has three
/// faces. Detaching the third face's corners at that edge used to leave it joined to its
/// neighbour at one end of another edge only, a vertex shared without the edge: "the repaired
/// mesh is still invalid: vertex 1 is non-manifold".
#[test]
fn regression_edge_split_leaves_no_bow_tie() {
    let v = vec![
        [0.0, 0.0, 0.0],
        [0.0, 0.0, -0.5],
        [0.0, 0.0, 0.5],
        [0.0, 0.5, 0.0],
        [0.0, 0.5, -0.5],
    ];
    let f = vec![[3, 4, 2], [1, 4, 3], [2, 0, 3], [2, 3, 1], [2, 4, 1]];
    let input = Input {
        kind: "regression soup".into(),
        v,
        f,
    };
    let m = repaired(&input, &LoadOptions::default()).expect("the soup loads");
    assert!(m.repairs().non_manifold_edges >= 1, "{:?}", m.repairs());
    assert_eq!(m.n_faces(), 5);
    // The same defect inside a closed octahedron, with a cone on the vertex it pinches.
    let (mut v, mut f) = octahedron();
    v.push([0.0, 0.0, 0.0]);
    f.push([0, 2, 6]);
    f.push([2, 0, 6]);
    let input = Input {
        kind: "octahedron with a fin".into(),
        v,
        f,
    };
    repaired(&input, &LoadOptions::default()).expect("the octahedron with fins loads");
}

/// Found by `segmenter_random_strokes`; the bug is in segment.rs (`Segmenter::propose_with`),
/// which this test file's owner does not edit: after a first cut, part 1 is faces 2 and 7, which
/// touch only at vertex 8. A stroke from 8 to 2 seeds the region with every face of part 1 at
/// vertex 8, so the region's submesh is a bow tie and `Mesh::new` refuses it: InvalidMesh("vertex
/// 3 is non-manifold: pieces of the surface meet only at this vertex"), about a vertex of a
/// submesh the user never sees. Expected: the piece that holds the stroke (face 7) is cut, or an
/// InvalidStroke that says the stroke starts where two pieces touch. Fixed: the region grows
/// from one face, the piece that also holds the stroke's end.
#[test]
fn segmenter_region_bow_tie() {
    let v = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [2.0, 1.0, 0.0],
        [0.0, 2.0, 0.0],
        [1.0, 2.0, 0.0],
        [2.0, 2.0, 0.0],
        [0.0, 3.0, 0.0],
        [1.0, 3.0, 0.0],
        [2.0, 3.0, 0.0],
        [2.110142589902782, 0.8833333333333333, 0.050000000000000044],
        [-1.3747189377274893, -1.5, 0.5],
    ];
    let f = vec![
        [1, 5, 4],
        [3, 7, 6],
        [4, 5, 8],
        [0, 4, 3],
        [5, 4, 12],
        [6, 10, 9],
        [6, 7, 10],
        [1, 2, 5],
        [4, 8, 7],
        [7, 11, 10],
        [6, 10, 6],
    ];
    let m = Arc::new(Mesh::from_arrays(v, f, &LoadOptions::default()).unwrap());
    let params = Params {
        kind: WeightKind::Cotangent,
        n_isolines: 1,
        ..Params::default()
    };
    let mut seg = Segmenter::new(m.clone(), params).unwrap();
    // The isoline's labels (the snapping cut may move this tiny mesh's first cut).
    seg.boundary = Boundary::AsCut;
    let first = m.strokes_from_file(&[vec![5, 4]]).unwrap();
    seg.add_stroke(&first[0]).expect("the first cut");
    assert_eq!(seg.labels(), &[0, 0, 1, 0, 0, 0, 0, 1, 0, 0]);
    let second = m.strokes_from_file(&[vec![5, 2]]).unwrap();
    match seg.propose(&second) {
        Ok(s) => check_seg("bow tie region", &m, &s),
        Err(e) => assert!(!known_region_bow_tie(&e), "{e}"),
    }
}

/// Found by `segmenter_random_strokes` in a longer run (`HARMSEG_PROP_CASES=5`); the bug is in
/// segment.rs / refine.rs (the exact split, `Boundary::Exact`), which this file's owner does not
/// edit: after the split's labels are carried back to the original faces by majority of area, a
/// part's label can vanish, so the Segmenter's labels are no longer contiguous (0..n_parts with
/// one missing). Fixed: such a cut is refused (Failed) before it is proposed.
#[test]
fn segmenter_exact_split_labels_contiguous() {
    let input = Input {
        kind: "soup with a fin".into(),
        v: vec![
            [-0.5, -0.5, -1.5],
            [0.0, 1.0, 0.7182735915809706],
            [-1.0, 0.0, 0.6120447911889142],
            [0.5, 0.5777881293344355, -1.5],
            [-0.9833333333333334, -0.016666666666666663, 0.10802986079260946],
        ],
        f: vec![
            [0, 0, 0],
            [0, 0, 0],
            [1, 0, 2],
            [0, 0, 0],
            [0, 0, 0],
            [0, 0, 0],
            [0, 0, 0],
            [0, 0, 0],
            [0, 0, 0],
            [2, 2, 0],
            [0, 1, 3],
            [2, 3, 0],
            [0, 0, 0],
            [0, 0, 0],
            [1, 3, 2],
            [2, 2, 4],
        ],
    };
    let setup = Setup {
        kind: WeightKind::Concavity { sigma: 0.5 },
        formulation: Formulation::Dirichlet,
        n_isolines: 2,
        exclude_ends: true,
        boundary: Boundary::Exact,
    };
    let strokes = vec![
        (
            vec![9756357470207630344, 8284457710797305667, 1395007187974175932, 3807858953771762494],
            true,
        ),
        (
            vec![9537699302738082284, 13840107895262567395, 280876834138731926, 15194045719872820613],
            true,
        ),
        (vec![12485001268299201361, 5968889675885887163, 10189856247458545672], true),
        (vec![14908730513631718921, 10467987733276889914, 3641461534772189762], false),
    ];
    segmenter_case(&input, &setup, &strokes, 16969557684135246853).unwrap();
}
