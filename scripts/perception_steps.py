"""What the perception scripts share (scripts/perception_sweep.py, scripts/perception_run.py):
their table (a settings line, then tab-separated rows, replaced whole on every write), steps run
once per machine and recorded in RUN/steps/, commands echoed and checked, the trainer's backend,
the 6/6 point of a curves run, and where cargo puts the binaries.

Shell drivers (scripts/perception.sh) run their steps through the same `step`:
  python3 scripts/perception_steps.py step RUN NAME COMMAND [ARGS…]
runs COMMAND once per machine, as `step(RUN, NAME, …)` does, and exits with its status."""

import csv
import json
import os
import pathlib
import subprocess
import sys
import time


def read_table(path, settings, columns):
    """The rows of the table at `path`: none when it is not there; exits when it was written with
    other settings or other columns."""
    if not path.exists():
        return []
    lines = path.read_text().splitlines()
    if not lines or lines[0] != settings:
        sys.exit(f"error: {path}: written with other settings ({lines[0] if lines else 'empty'});"
                 f" this run has {settings}: pass another --table")
    rows = list(csv.DictReader(lines[1:], delimiter="\t"))
    if rows and list(rows[0].keys()) != columns:
        sys.exit(f"error: {path}: unexpected columns {list(rows[0].keys())}")
    return rows


def write_table(path, settings, columns, rows):
    """Writes the table whole: a temporary file renamed into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as f:
        f.write(settings + "\n")
        w = csv.DictWriter(f, columns, delimiter="\t", lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    tmp.replace(path)


def step(run, name, fn):
    """Runs fn once on this machine, recording its wall seconds in RUN/steps/NAME.done."""
    done = run / "steps" / f"{name}.done"
    if done.exists():
        print(f"== {name}: done ({done.read_text().strip()} s), skipped", flush=True)
        return float(done.read_text())
    print(f"== {name}", flush=True)
    t0 = time.monotonic()
    fn()
    dt = time.monotonic() - t0
    done.parent.mkdir(parents=True, exist_ok=True)
    done.write_text(f"{dt:.1f}\n")
    print(f"== {name}: {dt:.1f} s", flush=True)
    return dt


def sh(*cmd):
    """Runs a command, echoed; a failure stops the script."""
    print("   " + " ".join(map(str, cmd)), flush=True)
    subprocess.run([str(c) for c in cmd], check=True)


def eval_heads(bin_dir, bundles, data, out_json):
    """`glad-train eval --json` of the heads BUNDLES/se-ann and BUNDLES/se-svm on DATA, both
    results written to OUT_JSON as {head: result}."""
    scores = {}
    for h in ("se-ann", "se-svm"):
        res = subprocess.run([str(bin_dir / "glad-train"), "eval", "--estimator", str(bundles / h),
                              "--data", str(data), "--json"], check=True, stdout=subprocess.PIPE).stdout
        scores[h] = json.loads(res)
    out_json.write_text(json.dumps(scores, indent=1) + "\n")


def calibrate(bin_dir, bundles, trips, seed, samples, png, report):
    """`glad sim calibrate` of BUNDLES on TRIPS trips of SEED: the merges to SAMPLES, the
    reliability to PNG, the JSON report to REPORT."""
    res = subprocess.run([str(bin_dir / "glad"), "sim", "calibrate", "--estimator", str(bundles),
                          "--trials", str(trips), "--seed", str(seed), "--samples", str(samples),
                          "--png", str(png), "--json"], check=True, stdout=subprocess.PIPE).stdout
    report.write_text(res.decode())


def read_samples(path):
    """The first line and the rows of a `glad sim calibrate --samples` file; exits naming the file
    when it cannot be read or is not one."""
    try:
        with open(path) as f:
            first = f.readline()
            if not first.startswith("# map="):
                raise SystemExit(f"{path}: not a --samples file of glad sim calibrate (line 1: {first!r})")
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError) as e:
        raise SystemExit(f"{path}: cannot read: {e}")
    return first, rows


def cargo_bin(profile="debug"):
    """The directory cargo builds `profile`'s binaries into: `cargo metadata`'s target directory
    (which honours CARGO_TARGET_DIR and cargo's config), not an assumed ./target."""
    out = subprocess.run(["cargo", "metadata", "--format-version", "1", "--no-deps"],
                         capture_output=True, text=True, check=True).stdout
    return pathlib.Path(json.loads(out)["target_directory"]) / profile


def authors_f1(bin_dir):
    """The authors' F1 at 6/6 of D_train, {head: (same-road, cross-road)}, as `glad paper --json`
    gives them from glad::paper (the one place the paper's numbers are written)."""
    out = subprocess.run([str(bin_dir / "glad"), "paper", "--json"], capture_output=True,
                         text=True, check=True).stdout
    f1 = json.loads(out)["f1"]
    return {h: (f1[h]["same-road"], f1[h]["cross-road"]) for h in ("se-ann", "se-svm")}


def backend(bin_dir):
    """The trainer's backend, from its version line (`glad-train 0.1.0 (burn tch)`)."""
    out = subprocess.run([str(bin_dir / "glad-train"), "--version"], capture_output=True,
                         text=True, check=True).stdout
    if "(burn " in out:
        return out.rsplit("(burn ", 1)[-1].rstrip(")\n ")
    # A trainer from before the version line named its backend: GLAD_DEVICE chose it then.
    return os.environ.get("GLAD_DEVICE", "flex")


def point(points, head, split, sixths=6):
    """The point of `head` on `split` at `sixths`/6 of D_train in a curves run's points, or None."""
    for p in points:
        if p["head"] == head and p["split"] == split and p["sixths"] == sixths:
            return p
    return None


if __name__ == "__main__":
    if len(sys.argv) < 5 or sys.argv[1] != "step":
        sys.exit("usage: perception_steps.py step RUN NAME COMMAND [ARGS…]")
    try:
        step(pathlib.Path(sys.argv[2]), sys.argv[3], lambda: sh(*sys.argv[4:]))
    except subprocess.CalledProcessError as e:
        sys.exit(e.returncode)
