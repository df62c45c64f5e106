//! The sample model: a teddy-like figure (head with two ears and a snout, body, two arms, two
//! legs) built as one closed manifold mesh.
//!
//! The shape is an implicit function, a smooth union of spheres, ellipsoids and capsules, so the
//! parts meet at concave creases (the necks the method cuts along). It is polygonized with surface
//! nets: one vertex per grid cell that the surface crosses, one quad per grid edge it crosses,
//! every vertex projected back onto the surface. A grid whose output is not a valid manifold mesh
//! (a cell holding two sheets) is retried with a shifted origin.

use harmseg::Mesh;

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn len(a: V3) -> f64 {
    dot(a, a).sqrt()
}

fn sphere(p: V3, c: V3, r: f64) -> f64 {
    len(sub(p, c)) - r
}

fn ellipsoid(p: V3, c: V3, r: V3) -> f64 {
    let q = sub(p, c);
    let k0 = len([q[0] / r[0], q[1] / r[1], q[2] / r[2]]);
    let k1 = len([q[0] / (r[0] * r[0]), q[1] / (r[1] * r[1]), q[2] / (r[2] * r[2])]);
    if k1 == 0.0 {
        return -r[0].min(r[1]).min(r[2]);
    }
    k0 * (k0 - 1.0) / k1
}

fn capsule(p: V3, a: V3, b: V3, r: f64) -> f64 {
    let pa = sub(p, a);
    let ba = sub(b, a);
    let h = (dot(pa, ba) / dot(ba, ba)).clamp(0.0, 1.0);
    len([pa[0] - ba[0] * h, pa[1] - ba[1] * h, pa[2] - ba[2] * h]) - r
}

fn smin(a: f64, b: f64, k: f64) -> f64 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// Landmarks of the sample (y up, the figure faces +z): points inside each part.
pub mod landmarks {
    /// Centre of the head.
    pub const HEAD: [f64; 3] = [0.0, 1.42, 0.02];
    pub const HEAD_RADIUS: f64 = 0.58;
    /// Centre of the body.
    pub const BODY: [f64; 3] = [0.0, 0.0, 0.0];
    /// Top of the neck crease (between head and body).
    pub const NECK_Y: f64 = 0.9;
    /// Hands (arm tips) and feet (leg tips).
    pub const RIGHT_HAND: [f64; 3] = [1.15, 0.0, 0.25];
    pub const LEFT_HAND: [f64; 3] = [-1.15, 0.0, 0.25];
    pub const RIGHT_FOOT: [f64; 3] = [0.45, -1.35, 0.3];
    pub const LEFT_FOOT: [f64; 3] = [-0.45, -1.35, 0.3];
}

/// Faces of `mesh` (the sample) well inside the head and well inside the body, by their centroids:
/// what tests check a head-to-body cut against.
pub fn head_and_body_faces(mesh: &Mesh) -> (Vec<usize>, Vec<usize>) {
    let dist =
        |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    let v = mesh.vertices();
    let (mut head, mut body) = (Vec::new(), Vec::new());
    for (f, t) in mesh.faces().iter().enumerate() {
        let c = [0, 1, 2].map(|k| (v[t[0]][k] + v[t[1]][k] + v[t[2]][k]) / 3.0);
        if dist(c, landmarks::HEAD) < landmarks::HEAD_RADIUS + 0.05 && c[1] > landmarks::NECK_Y + 0.2 {
            head.push(f);
        }
        if c[1].abs() < 0.4 && dist(c, landmarks::BODY) < 1.0 {
            body.push(f);
        }
    }
    (head, body)
}

/// A vertex `rings` edges away from a cut (test support, e.g. for side marks): of the vertices
/// whose faces all lie on one side of the cut (`in_new(face)` equal to `new_side`), those `rings`
/// edges from the nearest vertex of a face on the other side, the one nearest `toward`.
pub fn vertex_beside_cut(
    mesh: &Mesh,
    in_new: &dyn Fn(usize) -> bool,
    new_side: bool,
    rings: usize,
    toward: [f64; 3],
) -> Option<usize> {
    let n = mesh.n_vertices();
    // Per vertex: whether some face is on this side, and whether some face is on the other.
    let (mut here, mut other) = (vec![false; n], vec![false; n]);
    for (f, t) in mesh.faces().iter().enumerate() {
        for &v in t {
            if in_new(f) == new_side {
                here[v] = true;
            } else {
                other[v] = true;
            }
        }
    }
    let mut dist = vec![usize::MAX; n];
    let mut queue = std::collections::VecDeque::new();
    for v in 0..n {
        if other[v] {
            dist[v] = 0;
            queue.push_back(v);
        }
    }
    while let Some(v) = queue.pop_front() {
        for &w in mesh.neighbours(v) {
            if dist[w] == usize::MAX {
                dist[w] = dist[v] + 1;
                queue.push_back(w);
            }
        }
    }
    let d2 = |v: usize| {
        let p = mesh.vertices()[v];
        (0..3).map(|k| (p[k] - toward[k]).powi(2)).sum::<f64>()
    };
    (0..n)
        .filter(|&v| here[v] && !other[v] && dist[v] == rings)
        .min_by(|&a, &b| d2(a).total_cmp(&d2(b)))
}

/// Signed distance (approximately) to the teddy: negative inside.
pub fn teddy_sdf(p: V3) -> f64 {
    use landmarks::*;
    let body = ellipsoid(p, BODY, [0.75, 0.95, 0.62]);
    let head = sphere(p, HEAD, HEAD_RADIUS);
    let snout = ellipsoid(p, [0.0, 1.30, 0.56], [0.25, 0.19, 0.22]);
    let ear_r = sphere(p, [0.42, 1.92, -0.02], 0.2);
    let ear_l = sphere(p, [-0.42, 1.92, -0.02], 0.2);
    let arm_r = capsule(p, [0.55, 0.45, 0.05], RIGHT_HAND, 0.2);
    let arm_l = capsule(p, [-0.55, 0.45, 0.05], LEFT_HAND, 0.2);
    let leg_r = capsule(p, [0.35, -0.7, 0.05], RIGHT_FOOT, 0.26);
    let leg_l = capsule(p, [-0.35, -0.7, 0.05], LEFT_FOOT, 0.26);
    let mut h = smin(head, snout, 0.08);
    h = smin(h, ear_r, 0.06);
    h = smin(h, ear_l, 0.06);
    let mut d = smin(body, h, 0.1);
    for limb in [arm_r, arm_l, leg_r, leg_l] {
        d = smin(d, limb, 0.08);
    }
    d
}

/// The teddy polygonized with grid spacing `h` (about `54 / h^2` faces).
pub fn teddy_with_spacing(h: f64) -> Mesh {
    let lo = [-1.65, -1.9, -0.95];
    let hi = [1.65, 2.35, 0.95];
    for attempt in 0..8 {
        let shift = 0.137 * attempt as f64 * h;
        let origin = [lo[0] - shift, lo[1] - 0.61 * shift, lo[2] - 0.37 * shift];
        let (v, f) = surface_nets(&teddy_sdf, origin, hi, h);
        // Repaired like any file the viewer opens: surface nets leave a few needle triangles
        // (sides about 1e-14 of the others), whose cotangent weights would make the field's
        // system singular; the repair collapses them.
        if let Ok(m) = Mesh::from_arrays(v, f, &harmseg::LoadOptions::default()) {
            if m.n_components() == 1 && m.n_boundary_edges() == 0 {
                return m;
            }
        }
    }
    panic!("the sample teddy could not be polygonized into a manifold mesh");
}

/// The sample teddy (about 20k faces).
pub fn teddy() -> Mesh {
    teddy_with_spacing(0.05)
}

/// Surface nets on the grid `origin + h * (i, j, k)` covering `[origin, hi]`.
pub fn surface_nets(sdf: &dyn Fn(V3) -> f64, origin: V3, hi: V3, h: f64) -> (Vec<V3>, Vec<[usize; 3]>) {
    let n = [
        ((hi[0] - origin[0]) / h).ceil() as usize + 1,
        ((hi[1] - origin[1]) / h).ceil() as usize + 1,
        ((hi[2] - origin[2]) / h).ceil() as usize + 1,
    ];
    let pid = |i: usize, j: usize, k: usize| (k * n[1] + j) * n[0] + i;
    let pos = |i: usize, j: usize, k: usize| {
        [
            origin[0] + h * i as f64,
            origin[1] + h * j as f64,
            origin[2] + h * k as f64,
        ]
    };
    let mut val = vec![0.0; n[0] * n[1] * n[2]];
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let mut d = sdf(pos(i, j, k));
                if d == 0.0 {
                    d = 1e-12;
                }
                val[pid(i, j, k)] = d;
            }
        }
    }
    // Cells (i, j, k) for i < n0 - 1, ...: one vertex where the surface crosses.
    let c = [n[0] - 1, n[1] - 1, n[2] - 1];
    let cid = |i: usize, j: usize, k: usize| (k * c[1] + j) * c[0] + i;
    let mut cell_vertex = vec![usize::MAX; c[0] * c[1] * c[2]];
    let mut verts: Vec<V3> = Vec::new();
    const CORNERS: [[usize; 3]; 8] = [
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [1, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [0, 1, 1],
        [1, 1, 1],
    ];
    const EDGES: [[usize; 2]; 12] = [
        [0, 1],
        [2, 3],
        [4, 5],
        [6, 7],
        [0, 2],
        [1, 3],
        [4, 6],
        [5, 7],
        [0, 4],
        [1, 5],
        [2, 6],
        [3, 7],
    ];
    for k in 0..c[2] {
        for j in 0..c[1] {
            for i in 0..c[0] {
                let vals: Vec<f64> = CORNERS.iter().map(|o| val[pid(i + o[0], j + o[1], k + o[2])]).collect();
                let inside = vals.iter().filter(|&&x| x < 0.0).count();
                if inside == 0 || inside == 8 {
                    continue;
                }
                let mut acc = [0.0; 3];
                let mut cnt = 0.0;
                for e in EDGES {
                    let (a, b) = (vals[e[0]], vals[e[1]]);
                    if (a < 0.0) != (b < 0.0) {
                        let t = a / (a - b);
                        let pa = pos(i + CORNERS[e[0]][0], j + CORNERS[e[0]][1], k + CORNERS[e[0]][2]);
                        let pb = pos(i + CORNERS[e[1]][0], j + CORNERS[e[1]][1], k + CORNERS[e[1]][2]);
                        for d in 0..3 {
                            acc[d] += pa[d] + t * (pb[d] - pa[d]);
                        }
                        cnt += 1.0;
                    }
                }
                let mut p = [acc[0] / cnt, acc[1] / cnt, acc[2] / cnt];
                // Project onto the surface (a few Newton steps along the gradient), staying near the cell.
                let start = p;
                for _ in 0..3 {
                    let d = sdf(p);
                    let e = 1e-5;
                    let g = [
                        (sdf([p[0] + e, p[1], p[2]]) - sdf([p[0] - e, p[1], p[2]])) / (2.0 * e),
                        (sdf([p[0], p[1] + e, p[2]]) - sdf([p[0], p[1] - e, p[2]])) / (2.0 * e),
                        (sdf([p[0], p[1], p[2] + e]) - sdf([p[0], p[1], p[2] - e])) / (2.0 * e),
                    ];
                    let g2 = dot(g, g);
                    if g2 < 1e-12 {
                        break;
                    }
                    let q = [p[0] - d * g[0] / g2, p[1] - d * g[1] / g2, p[2] - d * g[2] / g2];
                    if len(sub(q, start)) > 0.75 * h {
                        break;
                    }
                    p = q;
                }
                cell_vertex[cid(i, j, k)] = verts.len();
                verts.push(p);
            }
        }
    }
    // One quad per grid edge with a sign change, between the four cells around it.
    let mut faces: Vec<[usize; 3]> = Vec::new();
    let quad = |q: [usize; 4], verts: &[V3], faces: &mut Vec<[usize; 3]>| {
        if q.contains(&usize::MAX) {
            return;
        }
        let d02 = len(sub(verts[q[0]], verts[q[2]]));
        let d13 = len(sub(verts[q[1]], verts[q[3]]));
        if d02 <= d13 {
            faces.push([q[0], q[1], q[2]]);
            faces.push([q[0], q[2], q[3]]);
        } else {
            faces.push([q[0], q[1], q[3]]);
            faces.push([q[1], q[2], q[3]]);
        }
    };
    for k in 1..c[2] {
        for j in 1..c[1] {
            for i in 1..c[0] {
                let a = val[pid(i, j, k)];
                // x-edge from (i, j, k) to (i+1, j, k): cells (i, j-1.., k-1..) in the (y, z) plane.
                if i < c[0] {
                    let b = val[pid(i + 1, j, k)];
                    if (a < 0.0) != (b < 0.0) {
                        let mut q = [cid(i, j - 1, k - 1), cid(i, j, k - 1), cid(i, j, k), cid(i, j - 1, k)]
                            .map(|x| cell_vertex[x]);
                        if a >= 0.0 {
                            q.reverse();
                        }
                        quad(q, &verts, &mut faces);
                    }
                }
                // y-edge: cells in the (z, x) plane.
                if j < c[1] {
                    let b = val[pid(i, j + 1, k)];
                    if (a < 0.0) != (b < 0.0) {
                        let mut q = [cid(i - 1, j, k - 1), cid(i - 1, j, k), cid(i, j, k), cid(i, j, k - 1)]
                            .map(|x| cell_vertex[x]);
                        if a >= 0.0 {
                            q.reverse();
                        }
                        quad(q, &verts, &mut faces);
                    }
                }
                // z-edge: cells in the (x, y) plane.
                if k < c[2] {
                    let b = val[pid(i, j, k + 1)];
                    if (a < 0.0) != (b < 0.0) {
                        let mut q = [cid(i - 1, j - 1, k), cid(i, j - 1, k), cid(i, j, k), cid(i - 1, j, k)]
                            .map(|x| cell_vertex[x]);
                        if a >= 0.0 {
                            q.reverse();
                        }
                        quad(q, &verts, &mut faces);
                    }
                }
            }
        }
    }
    // Drop vertices no face uses (cells whose only crossings were on the grid's border).
    let mut used = vec![usize::MAX; verts.len()];
    let mut out_v = Vec::new();
    for f in faces.iter_mut() {
        for v in f.iter_mut() {
            if used[*v] == usize::MAX {
                used[*v] = out_v.len();
                out_v.push(verts[*v]);
            }
            *v = used[*v];
        }
    }
    (out_v, faces)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn teddy_is_a_closed_genus_zero_outward_mesh() {
        let m = teddy();
        assert!(m.n_faces() > 10_000 && m.n_faces() < 30_000, "{} faces", m.n_faces());
        assert_eq!(m.n_components(), 1);
        assert_eq!(m.n_boundary_edges(), 0);
        let chi = m.n_vertices() as i64 - m.edges().len() as i64 + m.n_faces() as i64;
        assert_eq!(chi, 2, "Euler characteristic");
        // Outward orientation: positive signed volume.
        let v = m.vertices();
        let vol: f64 = m
            .faces()
            .iter()
            .map(|t| {
                let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
                a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0])
            })
            .sum::<f64>()
            / 6.0;
        assert!(vol > 1.0, "volume {vol}");
    }
}
