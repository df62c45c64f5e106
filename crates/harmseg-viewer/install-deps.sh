#!/usr/bin/env bash
# Debian packages the viewer's tests need: Mesa's lavapipe Vulkan driver (software rendering for
# egui_kittest's wgpu snapshots and the real binary), Xvfb + xvfb-run (a virtual X display for the
# real-binary screenshot test) and the X11/xkbcommon libraries winit loads at run time.
# Idempotent: installs nothing when everything is already there.
set -euo pipefail
PKGS=(mesa-vulkan-drivers libvulkan1 xvfb xauth libx11-6 libx11-xcb1 libxcursor1 libxrandr2 libxi6
      libxkbcommon0 libxkbcommon-x11-0 libxcb1)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps.sh: missing packages ${missing[*]} and not root (no sudo)" >&2; exit 1
  fi
fi
echo "install-deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
