"""The perception sweep: which pretraining recipe, measured at one fixed, small budget.

Every arm pretrains the ResNet-18 encoder on the same pretraining set (collection seed SEED + 1000,
the scored set's instances and cross-road test roads held out: the leak-free protocol), for the
same number of instance-epochs, then scores SE-ANN and SE-SVM at 6/6 of D_train on both splits of
the same scored set (collection seed SEED) — rendered at the arm's image size. The arms:

  round 1, at the first size (96 px):
    base            the authors' objective: segmentation + affordances, weights 1 and 1
    aff-direction   the affordance head also gets the merge direction
    aff-x10         affordance weight 10
    aff-only        affordances alone (segmentation weight 0)
  round 2:
    best            at the first size, the levers of round 1 combined (the direction if it beat
                    base, the weights of the best of base / aff-x10 / aff-only), when that
                    combination was not measured in round 1
  then, with the objective of the best arm measured at the first size (by the mean SE-ANN F1 of
  the two splits, round 1 and `best` alike: a combination of levers need not beat them alone):
    best-3x-set     three times the pretraining rows for a third of the epochs
    best-<S>px      at each further size (128 and 192 px by default: 2×2 and 3×3 feature maps)

The base arm is also scored after each of its epochs, for the fit of F1 against instance-epochs.

Resumable at two levels. On one machine, every step leaves RUN/steps/NAME.done and is skipped when
it exists. Across machines, each finished arm is a row of TABLE (committed to the repository); an
arm whose row is there is not rerun, so a new machine with only the repository continues with the
next arm (its datasets are recollected: a collection is a pure function of its seed). TABLE's
header records the settings; a table written with other settings is refused.

Usage:
  python3 scripts/perception_sweep.py [--run DIR] [--table TSV] [--bin DIR] [--sizes 96,128,192]
      [--scored N] [--rows R] [--epochs E] [--head-epochs N] [--seed S] [--markdown]
      [--budget-hours H --rate INSTANCES_PER_S] [--arms NAME,...]
The trainer's backend is the one it was built with (`glad-train --version`: tch when built with
--features tch, the fastest on a CPU).
"""

import argparse
import csv
import json
import math
import pathlib
import shutil
import subprocess
import sys
import tomllib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import authors_f1, backend, cargo_bin, point, read_table, sh, step, write_table  # noqa: E402

COLUMNS = [
    "arm", "round", "size_px", "feature_map", "pretrain_rows", "epochs", "instance_epochs",
    "segmentation_weight", "affordance_weight", "affordance_direction",
    "ann_same", "ann_cross", "ann_mean", "svm_same", "svm_cross", "ceiling_same", "ceiling_cross",
    "test_same", "test_cross", "loss_segmentation", "loss_affordance", "pretrain_s", "backend",
]
# The authors' values (SE-ANN, SE-SVM; same-road / cross-road) printed beside the table.


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--run", default="runs/sweep", type=pathlib.Path)
    p.add_argument("--table", default="benches/perception_sweep.tsv", type=pathlib.Path)
    p.add_argument("--bin", default=None, type=pathlib.Path,
                   help="the binaries (default: cargo's target directory's debug/)")
    p.add_argument("--sizes", default="96,128,192")
    p.add_argument("--scored", default=6000, type=int, help="scored instances (seed SEED)")
    p.add_argument("--rows", default=1500, type=int, help="pretraining rows of the base set")
    p.add_argument("--epochs", default=3, type=int, help="pretraining epochs of the base set")
    p.add_argument("--head-epochs", default=20, type=int, help="SE-ANN epochs")
    p.add_argument("--batch", default=8, type=int)
    p.add_argument("--seed", default=7, type=int)
    p.add_argument("--preset", default="paper")
    p.add_argument("--usable-share", default=0.6, type=float,
                   help="share of a pretraining collection expected outside the scored set's "
                        "cross-road test roads (≈ 0.7 on the built-in town); sizes the collections")
    p.add_argument("--arms", default=None,
                   help="run only these arms (comma-separated names), e.g. to split the sweep "
                        "over sessions; the others are left for a later run")
    p.add_argument("--collect-only", action="store_true",
                   help="only collect every size's datasets (e.g. while the trainer builds)")
    p.add_argument("--markdown", action="store_true", help="only print TABLE as Markdown")
    p.add_argument("--budget-hours", default=8.0, type=float,
                   help="the long run's pretraining time, for the fit's prediction")
    p.add_argument("--rate", default=6.0, type=float,
                   help="pretraining instances/s at the first size, for the fit's prediction")
    a = p.parse_args()
    a.sizes = [int(s) for s in a.sizes.split(",")]
    a.arms = None if a.arms is None else set(a.arms.split(","))
    if a.epochs % 3 != 0:
        p.error("--epochs must be a multiple of 3 (the 3x set trains for a third of them)")
    return a


def settings(a):
    """What every row of the table depends on, written in its header."""
    return (f"# scored={a.scored} preset={a.preset} seed={a.seed} pretrain_seed={a.seed + 1000} "
            f"rows={a.rows} epochs={a.epochs} batch={a.batch} head_epochs={a.head_epochs} "
            f"sizes={','.join(map(str, a.sizes))}")












def feature_map(size):
    """The reduced map per camera: the trunk's ⌈S/32⌉ map through the 2×2 stride-2 reduction."""
    t = size
    for _ in range(5):
        t = -(-t // 2)
    return f"{t // 2}x{t // 2}"


class Arm:
    def __init__(self, name, rnd, size, rows, epochs, seg_w, aff_w, direction, stages=None):
        self.name, self.round, self.size = name, rnd, size
        self.rows, self.epochs = rows, epochs
        self.seg_w, self.aff_w, self.direction = seg_w, aff_w, direction
        self.stages = stages or [epochs]

    def objective(self):
        return (self.seg_w, self.aff_w, self.direction)

    def flags(self):
        f = ["--segmentation-weight", self.seg_w, "--affordance-weight", self.aff_w]
        return f + (["--affordance-direction"] if self.direction else [])


def round_one(a):
    s, r, e = a.sizes[0], a.rows, a.epochs
    return [
        Arm("base", 1, s, r, e, 1, 1, False, stages=list(range(1, e + 1))),
        Arm("aff-direction", 1, s, r, e, 1, 1, True),
        Arm("aff-x10", 1, s, r, e, 1, 10, False),
        Arm("aff-only", 1, s, r, e, 0, 1, False),
    ]


def mean_f1(row):
    return float(row["ann_mean"])


def best_objective(done):
    """The best objective of round 1: the direction if it beat base, the best weights."""
    by = {r["arm"]: r for r in done}
    direction = mean_f1(by["aff-direction"]) > mean_f1(by["base"])
    weights = max(["base", "aff-x10", "aff-only"], key=lambda n: mean_f1(by[n]))
    w = by[weights]
    return (float(w["segmentation_weight"]), float(w["affordance_weight"]), direction)


def combined(a, done, first):
    """Round 2's first arm: round 1's levers combined, unless round 1 measured that objective."""
    seg_w, aff_w, direction = best_objective(done)
    measured = {arm.objective(): arm.name for arm in first}
    if (seg_w, aff_w, direction) in measured:
        return [], measured[(seg_w, aff_w, direction)]
    s, r, e = a.sizes[0], a.rows, a.epochs
    return [Arm("best", 2, s, r, e, seg_w, aff_w, direction)], "best"


def chosen_arm(a, done):
    """The best arm at the first size and the full budget, round 1 and `best` alike."""
    full = a.rows * a.epochs
    candidates = [r for r in done
                  if int(r["size_px"]) == a.sizes[0] and int(r["instance_epochs"]) == full
                  and int(r["pretrain_rows"]) == a.rows and "@" not in r["arm"]]
    return max(candidates, key=mean_f1)


def row_objective(row):
    return (float(row["segmentation_weight"]), float(row["affordance_weight"]),
            row["affordance_direction"].strip().lower() == "true")


def round_two(a, done):
    """The size and set arms, with the objective of the best arm at the first size."""
    seg_w, aff_w, direction = row_objective(chosen_arm(a, done))
    s, r, e = a.sizes[0], a.rows, a.epochs
    # The set arm first: it costs what a first-size arm costs, a larger size several times that.
    arms = [Arm("best-3x-set", 2, s, 3 * r, e // 3, seg_w, aff_w, direction)]
    arms += [Arm(f"best-{size}px", 2, size, r, e, seg_w, aff_w, direction) for size in a.sizes[1:]]
    return arms


def datasets(a, size):
    """The scored set and the pretraining set at `size` px, collected when missing."""
    need = a.rows * (3 if size == a.sizes[0] else 1)
    scored = a.run / f"scored-{size}.h5"
    pretrain = a.run / f"pretrain-{size}.h5"
    count = math.ceil(need / a.usable_share)
    for name, path, n, seed in [("scored", scored, a.scored, a.seed),
                                ("pretrain", pretrain, count, a.seed + 1000)]:
        step(a.run, f"collect-{name}-{size}", lambda p=path, n=n, seed=seed: sh(
            a.bin / "glad-collect", "--preset", a.preset, "--count", n, "--image-size", size,
            "--seed", seed, "--out", p, "--resume"))
    return scored, pretrain




def run_arm(a, arm):
    """Pretrains, extracts and scores one arm; returns its table rows (one per scored stage)."""
    scored, pretrain = datasets(a, arm.size)
    d = a.run / arm.name
    rows = []
    for e in arm.stages:
        def pretrain_stage(e=e):
            sh(a.bin / "glad-train", "pretrain", "--data", pretrain, "--held-out", scored,
               "--out", d / "pretrain", "--epochs", e, "--batch", a.batch, "--seed", a.seed,
               "--max-instances", arm.rows, *arm.flags(), "--resume")
            shutil.copy(d / "pretrain" / "encoder.bpk", d / f"encoder-e{e}.bpk")
            shutil.copy(d / "pretrain" / "encoder.toml", d / f"encoder-e{e}.toml")
        step(a.run, f"{arm.name}-pretrain-e{e}", pretrain_stage)
        prov = tomllib.loads((d / f"encoder-e{e}.toml").read_text())
        if prov["instances"] != arm.rows:
            sys.exit(f"error: {arm.name}: pretrained on {prov['instances']} rows, not {arm.rows}: "
                     f"{pretrain} has too few instances outside the scored set's test roads")
        feats = d / f"features-e{e}.h5"
        step(a.run, f"{arm.name}-features-e{e}", lambda e=e, feats=feats: sh(
            a.bin / "glad-train", "features", "--data", scored, "--encoder", d / f"encoder-e{e}.bpk",
            "--out", feats, "--resume"))
        curves = d / f"curves-e{e}"
        step(a.run, f"{arm.name}-curves-e{e}", lambda feats=feats, curves=curves: sh(
            a.bin / "glad-train", "curves", "--features", feats, "--out", curves,
            "--epochs", a.head_epochs, "--sixths", 6))
        pts = json.loads((curves / "curves.json").read_text())["points"]
        f1 = {(h, s): point(pts, h, s) for h in ("se-ann", "se-svm", "ceiling")
              for s in ("same-road", "cross-road")}
        missing = [k for k, v in f1.items() if v is None]
        if missing:
            sys.exit(f"error: {curves}/curves.json lacks the 6/6 points {missing}")
        loss = list(csv.DictReader((d / "pretrain" / "loss.csv").read_text().splitlines()))[e - 1]
        secs = sum(float((a.run / "steps" / f"{arm.name}-pretrain-e{k}.done").read_text())
                   for k in arm.stages if k <= e)
        name = arm.name if e == arm.epochs else f"{arm.name}@e{e}"
        rows.append({
            "arm": name, "round": arm.round, "size_px": arm.size,
            "feature_map": feature_map(arm.size), "pretrain_rows": arm.rows, "epochs": e,
            "instance_epochs": arm.rows * e, "segmentation_weight": arm.seg_w,
            "affordance_weight": arm.aff_w, "affordance_direction": str(arm.direction).lower(),
            "ann_same": f"{f1['se-ann', 'same-road']['f1']:.4f}",
            "ann_cross": f"{f1['se-ann', 'cross-road']['f1']:.4f}",
            "ann_mean": f"{(f1['se-ann', 'same-road']['f1'] + f1['se-ann', 'cross-road']['f1']) / 2:.4f}",
            "svm_same": f"{f1['se-svm', 'same-road']['f1']:.4f}",
            "svm_cross": f"{f1['se-svm', 'cross-road']['f1']:.4f}",
            "ceiling_same": f"{f1['ceiling', 'same-road']['f1']:.4f}",
            "ceiling_cross": f"{f1['ceiling', 'cross-road']['f1']:.4f}",
            "test_same": f1["se-ann", "same-road"]["test_len"],
            "test_cross": f1["se-ann", "cross-road"]["test_len"],
            "loss_segmentation": loss["segmentation"], "loss_affordance": loss["affordance"],
            "pretrain_s": f"{secs:.0f}", "backend": backend(a.bin),
        })
    return rows


def fit(rows):
    """Least squares of mean SE-ANN F1 on ln(instance-epochs) over the base arm's stages."""
    pts = [(int(r["instance_epochs"]), mean_f1(r)) for r in rows
           if r["arm"] == "base" or r["arm"].startswith("base@")]
    if len(pts) < 2:
        return None
    xs = [math.log(x) for x, _ in pts]
    ys = [y for _, y in pts]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return None
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return my - b * mx, b, len(pts)


def markdown(a, rows):
    authors = authors_f1(a.bin)
    out = [f"Settings: `{settings(a)[2:]}`", "",
           "| arm | size (map) | rows × epochs | seg / aff weight | aff direction | SE-ANN same / cross (mean) "
           "| SE-SVM same / cross | ceiling same / cross | test rows | pretrain s |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(
            f"| {r['arm']} | {r['size_px']} px ({r['feature_map']}) | {r['pretrain_rows']} × {r['epochs']} "
            f"| {r['segmentation_weight']} / {r['affordance_weight']} | {r['affordance_direction']} "
            f"| {r['ann_same']} / {r['ann_cross']} ({r['ann_mean']}) | {r['svm_same']} / {r['svm_cross']} "
            f"| {r['ceiling_same']} / {r['ceiling_cross']} | {r['test_same']} / {r['test_cross']} "
            f"| {r['pretrain_s']} ({r['backend']}) |")
    out.append(f"| the authors | 288 px | | | | {authors['se-ann'][0]} / {authors['se-ann'][1]} "
               f"| {authors['se-svm'][0]} / {authors['se-svm'][1]} | | | |")
    finals = [r for r in rows if "@" not in r["arm"]]
    if finals:
        best = max(finals, key=mean_f1)
        out += ["", f"Best arm by mean SE-ANN F1: **{best['arm']}** ({best['ann_mean']})."]
    f = fit(rows)
    if f:
        c, b, n = f
        budget = a.budget_hours * 3600 * a.rate
        out.append(f"Fit over the base arm's {n} stages: mean SE-ANN F1 ≈ {c:.3f} + {b:.4f} · ln(instance-epochs); "
                   f"at {budget:,.0f} instance-epochs ({a.budget_hours:g} h at {a.rate:g} instances/s) it "
                   f"predicts {c + b * math.log(budget):.3f} (an extrapolation of a log-linear trend).")
    return "\n".join(out)


def main():
    a = parse()
    a.bin = a.bin or cargo_bin()
    done = read_table(a.table, settings(a), COLUMNS)
    if a.markdown:
        print(markdown(a, done))
        return
    (a.run / "steps").mkdir(parents=True, exist_ok=True)
    print(f"sweep: {a.run}, table {a.table}; {settings(a)[2:]}; backend {backend(a.bin)}",
          flush=True)

    if a.collect_only:
        for size in a.sizes:
            datasets(a, size)
        return

    def run_round(arms):
        for arm in arms:
            if any(r["arm"] == arm.name for r in done):
                print(f"== {arm.name}: in {a.table}, skipped", flush=True)
                continue
            if a.arms is not None and arm.name not in a.arms:
                print(f"== {arm.name}: not in --arms, left for a later run", flush=True)
                continue
            new = run_arm(a, arm)
            done.extend(r for r in new if r["arm"] not in {d["arm"] for d in done})
            write_table(a.table, settings(a), COLUMNS, done)
            print(f"== {arm.name}: SE-ANN {new[-1]['ann_same']} / {new[-1]['ann_cross']} "
                  f"(mean {new[-1]['ann_mean']}), written to {a.table}", flush=True)

    first = round_one(a)
    run_round(first)
    mixed, alias = combined(a, done, first)
    print(f"round 2: round 1's levers combined = {best_objective(done)} (measured as '{alias}')", flush=True)
    run_round(mixed)
    chosen = chosen_arm(a, done)
    print(f"round 2: sizes and set with the objective of '{chosen['arm']}' = {row_objective(chosen)}",
          flush=True)
    run_round(round_two(a, done))
    print(markdown(a, done))


if __name__ == "__main__":
    try:
        main()
    except subprocess.CalledProcessError as e:
        sys.exit(f"error: {' '.join(map(str, e.cmd))} exited with {e.returncode} (its message is above); "
                 f"rerun the same command to resume")
    except FileNotFoundError as e:
        sys.exit(f"error: {e.filename}: no such file (build the binaries into --bin, or check the run directory)")
    except (KeyError, json.JSONDecodeError, csv.Error) as e:
        sys.exit(f"error: a step's output is incomplete or damaged ({e!r}); remove its step marker in RUN/steps and rerun")
