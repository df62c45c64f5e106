//! Saving: labels (`.seg`), parts (PLY / OBJ) and the session (the library's format).

use super::viewer::ViewerState;
use harmseg::session::{Session, SessionParams};
use std::path::{Path, PathBuf};

impl ViewerState {
    // ---- saving --------------------------------------------------------------------------

    /// Writes the accepted labels as a `.seg` file: one label per triangle of the mesh's file
    /// (the library maps the repaired mesh's labels back, `harmseg::export::file_labels`).
    pub fn export_seg(&mut self, path: &Path) -> Result<(), String> {
        let d = self.data.as_ref().ok_or("no mesh")?;
        let labels = harmseg::export::file_labels(&d.mesh, self.labels()).map_err(|e| e.to_string())?;
        harmseg::io::write_seg(path, &labels).map_err(|e| e.to_string())?;
        self.dirty = false;
        self.status = format!("labels written to {}", path.display());
        Ok(())
    }

    /// Writes the parts: a `.ply` with one color per face, or (any other extension, e.g.
    /// `.obj`) one mesh file per part named `<stem>_<label>_<name>.<ext>`. Both are the file's
    /// own triangles (`harmseg::export`), so they address the file as its labels do.
    pub fn export_parts(&mut self, path: &Path) -> Result<Vec<PathBuf>, String> {
        let d = self.data.as_ref().ok_or("no mesh")?;
        let m = &d.mesh;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        let labels = harmseg::export::file_labels(m, self.labels()).map_err(|e| e.to_string())?;
        if ext == "ply" {
            let colors: Vec<[u8; 3]> = labels.iter().map(|&l| self.part_color_u8(l)).collect();
            harmseg::io::write_ply_with_face_colors(path, m.file_vertices(), m.file_faces(), &colors)
                .map_err(|e| e.to_string())?;
            self.status = format!("parts written to {}", path.display());
            return Ok(vec![path.to_path_buf()]);
        }
        let stem = path
            .file_stem()
            .map_or("part".into(), |s| s.to_string_lossy().to_string());
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut out = Vec::new();
        for label in 0..self.n_parts() {
            let (verts, faces) = harmseg::export::part_mesh(m, &labels, label);
            let name: String = self
                .part_name(label)
                .chars()
                .map(|c| if c.is_alphanumeric() || c == '-' { c } else { '_' })
                .collect();
            let file = dir.join(format!(
                "{stem}_{label}_{name}.{}",
                if ext.is_empty() { "obj" } else { &ext }
            ));
            harmseg::io::write_mesh(&file, &verts, &faces).map_err(|e| e.to_string())?;
            out.push(file);
        }
        self.status = format!("{} parts written next to {}", out.len(), path.display());
        Ok(out)
    }

    /// The document as the library's session (docs/SESSION.md), assembled by the library from
    /// the document the worker's Segmenter published ([`harmseg::session::Session::of_document`]):
    /// the mesh file (`None` for the generated sample, which then replays on the sample) with the
    /// hash taken when it was read, and the parameters for the next stroke. Refused while the
    /// worker still has a change to publish (the session would miss it).
    pub fn session(&self) -> Result<Session, String> {
        let d = self.data.as_ref().ok_or("no mesh is open")?;
        if self.document_pending() {
            return Err("the last change is still being applied: save again in a moment".into());
        }
        let path = d.path.as_ref().map(|p| p.to_string_lossy().into_owned());
        let params = SessionParams::new(&self.params.params, self.params.boundary);
        Ok(Session::of_document(&d.mesh, path, d.sha256.clone(), params, &self.doc.document))
    }

    /// Saves the session (the library writes it atomically, the mesh path relative to `path`).
    /// While the worker still has a change to publish (a cut just accepted), the save waits for
    /// it without blocking: it is written when the document arrives (an error then shows in
    /// [`ViewerState::error`]).
    pub fn save_session(&mut self, path: &Path) -> Result<(), String> {
        if self.document_pending() && self.data.is_some() {
            self.deferred_save = Some(path.to_path_buf());
            self.status = format!("saving to {} once the last change is applied", path.display());
            return Ok(());
        }
        self.session()?.save(path).map_err(|e| e.to_string())?;
        self.dirty = false;
        self.session_path = Some(path.to_path_buf());
        self.status = format!("session saved to {}", path.display());
        Ok(())
    }
}
