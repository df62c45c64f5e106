"""``hs.view`` / ``Segmenter.interact``: the bundled viewer in a child process, under Xvfb.

The viewer's scripted mode (``--stroke A,B --accept``) draws the stroke along the shortest path
from A to B, accepts its cut and closes the window; ``view`` must give back a Segmenter with that
cut on the caller's mesh. The independent check: the viewer hands the library the drawn path
itself (``Stroke::for_library``: consecutive repeats removed, resampled by arc length only past
256 vertices); the same stroke, computed here from ``hs.stroke_path`` and given to
``Segmenter.add_stroke``, must give the same labels.

Needs ``Xvfb`` and Mesa's lavapipe Vulkan driver (``crates/harmseg-viewer/install-deps.sh``). The
fixture starts its own Xvfb on a free display (``-displayfd``) and hands ``DISPLAY`` to the
viewer process only (``view(..., env=...)``). Without them the tests skip saying why, except
under ``CI=true``, where they fail.
"""

import glob
import os
import pathlib
import select
import shutil
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import harmseg_rs as hs
import meshes

LAVAPIPE = "/usr/share/vulkan/icd.d/lvp_icd*.json"


def _missing(why):
    if os.environ.get("CI") == "true":
        pytest.fail(f"{why} under CI=true (crates/harmseg-viewer/install-deps.sh installs it)")
    pytest.skip(f"{why}: run crates/harmseg-viewer/install-deps.sh")


@pytest.fixture(scope="module")
def xenv():
    """A private Xvfb; the environment the viewer process gets (``DISPLAY``, no Wayland)."""
    if shutil.which("Xvfb") is None:
        _missing("Xvfb is not installed")
    if not glob.glob(LAVAPIPE) and not glob.glob("/etc/vulkan/icd.d/*.json"):
        _missing(f"no Vulkan driver ({LAVAPIPE}: Mesa's lavapipe, Debian mesa-vulkan-drivers)")
    r, w = os.pipe()
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(w), "-screen", "0", "1400x900x24", "-nolisten", "tcp"],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    os.close(w)
    display = b""
    try:
        while not display.endswith(b"\n"):
            ready, _, _ = select.select([r], [], [], 30)
            chunk = os.read(r, 64) if ready else b""
            if not chunk:
                proc.kill()
                err = proc.communicate()[1].decode(errors="replace")
                _missing(f"Xvfb did not start: {err.strip()}")
            display += chunk
    finally:
        os.close(r)
    try:
        yield {"DISPLAY": ":" + display.decode().strip(), "WAYLAND_DISPLAY": None}
    finally:
        proc.terminate()
        proc.wait(10)


@pytest.fixture(scope="module")
def mesh():
    """A long capsule along z (no repairs: file ids are the mesh's ids)."""
    V, F = meshes.capsule(n_around=20, n_along=25, n_cap=6, radius=1.0, length=8.0)
    m = hs.Mesh(V, F)
    assert all(v == 0 for k, v in m.repairs.items() if k != "components"), m.repairs
    return m


def vertex_near(mesh, z):
    """The vertex at angle 0 on the ring nearest height z."""
    V = mesh.vertices
    d = (V[:, 2] - z) ** 2 + (V[:, 0] - V[:, 0].max()) ** 2 + V[:, 1] ** 2
    return int(np.argmin(d))


def viewer_stroke(mesh, a, b):
    """The stroke the viewer gives the library for ``--stroke a,b``: the shortest path with
    consecutive repeats removed (``Stroke::for_library``; these test strokes stay below the 256
    vertices past which it resamples by arc length)."""
    v = [int(x) for x in hs.stroke_path(mesh, [a, b])]
    v = [x for i, x in enumerate(v) if i == 0 or x != v[i - 1]]
    assert len(v) <= 256, "a longer stroke would be resampled by the viewer"
    return v


def scripted(a, b):
    return ["--stroke", f"{a},{b}", "--accept"]


def test_view_takes_a_scripted_stroke_and_returns_its_cut(xenv, mesh):
    a, b = vertex_near(mesh, -1.0), vertex_near(mesh, 9.0)
    s = hs.view(mesh, args=scripted(a, b), env=xenv, timeout=300)
    assert isinstance(s, hs.Segmenter)
    assert s.n_parts == 2
    stroke = viewer_stroke(mesh, a, b)
    assert s.cuts == [[stroke]]
    ref = hs.Segmenter(mesh)
    ref.add_stroke(stroke)
    np.testing.assert_array_equal(s.labels, ref.labels)
    assert len(s.labels) == mesh.n_faces
    # Both sides are big: a real cut across the capsule, not a sliver.
    counts = np.bincount(s.labels)
    assert counts.min() > mesh.n_faces // 5, counts
    # The undo history came back: undo gives one part, redo the same cut.
    assert s.undo()
    assert s.n_parts == 1 and not s.labels.any()
    assert not s.undo()
    assert s.redo()
    np.testing.assert_array_equal(s.labels, ref.labels)


def test_view_twice_in_one_process_and_interact(xenv, mesh):
    a, b = vertex_near(mesh, -1.0), vertex_near(mesh, 9.0)
    first = hs.view(mesh, args=scripted(a, b), env=xenv, timeout=300)
    second = hs.view(mesh, args=scripted(b, a), env=xenv, timeout=300)
    assert first.n_parts == 2 and second.n_parts == 2
    ref = hs.Segmenter(mesh)
    ref.add_stroke(viewer_stroke(mesh, b, a))
    np.testing.assert_array_equal(second.labels, ref.labels)
    # Closing with no cut: the Segmenter comes back with the cuts it opened with.
    again = hs.Segmenter(mesh).interact(args=["--stroke", f"{a},{b}"], env=xenv, timeout=300)
    assert again.n_parts == 1 and again.cuts == []


def test_view_of_a_segmenter_keeps_its_cuts_and_adds_the_new_one(xenv, mesh):
    # First cut in Python (bottom end to the lower middle), the second in the viewer (upper
    # middle to the top end), in the other part.
    s1 = [vertex_near(mesh, -1.0), vertex_near(mesh, 3.0)]
    a, b = vertex_near(mesh, 5.0), vertex_near(mesh, 9.0)
    seg = hs.Segmenter(mesh)
    seg.add_stroke(s1)
    before = seg.labels.copy()
    ref = hs.Segmenter(mesh)
    ref.add_stroke(s1)
    ref.add_stroke(viewer_stroke(mesh, a, b))
    assert ref.n_parts == 3

    out = seg.interact(args=scripted(a, b), env=xenv, timeout=300)
    assert out.n_parts == 3
    np.testing.assert_array_equal(out.labels, ref.labels)
    assert out.cuts == [[list(seg.cuts[0][0])], [viewer_stroke(mesh, a, b)]]
    # The Segmenter passed in is unchanged; the result undoes both cuts in order.
    assert seg.n_parts == 2
    np.testing.assert_array_equal(seg.labels, before)
    assert out.undo()
    np.testing.assert_array_equal(out.labels, before)
    assert out.undo()
    assert out.n_parts == 1
    # The same through hs.view.
    out2 = hs.view(seg, args=scripted(a, b), env=xenv, timeout=300)
    np.testing.assert_array_equal(out2.labels, ref.labels)


def test_view_of_a_segmenter_keeps_picked_rows_and_part_names(xenv, mesh, tmp_path):
    # A cut whose row the user picked (not the score's choice), and a named part: the viewer
    # opens them, and they come back.
    a, b = vertex_near(mesh, -1.0), vertex_near(mesh, 9.0)
    seg = hs.Segmenter(mesh)
    p = seg.propose([[a, b]])
    row = 2 if p.chosen != 2 else 3
    seg.accept(seg.choose_row(p, row))
    seg.set_part(1, "picked side")
    before = seg.labels.copy()
    assert not np.array_equal(before, hs.segment(mesh, [[a, b]]).labels)
    # --screenshot closes the window once the mesh (and the replayed cut) is shown.
    out = hs.view(seg, env=xenv, timeout=300, args=["--screenshot", str(tmp_path / "shot.png")])
    assert (tmp_path / "shot.png").is_file()
    np.testing.assert_array_equal(out.labels, before)
    assert out.cut_rows == [row]
    assert out.part_names[1] == "picked side"


def test_view_of_a_segmenter_keeps_its_parameters(xenv, mesh):
    a, b = vertex_near(mesh, -1.0), vertex_near(mesh, 9.0)
    seg = hs.Segmenter(mesh, preset="paper")
    out = hs.view(seg, args=scripted(a, b), env=xenv, timeout=300)
    ref = hs.Segmenter(mesh, preset="paper")
    ref.add_stroke(viewer_stroke(mesh, a, b))
    np.testing.assert_array_equal(out.labels, ref.labels)
    # The next stroke in Python uses them too: from the bottom tip to the highest vertex of its
    # part (no face of another part around it).
    F, z = mesh.faces, mesh.vertices[:, 2]
    part = out.labels[np.nonzero((F == a).any(axis=1))[0][0]]
    inside = np.setdiff1d(F[out.labels == part].ravel(), F[out.labels != part].ravel())
    c, d = a, int(inside[np.argmax(z[inside])])
    s_out = out.propose([[c, d]])
    s_ref = ref.propose([[c, d]])
    np.testing.assert_array_equal(s_out.values, s_ref.values)
    np.testing.assert_array_equal(s_out.labels, s_ref.labels)


def test_view_failures_raise_with_the_viewers_message(xenv, mesh):
    n = mesh.n_vertices
    with pytest.raises(RuntimeError, match=f"the mesh has {n} vertices"):
        hs.view(mesh, args=scripted(0, n + 5), env=xenv, timeout=300)
    with pytest.raises(RuntimeError, match="unknown option --bogus"):
        hs.view(mesh, args=["--bogus"], env=xenv, timeout=300)
    with pytest.raises(RuntimeError, match="exit status"):
        hs.view(mesh, args=["--stroke", "0,1,2"], env=xenv, timeout=300)
    with pytest.raises(TypeError, match="Mesh or Segmenter"):
        hs.view("mesh.off")
    with pytest.raises(TypeError, match="sequence of strings"):
        hs.view(mesh, args="--accept")


def test_view_of_a_segmenter_keeps_its_boundary_mode(xenv, mesh):
    # The exact split (METHOD.md 8.3) goes to the viewer with the session's parameters and
    # comes back as the library makes it.
    a, b = vertex_near(mesh, -1.0), vertex_near(mesh, 9.0)
    out = hs.view(hs.Segmenter(mesh, boundary="exact"), args=scripted(a, b), env=xenv, timeout=300)
    ref = hs.Segmenter(mesh, boundary="exact")
    ref.add_stroke(viewer_stroke(mesh, a, b))
    np.testing.assert_array_equal(out.labels, ref.labels)
    plain = hs.Segmenter(mesh)
    plain.add_stroke(viewer_stroke(mesh, a, b))
    assert not np.array_equal(ref.labels, plain.labels), "the exact split changes no label here: a weak test"


def _viewer_children():
    """Pids of this process's children running the viewer."""
    me, found = os.getpid(), []
    for stat in glob.glob("/proc/[0-9]*/stat"):
        try:
            ppid = int(pathlib.Path(stat).read_text().rsplit(")", 1)[1].split()[1])
            cmd = pathlib.Path(stat).with_name("cmdline").read_bytes()
        except (OSError, ValueError, IndexError):
            continue
        if ppid == me and b"harmseg_rs.viewer" in cmd:
            found.append(int(pathlib.Path(stat).parent.name))
    return found


def test_timeout_and_ctrl_c_end_the_viewer(xenv, mesh, tmp_path, monkeypatch):
    # An open window nobody closes: the timeout ends it.
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    with pytest.raises(TimeoutError, match="not closed within 3 s"):
        hs.view(mesh, env=xenv, timeout=3)
    assert _viewer_children() == []
    # Ctrl+C while the window is open: the viewer is ended and KeyboardInterrupt raised.
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("SIGINT reaches the main thread only")
    # A background job (`nohup bash .ci/run &`) starts with SIGINT ignored, and then Python installs
    # no KeyboardInterrupt handler: install Python's own for this check, and put the old one back.
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(3.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            hs.view(mesh, env=xenv, timeout=120)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, old)
    assert _viewer_children() == []
    # The temporary files are gone.
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_ends_the_viewer_command(xenv, mesh, tmp_path):
    # The command ends on SIGINT as the native binary does (Python's handler would wait forever).
    path = tmp_path / "m.ply"
    mesh.save(str(path))
    env = dict(os.environ, DISPLAY=xenv["DISPLAY"])
    env.pop("WAYLAND_DISPLAY", None)
    p = subprocess.Popen([sys.executable, "-m", "harmseg_rs.viewer", str(path)], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        with pytest.raises(subprocess.TimeoutExpired):
            p.wait(3)  # the window is open
        p.send_signal(signal.SIGINT)
        assert p.wait(30) == -signal.SIGINT
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stderr.close()


def test_the_viewer_command_is_installed():
    exe = pathlib.Path(sys.executable).with_name("harmseg-viewer")
    assert exe.is_file(), f"no console script at {exe}"
    r = subprocess.run([str(exe), "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "usage: harmseg-viewer" in r.stdout and "--session-out" in r.stdout
    r = subprocess.run([str(exe), "--bogus"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "unknown option --bogus" in r.stderr
    # python -m runs the same, with nothing on stderr (no double import warning).
    r = subprocess.run([sys.executable, "-m", "harmseg_rs.viewer", "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "usage: harmseg-viewer" in r.stdout
    assert r.stderr == "", r.stderr
