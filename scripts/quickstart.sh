#!/usr/bin/env bash
# The main job at its small default size: the built-in town, 500 labelled merge trials, and pictures
# of the map and of one trial under out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release
mkdir -p out
./target/release/glad map --png out/map.png
./target/release/glad trials --count 500 --seed 42
./target/release/glad trial --seed 10 --png out/trial.png
echo "pictures: out/map.png out/trial.png"
