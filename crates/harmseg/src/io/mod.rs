//! Mesh file I/O: reading triangle meshes (OBJ, OFF, PLY, STL), writing meshes (OBJ, OFF, PLY),
//! writing PLY with per-face colours, reading and writing face-label `.seg` files, and atomic file
//! replacement.
//!
//! Everything here works on plain arrays: vertices `Vec<[f64; 3]>` and triangles
//! `Vec<[usize; 3]>` with 0-based vertex indices. Nothing is validated beyond what is needed to
//! parse the file (an index that is negative or not a number is a parse error, an index past the
//! last vertex is not checked here: the mesh constructor checks that). Polygons are
//! fan-triangulated: a face `(v0, v1, ..., vk)` becomes `(v0, v1, v2), (v0, v2, v3), ...`.
//!
//! Every error names the file: a file that cannot be opened, read or written gives
//! [`HarmsegError::Io`], a file whose contents are not a valid file of its format gives
//! [`HarmsegError::Parse`] (with a line number where the format is text), and an extension that
//! names no supported format gives [`HarmsegError::UnsupportedFormat`]. No function here panics
//! on any file contents.
//!
//! Every writer replaces its target atomically (see [`write_atomic`]): a reader never sees a
//! half-written file, and a failed write leaves the previous file untouched.
//!
//! # Modules
//! This file holds the format dispatch ([`read_mesh`], [`write_mesh`], the format chosen by the
//! extension) and what the formats share; each format has its own module (all private, their
//! public functions re-exported here):
//!
//! * `obj`: OBJ, read through `tobj`, written as text;
//! * `off`: OFF, read and written by a small parser of its own;
//! * `ply`: PLY through `ply-rs-bw`, the reader and the binary writers, including
//!   [`write_ply_with_face_colors`];
//! * `stl`: STL (ASCII and binary), read through `stl_io`;
//! * `gltf`: glTF 2.0 and GLB, read through `gltf`;
//! * `seg`: face-label `.seg` files, [`read_seg`] and [`write_seg`];
//! * `atomic`: atomic file replacement, [`write_atomic`].

use std::fs;
use std::path::Path;

use crate::error::{HarmsegError, Result};

mod arrays;
mod atomic;
mod gltf;
mod obj;
mod off;
mod ply;
mod seg;
mod stl;

use arrays::text_of;
pub use atomic::write_atomic;
pub use ply::write_ply_with_face_colors;
pub use seg::{read_seg, write_seg};


const READ_FORMATS: &str = "obj, off, ply, stl, gltf, glb";
const WRITE_FORMATS: &str = "obj, off, ply";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Obj,
    Off,
    Ply,
    Stl,
    Gltf,
}

/// The format named by the path's extension (case-insensitive).
fn format_of(path: &Path, writing: bool) -> Result<Format> {
    let supported = if writing { WRITE_FORMATS } else { READ_FORMATS };
    let unsupported = |message: String| HarmsegError::UnsupportedFormat {
        path: path.to_path_buf(),
        message,
    };
    let Some(ext) = path.extension() else {
        return Err(unsupported(format!(
            "the file name has no extension; supported formats: {supported}"
        )));
    };
    let ext = ext.to_string_lossy().to_ascii_lowercase();
    let format = match ext.as_str() {
        "obj" => Format::Obj,
        "off" => Format::Off,
        "ply" => Format::Ply,
        "stl" if !writing => Format::Stl,
        "gltf" | "glb" if !writing => Format::Gltf,
        "stl" => {
            return Err(unsupported(format!(
                "writing STL is not supported; supported formats for writing: {supported}"
            )))
        }
        _ => {
            return Err(unsupported(format!(
                "unknown extension '.{ext}'; supported formats: {supported}"
            )))
        }
    };
    Ok(format)
}

/// Reads a triangle mesh; the format is chosen by the extension (case-insensitive): `obj`, `off`,
/// `ply`, `stl`, `gltf` or `glb`.
///
/// Returns the vertex positions and the triangles (0-based vertex indices). Polygons are
/// fan-triangulated (`(v0, vi, vi+1)`). Nothing is validated beyond parsing: an index past the
/// last vertex, a degenerate triangle or an unused vertex is left for the mesh constructor.
///
/// * **OBJ** (through tobj): `v x y z` lines (extra columns such as `w` or colours are ignored)
///   and `f` lines of any number of entries `v`, `v/vt`, `v//vn` or `v/vt/vn`; only the position
///   index is used, so vertices are exactly the file's `v` lines, in file order, never split at
///   texture or normal seams nor at `o`/`g`/`usemtl` boundaries. Negative (relative) indices are resolved.
///   Faces with fewer than 3 vertices (points, lines) and all other statements (`vt`, `vn`,
///   `l`, `p`, `g`, `usemtl`, `mtllib`, ...) are ignored; material files are never opened.
///   Coordinates are parsed as `f64`, so a file written by [`write_mesh`] reads back exactly.
/// * **OFF**: header `OFF` (also `COFF`, `NOFF`, `STOFF`, ... : extra vertex columns are
///   ignored), `#` comments and blank lines allowed, the counts line `nv nf [ne]` (which may also
///   follow `OFF` on the header line), `nv` vertex lines, `nf` face lines `k i j l ...`
///   (0-based; `k >= 3`; trailing colour values ignored).
/// * **PLY** (ASCII, binary little- and big-endian): element `vertex` with scalar properties
///   `x`, `y`, `z` of any numeric type, in any order, among any others; element `face` with an
///   integer list property `vertex_indices` or `vertex_index`. Other elements are skipped.
/// * **STL** (ASCII and binary): three vertices per triangle, as the file stores them (the
///   repair welds them, [`crate::mesh::repair`](mod@crate::mesh::repair)). STL stores `f32`, converted exactly to `f64`.
/// * **glTF 2.0** (`.gltf` with embedded or external buffers, `.glb`): every triangle primitive
///   (triangles, strips and fans) of every node of the default scene (or of every scene's nodes
///   when there is no default), node transforms applied; primitives follow in node order.
///
/// Nothing is welded here: vertices are the file's own, in file order (OBJ, OFF, PLY) or in
/// order of appearance (STL, glTF). [`crate::mesh::repair`](mod@crate::mesh::repair) welds and repairs.
///
/// # Errors
/// [`HarmsegError::UnsupportedFormat`] for an unknown extension, [`HarmsegError::Io`] when the
/// file cannot be read, [`HarmsegError::Parse`] when its contents are malformed (including a
/// negative vertex index or a face with fewer than 3 vertices in OFF or PLY).
#[allow(clippy::type_complexity)] // the plain-array signature is the point
pub fn read_mesh(path: &Path) -> Result<(Vec<[f64; 3]>, Vec<[usize; 3]>)> {
    let format = format_of(path, false)?;
    let bytes = fs::read(path).map_err(|e| HarmsegError::io(path, e))?;
    match format {
        Format::Obj => obj::parse_obj(path, &text_of(&bytes)),
        Format::Off => off::parse_off(path, &text_of(&bytes)),
        Format::Ply => ply::parse_ply(path, &bytes),
        Format::Stl => stl::parse_stl(path, bytes),
        Format::Gltf => gltf::parse_gltf(path, &bytes),
    }
}

/// Writes a triangle mesh; the format is chosen by the extension (case-insensitive):
///
/// * `obj`: `v x y z` lines then `f a b c` lines (1-based indices);
/// * `off`: `OFF`, `nv nf 0`, vertex lines `x y z`, face lines `3 i j k`;
/// * `ply`: **binary little-endian** PLY 1.0, vertex properties `double x, y, z`, faces
///   `list uchar int vertex_indices`.
///
/// Text formats print coordinates with Rust's shortest round-trip `f64` formatting and PLY
/// stores them as `f64`, so [`read_mesh`] gives back exactly the same numbers. The file is
/// replaced atomically ([`write_atomic`]). Nothing is validated (indices are written as given).
///
/// # Errors
/// [`HarmsegError::UnsupportedFormat`] for an extension other than `obj`, `off`, `ply` (STL is
/// read-only), [`HarmsegError::InvalidMesh`] for a PLY whose vertex index does not fit the
/// 32-bit `int` of the format, [`HarmsegError::Io`] when writing fails.
pub fn write_mesh(path: &Path, vertices: &[[f64; 3]], faces: &[[usize; 3]]) -> Result<()> {
    match format_of(path, true)? {
        Format::Obj => write_atomic(path, |w| obj::write_obj_to(w, vertices, faces)),
        Format::Off => write_atomic(path, |w| off::write_off_to(w, vertices, faces)),
        Format::Ply => ply::write_ply_impl(path, vertices, faces, None),
        // `format_of(.., true)` never returns Stl or Gltf.
        Format::Stl | Format::Gltf => Err(HarmsegError::UnsupportedFormat {
            path: path.to_path_buf(),
            message: format!("writing STL is not supported; supported formats: {WRITE_FORMATS}"),
        }),
    }
}

// ---------------------------------------------------------------------------------------------
// Text helpers
// ---------------------------------------------------------------------------------------------
