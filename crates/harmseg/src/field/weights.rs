//! Edge weights `w_ij` for every ordered pair `j in N(i)` (METHOD.md section 2, the paper's eq. 5).

use crate::error::{HarmsegError, Result};
use crate::mesh::{Mesh, cross, dot, norm, sub, vertex_normals};
use nalgebra_sparse::CsrMatrix;

/// Which edge weights the Laplacian uses (METHOD.md 2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightKind {
    /// `w_ij = 1`.
    Uniform,
    /// `w_ij = (cot a_ij + cot b_ij) / 2`; may be negative on obtuse triangles.
    Cotangent,
    /// The paper's concavity-aware weight `s wn_ij + (1 - s) wc_ij`, `s = sigma` (default 0.5).
    /// Not symmetric.
    Concavity { sigma: f64 },
}

impl Default for WeightKind {
    fn default() -> Self {
        WeightKind::Concavity { sigma: 0.5 }
    }
}

impl WeightKind {
    /// The names [`WeightKind::parse`] takes and [`WeightKind::name`] gives, for every client's
    /// options (CLI, Python, viewer, sessions, the evaluation's variants).
    pub const NAMES: [&'static str; 3] = ["uniform", "cotangent", "concavity"];

    /// `uniform`, `cotangent` or `concavity`.
    pub fn name(&self) -> &'static str {
        match self {
            WeightKind::Uniform => "uniform",
            WeightKind::Cotangent => "cotangent",
            WeightKind::Concavity { .. } => "concavity",
        }
    }

    /// Parses `uniform`, `cotangent` or `concavity` (with `sigma`, used only by concavity).
    pub fn parse(kind: &str, sigma: f64) -> Result<Self> {
        let k = match kind {
            "uniform" => WeightKind::Uniform,
            "cotangent" | "cot" => WeightKind::Cotangent,
            "concavity" => WeightKind::Concavity { sigma },
            other => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "unknown weight kind '{other}' (expected 'uniform', 'cotangent' or 'concavity')"
                )))
            }
        };
        k.validate()?;
        Ok(k)
    }

    pub(crate) fn validate(&self) -> Result<()> {
        if let WeightKind::Concavity { sigma } = *self {
            if !(0.0..=1.0).contains(&sigma) {
                return Err(HarmsegError::InvalidParameter(format!(
                    "sigma must lie in [0, 1] (the mix of the normal and curvature terms), got {sigma}"
                )));
            }
        }
        Ok(())
    }
}

/// The values `w_ij`, aligned with the one-ring CSR of the mesh ([`Mesh::neighbours`]).
pub fn edge_weight_values(mesh: &Mesh, kind: WeightKind) -> Result<Vec<f64>> {
    kind.validate()?;
    let n = mesh.n_vertices();
    let v = mesh.vertices();
    let offs = mesh.neighbour_offsets();
    let mut w = vec![0.0; offs[n]];
    match kind {
        WeightKind::Uniform => w.iter_mut().for_each(|x| *x = 1.0),
        WeightKind::Cotangent => {
            let mut we = vec![0.0; mesh.edges().len()];
            for (f, t) in mesh.faces().iter().enumerate() {
                for k in 0..3 {
                    let (i, j, o) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                    let a = sub(v[i], v[o]);
                    let b = sub(v[j], v[o]);
                    we[mesh.face_edges()[f][k]] += 0.5 * dot(a, b) / norm(cross(a, b));
                }
            }
            for i in 0..n {
                for (slot, &e) in mesh.neighbour_edges(i).iter().enumerate() {
                    w[offs[i] + slot] = we[e];
                }
            }
        }
        WeightKind::Concavity { sigma } => {
            let nr = vertex_normals(mesh);
            let alpha = |i: usize, j: usize| dot(nr[i], nr[j]).clamp(-1.0, 1.0).acos();
            let edges = mesh.edges();
            let avg = edges.iter().map(|&[a, b]| alpha(a, b)).sum::<f64>() / edges.len() as f64;
            for i in 0..n {
                for (slot, &j) in mesh.neighbours(i).iter().enumerate() {
                    let wn = if avg == 0.0 { 1.0 } else { 1.0 / (1.0 + alpha(i, j) / avg) };
                    let d = sub(v[i], v[j]);
                    let kij = 2.0 * dot(d, nr[i]) / dot(d, d);
                    let wc = 1.0 / (kij.abs() + 1.0).sqrt();
                    w[offs[i] + slot] = sigma * wn + (1.0 - sigma) * wc;
                }
            }
        }
    }
    Ok(w)
}

/// The weight matrix `W` (n x n, CSR, `W[i, j] = w_ij`, no diagonal) of METHOD.md 2.
pub fn edge_weights(mesh: &Mesh, kind: WeightKind) -> Result<CsrMatrix<f64>> {
    let w = edge_weight_values(mesh, kind)?;
    let n = mesh.n_vertices();
    let cols: Vec<usize> = (0..n).flat_map(|i| mesh.neighbours(i).iter().copied()).collect();
    CsrMatrix::try_from_csr_data(n, n, mesh.neighbour_offsets().to_vec(), cols, w)
        .map_err(|e| HarmsegError::Failed(format!("internal: weight matrix: {e}")))
}
