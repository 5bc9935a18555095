#!/usr/bin/env bash
# Install the Debian packages alp3d needs on a fresh machine: offscreen OpenGL for MuJoCo
# (EGL/OSMesa through Mesa's CPU renderer) and chromium for the browser tests. Installs only
# what is missing; needs root (or sudo) the first time.
set -euo pipefail
pkgs=(libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libglu1-mesa chromium)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "installing Debian packages: ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
