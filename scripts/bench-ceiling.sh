#!/usr/bin/env bash
# The perception ceiling's model, chosen by measuring: glad-train ceiling with each of its models
# (gradient-boosted trees, SE-ANN's MLP, the RBF SVM) and scikit-learn's classifiers on the same
# dataset's ground-truth affordances + direction, F1 of the unsafe class at 6/6 of D_train.
#   scripts/bench-ceiling.sh [D.h5]   (default: collects 4,000 paper-preset instances at 16 px, seed 7)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
cargo build -q -p collector -p trainer
. scripts/cargo-target.sh
data=${1:-datasets/ceiling-bench.h5}
if [ ! -f "$data" ]; then
  "$GLAD_TARGET/debug/"glad-collect --preset paper --count 4000 --image-size 16 --seed 7 --out "$data" --quiet >/dev/null
fi
echo "| model | split | train / test | F1 (unsafe) | fit s |"
echo "|---|---|---|---|---|"
for model in gbdt ann svm; do
  "$GLAD_TARGET/debug/"glad-train ceiling --data "$data" --model "$model" --sixths 6 --json 2>/dev/null |
    .venv/bin/python -c "
import json, sys
d = json.load(sys.stdin)
for p in d['points']:
    print(f\"| glad-train ceiling --model $model | {p['split']} | {p['train_len']} / {p['test_len']} | {p['f1']:.3f} | {p['fit_seconds']:.1f} |\")"
done
.venv/bin/python scripts/ceiling_sklearn.py "$data"
