#!/usr/bin/env bash
# Collection throughput of the two sources side by side on this machine, in one run: the paper
# preset (the authors' forced-merge trials) and the world-drawn preset, each COUNT instances at SIZE
# px (4 frames × 4 cameras, segmentation on, deflate level 1; glad-town): instances/s, MB per
# instance and the time per stage, as JSON, then each file's stats line.
# Usage: scripts/bench-collect.sh [COUNT] [SIZE]   (default 1000 instances at 288 px)
set -euo pipefail
cd "$(dirname "$0")/.."
count=${1:-1000}
size=${2:-288}
cargo build --release -q -p collector
bin="$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')/release/glad-collect"
work=$(mktemp -d)
for preset in paper world; do
  echo "== $preset, $count instances at $size px"
  "$bin" --preset "$preset" --count "$count" --image-size "$size" --out "$work/$preset.h5" --json
  "$bin" stats "$work/$preset.h5" | head -1
done
rm -rf "$work"
