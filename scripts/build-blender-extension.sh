#!/usr/bin/env bash
# Builds the installable Blender extension zip (docs/BLENDER.md): the harmseg_rs wheel bundled
# with blender/harmseg_blender through the manifest's `wheels`, validated and packaged by
# Blender's own `blender_ext.py` (from the bpy wheel, run on plain Python).
#
#   bash scripts/build-blender-extension.sh            # release: a manylinux_2_28 wheel (zig links it)
#   bash scripts/build-blender-extension.sh --local    # a wheel for this machine only (tests)
#   bash scripts/build-blender-extension.sh --wheel W  # bundle the wheel W
#
# Output: target/blender/harmseg_blender-<version>-<platform>.zip (the path is printed last).
# Environment: HARMSEG_VENV (the main venv, with maturin, made if missing; default ./.venv),
# HARMSEG_BLENDER_VENV (a venv with bpy, whose blender_ext.py packages; default ./.venv-blender;
# without it, the `blender` on PATH packages).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

VENV=${HARMSEG_VENV:-$PWD/.venv}
BVENV=${HARMSEG_BLENDER_VENV:-$PWD/.venv-blender}
mode=release
wheel=
while [ $# -gt 0 ]; do
  case "$1" in
    --local) mode=local ;;
    --wheel) wheel=$(realpath "$2"); shift ;;
    *) echo "build-blender-extension.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done

# maturin, in the main venv (made if missing, as scripts/test.sh makes it).
if [ ! -x "$VENV/bin/maturin" ] && [ -z "$wheel" ]; then
  [ -x "$VENV/bin/python" ] || "${PYTHON:-python3}" -m venv "$VENV"
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check "maturin>=1.5,<2"
fi

out=$PWD/target/blender
rm -rf "$out/stage"
if [ -z "$wheel" ]; then
  rm -rf "$out/wheels"
  mkdir -p "$out/wheels"
  if [ "$mode" = release ]; then
    # Blender's Python runs on many Linux systems: link against glibc 2.28 with zig.
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check ziglang
    VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH" maturin build --release -q --zig --compatibility manylinux_2_28 -o "$out/wheels"
  else
    VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH" maturin build --release -q --compatibility linux -o "$out/wheels"
  fi
  wheel=$(ls "$out"/wheels/harmseg_rs-*.whl | head -n1)
fi

# The platform Blender names for the wheel's tag.
tag=$(basename "$wheel" .whl | awk -F- '{print $NF}')
case "$tag" in
  *linux*x86_64) platform=linux-x64 ;;
  *linux*aarch64) platform=linux-arm64 ;;
  macosx*arm64) platform=macos-arm64 ;;
  macosx*x86_64) platform=macos-x64 ;;
  win_amd64) platform=windows-x64 ;;
  win_arm64) platform=windows-arm64 ;;
  *) echo "build-blender-extension.sh: no Blender platform for the wheel tag $tag" >&2; exit 1 ;;
esac

stage=$out/stage
cp -r blender/harmseg_blender "$stage"
rm -rf "$stage/__pycache__"
mkdir -p "$stage/wheels"
[ "$(dirname "$wheel")" = "$stage/wheels" ] || cp "$wheel" "$stage/wheels/"
name=$(basename "$wheel")
# The packaged manifest names the wheel and its platform.
sed -i "s|^# wheels = .*|wheels = [\"./wheels/$name\"]\nplatforms = [\"$platform\"]|" "$stage/blender_manifest.toml"

# Blender's packager: a Blender on PATH, else blender_ext.py from the bpy wheel of $BVENV.
if [ -x "$BVENV/bin/python" ] && "$BVENV/bin/python" -c 'import importlib.util, sys; sys.exit(importlib.util.find_spec("bpy") is None)'; then
  ext=$("$BVENV/bin/python" -c 'import importlib.util, pathlib
root = pathlib.Path(importlib.util.find_spec("bpy").submodule_search_locations[0])
print(next(root.glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py")))')
  package() { "$BVENV/bin/python" "$ext" "$@"; }
elif command -v blender > /dev/null; then
  package() { blender --factory-startup --command extension "$@"; }
else
  echo "build-blender-extension.sh: needs Blender on PATH or bpy in $BVENV (pip install bpy==5.0.1 'numpy<2')" >&2
  exit 1
fi
package validate "$stage"
package build --source-dir "$stage" --output-dir "$out" --split-platforms
ls "$out"/harmseg_blender-*-"${platform//-/_}".zip
