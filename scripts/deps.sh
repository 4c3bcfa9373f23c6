#!/usr/bin/env bash
# Shared dependency step of the Quick start commands: installs the Debian 12 packages a command needs, as root,
# only when something is missing (so a machine that has them needs no network).
#   bash scripts/deps.sh example   compiler, cmake, Eigen, Node.js and npm (the viewer page is built with them)
#   bash scripts/deps.sh quick     + what `scripts/test --quick` (the unit tests) needs: clang, clang-format,
#                                  Ninja, GoogleTest, urdfdom
#   bash scripts/deps.sh test      + Ninja, GoogleTest, Google Benchmark, urdfdom, KDL, kdl_parser, clang, the Cortex-M
#                                  toolchain, QEMU, python3-dev, pybind11, numpy, pytest, PyKDL, matplotlib, Chromium,
#                                  valgrind, clang's sanitizer runtimes, Doxygen, colcon (cmake and ROS package.xml
#                                  support, bash setup scripts), ament_cmake and clang-format
set -euo pipefail
set_name=${1:-test}
pkgs=(cmake make g++ libeigen3-dev)
case "$set_name" in
  example | quick | test) ;;
  *) echo "deps: unknown set '$set_name' (valid: example, quick, test)" >&2; exit 2 ;;
esac
# Node.js and npm (not for the unit tests): a machine that has both commands (from any source) keeps them.
if [ "$set_name" != quick ] && { ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; }; then
  pkgs+=(nodejs npm)
fi
python_pkgs=(python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest python3-pykdl python3-matplotlib)
if [ "$set_name" = quick ]; then
  pkgs+=(clang clang-format ninja-build libgtest-dev liburdfdom-dev libtinyxml-dev)
fi
if [ "$set_name" = test ]; then
  pkgs+=(clang ninja-build libgtest-dev libbenchmark-dev liburdfdom-dev libtinyxml-dev liborocos-kdl-dev libkdl-parser-dev
         gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib libnewlib-arm-none-eabi binutils-arm-none-eabi
         qemu-system-arm chromium valgrind libclang-rt-14-dev doxygen
         colcon python3-colcon-cmake python3-colcon-ros python3-colcon-bash ament-cmake pkgconf clang-format
         "${python_pkgs[@]}")
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "deps: missing ${missing[*]}; run as root (or install them with sudo apt-get install)" >&2
    exit 1
  fi
  echo "deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
