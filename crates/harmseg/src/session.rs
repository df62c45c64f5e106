//! Session files (docs/SESSION.md): the mesh (path relative to the session file, and SHA-256),
//! every accepted cut with its strokes, parameters, boundary mode and picked row, the parts'
//! names and colours, and the labels, as versioned JSON. One schema for the library, the CLI,
//! Python and the viewer; replaying a session reproduces its labels exactly. Version 1 files of
//! both earlier variants (the library's and the viewer's) are read too.

use crate::error::{HarmsegError, Result};
use crate::field::{Formulation, WeightKind};
use crate::io::write_atomic;
use crate::mesh::{LoadOptions, Mesh};
use crate::progress::Progress;
use crate::cut::{Boundary, CutInput, Params, SnapParams};
use crate::segmenter::{Document, PartInfo, Segmenter};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// The `format` field of every session file.
pub const FORMAT: &str = "harmseg-session";
/// The version this library writes; files of a newer version are refused.
pub const VERSION: u32 = 2;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshRef {
    /// The mesh file. In a saved file, relative to the session file's folder (absolute only when
    /// no relative path exists); in memory, after [`Session::load`], resolved against that folder.
    /// `None` for a mesh with no file (made from arrays, the viewer's generated sample).
    pub path: Option<String>,
    /// SHA-256 of the mesh file (`None` when there is no file).
    pub sha256: Option<String>,
    pub n_vertices: usize,
    pub n_faces: usize,
    /// How the mesh was read (`strict`, `weld`), so a replay reads it the same way (absent in
    /// older files and for a mesh built without repair: the defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load: Option<LoadOptions>,
}

/// The parameters of a cut, the boundary mode included, as plain JSON values.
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
    /// `Params::marks_in_field` (absent in older sessions: false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub marks_in_field: bool,
    /// `as_cut`, `optimize`, `exact` or `snap`.
    pub boundary: String,
    pub levels: usize,
    pub eta: f64,
    pub lambda: f64,
    /// The snapping cut's parameters (`boundary = "snap"` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snap: Option<SnapParams>,
}

impl SessionParams {
    pub fn new(p: &Params, b: Boundary) -> Self {
        let (kind, sigma) = match p.kind {
            WeightKind::Concavity { sigma } => (p.kind.name(), sigma),
            other => (other.name(), 0.5),
        };
        let (formulation, weight) = match p.formulation {
            Formulation::LeastSquares { weight } => (p.formulation.name(), weight),
            Formulation::Dirichlet => (p.formulation.name(), 1000.0),
        };
        let (levels, eta, lambda) = match b {
            Boundary::Optimize { levels, eta, lambda } => (levels, eta, lambda),
            _ => (1, 0.5, 1.0),
        };
        let boundary = b.name();
        let snap = match b {
            Boundary::Snap(p) => Some(p),
            _ => None,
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
            marks_in_field: p.marks_in_field,
            boundary: boundary.into(),
            levels,
            eta,
            lambda,
            snap,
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
            marks_in_field: self.marks_in_field,
        };
        let b = Boundary::parse(&self.boundary, self.levels, self.eta, self.lambda, self.snap.unwrap_or_default())?;
        b.validate()?;
        Ok((p, b))
    }
}

/// One accepted cut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionCut {
    /// Each stroke's vertex ids, of the mesh file.
    pub strokes: Vec<Vec<usize>>,
    /// The cut's side marks, vertex ids of the mesh file (absent in older sessions and for a cut
    /// without marks: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inside: Vec<Vec<usize>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outside: Vec<Vec<usize>>,
    /// The parameters and boundary mode of this cut (absent in version 1 library files: the
    /// session's `params`).
    #[serde(default)]
    pub params: Option<SessionParams>,
    /// The candidate row (0-based) the user picked instead of the score's choice.
    #[serde(default)]
    pub row: Option<usize>,
}

/// A part's name, colour (`None`: the palette's) and visibility.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionPart {
    pub name: String,
    #[serde(default)]
    pub color: Option<[u8; 3]>,
    #[serde(default = "yes")]
    pub visible: bool,
}

fn yes() -> bool {
    true
}

impl From<&PartInfo> for SessionPart {
    fn from(p: &PartInfo) -> Self {
        SessionPart { name: p.name.clone(), color: p.color, visible: p.visible }
    }
}

impl From<&SessionPart> for PartInfo {
    fn from(p: &SessionPart) -> Self {
        PartInfo { name: p.name.clone(), color: p.color, visible: p.visible }
    }
}

/// A saved session (docs/SESSION.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Session {
    pub format: String,
    pub version: u32,
    pub mesh: MeshRef,
    /// The parameters for the next stroke.
    pub params: SessionParams,
    pub cuts: Vec<SessionCut>,
    /// One per label (absent in version 1 library files: default names).
    #[serde(default)]
    pub parts: Vec<SessionPart>,
    /// The labels the cuts gave, one per triangle of the file; a replay must reproduce them
    /// (absent in version 1 viewer files, which are then not checked).
    #[serde(default)]
    pub labels: Vec<usize>,
    /// Version 1 viewer files hold vertex ids of the repaired mesh, not of the file.
    #[serde(skip)]
    repaired_ids: bool,
}

/// SHA-256 of a file, lower-case hex.
pub fn file_sha256(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| HarmsegError::io(path, e))?;
    Ok(Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}

/// `target` relative to the folder `base`, both made absolute and canonical; `None` when they
/// share no root (another drive).
fn relative_to(target: &Path, base: &Path) -> Option<PathBuf> {
    let t = std::fs::canonicalize(target).ok()?;
    let b = std::fs::canonicalize(base).ok()?;
    let (tc, bc): (Vec<Component>, Vec<Component>) = (t.components().collect(), b.components().collect());
    let common = tc.iter().zip(&bc).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return None;
    }
    let mut r = PathBuf::new();
    for _ in common..bc.len() {
        r.push("..");
    }
    for c in &tc[common..] {
        r.push(c.as_os_str());
    }
    Some(r)
}

/// The folder a session file lies in (`.` for a bare file name).
fn folder(session_path: &Path) -> PathBuf {
    match session_path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

impl Session {
    /// A session of `mesh` with no cuts yet: the mesh file (an absolute path, `None` when there
    /// is none) and its SHA-256, the parameters for the next stroke, one part, all labels 0.
    pub fn for_mesh(mesh: &Mesh, path: Option<String>, sha256: Option<String>, params: SessionParams) -> Self {
        Session {
            format: FORMAT.into(),
            version: VERSION,
            mesh: MeshRef {
                path,
                sha256,
                n_vertices: mesh.n_file_vertices(),
                n_faces: mesh.n_file_faces(),
                load: mesh.load_options(),
            },
            params,
            cuts: Vec::new(),
            parts: vec![SessionPart::from(&PartInfo::new(0))],
            labels: vec![0; mesh.n_file_faces()],
            repaired_ids: false,
        }
    }

    /// Records the state of a Segmenter whose mesh was read from `mesh_path` (`None`: a mesh with
    /// no file, which replays only with [`Session::replay_on`]).
    pub fn from_segmenter(mesh_path: Option<&Path>, s: &Segmenter) -> Result<Self> {
        let (path, sha256) = match mesh_path {
            Some(p) => {
                let abs = std::fs::canonicalize(p).map_err(|e| HarmsegError::io(p, e))?;
                (Some(abs.to_string_lossy().into_owned()), Some(file_sha256(&abs)?))
            }
            None => (None, None),
        };
        Ok(Session::of_document(s.mesh(), path, sha256, SessionParams::new(&s.params, s.boundary), &s.document()))
    }

    /// The session of a Segmenter's [`Document`] on `mesh`: the mesh file (an absolute path,
    /// `None` when there is none) and the SHA-256 taken when it was read, the parameters for the
    /// next stroke, every cut with its strokes and marks, the parts and the labels, in file
    /// vertex ids and file triangles so that the session addresses the file itself. The one
    /// place a session is assembled: [`Session::from_segmenter`] and the viewer (which keeps the
    /// Segmenter on its worker and saves the document it publishes) both come here.
    pub fn of_document(mesh: &Mesh, path: Option<String>, sha256: Option<String>, params: SessionParams, doc: &Document) -> Self {
        let to_file = |strokes: &[Vec<usize>]| -> Vec<Vec<usize>> {
            strokes.iter().map(|st| st.iter().map(|&v| mesh.vertex_to_file(v)).collect()).collect()
        };
        Session {
            cuts: doc
                .cuts
                .iter()
                .map(|c| SessionCut {
                    strokes: to_file(&c.strokes),
                    inside: to_file(&c.inside),
                    outside: to_file(&c.outside),
                    params: Some(SessionParams::new(&c.params, c.boundary)),
                    row: c.row,
                })
                .collect(),
            parts: doc.parts.iter().map(SessionPart::from).collect(),
            labels: mesh.labels_to_file(&doc.labels),
            ..Session::for_mesh(mesh, path, sha256, params)
        }
    }

    /// The session as JSON text, with the mesh path relative to the folder `dir`.
    pub fn to_json(&self, dir: &Path) -> Result<String> {
        self.encode(Some(dir))
    }

    /// The session as JSON text with the mesh path absolute, for a session kept in memory
    /// (Blender stores it on the mesh) rather than in a file; [`Session::from_json`] reads it
    /// back from anywhere.
    pub fn to_json_absolute(&self) -> Result<String> {
        self.encode(None)
    }

    fn encode(&self, dir: Option<&Path>) -> Result<String> {
        let mut out = self.clone();
        out.format = FORMAT.into();
        out.version = VERSION;
        if let (Some(p), Some(dir)) = (&self.mesh.path, dir) {
            let abs = Path::new(p);
            out.mesh.path = Some(match relative_to(abs, dir) {
                Some(r) => r.to_string_lossy().into_owned(),
                None => p.clone(),
            });
        }
        if self.repaired_ids {
            return Err(HarmsegError::InvalidParameter(
                "a version 1 viewer session holds repaired-mesh ids: replay it and save the Segmenter".into(),
            ));
        }
        serde_json::to_string_pretty(&out).map_err(|e| HarmsegError::Failed(format!("cannot encode the session: {e}")))
    }

    /// Writes the session as pretty JSON, atomically, with the mesh path relative to the
    /// session file's folder.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = self.to_json(&folder(path))?;
        write_atomic(path, |w| w.write_all(text.as_bytes()))
    }

    /// Reads a session file (version 2, or either version 1 variant), checking its format and
    /// version; a relative mesh path is resolved against the session file's folder.
    pub fn load(path: &Path) -> Result<Self> {
        // Bytes, not a String: a file that is not UTF-8 is a parse error, not an I/O error.
        let bytes = std::fs::read(path).map_err(|e| HarmsegError::io(path, e))?;
        Self::from_json(&bytes, &folder(path)).map_err(|e| match e {
            HarmsegError::Parse { message, .. } => HarmsegError::parse(path, message),
            e => e,
        })
    }

    /// Parses session JSON; a relative mesh path is resolved against the folder `dir`.
    pub fn from_json(bytes: &[u8], dir: &Path) -> Result<Self> {
        let here = Path::new("<session>");
        let head: serde_json::Value =
            serde_json::from_slice(bytes).map_err(|e| HarmsegError::parse(here, format!("not JSON: {e}")))?;
        if head.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
            return Err(HarmsegError::parse(here, format!("not a harmseg session (its \"format\" is not \"{FORMAT}\")")));
        }
        let version = head.get("version").and_then(|v| v.as_u64()).unwrap_or(0);
        let invalid = |e: serde_json::Error| HarmsegError::parse(here, format!("invalid session: {e}"));
        let mut s: Session = match version {
            2 => serde_json::from_value(head).map_err(invalid)?,
            1 if head.get("mesh").is_some_and(|m| m.is_object()) => {
                let v1: LibraryV1 = serde_json::from_value(head).map_err(invalid)?;
                v1.upgrade()
            }
            1 => {
                let v1: ViewerV1 = serde_json::from_value(head).map_err(invalid)?;
                v1.upgrade()
            }
            _ => {
                return Err(HarmsegError::parse(
                    here,
                    format!("session version {version} is not supported (this harmseg reads versions 1 and {VERSION})"),
                ))
            }
        };
        if let Some(p) = &s.mesh.path {
            let p = PathBuf::from(p);
            if p.is_relative() {
                s.mesh.path = Some(dir.join(p).to_string_lossy().into_owned());
            }
        }
        Ok(s)
    }

    /// The mesh file, resolved (`None` when the session's mesh has no file).
    pub fn mesh_path(&self) -> Option<PathBuf> {
        self.mesh.path.as_ref().map(PathBuf::from)
    }

    /// Loads the mesh (checking its hash), replays every cut and checks the labels
    /// ([`ReplayCheck::Tolerant`]).
    pub fn replay(&self) -> Result<Segmenter> {
        self.replay_with(&Progress::none())
    }

    /// [`Session::replay`], reporting each stage to `progress`.
    pub fn replay_with(&self, progress: &Progress) -> Result<Segmenter> {
        Ok(self.replay_checked(None, ReplayCheck::Tolerant, progress)?.segmenter)
    }

    /// Replays the session on `mesh` (`None`: the session's mesh file, its hash checked) and
    /// compares the labels with the session's under `check`; the result counts the triangles
    /// whose label differs, for the caller to warn about.
    pub fn replay_checked(&self, mesh: Option<Arc<Mesh>>, check: ReplayCheck, progress: &Progress) -> Result<Replayed> {
        let mesh = match mesh {
            Some(m) => m,
            None => self.load_mesh(progress)?,
        };
        let segmenter = self.replay_cuts(mesh, progress)?;
        let (differing, total) = self.differing(&segmenter);
        let refuse = match check {
            ReplayCheck::Strict => differing > 0,
            ReplayCheck::Tolerant => differing as f64 > REPLAY_TOLERANCE * total as f64,
        };
        if refuse {
            let limit = match check {
                ReplayCheck::Strict => "none may (strict)".to_string(),
                ReplayCheck::Tolerant => format!("more than {}%", 100.0 * REPLAY_TOLERANCE),
            };
            return Err(HarmsegError::Failed(format!(
                "replaying the session's cuts does not reproduce its labels: {differing} of {total} triangles differ, \
                 {limit} (was it made by another version?)"
            )));
        }
        Ok(Replayed { segmenter, differing, total })
    }

    /// The session's mesh file, read as it was (its load options), refused if its hash changed.
    fn load_mesh(&self, progress: &Progress) -> Result<Arc<Mesh>> {
        let mesh_path = self.mesh_path().ok_or_else(|| {
            HarmsegError::InvalidParameter(
                "the session's mesh has no file (it was made from arrays or the generated sample): replay it on the mesh"
                    .into(),
            )
        })?;
        progress.stage("reading the mesh", 0.0)?;
        let hash = file_sha256(&mesh_path)?;
        if let Some(h) = &self.mesh.sha256 {
            if &hash != h {
                return Err(HarmsegError::InvalidParameter(format!(
                    "the mesh '{}' has changed since the session was saved (SHA-256 {hash}, the session has {h})",
                    mesh_path.display()
                )));
            }
        }
        Ok(Arc::new(Mesh::load_with(&mesh_path, &self.mesh.load.unwrap_or_default())?))
    }

    /// Loads `path` as the session's mesh was loaded (its load options), without the hash check:
    /// another copy of the mesh (`harmseg replay --mesh`). Its counts are checked by the replay.
    pub fn load_mesh_from(&self, path: &Path) -> Result<Arc<Mesh>> {
        Ok(Arc::new(Mesh::load_with(path, &self.mesh.load.unwrap_or_default())?))
    }

    /// Replays every cut on `mesh` (the mesh the session was made on, e.g. from arrays) and
    /// checks the labels.
    pub fn replay_on(&self, mesh: Arc<Mesh>) -> Result<Segmenter> {
        self.replay_on_with(mesh, &Progress::none())
    }

    /// [`Session::replay_on`], reporting each cut to `progress`.
    pub fn replay_on_with(&self, mesh: Arc<Mesh>, progress: &Progress) -> Result<Segmenter> {
        Ok(self.replay_checked(Some(mesh), ReplayCheck::Tolerant, progress)?.segmenter)
    }

    /// Every cut replayed on `mesh`, with the session's parameters and parts.
    fn replay_cuts(&self, mesh: Arc<Mesh>, progress: &Progress) -> Result<Segmenter> {
        // A version 1 viewer file has no counts (0 and 0).
        let known = self.mesh.n_vertices > 0 || self.mesh.n_faces > 0;
        if known && (mesh.n_file_vertices() != self.mesh.n_vertices || mesh.n_file_faces() != self.mesh.n_faces) {
            return Err(HarmsegError::InvalidParameter(format!(
                "the session is for a mesh of {} vertices and {} triangles, this one has {} and {}",
                self.mesh.n_vertices,
                self.mesh.n_faces,
                mesh.n_file_vertices(),
                mesh.n_file_faces()
            )));
        }
        let (params, boundary) = self.params.params()?;
        let mut s = Segmenter::new(mesh, params.clone())?;
        let n = self.cuts.len();
        for (i, cut) in self.cuts.iter().enumerate() {
            progress.stage("replaying the cuts", i as f32 / n.max(1) as f32)?;
            let (p, b) = match &cut.params {
                Some(cp) => cp.params()?,
                None => (params.clone(), boundary),
            };
            s.params = p;
            s.boundary = b;
            let input = CutInput::new(cut.strokes.clone()).with_marks(cut.inside.clone(), cut.outside.clone());
            let input = if self.repaired_ids {
                input
            } else {
                input.from_file(s.mesh()).map_err(|e| at_cut(i, e))?
            };
            let mut seg = s.propose(&input).map_err(|e| at_cut(i, e))?;
            // A picked row that is the score's own choice is no pick.
            if let Some(r) = cut.row.filter(|&r| r != seg.best) {
                seg = s.choose_row(&seg, Some(r)).map_err(|e| at_cut(i, e))?;
            }
            s.accept(&seg).map_err(|e| at_cut(i, e))?;
        }
        s.params = params;
        s.boundary = boundary;
        for (label, part) in self.parts.iter().enumerate().take(s.n_parts()) {
            s.set_part(label, part.into())?;
        }
        Ok(s)
    }

    /// (triangles whose replayed label differs from the session's, the session's triangles);
    /// (0, 0) for a session without labels (version 1).
    fn differing(&self, s: &Segmenter) -> (usize, usize) {
        if self.labels.is_empty() {
            return (0, 0);
        }
        let replayed = s.mesh().labels_to_file(s.labels());
        let differ = if replayed.len() == self.labels.len() {
            replayed.iter().zip(&self.labels).filter(|(a, b)| a != b).count()
        } else {
            replayed.len().max(self.labels.len())
        };
        (differ, self.labels.len())
    }
}

/// The share of triangles whose replayed label may differ from the session's under
/// [`ReplayCheck::Tolerant`] (docs/SESSION.md).
pub const REPLAY_TOLERANCE: f64 = 0.01;

/// How a replay compares its labels with the session's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReplayCheck {
    /// A tie broken differently (another CPU, solver or version) moves a few faces and the
    /// user's work still opens, with the count ([`Replayed::differing`]); more than
    /// [`REPLAY_TOLERANCE`] of the triangles is another segmentation and refused.
    #[default]
    Tolerant,
    /// Any difference is refused.
    Strict,
}

/// A replayed session: the Segmenter and how many of its triangles' labels differ from the
/// session's (to warn about).
pub struct Replayed {
    pub segmenter: Segmenter,
    pub differing: usize,
    pub total: usize,
}

fn at_cut(i: usize, e: HarmsegError) -> HarmsegError {
    match e {
        HarmsegError::Failed(m) => HarmsegError::Failed(format!("replaying cut {}: {m}", i + 1)),
        HarmsegError::InvalidStroke(m) => HarmsegError::InvalidStroke(format!("replaying cut {}: {m}", i + 1)),
        HarmsegError::InvalidMark(m) => HarmsegError::InvalidMark(format!("replaying cut {}: {m}", i + 1)),
        e => e,
    }
}

/// Version 1 as the library wrote it: one set of parameters, strokes only, no parts.
#[derive(Deserialize)]
struct LibraryV1 {
    mesh: LibraryV1Mesh,
    params: SessionParams,
    cuts: Vec<LibraryV1Cut>,
    labels: Vec<usize>,
}

#[derive(Deserialize)]
struct LibraryV1Mesh {
    path: String,
    sha256: String,
    n_vertices: usize,
    n_faces: usize,
}

#[derive(Deserialize)]
struct LibraryV1Cut {
    strokes: Vec<Vec<usize>>,
}

impl LibraryV1 {
    fn upgrade(self) -> Session {
        let parts = (0..self.labels.iter().max().map_or(1, |m| m + 1)).map(|l| (&PartInfo::new(l)).into()).collect();
        Session {
            format: FORMAT.into(),
            version: VERSION,
            mesh: MeshRef {
                path: Some(self.mesh.path),
                sha256: Some(self.mesh.sha256),
                n_vertices: self.mesh.n_vertices,
                n_faces: self.mesh.n_faces,
                load: None,
            },
            cuts: self.cuts.into_iter().map(|c| SessionCut { strokes: c.strokes, inside: Vec::new(), outside: Vec::new(), params: None, row: None }).collect(),
            params: self.params,
            parts,
            labels: self.labels,
            repaired_ids: false,
        }
    }
}

/// Version 1 as the viewer wrote it: the mesh as a path string (`null` for the generated
/// sample), the viewer's own parameter shape per cut, the accepted row, part names.
#[derive(Deserialize)]
struct ViewerV1 {
    mesh: Option<String>,
    params: ViewerV1Params,
    cuts: Vec<ViewerV1Cut>,
    #[serde(default)]
    parts: Vec<SessionPart>,
}

#[derive(Deserialize)]
struct ViewerV1Cut {
    strokes: Vec<Vec<usize>>,
    params: ViewerV1Params,
    row: usize,
}

#[derive(Deserialize)]
struct ViewerV1Params {
    kind: String,
    sigma: f64,
    formulation: String,
    weight: f64,
    n_isolines: usize,
    score_sigma: f64,
    optimize_boundary: bool,
    boundary_levels: usize,
    #[serde(default)]
    exclude_ends: bool,
    #[serde(default)]
    end_fraction: f64,
}

impl ViewerV1Params {
    fn upgrade(&self) -> SessionParams {
        SessionParams {
            n_isolines: self.n_isolines,
            kind: self.kind.clone(),
            sigma: self.sigma,
            formulation: self.formulation.clone(),
            weight: self.weight,
            t: None,
            score_sigma: self.score_sigma,
            exclude_ends: self.exclude_ends,
            end_fraction: self.end_fraction,
            marks_in_field: false,
            boundary: if self.optimize_boundary { "optimize" } else { "as_cut" }.into(),
            levels: self.boundary_levels,
            eta: 0.5,
            lambda: 1.0,
            snap: None,
        }
    }
}

impl ViewerV1 {
    fn upgrade(self) -> Session {
        // Version 1 viewer files have no hash and no counts (0 and 0: not checked).
        Session {
            format: FORMAT.into(),
            version: VERSION,
            mesh: MeshRef { path: self.mesh, sha256: None, n_vertices: 0, n_faces: 0, load: None },
            params: self.params.upgrade(),
            cuts: self
                .cuts
                .iter()
                .map(|c| SessionCut {
                    strokes: c.strokes.clone(),
                    inside: Vec::new(),
                    outside: Vec::new(),
                    params: Some(c.params.upgrade()),
                    row: Some(c.row),
                })
                .collect(),
            parts: self.parts,
            labels: Vec::new(),
            repaired_ids: true,
        }
    }
}
