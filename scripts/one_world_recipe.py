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

With --ship DIR (what `checkpoints/glad-town-world-96px` is: the fine-tune recipe), then:
  ship              `glad-train ship` into DIR: the encoder and the heads in half precision, SE-SVM's
                    support vectors in 8 bits, the learning curves beside them
  ship-eval         the shipped heads on the fresh world-drawn set (what half precision moved)
  ship-calibrate    `glad sim calibrate` of the shipped heads on the calibration seed's trips
  card              DIR/README.md, the model card, from the committed files: the run's figures are
                    first copied into benches/ (fresh-eval-NAME.json, world-calibration-SEED-world-
                    bundles.csv); SHA256SUMS again. `--card` runs this step alone

Usage: .venv/bin/python scripts/one_world_recipe.py --recipe fine-tune [--run runs/one-world]
           [--out runs/one-world-ft] [--bin runs/bin] [--epochs 2] [--lr 3e-4]
           [--ship checkpoints/glad-town-world-96px] [--card]
"""

import argparse
import json
import pathlib
import shutil
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import authors_f1, calibrate, eval_heads, sh, step  # noqa: E402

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
    p.add_argument("--eval-count", default=2_000, type=int, help="the fresh set's size (one_world_run.py's)")
    p.add_argument("--ship", default=None, type=pathlib.Path,
                   help="ship the exported heads there, calibrate them and write their model card")
    p.add_argument("--card", action="store_true",
                   help="only rewrite the shipped directory's model card (and SHA256SUMS) from the committed files")
    return p.parse_args()


def main():
    a = parse()
    out = a.out or pathlib.Path(f"runs/one-world-{a.recipe}")
    for tool in ("glad", "glad-collect", "glad-train"):
        if not (a.bin / tool).is_file():
            sys.exit(f"error: {a.bin / tool}: no such binary (build them with `cargo build --release "
                     f"--workspace --bins` and copy them to {a.bin})")
    if a.card:
        if a.ship is None:
            sys.exit("error: --card needs --ship DIR (the shipped directory whose card is written)")
        card(a, out, a.ship)
        return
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
    if a.ship is None:
        return

    def ship():
        sh(train_bin, "ship", "--bundles", export, "--out", a.ship, "--head-precision", "f16",
           "--svm-support", "q8")
        (a.ship / "f1").mkdir(exist_ok=True)
        for f in ["curves.csv", "curves.json", "f1-curves.png"]:
            shutil.copy(out / "curves" / f, a.ship / "f1" / f)
        sh(train_bin, "checksums", a.ship)
    step(out, "ship", ship)
    step(out, "ship-eval", lambda: eval_heads(a.bin, a.ship, fresh, out / "ship-eval.json"))
    step(out, "ship-calibrate", lambda: calibrate(
        a.bin, a.ship, a.calibration_trips, a.calibration_seed, out / f"ship-calibration-{a.calibration_seed}.csv",
        a.ship / "world-calibration.png", a.ship / "world-calibration-report.json"))
    step(out, "card", lambda: card(a, out, a.ship))


def card(a, out, ship):
    """SHIP/README.md from the committed files, then SHA256SUMS again. The run's own figures (the
    shipped heads' fresh-set scores and calibration merges) are first copied into benches/, where
    they are committed and where the card reads them, so `--card` rewrites the same card on a
    fresh clone."""
    import tomllib
    from one_world_run import point_of, six, town05_paragraph
    from ship_estimators import merges_line, slope
    au = authors_f1(a.bin)
    benches = pathlib.Path("benches")
    fresh_path = benches / f"fresh-eval-{ship.name}.json"
    world_csv = benches / f"world-calibration-{a.calibration_seed}-world-bundles.csv"
    paper_csv = benches / f"world-calibration-{a.calibration_seed}-paper-bundles.csv"
    new_heads_csv = benches / f"world-calibration-{a.calibration_seed}-new-heads-bundles.csv"
    recipe_path = benches / "one-world-fine-tune.json"
    evidence_path = benches / "one-world-evidence.json"
    if (out / "ship-eval.json").exists():
        ev = json.loads((out / "ship-eval.json").read_text())
        exported = json.loads(recipe_path.read_text())["f1_fresh"]
        data = ev["se-ann"]["data"]
        fresh_path.write_text(json.dumps({
            "commands": [f"glad-collect --preset world --count {a.eval_count} --image-size {a.size} "
                         f"--seed 43 --out {data}"]
                        + [f"glad-train eval --estimator {ship / h} --data {data} --json" for h in ("se-ann", "se-svm")],
            "precision": "f16 encoder and heads, SE-SVM's support vectors in 8 bits",
            "exported_f1": {h: exported[h] for h in ("se-ann", "se-svm")},
            **ev}, indent=1) + "\n")
    if (out / f"ship-calibration-{a.calibration_seed}.csv").exists():
        shutil.copy(out / f"ship-calibration-{a.calibration_seed}.csv", world_csv)

    pts = json.loads((ship / "f1" / "curves.json").read_text())["points"]
    fresh = json.loads(fresh_path.read_text())
    recipe = json.loads(recipe_path.read_text())
    evidence = json.loads(evidence_path.read_text())
    world, paper = evidence["world"], evidence["paper"]
    report = json.loads((ship / "world-calibration-report.json").read_text())
    by_kind = {c["provenance"]["kind"]: c for c in report["calibrations"]}
    prov = by_kind["se-ann"]["provenance"]
    manifest = {h: tomllib.loads((ship / h / "estimator.toml").read_text()) for h in ("se-ann", "se-svm")}
    n, u, auc = merges_line(world_csv)
    _, _, base = merges_line(paper_csv)
    _, _, new_heads = merges_line(new_heads_csv)
    rows, curve_rows = [], []
    for h, name in (("se-ann", "SE-ANN"), ("se-svm", "SE-SVM"), ("ceiling", "ceiling (ground-truth affordances)")):
        cells = [six(pts, h, s) for s in ("same-road", "cross-road")]
        if h in fresh:
            extra = (f"{fresh[h]['f1']:.3f} | **{auc[h]:.3f}** (new heads: {new_heads[h]:.3f}, "
                     f"paper-preset bundle: {base[h]:.3f})")
        else:
            extra = f" | {world['auc_on_world_merges']['affordances, trained on the dataset']:.3f}"
        rows.append(f"| {name} | {cells[0]['f1']:.3f} | {cells[1]['f1']:.3f} | {extra} |")
        for s in ("same-road", "cross-road"):
            curve_rows.append(f"| {h}, {s} | " + " | ".join(
                f"{p['f1']:.3f}" if (p := point_of(pts, h, s, k)) else "–" for k in range(1, 7)) + " |")
    slopes = [f"- {h}: {slope(by_kind[h])}" for h in ("se-ann", "se-svm")]
    t5_world = benches / f"world-calibration-town05-{a.calibration_seed}-world-bundles.csv"
    t5_paper = benches / f"world-calibration-town05-{a.calibration_seed}-paper-bundles.csv"
    town05 = town05_paragraph(a, ship, t5_world, t5_paper)
    size = six(pts, "se-ann", "same-road")
    p0 = manifest["se-ann"]["provenance"]
    pre = recipe["pretrain"]
    r = "runs/one-world-ft"
    text = f"""# Estimators trained on the world's own merges, glad-town, 96 px

SE-ANN and SE-SVM over an encoder fine-tuned on merges drawn from the world the full simulation
drives (the recipe BENCHMARKS.md, "One world: which recipe", measured best). Shipped by
`.venv/bin/python scripts/one_world_recipe.py --recipe fine-tune --ship checkpoints/{ship.name}`,
which writes this card from the committed files (`--card` rewrites it alone).

    glad plan --estimator checkpoints/{ship.name}
    glad sim full --estimator checkpoints/{ship.name} --trials 10

## Data

- Training set of the heads: `glad-collect --preset world --image-size {a.size}`,
  {world['dataset']['instances']:,} instances, seed 42: σ = 120 vehicles, worlds of a trip's age, egos
  driving the planner's motion layer, every merge labelled by the same function as the full
  simulation's; {world['dataset']['unsafe_share']:.3f} of the instances unsafe, {world['dataset']['weighted_unsafe_share']:.3f} weighted by `/weight`,
  the world's share. Split seed {p0['seed']}, {p0['train_len']:,} training / {p0['test_len']:,} test rows (same-road).
- Fine-tuning set of the encoder: {pre['count']:,} world-drawn instances of seed {pre['seed']}, of which the
  {pre['rows']:,} outside the training set's instances and its cross-road test roads are used
  (`glad-train pretrain --held-out`).
- Fresh set: {fresh['se-ann']['instances']:,} world-drawn instances of seed 43 (other episodes), seen by
  neither the encoder nor the heads.
- The encoder started from `../glad-town-96px`'s, pretrained on paper-preset collections of
  glad-town (its roads other than that set's cross-road test roads). That encoder has no
  provenance record, so the leak check cannot test it against this set's cross-road split: the
  cross-road F1 below uses an encoder that drove, in paper-preset trials, on some of those roads.
  The AUC's merges are clean: no model or encoder saw those trips.

## Recipe and commands

Encoder: `../glad-town-96px`'s encoder trained {pre['epochs']} more epochs at learning rate {pre['lr']:g} on the
shipped objective (segmentation and the affordances, the merge direction given to the affordance
head; `glad-train pretrain --init-encoder`). Heads: on its 2,048 features and the merge direction,
SE-ANN {a.head_epochs} epochs and SE-SVM, same-road split, seed 42. Shipped in half precision, SE-SVM's
support vectors in 8 bits (blocks of values sharing one scale); F1 on the fresh set as exported:
SE-ANN {fresh['exported_f1']['se-ann']:.3f}, SE-SVM {fresh['exported_f1']['se-svm']:.3f}. Run by:

    mkdir -p runs/bin && cargo build --release --workspace --bins
    cp target/release/glad target/release/glad-collect target/release/glad-train runs/bin/
    .venv/bin/python scripts/one_world_run.py        # the training and fresh sets
    .venv/bin/python scripts/one_world_recipe.py --recipe fine-tune --pretrain-count {pre['count']} \\
        --epochs {pre['epochs']} --ship checkpoints/{ship.name}

whose steps are, in the binaries' own terms (`W` = `runs/one-world`, `R` = `{r}`):

    glad-collect --preset world --count {pre['count']} --image-size {a.size} --seed {pre['seed']} --out R/world-pretrain-{a.size}.h5 --resume
    glad-train pretrain --data R/world-pretrain-{a.size}.h5 --held-out W/world-{a.size}.h5 --out R/pretrain \\
        --epochs {pre['epochs']} --lr {pre['lr']:g} --affordance-direction --init-encoder checkpoints/glad-town-96px/encoder.bpk --resume
    glad-train features --data W/world-{a.size}.h5 --encoder R/pretrain/encoder.bpk --out R/features-world.h5 --resume
    glad-train export --features R/features-world.h5 --encoder R/pretrain/encoder.bpk --out R/export --epochs {a.head_epochs}
    glad-train curves --features R/features-world.h5 --data W/world-{a.size}.h5 --out R/curves --epochs {a.head_epochs}
    glad-train ship --bundles R/export --out checkpoints/{ship.name} --head-precision f16 --svm-support q8
    glad sim calibrate --estimator checkpoints/{ship.name} --trials {prov['trips']} --seed {prov['seed']} --samples R/ship-calibration-{prov['seed']}.csv

## F1 and ROC AUC

| head | F1 same-road | F1 cross-road | F1 fresh world-drawn | ROC AUC on the world's merges |
|---|---|---|---|---|
{chr(10).join(rows)}

F1 (unsafe) at 6/6 of D_train on the world-drawn set, test rows {size['test_len']} same-road /
{six(pts, 'se-ann', 'cross-road')['test_len']} cross-road (`f1/curves.csv`); on the fresh set by `glad-train eval`
(`{fresh_path}`). The authors' F1, on their own forced-merge data: SE-ANN {au['se-ann'][0]} /
{au['se-ann'][1]}, SE-SVM {au['se-svm'][0]} / {au['se-svm'][1]}. ROC AUC on the {n} merges ({u} unsafe) of {prov['trips']} calibration trips of
a fresh seed ({prov['seed']}: neither the heads nor the encoder saw them), the Mann–Whitney
statistic of `p_unsafe` in `{world_csv}`; beside each, on the same merges, new heads over
`../glad-town-96px`'s encoder (`{new_heads_csv}`) and the paper-preset bundle
(`{paper_csv}`). The ceiling row is gradient-boosted trees on the ten ground-truth
affordances and the side, trained on the world-drawn set (`scripts/world_merges.py`,
`{evidence_path}`). TMPUD's 5 m rule ranks the same merges at {auc['tmpud']:.3f}.

The learning curves (`f1/curves.csv`, `f1/f1-curves.png`), 1/6 … 6/6:

| head, split | 1/6 | 2/6 | 3/6 | 4/6 | 5/6 | 6/6 |
|---|---|---|---|---|---|---|
{chr(10).join(curve_rows)}

## Calibration

Each head carries its `world-calibration.json`, fitted by `glad sim calibrate --trials
{prov['trips']} --seed {prov['seed']}` on those merges (`world-calibration.png`,
`world-calibration-report.json`):

{chr(10).join(slopes)}
{town05}
The files also keep each calibration merge's forecast, by which the planner prices a merge it has
not looked at, and TMPUD's rule on the same merges. Table I with these bundles: BENCHMARKS.md,
"Full simulation".

How far the world-drawn set still is from the world's merges: a classifier told to separate the
two on their affordances (each instance weighted by its sampling weight) scores ROC AUC
{world['dataset']['domain_auc_vs_world_merges']:.3f} (the paper preset: {paper['dataset']['domain_auc_vs_world_merges']:.3f}; `{evidence_path}`); BENCHMARKS.md,
"One world", has the measured causes.

## Files

Every file is listed in `SHA256SUMS`, which loading checks (`sha256sum -c SHA256SUMS`). SHA-256
of the weights:

    {manifest['se-ann']['encoder_sha256']}  encoder.bpk
    {by_kind['se-ann']['provenance']['head_sha256']}  se-ann/head.bpk
    {by_kind['se-svm']['provenance']['head_sha256']}  se-svm/head.bpk

Left out to stay small: `weights.safetensors` (`glad-train export` writes it) and the encoder's
`encoder.toml` (in `{r}/pretrain/`).

Licence: MIT OR Apache-2.0, as the code.
"""
    (ship / "README.md").write_text(text)
    sh(a.bin / "glad-train", "checksums", ship)


if __name__ == "__main__":
    try:
        main()
    except subprocess.CalledProcessError as e:
        sys.exit(f"error: {pathlib.Path(str(e.cmd[0])).name} exited {e.returncode} (its message is above); "
                 "the steps done are kept: run the script again to resume")
