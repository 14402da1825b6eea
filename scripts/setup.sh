#!/usr/bin/env bash
# Installs every Debian package Crosshatch needs to build, run and test.
# Idempotent: packages already present are left alone; `apt-get update` runs once,
# and only when something is missing. Needs root (as on the project's machines).
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git ca-certificates
  # core: maths, threads
  libglm-dev libtbb-dev
  # reference visibility: Embree 3 ray casts
  libembree-dev
  # apps: command-line parsing
  libcli11-dev
  # io: glTF
  libtinygltf-dev nlohmann-json3-dev
  # io: image files (PNG, EXR, ...)
  libopenimageio-dev fonts-dejavu-core
  # the GL path (optional: without these it is not built): EGL and OpenGL headers and
  # libraries (glvnd), and Mesa's EGL and drivers (llvmpipe where there is no GPU)
  libegl-dev libopengl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
  # tests and benchmarks
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  # tests: the stages page opened in a real browser (headless; skipped without it)
  chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
