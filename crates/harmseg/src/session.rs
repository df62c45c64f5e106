//! Session files: the mesh (path and SHA-256), the parameters and the strokes of every accepted
//! cut, as versioned JSON. Replaying a session reproduces its labels exactly.

use crate::error::{HarmsegError, Result};
use crate::field::Formulation;
use crate::io::write_atomic;
use crate::mesh::Mesh;
use crate::segment::{Boundary, Params, Segmenter};
use crate::weights::WeightKind;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The `format` field of every session file.
pub const FORMAT: &str = "harmseg-session";
/// The current `version`; files of a newer version are refused.
pub const VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshRef {
    /// As given when the session was made; a relative path is relative to the session file.
    pub path: String,
    pub sha256: String,
    pub n_vertices: usize,
    pub n_faces: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionParams {
    pub n_isolines: usize,
    /// `uniform`, `cotangent` or `concavity`.
    pub kind: String,
    pub sigma: f64,
    /// `least_squares` or `dirichlet`.
    pub formulation: String,
    pub weight: f64,
    pub t: Option<f64>,
    pub score_sigma: f64,
    #[serde(default)]
    pub exclude_ends: bool,
    /// `Params::end_fraction` (absent in older sessions: 0, the paper's).
    #[serde(default)]
    pub end_fraction: f64,
    /// `as_cut`, `optimize` or `exact`.
    pub boundary: String,
    pub levels: usize,
    pub eta: f64,
    pub lambda: f64,
}

impl SessionParams {
    pub fn new(p: &Params, b: Boundary) -> Self {
        let (kind, sigma) = match p.kind {
            WeightKind::Uniform => ("uniform", 0.5),
            WeightKind::Cotangent => ("cotangent", 0.5),
            WeightKind::Concavity { sigma } => ("concavity", sigma),
        };
        let (formulation, weight) = match p.formulation {
            Formulation::LeastSquares { weight } => ("least_squares", weight),
            Formulation::Dirichlet => ("dirichlet", 1000.0),
        };
        let (boundary, levels, eta, lambda) = match b {
            Boundary::AsCut => ("as_cut", 1, 0.5, 1.0),
            Boundary::Optimize { levels, eta, lambda } => ("optimize", levels, eta, lambda),
            Boundary::Exact => ("exact", 1, 0.5, 1.0),
        };
        SessionParams {
            n_isolines: p.n_isolines,
            kind: kind.into(),
            sigma,
            formulation: formulation.into(),
            weight,
            t: p.t,
            score_sigma: p.score_sigma,
            exclude_ends: p.exclude_ends,
            end_fraction: p.end_fraction,
            boundary: boundary.into(),
            levels,
            eta,
            lambda,
        }
    }

    pub fn params(&self) -> Result<(Params, Boundary)> {
        let p = Params {
            n_isolines: self.n_isolines,
            kind: WeightKind::parse(&self.kind, self.sigma)?,
            formulation: Formulation::parse(&self.formulation, self.weight)?,
            t: self.t,
            score_sigma: self.score_sigma,
            exclude_ends: self.exclude_ends,
            end_fraction: self.end_fraction,
        };
        let b = match self.boundary.as_str() {
            "as_cut" => Boundary::AsCut,
            "optimize" => Boundary::Optimize { levels: self.levels, eta: self.eta, lambda: self.lambda },
            "exact" => Boundary::Exact,
            other => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "unknown boundary mode '{other}' (expected 'as_cut', 'optimize' or 'exact')"
                )))
            }
        };
        Ok((p, b))
    }
}

/// One accepted cut: the strokes that made it (vertex ids of the mesh file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionCut {
    pub strokes: Vec<Vec<usize>>,
}

/// A saved session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Session {
    pub format: String,
    pub version: u32,
    pub mesh: MeshRef,
    pub params: SessionParams,
    pub cuts: Vec<SessionCut>,
    /// The labels the cuts gave, one per triangle of the file; a replay must reproduce them.
    pub labels: Vec<usize>,
}

/// SHA-256 of a file, lower-case hex.
pub fn file_sha256(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| HarmsegError::io(path, e))?;
    Ok(Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}

impl Session {
    /// Records the state of a Segmenter on the mesh read from `mesh_path`.
    pub fn from_segmenter(mesh_path: &Path, s: &Segmenter) -> Result<Self> {
        Ok(Session {
            format: FORMAT.into(),
            version: VERSION,
            mesh: MeshRef {
                path: mesh_path.to_string_lossy().into_owned(),
                sha256: file_sha256(mesh_path)?,
                n_vertices: s.mesh().n_file_vertices(),
                n_faces: s.mesh().n_file_faces(),
            },
            params: SessionParams::new(&s.params, s.boundary),
            // File vertex ids and file triangles, so the session addresses the file itself.
            cuts: s
                .cuts()
                .iter()
                .map(|c| SessionCut {
                    strokes: c.iter().map(|st| st.iter().map(|&v| s.mesh().vertex_to_file(v)).collect()).collect(),
                })
                .collect(),
            labels: s.mesh().labels_to_file(s.labels()),
        })
    }

    /// Writes the session as pretty JSON, atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| HarmsegError::Failed(format!("cannot encode the session: {e}")))?;
        write_atomic(path, |w| w.write_all(text.as_bytes()))
    }

    /// Reads a session file, checking its format and version.
    pub fn load(path: &Path) -> Result<Self> {
        // Bytes, not a String: a file that is not UTF-8 is a parse error, not an I/O error.
        let bytes = std::fs::read(path).map_err(|e| HarmsegError::io(path, e))?;
        let head: serde_json::Value =
            serde_json::from_slice(&bytes).map_err(|e| HarmsegError::parse(path, format!("not JSON: {e}")))?;
        if head.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
            return Err(HarmsegError::parse(path, format!("not a harmseg session (its \"format\" is not \"{FORMAT}\")")));
        }
        let version = head.get("version").and_then(|v| v.as_u64()).unwrap_or(0);
        if version == 0 || version > VERSION as u64 {
            return Err(HarmsegError::parse(
                path,
                format!("session version {version} is not supported (this harmseg reads version {VERSION})"),
            ));
        }
        serde_json::from_value(head).map_err(|e| HarmsegError::parse(path, format!("invalid session: {e}")))
    }

    /// The mesh path, resolved against the session file's folder when relative.
    pub fn mesh_path(&self, session_path: &Path) -> PathBuf {
        let p = PathBuf::from(&self.mesh.path);
        if p.is_absolute() {
            p
        } else {
            session_path.parent().unwrap_or(Path::new(".")).join(p)
        }
    }

    /// Loads the mesh (checking its hash), replays every cut and checks the labels.
    pub fn replay(&self, session_path: &Path) -> Result<Segmenter> {
        let mesh_path = self.mesh_path(session_path);
        let hash = file_sha256(&mesh_path)?;
        if hash != self.mesh.sha256 {
            return Err(HarmsegError::InvalidParameter(format!(
                "the mesh '{}' has changed since the session was saved (SHA-256 {hash}, the session has {})",
                mesh_path.display(),
                self.mesh.sha256
            )));
        }
        let mesh = Arc::new(Mesh::load(&mesh_path)?);
        let (params, boundary) = self.params.params()?;
        let mut s = Segmenter::new(mesh, params)?;
        s.boundary = boundary;
        for cut in &self.cuts {
            let strokes = s.mesh().strokes_from_file(&cut.strokes)?;
            s.add_strokes(&strokes)?;
        }
        if s.mesh().labels_to_file(s.labels()) != self.labels {
            return Err(HarmsegError::Failed(
                "replaying the session's cuts does not reproduce its labels (was it made by another version?)".into(),
            ));
        }
        Ok(s)
    }
}
