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
  eval          the exported heads on the fresh world-drawn set
  calibrate     `glad sim calibrate` of the exported heads on CALIBRATION_TRIPS trips of a fresh seed
                (apart from the shipped calibration's 7 and from Table I's evaluation seeds)
  evidence      scripts/world_merges.py on those merges, once with the world-drawn set and once
                with the paper-preset sample: ROC AUC of every ranking, the domain AUC, the ceiling

Usage: .venv/bin/python scripts/one_world_run.py [--run runs/one-world] [--bin runs/bin]
           [--count 13800] [--size 96] [--eval-count 2000] [--calibration-trips 300]
           [--calibration-seed 11]
"""

import argparse
import json
import pathlib
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import sh, step  # noqa: E402

ENCODER = pathlib.Path("checkpoints/glad-town-96px/encoder.bpk")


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
    return p.parse_args()


def collect(a, preset, count, seed, out):
    sh(a.bin / "glad-collect", "--preset", preset, "--count", count, "--image-size", a.size,
       "--seed", seed, "--out", out, "--resume", "--quiet")


def main():
    a = parse()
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

    def evaluate():
        scores = {}
        for h in ("se-ann", "se-svm"):
            out = subprocess.run([str(a.bin / "glad-train"), "eval", "--estimator", str(export / h), "--data",
                                  str(fresh), "--json"], check=True, stdout=subprocess.PIPE).stdout
            scores[h] = json.loads(out)
        (run / "eval.json").write_text(json.dumps(scores, indent=1) + "\n")
    step(run, "eval", evaluate)
    samples = run / f"calibration-{a.calibration_seed}.csv"

    def calibrate():
        out = subprocess.run([str(a.bin / "glad"), "sim", "calibrate", "--estimator", str(export), "--trials",
                              str(a.calibration_trips), "--seed", str(a.calibration_seed), "--samples",
                              str(samples), "--png", str(run / "world-calibration.png"), "--json"],
                             check=True, stdout=subprocess.PIPE).stdout
        (run / "world-calibration-report.json").write_text(out.decode())
    step(run, "calibrate", calibrate)

    def evidence():
        for name, data in (("world", train), ("paper", paper)):
            sh(a.python, "scripts/world_merges.py", "--samples", samples, "--dataset", data,
               "--json", run / f"evidence-{name}.json", "--png", run / f"world-merges-{name}.png")
    step(run, "evidence", evidence)


if __name__ == "__main__":
    main()
