//! OBJ: the reader through the `tobj` crate (positions only, n-gons fan-triangulated, vertices
//! in file order) and a plain-text writer of its own.

use std::io::{self, Write};
use std::path::Path;

use super::arrays::MeshArrays;
use crate::error::{HarmsegError, Result};

/// OBJ through tobj (`single_index: false`, so vertices are never split at UV or normal seams;
/// `use_f64`, so coordinates are exact; n-gons fan-triangulated; `o`/`g`/`usemtl` groups and
/// negative indices as tobj reads them). Vertex ids are the file's `v` lines, in file order,
/// nothing welded (welding is the repair's, [`crate::mesh::repair`](mod@crate::mesh::repair)). tobj numbers each group's
/// vertices by first use, so every `v` line is handed to it with its own line number as its
/// colour, which comes back with each group's vertices.
pub(super) fn parse_obj(path: &Path, text: &str) -> Result<MeshArrays> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // What tobj reads: comments cut (tobj rejects inline ones), faces of fewer than 3 vertices
    // dropped (points and lines are not surface), face entries reduced to the position index,
    // texture and normal lines dropped, each `v` line given its id as its colour.
    let mut cleaned = String::with_capacity(text.len() + text.len() / 4);
    let mut n_v = 0usize;
    for line in text.lines() {
        let l = line.split('#').next().unwrap_or("");
        let mut t = l.split_ascii_whitespace();
        match t.next() {
            Some("v") => {
                cleaned.push('v');
                for c in t.by_ref().take(3) {
                    cleaned.push(' ');
                    cleaned.push_str(c);
                }
                cleaned.push_str(&format!(" {n_v} 0 0\n"));
                n_v += 1;
            }
            Some("f") => {
                let entries: Vec<&str> = t.map(|e| e.split('/').next().unwrap_or(e)).collect();
                if entries.len() >= 3 {
                    cleaned.push('f');
                    for e in entries {
                        cleaned.push(' ');
                        cleaned.push_str(e);
                    }
                    cleaned.push('\n');
                }
            }
            Some("vt" | "vn" | "vp" | "l" | "p") | None => {}
            Some(_) => {
                cleaned.push_str(l);
                cleaned.push('\n');
            }
        }
    }
    let mut reader = io::BufReader::new(cleaned.as_bytes());
    // Materials are never needed: a missing .mtl must not fail the load.
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed))
        .map_err(|e| HarmsegError::parse(path, format!("OBJ: {e}")))?;
    drop(cleaned);
    let mut vertices = vec![[0.0f64; 3]; n_v];
    let mut faces = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let mut file_id = Vec::with_capacity(m.positions.len() / 3);
        for (k, p) in m.positions.chunks_exact(3).enumerate() {
            let id = m.vertex_color.get(3 * k).copied().unwrap_or(-1.0);
            if !(id >= 0.0 && (id as usize) < n_v) {
                return Err(HarmsegError::parse(path, "OBJ: a face uses a vertex that no 'v' line defines"));
            }
            let id = id as usize;
            vertices[id] = [p[0], p[1], p[2]];
            file_id.push(id);
        }
        for t in m.indices.chunks_exact(3) {
            let id = |i: u32| {
                file_id.get(i as usize).copied().ok_or_else(|| HarmsegError::parse(path, format!("OBJ: face index {i} has no position")))
            };
            faces.push([id(t[0])?, id(t[1])?, id(t[2])?]);
        }
    }
    // `v` lines no face uses never reach tobj's groups: read their positions here.
    let mut used = vec![false; n_v];
    for t in &faces {
        for &v in t {
            used[v] = true;
        }
    }
    if used.iter().any(|u| !u) {
        let mut k = 0;
        for line in text.lines() {
            let mut t = line.split('#').next().unwrap_or("").split_ascii_whitespace();
            if t.next() == Some("v") {
                if !used[k] {
                    let mut p = [0.0f64; 3];
                    for c in &mut p {
                        *c = t.next().and_then(|x| x.parse().ok()).unwrap_or(f64::NAN);
                    }
                    vertices[k] = p;
                }
                k += 1;
            }
        }
    }
    Ok((vertices, faces))
}

pub(super) fn write_obj_to(w: &mut dyn Write, vertices: &[[f64; 3]], faces: &[[usize; 3]]) -> io::Result<()> {
    for [x, y, z] in vertices {
        writeln!(w, "v {x} {y} {z}")?;
    }
    for &[a, b, c] in faces {
        // u128: no overflow even for usize::MAX.
        writeln!(w, "f {} {} {}", a as u128 + 1, b as u128 + 1, c as u128 + 1)?;
    }
    Ok(())
}
