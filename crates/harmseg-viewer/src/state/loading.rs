//! Opening a mesh, the sample or a session on a loading thread (never the UI thread): a session
//! is the library's file, replayed by the library.

use super::mesh_data::MeshData;
use super::params::CutParams;
use super::proposal::{DocumentView, Draft};
use super::tickets::{JobOutput, Loaded, Progress};
use super::viewer::ViewerState;
use crate::camera::Camera;
use crate::worker::Worker;
use harmseg::session::Session;
use harmseg::{Mesh, Segmenter};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

impl ViewerState {
    // ---- loading -------------------------------------------------------------------------

    /// Starts loading the generated sample.
    pub fn open_sample(&mut self) {
        let params = self.params.clone();
        let job = self.spawn("generating the sample", move |pr| {
            pr.report("polygonizing");
            let mesh = crate::sample::teddy();
            pr.report("building the BVH");
            let data = MeshData::new(mesh, "sample teddy".into(), None);
            fresh(data, params)
        });
        self.load_job = Some(job);
    }

    /// Starts loading a mesh file (OBJ, OFF, PLY, STL) or a session (.json). On failure the
    /// current mesh stays and the error is shown.
    pub fn open_path(&mut self, path: &Path) {
        let path = path.to_path_buf();
        let is_session = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let params = self.params.clone();
        let name = path
            .file_name()
            .map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into());
        let job = self.spawn(&format!("opening {name}"), move |pr| {
            if is_session {
                load_session(&path, pr)
            } else {
                pr.report("reading and validating");
                let mesh = Mesh::load(&path).map_err(|e| e.to_string())?;
                let sha256 = harmseg::session::file_sha256(&path).map_err(|e| e.to_string())?;
                pr.report(format!("building the BVH ({} faces)", mesh.n_faces()));
                let abs = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
                let mut data = MeshData::new(mesh, name, Some(abs));
                data.sha256 = Some(sha256);
                fresh(data, params)
            }
        });
        self.load_job = Some(job);
    }

    /// Installs a loaded mesh, replacing the current one.
    pub(crate) fn install(&mut self, l: Loaded) {
        let camera = Camera::looking_at(l.data.center, l.data.radius);
        self.status = format!(
            "{}: {} vertices, {} faces",
            l.data.name,
            l.data.mesh.n_vertices(),
            l.data.mesh.n_faces()
        );
        self.doc = Arc::new(l.document);
        self.doc_in_flight = 0;
        self.accepting = None;
        self.part_edits.clear();
        self.gen.accepted += 1;
        self.params = l.params;
        // The old worker ends after its current command (its jobs are cancelled first).
        self.cancel_propose();
        self.cancel_prepare();
        let mut segmenter = l.segmenter;
        if let Some(from) = self.preview_from {
            let (_, vertices) = segmenter.preview_sizes();
            segmenter.set_preview(from, vertices);
        }
        self.worker = Some(Worker::start(segmenter, self.wake.clone()));
        self.data = Some(l.data);
        self.session_path = l.session_path;
        self.pending = Draft::default();
        self.drawing = None;
        self.painting = None;
        self.undo_stack.clear();
        self.redo_stack.clear();
        self.dirty = false;
        self.camera = camera;
        self.gen.mesh += 1;
        self.set_proposal(None);
        // Work ahead: the first stroke finds its part factored.
        self.start_prepare(None);
    }

}

/// A fresh state for a loaded mesh.
fn fresh(data: MeshData, params: CutParams) -> Result<JobOutput, String> {
    let mut segmenter = Segmenter::new(data.mesh.clone(), params.params.clone()).map_err(|e| e.to_string())?;
    segmenter.boundary = params.boundary;
    let document = DocumentView::of(segmenter.mesh(), segmenter.document());
    Ok(JobOutput::Loaded(Box::new(Loaded {
        data,
        document,
        segmenter,
        params,
        session_path: None,
    })))
}

/// Loads a session with the library ([`Session::load`] reads version 2 and both version 1
/// variants, the viewer's old files included) and replays its cuts through the library (on the
/// loading thread): on its mesh file, or on the generated sample for a session without one.
fn load_session(path: &Path, pr: &Progress) -> Result<JobOutput, String> {
    pr.report("reading the session");
    let s = Session::load(path).map_err(|e| e.to_string())?;
    let never = AtomicBool::new(false);
    let report = |stage: &str, f: f32| pr.report(format!("{stage} {:.0}%", 100.0 * f.clamp(0.0, 1.0)));
    let lp = harmseg::Progress { report: &report, cancel: &never };
    let (segmenter, name, mesh_path, sha256) = match s.mesh_path() {
        None => {
            pr.report("generating the sample");
            let mesh = Arc::new(crate::sample::teddy());
            let seg = s.replay_on_with(mesh, &lp).map_err(|e| e.to_string())?;
            (seg, "sample teddy".to_string(), None, None)
        }
        Some(mp) => {
            let seg = s.replay_with(&lp).map_err(|e| e.to_string())?;
            let sha = match &s.mesh.sha256 {
                Some(h) => h.clone(),
                None => harmseg::session::file_sha256(&mp).map_err(|e| e.to_string())?,
            };
            let name = mp.file_name().map_or_else(|| mp.display().to_string(), |n| n.to_string_lossy().into());
            let abs = std::fs::canonicalize(&mp).unwrap_or(mp);
            (seg, name, Some(abs), Some(sha))
        }
    };
    pr.report("building the BVH");
    let mut data = MeshData::from_arc(segmenter.mesh().clone(), name, mesh_path);
    data.sha256 = sha256;
    let document = DocumentView::of(segmenter.mesh(), segmenter.document());
    Ok(JobOutput::Loaded(Box::new(Loaded {
        data,
        document,
        params: CutParams::new(segmenter.params.clone(), segmenter.boundary),
        segmenter,
        session_path: Some(path.to_path_buf()),
    })))
}
