#!/usr/bin/env bash
# Installs what the build needs, then runs the whole test suite.
#   scripts/test.sh           everything but the PyTorch-import tests (CI runs this)
#   scripts/test.sh --torch   also installs PyTorch (~6 GB with PyPI's CUDA libraries) and runs the
#                             PyTorch-import tests (trainer/tests/torch_import.rs, `#[ignore]`d otherwise)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--torch" ]; then
  bash scripts/setup.sh --torch
  cargo test --workspace -- --include-ignored
else
  bash scripts/setup.sh
  cargo test --workspace
fi
