#!/usr/bin/env bash
# The main job at its small default size, from a fresh machine: collect the quick IM dataset of the
# built-in town (240 labelled instances, 4 frames × 4 cameras at 96 px), print its statistics, and
# draw the map, one trial from above and one instance's montage under out/. The trainer and the
# planner will join this pipeline as their issues land.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release -p glad -p collector
mkdir -p out datasets
rm -f datasets/quick.h5
./target/release/glad-collect --preset quick --out datasets/quick.h5 --resume
./target/release/glad-collect inspect datasets/quick.h5 --index 0 --png out/instance-0.png
./target/release/glad map --png out/map.png
./target/release/glad trial --seed 10 --png out/trial.png
echo "dataset: datasets/quick.h5 · pictures: out/map.png out/trial.png out/instance-0.png"
