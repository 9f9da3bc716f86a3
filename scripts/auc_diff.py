"""Two bundle sets' ROC AUC on the same world merges, paired: the difference per head with a
95 % bootstrap interval (merges resampled together, 2,000 draws), from two `glad sim calibrate
--samples` files of the same run (same map, vehicles, seed and trips: the same merges, each set's
P(unsafe)).

Usage: .venv/bin/python scripts/auc_diff.py NEW.csv BASE.csv [--draws 2000] [--seed 42]
"""

import argparse

import numpy as np
from sklearn.metrics import roc_auc_score

from perception_steps import read_samples


def read(path):
    first, rows = read_samples(path)
    by = {}
    for n, r in enumerate(rows, start=3):
        try:
            key = (r["trip"], r["from"], r["to"])
            p, unsafe = float(r["p_unsafe"]), int(r["unsafe"])
            by.setdefault(r["estimator"], []).append((key, p, unsafe))
        except (KeyError, TypeError, ValueError) as e:
            raise SystemExit(f"{path}: line {n}: a missing or malformed field ({e}): a truncated or damaged file?")
    if not by:
        raise SystemExit(f"{path}: no merges")
    return first.split(" se-ann=")[0], by


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("new")
    p.add_argument("base")
    p.add_argument("--draws", type=int, default=2000)
    p.add_argument("--seed", type=int, default=42)
    a = p.parse_args()
    run_new, new = read(a.new)
    run_base, base = read(a.base)
    if run_new != run_base:
        raise SystemExit(f"{a.new} and {a.base} are not the same run ({run_new!r} vs {run_base!r})")
    rng = np.random.default_rng(a.seed)
    lines = ["| head | AUC new | AUC base | difference [95 % interval] |", "|---|---|---|---|"]
    for head in sorted(set(new) & set(base)):
        if [k for k, _, _ in new[head]] != [k for k, _, _ in base[head]]:
            raise SystemExit(f"{a.new} and {a.base}: the merges of {head} differ (not the same trips, or a truncated file)")
        y = np.array([u for _, _, u in new[head]])
        pn = np.array([q for _, q, _ in new[head]])
        pb = np.array([q for _, q, _ in base[head]])
        diffs = []
        for _ in range(a.draws):
            i = rng.integers(0, len(y), len(y))
            if 0 < y[i].sum() < len(i):
                diffs.append(roc_auc_score(y[i], pn[i]) - roc_auc_score(y[i], pb[i]))
        lo, hi = np.percentile(diffs, [2.5, 97.5])
        an, ab = roc_auc_score(y, pn), roc_auc_score(y, pb)
        lines.append(f"| {head} | {an:.3f} | {ab:.3f} | {an - ab:+.3f} [{lo:+.3f}, {hi:+.3f}] |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
