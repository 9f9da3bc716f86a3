#!/usr/bin/env python3
"""Table I from the JSON files of `scripts/table1.sh` (one per variant), as Markdown rows:
utility (mean ± std), cost, pref, safe, unsafe events a trip, merges, replans, and GLAD − each
method paired over the same trips with its 95 % interval.

Usage: scripts/table1_summary.py DIR [DIR ...]   (each DIR holds oracle.json, world.json, ...)
"""
import json
import pathlib
import signal
import sys

VARIANTS = [
    ("oracle", "the oracle"),
    ("world", "world-trained bundles"),
    ("paper", "paper-preset bundles"),
    ("world-share", "world-trained bundles, unseen merges at the share"),
]


def fmt(x, digits=1):
    return f"{x:,.{digits}f}".replace("-", "−")


def main(dirs):
    for d in map(pathlib.Path, dirs):
        print(f"### {d.name}\n")
        print("| variant | method | utility (mean ± std) | cost | pref | safe | events | merges | replans | GLAD − method [95 %] |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for name, label in VARIANTS:
            f = d / f"{name}.json"
            if not f.exists():
                continue
            try:
                run = json.loads(f.read_text())
                rows = run["results"]
            except (json.JSONDecodeError, KeyError, TypeError) as e:
                sys.exit(f"error: {f}: not a `glad sim full --json` output ({e})")
            for r in rows:
                diff = r.get("glad_minus_this")
                paired = "" if diff is None else (
                    f"{fmt(diff['mean'])} [{fmt(diff['ci95_low'])}, {fmt(diff['ci95_high'])}]")
                print(f"| {label} | {r['method']} | {fmt(r['utility_mean'])} ± {fmt(r['utility_std'], 0)} | "
                      f"{fmt(r['cost'])} | {fmt(r['pref'], 0)} | {fmt(r['safe'], 0)} | "
                      f"{r['safety_events_mean']:.2f} | {r['merges_mean']:.2f} | {r['replans_mean']:.2f} | {paired} |")
        print()


if __name__ == "__main__":
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `| head` ends the output quietly
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
