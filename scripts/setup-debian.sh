#!/usr/bin/env bash
# Installs the Debian 12 packages that cosil's build, tests and optional adapters need. Idempotent: packages
# already installed are left alone, and nothing is installed when everything is present.
#
#   scripts/setup-debian.sh            build + tests + the MuJoCo, Box2D and Bullet adapters
#   scripts/setup-debian.sh --minimal  build + tests only (the adapters are then reported as off)
#   scripts/setup-debian.sh --bench    also PyTorch + OpenBLAS-OpenMP, for the reference benchmarks in bench/
#   scripts/setup-debian.sh --fuzz     also clang-14 + libFuzzer, for scripts/fuzz.sh (docs/reliability.md)
#   scripts/setup-debian.sh --slurm    also Slurm + munge, for scripts/slurm-single-node.sh and its test
set -euo pipefail

core=(cmake ninja-build g++ libeigen3-dev catch2 gnuplot-nox libtomlplusplus-dev)  # cosil plot, cosil sweep
adapters=(libmujoco-dev libqhull-dev libbox2d-dev libbullet-dev)
bench=(python3-torch python3-numpy libopenblas0-openmp libxsmm-dev libdnnl-dev)  # the last two: cosil-bench-libs
fuzz=(clang-14 libfuzzer-14-dev)
slurm=(slurmctld slurmd slurm-client munge)

want=("${core[@]}")
with_adapters=1
for arg in "$@"; do
  case "$arg" in
    --minimal) with_adapters=0 ;;
    --bench) want+=("${bench[@]}") ;;
    --fuzz) want+=("${fuzz[@]}") ;;
    --slurm) want+=("${slurm[@]}") ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "setup-debian.sh: unknown option '$arg' (try --help)" >&2; exit 2 ;;
  esac
done
[ "$with_adapters" = 1 ] && want+=("${adapters[@]}")

missing=()
for pkg in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup-debian.sh: all ${#want[@]} packages are installed"
  exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
  echo "setup-debian.sh: apt-get not found; install these packages by hand: ${missing[*]}" >&2
  exit 1
fi
sudo=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then sudo=(sudo); else
    echo "setup-debian.sh: need root (or sudo) to install: ${missing[*]}" >&2; exit 1
  fi
fi
echo "setup-debian.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! "${sudo[@]}" apt-get update -qq || ! "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"; then
  echo "setup-debian.sh: apt-get could not install: ${missing[*]}" >&2
  echo "  (is this Debian 12 with its package mirror reachable?)" >&2
  exit 1
fi
echo "setup-debian.sh: done"
