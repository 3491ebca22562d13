#!/usr/bin/env bash
# Installs every Debian bookworm package CRAFT needs to build, test and run. Idempotent: it
# only calls apt-get when something is missing. Run as root (or with sudo available).
set -euo pipefail

packages=(
  # build
  build-essential cmake ninja-build pkg-config git
  # libraries
  libtorch-dev libopenblas0-pthread libeigen3-dev libopencv-dev libhdf5-dev nlohmann-json3-dev
  libfftw3-dev libssl-dev libzip-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  # simulator: MuJoCo physics, offscreen rendering through EGL with Mesa on the CPU
  libmujoco-dev libegl-dev libgl1-mesa-dri libegl-mesa0 libgles-dev
  # the sanitizer build and the fuzz harnesses (scripts/sanitize.sh): clang, ASan, libFuzzer
  clang clang-14 libfuzzer-14-dev
  # the Python package craft (python/, docs/python.md), its tests and examples
  python3-dev pybind11-dev python3-pybind11 python3-pytest python3-matplotlib
  # reference implementations the tests compare against (run with /usr/bin/python3)
  python3 python3-numpy python3-scipy python3-pywt python3-h5py python3-torch
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq "${missing[@]}"
