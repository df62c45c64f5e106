//! Previews from a coarse proxy (issue 18, item 2): the proxy's map and prolongation, and what a
//! preview may and may not be next to the exact proposal.

mod common;

use harmseg::field::Proxy;
use harmseg::mesh::shapes::{midpoint_subdivide, tube};
use harmseg::{CutInput, Mesh, Params, Segmenter};
use std::sync::Arc;

/// A tube with a neck at z = 2 (24 x 60 rings), subdivided once: 5.8k vertices.
fn necked() -> Arc<Mesh> {
    let m = tube(24, 60, 4.0, true, |z| 1.0 - 0.55 * (-((z - 2.0) / 0.35).powi(2)).exp());
    Arc::new(midpoint_subdivide(&m))
}

/// The apexes of [`necked`] (the base tube's ids survive the subdivision).
fn apexes() -> (usize, usize) {
    let n = 24 * 61;
    (n, n + 1)
}

fn agreement(a: &[usize], b: &[usize]) -> f64 {
    a.iter().zip(b).filter(|(x, y)| x == y).count() as f64 / a.len() as f64
}

#[test]
fn the_proxys_map_sends_every_vertex_to_a_proxy_vertex_of_its_own_cell() {
    let mut meshes = vec![("necked tube", necked()), ("two components", Arc::new(common::two_components().0))];
    if let Some(root) = common::psb("the_proxys_map_sends_every_vertex_to_a_proxy_vertex_of_its_own_cell") {
        meshes.push(("PSB 161", Arc::new(Mesh::load(root.join("off/161.off")).unwrap())));
    }
    for (name, m) in meshes {
        for target in [50, 400, 2000] {
            let p = Proxy::build(&m, target).unwrap();
            let np = p.mesh().n_vertices();
            assert_eq!(p.map().len(), m.n_vertices(), "{name}: one entry per vertex");
            assert!(p.map().iter().all(|&q| (q as usize) < np), "{name}: a map entry out of the proxy");
            // Every proxy vertex is some vertex's image, and sits at the centroid of the vertices
            // that map to it (its cell; a cell given to a neighbour moves no proxy vertex, so
            // allow those a distance of a cell).
            let mut hit = vec![0usize; np];
            let mut sum = vec![[0.0f64; 3]; np];
            for (v, &q) in p.map().iter().enumerate() {
                hit[q as usize] += 1;
                for k in 0..3 {
                    sum[q as usize][k] += m.vertices()[v][k];
                }
            }
            assert!(hit.iter().all(|&h| h > 0), "{name}: a proxy vertex no vertex maps to");
            let exact = (0..np)
                .filter(|&q| {
                    let c = sum[q].map(|x| x / hit[q] as f64);
                    let pq = p.mesh().vertices()[q];
                    (0..3).all(|k| (c[k] - pq[k]).abs() < 1e-9 * (1.0 + pq[k].abs()))
                })
                .count();
            assert!(exact * 10 >= np * 9, "{name} at {target}: only {exact} of {np} proxy vertices at their cell's centroid");
            // Components never merge or split: a vertex maps into the proxy component of its own.
            assert_eq!(p.mesh().n_components(), m.n_components(), "{name} at {target}");
            // About the asked size (within a factor of 3 either way, or all vertices).
            assert!(np * 3 >= target.min(m.n_vertices()) && np <= 3 * target, "{name}: {np} proxy vertices for {target}");
        }
    }
}

#[test]
fn a_proxy_builds_on_every_psb_model_and_keeps_its_pieces() {
    let Some(root) = common::psb("a_proxy_builds_on_every_psb_model_and_keeps_its_pieces") else { return };
    let ids = harmseg::eval::benchmark::model_ids(&root).unwrap();
    assert!(ids.len() >= 50, "{} models", ids.len());
    for id in ids {
        let m = Mesh::load(root.join(format!("off/{id}.off"))).unwrap();
        for target in [500, 2000] {
            let p = Proxy::build(&m, target).unwrap_or_else(|e| panic!("model {id} at {target}: {e}"));
            let np = p.mesh().n_vertices();
            assert_eq!(p.map().len(), m.n_vertices());
            assert!(p.map().iter().all(|&q| (q as usize) < np), "model {id}");
            assert_eq!(p.mesh().n_components(), m.n_components(), "model {id} at {target}");
        }
    }
}

#[test]
fn the_prolonged_field_of_a_linear_function_is_within_a_cell_of_it() {
    let m = necked();
    let p = Proxy::build(&m, 600).unwrap();
    // u = z on the proxy, prolonged: inverse-distance weights of nearby proxy vertices can be off
    // by at most the distance to the farthest of them, a few cells.
    let u: Vec<f64> = p.mesh().vertices().iter().map(|v| v[2]).collect();
    let fine = p.prolong(&u);
    let cell = (4.0 * std::f64::consts::TAU / 600.0).sqrt();
    let worst = fine.iter().zip(m.vertices()).map(|(a, v)| (a - v[2]).abs()).fold(0.0, f64::max);
    assert!(worst < 2.0 * cell, "prolonged z is off by {worst} (cell {cell})");
    // A constant stays exactly constant (the weights sum to 1).
    let ones = p.prolong(&vec![1.0; p.mesh().n_vertices()]);
    assert!(ones.iter().all(|x| (x - 1.0).abs() < 1e-6));
}

#[test]
fn a_preview_has_the_exact_proposals_strokes_and_marks_and_agrees_with_it() {
    let m = necked();
    let (bottom, top) = apexes();
    let inside = vec![vec![m.nearest_vertex([1.0, 0.0, 3.0])]];
    let outside = vec![vec![m.nearest_vertex([-1.0, 0.0, 1.0])]];
    for input in [
        CutInput::new(vec![vec![top, bottom]]),
        CutInput::new(vec![vec![top, bottom]]).with_marks(inside.clone(), outside.clone()),
    ] {
        let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
        s.set_preview(0, 500);
        let preview = s.preview(input.clone()).unwrap();
        let exact = s.propose(input.clone()).unwrap();
        assert!(preview.preview && !exact.preview);
        assert_eq!(preview.strokes, exact.strokes);
        assert_eq!((&preview.inside, &preview.outside), (&exact.inside, &exact.outside));
        assert_eq!(preview.strokes, input.strokes);
        let a = agreement(&preview.labels, &exact.labels);
        assert!(a >= 0.95, "the preview agrees with the exact cut on {a} of the faces");
        // The field is the proxy's, not the exact one.
        assert!(preview.field.iter().zip(&exact.field).any(|(x, y)| (x - y).abs() > 1e-6));
        // Once the exact field of these strokes is known, a preview that only changes the marks
        // is exact (it costs no more).
        let again = s.preview(CutInput::new(input.strokes.clone()).with_marks(outside.clone(), inside.clone())).unwrap();
        assert!(!again.preview);
    }
}

#[test]
fn accept_refuses_a_preview_and_takes_the_exact_proposal() {
    let m = necked();
    let (bottom, top) = apexes();
    let mut s = Segmenter::new(m, Params::default()).unwrap();
    s.set_preview(0, 500);
    let preview = s.preview(&[vec![top, bottom]][..]).unwrap();
    assert!(preview.preview);
    let err = s.accept(&preview).unwrap_err().to_string();
    assert!(err.contains("preview"), "{err}");
    assert_eq!(s.n_parts(), 1, "a refused preview changes nothing");
    // A row picked on a preview is still a preview.
    let row = s.choose_row(&preview, Some(0)).unwrap();
    assert!(row.preview && s.accept(&row).is_err());
    let exact = s.propose(&[vec![top, bottom]][..]).unwrap();
    s.accept(&exact).unwrap();
    assert_eq!(s.n_parts(), 2);
    assert_eq!(s.cuts().len(), 1);
}

#[test]
fn a_part_under_the_preview_size_previews_exactly() {
    let m = necked();
    let (bottom, top) = apexes();
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.set_preview(m.n_vertices() + 1, 500);
    let preview = s.preview(&[vec![top, bottom]][..]).unwrap();
    let exact = s.propose(&[vec![top, bottom]][..]).unwrap();
    assert!(!preview.preview);
    assert_eq!(preview.labels, exact.labels);
    assert_eq!(preview.field, exact.field);
    s.accept(&preview).unwrap();
}

#[test]
fn a_preview_after_an_accept_previews_the_part_the_stroke_is_in() {
    let m = necked();
    let (bottom, top) = apexes();
    let mut s = Segmenter::new(m.clone(), Params::default()).unwrap();
    s.set_preview(0, 400);
    s.add_stroke(&[top, bottom]).unwrap();
    // A second stroke in the top part (z from 3.8 to 2.6): the cut stays inside it.
    let (a, b) = (m.nearest_vertex([1.0, 0.0, 3.8]), m.nearest_vertex([1.0, 0.0, 2.6]));
    let part = s.labels()[m.vertex_faces(a)[0]];
    let preview = s.preview(&[vec![a, b]][..]).unwrap();
    assert!(preview.preview);
    for (f, (&before, &after)) in s.labels().iter().zip(&preview.labels).enumerate() {
        assert!(before == after || before == part, "face {f} of another part changed");
    }
    assert_eq!(preview.labels.iter().max(), Some(&2));
}
