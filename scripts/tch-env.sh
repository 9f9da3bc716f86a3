#!/usr/bin/env bash
# Source this (`. scripts/tch-env.sh`) to build and run the trainer on burn's LibTorch backend:
#   . scripts/tch-env.sh && cargo build -p trainer --features tch && target/debug/glad-train …
# It installs PyPI's torch 2.9.0 into .venv when missing (the version tch 0.22 is written against;
# the wheel ships libtorch, its headers and its oneDNN/OpenMP), points torch-sys's build at it
# (LIBTORCH_USE_PYTORCH) and the loader at its libraries. Nothing is downloaded at build time.
_glad_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if ! "$_glad_root/.venv/bin/python" -c "import torch, sys; sys.exit(torch.__version__.split('+')[0] != '2.9.0')" 2>/dev/null; then
  "$_glad_root/.venv/bin/python" -m pip install --quiet --no-cache-dir torch==2.9.0 torchvision==0.24.0
fi
export VIRTUAL_ENV="$_glad_root/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
export LIBTORCH_USE_PYTORCH=1
_glad_torch_lib=$("$VIRTUAL_ENV/bin/python" -c "import torch, os; print(os.path.join(os.path.dirname(torch.__file__), 'lib'))")
export LD_LIBRARY_PATH="$_glad_torch_lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
unset _glad_root _glad_torch_lib
