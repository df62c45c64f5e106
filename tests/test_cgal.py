"""The surface meshes of Debian's CGAL demo data (package ``libcgal-demo``, the ``data.tar.gz`` in
libcgal-dev's documentation folder, about 150 files): every one loads with the default repair,
and segments with one stroke (issue 9).

``scripts/cgal-data.sh`` installs the package and extracts the meshes into ``$HARMSEG_CGAL``
(default ``/tmp/harmseg-cgal``). Without them the test is skipped, saying why, except under
``CI=true``, where missing data is a failure.

The stroke is chosen the same way on every mesh: on the repaired mesh's largest component, from
its lowest vertex to the vertex farthest from it along the edges (Dijkstra with edge lengths),
both given as file vertex ids. A stroke the method cannot cut with the defaults ("segmentation
failed": on simple solids the concavity term often picks the first or last candidate, whose cut
leaves a side empty) is tried again with ``exclude_ends=True``; both counts are reported; so is a file that is not a surface (a point set, a polyline), whose error
must say so. ``HARMSEG_CGAL_REPORT`` names a file for the results as JSON.
"""

from __future__ import annotations

import json
import os
import pathlib
from collections import Counter

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

import harmseg_rs as hs

DATA = pathlib.Path(os.environ.get("HARMSEG_CGAL", "/tmp/harmseg-cgal"))
SUFFIXES = {".off", ".obj", ".ply", ".stl"}
TINY_SOLID = 40  # triangles: below this a one-stroke cut may fail by the method's own rule

# What a file that is no triangle surface gets: the message must say so.
NOT_A_SURFACE = (
    "no faces",  # a point set: vertices only ("a point cloud?")
    "at least 3 are needed",  # a face of 1 or 2 vertices: a polyline or points
    "is not supported",  # an OFF variant of another dimension (4OFF, nOFF)
)


def mesh_files() -> list[pathlib.Path]:
    if not DATA.is_dir():
        return []
    return sorted(p for p in DATA.rglob("*") if p.is_file() and p.suffix.lower() in SUFFIXES)


def far_stroke(mesh: hs.Mesh) -> list[int]:
    """File ids of the stroke: lowest vertex of the largest component to the farthest one."""
    rep = mesh.repaired
    v, f = rep.vertices, rep.faces
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    w = np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1)
    n = len(v)
    graph = coo_matrix((w, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    _, comp = connected_components(graph, directed=False)
    face_comp = comp[f[:, 0]]
    largest = np.bincount(face_comp).argmax()
    to_file = mesh.repaired_to_file_vertex
    back = mesh.file_to_repaired_vertex
    # A vertex whose file id names it (not a later copy of a split vertex).
    ok = (comp == largest) & (back[to_file] == np.arange(n))
    a = int(np.flatnonzero(ok)[0])
    d = dijkstra(graph, directed=False, indices=a)
    d[~ok] = -1.0
    b = int(np.argmax(d))
    assert b != a, "the largest component has a single usable vertex"
    return [int(to_file[a]), int(to_file[b])]


def test_cgal_demo_meshes():
    files = mesh_files()
    if not files:
        why = f"no CGAL demo meshes under {DATA}: run scripts/cgal-data.sh (it installs libcgal-demo)"
        if os.environ.get("CI") == "true":
            pytest.fail(why)
        pytest.skip(why)

    loaded, segmented = [], []
    not_surface, load_errors, cut_failed, other_errors = [], [], [], []
    # "segmentation failed" with the defaults; those are tried again with exclude_ends=True
    # (never the first or last candidate), and count in cut_failed when that fails too.
    first_failed = []
    repairs: Counter[str] = Counter()
    files_with: Counter[str] = Counter()
    for path in files:
        name = str(path.relative_to(DATA))
        try:
            mesh = hs.Mesh.load(path)
        except hs.HarmsegError as e:
            msg = str(e)
            (not_surface if any(s in msg for s in NOT_A_SURFACE) else load_errors).append((name, msg))
            continue
        loaded.append(name)
        for k, n in mesh.repairs.items():
            if k != "components" and n > 0:
                repairs[k] += n
                files_with[k] += 1
        if mesh.repairs["components"] > 1:
            files_with["several components"] += 1
        stroke = far_stroke(mesh)
        seg = None
        for exclude_ends in (False, True):
            try:
                seg = hs.Segmenter(mesh, exclude_ends=exclude_ends).add_stroke(stroke)
                break
            except hs.HarmsegError as e:
                msg = str(e)
                if not msg.startswith("segmentation failed"):
                    other_errors.append((name, msg))
                    break
                if exclude_ends:
                    cut_failed.append((name, msg, mesh.n_faces))
                else:
                    first_failed.append((name, msg))
        if seg is None:
            continue
        labels = np.asarray(seg.labels)
        assert labels.shape == (mesh.n_faces,), name
        assert np.isfinite(np.asarray(seg.field)).all(), name
        assert np.isfinite(np.asarray(seg.score)).all(), name
        assert set(np.unique(labels)) == {0, 1}, name
        segmented.append(name)

    result = {
        "files": len(files),
        "loaded": len(loaded),
        "segmented": len(segmented),
        "not_a_surface": not_surface,
        "load_errors": load_errors,
        "segmented_with_defaults": len(segmented) - (len(first_failed) - len(cut_failed)),
        "failed_with_defaults": first_failed,
        "segmentation_failed": cut_failed,
        "other_errors": other_errors,
        "repairs_total": dict(repairs),
        "files_with_repair": dict(files_with),
    }
    report = os.environ.get("HARMSEG_CGAL_REPORT")
    if report:
        pathlib.Path(report).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: v for k, v in result.items()}, indent=1))
    assert not load_errors, f"surface meshes that do not load: {load_errors}"
    assert not other_errors, f"strokes refused for another reason than the method: {other_errors}"
    assert len(loaded) + len(not_surface) == len(files)
    # The tolerated failures are bounded by what docs/RELIABILITY.md measured: the point sets
    # (12 files) are no surfaces, and "segmentation failed" only on tiny solids (<= 40 triangles,
    # where every candidate near a stroke end leaves one side empty).
    assert len(not_surface) <= 12, f"more files refused as no surface than measured (12): {not_surface}"
    big = [(n, m, f) for n, m, f in cut_failed if f > TINY_SOLID]
    assert not big, f"segmentation failed on meshes of more than {TINY_SOLID} triangles: {big}"
    assert len(segmented) >= 100, f"only {len(segmented)} of {len(loaded)} meshes segmented (measured: 108)"
