#!/usr/bin/env bash
# Installs everything harmseg needs (into ./.venv) and runs every test: cargo test, then the
# wheel built with maturin and pytest. The README's quick start and .ci/run both call this.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

PY=${PYTHON:-python3}
VENV=${HARMSEG_VENV:-$PWD/.venv}
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV" || { apt-get update -qq && apt-get install -y -qq python3-venv && "$PY" -m venv "$VENV"; }
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check "maturin>=1.5,<2" numpy scipy libigl pytest trimesh hypothesis "dask[distributed]>=2023.1"

# System packages the viewer's tests need (lavapipe, Xvfb); the script is the viewer's own.
if [ -f crates/harmseg-viewer/install-deps.sh ]; then bash crates/harmseg-viewer/install-deps.sh; fi

echo "== cargo test (library and viewer)"
cargo test --release --workspace --exclude harmseg-py
# The measured experiments (multilevel PCG), behind the library's `experiments` feature.
cargo test --release -p harmseg --features experiments --test multilevel

echo "== build and install the wheel"
VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH" maturin develop --release -q

# Real meshes with the defects users' files have (Debian's libcgal-demo), for tests/test_cgal.py.
bash scripts/cgal-data.sh || echo "CGAL demo data unavailable: tests/test_cgal.py will skip (and fail under CI=true)"

echo "== pytest"
set +e
"$VENV/bin/python" -m pytest tests -q "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: that is a failure" >&2
  rc=1
fi

# The Blender extension's headless tests: Blender as the bpy module (5.0.1, which needs
# numpy < 2) in a venv of its own, the extension installed from the zip the build script makes.
echo "== Blender extension (bpy, headless)"
BVENV=${HARMSEG_BLENDER_VENV:-$PWD/.venv-blender}
[ -x "$BVENV/bin/python" ] || "$PY" -m venv "$BVENV"
if "$BVENV/bin/python" -m pip install -q --disable-pip-version-check "bpy==5.0.1" "numpy<2" pytest; then
  HARMSEG_VENV="$VENV" HARMSEG_BLENDER_VENV="$BVENV" bash scripts/build-blender-extension.sh --local
else
  echo "bpy==5.0.1 could not be installed into $BVENV: the Blender tests fail under CI=true" >&2
fi
set +e
"$BVENV/bin/python" -m pytest blender/tests -q
brc=$?
set -e
if [ "$brc" -eq 5 ]; then
  echo "pytest collected no Blender tests: that is a failure" >&2
  brc=1
fi
[ "$rc" -ne 0 ] && exit "$rc"
exit "$brc"
