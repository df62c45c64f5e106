//! Area-weighted vertex normals (METHOD.md section 1).

use super::topology::{cross, norm, sub, Mesh};

/// `n_i = normalize(sum over faces f containing i of (v1 - v0) x (v2 - v0))` (METHOD.md 1).
/// A vertex whose face vectors cancel keeps the zero vector.
pub fn vertex_normals(mesh: &Mesh) -> Vec<[f64; 3]> {
    let v = mesh.vertices();
    let mut n = vec![[0.0f64; 3]; v.len()];
    for t in mesh.faces() {
        let c = cross(sub(v[t[1]], v[t[0]]), sub(v[t[2]], v[t[0]]));
        for &i in t {
            for k in 0..3 {
                n[i][k] += c[k];
            }
        }
    }
    for x in &mut n {
        let l = norm(*x);
        if l > 0.0 {
            *x = [x[0] / l, x[1] / l, x[2] / l];
        }
    }
    n
}
