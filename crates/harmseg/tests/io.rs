//! Tests of `harmseg::io`: mesh formats, `.seg` files, atomic writes, error kinds.

use std::fs;
use std::path::{Path, PathBuf};

mod common;

use harmseg::error::HarmsegError;
use harmseg::io::*;

/// A fresh, empty folder for one test.
fn test_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("harmseg-io-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn cleanup(dir: &Path) {
    let _ = fs::remove_dir_all(dir);
}

fn file_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// An octahedron with coordinates that are not exact in f32 or in short decimal form.
fn octahedron() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let s = 1.0 / 3.0;
    let vertices = vec![
        [1.0 + s, 0.1, -0.2],
        [-1.0 - s, 1e-17, 0.3],
        [0.7, 123_456_789.123_456_79, std::f64::consts::PI],
        [-0.0, -2.0 / 7.0, 1e-300],
        [0.0, 0.0, 1.0e15 + 0.5],
        [5e-324, -std::f64::consts::E, -1.0],
    ];
    let faces = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    (vertices, faces)
}

fn assert_exact(a: &[[f64; 3]], b: &[[f64; 3]]) {
    assert_eq!(a.len(), b.len());
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        for k in 0..3 {
            assert_eq!(
                p[k].to_bits(),
                q[k].to_bits(),
                "vertex {i} axis {k}: {} vs {}",
                p[k],
                q[k]
            );
        }
    }
}

fn expect_parse(result: harmseg::error::Result<impl std::fmt::Debug>, path: &Path, needle: &str) {
    match result {
        Err(e @ HarmsegError::Parse { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains(&path.display().to_string()),
                "message names no path: {msg}"
            );
            assert!(msg.contains(needle), "message lacks '{needle}': {msg}");
        }
        other => panic!("expected a Parse error, got {other:?}"),
    }
}

#[test]
fn round_trip_obj_off_ply() {
    let dir = test_dir("round-trip");
    let (v, f) = octahedron();
    for ext in ["obj", "off", "ply", "OBJ", "Ply"] {
        let path = dir.join(format!("octa.{ext}"));
        write_mesh(&path, &v, &f).unwrap();
        let (v2, f2) = read_mesh(&path).unwrap();
        assert_exact(&v, &v2);
        assert_eq!(f, f2, "faces differ for .{ext}");
    }
    assert_eq!(
        file_names(&dir).len(),
        5,
        "temporary files left: {:?}",
        file_names(&dir)
    );
    cleanup(&dir);
}

#[test]
fn written_text_formats_look_right() {
    let dir = test_dir("text-formats");
    let v = vec![[0.0, 0.5, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.25]];
    let f = vec![[0, 1, 2]];
    let obj = dir.join("t.obj");
    write_mesh(&obj, &v, &f).unwrap();
    assert_eq!(
        fs::read_to_string(&obj).unwrap(),
        "v 0 0.5 1\nv 1 0 0\nv 0 1 0.25\nf 1 2 3\n"
    );
    let off = dir.join("t.off");
    write_mesh(&off, &v, &f).unwrap();
    assert_eq!(
        fs::read_to_string(&off).unwrap(),
        "OFF\n3 1 0\n0 0.5 1\n1 0 0\n0 1 0.25\n3 0 1 2\n"
    );
    let ply = dir.join("t.ply");
    write_mesh(&ply, &v, &f).unwrap();
    let bytes = fs::read(&ply).unwrap();
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\n\
                  property double y\nproperty double z\nelement face 1\n\
                  property list uchar int vertex_indices\nend_header\n";
    assert!(
        bytes.starts_with(header.as_bytes()),
        "{}",
        String::from_utf8_lossy(&bytes)
    );
    assert_eq!(bytes.len(), header.len() + 3 * 24 + 1 + 12);
    cleanup(&dir);
}

#[test]
fn ply_with_face_colors() {
    let dir = test_dir("ply-colors");
    let (v, f) = octahedron();
    let colors: Vec<[u8; 3]> = (0..f.len() as u8).map(|i| [i, 255 - i, 7]).collect();
    let path = dir.join("colored.ply");
    write_ply_with_face_colors(&path, &v, &f, &colors).unwrap();
    let bytes = fs::read(&path).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains(
        "property list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\n\
         property uchar blue\nend_header\n"
    ));
    // Each face: count byte, 3 ints, 3 colour bytes; the last face is at the end of the file.
    let last = &bytes[bytes.len() - 16..];
    assert_eq!(last[0], 3);
    assert_eq!(&last[13..], &[7, 248, 7]);
    // It still reads as a mesh (the colours are ignored).
    let (v2, f2) = read_mesh(&path).unwrap();
    assert_exact(&v, &v2);
    assert_eq!(f, f2);
    // Colour count must match the face count, and nothing is written then.
    let bad = dir.join("bad.ply");
    let err = write_ply_with_face_colors(&bad, &v, &f, &colors[1..]).unwrap_err();
    assert!(matches!(err, HarmsegError::InvalidParameter(_)), "{err:?}");
    assert!(!bad.exists());
    cleanup(&dir);
}

const ASCII_PLY: &str = "ply\n\
format ascii 1.0\n\
comment extra property, y before x, a quad\n\
element vertex 5\n\
property float y\n\
property float x\n\
property uchar intensity\n\
property float z\n\
element face 2\n\
property list uchar int vertex_indices\n\
end_header\n\
0 0 10 0\n\
0 1 20 0\n\
1 1 30 0\n\
1 0 40 0\n\
0.5 0.5 50 1.5\n\
3 0 1 4\n\
4 0 1 2 3\n";

#[test]
fn ascii_ply_reading() {
    let dir = test_dir("ascii-ply");
    let path = dir.join("quad.ply");
    fs::write(&path, ASCII_PLY).unwrap();
    let (v, f) = read_mesh(&path).unwrap();
    assert_eq!(
        v,
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.5, 0.5, 1.5]
        ]
    );
    assert_eq!(f, vec![[0, 1, 4], [0, 1, 2], [0, 2, 3]]);
    cleanup(&dir);
}

fn push_f64(out: &mut Vec<u8>, x: f64, big: bool) {
    out.extend_from_slice(&if big {
        x.to_be_bytes()
    } else {
        x.to_le_bytes()
    });
}

#[test]
fn binary_little_endian_ply_reading() {
    let dir = test_dir("binary-le-ply");
    // double x y z + float confidence; faces: list uchar uint vertex_index, then an extra
    // element 'edge' that must be skipped.
    let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\n\
property double x\nproperty double y\nproperty double z\nproperty float confidence\n\
element face 2\nproperty list uchar uint vertex_index\n\
element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
        .to_vec();
    let pts = [
        [0.1, 0.2, 0.3],
        [1.0 / 3.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 1e-10],
    ];
    for p in pts {
        for x in p {
            push_f64(&mut bytes, x, false);
        }
        bytes.extend_from_slice(&0.5f32.to_le_bytes());
    }
    bytes.push(3);
    for i in [0u32, 1, 2] {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    bytes.push(4);
    for i in [0u32, 1, 3, 2] {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    bytes.extend_from_slice(&0i32.to_le_bytes());
    bytes.extend_from_slice(&1i32.to_le_bytes());
    let path = dir.join("bin.PLY");
    fs::write(&path, &bytes).unwrap();
    let (v, f) = read_mesh(&path).unwrap();
    assert_exact(&v, &pts);
    assert_eq!(f, vec![[0, 1, 2], [0, 1, 3], [0, 3, 2]]);
    cleanup(&dir);
}

#[test]
fn binary_big_endian_ply_reading() {
    let dir = test_dir("binary-be-ply");
    // float coordinates in the order z x y, signed int list with a short count.
    let mut bytes = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\n\
property float z\nproperty float x\nproperty float y\n\
element face 1\nproperty list short int vertex_indices\nend_header\n"
        .to_vec();
    for [x, y, z] in [[1.0f32, 2.0, 3.0], [4.0, 5.0, 6.5], [-7.0, 8.0, 9.25]] {
        for c in [z, x, y] {
            bytes.extend_from_slice(&c.to_be_bytes());
        }
    }
    bytes.extend_from_slice(&3i16.to_be_bytes());
    for i in [2i32, 0, 1] {
        bytes.extend_from_slice(&i.to_be_bytes());
    }
    let path = dir.join("be.ply");
    fs::write(&path, &bytes).unwrap();
    let (v, f) = read_mesh(&path).unwrap();
    assert_eq!(v, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.5], [-7.0, 8.0, 9.25]]);
    assert_eq!(f, vec![[2, 0, 1]]);
    cleanup(&dir);
}

#[test]
fn ply_errors() {
    let dir = test_dir("ply-errors");
    let negative = dir.join("negative.ply");
    fs::write(&negative, ASCII_PLY.replace("3 0 1 4\n", "3 0 -1 4\n")).unwrap();
    expect_parse(read_mesh(&negative), &negative, "negative vertex index -1");

    let truncated = dir.join("truncated.ply");
    fs::write(&truncated, ASCII_PLY.replace("4 0 1 2 3\n", "")).unwrap();
    expect_parse(read_mesh(&truncated), &truncated, "end of file");

    let no_faces = dir.join("points.ply");
    let points = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                  property float z\nend_header\n0 0 0\n";
    fs::write(&no_faces, points).unwrap();
    expect_parse(read_mesh(&no_faces), &no_faces, "no 'face' element");

    let not_ply = dir.join("garbage.ply");
    fs::write(&not_ply, [0xffu8, 0, 1, 2, 3]).unwrap();
    expect_parse(read_mesh(&not_ply), &not_ply, "");

    let two = dir.join("two.ply");
    fs::write(&two, ASCII_PLY.replace("3 0 1 4\n", "2 0 1\n")).unwrap();
    expect_parse(read_mesh(&two), &two, "face 0 has 2 vertices");
    cleanup(&dir);
}

/// A tetrahedron's four faces, each with its three corners (12 corners, 4 distinct points).
fn tetra_corners() -> [[[f32; 3]; 3]; 4] {
    let a = [0.0, 0.0, 0.0];
    let b = [1.0, 0.0, 0.0];
    let c = [0.0, 1.0, 0.0];
    let d = [0.1, 0.2, 1.0];
    [[a, c, b], [a, b, d], [b, c, d], [c, a, d]]
}

/// STL is read as the file stores it (three vertices per triangle) and welded by the load's
/// repair into the tetrahedron.
fn check_stl_tetra(path: &Path) {
    let (v, f) = read_mesh(path).unwrap();
    assert_eq!((v.len(), f.len()), (12, 4), "STL is read as a triangle soup");
    assert_eq!(f[1], [3, 4, 5]);
    let mesh = harmseg::Mesh::load(path).unwrap();
    check_tetra(mesh.vertices(), mesh.faces());
    assert_eq!(mesh.repairs().welded_vertices, 8);
    let soup = harmseg::Mesh::load_with(path, &harmseg::LoadOptions { strict: false, weld: false }).unwrap();
    assert_eq!((soup.n_vertices(), soup.n_components()), (12, 4), "weld off keeps the file's topology");
}

fn check_tetra(v: &[[f64; 3]], f: &[[usize; 3]]) {
    assert_eq!(v.len(), 4, "{v:?}");
    assert_eq!(f, &[[0, 1, 2], [0, 2, 3], [2, 1, 3], [1, 0, 3]]);
    assert_eq!(v[0], [0.0, 0.0, 0.0]);
    assert_eq!(v[1], [0.0, 1.0, 0.0]);
    assert_eq!(v[2], [1.0, 0.0, 0.0]);
    assert_eq!(v[3], [f64::from(0.1f32), f64::from(0.2f32), 1.0]);
}

#[test]
fn ascii_stl_reads_as_soup_and_loads_welded() {
    let dir = test_dir("ascii-stl");
    let mut text = String::from("solid tetra\n");
    for tri in tetra_corners() {
        text.push_str("  facet normal 0 0 0\n    outer loop\n");
        for p in tri {
            text.push_str(&format!("      vertex {} {} {}\n", p[0], p[1], p[2]));
        }
        text.push_str("    endloop\n  endfacet\n");
    }
    text.push_str("endsolid tetra\n");
    let path = dir.join("tetra.stl");
    fs::write(&path, &text).unwrap();
    check_stl_tetra(&path);

    // An unnamed solid ("solid" alone on its line) and -0.0 welded with 0.0.
    let unnamed = dir.join("unnamed.stl");
    let text2 =
        text.replacen("solid tetra\n", "solid\n", 1)
            .replacen("vertex 0 0 0", "vertex -0 0 -0", 1);
    fs::write(&unnamed, text2).unwrap();
    check_stl_tetra(&unnamed);
    cleanup(&dir);
}

#[test]
fn binary_stl_reads_as_soup_and_loads_welded() {
    let dir = test_dir("binary-stl");
    // The header starts with "solid " as some exporters write it: still binary.
    let mut bytes = vec![b' '; 80];
    bytes[..12].copy_from_slice(b"solid tetra ");
    bytes.extend_from_slice(&4u32.to_le_bytes());
    for tri in tetra_corners() {
        bytes.extend_from_slice(&[0u8; 12]);
        for p in tri {
            for c in p {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0u8; 2]);
    }
    let path = dir.join("tetra.STL");
    fs::write(&path, &bytes).unwrap();
    check_stl_tetra(&path);

    let truncated = dir.join("truncated.stl");
    fs::write(&truncated, &bytes[..bytes.len() - 10]).unwrap();
    expect_parse(read_mesh(&truncated), &truncated, "STL");
    cleanup(&dir);
}

#[test]
fn obj_quad_and_uv_seam_stay_welded() {
    let dir = test_dir("obj");
    let text = "# a quad and a triangle, split into groups and materials, with uv seams\n\
mtllib missing.mtl\n\
o thing\n\
v 0 0 0\n\
v 1 0 0\n\
v 1 1 0\n\
v 0 1 0\n\
v 2 0 0 1\n\
vt 0 0\n\
vt 1 0\n\
vt 1 1\n\
vt 0 1\n\
vt 0.5 0.5\n\
vn 0 0 1\n\
g left\n\
usemtl red\n\
f 1/5/1 2/4/1 3/3/1 4/2/1\n\
g right\n\
usemtl blue\n\
s 1\n\
f 2/1/1 5/2/1 3/1/1 # different uv indices for shared positions\n\
f -4//1 -1//1 -3//1\n\
l 1 2\n\
f 1\n";
    let path = dir.join("seam.obj");
    fs::write(&path, text).unwrap();
    let (v, f) = read_mesh(&path).unwrap();
    assert_eq!(v.len(), 5, "one vertex per 'v' line");
    assert_eq!(
        v,
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0]
        ]
    );
    assert_eq!(f, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2], [1, 4, 2]]);

    let zero = dir.join("zero.obj");
    fs::write(&zero, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n").unwrap();
    expect_parse(read_mesh(&zero), &zero, "index");
    let bad = dir.join("bad.obj");
    fs::write(&bad, "v 0 0 0\nv 1 x 0\n").unwrap();
    expect_parse(read_mesh(&bad), &bad, "OBJ");
    let before = dir.join("before.obj");
    fs::write(&before, "v 0 0 0\nf -1 -2 -3\n").unwrap();
    expect_parse(read_mesh(&before), &before, "index");
    cleanup(&dir);
}

#[test]
fn off_with_comments_and_quad() {
    let dir = test_dir("off");
    let text = "OFF # header\n\
# a comment line\n\
\n\
5 3 0\n\
0 0 0\n\
1 0 0 255 0 0   # extra columns are ignored\n\
\n\
1 1 0\n\
0 1 0\n\
0.5 0.5 1e-3\n\
4 0 1 2 3\n\
3 0 1 4 # comment\n\
5 0 1 2 3 4 10 20 30\n";
    let path = dir.join("quad.Off");
    fs::write(&path, text).unwrap();
    let (v, f) = read_mesh(&path).unwrap();
    assert_eq!(
        v,
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.5, 0.5, 1e-3]
        ]
    );
    assert_eq!(
        f,
        vec![
            [0, 1, 2],
            [0, 2, 3],
            [0, 1, 4],
            [0, 1, 2],
            [0, 2, 3],
            [0, 3, 4]
        ]
    );

    // Counts on the header line, CRLF line ends, COFF.
    let crlf = dir.join("crlf.off");
    fs::write(
        &crlf,
        "COFF 3 1 0\r\n0 0 0 1 1 1 1\r\n1 0 0 1 1 1 1\r\n0 1 0 1 1 1 1\r\n3 2 1 0\r\n",
    )
    .unwrap();
    let (v, f) = read_mesh(&crlf).unwrap();
    assert_eq!(v.len(), 3);
    assert_eq!(f, vec![[2, 1, 0]]);

    // Indices past the last vertex are the mesh constructor's business, not a panic here.
    let past = dir.join("past.off");
    fs::write(&past, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99\n").unwrap();
    assert_eq!(read_mesh(&past).unwrap().1, vec![[0, 1, 99]]);
    cleanup(&dir);
}

#[test]
fn off_errors() {
    let dir = test_dir("off-errors");
    let good = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n";
    let cases: &[(&str, String, &str)] = &[
        (
            "truncated",
            good[..good.len() - 8].to_string(),
            "expected 2 faces, found 1",
        ),
        (
            "truncated-vertices",
            "OFF\n4 2 0\n0 0 0\n1 0".to_string(),
            "line 4",
        ),
        (
            "negative",
            good.replace("3 0 1 3", "3 0 -1 3"),
            "negative vertex index -1",
        ),
        (
            "bad-number",
            good.replace("0 1 0\n", "0 1 zero\n"),
            "line 5",
        ),
        ("bad-index", good.replace("3 0 1 3", "3 0 1 3.5"), "line 8"),
        (
            "short-face",
            good.replace("3 0 1 3", "3 0 1"),
            "face 1: expected 3 vertex indices",
        ),
        (
            "two-gon",
            good.replace("3 0 1 3", "2 0 1"),
            "face 1 has 2 vertices",
        ),
        ("no-header", good.replacen("OFF", "PLY", 1), "line 1"),
        ("bad-count", good.replace("4 2 0", "4 two 0"), "line 2"),
        ("empty", String::new(), "end of file"),
    ];
    for (name, text, needle) in cases {
        let path = dir.join(format!("{name}.off"));
        fs::write(&path, text).unwrap();
        expect_parse(read_mesh(&path), &path, needle);
    }
    cleanup(&dir);
}

#[test]
fn seg_round_trip_and_errors() {
    let dir = test_dir("seg");
    let labels = vec![0usize, 3, 1, 1, 2, 0, 12345];
    let path = dir.join("labels.seg");
    write_seg(&path, &labels).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    assert_eq!(text, "0\n3\n1\n1\n2\n0\n12345\n");
    assert_eq!(read_seg(&path).unwrap(), labels);

    let crlf = dir.join("crlf.seg");
    fs::write(&crlf, "1\r\n 2 \r\n0\r\n\r\n").unwrap();
    assert_eq!(read_seg(&crlf).unwrap(), vec![1, 2, 0]);

    let bad = dir.join("bad.seg");
    fs::write(&bad, "0\n1\n1.5\n2\n").unwrap();
    expect_parse(read_seg(&bad), &bad, "line 3");
    let negative = dir.join("negative.seg");
    fs::write(&negative, "0\n-1\n").unwrap();
    expect_parse(read_seg(&negative), &negative, "line 2");
    let gap = dir.join("gap.seg");
    fs::write(&gap, "0\n\n1\n").unwrap();
    expect_parse(read_seg(&gap), &gap, "line 2");

    let empty = dir.join("empty.seg");
    write_seg(&empty, &[]).unwrap();
    assert_eq!(read_seg(&empty).unwrap(), Vec::<usize>::new());
    cleanup(&dir);
}

#[test]
fn error_kinds() {
    let dir = test_dir("error-kinds");
    let missing = dir.join("missing.off");
    match read_mesh(&missing) {
        Err(e @ HarmsegError::Io { .. }) => {
            assert!(e.to_string().contains("missing.off"), "{e}")
        }
        other => panic!("expected Io, got {other:?}"),
    }
    assert!(matches!(
        read_seg(&dir.join("missing.seg")),
        Err(HarmsegError::Io { .. })
    ));

    let (v, f) = octahedron();
    for name in ["mesh.xyz", "mesh", "mesh.stl"] {
        let path = dir.join(name);
        fs::write(&path, "solid x\nendsolid x\n").unwrap();
        match write_mesh(&path, &v, &f) {
            Err(e @ HarmsegError::UnsupportedFormat { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(name) && msg.contains("obj, off, ply"), "{msg}");
            }
            other => panic!("expected UnsupportedFormat for {name}, got {other:?}"),
        }
    }
    let xyz = dir.join("mesh.xyz");
    match read_mesh(&xyz) {
        Err(e @ HarmsegError::UnsupportedFormat { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("mesh.xyz") && msg.contains("obj, off, ply, stl"),
                "{msg}"
            );
        }
        other => panic!("expected UnsupportedFormat, got {other:?}"),
    }
    // Writing into a folder that does not exist: Io naming the path.
    let nowhere = dir.join("no-such-folder").join("m.off");
    match write_mesh(&nowhere, &v, &f) {
        Err(e @ HarmsegError::Io { .. }) => assert!(e.to_string().contains("m.off"), "{e}"),
        other => panic!("expected Io, got {other:?}"),
    }
    cleanup(&dir);
}

#[test]
fn write_atomic_replaces_or_leaves_untouched() {
    let dir = test_dir("atomic");
    let path = dir.join("data.txt");
    write_atomic(&path, |w| w.write_all(b"first\n")).unwrap();
    assert_eq!(fs::read_to_string(&path).unwrap(), "first\n");
    write_atomic(&path, |w| w.write_all(b"second\n")).unwrap();
    assert_eq!(fs::read_to_string(&path).unwrap(), "second\n");
    assert_eq!(file_names(&dir), vec!["data.txt".to_string()]);

    let err = write_atomic(&path, |w| {
        w.write_all(b"partial garbage")?;
        Err(std::io::Error::other("closure failed"))
    })
    .unwrap_err();
    match &err {
        HarmsegError::Io { path: p, source } => {
            assert_eq!(p, &path);
            assert!(source.to_string().contains("closure failed"));
        }
        other => panic!("expected Io, got {other:?}"),
    }
    assert_eq!(fs::read_to_string(&path).unwrap(), "second\n");
    assert_eq!(
        file_names(&dir),
        vec!["data.txt".to_string()],
        "temporary file left behind"
    );

    // A panic in the closure leaves no temporary file either.
    let caught = std::panic::catch_unwind(|| {
        let _ = write_atomic(&path, |_| panic!("boom"));
    });
    assert!(caught.is_err());
    assert_eq!(fs::read_to_string(&path).unwrap(), "second\n");
    assert_eq!(file_names(&dir), vec!["data.txt".to_string()]);

    cleanup(&dir);
}

#[test]
fn larger_off_parses() {
    // A 200x200 grid: 40k vertices, 80k faces (sanity check of the streaming OFF reader).
    let dir = test_dir("grid");
    let n = 200usize;
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            v.push([i as f64 * 0.01, j as f64 / 3.0, ((i * j) as f64).sqrt()]);
        }
    }
    let mut f = Vec::new();
    for i in 0..n - 1 {
        for j in 0..n - 1 {
            let a = i * n + j;
            f.push([a, a + 1, a + n]);
            f.push([a + 1, a + n + 1, a + n]);
        }
    }
    let path = dir.join("grid.off");
    write_mesh(&path, &v, &f).unwrap();
    let (v2, f2) = read_mesh(&path).unwrap();
    assert_exact(&v, &v2);
    assert_eq!(f, f2);
    cleanup(&dir);
}

#[test]
fn psb_teddy_if_available() {
    let Some(root) = common::psb("psb_teddy_if_available") else { return };
    let (v, f) = read_mesh(&root.join("off/161.off")).unwrap();
    assert_eq!(v.len(), 13826);
    assert_eq!(f.len(), 27648);
    let seg = root.join("seg/161/161_0.seg");
    if seg.is_file() {
        assert_eq!(read_seg(&seg).unwrap().len(), 27648);
    }
}

#[test]
fn ply_with_extra_properties_list_types_and_polygons() {
    let dir = test_dir("ply-extra");
    // Vertex colours and normals, a texture-coordinate list before the index list, type
    // aliases (uint8/int32/float32), a quad, an extra element after the faces.
    let text = "ply\nformat ascii 1.0\ncomment extra properties everywhere\n\
element vertex 5\nproperty float32 nx\nproperty double x\nproperty uint8 red\nproperty float y\nproperty float z\n\
property list uchar float uv\n\
element face 2\nproperty list uint8 float32 texcoord\nproperty list uint8 int32 vertex_indices\nproperty uchar flags\n\
element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n\
0.5 0 255 0 0 2 0.1 0.2\n0.5 1 0 0 0 0\n0.5 1 1 1 0 1 0.3\n0.5 0 2 1 0 0\n0.5 2 3 0 0 0\n\
2 0.5 0.5 4 0 1 2 3 7\n6 0 0 0 0 0 0 3 1 4 2 0\n0 1\n";
    let path = dir.join("extra.ply");
    fs::write(&path, text).unwrap();
    let (v, f) = read_mesh(&path).unwrap();
    assert_eq!(v, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]]);
    assert_eq!(f, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]], "the quad is fan-triangulated in file order");
    cleanup(&dir);
}

#[test]
fn obj_ngons_negative_indices_and_groups_address_the_file() {
    let dir = test_dir("obj-ngon");
    // A pentagon in group a, then a triangle with negative indices in object b; a duplicate
    // position (vertex 6 = vertex 1) that loading welds but reading keeps.
    let text = "o first\ng a\nv 0 0 0\nv 1 0 0\nv 1.5 1 0\nv 0.5 1.5 0\nv -0.5 1 0\nf 1 2 3 4 5\n\
o second\nv 2 0 0\nv 1 0 0\nf -1 -2 3\n";
    let path = dir.join("ngon.obj");
    fs::write(&path, text).unwrap();
    let (v, f) = read_mesh(&path).unwrap();
    assert_eq!(v.len(), 7);
    assert_eq!(f, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [6, 5, 2]]);
    let m = harmseg::Mesh::load(&path).unwrap();
    assert_eq!(m.repairs().welded_vertices, 1);
    assert_eq!(m.n_file_faces(), 4);
    assert_eq!(m.vertex_from_file(6).unwrap(), m.vertex_from_file(1).unwrap());
    let kept = harmseg::Mesh::load_with(&path, &harmseg::LoadOptions { strict: false, weld: false }).unwrap();
    // Unwelded, the triangle touches the pentagon only at vertex 2, which is split.
    assert_eq!((kept.n_vertices(), kept.repairs().non_manifold_vertices, kept.n_components()), (8, 1, 2));
    cleanup(&dir);
}

/// A capped tube with a waist, of more than 100,000 vertices (where a clean file is renumbered
/// along space on load), its vertices and faces shuffled as a file may have them.
fn shuffled_large_tube() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let m = harmseg::mesh::shapes::tube(320, 330, 8.0, true, |z| 1.0 - 0.5 * (-(z - 4.0) * (z - 4.0)).exp());
    let n = m.n_vertices();
    assert!(n > 100_000, "{n} vertices");
    // A fixed pseudo-random permutation of the vertices, and the faces reversed.
    let mut order: Vec<usize> = (0..n).collect();
    common::shuffle(&mut order, 0x2545_f491_4f6c_dd1d);
    let mut new_id = vec![0; n];
    for (i, &v) in order.iter().enumerate() {
        new_id[v] = i;
    }
    let v: Vec<[f64; 3]> = order.iter().map(|&o| m.vertices()[o]).collect();
    let f: Vec<[usize; 3]> = m.faces().iter().rev().map(|t| t.map(|x| new_id[x])).collect();
    (v, f)
}

/// The mean of `|a - b|` over the edges of the triangles `f`, over the vertex count: how far
/// apart in memory the ends of an edge lie (about 1/3 in a random order).
fn mean_edge_span(f: &[[usize; 3]], n: usize) -> f64 {
    let sum: usize = f.iter().flat_map(|t| (0..3).map(move |s| t[s].abs_diff(t[(s + 1) % 3]))).sum();
    sum as f64 / (3 * f.len()) as f64 / n as f64
}

#[test]
fn a_large_clean_file_is_renumbered_along_space_and_its_cut_is_the_same_in_file_ids() {
    let (v, f) = shuffled_large_tube();
    let n = v.len();
    let dir = test_dir("space-order");
    let path = dir.join("tube.off");
    write_mesh(&path, &v, &f).unwrap();
    let loaded = harmseg::Mesh::load(&path).unwrap();
    // Nothing was repaired, but the mesh is renumbered: the file's arrays and both maps are kept.
    assert!(!loaded.repairs().changed(), "{}", loaded.repairs());
    let o = loaded.origin().expect("a large clean file keeps its arrays and the maps");
    assert_eq!((o.file_vertices.as_slice(), o.file_faces.as_slice()), (v.as_slice(), f.as_slice()));
    assert_eq!((loaded.file_vertices(), loaded.file_faces()), (v.as_slice(), f.as_slice()));
    let mut seen = vec![false; n];
    for (i, &fv) in o.vertex_to_file.iter().enumerate() {
        assert!(!seen[fv], "file vertex {fv} twice");
        seen[fv] = true;
        assert_eq!(o.vertex_to_mesh[fv], i);
        assert_eq!(loaded.vertices()[i], v[fv]);
    }
    for (g, &ff) in o.face_to_file.iter().enumerate() {
        assert_eq!(o.face_to_mesh[ff], g);
        // The same triangle, in the same rotation (so the same orientation).
        assert_eq!(loaded.faces()[g], f[ff].map(|x| o.vertex_to_mesh[x]));
    }
    let lowest = |t: &[usize; 3]| t[0].min(t[1]).min(t[2]);
    assert!(loaded.faces().windows(2).all(|w| lowest(&w[0]) <= lowest(&w[1])), "faces not in order of their lowest vertex");
    // Neighbours lie close together in memory now, and did not in the file.
    let (before, after) = (mean_edge_span(&f, n), mean_edge_span(loaded.faces(), n));
    assert!(before > 0.2 && after < 0.01, "mean edge span {before:.4} in the file, {after:.4} renumbered");

    // The same stroke (file ids) cuts the same file triangles as on the mesh built from the
    // arrays, which keeps the file's order.
    let arrays = harmseg::Mesh::from_arrays(v.clone(), f.clone(), &Default::default()).unwrap();
    assert!(arrays.origin().is_none(), "a mesh from arrays keeps the caller's ids");
    let near = |z: f64| (0..n).min_by(|&a, &b| (v[a][2] - z).abs().total_cmp(&(v[b][2] - z).abs())).unwrap();
    let stroke = vec![near(2.5), near(5.5)];
    let cut = |m: harmseg::Mesh| {
        let m = std::sync::Arc::new(m);
        let mut seg = harmseg::Segmenter::new(m.clone(), harmseg::Params::default()).unwrap();
        let on_mesh = m.strokes_from_file(std::slice::from_ref(&stroke)).unwrap();
        let p = seg.propose(&on_mesh).unwrap();
        (m.labels_to_file(&p.labels), p.chosen)
    };
    let (a, b) = (cut(loaded), cut(arrays));
    assert_eq!(a.1, b.1, "another candidate chosen");
    let sides = |l: &[usize]| l.iter().filter(|&&x| x == l[0]).count();
    assert!(sides(&a.0) > f.len() / 5 && sides(&a.0) < 4 * f.len() / 5, "not a cut through the middle: {}", sides(&a.0));
    let differ = a.0.iter().zip(&b.0).filter(|(x, y)| x != y).count();
    assert_eq!((a.0.len(), differ), (f.len(), 0), "the renumbered mesh cut other file triangles");
    cleanup(&dir);
}

#[test]
fn a_small_file_keeps_its_order() {
    let m = harmseg::mesh::shapes::tube(40, 30, 2.0, true, |_| 1.0);
    let dir = test_dir("small-order");
    let path = dir.join("tube.off");
    write_mesh(&path, m.vertices(), m.faces()).unwrap();
    let loaded = harmseg::Mesh::load(&path).unwrap();
    assert!(loaded.origin().is_none());
    assert_eq!((loaded.vertices(), loaded.faces()), (m.vertices(), m.faces()));
    cleanup(&dir);
}

#[test]
fn a_large_file_that_needs_a_repair_keeps_the_files_order_and_is_repaired_as_from_arrays() {
    let m = harmseg::mesh::shapes::tube(320, 330, 8.0, true, |_| 1.0);
    let (v, f) = (m.vertices().to_vec(), m.faces().to_vec());
    // A triangle soup (each face its own three corners, as STL stores them), which the early
    // check sends to the repair, and the clean tube with one vertex doubled past that check's
    // sample, which the renumbering's own check sends there.
    let soup_v: Vec<[f64; 3]> = f.iter().flat_map(|t| t.map(|x| v[x])).collect();
    let soup_f: Vec<[usize; 3]> = (0..f.len()).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    let (mut late_v, mut late_f) = (v.clone(), f.clone());
    let last = late_f.len() - 1;
    late_v.push(v[late_f[last][0]]);
    late_f[last][0] = late_v.len() - 1;
    assert!(late_f.len() > 100_000 && late_v.len() > 100_000);
    let dir = test_dir("large-repair");
    for (name, v, f, welded) in [("soup", soup_v, soup_f, 3 * f.len() - v.len()), ("late", late_v, late_f, 1)] {
        let path = dir.join(format!("{name}.off"));
        write_mesh(&path, &v, &f).unwrap();
        let loaded = harmseg::Mesh::load(&path).unwrap();
        let arrays = harmseg::Mesh::from_arrays(v.clone(), f.clone(), &Default::default()).unwrap();
        assert_eq!(loaded.repairs().welded_vertices, welded, "{name}: {}", loaded.repairs());
        assert_eq!(loaded.repairs(), arrays.repairs(), "{name}");
        assert_eq!((loaded.vertices(), loaded.faces()), (arrays.vertices(), arrays.faces()), "{name}: not the repair's mesh");
        let (o, a) = (loaded.origin().unwrap(), arrays.origin().unwrap());
        assert_eq!((&o.vertex_to_file, &o.face_to_file), (&a.vertex_to_file, &a.face_to_file), "{name}: not the file's order");
        assert_eq!((loaded.file_vertices(), loaded.file_faces()), (v.as_slice(), f.as_slice()), "{name}");
    }
    cleanup(&dir);
}
