#!/usr/bin/env bash
# Installs every Debian (bookworm) package dreamtown needs to build, test and run.
# Idempotent: when everything is already installed it prints nothing and exits 0.
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake pkg-config ninja-build clang-format
  # physics, maths, images
  libbullet-dev libeigen3-dev libopencv-dev
  # headless OpenGL through EGL (Mesa llvmpipe on CPU) and a GL loader
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libepoxy-dev
  # motion planning; OMPL's CMake config links these boost libraries
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  # neural networks (CPU libtorch), a fast BLAS, distributed training and collection
  libtorch-dev libopenblas0-pthread libgloo-dev libopenmpi-dev openmpi-bin
  # datasets (HDF5; SHA-256 in the manifests) and the Python reader the docs show
  libhdf5-dev python3-h5py libssl-dev
  # configs, JSON, CLI, logging
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev
  # OpenDRIVE maps (XML)
  libpugixml-dev
  # tests and benchmarks; clang for `make sanitize` (ASan, UBSan, LSan, libFuzzer)
  libgtest-dev libgmock-dev libbenchmark-dev clang-14 libclang-rt-14-dev
  # the Python package (pybind11 extension), its tests and the PyTorch examples
  pybind11-dev python3-dev python3-numpy python3-pytest python3-torch
  # `pip install .` into a venv or another interpreter (pyproject.toml, setup.py)
  python3-pip python3-venv python3-setuptools python3-wheel
  # charts (PNG and SVG; docs/architecture.md)
  python3-matplotlib
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup.sh: installing ${#missing[@]} Debian packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup.sh: done"
