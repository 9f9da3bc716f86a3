"""The one-world run's recipe comparison: the world-drawn training set of `one_world_run.py`
(RUN/world-SIZE.h5, its fresh set RUN/world-eval-SIZE.h5 and its calibration seed) through an
encoder of another recipe than "new heads over the shipped encoder", scored the same way.

Recipes:
  fine-tune  the shipped encoder (pretrained on paper-preset collections) pretrained further on a
             world-drawn collection of its own (seed 1042), the training set's instances and its
             cross-road test roads held out (`glad-train pretrain --init-encoder --held-out`): the
             leak check counts what the shipped encoder saw as seen
  fresh      a fresh pretraining (random weights) on that same collection

Steps, each run once (OUT/steps/NAME.done; every command resumes after a kill):
  collect-pretrain  `glad-collect --preset world --seed 1042` (PRETRAIN_COUNT instances)
  pretrain          EPOCHS epochs of the shipped objective (segmentation + affordances with the
                    merge direction) at LR
  features          the training set and the fresh set through the new encoder
  export, curves    as in one_world_run.py (SE-ANN 20 epochs, same-road split, seed 42)
  eval              F1 of the exported heads on the fresh world-drawn set
  calibrate         `glad sim calibrate` of the exported heads on the calibration seed's trips (the
                    same merges as the shipped bundles' calibration: a probe never changes driving)
  evidence          scripts/world_merges.py on those merges: ROC AUC of each head beside TMPUD's
                    rule and the affordance ceiling; OUT/summary.json gathers the figures

Usage: .venv/bin/python scripts/one_world_recipe.py --recipe fine-tune [--run runs/one-world]
           [--out runs/one-world-ft] [--bin runs/bin] [--epochs 2] [--lr 3e-4]
"""

import argparse
import json
import pathlib
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import calibrate, eval_heads, sh, step  # noqa: E402

SHIPPED_ENCODER = pathlib.Path("checkpoints/glad-town-96px/encoder.bpk")
PRETRAIN_SEED = 1042


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--recipe", required=True, choices=["fine-tune", "fresh"])
    p.add_argument("--run", default=pathlib.Path("runs/one-world"), type=pathlib.Path,
                   help="the one-world run whose training set, fresh set and calibration seed are used")
    p.add_argument("--out", default=None, type=pathlib.Path, help="default: runs/one-world-<recipe>")
    p.add_argument("--bin", default=pathlib.Path("runs/bin"), type=pathlib.Path)
    p.add_argument("--python", default=pathlib.Path(".venv/bin/python"), type=pathlib.Path)
    p.add_argument("--size", default=96, type=int)
    p.add_argument("--pretrain-count", default=10_000, type=int)
    p.add_argument("--epochs", default=2, type=int)
    p.add_argument("--lr", default=3e-4, type=float)
    p.add_argument("--head-epochs", default=20, type=int)
    p.add_argument("--calibration-trips", default=300, type=int)
    p.add_argument("--calibration-seed", default=11, type=int)
    return p.parse_args()


def main():
    a = parse()
    out = a.out or pathlib.Path(f"runs/one-world-{a.recipe}")
    for tool in ("glad", "glad-collect", "glad-train"):
        if not (a.bin / tool).is_file():
            sys.exit(f"error: {a.bin / tool}: no such binary (build them with `cargo build --release "
                     f"--workspace --bins` and copy them to {a.bin})")
    train, fresh = a.run / f"world-{a.size}.h5", a.run / f"world-eval-{a.size}.h5"
    for f in (train, fresh):
        if not f.is_file():
            sys.exit(f"error: {f}: no such dataset (run scripts/one_world_run.py first)")
    out.mkdir(parents=True, exist_ok=True)
    train_bin = a.bin / "glad-train"
    pre = out / f"world-pretrain-{a.size}.h5"
    step(out, "collect-pretrain", lambda: sh(
        a.bin / "glad-collect", "--preset", "world", "--count", a.pretrain_count, "--image-size", a.size,
        "--seed", PRETRAIN_SEED, "--out", pre, "--resume", "--quiet"))
    init = ["--init-encoder", SHIPPED_ENCODER] if a.recipe == "fine-tune" else []
    step(out, "pretrain", lambda: sh(
        train_bin, "pretrain", "--data", pre, "--held-out", train, "--out", out / "pretrain",
        "--epochs", a.epochs, "--lr", a.lr, "--affordance-direction", *init, "--resume"))
    enc = out / "pretrain" / "encoder.bpk"
    feats = out / "features-world.h5"
    step(out, "features", lambda: sh(
        train_bin, "features", "--data", train, "--encoder", enc, "--out", feats, "--resume"))
    export = out / "export"
    step(out, "export", lambda: sh(
        train_bin, "export", "--features", feats, "--encoder", enc, "--out", export,
        "--epochs", a.head_epochs))
    step(out, "curves", lambda: sh(
        train_bin, "curves", "--features", feats, "--data", train, "--out", out / "curves",
        "--epochs", a.head_epochs))

    step(out, "eval", lambda: eval_heads(a.bin, export, fresh, out / "eval.json"))
    samples = out / f"calibration-{a.calibration_seed}.csv"
    step(out, "calibrate", lambda: calibrate(
        a.bin, export, a.calibration_trips, a.calibration_seed, samples,
        out / "world-calibration.png", out / "world-calibration-report.json"))

    def evidence():
        sh(a.python, "scripts/world_merges.py", "--samples", samples, "--dataset", train,
           "--json", out / "evidence.json")
        curves = json.loads((out / "curves" / "curves.json").read_text())["points"]
        f1 = {f"{p['head']} {p['split']}": p["f1"] for p in curves if p["sixths"] == 6}
        ev = json.loads((out / "eval.json").read_text())
        summary = {
            "recipe": a.recipe,
            "pretrain": {"dataset": str(pre), "count": a.pretrain_count, "seed": PRETRAIN_SEED,
                         "epochs": a.epochs, "lr": a.lr, "held_out": str(train),
                         "init_encoder": str(SHIPPED_ENCODER) if init else None},
            "f1_6_of_6": f1,
            "f1_fresh": {h: ev[h]["f1"] for h in ev},
            "auc_on_world_merges": json.loads((out / "evidence.json").read_text())["auc_on_world_merges"],
        }
        (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
        print(json.dumps(summary, indent=1))
    step(out, "evidence", evidence)


if __name__ == "__main__":
    try:
        main()
    except subprocess.CalledProcessError as e:
        sys.exit(f"error: {pathlib.Path(str(e.cmd[0])).name} exited {e.returncode} (its message is above); "
                 "the steps done are kept: run the script again to resume")
