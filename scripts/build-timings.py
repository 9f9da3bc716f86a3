"""The units that dominate a build, from cargo's own timing report (`cargo build --timings`):
the total unit-seconds, the wall time, and the N longest units with their start times.

Usage: python3 scripts/build-timings.py TARGET_DIR/cargo-timings/cargo-timing-*.html [N]
The cold build BENCHMARKS.md reports:
  CARGO_TARGET_DIR=/tmp/cold cargo build -p glad -p collector -p trainer --timings
  python3 scripts/build-timings.py /tmp/cold/cargo-timings/cargo-timing-*.html
"""

import json
import re
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    path, n = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 12
    try:
        html = open(path, encoding="utf-8").read()
    except OSError as e:
        sys.exit(f"{path}: cannot read: {e}")
    m = re.search(r"const UNIT_DATA = (\[.*?\]);\n", html, re.S)
    if not m:
        sys.exit(f"{path}: no UNIT_DATA (not a cargo --timings report?)")
    units = json.loads(m.group(1))
    total = sum(u["duration"] for u in units)
    wall = max(u["start"] + u["duration"] for u in units)
    print(f"{len(units)} units, {total:.0f} unit-seconds, {wall:.0f} s wall "
          f"(on average {total / wall:.2f} units at once)")
    print("| unit | s | share of unit-seconds | started at s |")
    print("|---|---|---|---|")
    for u in sorted(units, key=lambda u: -u["duration"])[:n]:
        what = u["name"] + (" (build script run)" if u.get("mode") == "run-custom-build" else "")
        print(f"| {what} {u['version']} | {u['duration']:.0f} | {u['duration'] / total:.1%} | {u['start']:.0f} |")


if __name__ == "__main__":
    main()
