#!/usr/bin/env bash
# Collection throughput of the paper preset (288 × 288, 4 frames × 4 cameras) on this machine:
# instances/s, MB per instance and the time per stage, as JSON. Usage: scripts/bench-collect.sh [COUNT]
set -euo pipefail
cd "$(dirname "$0")/.."
count=${1:-1000}
cargo build --release -q -p collector
out=$(mktemp -d)/paper-bench.h5
./target/release/glad-collect --preset paper --count "$count" --out "$out" --json
./target/release/glad-collect stats "$out" | head -1
rm -rf "$(dirname "$out")"
