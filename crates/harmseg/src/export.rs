//! Getting parts out: each part as its own mesh, the whole mesh with per-face colours, and a
//! distinct colour per label. All writes go through [`crate::io`], so they are atomic.
//!
//! Exports address the file: they write the file's vertices and triangles (including the
//! triangles the repair set aside, [`crate::mesh::repair`](mod@crate::mesh::repair)), one label per file triangle. Labels may be
//! given per face of the repaired mesh (what a [`crate::Segmenter`] holds) or per file triangle.

use crate::error::{HarmsegError, Result};
use crate::io;
use crate::mesh::Mesh;
use std::path::{Path, PathBuf};

/// One label per file triangle, from labels per face of `mesh` or already per file triangle.
///
/// # Errors
/// [`HarmsegError::InvalidParameter`] when the count is neither.
pub fn file_labels(mesh: &Mesh, labels: &[usize]) -> Result<Vec<usize>> {
    if labels.len() == mesh.n_file_faces() {
        Ok(labels.to_vec())
    } else if labels.len() == mesh.n_faces() {
        Ok(mesh.labels_to_file(labels))
    } else {
        Err(HarmsegError::InvalidParameter(format!(
            "{} labels for a mesh of {} faces ({} triangles in its file)",
            labels.len(),
            mesh.n_faces(),
            mesh.n_file_faces()
        )))
    }
}

/// Checks that `labels` has one entry per face (of the mesh or of its file) and uses every
/// label `0..k-1`; returns `k`.
pub fn check_labels(mesh: &Mesh, labels: &[usize]) -> Result<usize> {
    file_labels(mesh, labels)?;
    crate::eval::metrics::contiguous_labels("labels", labels, "labels must be 0..k-1")
}

/// The file triangles of label `part` as a compact mesh (vertices renumbered in increasing file
/// id); `labels` as in [`file_labels`] (a wrong count gives an empty part).
pub fn part_mesh(mesh: &Mesh, labels: &[usize], part: usize) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let labels = file_labels(mesh, labels).unwrap_or_default();
    let mut map = vec![usize::MAX; mesh.n_file_vertices()];
    let faces: Vec<&[usize; 3]> =
        mesh.file_faces().iter().zip(&labels).filter(|(_, &l)| l == part).map(|(f, _)| f).collect();
    for f in &faces {
        for &v in f.iter() {
            map[v] = 0;
        }
    }
    let mut verts = Vec::new();
    for (v, m) in map.iter_mut().enumerate() {
        if *m == 0 {
            *m = verts.len();
            verts.push(mesh.file_vertices()[v]);
        }
    }
    (verts, faces.iter().map(|f| f.map(|v| map[v])).collect())
}

/// Writes every part to `dir/part_<k>.<ext>` (ext: obj, ply or off); returns the paths.
pub fn write_parts(mesh: &Mesh, labels: &[usize], dir: &Path, ext: &str) -> Result<Vec<PathBuf>> {
    let k = check_labels(mesh, labels)?;
    if !matches!(ext, "obj" | "ply" | "off") {
        return Err(HarmsegError::InvalidParameter(format!("parts can be written as obj, ply or off, not '{ext}'")));
    }
    std::fs::create_dir_all(dir).map_err(|e| HarmsegError::io(dir, e))?;
    (0..k)
        .map(|p| {
            let (v, f) = part_mesh(mesh, labels, p);
            let path = dir.join(format!("part_{p}.{ext}"));
            io::write_mesh(&path, &v, &f)?;
            Ok(path)
        })
        .collect()
}

/// A distinct colour for each of `k` labels (golden-ratio hues, fixed saturation and value).
pub fn label_colors(k: usize) -> Vec<[u8; 3]> {
    (0..k)
        .map(|i| {
            let h = (0.08 + i as f64 * 0.618_033_988_749_895).fract() * 6.0;
            let (s, v) = (0.55, 0.95);
            let c = v * s;
            let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
            let (r, g, b) = match h as u32 {
                0 => (c, x, 0.0),
                1 => (x, c, 0.0),
                2 => (0.0, c, x),
                3 => (0.0, x, c),
                4 => (x, 0.0, c),
                _ => (c, 0.0, x),
            };
            let m = v - c;
            [((r + m) * 255.0).round() as u8, ((g + m) * 255.0).round() as u8, ((b + m) * 255.0).round() as u8]
        })
        .collect()
}

/// Writes the whole mesh as PLY with a colour per face from its label.
pub fn write_colored_ply(mesh: &Mesh, labels: &[usize], path: &Path) -> Result<()> {
    let k = check_labels(mesh, labels)?;
    let labels = &file_labels(mesh, labels)?;
    let pal = label_colors(k);
    let colors: Vec<[u8; 3]> = labels.iter().map(|&l| pal[l]).collect();
    io::write_ply_with_face_colors(path, mesh.file_vertices(), mesh.file_faces(), &colors)
}
