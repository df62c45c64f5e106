"""The native viewer from Python: draw strokes on a mesh with the mouse, get the cuts back.

>>> import harmseg_rs as hs
>>> mesh = hs.Mesh.load("161.off")        # doctest: +SKIP
>>> s = hs.view(mesh)                     # doctest: +SKIP
>>> s.n_parts, s.labels; s.undo()         # doctest: +SKIP
>>> s = s.interact()                      # doctest: +SKIP

:func:`view` opens the bundled viewer (the same program as the ``harmseg-viewer`` command this
package installs) on the mesh, blocks until its window is closed and returns a
:class:`~harmseg_rs.Segmenter` with the cuts accepted in the viewer, replayed in order on the
caller's own mesh (so ``undo()`` undoes them one by one).

winit, the viewer's windowing library, allows one event loop per process, so the viewer runs as
a child process (``python -m harmseg_rs.viewer``) on temporary files: the mesh as binary PLY
(float64 coordinates, exact; the file's vertex and face order), the session it writes when the
window closes (``--session-out``). It needs a display (``DISPLAY`` or ``WAYLAND_DISPLAY``) and a
Vulkan, Metal or DX12 driver; Jupyter works when the kernel runs on the machine with the display.
"""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import threading
from typing import Mapping, Optional, Sequence, Union

from . import _core
from ._core import HarmsegError, Mesh, Segmenter

__all__ = ["main", "view"]


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The ``harmseg-viewer`` command (and ``python -m harmseg_rs.viewer``): runs the viewer in
    this process with the command-line arguments ``argv`` (default ``sys.argv[1:]``) and returns
    its exit status. ``harmseg-viewer --help`` lists the options."""
    args = sys.argv[1:] if argv is None else list(argv)
    # Ctrl+C ends the viewer as it ends the native binary (Python's own handler would only set a
    # flag that nobody checks while the window runs).
    if threading.current_thread() is not threading.main_thread():
        return _core.run_viewer([str(a) for a in args])
    old = signal.signal(signal.SIGINT, signal.SIG_DFL)
    try:
        return _core.run_viewer([str(a) for a in args])
    finally:
        signal.signal(signal.SIGINT, old)


def _stop(proc: subprocess.Popen) -> None:
    """Ends the child: terminate, then kill if it has not exited within 5 s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _same_repair(mesh: Mesh, path: pathlib.Path) -> None:
    """The viewer loads the temporary file with the default repair; its stroke ids are those of
    the repaired mesh, so the caller's mesh must repair to the same one (not so for a mesh made
    with ``weld=False`` whose file has vertices at the same position)."""
    import numpy as np

    other = Mesh.load(str(path))
    same = np.array_equal(other.repaired_to_file_vertex, mesh.repaired_to_file_vertex) and np.array_equal(
        other.repaired_to_file_face, mesh.repaired_to_file_face
    )
    if not same:
        raise HarmsegError(
            "the viewer repairs this mesh differently from how it was loaded (weld=False?): "
            "load it with the default options to open it in the viewer"
        )


def view(
    obj: Union[Mesh, Segmenter],
    *,
    timeout: Optional[float] = None,
    args: Sequence[str] = (),
    env: Optional[Mapping[str, Optional[str]]] = None,
) -> Segmenter:
    """Opens the native viewer on a mesh or a Segmenter and blocks until its window is closed.

    Returns a new :class:`~harmseg_rs.Segmenter` on the same mesh (same vertex and face ids) with
    the cuts accepted in the viewer, replayed in order so that ``undo()`` undoes them, and the
    viewer's parameters for the next stroke. With a Segmenter, the viewer opens with its cuts
    (shown, and undoable there) and its parameters; the result has the old cuts the user kept
    and the new ones. The Segmenter passed in is not changed. Closing the window without a cut
    gives a Segmenter with the cuts it opened with.

    ``timeout``: seconds to wait for the window to close; then the viewer is ended and
    ``TimeoutError`` raised. ``args``: more ``harmseg-viewer`` options, e.g.
    ``["--stroke", "12,400", "--accept"]`` (a scripted stroke from vertex 12 to 400, accepted;
    the window closes by itself). ``env``: environment variables set for the viewer process only
    (e.g. ``{"DISPLAY": ":99"}``; ``None`` removes one, e.g. ``{"WAYLAND_DISPLAY": None}``).

    Raises ``RuntimeError`` (with the viewer's error output) when the viewer fails or closes
    without writing its session, ``HarmsegError`` when the cuts cannot be replayed on the mesh,
    ``TypeError`` for anything but a Mesh or a Segmenter. Ctrl+C (``KeyboardInterrupt``) ends
    the viewer and is raised again.
    """
    if isinstance(obj, Segmenter):
        segmenter: Optional[Segmenter] = obj
        mesh = obj.mesh
    elif isinstance(obj, Mesh):
        segmenter, mesh = None, obj
    else:
        raise TypeError(f"view() takes a harmseg_rs.Mesh or Segmenter, not {type(obj).__name__}")
    if isinstance(args, (str, bytes)):
        raise TypeError("args must be a sequence of strings, e.g. ['--stroke', '12,400']")
    extra = [str(a) for a in args]

    with tempfile.TemporaryDirectory(prefix="harmseg-view-") as tmp:
        tmpdir = pathlib.Path(tmp)
        mesh_file = tmpdir / "mesh.ply"
        mesh.save(str(mesh_file))
        _same_repair(mesh, mesh_file)
        if segmenter is not None:
            open_file = tmpdir / "open.json"
            segmenter.save_session(str(open_file), str(mesh_file))
        else:
            open_file = mesh_file
        out = tmpdir / "out.json"
        cmd = [sys.executable, "-m", "harmseg_rs.viewer", str(open_file), "--session-out", str(out), *extra]
        child_env = dict(os.environ)
        for k, v in (env or {}).items():
            if v is None:
                child_env.pop(k, None)
            else:
                child_env[k] = str(v)
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stderr=subprocess.PIPE, env=child_env)
        try:
            _, err_bytes = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            _stop(proc)
            raise TimeoutError(f"the viewer's window was not closed within {timeout} s; the viewer was ended")
        except BaseException:  # KeyboardInterrupt included: never leave the window open
            _stop(proc)
            raise
        stderr = err_bytes.decode("utf-8", "replace").strip()
        if proc.returncode != 0:
            raise RuntimeError(f"the viewer failed (exit status {proc.returncode}):\n{stderr}")
        if not out.is_file():
            raise RuntimeError(f"the viewer closed without writing its session:\n{stderr}")
        with open(out, encoding="utf-8") as f:
            written = json.load(f)
        # Session v2 (docs/SESSION.md): the mesh path is relative to the session file's folder.
        opened = (written.get("mesh") or {}).get("path")
        where = out.parent / opened if isinstance(opened, str) else None
        if not (where is not None and where.exists() and os.path.samefile(where, mesh_file)):
            raise RuntimeError(
                f"the viewer's session is for another mesh ({opened!r}): was another file opened in the viewer?"
            )
        return Segmenter.load_session(str(out), mesh=mesh)


if __name__ == "__main__":
    sys.exit(main())
