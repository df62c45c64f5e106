"""Shared pytest configuration for the harmseg Python tests.

* Puts this ``tests/`` folder on ``sys.path`` so test modules can ``import reference, meshes``.
* ``psb`` fixture: the Princeton Segmentation Benchmark subset folder (``off/``, ``seg/``) as a
  ``pathlib.Path``. It is ``$HARMSEG_PSB`` when that is set, else ``<repo>/../shared/data/psb``
  (``<repo>`` = the parent of ``tests/``). When the folder does not exist the test is skipped
  with a reason (never silently passed), except under ``CI=true``, where it fails.
"""

import os
import pathlib
import sys

import pytest

TESTS_DIR = pathlib.Path(__file__).resolve().parent
REPO_DIR = TESTS_DIR.parent

if str(TESTS_DIR) not in sys.path:
    sys.path.insert(0, str(TESTS_DIR))


def psb_path():
    """The benchmark folder the ``psb`` fixture uses (it may not exist)."""
    env = os.environ.get("HARMSEG_PSB")
    if env:
        return pathlib.Path(env)
    return (REPO_DIR / ".." / "shared" / "data" / "psb").resolve()


@pytest.fixture(scope="session")
def psb():
    """Path of the benchmark data folder; skips the test when it is absent."""
    p = psb_path()
    if not p.is_dir():
        if os.environ.get("CI") == "true":
            pytest.fail(f"benchmark data not found at {p} under CI=true; set HARMSEG_PSB")
        pytest.skip(f"benchmark data not found at {p}; set HARMSEG_PSB")
    return p


def require(module: str, reason: str):
    """``pytest.importorskip`` that fails under ``CI=true``: CI installs every optional package
    (scripts/test.sh), so a missing one there is a broken install, not a reason to skip."""
    if os.environ.get("CI") == "true":
        import importlib

        try:
            return importlib.import_module(module)
        except ImportError as e:
            pytest.fail(f"{module} is not importable under CI=true ({e}): {reason}")
    return pytest.importorskip(module, reason=reason)
