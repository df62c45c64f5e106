//! STL (ASCII and binary) through the `stl_io` crate: three vertices per triangle, as the file
//! stores them (`f32`, converted exactly to `f64`); nothing is welded here.

use std::io::{self, Cursor};
use std::path::Path;

use super::arrays::MeshArrays;
use crate::error::{HarmsegError, Result};

pub(super) fn parse_stl(path: &Path, mut bytes: Vec<u8>) -> Result<MeshArrays> {
    // A binary STL is 84 + 50 n bytes, n being the u32 at offset 80. Some exporters start the
    // 80-byte header of a binary file with "solid ", which would make stl_io take it for ASCII:
    // the header means nothing, so blank that word out.
    let binary_size = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
        84 + 50 * u64::from(n) == bytes.len() as u64
    };
    if binary_size {
        if bytes.starts_with(b"solid") {
            bytes[..5].copy_from_slice(b"     ");
        }
    } else if bytes.starts_with(b"solid") && matches!(bytes.get(5), Some(b'\n' | b'\r' | b'\t')) {
        // ASCII STL with an unnamed solid ("solid\n"): stl_io wants "solid " (with a space).
        bytes.insert(5, b' ');
    }

    if bytes.len() < 84 && !bytes.starts_with(b"solid") {
        return Err(HarmsegError::parse(
            path,
            format!(
                "invalid STL: not ASCII (no 'solid' line) and {} bytes is too short for binary STL",
                bytes.len()
            ),
        ));
    }
    let stl_err = |e: io::Error| HarmsegError::parse(path, format!("invalid STL: {e}"));
    let mut cursor = Cursor::new(bytes.as_slice());
    let triangles = stl_io::create_stl_reader(&mut cursor).map_err(stl_err)?;

    // STL stores no topology: three vertices per triangle (welding is the repair's).
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[usize; 3]> = Vec::new();
    for triangle in triangles {
        let triangle = triangle.map_err(stl_err)?;
        let base = vertices.len();
        for vertex in triangle.vertices.iter() {
            vertices.push(vertex.0.map(f64::from));
        }
        faces.push([base, base + 1, base + 2]);
    }
    Ok((vertices, faces))
}
