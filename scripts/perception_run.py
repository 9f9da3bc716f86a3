"""The long perception run: the sweep's chosen recipe, pretrained in stages until F1 at 6/6 stops
improving, resumable on a new machine that has only the repository.

Every stage pretrains the encoder further on the pretraining set (collection seed SEED + 1000;
the scored set's instances and cross-road test roads held out: the leak-free protocol), then
extracts the features of the scored set (seed SEED, the sweep's) and scores SE-ANN and SE-SVM at
6/6 of D_train on both splits, beside the perception ceiling. Stage k ends at k · EPOCHS epochs up
to stage DOUBLE_AFTER, and each later stage doubles the epochs so far: F1 grows about linearly in
the logarithm of the budget, so stages of equal length would each add less, and a stopping rule
on the gain of a stage would stop a run that is still improving. Each finished stage is a row of
TABLE. After every epoch its checkpoint — the model in half precision and the training state,
enough to continue — replaces the one in CHECKPOINT (both committed to the repository), so a stage
longer than a session continues from its last epoch. The run stops when the mean SE-ANN F1 of the
two splits has not improved by MIN_GAIN over its best for PATIENCE stages, or after MAX_STAGES.

Resumable at two levels. On one machine every step leaves RUN/steps/NAME.done and is skipped when
it exists; pretraining itself resumes from its last epoch. On a new machine the datasets are
recollected (a collection is a pure function of its seed), the stages in TABLE are not rerun, and
pretraining continues from CHECKPOINT (its optimizer's moments start afresh). TABLE's header
records the settings; a table written with other settings is refused.

Usage:
  python3 scripts/perception_run.py [--run DIR] [--table TSV] [--checkpoint DIR] [--bin DIR]
      [--size 96] [--scored 6000] [--pretrain 15000] [--epochs 1] [--double-after 4]
      [--max-stages 12] [--objective aff-direction] [--stop-after-stage K]
      [--stop-after-epoch E] [--collect-only] [--markdown]
"""

import argparse
import csv
import json
import pathlib
import shutil
import subprocess
import sys
import tomllib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from perception_steps import authors_f1, backend, cargo_bin, point, read_table, sh, step, write_table  # noqa: E402

COLUMNS = [
    "stage", "epochs", "instance_epochs", "pretrain_rows", "size_px",
    "ann_same", "ann_cross", "ann_mean", "svm_same", "svm_cross", "svm_mean",
    "ceiling_same", "ceiling_cross", "test_same", "test_cross",
    "loss", "loss_segmentation", "loss_affordance", "pretrain_s", "backend",
]
# The recipes of the sweep (benches/perception_sweep.tsv), by arm name: pretrain's objective flags.
OBJECTIVES = {
    "base": [],
    "aff-direction": ["--affordance-direction"],
    "aff-x10": ["--affordance-weight", "10"],
    "aff-only": ["--segmentation-weight", "0"],
}
# The carried checkpoint's files (trainer/src/pretrain.rs: HALF_MODEL_FILE and the state).
CARRIED = ["model-f16.bpk", "state.toml"]


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--run", default="runs/perception-run", type=pathlib.Path)
    p.add_argument("--table", default="benches/perception_run.tsv", type=pathlib.Path)
    p.add_argument("--checkpoint", default="checkpoints/perception-run", type=pathlib.Path,
                   help="where the last finished stage's checkpoint is kept (committed)")
    p.add_argument("--bin", default=None, type=pathlib.Path,
                   help="the binaries (default: cargo's target directory's debug/)")
    p.add_argument("--size", default=96, type=int)
    p.add_argument("--scored", default=6000, type=int, help="scored instances (seed SEED)")
    p.add_argument("--pretrain", default=15000, type=int,
                   help="pretraining collection (seed SEED + 1000); the rows outside the scored "
                        "set's cross-road test roads are used")
    p.add_argument("--epochs", default=1, type=int,
                   help="pretraining epochs per stage up to stage DOUBLE_AFTER")
    p.add_argument("--double-after", default=4, type=int,
                   help="from the stage after this one, each stage doubles the epochs so far")
    p.add_argument("--max-stages", default=12, type=int)
    p.add_argument("--patience", default=2, type=int)
    p.add_argument("--min-gain", default=0.005, type=float)
    p.add_argument("--objective", default="aff-direction", choices=sorted(OBJECTIVES))
    p.add_argument("--head-epochs", default=20, type=int, help="SE-ANN epochs")
    p.add_argument("--batch", default=8, type=int)
    p.add_argument("--seed", default=7, type=int)
    p.add_argument("--preset", default="paper")
    p.add_argument("--stop-after-stage", default=None, type=int,
                   help="stop once this stage is finished (e.g. before a session ends)")
    p.add_argument("--stop-after-epoch", default=None, type=int,
                   help="stop once pretraining has finished (and carried) this epoch, even in "
                        "the middle of a stage")
    p.add_argument("--collect-only", action="store_true",
                   help="only collect the datasets (e.g. while the trainer builds)")
    p.add_argument("--markdown", action="store_true", help="only print TABLE as Markdown")
    a = p.parse_args()
    if a.epochs < 1 or a.double_after < 1:
        p.error("--epochs and --double-after must be at least 1")
    return a


def settings(a):
    """What every row of the table depends on, written in its header."""
    return (f"# scored={a.scored} preset={a.preset} seed={a.seed} pretrain={a.pretrain} "
            f"pretrain_seed={a.seed + 1000} size={a.size} objective={a.objective} "
            f"stage_epochs={a.epochs} double_after={a.double_after} batch={a.batch} "
            f"head_epochs={a.head_epochs}")


def stage_epochs(a, k):
    """The epochs pretrained by the end of stage k (0 before the first)."""
    if k <= a.double_after:
        return k * a.epochs
    return a.double_after * a.epochs * 2 ** (k - a.double_after)


class Stopped(Exception):
    """--stop-after-epoch reached in the middle of a stage."""












def datasets(a):
    scored = a.run / f"scored-{a.size}.h5"
    pretrain = a.run / f"pretrain-{a.size}.h5"
    for name, path, n, seed in [("scored", scored, a.scored, a.seed),
                                ("pretrain", pretrain, a.pretrain, a.seed + 1000)]:
        step(a.run, f"collect-{name}", lambda p=path, n=n, seed=seed: sh(
            a.bin / "glad-collect", "--preset", a.preset, "--count", n, "--image-size", a.size,
            "--seed", seed, "--out", p, "--resume"))
    return scored, pretrain


def restore_carried(a, pretrain_dir, done_stages):
    """On a machine without the run's checkpoints, puts the carried one back where pretraining
    resumes from (pretrain_dir/epoch-NNN): the last finished stage's, or an epoch of the stage
    after it."""
    state = a.checkpoint / "state.toml"
    if done_stages == 0 or not state.exists():
        return
    epochs = tomllib.loads(state.read_text())["epochs_done"]
    first, last = stage_epochs(a, done_stages), stage_epochs(a, done_stages + 1)
    if not first <= epochs <= last:
        sys.exit(f"error: {a.checkpoint} holds epoch {epochs}, but {a.table} ends at epoch "
                 f"{first} (stage {done_stages}; the next ends at {last}): commit them together")
    target = pretrain_dir / f"epoch-{epochs:03d}"
    if (target / "state.toml").exists():
        return
    target.mkdir(parents=True, exist_ok=True)
    for f in CARRIED:
        shutil.copy(a.checkpoint / f, target / f)
    print(f"== resuming from the carried checkpoint of epoch {epochs} ({a.checkpoint})", flush=True)


def last_epoch(pretrain_dir):
    """The last epoch whose checkpoint is in pretrain_dir (0 when none)."""
    done = [int(d.name[len("epoch-"):]) for d in pretrain_dir.glob("epoch-[0-9][0-9][0-9]")
            if (d / "state.toml").exists()]
    return max(done, default=0)


def carry(a, pretrain_dir, epochs):
    """Replaces the carried checkpoint with epoch `epochs`' (and the loss log beside it)."""
    src = pretrain_dir / f"epoch-{epochs:03d}"
    a.checkpoint.mkdir(parents=True, exist_ok=True)
    for f in CARRIED:
        tmp = a.checkpoint / (f + ".tmp")
        shutil.copy(src / f, tmp)
        tmp.replace(a.checkpoint / f)
    for f in ["loss.csv", "loss.png", "encoder.toml"]:
        if (pretrain_dir / f).exists():
            shutil.copy(pretrain_dir / f, a.checkpoint / f)




def run_stage(a, k, scored, pretrain):
    """Pretrains to stage k's epochs, one epoch at a time and each carried, then extracts and
    scores; returns the table row."""
    e = stage_epochs(a, k)
    pre = a.run / "pretrain"

    def pretrain_epoch(t):
        sh(a.bin / "glad-train", "pretrain", "--data", pretrain, "--held-out", scored,
           "--out", pre, "--epochs", t, "--batch", a.batch, "--seed", a.seed,
           *OBJECTIVES[a.objective], "--resume")
        carry(a, pre, t)

    def pretrain_stage():
        have = last_epoch(pre)
        if have > e:
            sys.exit(f"error: {pre} holds epoch {have}, past stage {k}'s {e}: "
                     f"it belongs to another run")
        for t in range(max(have, stage_epochs(a, k - 1)) + 1, e + 1):
            step(a.run, f"pretrain-e{t}", lambda t=t: pretrain_epoch(t))
            if a.stop_after_epoch is not None and t >= a.stop_after_epoch and t < e:
                raise Stopped(f"after epoch {t} (--stop-after-epoch), in stage {k}, which ends "
                              f"at epoch {e}; {a.checkpoint} holds it")
        if have == e:
            # Every epoch was already pretrained (and carried): the encoder of the last one.
            pretrain_epoch(e)
        shutil.copy(pre / "encoder.bpk", a.run / f"encoder-s{k}.bpk")
        shutil.copy(pre / "encoder.toml", a.run / f"encoder-s{k}.toml")
    step(a.run, f"pretrain-s{k}", pretrain_stage)
    # The stage's pretraining time on this machine: its epochs' steps (an epoch pretrained on
    # another machine before a move is not counted).
    secs = sum(float(f.read_text()) for t in range(stage_epochs(a, k - 1) + 1, e + 1)
               if (f := a.run / "steps" / f"pretrain-e{t}.done").exists())
    feats = a.run / f"features-s{k}.h5"
    step(a.run, f"features-s{k}", lambda: sh(
        a.bin / "glad-train", "features", "--data", scored, "--encoder", a.run / f"encoder-s{k}.bpk",
        "--out", feats, "--resume"))
    curves = a.run / f"curves-s{k}"
    step(a.run, f"curves-s{k}", lambda: sh(
        a.bin / "glad-train", "curves", "--features", feats, "--out", curves,
        "--epochs", a.head_epochs, "--sixths", 6))
    pts = json.loads((curves / "curves.json").read_text())["points"]
    f1 = {(h, s): point(pts, h, s) for h in ("se-ann", "se-svm", "ceiling")
          for s in ("same-road", "cross-road")}
    missing = [key for key, v in f1.items() if v is None]
    if missing:
        sys.exit(f"error: {curves}/curves.json lacks the 6/6 points {missing}")
    loss = list(csv.DictReader((pre / "loss.csv").read_text().splitlines()))[e - 1]
    rows = tomllib.loads((a.run / f"encoder-s{k}.toml").read_text())["instances"]
    get = lambda h, s: f1[h, s]["f1"]
    return {
        "stage": k, "epochs": e, "instance_epochs": rows * e, "pretrain_rows": rows,
        "size_px": a.size,
        "ann_same": f"{get('se-ann', 'same-road'):.4f}", "ann_cross": f"{get('se-ann', 'cross-road'):.4f}",
        "ann_mean": f"{(get('se-ann', 'same-road') + get('se-ann', 'cross-road')) / 2:.4f}",
        "svm_same": f"{get('se-svm', 'same-road'):.4f}", "svm_cross": f"{get('se-svm', 'cross-road'):.4f}",
        "svm_mean": f"{(get('se-svm', 'same-road') + get('se-svm', 'cross-road')) / 2:.4f}",
        "ceiling_same": f"{get('ceiling', 'same-road'):.4f}",
        "ceiling_cross": f"{get('ceiling', 'cross-road'):.4f}",
        "test_same": f1["se-ann", "same-road"]["test_len"],
        "test_cross": f1["se-ann", "cross-road"]["test_len"],
        "loss": loss["loss"], "loss_segmentation": loss["segmentation"],
        "loss_affordance": loss["affordance"], "pretrain_s": f"{secs:.0f}", "backend": backend(a.bin),
    }


def stopped(a, rows):
    """Whether the mean SE-ANN F1 has not gained MIN_GAIN over its best for PATIENCE stages."""
    if len(rows) >= a.max_stages:
        return "the last stage"
    means = [float(r["ann_mean"]) for r in rows]
    if len(means) <= a.patience:
        return None
    best_before = max(means[:-a.patience])
    if max(means[-a.patience:]) < best_before + a.min_gain:
        return f"no gain of {a.min_gain} over {best_before:.4f} in {a.patience} stages"
    return None


def seg(row):
    """The segmentation loss of a row, or a dash when the objective has none."""
    return f"{float(row['loss_segmentation']):.3f}" if row["loss_segmentation"] else "–"


def markdown(a, rows):
    authors = authors_f1(a.bin)
    out = [f"Settings: `{settings(a)[2:]}`", "",
           "| stage | epochs | instance-epochs | SE-ANN same / cross (mean) | SE-SVM same / cross (mean) "
           "| ceiling same / cross | test rows | loss (seg / aff) | pretrain s |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(
            f"| {r['stage']} | {r['epochs']} | {int(r['instance_epochs']):,} "
            f"| {r['ann_same']} / {r['ann_cross']} ({r['ann_mean']}) "
            f"| {r['svm_same']} / {r['svm_cross']} ({r['svm_mean']}) "
            f"| {r['ceiling_same']} / {r['ceiling_cross']} | {r['test_same']} / {r['test_cross']} "
            f"| {float(r['loss']):.3f} ({seg(r)} / {float(r['loss_affordance']):.4f}) "
            f"| {r['pretrain_s']} ({r['backend']}) |")
    out.append(f"| the authors | | | {authors['se-ann'][0]} / {authors['se-ann'][1]} "
               f"| {authors['se-svm'][0]} / {authors['se-svm'][1]} | | | | |")
    return "\n".join(out)


def main():
    a = parse()
    a.bin = a.bin or cargo_bin()
    rows = read_table(a.table, settings(a), COLUMNS)
    if a.markdown:
        print(markdown(a, rows))
        return
    (a.run / "steps").mkdir(parents=True, exist_ok=True)
    print(f"perception run: {a.run}, table {a.table}, checkpoint {a.checkpoint}; {settings(a)[2:]}",
          flush=True)
    scored, pretrain = datasets(a)
    if a.collect_only:
        return
    restore_carried(a, a.run / "pretrain", len(rows))
    while True:
        why = stopped(a, rows)
        if why:
            print(f"== stopped: {why}", flush=True)
            break
        k = len(rows) + 1
        try:
            row = run_stage(a, k, scored, pretrain)
        except Stopped as why:
            print(f"== stopped {why}", flush=True)
            return
        rows.append(row)
        write_table(a.table, settings(a), COLUMNS, rows)
        print(f"== stage {k}: SE-ANN {row['ann_same']} / {row['ann_cross']} (mean {row['ann_mean']}), "
              f"SE-SVM {row['svm_same']} / {row['svm_cross']}; written to {a.table} and {a.checkpoint}",
              flush=True)
        if (a.stop_after_stage is not None and k >= a.stop_after_stage) or (
                a.stop_after_epoch is not None and stage_epochs(a, k) >= a.stop_after_epoch):
            print(f"== stopped after stage {k} (--stop-after-stage)", flush=True)
            break
    print(markdown(a, rows))


if __name__ == "__main__":
    try:
        main()
    except subprocess.CalledProcessError as e:
        sys.exit(f"error: {' '.join(map(str, e.cmd))} exited with {e.returncode} (its message is above); "
                 f"rerun the same command to resume")
    except FileNotFoundError as e:
        sys.exit(f"error: {e.filename}: no such file (build the binaries into --bin, or check the run directory)")
    except (KeyError, json.JSONDecodeError, csv.Error, tomllib.TOMLDecodeError) as e:
        sys.exit(f"error: a step's output is incomplete or damaged ({e!r}); remove its step marker in RUN/steps and rerun")
