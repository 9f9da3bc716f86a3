#!/usr/bin/env bash
# Installs what the build needs, then runs the whole test suite and the checks that keep the code
# clean: formatting (rustfmt), lints (clippy, warnings are errors), the benchmarks compiled, and the
# cluster recipes of docs/cluster.md run on a one-node SLURM cluster (scripts/slurm-check.sh).
#   scripts/test.sh           everything but the PyTorch-import tests (CI runs this)
#   scripts/test.sh --torch   also installs PyTorch (~3 GB with PyPI's CUDA libraries) and runs the
#                             PyTorch-import tests (trainer/tests/torch_import.rs, `#[ignore]`d otherwise)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--torch" ]; then
  bash scripts/setup.sh --torch
else
  bash scripts/setup.sh
fi
cargo fmt --all --check
cargo clippy --workspace --all-targets -- -D warnings
cargo build --workspace --benches
if [ "${1:-}" = "--torch" ]; then
  cargo test --workspace -- --include-ignored
else
  cargo test --workspace
fi
# The SLURM recipes, run for real on the binaries the tests just built (needs root or sudo, as
# setup.sh does; installs slurm-wlm and munge when missing).
bash scripts/slurm-check.sh --bin target/debug
