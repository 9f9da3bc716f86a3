#!/usr/bin/env bash
# Fingerprints of what the binaries produce for fixed seeds, to check that a refactor changes no
# byte: map summary and ASP facts, single trials, 300-trial batches (built-in town and Town05), the
# paper's plan, a 200-trial abstract simulation, the authors' protocol (2 × 20 trials), an oracle
# trip through traffic, an oracle full simulation (whole, and as two shards merged), the quick
# dataset (its SHA-256) and two pictures. Timings are stripped from the JSON.
#   scripts/fingerprint.sh BIN_DIR OUT_DIR      e.g. target/debug /tmp/before
# Compare two runs with `diff -r --exclude='*.h5' --exclude='*.png' /tmp/before /tmp/after`.
set -euo pipefail
cd "$(dirname "$0")/.."
B=$1
O=$2
mkdir -p "$O"
py=.venv/bin/python
[ -x "$py" ] || py=python3
strip() {
  "$py" -c "
import json, sys
def drop(x):
    if isinstance(x, dict):
        return {k: drop(v) for k, v in x.items() if k not in ('seconds', 'trials_per_s', 'renderer')}
    if isinstance(x, list):
        return [drop(v) for v in x]
    return x
print(json.dumps(drop(json.load(sys.stdin)), indent=1, sort_keys=True))"
}
"$B/glad" map --json | strip > "$O/map.json"
"$B/glad" map --facts | sha256sum | cut -d' ' -f1 > "$O/facts.sha"
"$B/glad" trial --seed 10 --json | strip > "$O/trial10.json"
"$B/glad" trial --seed 77 --behavior left --json | strip > "$O/trial77.json"
"$B/glad" trials --count 300 --json | strip > "$O/trials.json"
"$B/glad" trials --count 300 | sed 's/, [0-9.]* trials\/s//' > "$O/trials.txt"
"$B/glad" trials --map maps/Town05.xodr --count 100 --json | strip > "$O/trials-town05.json"
"$B/glad" plan --json | strip > "$O/plan.json"
"$B/glad" plan | sed 's/ in [0-9.]* s$//' > "$O/plan.txt"
"$B/glad" sim abstract --trials 200 --json | strip > "$O/abstract.json"
"$B/glad" plan --estimator oracle --vehicles 60 --json 2>/dev/null | strip > "$O/trip-oracle.json"
"$B/glad" sim abstract authors --batches 2 --epochs 20 --json | strip > "$O/authors.json"
"$B/glad" sim abstract authors --batches 2 --epochs 20 | sed 's/ [0-9.]* s$//' > "$O/authors.txt"
full=(sim full --estimator oracle --trials 2 --vehicles 30 --max-seconds 200)
"$B/glad" "${full[@]}" --json 2>/dev/null | strip > "$O/full.json"
"$B/glad" "${full[@]}" 2>/dev/null | sed 's/, [0-9.]* s$//' > "$O/full.txt"
for i in 0 1; do
  "$B/glad" "${full[@]}" --shard "$i/2" --shard-out "$O/shard$i.json" > /dev/null 2>&1
done
"$B/glad" sim merge-full "$O/shard0.json" "$O/shard1.json" --json | strip > "$O/merged.json"
rm "$O/shard0.json" "$O/shard1.json"
rm -f "$O/quick.h5"
"$B/glad-collect" --preset quick --out "$O/quick.h5" --threads 2 --quiet > /dev/null
sha256sum "$O/quick.h5" | cut -d' ' -f1 > "$O/quick.sha"
rm -f "$O/quick.h5.lock"
"$B/glad" map --png "$O/map.png" > /dev/null 2>&1
"$B/glad" trial --seed 10 --png "$O/trial.png" > /dev/null 2>&1
sha256sum "$O/map.png" "$O/trial.png" | cut -d' ' -f1 > "$O/png.sha"
echo "fingerprints in $O"
