"""Fixtures of the Blender extension's headless tests (run by scripts/test.sh in .venv-blender).

- Blender is the ``bpy`` module (bpy 5.0.1 from PyPI). ``BLENDER_USER_RESOURCES`` points at a
  temporary folder before bpy is imported, so the tests never touch user settings.
- ``ext``: the extension installed from the zip that scripts/build-blender-extension.sh made
  (``$HARMSEG_BLENDER_ZIP``, else target/blender/harmseg_blender-*.zip) with Blender's own
  installer, bundled wheel included; the session-wide module ``bl_ext.user_default.harmseg_blender``.
- Missing bpy, zip, benchmark data or CLI skip with the reason, and fail under ``CI=true``.
"""

from __future__ import annotations

import os
import pathlib
import sys
import tempfile

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
_USER = tempfile.mkdtemp(prefix="harmseg-blender-user-")
os.environ["BLENDER_USER_RESOURCES"] = _USER


def missing(msg: str):
    if os.environ.get("CI") == "true":
        pytest.fail(msg + " (CI=true: this is a failure)")
    pytest.skip(msg)


def _zip():
    if os.environ.get("HARMSEG_BLENDER_ZIP"):
        return pathlib.Path(os.environ["HARMSEG_BLENDER_ZIP"])
    zips = sorted((REPO / "target" / "blender").glob("harmseg_blender-*.zip"))
    return zips[0] if zips else None


def _install():
    """Installs the extension at collection time (the test modules import its harmseg_rs);
    returns (module, None) or (None, why not)."""
    try:
        import bpy
    except ImportError as e:  # the environment decides
        return None, f"bpy is not importable ({e}): scripts/test.sh installs bpy==5.0.1 into .venv-blender"
    z = _zip()
    if z is None or not z.exists():
        return None, "no extension zip: run `bash scripts/build-blender-extension.sh --local`"
    r = bpy.ops.extensions.package_install_files(filepath=str(z), repo="user_default", enable_on_install=True)
    mod = sys.modules.get("bl_ext.user_default.harmseg_blender")
    if r != {"FINISHED"} or mod is None:
        return None, f"installing {z} failed ({r})"
    return mod, None


EXT, WHY = _install()


@pytest.fixture(scope="session")
def ext():
    if EXT is None:
        missing(WHY)
    import harmseg_rs

    # The bundled wheel is the harmseg_rs in use, not one of the test venv.
    assert pathlib.Path(_USER) in pathlib.Path(harmseg_rs.__file__).parents, harmseg_rs.__file__
    return EXT


@pytest.fixture
def clean(ext):
    """An empty scene and no harmseg documents."""
    import bpy

    ext.document.shutdown()
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    for m in list(bpy.data.meshes):
        bpy.data.meshes.remove(m)
    for m in list(bpy.data.materials):
        bpy.data.materials.remove(m)
    yield ext
    ext.document.shutdown()


@pytest.fixture(scope="session")
def psb():
    p = pathlib.Path(os.environ.get("HARMSEG_PSB") or (REPO / ".." / "shared" / "data" / "psb")).resolve()
    if not (p / "off" / "161.off").exists():
        missing(f"benchmark data not found at {p}; set HARMSEG_PSB")
    return p


@pytest.fixture(scope="session")
def cli():
    exe = REPO / "target" / "release" / "harmseg"
    if not exe.exists():
        missing(f"the harmseg CLI is not built ({exe}): run `cargo build --release -p harmseg-cli`")
    return exe
