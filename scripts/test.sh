#!/usr/bin/env bash
# Installs what the build needs, then runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --torch
cargo test --workspace
