"""Mesh and segmentation files: OBJ / OFF / PLY / STL loading, saving, .seg files (pyapi, PSB README)."""

import os
import struct

import numpy as np
import pytest

import harmseg_rs as hs
import meshes


def _odd_mesh():
    """A valid mesh with coordinates that need all 17 significant digits to round-trip."""
    V, F = meshes.ellipsoid(1, 1.7, 1.0, 0.6)
    rng = np.random.default_rng(7)
    V = V + rng.normal(scale=1e-3, size=V.shape)
    V[0] *= 1e5
    V[1] *= 1e-7
    V[2] = [np.nextafter(1.0, 2.0), -1 / 3, np.pi]
    return V, F


def _tet():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], dtype=np.int64)
    return V, F


def _arrays(mesh):
    V = np.asarray(mesh.vertices)
    F = np.asarray(mesh.faces)
    assert V.dtype == np.float64 and V.ndim == 2 and V.shape[1] == 3
    assert F.dtype == np.int64 and F.ndim == 2 and F.shape[1] == 3
    assert mesh.n_vertices == len(V) and mesh.n_faces == len(F)
    return V, F


def test_mesh_arrays():
    V, F = _odd_mesh()
    mesh = hs.Mesh(V, F)
    V2, F2 = _arrays(mesh)
    assert np.array_equal(V2, V)
    assert np.array_equal(F2, F)


def test_mesh_arrays_read_only_and_copied():
    V, F = _tet()
    Vin, Fin = V.copy(), F.copy()
    mesh = hs.Mesh(Vin, Fin)
    Vin[0, 0] = 42.0
    Fin[0] = [3, 2, 1]
    V2, F2 = _arrays(mesh)
    assert np.array_equal(V2, V) and np.array_equal(F2, F)
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0
    with pytest.raises(ValueError):
        mesh.faces[0, 0] = 1


def test_mesh_accepts_int32_faces():
    V, F = _tet()
    mesh = hs.Mesh(V, F.astype(np.int32))
    _, F2 = _arrays(mesh)
    assert np.array_equal(F2, F)


@pytest.mark.parametrize("ext", ["obj", "off", "ply"])
def test_save_load_round_trip(tmp_path, ext):
    V, F = _odd_mesh()
    mesh = hs.Mesh(V, F)
    path = tmp_path / f"m.{ext}"
    mesh.save(str(path))
    assert path.is_file()
    # atomic write: nothing else left in the folder
    assert sorted(os.listdir(tmp_path)) == [f"m.{ext}"]
    back = hs.Mesh.load(str(path))
    V2, F2 = _arrays(back)
    assert np.array_equal(V2, V)
    assert np.array_equal(F2, F)


@pytest.mark.parametrize("ext", ["obj", "off", "ply"])
def test_save_overwrites(tmp_path, ext):
    path = tmp_path / f"m.{ext}"
    V, F = _odd_mesh()
    hs.Mesh(V, F).save(str(path))
    T, G = _tet()
    hs.Mesh(T, G).save(str(path))
    V2, F2 = _arrays(hs.Mesh.load(str(path)))
    assert np.array_equal(V2, T) and np.array_equal(F2, G)


def test_load_accepts_pathlike(tmp_path):
    V, F = _tet()
    path = tmp_path / "t.off"
    hs.Mesh(V, F).save(str(path))
    V2, F2 = _arrays(hs.Mesh.load(path))
    assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_saved_off_is_plain_off(tmp_path):
    """The OFF that save writes reads back with the tests' own minimal reader."""
    V, F = _odd_mesh()
    path = tmp_path / "m.off"
    hs.Mesh(V, F).save(str(path))
    V2, F2 = meshes.load_off(str(path))
    assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_seg_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    labels = rng.integers(0, 6, 500).astype(np.int64)
    labels[:6] = np.arange(6)
    path = tmp_path / "x.seg"
    hs.write_seg(str(path), labels)
    text = path.read_text()
    assert text.endswith("\n")
    assert text.split("\n")[:-1] == [str(int(v)) for v in labels]
    back = np.asarray(hs.read_seg(str(path)))
    assert back.dtype == np.int64
    assert np.array_equal(back, labels)
    # a list and an int32 array work too
    hs.write_seg(str(path), labels.astype(np.int32))
    assert np.array_equal(np.asarray(hs.read_seg(str(path))), labels)
    hs.write_seg(str(path), labels.tolist())
    assert np.array_equal(np.asarray(hs.read_seg(str(path))), labels)


def test_read_benchmark_seg(psb):
    p = psb / "seg" / "161" / "161_0.seg"
    a = np.asarray(hs.read_seg(str(p)))
    b = np.loadtxt(p, dtype=np.int64)
    assert np.array_equal(a, b)
    assert len(a) == 27648


def test_load_teddy(psb):
    p = psb / "off" / "161.off"
    mesh = hs.Mesh.load(str(p))
    V, F = _arrays(mesh)
    assert mesh.n_vertices == 13826
    assert mesh.n_faces == 27648
    RV, RF = meshes.load_off(str(p))
    assert np.array_equal(V, RV)
    assert np.array_equal(F, RF)


TET_FACETS = [
    ((0, 0, 0), (0, 1, 0), (1, 0, 0)),
    ((0, 0, 0), (1, 0, 0), (0, 0, 1)),
    ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    ((0, 0, 0), (0, 0, 1), (0, 1, 0)),
]


def _check_tet_soup(mesh):
    # The file's vertices are STL's three per triangle; the repaired mesh welds them.
    assert (mesh.n_vertices, mesh.n_faces) == (12, 4)
    assert mesh.repairs["welded_vertices"] == 8
    assert mesh.file_to_repaired_vertex.max() == 3
    mesh = mesh.repaired
    V, F = _arrays(mesh)
    assert mesh.n_vertices == 4
    assert mesh.n_faces == 4
    assert sorted(map(tuple, V.tolist())) == sorted({p for f in TET_FACETS for p in f})
    # each face keeps its corners in the written order (orientation)
    for f, facet in zip(F, TET_FACETS):
        assert np.array_equal(V[f], np.array(facet, dtype=np.float64))


def test_load_ascii_stl_welds(tmp_path):
    lines = ["solid tet"]
    for a, b, c in TET_FACETS:
        n = np.cross(np.subtract(b, a), np.subtract(c, a)).astype(float)
        n /= np.linalg.norm(n)
        lines.append(f"  facet normal {n[0]:e} {n[1]:e} {n[2]:e}")
        lines.append("    outer loop")
        for p in (a, b, c):
            lines.append(f"      vertex {p[0]:e} {p[1]:e} {p[2]:e}")
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid tet")
    path = tmp_path / "tet.stl"
    path.write_text("\n".join(lines) + "\n")
    _check_tet_soup(hs.Mesh.load(str(path)))


def test_load_binary_stl_welds(tmp_path):
    data = bytearray(b"binary stl written by hand".ljust(80, b" "))
    data += struct.pack("<I", len(TET_FACETS))
    for a, b, c in TET_FACETS:
        n = np.cross(np.subtract(b, a), np.subtract(c, a)).astype(float)
        n /= np.linalg.norm(n)
        data += struct.pack("<3f", *n)
        for p in (a, b, c):
            data += struct.pack("<3f", *p)
        data += struct.pack("<H", 0)
    path = tmp_path / "tet.stl"
    path.write_bytes(bytes(data))
    _check_tet_soup(hs.Mesh.load(str(path)))


def test_load_obj_with_texture_seams_stays_welded(tmp_path):
    V, F = _tet()
    text = ["# tetrahedron, each corner with its own texture coordinate", "o tet"]
    text += [f"v {x} {y} {z}" for x, y, z in V]
    text += [f"vt {0.1 * k} {0.05 * k}" for k in range(12)]
    text += ["vn 0 0 -1", "vn 0 -1 0", "vn 0.57735 0.57735 0.57735", "vn -1 0 0"]
    text += ["s off", "usemtl none"]
    corners = iter(range(1, 13))
    forms = ["{v}/{t}", "{v}/{t}/{n}", "{v}//{n}", "{v}"]
    for fi, f in enumerate(F):
        form = forms[fi]
        toks = [form.format(v=v + 1, t=next(corners), n=fi + 1) for v in f]
        text.append("f " + " ".join(toks))
    path = tmp_path / "tet.obj"
    path.write_text("\n".join(text) + "\n")
    mesh = hs.Mesh.load(str(path))
    V2, F2 = _arrays(mesh)
    assert mesh.n_vertices == 4
    assert np.array_equal(V2, V)
    assert np.array_equal(F2, F)


def test_load_obj_negative_indices(tmp_path):
    V, F = _tet()
    text = [f"v {x} {y} {z}" for x, y, z in V]
    text += ["f " + " ".join(str(v - 4) for v in f) for f in F]  # -4..-1 relative to the 4 vertices
    path = tmp_path / "neg.obj"
    path.write_text("\n".join(text) + "\n")
    V2, F2 = _arrays(hs.Mesh.load(str(path)))
    assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_load_ascii_ply_by_hand(tmp_path):
    V, F = _tet()
    head = [
        "ply", "format ascii 1.0", "comment written by hand",
        f"element vertex {len(V)}",
        "property float x", "property float y", "property float z",
        "property float nx", "property float ny", "property float nz",
        f"element face {len(F)}",
        "property list uchar int vertex_indices",
        "end_header",
    ]
    body = [f"{x} {y} {z} 0 0 1" for x, y, z in V] + [f"3 {a} {b} {c}" for a, b, c in F]
    path = tmp_path / "tet.ply"
    path.write_text("\n".join(head + body) + "\n")
    V2, F2 = _arrays(hs.Mesh.load(str(path)))
    assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_load_binary_ply_by_hand(tmp_path):
    V, F = _tet()
    V = V * 1.25 - 0.5  # exactly representable in float32
    head = "\n".join([
        "ply", "format binary_little_endian 1.0",
        f"element vertex {len(V)}",
        "property float x", "property float y", "property float z",
        f"element face {len(F)}",
        "property list uchar int vertex_indices",
        "end_header",
    ]) + "\n"
    data = bytearray(head.encode("ascii"))
    for p in V:
        data += struct.pack("<3f", *p)
    for f in F:
        data += struct.pack("<B3i", 3, *f)
    path = tmp_path / "tet.ply"
    path.write_bytes(bytes(data))
    V2, F2 = _arrays(hs.Mesh.load(str(path)))
    assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_load_off_with_comments(tmp_path):
    V, F = _tet()
    text = ["OFF", "# a comment", "", f"{len(V)} {len(F)} 6"]
    text += [f"{x} {y} {z}" for x, y, z in V]
    text += [f"3 {a} {b} {c}" for a, b, c in F]
    path = tmp_path / "c.off"
    path.write_text("\n".join(text) + "\n")
    V2, F2 = _arrays(hs.Mesh.load(str(path)))
    assert np.array_equal(V2, V) and np.array_equal(F2, F)
