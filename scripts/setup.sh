#!/usr/bin/env bash
# Installs what glad needs on a fresh Debian/Ubuntu machine: a C toolchain for the -sys crates.
# Idempotent: skips apt-get when every package is already installed. Needs a Rust toolchain (rustup).
set -euo pipefail
packages=(build-essential pkg-config)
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
