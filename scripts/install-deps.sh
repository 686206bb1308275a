#!/usr/bin/env bash
# Installs the Debian 12 packages vfas builds and runs with. Idempotent: it installs only
# what is missing, and uses sudo only when not already root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libbullet-dev libbullet-extras-dev libeigen3-dev libpcl-dev libopencv-dev
  libompl-dev libfcl-dev libccd-dev liboctomap-dev
  libegl-dev libgl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri
  libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev
  libtorch-dev libopenblas0-pthread
  liborocos-kdl-dev libkdl-parser-dev liburdfdom-dev
  libassimp-dev
  libgtest-dev libgmock-dev libbenchmark-dev ffmpeg gnuplot-nox
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
