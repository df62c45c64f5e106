#!/usr/bin/env bash
# Extracts the surface meshes (OFF, OBJ, PLY, STL) of Debian's CGAL demo data into a folder, for
# tests/test_cgal.py: the first argument, else $HARMSEG_CGAL, else /tmp/harmseg-cgal.
#
# The meshes are the data.tar.gz of libcgal-dev's documentation folder, which the package
# libcgal-demo ships; it is installed (apt) when missing and this script runs as root. Exits
# non-zero, saying why, when the data cannot be had.
set -euo pipefail

DEST=${1:-${HARMSEG_CGAL:-/tmp/harmseg-cgal}}
TARBALL=/usr/share/doc/libcgal-dev/data.tar.gz

if [ ! -f "$TARBALL" ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "cgal-data.sh: installing libcgal-demo (apt)" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libcgal-demo >/dev/null
  else
    echo "cgal-data.sh: $TARBALL is missing and libcgal-demo cannot be installed here (needs root and apt-get)" >&2
    exit 1
  fi
fi
if [ ! -f "$TARBALL" ]; then
  echo "cgal-data.sh: libcgal-demo is installed but $TARBALL is missing" >&2
  exit 1
fi

mkdir -p "$DEST"
# Only the surface-mesh formats harmseg reads; everything else (images, polylines as .cin/.polylines,
# point sets as .xyz/.pwn, ...) stays in the archive.
mapfile -t MEMBERS < <(tar tzf "$TARBALL" | grep -iE '\.(off|obj|ply|stl)$' || true)
if [ "${#MEMBERS[@]}" -eq 0 ]; then
  echo "cgal-data.sh: no OFF/OBJ/PLY/STL file in $TARBALL" >&2
  exit 1
fi
tar xzf "$TARBALL" -C "$DEST" "${MEMBERS[@]}"
echo "cgal-data.sh: ${#MEMBERS[@]} mesh files in $DEST"
