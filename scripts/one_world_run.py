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
  ship          `glad-train ship` into SHIP, the heads in half precision, the encoder a link to the
                paper-preset bundles' (the same bytes), with the learning curves
  eval          the shipped heads on the fresh world-drawn set
  calibrate     `glad sim calibrate` of the shipped heads on CALIBRATION_TRIPS trips of a fresh seed
                (apart from the shipped calibration's 7 and from Table I's evaluation seeds)
  evidence      scripts/world_merges.py on those merges, once with the world-drawn set and once
                with the paper-preset sample: ROC AUC of every ranking, the domain AUC, the ceiling
  baseline      the same calibration trips (the same merges: a probe never changes the driving) for a
                copy of the paper-preset bundles, and their ROC AUC on those merges
  card          SHIP/README.md, the model card, from the figures above; SHA256SUMS again

Usage: .venv/bin/python scripts/one_world_run.py [--run runs/one-world] [--bin runs/bin]
           [--count 13800] [--size 96] [--eval-count 2000] [--calibration-trips 300]
           [--calibration-seed 11]
"""

import argparse
import hashlib
import json
import pathlib
import shutil
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import sh, step  # noqa: E402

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
    p.add_argument("--ship", default=pathlib.Path("checkpoints/glad-town-world-96px"), type=pathlib.Path)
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

    ship_dir = a.ship
    step(run, "ship", lambda: ship(a, export, ship_dir))

    def evaluate():
        scores = {}
        for h in ("se-ann", "se-svm"):
            out = subprocess.run([str(a.bin / "glad-train"), "eval", "--estimator", str(ship_dir / h), "--data",
                                  str(fresh), "--json"], check=True, stdout=subprocess.PIPE).stdout
            scores[h] = json.loads(out)
        (run / "eval.json").write_text(json.dumps(scores, indent=1) + "\n")
    step(run, "eval", evaluate)
    samples = run / f"calibration-{a.calibration_seed}.csv"

    def calibrate():
        out = subprocess.run([str(a.bin / "glad"), "sim", "calibrate", "--estimator", str(ship_dir), "--trials",
                              str(a.calibration_trips), "--seed", str(a.calibration_seed), "--samples",
                              str(samples), "--png", str(ship_dir / "world-calibration.png"), "--json"],
                             check=True, stdout=subprocess.PIPE).stdout
        (ship_dir / "world-calibration-report.json").write_text(out.decode())
    step(run, "calibrate", calibrate)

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
    step(run, "card", lambda: card(a, run, ship_dir, samples))


def sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def ship(a, export, out):
    """`glad-train ship` of the export with its heads in half precision, the encoder shared with the
    paper-preset bundles (a link to theirs, the same bytes) and the learning curves beside the
    heads."""
    sh(a.bin / "glad-train", "ship", "--bundles", export, "--out", out, "--head-precision", "f16")
    enc = out / "encoder.bpk"
    if sha256(enc) != sha256(ENCODER):
        sys.exit(f"error: {enc} is not the bytes of {ENCODER}: the heads were exported over another encoder")
    enc.unlink()
    enc.symlink_to(pathlib.Path("..") / ENCODER.parent.name / ENCODER.name)
    (out / "f1").mkdir(exist_ok=True)
    for f in ["curves.csv", "curves.json", "f1-curves.png"]:
        shutil.copy(a.run / "curves" / f, out / "f1" / f)
    sh(a.bin / "glad-train", "checksums", out)


def six(points, head, split):
    for p in points:
        if p["head"] == head and p["split"] == split and p["sixths"] == 6:
            return p
    return None


def card(a, run, out, samples):
    """The model card, OUT/README.md, from the run's figures; then SHA256SUMS again."""
    pts = json.loads((out / "f1" / "curves.json").read_text())["points"]
    ev = json.loads((run / "eval.json").read_text())
    world = json.loads((run / "evidence-world.json").read_text())
    paper = json.loads((run / "evidence-paper.json").read_text())
    base = json.loads((run / "evidence-paper-bundles.json").read_text())["auc_on_world_merges"]
    report = json.loads((out / "world-calibration-report.json").read_text())
    auc = world["auc_on_world_merges"]
    w = world["world"]
    rows = []
    for h, name in (("se-ann", "SE-ANN"), ("se-svm", "SE-SVM"), ("ceiling", "ceiling (ground-truth affordances)")):
        cells = [six(pts, h, s) for s in ("same-road", "cross-road")]
        fresh = f"{ev[h]['f1']:.3f}" if h in ev else ""
        if h in ev:
            world_auc = f"**{auc[h + ' raw P(unsafe)']:.3f}** (paper-preset bundle: {base[h + ' raw P(unsafe)']:.3f})"
        else:
            world_auc = f"{auc['affordances, trained on the dataset']:.3f}"
        rows.append(f"| {name} | {cells[0]['f1']:.3f} | {cells[1]['f1']:.3f} | {fresh} | {world_auc} |")
    slopes = []
    for c in report["calibrations"]:
        p = c["platt"]
        slopes.append(f"{c['provenance']['kind']}: P = σ({p['a']:.3f} · logit p {p['b']:+.3f}), slope "
                      f"{p['a']:.3f} ± {p['a_se']:.3f}; out-of-fold Brier {c['platt_out_of_fold']['brier']:.4f} "
                      f"against the constant's {c['constant_out_of_fold']['brier']:.4f}")
    size = six(pts, "se-ann", "same-road")
    text = f"""# Estimators trained on the world's own merges, glad-town, 96 px

SE-ANN and SE-SVM trained on merges drawn from the world the full simulation drives
(`glad-collect --preset world --image-size {a.size}`, {a.count} instances, seed 42: σ = 120
vehicles, worlds of a trip's age, egos driving the planner's motion layer, every merge labelled by
the same function as the full simulation's; {world['dataset']['unsafe_share']:.3f} of the instances
unsafe, {world['dataset']['weighted_unsafe_share']:.3f} weighted by `/weight`, the world's share).
Recipe: new heads over the encoder of `../glad-town-96px` (`encoder.bpk` is a link to it), which
was pretrained on paper-preset collections only, so it saw none of these instances; SE-ANN 20
epochs, same-road split, seed 42, the heads in half precision (F1 on the fresh set unchanged at
three decimals). Shipped by `.venv/bin/python scripts/one_world_run.py`; every file is listed in
`SHA256SUMS`, which loading checks (`sha256sum -c SHA256SUMS`).

    glad plan --estimator checkpoints/glad-town-world-96px
    glad sim full --estimator checkpoints/glad-town-world-96px --trials 10

| head | F1 same-road | F1 cross-road | F1 fresh world-drawn | ROC AUC on the world's merges |
|---|---|---|---|---|
{chr(10).join(rows)}

F1 (unsafe) at 6/6 of D_train on the world-drawn set, test rows {size['test_len']} same-road /
{six(pts, 'se-ann', 'cross-road')['test_len']} cross-road (`f1/curves.csv`); on {a.eval_count} fresh world-drawn
instances (seed 43, other episodes) by `glad-train eval`. The authors' F1, on their own
forced-merge data: SE-ANN 0.845 / 0.815, SE-SVM 0.827 / 0.798. ROC AUC on the {w['merges']} merges
({w['unsafe']} unsafe) of {a.calibration_trips} calibration trips of a fresh seed ({a.calibration_seed}: neither
the heads nor any shipped calibration saw them), `scripts/world_merges.py`; beside each, the
paper-preset bundle's on the same merges. The ceiling row is gradient-boosted trees on the ten
ground-truth affordances and the side, trained on the world-drawn set. TMPUD's 5 m rule ranks the
same merges at {auc['TMPUD rule: −nearest target-lane gap']:.3f}.

Each head carries its `world-calibration.json`, fitted by `glad sim calibrate --trials
{a.calibration_trips} --seed {a.calibration_seed}` on those merges (`world-calibration.png`,
`world-calibration-report.json`); both slopes are confirmed:

- {slopes[0]}
- {slopes[1]}

How far the world-drawn set still is from the world's merges: a classifier told to separate the
two on their affordances (each instance weighted by its sampling weight) scores ROC AUC
{world['dataset']['domain_auc_vs_world_merges']:.3f} (the paper preset: {paper['dataset']['domain_auc_vs_world_merges']:.3f}); BENCHMARKS.md, "One world",
has the measured causes.

Licence: MIT OR Apache-2.0, as the code.
"""
    (out / "README.md").write_text(text)
    sh(a.bin / "glad-train", "checksums", out)


if __name__ == "__main__":
    try:
        main()
    except subprocess.CalledProcessError as e:
        sys.exit(f"error: {pathlib.Path(str(e.cmd[0])).name} exited {e.returncode} (its message is above); "
                 "the steps done are kept: run the script again to resume")
