#!/usr/bin/env bash
# Table I on one map, every variant BENCHMARKS.md "Full simulation (Table I)" reports: the
# oracle first, then the world-trained bundles, the paper-preset bundles (whose world calibration
# confirms no slope: the constant price) and the world-trained bundles under the earlier pricing of
# unseen merges (`--unseen share`). Each variant is one JSON in OUT; one that exists is skipped, so
# an interrupted run resumes where it stopped.
#
# Usage: scripts/table1.sh MAP WORLD_BUNDLES PAPER_BUNDLES OUT [TRIALS] [SEED]
#   MAP: an OpenDRIVE file, or `builtin` for glad-town. The bundles must carry a world calibration
#   of MAP (`glad sim calibrate --map MAP`) on another seed than SEED.
#   GLAD=path/to/glad picks the binary (default: cargo's target directory's release/glad).
set -euo pipefail
[ $# -ge 4 ] || { sed -n 2,12p "$0" >&2; exit 2; }
map=$1 world=$2 paper=$3 out=$4 trials=${5:-100} seed=${6:-42}
if [ -z "${GLAD:-}" ]; then . scripts/cargo-target.sh; GLAD=$GLAD_TARGET/release/glad; fi
glad=$GLAD
[ -x "$glad" ] || { echo "error: $glad: no such binary (cargo build --release --workspace --bins)" >&2; exit 1; }
mkdir -p "$out"
map_args=()
[ "$map" = builtin ] || map_args=(--map "$map")

variant() {
  local name=$1; shift
  local file="$out/$name.json"
  if [ -s "$file" ]; then echo "$file: done"; return; fi
  echo "$file: running $*" >&2
  "$glad" sim full "${map_args[@]}" --trials "$trials" --seed "$seed" --json "$@" > "$file.part" 2> "$out/$name.err" \
    || { echo "error: $name failed, see $out/$name.err" >&2; exit 1; }
  mv "$file.part" "$file"
}

variant oracle --estimator oracle --methods glad,tpad,mini
variant world --estimator "$world"
variant paper --estimator "$paper" --methods glad,glad-svm,mini
variant world-share --estimator "$world" --unseen share --methods glad,glad-svm,mini
