#!/usr/bin/env bash
# Installs every Debian package vkpose needs (idempotent), then configures and builds Release
# into build/. Usage: tools/setup.sh [extra cmake args]
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libvulkan-dev libvulkan1 mesa-vulkan-drivers vulkan-tools vulkan-validationlayers
  glslang-tools spirv-tools
  libeigen3-dev libopencv-dev libstb-dev
  libgtest-dev libbenchmark-dev
  pybind11-dev python3-pybind11 python3-dev python3-pytest
  clang-14 libclang-rt-14-dev
  python3-torch python3-numpy python3-opencv python3-scipy
  libopenblas0-pthread
)
tools/install_packages.sh "${packages[@]}"
# The second lavapipe the tests also run on (cmake/mesa25.cmake): Mesa 25.0.7, unpacked into build/.
tools/fetch_lavapipe.sh build

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build build -j"$(nproc)"
