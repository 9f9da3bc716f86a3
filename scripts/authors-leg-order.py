#!/usr/bin/env python3
"""Write a leg order file for `glad sim abstract authors --leg-order FILE` from your own
clone of the GLAD authors' repository (github.com/yding25/Test).

Their results depend on the order in which their stored leg library lists the plans of each
(source, destination) pair (the selector keeps the first of equal plans and falls back to the
first when all are capped). glad does not ship that order, which is their program's output; this
script reads it from `interaction/setting/library_taskplan.npy` of a clone and writes one plan a
line, `src dst: lane lane ...`, in their order (each plan once: pairs with the school appear twice
in their library, in the same order). glad checks that the file lists, per pair, exactly the plans
it enumerates itself.

Usage: scripts/authors-leg-order.py PATH/TO/Test [OUT]   (OUT defaults to standard output)
Needs numpy.
"""

import os
import sys


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    try:
        import numpy as np
    except ImportError:
        sys.exit("authors-leg-order.py needs numpy (pip install numpy)")
    repo = sys.argv[1]
    lib_path = os.path.join(repo, "interaction", "setting", "library_taskplan.npy")
    if not os.path.exists(lib_path):
        sys.exit(f"{lib_path} not found: give the path of a clone of github.com/yding25/Test")
    lib = np.load(lib_path, allow_pickle=True)
    order = {}
    pairs = []
    for item in lib:
        pair = (int(item[0]), int(item[1]))
        lanes = tuple(int(x) for x in item[2])
        if pair not in order:
            order[pair] = []
            pairs.append(pair)
        if lanes not in order[pair]:
            order[pair].append(lanes)
    lines = [
        "# Leg order of the GLAD authors' stored library_taskplan.npy, written by",
        "# scripts/authors-leg-order.py from " + os.path.abspath(repo),
        "# (their repository carries no licence file: keep this file to yourself).",
    ]
    for pair in pairs:
        for lanes in order[pair]:
            lines.append(f"{pair[0]} {pair[1]}: " + " ".join(map(str, lanes)))
    text = "\n".join(lines) + "\n"
    if len(sys.argv) == 3:
        with open(sys.argv[2], "w") as f:
            f.write(text)
        n = sum(len(v) for v in order.values())
        print(f"wrote {n} plans of {len(pairs)} pairs to {sys.argv[2]}", file=sys.stderr)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
