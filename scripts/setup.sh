#!/usr/bin/env bash
# Installs every Debian 12 package grainreel needs to build, run and test.
# Idempotent: packages already present are skipped. Needs root (prints the apt line otherwise).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git python3 clang-format
  libeigen3-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libosmesa6-dev libegl-dev libgl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri
  libpng-dev libfreetype-dev fonts-dejavu-core libcairo2-dev
  libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
  slurmctld slurmd slurm-client munge
  pybind11-dev python3-dev python3-numpy python3-pytest
  python3-ase python3-gsd python3-vtk9 python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "setup: missing packages; run as root:" >&2
  echo "  apt-get update && apt-get install -y --no-install-recommends ${missing[*]}" >&2
  exit 1
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
