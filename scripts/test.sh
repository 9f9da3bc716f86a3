#!/usr/bin/env bash
# Installs what the build needs, then runs the whole test suite and the checks that keep the code
# clean: formatting (rustfmt), lints (clippy, warnings are errors), the benchmarks compiled and run
# at toy size, and the cluster recipes of docs/cluster.md run on a one-node SLURM cluster
# (scripts/slurm-check.sh).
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
# The benchmarks, run at toy size (GLAD_BENCH_TOY): they keep working, their pixel and result
# checks hold; the figures mean nothing here. Peers that are not installed are skipped.
GLAD_BENCH_TOY=1 cargo bench --workspace --profile dev --bench world --bench render --bench train --bench planner
if [ "${1:-}" = "--torch" ]; then
  cargo test --workspace -- --include-ignored
else
  cargo test --workspace
fi
# The SLURM recipes, run for real on the binaries the tests just built (needs root or sudo, as
# setup.sh does; installs slurm-wlm and munge when missing).
# A machine that cannot start the daemons at all (exit 3) is reported, not failed; results that
# differ from single runs fail.
rc=0
. scripts/cargo-target.sh
bash scripts/slurm-check.sh --bin "$GLAD_TARGET/debug" || rc=$?
if [ "$rc" -eq 3 ]; then
  echo "test.sh: the SLURM check was SKIPPED: no cluster could be started on this machine (runs/slurm/log)" >&2
elif [ "$rc" -ne 0 ]; then
  exit "$rc"
fi
