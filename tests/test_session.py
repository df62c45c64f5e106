"""Session files version 2 (docs/SESSION.md) across Python and the CLI, with relative paths and
from another working directory; the picked candidate row and the candidates' level sets.

The viewer's side of the round trip is in crates/harmseg-viewer/tests/."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

import harmseg_rs as hs
import meshes
from conftest import REPO_DIR

N_AROUND, N_ALONG = 24, 41


def necked_tube():
    """A tube along z (0..4) with two necks, at z = 1.3 and z = 2.7; ring k's vertex j is k*24+j."""
    V, F = meshes.tube(N_AROUND, N_ALONG, radius=1.0, length=4.0)
    z = V[:, 2]
    r = 1.0 - 0.5 * np.exp(-(((z - 1.3) / 0.3) ** 2)) - 0.5 * np.exp(-(((z - 2.7) / 0.3) ** 2))
    V[:, :2] *= r[:, None]
    return V, F


FIRST = [3 * N_AROUND, 20 * N_AROUND]
SECOND = [37 * N_AROUND + 5, 22 * N_AROUND + 5]


def cli():
    exe = REPO_DIR / "target" / "release" / "harmseg"
    if not exe.exists():
        msg = f"the harmseg CLI is not built ({exe}): run `cargo build --release -p harmseg-cli`"
        if os.environ.get("CI") == "true":
            pytest.fail(msg)
        pytest.skip(msg)
    return exe


def write_mesh(dir_: pathlib.Path):
    (dir_ / "meshes").mkdir(parents=True)
    mp = dir_ / "meshes" / "necks.off"
    V, F = necked_tube()
    hs.Mesh(V, F).save(mp)
    return mp


def start_side(F, u, tau, start):
    """Reference for METHOD.md 7's start side with scipy: faces with mean field >= tau that are
    edge-connected through such faces to a face using `start`."""
    high = u[F].mean(axis=1) >= tau
    idx = np.flatnonzero(high)
    pos = {f: i for i, f in enumerate(idx)}
    edges = {}
    rows, cols = [], []
    for f in idx:
        t = F[f]
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            key = (min(a, b), max(a, b))
            if key in edges:
                rows.append(pos[f])
                cols.append(pos[edges[key]])
            else:
                edges[key] = f
    g = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(idx), len(idx)))
    _, comp = connected_components(g, directed=False)
    seeds = {comp[pos[f]] for f in idx if start in F[f]}
    side = np.zeros(len(F), bool)
    side[idx] = [c in seeds for c in comp]
    return side


def test_a_picked_row_is_its_isolines_start_side_and_is_saved(tmp_path):
    mp = write_mesh(tmp_path)
    mesh = hs.Mesh.load(mp)
    s = hs.Segmenter(mesh, boundary="as_cut")  # the isoline's start side, unsnapped
    seg = s.propose([FIRST])
    assert seg.picked is None and seg.chosen == seg.best
    row = seg.best + 2 if seg.best + 2 < len(seg.values) else seg.best - 2
    picked = s.choose_row(seg, row)
    assert (picked.chosen, picked.picked, picked.best) == (row, row, seg.best)
    want = start_side(mesh.faces, seg.field, seg.values[row], FIRST[0])
    np.testing.assert_array_equal(picked.labels == 1, want)
    assert (picked.labels != seg.labels).any()
    s.accept(picked)
    assert s.cut_rows == [row]
    s.save_session(tmp_path / "s.json", mp)
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc["version"] == 2 and doc["cuts"][0]["row"] == row
    t = hs.Segmenter.load_session(tmp_path / "s.json")
    np.testing.assert_array_equal(t.labels, s.labels)
    assert t.cut_rows == [row]


def test_candidate_segments_lie_on_each_rows_level_set(tmp_path):
    V, F = necked_tube()
    s = hs.Segmenter(hs.Mesh(V, F))
    seg = s.propose([FIRST])
    rows = seg.candidate_segments()
    assert len(rows) == len(seg.values)
    E = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    A, B = V[E[:, 0]], V[E[:, 1]]
    ua, ub = seg.field[E[:, 0]], seg.field[E[:, 1]]
    D = B - A
    for tau, segs in zip(seg.values, rows):
        assert segs.ndim == 3 and segs.shape[1:] == (2, 3) and len(segs) >= N_AROUND
        # Every end point lies on a mesh edge, where the field interpolated linearly is tau.
        for p in segs.reshape(-1, 3):
            t = np.clip(((p - A) * D).sum(1) / (D * D).sum(1), 0.0, 1.0)
            dist = np.linalg.norm(A + t[:, None] * D - p, axis=1)
            on = dist < 1e-9
            assert on.any(), f"a point of the row at {tau} is on no edge"
            u = ua[on] + t[on] * (ub[on] - ua[on])
            assert np.min(np.abs(u - tau)) < 1e-9, f"a point of the row at {tau} has u = {u}"


def test_python_session_replays_from_another_directory_and_in_the_cli(tmp_path, monkeypatch):
    mp = write_mesh(tmp_path / "data")
    s = hs.Segmenter(hs.Mesh.load(mp), boundary="optimize")
    s.add_stroke(FIRST)
    s.add_stroke(SECOND)
    s.set_part(2, "cap", (10, 200, 30))
    (tmp_path / "work").mkdir()
    # Saved with paths relative to the working directory, as a user types them.
    monkeypatch.chdir(tmp_path)
    s.save_session(pathlib.Path("work") / "s.json", pathlib.Path("data") / "meshes" / "necks.off")
    doc = json.loads((tmp_path / "work" / "s.json").read_text())
    assert doc["mesh"]["path"] == "../data/meshes/necks.off"
    assert doc["parts"][2] == {"name": "cap", "color": [10, 200, 30], "visible": True}
    # Loaded from elsewhere.
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    t = hs.Segmenter.load_session(tmp_path / "work" / "s.json")
    np.testing.assert_array_equal(t.labels, s.labels)
    assert t.part_names == ["part 0", "part 1", "cap"]
    assert t.part_colors[2] == (10, 200, 30)
    assert t.undo() and t.undo() and not t.undo()
    # The CLI replays it too, run from yet another directory with a relative session path.
    out = tmp_path / "cli_out"
    p = subprocess.run([str(cli()), "replay", "../work/s.json", "-o", str(out)], cwd=elsewhere,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    np.testing.assert_array_equal(hs.read_seg(out / "labels.seg"), s.labels)
    # ... and writes a session that Python reads back.
    again = json.loads((out / "session.json").read_text())
    assert again["version"] == 2 and again["mesh"]["path"] == "../data/meshes/necks.off"
    np.testing.assert_array_equal(hs.Segmenter.load_session(out / "session.json").labels, s.labels)


def test_a_cli_session_loads_in_python(tmp_path):
    mp = write_mesh(tmp_path)
    out = tmp_path / "out"
    p = subprocess.run([str(cli()), "segment", "meshes/necks.off", "--stroke", *map(str, FIRST),
                        "--stroke", *map(str, SECOND), "-o", "out"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    t = hs.Segmenter.load_session(out / "session.json")
    np.testing.assert_array_equal(t.labels, hs.read_seg(out / "labels.seg"))
    assert t.n_parts == 3 and t.cuts == [[FIRST], [SECOND]]
    # The same strokes in Python give the same labels.
    s = hs.Segmenter(hs.Mesh.load(mp))
    s.add_stroke(FIRST)
    s.add_stroke(SECOND)
    np.testing.assert_array_equal(s.labels, t.labels)


def test_a_mesh_from_arrays_replays_on_the_mesh(tmp_path):
    V, F = necked_tube()
    m = hs.Mesh(V, F)
    s = hs.Segmenter(m)
    s.add_stroke(FIRST)
    s.save_session(tmp_path / "s.json")
    assert json.loads((tmp_path / "s.json").read_text())["mesh"]["path"] is None
    with pytest.raises(hs.HarmsegError, match="no file"):
        hs.Segmenter.load_session(tmp_path / "s.json")
    t = hs.Segmenter.load_session(tmp_path / "s.json", mesh=m)
    np.testing.assert_array_equal(t.labels, s.labels)


def test_a_session_replays_the_file_read_as_it_was(tmp_path):
    """Mesh.load(weld=False) is recorded (mesh.load in the JSON) and the replay reads the file the
    same way: the necked tube written with ring 20 duplicated (the upper half on the copies) is two
    open halves unwelded, one tube welded, and the two cut differently."""
    V, F = necked_tube()
    ring = 20
    copies = np.arange(len(V), len(V) + N_AROUND)
    V2 = np.vstack([V, V[ring * N_AROUND:(ring + 1) * N_AROUND]])
    above = (F >= (ring + 1) * N_AROUND).any(axis=1)
    on_ring = (F // N_AROUND == ring)
    F2 = np.where(above[:, None] & on_ring, copies[F % N_AROUND], F)
    mp = tmp_path / "split.off"
    hs.Mesh(V2, F2, weld=False).save(mp)
    apart = hs.Mesh.load(mp, weld=False)
    assert len(np.asarray(apart.vertices)) == len(V2)
    s = hs.Segmenter(apart)
    s.add_stroke([3 * N_AROUND, 17 * N_AROUND + 5])
    path = tmp_path / "split.json"
    s.save_session(path, mesh_path=mp)
    doc = json.loads(path.read_text())
    assert doc["mesh"]["load"] == {"strict": False, "weld": False}
    t = hs.Segmenter.load_session(path)
    np.testing.assert_array_equal(t.labels, s.labels)
    # Read welded (the record removed), the same stroke cuts the whole tube: the replay refuses.
    del doc["mesh"]["load"]
    path.write_text(json.dumps(doc))
    with pytest.raises(hs.HarmsegError, match="reproduce"):
        hs.Segmenter.load_session(path)


def test_a_replay_with_a_few_differing_labels_warns_with_the_count_and_strict_refuses(tmp_path):
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    s = hs.Segmenter(mesh)
    s.accept(s.propose([FIRST]))
    path = tmp_path / "s.json"
    s.save_session(path)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an exact replay warns of nothing
        exact = hs.Segmenter.load_session(path, mesh=mesh, strict=True)
    np.testing.assert_array_equal(exact.labels, s.labels)
    doc = json.loads(path.read_text())
    for f in range(4):
        doc["labels"][f] = 1 - doc["labels"][f]
    path.write_text(json.dumps(doc))
    n = len(doc["labels"])
    with pytest.warns(UserWarning, match=f"4 of {n} triangles"):
        t = hs.Segmenter.load_session(path, mesh=mesh)
    np.testing.assert_array_equal(t.labels, s.labels)  # the replayed labels, the cuts'
    with pytest.raises(hs.HarmsegError, match=f"4 of {n} triangles differ"):
        hs.Segmenter.load_session(path, mesh=mesh, strict=True)


def test_a_session_as_text_equals_the_file_and_replays_from_anywhere(tmp_path, monkeypatch):
    mp = write_mesh(tmp_path / "data")
    s = hs.Segmenter(hs.Mesh.load(mp))
    s.add_stroke(FIRST)
    s.add_stroke(SECOND)
    s.set_part(1, "neck", (1, 2, 3))
    text = s.session_json(mp)
    s.save_session(tmp_path / "s.json", mp)
    from_text, from_file = json.loads(text), json.loads((tmp_path / "s.json").read_text())
    # The same document; only the mesh path differs: absolute in the text, relative in the file.
    assert pathlib.Path(from_text["mesh"]["path"]) == mp.resolve()
    assert from_file["mesh"]["path"] == "data/meshes/necks.off"
    from_text["mesh"]["path"] = from_file["mesh"]["path"]
    assert from_text == from_file
    monkeypatch.chdir(tmp_path / "data")  # the text's absolute path replays from any folder
    t = hs.Segmenter.from_session_json(text)
    np.testing.assert_array_equal(t.labels, s.labels)
    assert t.part_names[1] == "neck" and t.cuts == s.cuts
    # Onto a mesh, strict, and refused when it is not a session.
    u = hs.Segmenter.from_session_json(text, mesh=s.mesh, strict=True)
    np.testing.assert_array_equal(u.labels, s.labels)
    with pytest.raises(hs.HarmsegError, match="session"):
        hs.Segmenter.from_session_json('{"format": "something else"}')
