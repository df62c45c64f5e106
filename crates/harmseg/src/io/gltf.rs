//! glTF 2.0 and GLB through the `gltf` crate: every triangle primitive of the scene's nodes,
//! with the nodes' transforms applied.

use super::MeshArrays;
use crate::error::{HarmsegError, Result};
use base64::Engine as _;
use gltf::mesh::Mode;
use std::path::Path;

type Mat4 = [[f64; 4]; 4];

fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut c = [[0.0; 4]; 4];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[k][j] * b[i][k]).sum();
        }
    }
    c
}

/// Column-major (glTF's) 4x4 of a node, as f64.
fn node_matrix(node: &gltf::Node) -> Mat4 {
    node.transform().matrix().map(|col| col.map(f64::from))
}

fn apply(m: &Mat4, p: [f32; 3]) -> [f64; 3] {
    let p = p.map(f64::from);
    let mut out = [0.0; 3];
    for (r, o) in out.iter_mut().enumerate() {
        *o = m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r];
    }
    out
}

/// The bytes of each buffer: the GLB's binary chunk, a `data:` URI, or a file next to `path`.
fn buffers(path: &Path, doc: &gltf::Document, blob: Option<Vec<u8>>) -> Result<Vec<Vec<u8>>> {
    let mut blob = blob;
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => blob
                .take()
                .ok_or_else(|| HarmsegError::parse(path, "glTF: a buffer refers to the GLB binary chunk, which is missing"))?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, b64) = rest
                        .split_once(";base64,")
                        .ok_or_else(|| HarmsegError::parse(path, "glTF: a data URI buffer is not base64"))?;
                    base64::engine::general_purpose::STANDARD
                        .decode(b64)
                        .map_err(|e| HarmsegError::parse(path, format!("glTF: invalid base64 buffer: {e}")))?
                } else {
                    let file = path.parent().unwrap_or(Path::new(".")).join(uri);
                    std::fs::read(&file).map_err(|e| HarmsegError::io(&file, e))?
                }
            }
        };
        if data.len() < buffer.length() {
            return Err(HarmsegError::parse(
                path,
                format!("glTF: buffer {} has {} bytes, {} declared", buffer.index(), data.len(), buffer.length()),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// Every triangle primitive, transformed; vertices in order of appearance, nothing welded.
pub(super) fn parse_gltf(path: &Path, bytes: &[u8]) -> Result<MeshArrays> {
    let g = gltf::Gltf::from_slice(bytes).map_err(|e| HarmsegError::parse(path, format!("glTF: {e}")))?;
    let gltf::Gltf { document, blob } = g;
    let data = buffers(path, &document, blob)?;
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[usize; 3]> = Vec::new();
    let roots: Vec<gltf::Node> = match document.default_scene().or_else(|| document.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => document.nodes().collect(),
    };
    const IDENTITY: Mat4 = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    // Depth-first, with a depth bound (the crate validates the node graph, this guards cycles).
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots.into_iter().rev().map(|n| (n, IDENTITY, 0)).collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 256 {
            return Err(HarmsegError::parse(path, "glTF: the node hierarchy is deeper than 256 (a cycle?)"));
        }
        let m = mul(&parent, &node_matrix(&node));
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                let mode = prim.mode();
                if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                    continue;
                }
                let reader = prim.reader(|b| data.get(b.index()).map(|d| d.as_slice()));
                let Some(pos) = reader.read_positions() else { continue };
                let base = vertices.len();
                vertices.extend(pos.map(|p| apply(&m, p)));
                let n = vertices.len() - base;
                let idx: Vec<usize> = match reader.read_indices() {
                    Some(i) => i.into_u32().map(|x| x as usize).collect(),
                    None => (0..n).collect(),
                };
                if let Some(&bad) = idx.iter().find(|&&i| i >= n) {
                    return Err(HarmsegError::parse(
                        path,
                        format!("glTF: mesh {} has index {bad} past its {n} vertices", mesh.index()),
                    ));
                }
                let tri = |a: usize, b: usize, c: usize| [base + idx[a], base + idx[b], base + idx[c]];
                match mode {
                    Mode::Triangles => faces.extend((0..idx.len() / 3).map(|t| tri(3 * t, 3 * t + 1, 3 * t + 2))),
                    Mode::TriangleStrip => faces.extend((2..idx.len()).map(|k| {
                        if k % 2 == 0 { tri(k - 2, k - 1, k) } else { tri(k - 1, k - 2, k) }
                    })),
                    _ => faces.extend((2..idx.len()).map(|k| tri(0, k - 1, k))),
                }
            }
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, m, depth + 1));
        }
    }
    Ok((vertices, faces))
}
