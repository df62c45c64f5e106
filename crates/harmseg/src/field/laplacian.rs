//! The row-normalized Laplacian `L = I - D^-1 W` (METHOD.md section 3, the paper's eq. 4).

use crate::error::{HarmsegError, Result};
use crate::mesh::Mesh;
use super::weights::{edge_weight_values, WeightKind};
use nalgebra_sparse::CsrMatrix;

/// `(L u)_i = u_i - sum_j (w_ij / sum_k w_ik) u_j` as an n x n CSR matrix with sorted columns and
/// an explicit diagonal (METHOD.md 3). Every row sums to 0.
///
/// Errors when a vertex's weights do not sum to a positive number (possible with cotangent weights
/// around very obtuse triangles).
pub fn laplacian(mesh: &Mesh, kind: WeightKind) -> Result<CsrMatrix<f64>> {
    let w = edge_weight_values(mesh, kind)?;
    let n = mesh.n_vertices();
    let offs = mesh.neighbour_offsets();
    let d = weight_sums(mesh, kind, &w)?;
    let mut row_offsets = Vec::with_capacity(n + 1);
    let mut cols = Vec::with_capacity(offs[n] + n);
    let mut vals = Vec::with_capacity(offs[n] + n);
    row_offsets.push(0);
    for i in 0..n {
        let (wi, d) = (&w[offs[i]..offs[i + 1]], d[i]);
        let mut diag_done = false;
        for (&j, &wij) in mesh.neighbours(i).iter().zip(wi) {
            if !diag_done && j > i {
                cols.push(i);
                vals.push(1.0);
                diag_done = true;
            }
            cols.push(j);
            vals.push(-wij / d);
        }
        if !diag_done {
            cols.push(i);
            vals.push(1.0);
        }
        row_offsets.push(cols.len());
    }
    CsrMatrix::try_from_csr_data(n, n, row_offsets, cols, vals)
        .map_err(|e| HarmsegError::Failed(format!("internal: Laplacian: {e}")))
}

/// `D`: the sum of each vertex's edge weights `w` (of `kind`, one per one-ring slot), checked
/// positive and finite, as the row normalization of METHOD.md 3 needs.
pub(crate) fn weight_sums(mesh: &Mesh, kind: WeightKind, w: &[f64]) -> Result<Vec<f64>> {
    let offs = mesh.neighbour_offsets();
    (0..mesh.n_vertices())
        .map(|i| {
            let d: f64 = w[offs[i]..offs[i + 1]].iter().sum();
            if d > 0.0 && d.is_finite() {
                Ok(d)
            } else {
                Err(HarmsegError::Failed(format!(
                    "the {kind:?} weights of vertex {i} sum to {d}, not a positive number, so the row-normalized \
                     Laplacian is undefined there; use 'concavity' or 'uniform' weights"
                )))
            }
        })
        .collect()
}
