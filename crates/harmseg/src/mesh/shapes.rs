//! Generated meshes for tests, examples and the viewer's sample: a grid plane, tubes (open or
//! capped) with any radius profile, and the midpoint subdivision of a mesh. Every mesh is
//! consistently oriented (outward normals).

use super::topology::Mesh;
use std::collections::HashMap;

/// A flat `nx` x `ny` grid of squares on z = 0 spanning `[0, sx] x [0, sy]`, each square split into
/// two triangles. Vertex `(i, j)` has id `j * (nx + 1) + i`.
pub fn grid_plane(nx: usize, ny: usize, sx: f64, sy: f64) -> Mesh {
    let mut v = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            v.push([sx * i as f64 / nx as f64, sy * j as f64 / ny as f64, 0.0]);
        }
    }
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let mut f = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh::new(v, f).expect("grid_plane is a valid mesh")
}

/// A tube along z from 0 to `length` with `n_along + 1` rings of `n_around` vertices; ring `k`
/// has radius `radius(z_k)`. Vertex `j` of ring `k` has id `k * n_around + j`. With `capped`, two
/// apex vertices close the ends (ids `n_around * (n_along + 1)` for z = 0, then z = length).
pub fn tube(n_around: usize, n_along: usize, length: f64, capped: bool, radius: impl Fn(f64) -> f64) -> Mesh {
    let mut v = Vec::new();
    for k in 0..=n_along {
        let z = length * k as f64 / n_along as f64;
        let r = radius(z);
        for j in 0..n_around {
            let a = 2.0 * std::f64::consts::PI * j as f64 / n_around as f64;
            v.push([r * a.cos(), r * a.sin(), z]);
        }
    }
    let id = |k: usize, j: usize| k * n_around + (j % n_around);
    let mut f = Vec::new();
    for k in 0..n_along {
        for j in 0..n_around {
            f.push([id(k, j), id(k, j + 1), id(k + 1, j + 1)]);
            f.push([id(k, j), id(k + 1, j + 1), id(k + 1, j)]);
        }
    }
    if capped {
        let (b, t) = (v.len(), v.len() + 1);
        v.push([0.0, 0.0, -0.5 * radius(0.0)]);
        v.push([0.0, 0.0, length + 0.5 * radius(length)]);
        for j in 0..n_around {
            f.push([b, id(0, j + 1), id(0, j)]);
            f.push([t, id(n_along, j), id(n_along, j + 1)]);
        }
    }
    Mesh::new(v, f).expect("tube is a valid mesh")
}

/// 1-to-4 midpoint subdivision (each triangle into four, new vertices at edge midpoints appended);
/// the original vertices keep their ids, so a stroke on `m` is a stroke on the result.
pub fn midpoint_subdivide(m: &Mesh) -> Mesh {
    let mut verts = m.vertices().to_vec();
    let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
    let mut faces = Vec::with_capacity(4 * m.n_faces());
    for t in m.faces() {
        let mut e = [0usize; 3];
        for k in 0..3 {
            let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
            e[k] = *mid.entry((a, b)).or_insert_with(|| {
                let (p, q) = (verts[a], verts[b]);
                verts.push([(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0, (p[2] + q[2]) / 2.0]);
                verts.len() - 1
            });
        }
        faces.push([t[0], e[0], e[2]]);
        faces.push([t[1], e[1], e[0]]);
        faces.push([t[2], e[2], e[1]]);
        faces.push([e[0], e[1], e[2]]);
    }
    Mesh::new(verts, faces).expect("a midpoint subdivision of a valid mesh is valid")
}
