#!/usr/bin/env bash
# Installs the Debian 12 packages hopnav needs, only those that are missing (idempotent).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libembree-dev libassimp-dev libeigen3-dev libtbb-dev
  libhdf5-dev hdf5-tools
  libcli11-dev libtomlplusplus-dev libfmt-dev libspectra-dev libstb-dev
  libopenmpi-dev openmpi-bin
  libpcl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-h5py python3-numpy python3-dev python3-pytest pybind11-dev
  clang libclang-rt-14-dev nlohmann-json3-dev
  libjs-three chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install_deps: installing ${#missing[@]} missing packages: ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done"
