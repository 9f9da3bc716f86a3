"""The one-world run: estimators trained on merges drawn from the world the full simulation drives,
and scored where they are used, on the merges of a fresh calibration seed.

Steps, each run once per machine (RUN/steps/NAME.done; every command resumes after a kill):
  collect       the world-drawn dataset (`glad-collect --preset world`, COUNT instances at SIZE px,
                seed 42): the training set
  collect-eval  a fresh world-drawn set (seed 43, EVAL_COUNT): F1 on data no model saw
  collect-paper a paper-preset sample (seed 42, EVAL_COUNT) for the domain comparison
  features      the features of the training set through the shipped encoder (the recipe
                "new heads over the shipped encoder": the encoder was pretrained on paper-preset
                data only, so it saw none of these instances)
  export        SE-ANN and SE-SVM on 6/6 of D_train (same-road split, seed 42)
  curves        the learning curves of both heads and the ceiling on both splits
  ship          `glad-train ship` into SHIP (RUN/new-heads), the heads in half precision, with the
                learning curves
  eval          the shipped heads on the fresh world-drawn set
  calibrate     `glad sim calibrate` of the shipped heads on CALIBRATION_TRIPS trips of a fresh seed
                (apart from the shipped calibration's 7 and from Table I's evaluation seeds)
  evidence      scripts/world_merges.py on those merges, once with the world-drawn set and once
                with the paper-preset sample: ROC AUC of every ranking, the domain AUC, the ceiling
  baseline      the same calibration trips (the same merges: a probe never changes the driving) for a
                copy of the paper-preset bundles, and their ROC AUC on those merges
  record        the run's fresh-set scores, calibration merges and evidence copied into benches/
                (committed: fresh-eval-new-heads.json, world-calibration-SEED-new-heads-bundles.csv,
                one-world-evidence.json), where the recipe comparison and the shipped card read them

This recipe, new heads over the shipped encoder, is the baseline of the recipe comparison; what
ships in checkpoints/glad-town-world-96px is the fine-tune recipe (scripts/one_world_recipe.py,
which reads this run's training and fresh sets).

Usage: .venv/bin/python scripts/one_world_run.py [--run runs/one-world] [--bin runs/bin]
           [--count 13800] [--size 96] [--eval-count 2000] [--calibration-trips 300]
           [--calibration-seed 11]
"""

import argparse
import json
import pathlib
import shutil
import subprocess
import sys
import tempfile
import tomllib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import authors_f1, calibrate, eval_heads, sh, step  # noqa: E402

PAPER_BUNDLES = pathlib.Path("checkpoints/glad-town-96px")
ENCODER = PAPER_BUNDLES / "encoder.bpk"


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--run", default=pathlib.Path("runs/one-world"), type=pathlib.Path)
    p.add_argument("--bin", default=pathlib.Path("runs/bin"), type=pathlib.Path)
    p.add_argument("--python", default=pathlib.Path(".venv/bin/python"), type=pathlib.Path)
    p.add_argument("--count", default=13_800, type=int)
    p.add_argument("--size", default=96, type=int)
    p.add_argument("--eval-count", default=2_000, type=int)
    p.add_argument("--head-epochs", default=20, type=int)
    p.add_argument("--calibration-trips", default=300, type=int)
    p.add_argument("--calibration-seed", default=11, type=int)
    p.add_argument("--ship", default=None, type=pathlib.Path, help="default: RUN/new-heads")
    return p.parse_args()


def collect(a, preset, count, seed, out):
    sh(a.bin / "glad-collect", "--preset", preset, "--count", count, "--image-size", a.size,
       "--seed", seed, "--out", out, "--resume", "--quiet")


def main():
    a = parse()
    for tool in ("glad", "glad-collect", "glad-train"):
        if not (a.bin / tool).is_file():
            sys.exit(f"error: {a.bin / tool}: no such binary (build them with `cargo build --release "
                     f"--workspace --bins` and copy them to {a.bin})")
    if not a.python.is_file():
        sys.exit(f"error: {a.python}: no such Python (run scripts/setup.sh)")
    run = a.run
    run.mkdir(parents=True, exist_ok=True)
    train, fresh, paper = run / f"world-{a.size}.h5", run / f"world-eval-{a.size}.h5", run / f"paper-{a.size}.h5"
    step(run, "collect", lambda: collect(a, "world", a.count, 42, train))
    step(run, "collect-eval", lambda: collect(a, "world", a.eval_count, 43, fresh))
    step(run, "collect-paper", lambda: collect(a, "paper", a.eval_count, 42, paper))
    feats = run / "features-world.h5"
    step(run, "features", lambda: sh(
        a.bin / "glad-train", "features", "--data", train, "--encoder", ENCODER, "--out", feats, "--resume"))
    export = run / "export"
    step(run, "export", lambda: sh(
        a.bin / "glad-train", "export", "--features", feats, "--encoder", ENCODER, "--out", export,
        "--epochs", a.head_epochs))
    step(run, "curves", lambda: sh(
        a.bin / "glad-train", "curves", "--features", feats, "--data", train, "--out", run / "curves",
        "--epochs", a.head_epochs))

    ship_dir = a.ship or run / "new-heads"
    step(run, "ship", lambda: ship(a, export, ship_dir))

    step(run, "eval", lambda: eval_heads(a.bin, ship_dir, fresh, run / "eval.json"))
    samples = run / f"calibration-{a.calibration_seed}.csv"
    step(run, "calibrate", lambda: calibrate(
        a.bin, ship_dir, a.calibration_trips, a.calibration_seed, samples,
        ship_dir / "world-calibration.png", ship_dir / "world-calibration-report.json"))

    def evidence():
        for name, data in (("world", train), ("paper", paper)):
            sh(a.python, "scripts/world_merges.py", "--samples", samples, "--dataset", data,
               "--json", run / f"evidence-{name}.json", "--png", run / f"world-merges-{name}.png")
    step(run, "evidence", evidence)
    baseline = run / f"calibration-{a.calibration_seed}-paper-bundles.csv"

    def calibrate_baseline():
        copy = run / "paper-bundles"
        if copy.exists():
            shutil.rmtree(copy)
        shutil.copytree(PAPER_BUNDLES, copy)
        sh(a.bin / "glad", "sim", "calibrate", "--estimator", copy, "--trials", a.calibration_trips,
           "--seed", a.calibration_seed, "--samples", baseline)
        sh(a.python, "scripts/world_merges.py", "--samples", baseline, "--dataset", paper,
           "--json", run / "evidence-paper-bundles.json")
    step(run, "baseline", calibrate_baseline)
    step(run, "record", lambda: record(a, run, samples))


def ship(a, export, out):
    """`glad-train ship` of the export with its heads in half precision and the learning curves
    beside the heads."""
    sh(a.bin / "glad-train", "ship", "--bundles", export, "--out", out, "--head-precision", "f16")
    (out / "f1").mkdir(exist_ok=True)
    for f in ["curves.csv", "curves.json", "f1-curves.png"]:
        shutil.copy(a.run / "curves" / f, out / "f1" / f)
    sh(a.bin / "glad-train", "checksums", out)


def six(points, head, split):
    for p in points:
        if p["head"] == head and p["split"] == split and p["sixths"] == 6:
            return p
    return None


def record(a, run, samples):
    """The run's own figures into benches/, where they are committed: its fresh-set scores, its
    calibration merges (and the paper-preset bundles' on the same trips) and
    scripts/world_merges.py's evidence."""
    benches = pathlib.Path("benches")
    ev = json.loads((run / "eval.json").read_text())
    data = ev["se-ann"]["data"]
    (benches / "fresh-eval-new-heads.json").write_text(json.dumps({
        "commands": [f"glad-collect --preset world --count {a.eval_count} --image-size {a.size} "
                     f"--seed 43 --out {data}"]
                    + [f"glad-train eval --estimator {run / 'new-heads' / h} --data {data} --json"
                       for h in ("se-ann", "se-svm")],
        "precision": "f16 heads", **ev}, indent=1) + "\n")
    (benches / "one-world-evidence.json").write_text(json.dumps(
        {k: json.loads((run / f"evidence-{n}.json").read_text())
         for k, n in (("world", "world"), ("paper", "paper"), ("paper_bundles", "paper-bundles"))},
        indent=1) + "\n")
    shutil.copy(samples, benches / f"world-calibration-{a.calibration_seed}-new-heads-bundles.csv")


def point_of(points, head, split, sixths):
    for p in points:
        if p["head"] == head and p["split"] == split and p["sixths"] == sixths:
            return p
    return None


def town05_paragraph(a, out, t5_world, t5_paper):
    """Town05, which no head saw: the ROC AUC of both bundle sets and TMPUD's rule on the merges
    of Town05 calibration trips (committed in benches/), and the world-trained heads' fit there,
    redone from those merges (`glad sim calibrate --refit` on a scratch copy of the bundles)."""
    from ship_estimators import merges_line, slope
    if not (t5_world.exists() and t5_paper.exists()):
        return ""
    n, u, auc = merges_line(t5_world)
    _, _, base = merges_line(t5_paper)
    run_line = t5_world.read_text().splitlines()[0]
    fields = dict(kv.split("=", 1) for kv in run_line.lstrip("# ").split())
    with tempfile.TemporaryDirectory() as tmp:
        copy = pathlib.Path(tmp) / out.name
        shutil.copytree(out, copy, symlinks=False)
        fit = json.loads(subprocess.run(
            [str(a.bin / "glad"), "sim", "calibrate", "--map", "maps/Town05.xodr", "--estimator", str(copy),
             "--trials", fields["trials"], "--seed", fields["seed"], "--samples", str(t5_world), "--refit",
             "--json"], check=True, stdout=subprocess.PIPE).stdout)
    kinds = {c["provenance"]["kind"]: c for c in fit["calibrations"]}
    return f"""
On CARLA's Town05, which neither head saw, they rank the {n} merges of {fields['trials']} Town05 calibration
trips (seed {fields['seed']}, {u} unsafe) at ROC AUC {auc['se-ann']:.3f} (SE-ANN) and {auc['se-svm']:.3f} (SE-SVM); the
paper-preset bundles {base['se-ann']:.3f} / {base['se-svm']:.3f}, TMPUD's rule {auc['tmpud']:.3f}
(`{t5_world}`, `{t5_paper}`). Calibrated on
those merges (`glad sim calibrate --map maps/Town05.xodr --samples {t5_world} --refit`):

- se-ann: {slope(kinds['se-ann'])}
- se-svm: {slope(kinds['se-svm'])}
"""


if __name__ == "__main__":
    try:
        main()
    except subprocess.CalledProcessError as e:
        sys.exit(f"error: {pathlib.Path(str(e.cmd[0])).name} exited {e.returncode} (its message is above); "
                 "the steps done are kept: run the script again to resume")
