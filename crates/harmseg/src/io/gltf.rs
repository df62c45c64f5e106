//! glTF 2.0 and GLB through the `gltf` crate: every triangle primitive of the scene's nodes,
//! with the nodes' transforms applied.

use super::arrays::MeshArrays;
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

/// What the `gltf` crate assumes of a file and does not check (found by the property tests,
/// `tests/prop_parsers.rs`), checked before it is asked: a GLB header's length of at least the
/// header's 12 bytes, and, before its validation runs, every primitive's accessor ids in range
/// (its validation indexes the POSITION accessor without a check).
fn check_before_crate(path: &Path, bytes: &[u8], root: Option<&gltf::json::Root>) -> Result<()> {
    let bad = |m: String| Err(HarmsegError::parse(path, format!("glTF: {m}")));
    if root.is_none() && bytes.starts_with(b"glTF") {
        if bytes.len() < 12 {
            return bad(format!("the GLB header needs 12 bytes, the file has {}", bytes.len()));
        }
        let length = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if length < 12 {
            return bad(format!("the GLB header declares a length of {length} bytes, less than the header itself"));
        }
    }
    if let Some(root) = root {
        let n = root.accessors.len();
        for (m, mesh) in root.meshes.iter().enumerate() {
            for (p, prim) in mesh.primitives.iter().enumerate() {
                let targets = prim.targets.iter().flatten().flat_map(|t| [t.positions, t.normals, t.tangents]).flatten();
                let ids = prim.attributes.values().copied().chain(prim.indices).chain(targets);
                for id in ids {
                    if id.value() >= n {
                        return bad(format!("mesh {m} primitive {p} uses accessor {}, the file has {n}", id.value()));
                    }
                }
            }
        }
    }
    Ok(())
}

/// The crate's own validation (`Gltf::from_slice` without the parts it does unchecked).
fn validate(path: &Path, root: &gltf::json::Root) -> Result<()> {
    use gltf::json::validation::Validate;
    let mut first: Option<String> = None;
    root.validate(root, gltf::json::Path::new, &mut |p, e| {
        first.get_or_insert_with(|| format!("{}: {e}", p()));
    });
    match first {
        None => Ok(()),
        Some(m) => Err(HarmsegError::parse(path, format!("glTF: invalid document: {m}"))),
    }
}

/// Checks an accessor before the crate's iterators read it, which index by the declared count,
/// offset and stride without checking them against the data (a stride below the element's size
/// panics there): `elem` bytes per element, `ok_type` the element types allowed. `Ok(false)` for
/// an accessor with nothing to read (no buffer view, or no element).
fn check_accessor(
    path: &Path,
    acc: &gltf::Accessor,
    data: &[Vec<u8>],
    what: &str,
    ok_type: &dyn Fn(gltf::accessor::DataType, gltf::accessor::Dimensions) -> bool,
) -> Result<bool> {
    let bad = |m: String| Err(HarmsegError::parse(path, format!("glTF: accessor {} ({what}) {m}", acc.index())));
    if !ok_type(acc.data_type(), acc.dimensions()) {
        return bad(format!("has type {:?} {:?}, not one harmseg reads", acc.data_type(), acc.dimensions()));
    }
    if acc.sparse().is_some() {
        return bad("is sparse, which harmseg does not read".into());
    }
    let Some(view) = acc.view() else { return Ok(false) };
    if acc.count() == 0 {
        return Ok(false);
    }
    let elem = acc.size();
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return bad(format!("has a stride of {stride} bytes, less than its {elem}-byte elements"));
    }
    let buffer_len = data.get(view.buffer().index()).map_or(0, Vec::len);
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|e| e > buffer_len) {
        return bad(format!("has a buffer view past the end of its buffer ({buffer_len} bytes)"));
    }
    let end = stride
        .checked_mul(acc.count() - 1)
        .and_then(|x| x.checked_add(elem))
        .and_then(|x| x.checked_add(acc.offset()));
    if end.is_none_or(|e| e > view.length()) {
        return bad(format!(
            "declares {} elements, more than its buffer view's {} bytes hold",
            acc.count(),
            view.length()
        ));
    }
    Ok(true)
}

/// Every triangle primitive, transformed; vertices in order of appearance, nothing welded.
pub(super) fn parse_gltf(path: &Path, bytes: &[u8]) -> Result<MeshArrays> {
    check_before_crate(path, bytes, None)?;
    let g = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| HarmsegError::parse(path, format!("glTF: {e}")))?;
    check_before_crate(path, bytes, Some(g.document.as_json()))?;
    validate(path, g.document.as_json())?;
    let gltf::Gltf { document, blob } = g;
    let data = buffers(path, &document, blob)?;
    // A node graph that is not a forest (a node with several parents) would be walked once per
    // path to each node, exponentially often: at most 4 visits per node. Instancing multiplies a
    // mesh's vertices by the nodes that use it, which a small file may do millions of times: the
    // instances are counted first, and more than 16 vertices per byte of input (and over 16M in
    // all) is refused before anything is allocated for them.
    let n_nodes = document.nodes().len();
    let input_bytes = bytes.len() + data.iter().map(Vec::len).sum::<usize>();
    let max_elements = input_bytes.saturating_mul(16).max(1 << 24);
    let roots: Vec<gltf::Node> = match document.default_scene().or_else(|| document.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => document.nodes().collect(),
    };
    const IDENTITY: Mat4 = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let is_triangles = |mode: Mode| matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan);
    // Depth-first, with a depth bound (the crate validates the node graph, this guards cycles).
    let mut instances: Vec<(gltf::Mesh, Mat4)> = Vec::new();
    let mut elements = 0usize;
    let mut visits = 0usize;
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots.into_iter().rev().map(|n| (n, IDENTITY, 0)).collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 256 {
            return Err(HarmsegError::parse(path, "glTF: the node hierarchy is deeper than 256 (a cycle?)"));
        }
        visits += 1;
        if visits > n_nodes.max(1) * 4 {
            return Err(HarmsegError::parse(
                path,
                "glTF: the node graph is not a tree (a node is the child of several nodes, or of itself)",
            ));
        }
        let m = mul(&parent, &node_matrix(&node));
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives().filter(|p| is_triangles(p.mode())) {
                let n = prim.get(&gltf::Semantic::Positions).map_or(0, |a| a.count());
                elements = elements.saturating_add(n).saturating_add(prim.indices().map_or(n, |a| a.count()));
            }
            if elements > max_elements {
                return Err(HarmsegError::parse(
                    path,
                    format!(
                        "glTF: the scene's nodes instance more than {max_elements} vertices and indices from {input_bytes} bytes"
                    ),
                ));
            }
            instances.push((mesh, m));
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, m, depth + 1));
        }
    }
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[usize; 3]> = Vec::new();
    for (mesh, m) in &instances {
        for prim in mesh.primitives() {
            let mode = prim.mode();
            if !is_triangles(mode) {
                continue;
            }
            use gltf::accessor::{DataType, Dimensions};
            let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else { continue };
            let float3 = |t: DataType, d: Dimensions| t == DataType::F32 && d == Dimensions::Vec3;
            if !check_accessor(path, &pos_acc, &data, "POSITION", &float3)? {
                continue;
            }
            if let Some(acc) = prim.indices() {
                let int = |t: DataType, d: Dimensions| {
                    matches!(t, DataType::U8 | DataType::U16 | DataType::U32) && d == Dimensions::Scalar
                };
                if !check_accessor(path, &acc, &data, "indices", &int)? {
                    continue;
                }
            }
            let reader = prim.reader(|b| data.get(b.index()).map(|d| d.as_slice()));
            let Some(pos) = reader.read_positions() else { continue };
            let idx: Option<Vec<usize>> = reader.read_indices().map(|i| i.into_u32().map(|x| x as usize).collect());
            if prim.indices().is_some() && idx.is_none() {
                continue;
            }
            let base = vertices.len();
            vertices.extend(pos.map(|p| apply(m, p)));
            let n = vertices.len() - base;
            let idx = idx.unwrap_or_else(|| (0..n).collect());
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
    Ok((vertices, faces))
}
