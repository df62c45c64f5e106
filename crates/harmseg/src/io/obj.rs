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
    match parse_plain(text) {
        Some(arrays) => Ok(arrays),
        None => parse_with_tobj(path, text),
    }
}

/// The fast path for the OBJ files most tools write: the result tobj's path gives, in one pass
/// and without its per-group index maps (5 times faster on a 1M-face file, docs/BENCHMARKS.md,
/// "Loading a 1M-face mesh"). `None` for anything outside that subset, which then goes through
/// tobj for its result or its error: a coordinate or an index that does not parse, an index of
/// 0, before the first vertex or past the last one, a `v` line of fewer than 3 coordinates.
/// What it reads as tobj's path does: comments cut at `#`; each `v` line's first 3 coordinates;
/// `f` entries' position indices (1-based, negative ones relative to the `v` lines before),
/// faces of fewer than 3 entries dropped, n-gons fan-triangulated; every other line ignored
/// (texture coordinates, normals, lines, points, groups, materials).
fn parse_plain(text: &str) -> Option<MeshArrays> {
    let mut vertices: Vec<[f64; 3]> = Vec::with_capacity(text.len() / 80);
    let mut faces: Vec<[usize; 3]> = Vec::with_capacity(text.len() / 40);
    let mut polygon: Vec<usize> = Vec::new();
    for line in text.lines() {
        let l = line.split('#').next().unwrap_or("");
        let mut t = l.split_ascii_whitespace();
        match t.next() {
            Some("v") => {
                let mut p = [0.0f64; 3];
                for c in &mut p {
                    *c = t.next()?.parse().ok()?;
                }
                vertices.push(p);
            }
            Some("f") => {
                polygon.clear();
                for e in t {
                    let i: isize = e.split('/').next().unwrap_or(e).parse().ok()?;
                    let v = match i {
                        0 => return None,
                        1.. => i as usize - 1,
                        _ => vertices.len().checked_sub(i.unsigned_abs())?,
                    };
                    polygon.push(v);
                }
                for k in 2..polygon.len() {
                    faces.push([polygon[0], polygon[k - 1], polygon[k]]);
                }
            }
            _ => {}
        }
    }
    let n = vertices.len();
    faces.iter().flatten().all(|&v| v < n).then_some((vertices, faces))
}

/// The general path, through tobj (see [`parse_obj`]).
fn parse_with_tobj(path: &Path, text: &str) -> Result<MeshArrays> {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// OBJ text with what exporters write: groups, materials, smoothing, texture coordinates and
    /// normals in every face syntax, comments, colours and `w`, negative indices, n-gons, lines,
    /// points, short faces and vertices no face uses. `seed` varies the choices.
    fn exporter_file(seed: u64) -> String {
        let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut next = move |m: u64| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 33) % m
        };
        let mut s = String::from("# exported\nmtllib scene.mtl\n");
        let mut n_v = 0usize;
        for block in 0..6 {
            s.push_str(&format!("o part{block}\nusemtl m{}\ns {}\n", next(3), next(2)));
            for _ in 0..(4 + next(5)) {
                let p = [next(1000) as f64 / 7.0, next(1000) as f64 * -0.013, next(97) as f64 * 1e-3];
                match next(4) {
                    0 => s.push_str(&format!("v {} {} {} 0.5 0.25 1 # coloured\n", p[0], p[1], p[2])),
                    1 => s.push_str(&format!("v {:e} {} {} 1.0\n", p[0], p[1], p[2])),
                    _ => s.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2])),
                }
                s.push_str(&format!("vt {} {}\nvn 0 0 1\n", next(10) as f64 / 10.0, next(10) as f64 / 10.0));
                n_v += 1;
            }
            for _ in 0..(2 + next(6)) {
                let k = 1 + next(5) as usize; // 1 to 5 entries
                let entries: Vec<String> = (0..k)
                    .map(|_| {
                        let v = 1 + next(n_v as u64) as usize;
                        let i = if next(3) == 0 { format!("-{}", n_v + 1 - v) } else { v.to_string() };
                        match next(4) {
                            0 => i,
                            1 => format!("{i}/{}", 1 + next(n_v as u64)),
                            2 => format!("{i}//{}", 1 + next(n_v as u64)),
                            _ => format!("{i}/{}/{}", 1 + next(n_v as u64), 1 + next(n_v as u64)),
                        }
                    })
                    .collect();
                s.push_str(&format!("f {}\n", entries.join(" ")));
            }
            s.push_str(&format!("l 1 2\np 1\ng group{block}\n\n"));
        }
        s.push_str("v 1 2 3\n# an unused last vertex\r\n");
        s
    }

    #[test]
    fn the_plain_reader_gives_tobjs_arrays() {
        let path = Path::new("t.obj");
        for seed in 0..200 {
            let text = exporter_file(seed);
            let plain = parse_plain(&text).unwrap_or_else(|| panic!("seed {seed}: the plain reader refused\n{text}"));
            assert_eq!(plain, parse_with_tobj(path, &text).unwrap(), "seed {seed}\n{text}");
        }
    }

    #[test]
    fn the_plain_reader_leaves_what_it_does_not_read_to_tobj() {
        for text in [
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\n3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf /1 2 3\n",
        ] {
            assert!(parse_plain(text).is_none(), "{text}");
        }
        assert!(parse_plain("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").is_some());
    }
}
