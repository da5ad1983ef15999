#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian 12 packages csipos needs. Idempotent: when everything is present it only
# checks (a second or so) and touches nothing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config ccache git
  libtorch-dev libopenblas0-openmp libopenblas-openmp-dev
  libfftw3-dev libhdf5-dev libeigen3-dev libcgal-dev libglpk-dev libpcap-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev libxxhash-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
  clang libclang-rt-14-dev
  mosquitto mosquitto-clients libmosquitto-dev python3-paho-mqtt libcpp-httplib-dev chromium openssl
  python3-numpy python3-torch python3-h5py python3-scipy
  python3-dev pybind11-dev python3-pybind11 python3-pytest python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${#missing[@]} package(s): ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  sudo_cmd=()
  [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "setup: all ${#packages[@]} packages present"
fi

# The reference BLAS makes LibTorch training ~16x slower and the -pthread OpenBLAS ignores
# torch::set_num_threads; make sure the OpenMP OpenBLAS is the one the loader picks.
for alt in libblas.so.3 liblapack.so.3; do
  target=$(update-alternatives --list "${alt}-x86_64-linux-gnu" 2>/dev/null | grep openblas-openmp | head -n1 || true)
  if [[ -n "$target" ]]; then
    current=$(readlink -f "/etc/alternatives/${alt}-x86_64-linux-gnu" || true)
    if [[ "$current" != "$(readlink -f "$target")" ]]; then
      update-alternatives --set "${alt}-x86_64-linux-gnu" "$target" >/dev/null
      echo "setup: ${alt} -> $target"
    fi
  fi
done
