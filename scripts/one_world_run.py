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
  card          SHIP/README.md, the model card: the run's fresh-set scores, calibration merges and
                evidence copied into benches/ (committed), the card written from the committed
                files there and in SHIP (with the Town05 calibration merges of benches/ when they
                are there); SHA256SUMS again. `--card` runs this step alone

Usage: .venv/bin/python scripts/one_world_run.py [--run runs/one-world] [--bin runs/bin]
           [--count 13800] [--size 96] [--eval-count 2000] [--calibration-trips 300]
           [--calibration-seed 11] [--card]
"""

import argparse
import hashlib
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
    p.add_argument("--ship", default=pathlib.Path("checkpoints/glad-town-world-96px"), type=pathlib.Path)
    p.add_argument("--card", action="store_true",
                   help="only rewrite the model card (and SHA256SUMS) from the committed files")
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
    if a.card:
        card(a, run, a.ship, run / f"calibration-{a.calibration_seed}.csv")
        return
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
    """The model card, OUT/README.md, from the committed files; then SHA256SUMS again. The run's
    own figures (its fresh-set scores, its calibration merges, scripts/world_merges.py's evidence)
    are first copied into benches/, where they are committed and where the card reads them, so
    `--card` rewrites the same card on a fresh clone."""
    au = authors_f1(a.bin)
    from ship_estimators import merges_line, slope
    benches = pathlib.Path("benches")
    fresh_path = benches / f"fresh-eval-{out.name}.json"
    evidence_path = benches / "one-world-evidence.json"
    world_csv = benches / f"world-calibration-{a.calibration_seed}-world-bundles.csv"
    paper_csv = benches / f"world-calibration-{a.calibration_seed}-paper-bundles.csv"
    t5_world = benches / f"world-calibration-town05-{a.calibration_seed}-world-bundles.csv"
    t5_paper = benches / f"world-calibration-town05-{a.calibration_seed}-paper-bundles.csv"
    if (run / "eval.json").exists():
        ev = json.loads((run / "eval.json").read_text())
        data = ev["se-ann"]["data"]
        fresh_path.write_text(json.dumps({
            "commands": [f"glad-collect --preset world --count {a.eval_count} --image-size {a.size} "
                         f"--seed 43 --out {data}"]
                        + [f"glad-train eval --estimator {out / h} --data {data} --json" for h in ("se-ann", "se-svm")],
            "precision": "f16 heads", **ev}, indent=1) + "\n")
    if all((run / f"evidence-{n}.json").exists() for n in ("world", "paper", "paper-bundles")):
        evidence_path.write_text(json.dumps(
            {k: json.loads((run / f"evidence-{n}.json").read_text())
             for k, n in (("world", "world"), ("paper", "paper"), ("paper_bundles", "paper-bundles"))},
            indent=1) + "\n")
    for src, dst in ((samples, world_csv), (run / f"calibration-{a.calibration_seed}-paper-bundles.csv", paper_csv)):
        if src.exists():
            shutil.copy(src, dst)

    pts = json.loads((out / "f1" / "curves.json").read_text())["points"]
    fresh = json.loads(fresh_path.read_text())
    evidence = json.loads(evidence_path.read_text())
    world, paper = evidence["world"], evidence["paper"]
    report = json.loads((out / "world-calibration-report.json").read_text())
    by_kind = {c["provenance"]["kind"]: c for c in report["calibrations"]}
    prov = by_kind["se-ann"]["provenance"]
    manifest = {h: tomllib.loads((out / h / "estimator.toml").read_text()) for h in ("se-ann", "se-svm")}
    n, u, auc = merges_line(world_csv)
    _, _, base = merges_line(paper_csv)
    rows, curve_rows = [], []
    for h, name in (("se-ann", "SE-ANN"), ("se-svm", "SE-SVM"), ("ceiling", "ceiling (ground-truth affordances)")):
        cells = [six(pts, h, s) for s in ("same-road", "cross-road")]
        if h in fresh:
            extra = f"{fresh[h]['f1']:.3f} | **{auc[h]:.3f}** (paper-preset bundle: {base[h]:.3f})"
        else:
            extra = f" | {world['auc_on_world_merges']['affordances, trained on the dataset']:.3f}"
        rows.append(f"| {name} | {cells[0]['f1']:.3f} | {cells[1]['f1']:.3f} | {extra} |")
        for s in ("same-road", "cross-road"):
            curve_rows.append(f"| {h}, {s} | " + " | ".join(
                f"{p['f1']:.3f}" if (p := point_of(pts, h, s, k)) else "–" for k in range(1, 7)) + " |")
    slopes = [f"- {h}: {slope(by_kind[h])}" for h in ("se-ann", "se-svm")]
    town05 = town05_paragraph(a, out, t5_world, t5_paper)
    size = six(pts, "se-ann", "same-road")
    p0 = manifest["se-ann"]["provenance"]
    text = f"""# Estimators trained on the world's own merges, glad-town, 96 px

SE-ANN and SE-SVM trained on merges drawn from the world the full simulation drives, over the
encoder of `../glad-town-96px`. Shipped by `.venv/bin/python scripts/one_world_run.py`, which
writes this card from the committed files (`--card` rewrites it alone).

    glad plan --estimator checkpoints/{out.name}
    glad sim full --estimator checkpoints/{out.name} --trials 10

## Data

- Training set: `glad-collect --preset world --image-size {a.size}`, {world['dataset']['instances']:,} instances,
  seed 42: σ = 120 vehicles, worlds of a trip's age, egos driving the planner's motion layer,
  every merge labelled by the same function as the full simulation's; {world['dataset']['unsafe_share']:.3f} of the
  instances unsafe, {world['dataset']['weighted_unsafe_share']:.3f} weighted by `/weight`, the world's share. Split seed
  {p0['seed']}, {p0['train_len']:,} training / {p0['test_len']:,} test rows (same-road).
- Fresh set: {fresh['se-ann']['instances']:,} world-drawn instances of seed 43 (other episodes).
- The encoder is `../glad-town-96px`'s (`encoder.bpk` is a link to it), pretrained on
  paper-preset collections only, so it saw none of these instances.

## Recipe and commands

New heads over that encoder: SE-ANN {a.head_epochs} epochs and SE-SVM, on the features and the merge
direction, same-road split, seed 42; the heads in half precision (F1 on the fresh set unchanged
at three decimals). Run by:

    mkdir -p runs/bin && cargo build --release --workspace --bins
    cp target/release/glad target/release/glad-collect target/release/glad-train runs/bin/
    .venv/bin/python scripts/one_world_run.py

whose steps are, in the binaries' own terms (`R` = `runs/one-world`, `E` =
`checkpoints/glad-town-96px/encoder.bpk`):

    glad-collect --preset world --count {a.count} --image-size {a.size} --seed 42 --out R/world-{a.size}.h5 --resume
    glad-train features --data R/world-{a.size}.h5 --encoder E --out R/features-world.h5 --resume
    glad-train export --features R/features-world.h5 --encoder E --out R/export --epochs {a.head_epochs}
    glad-train curves --features R/features-world.h5 --data R/world-{a.size}.h5 --out R/curves --epochs {a.head_epochs}
    glad-train ship --bundles R/export --out checkpoints/{out.name} --head-precision f16
    glad sim calibrate --estimator checkpoints/{out.name} --trials {prov['trips']} --seed {prov['seed']} --samples R/calibration-{prov['seed']}.csv

## F1 and ROC AUC

| head | F1 same-road | F1 cross-road | F1 fresh world-drawn | ROC AUC on the world's merges |
|---|---|---|---|---|
{chr(10).join(rows)}

F1 (unsafe) at 6/6 of D_train on the world-drawn set, test rows {size['test_len']} same-road /
{six(pts, 'se-ann', 'cross-road')['test_len']} cross-road (`f1/curves.csv`); on the fresh set by `glad-train eval`
(`{fresh_path}`). The authors' F1, on their own forced-merge data: SE-ANN {au['se-ann'][0]} /
{au['se-ann'][1]}, SE-SVM {au['se-svm'][0]} / {au['se-svm'][1]}. ROC AUC on the {n} merges ({u} unsafe) of {prov['trips']} calibration trips of
a fresh seed ({prov['seed']}: neither the heads nor any shipped calibration saw them), the Mann–Whitney
statistic of `p_unsafe` in `{world_csv}`; beside each, the paper-preset
bundle's on the same merges (`{paper_csv}`). The ceiling row is
gradient-boosted trees on the ten ground-truth affordances and the side, trained on the
world-drawn set (`scripts/world_merges.py`, `{evidence_path}`). TMPUD's 5 m rule
ranks the same merges at {auc['tmpud']:.3f}.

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

Licence: MIT OR Apache-2.0, as the code.
"""
    (out / "README.md").write_text(text)
    sh(a.bin / "glad-train", "checksums", out)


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
