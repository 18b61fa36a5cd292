#!/usr/bin/env bash
# Installs every dependency of the project from the Debian archive: Debian 12
# ("bookworm", Embree 3, Blender 3.4) and Debian 13 ("trixie", Embree 4,
# Blender 4.3) name the packages alike.
# Safe to run again: apt-get skips what is already installed.
set -euo pipefail

packages=(
  build-essential cmake pkg-config file
  libembree-dev libtinygltf-dev libstb-dev nlohmann-json3-dev
  libopenimageio-dev openimageio-tools libopenexr-dev libimath-dev
  libcli11-dev libcsv-dev libtbb-dev libpng-dev zlib1g-dev libgtest-dev libgmock-dev libbenchmark-dev
  libopencv-dev
  python3 python3-numpy python3-matplotlib python3-pil python3-openimageio
  python3-pip python3-setuptools python3-wheel python3-venv
)
if [ "${SONAR_SKIP_BLENDER:-0}" != 1 ]; then
  packages+=(blender gimp-data-extras fonts-dejavu-core)
fi
# What only the tests need (scripts/test.sh sets SONAR_TEST_PACKAGES=1):
# debootstrap, for the Debian 13 root of scripts/test_debian13.sh; clang and
# its runtime libraries (libFuzzer), for scripts/fuzz.sh; slurm-wlm and munge,
# for the one-node Slurm cluster that tests/pipelines/test_slurm_cluster_run.py
# starts (pipelines/slurm_render.py).
if [ "${SONAR_TEST_PACKAGES:-0}" = 1 ]; then
  packages+=(debootstrap clang libclang-rt-dev slurm-wlm munge)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq "${missing[@]}"
fi
