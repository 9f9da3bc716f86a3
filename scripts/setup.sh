#!/usr/bin/env bash
# Installs what glad needs on a fresh Debian/Ubuntu machine (idempotent):
# - Debian packages: a C toolchain, HDF5 (libhdf5-dev), Mesa's software Vulkan for rendering without
#   a GPU (mesa-vulkan-drivers, libvulkan1), Python's venv;
# - a Python virtual environment in .venv with h5py, matplotlib, Jupyter's nbconvert and
#   scikit-learn, for the interop tests (h5py reads our files, SE-SVM agrees with scikit-learn's SVC)
#   and the notebooks.
# Options: --torch (PyTorch, for its benchmarks and import test), --traffic-peers (SUMO and
# highway-env, for the world benchmark).
# Needs a Rust toolchain (rustup).
set -euo pipefail
cd "$(dirname "$0")/.."
packages=(build-essential pkg-config cmake libhdf5-dev mesa-vulkan-drivers libvulkan1 python3 python3-venv)
missing=()
for p in "${packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${missing[@]}"
fi
command -v cargo >/dev/null || { echo "error: cargo not found; install Rust with rustup (https://rustup.rs)" >&2; exit 1; }
if [ ! -x .venv/bin/jupyter ] || ! .venv/bin/python -c "import h5py, matplotlib, nbformat, sklearn" 2>/dev/null; then
  python3 -m venv .venv
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet --no-cache-dir h5py matplotlib nbconvert nbformat ipykernel scikit-learn
fi
# PyTorch and torchvision (CPU use of PyPI's wheels, ~3 GB with their CUDA libraries): only for the
# PyTorch-import test and the benchmarks against PyTorch — `scripts/setup.sh --torch`.
if [ "${1:-}" = "--torch" ] && ! .venv/bin/python -c "import torch, torchvision" 2>/dev/null; then
  .venv/bin/python -m pip install --quiet --no-cache-dir torch torchvision
fi
# The traffic-simulation peers of `cargo bench --bench world` (benches/traffic_peer.py): SUMO with
# its netconvert and libsumo (PyPI's eclipse-sumo, libsumo) and highway-env — `scripts/setup.sh --traffic-peers`.
if [ "${1:-}" = "--traffic-peers" ] && ! .venv/bin/python -c "import libsumo, highway_env" 2>/dev/null; then
  .venv/bin/python -m pip install --quiet --no-cache-dir eclipse-sumo libsumo highway-env
fi
