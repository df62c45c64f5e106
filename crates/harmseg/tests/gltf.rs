//! glTF 2.0 / GLB reading: every triangle primitive, node transforms applied, buffers from the
//! GLB chunk, a data URI or a file next to the .gltf. The files are written by hand here, so the
//! expected positions are known exactly.

use base64::Engine as _;
use harmseg::io::read_mesh;
use harmseg::Mesh;
use std::path::PathBuf;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harmseg-gltf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A unit right triangle's 3 positions (f32) then a quad's 4 positions, then the quad's 6 u16
/// indices (padded to 4 bytes).
fn buffer() -> Vec<u8> {
    let mut b = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b
}

/// Node 0 (translation (10, 0, 0), child node 1 scaled by 2) draws the triangle without
/// indices; node 1 draws the quad as an indexed triangle list and as a 4-vertex strip; a
/// points primitive is skipped.
fn json(uri: Option<&str>, len: usize) -> String {
    let uri = uri.map(|u| format!(r#","uri":"{u}""#)).unwrap_or_default();
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
"nodes":[{{"translation":[10,0,0],"mesh":0,"children":[1]}},{{"scale":[2,2,2],"mesh":1}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}},{{"attributes":{{"POSITION":0}},"mode":0}}]}},
 {{"primitives":[{{"attributes":{{"POSITION":1}},"indices":2}},{{"attributes":{{"POSITION":1}},"mode":5}}]}}],
"buffers":[{{"byteLength":{len}{uri}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":48}},{{"buffer":0,"byteOffset":84,"byteLength":12}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
 {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
 {{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}}]}}"#
    )
}

fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while b.len() % 4 != 0 {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

fn check(path: &std::path::Path) {
    let (v, f) = read_mesh(path).unwrap();
    // 3 triangle vertices + 4 (list) + 4 (strip); the points primitive adds nothing.
    assert_eq!(v.len(), 11);
    assert_eq!(f.len(), 1 + 2 + 2);
    // Node 0: translated by 10.
    assert_eq!(&v[..3], &[[10.0, 0.0, 0.0], [11.0, 0.0, 0.0], [10.0, 1.0, 0.0]]);
    // Node 1: scaled by 2, then its parent's translation.
    assert_eq!(&v[3..7], &[[10.0, 0.0, 0.0], [12.0, 0.0, 0.0], [12.0, 2.0, 0.0], [10.0, 2.0, 0.0]]);
    assert_eq!(f[0], [0, 1, 2]);
    assert_eq!(&f[1..3], &[[3, 4, 5], [3, 5, 6]]);
    // The strip 0 1 2 3 gives (0 1 2) and (2 1 3), every other one flipped to keep orientation.
    assert_eq!(&f[3..5], &[[7, 8, 9], [9, 8, 10]]);
    // Loading welds the three copies of each shared corner.
    let m = Mesh::load(path).unwrap();
    assert_eq!(m.n_file_faces(), 5);
    assert!(m.repairs().welded_vertices >= 4, "{}", m.repairs());
}

#[test]
fn glb_with_nodes_transforms_and_primitive_modes() {
    let d = dir("glb");
    let bin = buffer();
    let p = d.join("scene.glb");
    std::fs::write(&p, glb(&json(None, bin.len()), &bin)).unwrap();
    check(&p);
}

#[test]
fn gltf_with_data_uri_and_external_buffer() {
    let d = dir("gltf");
    let bin = buffer();
    let b64 = base64::engine::general_purpose::STANDARD.encode(&bin);
    let p = d.join("embedded.gltf");
    std::fs::write(&p, json(Some(&format!("data:application/octet-stream;base64,{b64}")), bin.len())).unwrap();
    check(&p);
    std::fs::write(d.join("scene.bin"), &bin).unwrap();
    let p = d.join("external.gltf");
    std::fs::write(&p, json(Some("scene.bin"), bin.len())).unwrap();
    check(&p);
}

#[test]
fn broken_gltf_gives_a_parse_error() {
    let d = dir("broken");
    let bin = buffer();
    // The buffer is shorter than declared.
    let p = d.join("short.glb");
    std::fs::write(&p, glb(&json(None, bin.len() + 400), &bin)).unwrap();
    let e = read_mesh(&p).unwrap_err();
    assert!(matches!(e, harmseg::HarmsegError::Parse { .. }), "{e}");
    let p = d.join("missing.gltf");
    std::fs::write(&p, json(Some("nowhere.bin"), bin.len())).unwrap();
    assert!(matches!(read_mesh(&p).unwrap_err(), harmseg::HarmsegError::Io { .. }));
    let p = d.join("garbage.glb");
    std::fs::write(&p, b"glTF\x02\x00\x00\x00garbage").unwrap();
    assert!(matches!(read_mesh(&p).unwrap_err(), harmseg::HarmsegError::Parse { .. }));
}
