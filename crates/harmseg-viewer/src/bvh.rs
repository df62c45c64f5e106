//! CPU ray casting against the mesh: a bounding volume hierarchy over its triangles.
//!
//! Built by recursive median splits of the triangles' centroids along the box's longest axis
//! (leaves of at most 4 triangles), traversed front to back with a stack. The closest hit is the
//! smallest `(t, face)`, so the BVH and [`brute_force`] agree exactly, ties included.

/// A ray `origin + t * dir`, `t >= 0`.
#[derive(Debug, Clone, Copy)]
pub struct Ray {
    pub origin: [f32; 3],
    pub dir: [f32; 3],
}

/// The closest triangle a ray hits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub face: usize,
    pub t: f32,
    /// Barycentric coordinates of the hit point (weights of the face's 3 vertices).
    pub bary: [f32; 3],
    pub point: [f32; 3],
}

#[derive(Debug, Clone, Copy)]
struct Node {
    min: [f32; 3],
    max: [f32; 3],
    /// Leaf: first index into `order`; inner: index of the left child (the right is `left + 1`).
    start: u32,
    /// Number of triangles of a leaf; 0 for an inner node.
    count: u32,
}

/// The hierarchy plus the triangles' vertices (copied as `f32`).
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    tris: Vec<[[f32; 3]; 3]>,
}

const LEAF: usize = 4;

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Möller-Trumbore; returns `(t, u, v)` for a hit with `t >= 0`.
#[inline]
pub fn intersect_triangle(ray: &Ray, tri: &[[f32; 3]; 3]) -> Option<(f32, f32, f32)> {
    let e1 = sub(tri[1], tri[0]);
    let e2 = sub(tri[2], tri[0]);
    let p = cross(ray.dir, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-20 {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(ray.origin, tri[0]);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(ray.dir, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(e2, q) * inv;
    (t >= 0.0 && t.is_finite()).then_some((t, u, v))
}

fn make_hit(ray: &Ray, face: usize, t: f32, u: f32, v: f32) -> Hit {
    let point = [ray.origin[0] + t * ray.dir[0], ray.origin[1] + t * ray.dir[1], ray.origin[2] + t * ray.dir[2]];
    Hit { face, t, bary: [1.0 - u - v, u, v], point }
}

fn better(t: f32, face: usize, best: &Option<(f32, usize, f32, f32)>) -> bool {
    match best {
        None => true,
        Some((bt, bf, _, _)) => t < *bt || (t == *bt && face < *bf),
    }
}

/// The closest hit by testing every triangle (`skip(face)` true: ignored).
pub fn brute_force(tris: &[[[f32; 3]; 3]], ray: &Ray, skip: &dyn Fn(usize) -> bool) -> Option<Hit> {
    let mut best: Option<(f32, usize, f32, f32)> = None;
    for (f, tri) in tris.iter().enumerate() {
        if skip(f) {
            continue;
        }
        if let Some((t, u, v)) = intersect_triangle(ray, tri) {
            if better(t, f, &best) {
                best = Some((t, f, u, v));
            }
        }
    }
    best.map(|(t, f, u, v)| make_hit(ray, f, t, u, v))
}

impl Bvh {
    /// Builds the hierarchy over `faces` of `vertices`.
    pub fn new(vertices: &[[f64; 3]], faces: &[[usize; 3]]) -> Bvh {
        let tris: Vec<[[f32; 3]; 3]> = faces
            .iter()
            .map(|t| t.map(|v| [vertices[v][0] as f32, vertices[v][1] as f32, vertices[v][2] as f32]))
            .collect();
        Bvh::from_triangles(tris)
    }

    pub fn from_triangles(tris: Vec<[[f32; 3]; 3]>) -> Bvh {
        let centroids: Vec<[f32; 3]> = tris
            .iter()
            .map(|t| {
                [
                    (t[0][0] + t[1][0] + t[2][0]) / 3.0,
                    (t[0][1] + t[1][1] + t[2][1]) / 3.0,
                    (t[0][2] + t[1][2] + t[2][2]) / 3.0,
                ]
            })
            .collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF + 1);
        nodes.push(Node { min: [0.0; 3], max: [0.0; 3], start: 0, count: 0 });
        // Iterative build: (node index, range start, range end).
        let mut stack = vec![(0usize, 0usize, tris.len())];
        while let Some((ni, s, e)) = stack.pop() {
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            let (mut clo, mut chi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for &f in &order[s..e] {
                for p in &tris[f as usize] {
                    for d in 0..3 {
                        lo[d] = lo[d].min(p[d]);
                        hi[d] = hi[d].max(p[d]);
                    }
                }
                let c = centroids[f as usize];
                for d in 0..3 {
                    clo[d] = clo[d].min(c[d]);
                    chi[d] = chi[d].max(c[d]);
                }
            }
            // Pad the box so rounding in the slab test never culls a triangle's own hit.
            for d in 0..3 {
                let pad = 1e-5 * (hi[d] - lo[d]).abs().max(lo[d].abs()).max(hi[d].abs()).max(1e-6);
                lo[d] -= pad;
                hi[d] += pad;
            }
            nodes[ni].min = lo;
            nodes[ni].max = hi;
            let n = e - s;
            let axis = (0..3).max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b]))).unwrap_or(0);
            if n <= LEAF || chi[axis] - clo[axis] <= 0.0 {
                nodes[ni].start = s as u32;
                nodes[ni].count = n as u32;
                continue;
            }
            let mid = s + n / 2;
            order[s..e].select_nth_unstable_by(mid - s, |&a, &b| {
                centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
            });
            let left = nodes.len();
            nodes.push(Node { min: [0.0; 3], max: [0.0; 3], start: 0, count: 0 });
            nodes.push(Node { min: [0.0; 3], max: [0.0; 3], start: 0, count: 0 });
            nodes[ni].start = left as u32;
            nodes[ni].count = 0;
            stack.push((left, s, mid));
            stack.push((left + 1, mid, e));
        }
        Bvh { nodes, order, tris }
    }

    pub fn triangles(&self) -> &[[[f32; 3]; 3]] {
        &self.tris
    }

    pub fn n_triangles(&self) -> usize {
        self.tris.len()
    }

    /// Entry distance of the ray into a node's box, if it enters before `t_max`.
    #[inline]
    fn enter(node: &Node, o: [f32; 3], inv: [f32; 3], t_max: f32) -> Option<f32> {
        let mut t0 = 0.0f32;
        let mut t1 = t_max;
        for d in 0..3 {
            let a = (node.min[d] - o[d]) * inv[d];
            let b = (node.max[d] - o[d]) * inv[d];
            let (a, b) = if a <= b { (a, b) } else { (b, a) };
            // NaN (0 * inf on a box face) compares false: keep the current bounds.
            if a > t0 {
                t0 = a;
            }
            if b < t1 {
                t1 = b;
            }
            if t0 > t1 {
                return None;
            }
        }
        Some(t0)
    }

    /// The closest hit, or `None`.
    pub fn cast(&self, ray: &Ray) -> Option<Hit> {
        self.cast_filtered(ray, &|_| false)
    }

    /// The closest hit on a face for which `skip(face)` is false.
    pub fn cast_filtered(&self, ray: &Ray, skip: &dyn Fn(usize) -> bool) -> Option<Hit> {
        if self.tris.is_empty() {
            return None;
        }
        let inv = ray.dir.map(|d| 1.0 / d);
        let mut best: Option<(f32, usize, f32, f32)> = None;
        let mut stack: Vec<(u32, f32)> = Vec::with_capacity(64);
        if let Some(t) = Self::enter(&self.nodes[0], ray.origin, inv, f32::INFINITY) {
            stack.push((0, t));
        }
        while let Some((ni, t_enter)) = stack.pop() {
            let t_best = best.map_or(f32::INFINITY, |b| b.0);
            if t_enter > t_best {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                for &f in &self.order[node.start as usize..(node.start + node.count) as usize] {
                    let f = f as usize;
                    if skip(f) {
                        continue;
                    }
                    if let Some((t, u, v)) = intersect_triangle(ray, &self.tris[f]) {
                        if better(t, f, &best) {
                            best = Some((t, f, u, v));
                        }
                    }
                }
                continue;
            }
            let (l, r) = (node.start, node.start + 1);
            let tl = Self::enter(&self.nodes[l as usize], ray.origin, inv, t_best);
            let tr = Self::enter(&self.nodes[r as usize], ray.origin, inv, t_best);
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    // Push the farther first so the nearer is visited first.
                    if a <= b {
                        stack.push((r, b));
                        stack.push((l, a));
                    } else {
                        stack.push((l, a));
                        stack.push((r, b));
                    }
                }
                (Some(a), None) => stack.push((l, a)),
                (None, Some(b)) => stack.push((r, b)),
                (None, None) => {}
            }
        }
        best.map(|(t, f, u, v)| make_hit(ray, f, t, u, v))
    }
}
