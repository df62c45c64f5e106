//! Repair on load (crate::repair): one generated mesh per defect, checking the repair counts,
//! that the result is a valid manifold mesh, that strict mode refuses the defect, and that labels
//! map back to the file's triangles.

use harmseg::mesh::NONE;
use harmseg::{HarmsegError, LoadOptions, Mesh, Params, Segmenter};
use std::sync::Arc;

type V = Vec<[f64; 3]>;
type F = Vec<[usize; 3]>;

/// A closed octahedron, consistently oriented (outward).
fn octahedron() -> (V, F) {
    let v = vec![[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
    let f = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
    (v, f)
}

fn shifted((v, f): (V, F), dx: f64, base: usize) -> (V, F) {
    (v.iter().map(|p| [p[0] + dx, p[1], p[2]]).collect(), f.iter().map(|t| t.map(|i| i + base)).collect())
}

/// Signed volume: positive for an outward-oriented closed surface.
fn volume(m: &Mesh) -> f64 {
    let v = m.vertices();
    m.faces()
        .iter()
        .map(|t| {
            let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
            (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0
        })
        .sum()
}

fn repaired(v: V, f: F) -> Mesh {
    Mesh::from_arrays(v, f, &LoadOptions::default()).expect("the repair gives a mesh")
}

fn refused(v: V, f: F, needle: &str) {
    match Mesh::from_arrays(v, f, &LoadOptions::strict()) {
        Err(HarmsegError::InvalidMesh(m)) => assert!(m.contains(needle), "strict message '{m}' lacks '{needle}'"),
        other => panic!("strict mode accepted a defect ({needle}): {other:?}"),
    }
}

/// Every file triangle maps to a face with its vertices, or is set aside.
fn check_maps(m: &Mesh) {
    let o = m.origin().expect("a repaired mesh keeps its origin");
    assert_eq!(o.face_to_mesh.len(), o.file_faces.len());
    for (ff, &mf) in o.face_to_mesh.iter().enumerate() {
        if mf != NONE {
            assert_eq!(o.face_to_file[mf], ff);
            // Corners equal, or within a collapsed side's length (1e-12 here) of each other.
            for &fv in &o.file_faces[ff] {
                let p = o.file_vertices[fv];
                let hit = m.faces()[mf].iter().any(|&v| (0..3).all(|k| (m.vertices()[v][k] - p[k]).abs() <= 1e-12));
                assert!(hit, "file triangle {ff} and mesh face {mf} have other corners");
            }
        }
    }
    for (mv, &fv) in o.vertex_to_file.iter().enumerate() {
        assert_eq!(m.vertices()[mv], o.file_vertices[fv]);
    }
}

#[test]
fn clean_mesh_is_left_as_is() {
    let (v, f) = octahedron();
    let m = repaired(v.clone(), f.clone());
    assert!(m.origin().is_none(), "nothing to repair: no origin");
    assert_eq!((m.vertices(), m.faces()), (&v[..], &f[..]));
    assert!(!m.repairs().changed());
    assert_eq!(m.repairs().components, 1);
}

#[test]
fn unreferenced_vertices_are_dropped() {
    let (mut v, f) = octahedron();
    v.insert(2, [9.0, 9.0, 9.0]);
    let f: F = f.iter().map(|t| t.map(|i| if i >= 2 { i + 1 } else { i })).collect();
    refused(v.clone(), f.clone(), "unreferenced");
    let m = repaired(v, f);
    let r = m.repairs();
    assert_eq!((r.unreferenced_vertices, m.n_vertices(), m.n_file_vertices()), (1, 6, 7));
    assert!(m.vertex_from_file(2).is_err(), "a dropped vertex is no stroke end");
    assert_eq!(m.vertex_from_file(3).unwrap(), 2);
    check_maps(&m);
}

#[test]
fn duplicate_faces_after_triangulation_are_set_aside_and_labelled_as_their_twin() {
    let (v, mut f) = octahedron();
    f.push([4, 0, 2]); // face 0 again, rotated
    f.push([4, 2, 0]); // and reversed
    refused(v.clone(), f.clone(), "duplicates");
    let m = repaired(v, f);
    assert_eq!(m.repairs().duplicate_faces, 2);
    assert_eq!((m.n_faces(), m.n_file_faces()), (8, 10));
    let labels: Vec<usize> = (0..8).collect();
    let file = m.labels_to_file(&labels);
    assert_eq!(file.len(), 10);
    assert_eq!(&file[..8], &labels[..]);
    assert_eq!(&file[8..], &[0, 0], "a duplicate takes its twin's label");
    check_maps(&m);
}

#[test]
fn zero_area_and_needle_faces_stay_out_of_the_operator_and_take_a_neighbours_label() {
    let (mut v, mut f) = octahedron();
    // A vertex in the middle of edge (0, 2) and the zero-area triangle (0, 6, 2) along it, plus a
    // needle next to vertex 4.
    v.push([0.5, 0.5, 0.0]);
    f.push([0, 6, 2]);
    v.push([0.0, 0.0, 1.0 + 1e-13]);
    f.push([4, 7, 0]);
    refused(v.clone(), f.clone(), "zero area");
    let m = repaired(v, f);
    assert_eq!(m.repairs().degenerate_faces, 2);
    assert_eq!(m.n_faces(), 8);
    assert!(harmseg::mesh::face_areas(&m).iter().all(|&a| a > 1e-6));
    let labels: Vec<usize> = (0..8).map(|x| x + 10).collect();
    let file = m.labels_to_file(&labels);
    // (0, 6, 2) shares vertices 0 and 2 with faces 0 and 4: the lower id wins the tie.
    assert_eq!(file[8], 10);
    // (4, 7, 0) shares 4 and 0 with face 0 and 3; face 0 has the lower id.
    assert_eq!(file[9], 10);
    check_maps(&m);
}

#[test]
fn non_manifold_vertex_is_split_into_one_copy_per_fan() {
    // Two octahedra touching at one vertex: (1,0,0) of the first is (-1,0,0) of the second.
    let a = octahedron();
    let (bv, bf) = shifted(octahedron(), 2.0, 6);
    let mut v = a.0.clone();
    v.extend(bv);
    let mut f = a.1.clone();
    // Vertex 7 of b is (1,0,0): use vertex 0 instead (no weld needed).
    f.extend(bf.iter().map(|t| t.map(|i| if i == 7 { 0 } else { i })));
    v.remove(7);
    let f: F = f.iter().map(|t| t.map(|i| if i > 7 { i - 1 } else { i })).collect();
    refused(v.clone(), f.clone(), "non-manifold");
    let m = repaired(v, f);
    let r = m.repairs();
    assert_eq!((r.non_manifold_vertices, r.components), (1, 2));
    assert_eq!(m.n_vertices(), 12);
    check_maps(&m);
    // The first copy keeps the file id for strokes.
    assert_eq!(m.vertex_from_file(0).unwrap(), 0);
}

#[test]
fn non_manifold_edge_is_split_into_manifold_sheets() {
    // An octahedron with a fin: a third triangle on edge (0, 2).
    let (mut v, mut f) = octahedron();
    v.push([1.5, 1.5, 0.0]);
    f.push([0, 2, 6]);
    refused(v.clone(), f.clone(), "non-manifold");
    let m = repaired(v, f);
    let r = m.repairs();
    assert_eq!(r.non_manifold_edges, 1);
    assert_eq!(m.n_faces(), 9, "no triangle is dropped");
    // The octahedron stays closed; the fin becomes its own sheet.
    assert_eq!(r.components, 2);
    assert_eq!(m.n_boundary_edges(), 3);
    check_maps(&m);
}

#[test]
fn inconsistent_orientation_is_flipped_to_the_majority() {
    let (v, mut f) = octahedron();
    f[3].swap(0, 1);
    f[6].swap(1, 2);
    let m = repaired(v, f);
    assert_eq!(m.repairs().flipped_faces, 2);
    assert!((volume(&m) - 4.0 / 3.0).abs() < 1e-12, "outward again: volume {}", volume(&m));
}

#[test]
fn mobius_strip_is_kept_and_reported_non_orientable() {
    let n = 12;
    let mut v = Vec::new();
    for i in 0..n {
        let t = std::f64::consts::TAU * i as f64 / n as f64;
        for s in [-0.3, 0.3] {
            let r = 1.0 + s * (t / 2.0).cos();
            v.push([r * t.cos(), r * t.sin(), s * (t / 2.0).sin()]);
        }
    }
    let mut f = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * i + 1);
        let (c, d) = if i + 1 < n { (2 * i + 2, 2 * i + 3) } else { (1, 0) }; // the half twist
        f.push([a, c, b]);
        f.push([b, c, d]);
    }
    let m = repaired(v, f);
    assert_eq!(m.repairs().non_orientable_components, 1);
    assert_eq!(m.n_faces(), 2 * n);
}

#[test]
fn welding_is_an_option() {
    // The octahedron as a triangle soup (as STL stores it).
    let (v, f) = octahedron();
    let soup_v: V = f.iter().flat_map(|t| t.map(|i| v[i])).collect();
    let soup_f: F = (0..f.len()).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
    let m = repaired(soup_v.clone(), soup_f.clone());
    assert_eq!((m.repairs().welded_vertices, m.n_vertices(), m.n_components()), (18, 6, 1));
    let kept = Mesh::from_arrays(soup_v, soup_f, &LoadOptions { strict: false, weld: false }).unwrap();
    assert_eq!((kept.n_vertices(), kept.n_components()), (24, 8));
}

#[test]
fn point_cloud_and_bad_input_get_clear_errors() {
    let e = Mesh::from_arrays(vec![[0.0; 3], [1.0, 0.0, 0.0]], vec![], &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("no faces"), "{e}");
    let e = Mesh::from_arrays(vec![[0.0; 3]; 3], vec![[0, 1, 3]], &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("out of range"), "{e}");
    let e = Mesh::from_arrays(vec![[0.0; 3], [1.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0]], vec![[0, 1, 2]], &LoadOptions::default())
        .unwrap_err();
    assert!(e.to_string().contains("non-finite"), "{e}");
    let e = Mesh::from_arrays(vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], vec![[0, 1, 2]], &LoadOptions::default())
        .unwrap_err();
    assert!(e.to_string().contains("degenerate"), "{e}");
}

#[test]
fn a_stroke_cuts_its_own_component_and_the_others_keep_their_part() {
    // Two tubes side by side; the stroke runs along the second.
    let a = harmseg::mesh::shapes::tube(16, 24, 4.0, true, |_| 1.0);
    let b = harmseg::mesh::shapes::tube(16, 24, 4.0, true, |_| 1.0);
    let na = a.n_vertices();
    let mut v: V = a.vertices().to_vec();
    v.extend(b.vertices().iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut f: F = a.faces().to_vec();
    f.extend(b.faces().iter().map(|t| t.map(|i| i + na)));
    let m = Arc::new(repaired(v, f));
    assert_eq!(m.repairs().components, 2);
    let (lo, hi) = {
        let vs = m.vertices();
        let mut ids: Vec<usize> = (na..m.n_vertices()).collect();
        ids.sort_by(|&x, &y| vs[x][2].total_cmp(&vs[y][2]));
        (ids[0], ids[ids.len() - 1])
    };
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.add_stroke(&[lo, hi]).unwrap();
    let labels = s.labels();
    let nfa = a.n_faces();
    assert!(labels[..nfa].iter().all(|&l| l == 0), "the other component keeps its part");
    assert!(labels[nfa..].contains(&1) && labels[nfa..].contains(&0), "the stroke's component is cut");
    // A stroke from one component to the other is refused with a typed error.
    let e = s.propose(&[vec![0, hi]]).unwrap_err();
    assert!(matches!(e, HarmsegError::InvalidStroke(_)), "{e}");
}

#[test]
fn needles_with_nearly_coincident_ends_are_collapsed_not_cut_out() {
    // The octahedron with its top vertex 4 doubled as 6 (1e-13 above it) for faces 2 and 3, and
    // two needles (4, 1, 6) and (0, 4, 6) closing the slit between the copies: what rounding in a
    // generator leaves.
    let (mut v, mut f) = octahedron();
    v.push([0.0, 0.0, 1.0 + 1e-13]);
    f[2] = [1, 3, 6];
    f[3] = [3, 0, 6];
    f.push([4, 1, 6]);
    f.push([0, 4, 6]);
    let m = repaired(v, f);
    let r = m.repairs();
    assert_eq!((r.collapsed_edges, r.degenerate_faces), (1, 2), "{r}");
    assert_eq!((m.n_vertices(), m.n_faces(), m.n_boundary_edges(), r.non_manifold_vertices), (6, 8, 0, 0));
    assert_eq!(m.vertex_from_file(6).unwrap(), m.vertex_from_file(4).unwrap());
    check_maps(&m);
}

/// `Mesh::vertex_faces` against a brute-force scan of the faces: every vertex of a capped tube
/// (interior, rim and cap centre vertices) and of a grid plane (corners, border, interior).
#[test]
fn vertex_faces_are_the_faces_that_use_the_vertex() {
    use harmseg::mesh::shapes::{grid_plane, tube};
    for m in [tube(12, 9, 2.0, true, |_| 1.0), grid_plane(5, 4, 1.0, 1.0)] {
        for v in 0..m.n_vertices() {
            let brute: Vec<usize> = (0..m.n_faces()).filter(|&f| m.faces()[f].contains(&v)).collect();
            assert_eq!(m.vertex_faces(v), brute, "vertex {v}");
        }
    }
    let g = grid_plane(5, 4, 1.0, 1.0);
    assert_eq!(g.vertex_faces(6 + 1).len(), 6, "an interior grid vertex has six triangles");
}
