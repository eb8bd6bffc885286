#!/bin/sh
# Set up on a fresh Debian 12 machine: install the Debian packages that are missing, then
# configure and build hilorl into ./build (Release, warnings as errors).
set -eu
cd "$(dirname "$0")/.."
packages="build-essential cmake pkg-config binutils python3 python3-dev python3-numpy python3-pytest
  python3-setuptools python3-pip python3-venv pybind11-dev libeigen3-dev libbullet-dev libode-dev libfcl-dev
  nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev graphviz chromium libopenmpi-dev openmpi-bin"
missing=""
for p in $packages; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "setup: installing Debian packages:$missing"
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
fi
jobs="${HILORL_JOBS:-2}"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHILORL_WERROR=ON
cmake --build build -j"$jobs"
