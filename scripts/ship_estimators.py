"""Ships a stage of the perception run (scripts/perception_run.py) as the trained estimators the
repository carries: SE-ANN and SE-SVM sharing one encoder, calibrated on the world's own merges,
with their F1 table and learning curves, a fixture of IMs with the estimates they give, and a
SHA256SUMS over every file that loading checks.

Steps, each run once per machine (RUN/ship-sK/steps/NAME.done):
  export      both heads on 6/6 of D_train (same-road split, seed 42) of the stage's features
  ship        `glad-train ship`: the shared encoder in half precision, the heads, SHA256SUMS
  eval        the exported and the shipped bundles on a fresh collection (EVAL_COUNT instances,
              seed EVAL_SEED: neither the encoder nor the heads saw it); when half precision moves
              an F1 by more than 0.002 the encoder is shipped in f32 instead
  calibrate   `glad sim calibrate` on the shipped bundles (CALIBRATION_TRIPS trips, seed 7)
  curves      the learning curves 1/6 … 6/6 of both heads and the ceiling, both splits
  fixture     FIXTURE_COUNT IMs (a collection of their own) and each head's P(unsafe) on them,
              which `trainer/tests/shipped.rs` checks the shipped bundles against
  readme      OUT/README.md from the above, then SHA256SUMS again over everything

Usage:
  python3 scripts/ship_estimators.py --stage K [--run runs/perception-run]
      [--out checkpoints/glad-town-96px] [--bin runs/bin] [--tools target/debug]
--bin holds the fast trainer of the run (export, curves); --tools the binaries of this checkout
(ship, eval, calibrate, the fixture), whose dataset and bundle formats the repository carries.
"""

import argparse
import json
import pathlib
import shutil
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import point, sh, step  # noqa: E402

AUTHORS = {"se-ann": (0.845, 0.815), "se-svm": (0.827, 0.798)}
HEADS = ["se-ann", "se-svm"]


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--run", default="runs/perception-run", type=pathlib.Path)
    p.add_argument("--stage", required=True, type=int)
    p.add_argument("--out", default="checkpoints/glad-town-96px", type=pathlib.Path)
    p.add_argument("--bin", default="runs/bin", type=pathlib.Path)
    p.add_argument("--tools", default="target/debug", type=pathlib.Path)
    p.add_argument("--size", default=96, type=int)
    p.add_argument("--head-epochs", default=20, type=int)
    p.add_argument("--eval-count", default=1000, type=int)
    p.add_argument("--eval-seed", default=9007, type=int)
    p.add_argument("--calibration-trips", default=600, type=int,
                   help="calibration trips: about 3 merges each, 3.4 %% of them unsafe")
    p.add_argument("--fixture-count", default=8, type=int)
    p.add_argument("--fixture-seed", default=9107, type=int)
    return p.parse_args()


def eval_f1(tools, bundle, data, probabilities=None):
    out = sh_json(tools / "glad-train", "eval", "--estimator", bundle, "--data", data, "--json",
                  *(["--probabilities", probabilities] if probabilities else []))
    return out["f1"]


def sh_json(*cmd):
    """Runs a command, echoed, and returns its standard output read as JSON."""
    print("   " + " ".join(map(str, cmd)), flush=True)
    return json.loads(subprocess.run([str(c) for c in cmd], check=True, stdout=subprocess.PIPE,
                                     text=True).stdout)


def main():
    a = parse()
    k = a.stage
    work = a.run / f"ship-s{k}"
    (work / "steps").mkdir(parents=True, exist_ok=True)
    feats, encoder = a.run / f"features-s{k}.h5", a.run / f"encoder-s{k}.bpk"
    for f in (feats, encoder):
        if not f.exists():
            sys.exit(f"error: {f}: no such file (run scripts/perception_run.py to stage {k} first)")
    export = work / "export"
    step(work, "export", lambda: sh(
        a.bin / "glad-train", "export", "--features", feats, "--encoder", encoder, "--out", export,
        "--epochs", a.head_epochs))
    step(work, "ship", lambda: sh(a.tools / "glad-train", "ship", "--bundles", export, "--out", a.out))

    eval_set = a.run / f"eval-{a.size}.h5"
    step(work, "collect-eval", lambda: sh(
        a.bin / "glad-collect", "--preset", "paper", "--count", a.eval_count, "--image-size", a.size,
        "--seed", a.eval_seed, "--out", eval_set, "--resume"))
    scores_path = work / "eval.json"

    def evaluate():
        scores = {}
        for h in HEADS:
            scores[f"exported {h}"] = eval_f1(a.tools, export / h, eval_set)
            scores[f"shipped {h}"] = eval_f1(a.tools, a.out / h, eval_set)
        worst = max(abs(scores[f"exported {h}"] - scores[f"shipped {h}"]) for h in HEADS)
        scores["precision"] = "f16"
        if worst > 0.002:
            print(f"== half precision moves F1 by {worst:.4f}: shipping the encoder in f32", flush=True)
            sh(a.tools / "glad-train", "ship", "--bundles", export, "--out", a.out, "--precision", "f32")
            for h in HEADS:
                scores[f"shipped {h}"] = eval_f1(a.tools, a.out / h, eval_set)
            scores["precision"] = "f32"
        scores_path.write_text(json.dumps(scores, indent=1) + "\n")
    step(work, "eval", evaluate)
    scores = json.loads(scores_path.read_text())

    report = a.out / "world-calibration-report.json"

    def calibrate():
        out = sh_json(a.tools / "glad", "sim", "calibrate", "--estimator", a.out, "--trials",
                      a.calibration_trips, "--png", a.out / "world-calibration.png",
                      "--samples", work / "world-calibration.csv", "--json")
        report.write_text(json.dumps(out, indent=1) + "\n")
    step(work, "calibrate", calibrate)

    curves = work / "curves"
    step(work, "curves", lambda: sh(
        a.bin / "glad-train", "curves", "--features", feats, "--out", curves,
        "--epochs", a.head_epochs))
    (a.out / "f1").mkdir(exist_ok=True)
    for f in ["curves.csv", "curves.json", "f1-curves.png"]:
        shutil.copy(curves / f, a.out / "f1" / f)

    fixture = a.out / "fixture"

    def make_fixture():
        fixture.mkdir(exist_ok=True)
        ims = fixture / "ims.h5"
        if ims.exists():
            ims.unlink()
        sh(a.tools / "glad-collect", "--preset", "paper", "--count", a.fixture_count,
           "--image-size", a.size, "--seed", a.fixture_seed, "--out", ims, "--quiet")
        (fixture / "ims.h5.lock").unlink(missing_ok=True)
        for h in HEADS:
            eval_f1(a.tools, a.out / h, ims, fixture / f"{h}.csv")
    step(work, "fixture", make_fixture)

    pts = json.loads((curves / "curves.json").read_text())["points"]
    (a.out / "README.md").write_text(readme(a, k, scores, pts, report))
    sh(a.tools / "glad-train", "checksums", a.out)


def readme(a, k, scores, pts, report):
    """The shipped directory's README: what it is, where it came from, what it scores."""
    cal = json.loads(report.read_text())
    rows = []
    for h in HEADS + ["ceiling"]:
        for s in ["same-road", "cross-road"]:
            cells = []
            for sixth in range(1, 7):
                p = point(pts, h, s, sixth)
                cells.append(f"{p['f1']:.3f}" if p else "–")
            rows.append(f"| {h}, {s} | " + " | ".join(cells) + " |")
    six = lambda h, s: point(pts, h, s, 6)
    return f"""# Trained estimators for glad-town, 96 px

SE-ANN and SE-SVM, sharing one encoder (`encoder.bpk`, {scores['precision']}), exported from stage {k}
of the perception run (`benches/perception_run.tsv`) and shipped by
`python3 scripts/ship_estimators.py --stage {k}`. Every file is listed in `SHA256SUMS`, which
loading checks (`sha256sum -c SHA256SUMS` checks it too).

    glad plan --estimator checkpoints/glad-town-96px
    glad sim abstract --estimator checkpoints/glad-town-96px --trials 200
    glad sim full --estimator checkpoints/glad-town-96px --trials 10
    glad-train eval --estimator checkpoints/glad-town-96px/se-ann --data DATASET_96PX.h5

F1 (unsafe) at 6/6 of D_train, leak-free (the encoder pretrained on a collection of its own with
the scored set's instances and cross-road test roads held out), test rows
{six('se-ann', 'same-road')['test_len']} same-road / {six('se-ann', 'cross-road')['test_len']} cross-road:

| head | same-road | cross-road | the authors |
|---|---|---|---|
| SE-ANN | {six('se-ann', 'same-road')['f1']:.3f} | {six('se-ann', 'cross-road')['f1']:.3f} | {AUTHORS['se-ann'][0]} / {AUTHORS['se-ann'][1]} |
| SE-SVM | {six('se-svm', 'same-road')['f1']:.3f} | {six('se-svm', 'cross-road')['f1']:.3f} | {AUTHORS['se-svm'][0]} / {AUTHORS['se-svm'][1]} |
| ceiling (ground-truth affordances) | {six('ceiling', 'same-road')['f1']:.3f} | {six('ceiling', 'cross-road')['f1']:.3f} | |

The learning curves (`f1/curves.csv`, `f1/f1-curves.png`), 1/6 … 6/6:

| head, split | 1/6 | 2/6 | 3/6 | 4/6 | 5/6 | 6/6 |
|---|---|---|---|---|---|---|
{chr(10).join(rows)}

On {a.eval_count} fresh instances (seed {a.eval_seed}, paper preset; seen by neither the encoder nor
the heads), `glad-train eval`: SE-ANN {scores['shipped se-ann']:.3f} shipped / {scores['exported se-ann']:.3f}
exported (f32), SE-SVM {scores['shipped se-svm']:.3f} / {scores['exported se-svm']:.3f}.

The heads are the export's (same-road split, seed 42, SE-ANN {a.head_epochs} epochs, on the
features and the merge direction). Each carries its `world-calibration.json`, fitted by
`glad sim calibrate --trials {a.calibration_trips}` (seed 7, 120 vehicles) on the world's own merges:
{calibration_line(cal)}; `world-calibration.png` and `world-calibration-report.json` are the report.
`fixture/` holds {a.fixture_count} IMs (their own collection, seed {a.fixture_seed}) and each head's
P(unsafe) on them, which `trainer/tests/shipped.rs` checks the bundles against.
Left out to stay small: `weights.safetensors` (`glad-train export` writes it).
"""


def calibration_line(cal):
    """One clause per bundle of `glad sim calibrate --json`'s report."""
    out = []
    for c in cal["calibrations"]:
        fit = c["platt"]
        sign = "−" if fit["b"] < 0 else "+"
        model = (f"P = σ({fit['a']:.3f} · logit p {sign} {abs(fit['b']):.3f})" if c["model"] == "platt"
                 else f"the constant share {c['constant_out_of_fold']['mean']:.3f}")
        out.append(f"{c['provenance']['kind']}: {c['merges']} merges, {c['unsafe_merges']} unsafe, "
                   f"{model}")
    return "; ".join(out)


if __name__ == "__main__":
    main()
