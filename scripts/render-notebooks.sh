#!/usr/bin/env bash
# Executes the notebooks in place, so that the committed notebooks show their figures:
# notebooks/03_shipped.ipynb on the shipped bundles (checkpoints/, committed), and — after
# `bash scripts/quickstart.sh` — notebooks/01_dataset.ipynb on datasets/quick.h5 and
# notebooks/02_training.ipynb on checkpoints/quick/. Each must stay under 1 MB.
#   bash scripts/render-notebooks.sh            all three
#   bash scripts/render-notebooks.sh --shipped  03_shipped.ipynb alone (no quickstart needed)
set -euo pipefail
cd "$(dirname "$0")/.."
notebooks=(03_shipped.ipynb)
if [ "${1:-}" != "--shipped" ]; then
  for need in datasets/quick.h5 checkpoints/quick/curves/curves.json; do
    if [ ! -e "$need" ]; then
      echo "render-notebooks: $need is missing; run bash scripts/quickstart.sh first (or pass --shipped)" >&2
      exit 1
    fi
  done
  notebooks=(01_dataset.ipynb 02_training.ipynb 03_shipped.ipynb)
fi
jupyter=.venv/bin/jupyter
if [ ! -x "$jupyter" ]; then
  echo "render-notebooks: $jupyter is missing; run bash scripts/setup.sh first" >&2
  exit 1
fi
cd notebooks
for nb in "${notebooks[@]}"; do
  # The notebooks' defaults (../datasets/quick.h5, ../checkpoints/quick) are the quickstart's outputs.
  env -u GLAD_DATASET -u GLAD_RUN "../$jupyter" nbconvert --to notebook --execute --inplace \
    --ClearMetadataPreprocessor.enabled=True --ExecutePreprocessor.timeout=300 "$nb"
  size=$(stat -c %s "$nb")
  if [ "$size" -gt 1048576 ]; then
    echo "render-notebooks: notebooks/$nb is $size bytes, over 1 MB" >&2
    exit 1
  fi
  echo "notebooks/$nb: $size bytes"
done
