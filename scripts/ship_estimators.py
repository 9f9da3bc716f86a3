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
  calibrate   `glad sim calibrate` on the shipped bundles (CALIBRATION_TRIPS trips of
              CALIBRATION_SEED), its merges kept in SAMPLES (benches/, committed); when SAMPLES is
              there already the fit is redone from its merges (`--refit`) instead of driving
  curves      the learning curves 1/6 … 6/6 of both heads and the ceiling, both splits
  fixture     FIXTURE_COUNT IMs (a collection of their own) and each head's P(unsafe) on them,
              which `trainer/tests/shipped.rs` checks the shipped bundles against
  readme      OUT/README.md, the model card, from the committed files the steps above wrote
              (OUT/f1/curves.json, OUT/world-calibration-report.json, benches/fresh-eval-NAME.json,
              the calibration merges in benches/), then SHA256SUMS again over everything;
              `--card` does only this step

The heads ship in f32 but for SE-SVM's support vectors, in 8 bits (`--svm-support q8`: a quarter
of the bytes). `--reship` ships OUT again from itself (a copy kept in runs/reship-NAME/before,
for a checkout without the run): the ship, eval, calibrate (driven again: the heads changed),
fixture and readme steps, the learning curves carried over.

Usage:
  python3 scripts/ship_estimators.py --stage K [--run runs/perception-run]
      [--out checkpoints/glad-town-96px] [--bin runs/bin] [--tools <cargo's target directory>/debug]
--bin holds the fast trainer of the run (export, curves); --tools the binaries of this checkout
(ship, eval, calibrate, the fixture), whose dataset and bundle formats the repository carries.
"""

import argparse
import json
import math
import pathlib
import shutil
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import authors_f1, cargo_bin, point, sh, step  # noqa: E402

HEADS = ["se-ann", "se-svm"]


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--run", default="runs/perception-run", type=pathlib.Path)
    p.add_argument("--stage", required=True, type=int)
    p.add_argument("--out", default="checkpoints/glad-town-96px", type=pathlib.Path)
    p.add_argument("--bin", default="runs/bin", type=pathlib.Path)
    p.add_argument("--tools", default=None, type=pathlib.Path,
                   help="glad-train ship/checksums/eval (default: cargo's target directory's debug/)")
    p.add_argument("--size", default=96, type=int)
    p.add_argument("--head-epochs", default=20, type=int)
    p.add_argument("--eval-count", default=1000, type=int)
    p.add_argument("--eval-seed", default=9007, type=int)
    p.add_argument("--calibration-trips", default=300, type=int,
                   help="calibration trips: about 3 merges each, 4.5 %% of them unsafe")
    p.add_argument("--calibration-seed", default=11, type=int)
    p.add_argument("--samples", default=pathlib.Path("benches/world-calibration-11-paper-bundles.csv"),
                   type=pathlib.Path, help="the calibration's merges (refitted from when present)")
    p.add_argument("--town05-samples",
                   default=pathlib.Path("benches/world-calibration-town05-11-paper-bundles.csv"),
                   type=pathlib.Path, help="Town05's calibration merges of these bundles, for the card")
    p.add_argument("--card", action="store_true",
                   help="only rewrite OUT/README.md (and SHA256SUMS) from the committed files")
    p.add_argument("--reship", action="store_true",
                   help="ship OUT again from itself (today's ship options), redoing eval, calibrate and the fixture")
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
    a.tools = a.tools or cargo_bin()
    k = a.stage
    if a.card:
        write_card(a, k)
        return
    if a.reship:
        work = pathlib.Path("runs") / f"reship-{a.out.name}"
        (work / "steps").mkdir(parents=True, exist_ok=True)
        export = work / "before"

        def keep():
            if export.exists():
                shutil.rmtree(export)
            shutil.copytree(a.out, export)
        step(work, "keep", keep)
        eval_set = work / f"eval-{a.size}.h5"
    else:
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
        eval_set = a.run / f"eval-{a.size}.h5"
    step(work, "ship", lambda: sh(a.tools / "glad-train", "ship", "--bundles", export, "--out", a.out,
                                  "--svm-support", "q8"))

    step(work, "collect-eval", lambda: sh(
        a.bin / "glad-collect", "--preset", "paper", "--count", a.eval_count, "--image-size", a.size,
        "--seed", a.eval_seed, "--out", eval_set, "--resume"))
    scores_path = work / "eval.json"
    fresh_path = fresh_eval_path(a.out)

    def evaluate():
        scores, full = {}, {}
        for h in HEADS:
            scores[f"exported {h}"] = eval_f1(a.tools, export / h, eval_set)
            full[h] = eval_json(a.tools, a.out / h, eval_set)
            scores[f"shipped {h}"] = full[h]["f1"]
        worst = max(abs(scores[f"exported {h}"] - scores[f"shipped {h}"]) for h in HEADS)
        scores["precision"] = "f16"
        if worst > 0.002 and not a.reship:
            print(f"== half precision moves F1 by {worst:.4f}: shipping the encoder in f32", flush=True)
            sh(a.tools / "glad-train", "ship", "--bundles", export, "--out", a.out, "--precision", "f32",
               "--svm-support", "q8")
            for h in HEADS:
                full[h] = eval_json(a.tools, a.out / h, eval_set)
                scores[f"shipped {h}"] = full[h]["f1"]
            scores["precision"] = "f32"
        scores_path.write_text(json.dumps(scores, indent=1) + "\n")
        fresh_path.write_text(json.dumps({
            "commands": [f"glad-collect --preset paper --count {a.eval_count} --image-size {a.size} "
                         f"--seed {a.eval_seed} --out {eval_set}"]
                        + [f"glad-train eval --estimator {a.out / h} --data {eval_set} --json" for h in HEADS],
            "precision": scores["precision"],
            "heads": "f32, SE-SVM's support vectors in 8 bits",
            # Reshipped: "exported" is the directory as it was before (f32 support vectors).
            ("f1_before_reship" if a.reship else "exported_f1"): {h: scores[f"exported {h}"] for h in HEADS},
            **full}, indent=1) + "\n")
    step(work, "eval", evaluate)
    scores = json.loads(scores_path.read_text())

    report = a.out / "world-calibration-report.json"

    def calibrate():
        if a.reship:
            a.samples.unlink(missing_ok=True)
        refit = ["--refit"] if a.samples.exists() else []
        out = sh_json(a.tools / "glad", "sim", "calibrate", "--estimator", a.out, "--trials",
                      a.calibration_trips, "--seed", a.calibration_seed, "--png",
                      a.out / "world-calibration.png", "--samples", a.samples, *refit, "--json")
        report.write_text(json.dumps(out, indent=1) + "\n")
    step(work, "calibrate", calibrate)

    curves = export / "f1" if a.reship else work / "curves"
    if not a.reship:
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

    write_card(a, k)


def eval_json(tools, bundle, data):
    """`glad-train eval --json` of one bundle on one dataset."""
    return sh_json(tools / "glad-train", "eval", "--estimator", bundle, "--data", data, "--json")


def fresh_eval_path(out):
    """Where the shipped bundles' scores on fresh data are committed."""
    return pathlib.Path("benches") / f"fresh-eval-{out.name}.json"


def read_samples(path):
    """The merges of a `glad sim calibrate --samples` file: the run line, and for each estimator
    its (P(unsafe), unsafe) per merge, with TMPUD's rule as the estimator "tmpud" (the nearest
    target-lane gap, smaller is riskier)."""
    import csv
    lines = path.read_text().splitlines()
    rows = list(csv.DictReader(lines[1:]))
    out = {}
    for r in rows:
        out.setdefault(r["estimator"], []).append((float(r["p_unsafe"]), r["unsafe"] == "1"))
    first = rows[0]["estimator"]
    out["tmpud"] = [(-min(float(r["target_ahead_gap_m"]), float(r["target_behind_gap_m"])), r["unsafe"] == "1")
                    for r in rows if r["estimator"] == first]
    return lines[0], out


def auc(scored):
    """ROC AUC: the Mann–Whitney statistic of the scores against the outcome, ties counted half."""
    pos = sorted(s for s, y in scored if y)
    neg = sorted(s for s, y in scored if not y)
    wins = 0.0
    for p in pos:
        wins += sum(1.0 if p > n else 0.5 if p == n else 0.0 for n in neg)
    return wins / (len(pos) * len(neg))


def merges_line(path):
    """'N merges (U unsafe)' and each ranking's ROC AUC on a samples file."""
    _, by = read_samples(path)
    y = [u for _, u in by["tmpud"]]
    return len(y), sum(y), {k: auc(v) for k, v in by.items()}


def slope(c):
    """A calibration's fit in words: the Platt fit with its slope's standard error, and what the
    bundle prices merges by."""
    fit = c.get("platt_fit", c["platt"])
    if c["model"] == "platt":
        p = c["platt"]
        return (f"P = σ({p['a']:.3f} · logit p {p['b']:+.3f}), slope {p['a']:.3f} ± {p['a_se']:.3f}, "
                f"confirmed; out-of-fold Brier {c['platt_out_of_fold']['brier']:.4f} against the "
                f"constant's {c['constant_out_of_fold']['brier']:.4f}")
    share = 1 / (1 + math.exp(-c["platt"]["b"]))
    return (f"slope {fit['a']:.3f} ± {fit['a_se']:.3f}, not confirmed (under twice its standard "
            f"error): every merge at the smoothed share {share:.3f}")


def write_card(a, k):
    """OUT/README.md from the committed files, then SHA256SUMS again (the card is listed)."""
    (a.out / "README.md").write_text(readme(a, k))
    sh(a.tools / "glad-train", "checksums", a.out)


def readme(a, k):
    """The shipped directory's model card: data, recipe, commands, F1 on both splits and on fresh
    data, ROC AUC and calibration on the world's merges, checksums, licence."""
    import tomllib
    authors = authors_f1(a.tools)
    pts = json.loads((a.out / "f1" / "curves.json").read_text())["points"]
    cal = json.loads((a.out / "world-calibration-report.json").read_text())
    fresh = json.loads(fresh_eval_path(a.out).read_text())
    table = pathlib.Path("benches/perception_run.tsv")
    settings = dict(kv.split("=", 1) for kv in table.read_text().splitlines()[0].lstrip("# ").split())
    stage = next(r for r in csv_rows(table) if r["stage"] == str(k))
    manifest = {h: tomllib.loads((a.out / h / "estimator.toml").read_text()) for h in HEADS}
    test_cal = {h: json.loads((a.out / h / "calibration.json").read_text()) for h in HEADS}
    rows = []
    for h in HEADS + ["ceiling"]:
        for s in ["same-road", "cross-road"]:
            cells = []
            for sixth in range(1, 7):
                p = point(pts, h, s, sixth)
                cells.append(f"{p['f1']:.3f}" if p else "–")
            rows.append(f"| {h}, {s} | " + " | ".join(cells) + " |")
    six = lambda h, s: point(pts, h, s, 6)
    n, u, aucs = merges_line(a.samples)
    t5 = merges_line(a.town05_samples) if a.town05_samples.exists() else None
    by_kind = {c["provenance"]["kind"]: c for c in cal["calibrations"]}
    prov = by_kind[HEADS[0]]["provenance"]
    gap = by_kind[HEADS[0]]["target_lane_gap"]
    name = a.out.name
    town05 = "" if t5 is None else (
        f"\nOn CARLA's Town05, which no head saw, the {t5[0]} merges ({t5[1]} unsafe) of 300 Town05\n"
        f"calibration trips (seed 11): {t5[2]['se-ann']:.3f} and {t5[2]['se-svm']:.3f}, TMPUD's rule "
        f"{t5[2]['tmpud']:.3f}\n(`{a.town05_samples}`).")
    return f"""# Trained estimators for glad-town, 96 px

SE-ANN and SE-SVM sharing one encoder (`encoder.bpk`, {fresh['precision']}; heads {fresh.get('heads', 'f32')}), trained on the paper preset (the
authors' collection rule: one forced merge into an occupied lane an instance). They
are stage {k} of the long perception run (`benches/perception_run.tsv`), shipped by
`python3 scripts/ship_estimators.py --stage {k}`, which writes this card from the committed files
(`--card` rewrites it alone).

    glad plan --estimator checkpoints/{name}
    glad sim abstract --estimator checkpoints/{name} --trials 200
    glad sim full --estimator checkpoints/{name} --trials 10
    glad-train eval --estimator checkpoints/{name}/se-ann --data DATASET_96PX.h5

## Data

- Scored set, the heads' training and test rows: {int(settings['scored']):,} instances of the
  {settings['preset']} preset at {settings['size']} px, collection seed {settings['seed']}; split seed {manifest['se-ann']['provenance']['seed']},
  {manifest['se-ann']['provenance']['train_len']:,} training / {manifest['se-ann']['provenance']['test_len']:,} test rows (same-road).
- Pretraining set, the encoder's alone: {int(settings['pretrain']):,} instances, seed {settings['pretrain_seed']};
  the {int(stage['pretrain_rows']):,} outside the scored set's instances and cross-road test roads
  are used (`glad-train pretrain --held-out`): leak-free.
- Fresh set: {fresh['se-ann']['instances']:,} instances, seed {a.eval_seed}, seen by neither the encoder nor
  the heads.

## Recipe and commands

Encoder: ResNet-18 trunk per camera, pretrained {stage['epochs']} epochs ({int(stage['instance_epochs']):,}
instance-epochs, batch {settings['batch']}) on segmentation and the affordances, the merge direction
given to the affordance head (`--affordance-direction`, objective `{settings['objective']}`).
Heads: on the 2,048 features and the merge direction; SE-ANN {a.head_epochs} epochs, SE-SVM an RBF
SVM with Platt probabilities. Run by (docs/training.md, "The settings behind the published
table", lists each command it runs):

    . scripts/tch-env.sh && cargo build --release -p collector -p trainer --features trainer/tch
    mkdir -p runs/bin && cp target/release/glad-collect target/release/glad-train runs/bin/
    OMP_NUM_THREADS=2 python3 scripts/perception_run.py --bin runs/bin --stop-after-stage {k}
    python3 scripts/ship_estimators.py --stage {k}

## F1

F1 (unsafe) at 6/6 of D_train, test rows
{six('se-ann', 'same-road')['test_len']} same-road / {six('se-ann', 'cross-road')['test_len']} cross-road:

| head | same-road | cross-road | the authors |
|---|---|---|---|
| SE-ANN | {six('se-ann', 'same-road')['f1']:.3f} | {six('se-ann', 'cross-road')['f1']:.3f} | {authors['se-ann'][0]} / {authors['se-ann'][1]} |
| SE-SVM | {six('se-svm', 'same-road')['f1']:.3f} | {six('se-svm', 'cross-road')['f1']:.3f} | {authors['se-svm'][0]} / {authors['se-svm'][1]} |
| ceiling (ground-truth affordances) | {six('ceiling', 'same-road')['f1']:.3f} | {six('ceiling', 'cross-road')['f1']:.3f} | |

The learning curves (`f1/curves.csv`, `f1/f1-curves.png`), 1/6 … 6/6:

| head, split | 1/6 | 2/6 | 3/6 | 4/6 | 5/6 | 6/6 |
|---|---|---|---|---|---|---|
{chr(10).join(rows)}

F1 on the fresh set ({fresh['se-ann']['instances']} instances, `glad-train eval`; the commands and the
output in `{fresh_eval_path(a.out)}`): SE-ANN {fresh['se-ann']['f1']:.3f}, SE-SVM {fresh['se-svm']['f1']:.3f}.
On the same-road test split their P(unsafe) has Brier {test_cal['se-ann']['brier']:.3f} and ECE {test_cal['se-ann']['ece']:.3f}
(SE-ANN), Brier {test_cal['se-svm']['brier']:.3f} and ECE {test_cal['se-svm']['ece']:.3f} (SE-SVM) (`calibration.json`,
`reliability.png`).

## On the world's merges

ROC AUC on the {n} merges ({u} unsafe) of {prov['trips']} calibration trips of glad-town (seed
{prov['seed']}, {prov['vehicles']} vehicles): SE-ANN {aucs['se-ann']:.3f}, SE-SVM {aucs['se-svm']:.3f}, TMPUD's {gap['gap_m']:g} m rule
{aucs['tmpud']:.3f} (`{a.samples}`).{town05}

Each head carries its `world-calibration.json`, fitted on those merges by `glad sim
calibrate --trials {prov['trips']} --seed {prov['seed']} --samples {a.samples}`
(`--refit` when the file is there: the fit from the committed merges):

{chr(10).join(f"- {h}: {slope(by_kind[h])}" for h in HEADS)}

The files also keep the forecasts by which the planner prices a merge it has not looked at, and
TMPUD's rule on the same merges ({gap['flagged']} flagged, {gap['flagged_unsafe']} of them unsafe; {gap['cleared']} cleared,
{gap['cleared_unsafe']} unsafe). `world-calibration.png` and `world-calibration-report.json` are the report.

## Files

Every file is listed in `SHA256SUMS`, which loading checks (`sha256sum -c SHA256SUMS` checks it
too). SHA-256 of the weights:

    {manifest['se-ann']['encoder_sha256']}  encoder.bpk
    {by_kind['se-ann']['provenance']['head_sha256']}  se-ann/head.bpk
    {by_kind['se-svm']['provenance']['head_sha256']}  se-svm/head.bpk

`fixture/` holds {a.fixture_count} IMs (their own
collection, seed {a.fixture_seed}) and each head's P(unsafe) on them, which `trainer/tests/shipped.rs`
checks the bundles against. Left out to stay small: `weights.safetensors` (`glad-train export`
writes it).

Licence: MIT OR Apache-2.0, as the code.
"""


def csv_rows(path):
    """The rows of a `benches/` table (a `#` settings line, then tab-separated rows)."""
    import csv
    return list(csv.DictReader(path.read_text().splitlines()[1:], delimiter="\t"))


if __name__ == "__main__":
    main()
