#!/usr/bin/env bash
# Installs every Debian package isc3 needs. Idempotent, non-interactive, one `apt-get update`.
# Usage: scripts/install-deps.sh [--optional | --reliability]
#   --optional     also installs the comparison/oracle packages (libtorch, MuJoCo, clang fuzzer runtime).
#   --reliability  also installs what scripts/fuzz.sh and scripts/soak.sh need (clang, libFuzzer, valgrind).
# Nothing is downloaded from anywhere but Debian's archive.
set -euo pipefail

core=(
  build-essential cmake pkg-config
  libode-dev libeigen3-dev liburdfdom-dev liburdfdom-headers-dev libassimp-dev libosmesa6-dev
  libpng-dev ffmpeg nlohmann-json3-dev libtomlplusplus-dev libcli11-dev libgtest-dev libgmock-dev
  libbenchmark-dev hershey-fonts-data python3-numpy python3-matplotlib
  libopenmpi-dev openmpi-bin
  nodejs npm python3-pip python3-setuptools python3-wheel
)
optional=(
  libtorch-dev libopenblas0-pthread libmujoco-dev libqhull-dev libclang-rt-14-dev clang-14 valgrind
)

reliability=(clang-14 libclang-rt-14-dev valgrind)

want=("${core[@]}")
if [[ "${1:-}" == "--optional" ]]; then want+=("${optional[@]}"); fi
if [[ "${1:-}" == "--reliability" ]]; then want+=("${reliability[@]}"); fi

# A package is present when it is installed or when an installed package provides it (NodeSource's nodejs
# provides npm and conflicts with Debian's: asking apt for npm there would fail).
provided=$(dpkg-query -W -f='${db:Status-Abbrev}|${Provides}\n' 2>/dev/null |
  awk -F'|' '$1 ~ /^ii/ && $2 != "" {print $2}' | tr ',' '\n' | sed 's/([^)]*)//g; s/^ *//; s/ *$//' | sort -u)
missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" && continue
  grep -qxF "$p" <<<"$provided" && continue
  missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#want[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
