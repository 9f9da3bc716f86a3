"""Why the shipped estimators rank the world's own merges weakly: the merges of a world calibration
(`glad sim calibrate --samples CSV`) beside the dataset's forced merges, on the ground truth both
record (the ego's ten affordances as the merge begins, the IM's newest frame) and on what made a
merge unsafe (a contact or a body gap under 1 m, and when).

It scores, on the world's merges, each estimator's raw P(unsafe), TMPUD's rule (the nearest
target-lane gap), a gradient-boosted classifier of the affordances trained on the dataset (what a
perfect encoder with the dataset's labels would do; its AUC on fresh dataset instances beside it),
the same classifier fitted on the world's merges themselves (out of fold: trips of one parity
scored by a fit on the other) and the merge's identity (its out-of-fold unsafe share). ROC AUC
throughout: the world's merges are 3 % unsafe, where F1 says little.

It also asks whether the dataset is drawn from the world at all: a classifier told to separate the
dataset's instances from the world's merges on their affordances (out of fold), each instance of a
world-drawn dataset weighted by its sampling weight (`/weight`), scores ROC AUC 0.5 when the two
cannot be told apart.

Usage: .venv/bin/python scripts/world_merges.py --samples runs/perception-run/ship-s5/world-calibration.csv \
           --dataset runs/perception-run/scored-96.h5 --fresh runs/perception-run/eval-96.h5 \
           [--png docs/img/world-merges.png] [--json out.json]
"""

import argparse
import json
import pathlib
import tomllib

import h5py
import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.metrics import roc_auc_score, roc_curve

from perception_steps import read_samples



class Layout:
    """What the dataset's attributes say about its affordances: their names in column order (the
    world's CSV has a column of each name; `side` follows them in X), the gap written when no
    vehicle is in range (the world's perception range) and the lane change's duration."""

    def __init__(self, names, no_vehicle_gap_m, merge_duration_s):
        self.names = names
        self.no_vehicle_gap_m = no_vehicle_gap_m
        self.merge_duration_s = merge_duration_s

    def col(self, name):
        return self.names.index(name)

    def without(self, *names):
        """The columns of X but those named."""
        drop = {self.col(n) for n in names}
        return [i for i in range(len(self.names) + 1) if i not in drop]



def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--samples", required=True, type=pathlib.Path)
    p.add_argument("--dataset", required=True, type=pathlib.Path,
                   help="the dataset the heads were trained on (its instances train the classifier)")
    p.add_argument("--fresh", type=pathlib.Path, help="fresh dataset instances, for the classifier's own AUC")
    p.add_argument("--png", type=pathlib.Path)
    p.add_argument("--json", type=pathlib.Path)
    p.add_argument("--seed", type=int, default=42)
    return p.parse_args()


NUMERIC = ["trip", "from", "to", "side", "p_unsafe", "unsafe", "min_gap_m", "closest_after_s",
           "watched_s"]


def read_world(path, layout):
    first, rows = read_samples(path)
    if not rows or "side" not in rows[0]:
        raise SystemExit(f"{path}: no affordance columns (written by an older glad sim calibrate)")
    missing = [a for a in layout.names if a not in rows[0]]
    if missing:
        raise SystemExit(f"{path}: no column for the dataset's affordances {', '.join(missing)}")
    for n, r in enumerate(rows, start=3):
        if None in r or any(v is None for v in r.values()):
            fields = sum(v is not None for k, v in r.items() if k is not None) + len(r.get(None, []))
            raise SystemExit(f"{path}: line {n}: {fields} fields where the header has "
                             f"{len(r) - (None in r)} (a truncated or damaged file)")
        try:
            for k in NUMERIC + layout.names + ([] if r["contact_after_s"] == "" else ["contact_after_s"]):
                if not np.isfinite(float(r[k])):
                    raise ValueError(f"{k} = {r[k]}")
        except ValueError as e:
            raise SystemExit(f"{path}: line {n}: not a number where one is expected ({e})")
    kinds = sorted({r["estimator"] for r in rows})
    by_kind = {k: [r for r in rows if r["estimator"] == k] for k in kinds}
    base = by_kind[kinds[0]]
    for k in kinds:
        if [(r["trip"], r["from"], r["to"]) for r in by_kind[k]] != [(r["trip"], r["from"], r["to"]) for r in base]:
            raise SystemExit(f"{path}: the estimators' rows are not of the same merges")
    w = {
        "trip": np.array([int(r["trip"]) for r in base]),
        "lanes": [(r["from"], r["to"]) for r in base],
        "X": np.array([[float(r[a]) for a in layout.names] + [float(r["side"])] for r in base]),
        "y": np.array([int(r["unsafe"]) for r in base]),
        "contact": np.array([r["contact_after_s"] != "" for r in base]),
        "event_s": np.array([float(r["contact_after_s"] or r["closest_after_s"]) for r in base]),
        "p": {k: np.array([float(r["p_unsafe"]) for r in by_kind[k]]) for k in kinds},
        "run": first.strip(),
    }
    return w


def read_layout(path):
    """The affordance layout a dataset's attributes record (`affordance_names`, and the world and
    trial settings of `config`)."""
    try:
        with h5py.File(path, "r") as f:
            names = f.attrs["affordance_names"]
            config = tomllib.loads(as_text(f.attrs["config"]))
    except (OSError, KeyError, ValueError, tomllib.TOMLDecodeError) as e:
        raise SystemExit(f"{path}: cannot read as a glad IM dataset: {e}")
    names = as_text(names).split(",")
    try:
        return Layout(names, float(config["world"]["perception_range_m"]),
                      float(config["trial"]["merge_duration_s"]))
    except (KeyError, TypeError, ValueError) as e:
        raise SystemExit(f"{path}: its config attribute lacks {e}")


def as_text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def read_dataset(path, layout):
    """The dataset's affordances as each merge begins (with its side), labels, gaps, contacts and
    sampling weights (1 for every trial)."""
    if read_layout(path).names != layout.names:
        raise SystemExit(f"{path}: its affordances differ from the training dataset's")
    try:
        with h5py.File(path, "r") as f:
            aff = f["affordance"][:, -1, :]  # the newest frame: the moment the merge begins
            X = np.concatenate([aff, f["behavior"][:][:, None]], 1).astype(np.float64)
            source = f.attrs["source"].decode() if "source" in f.attrs else "trials"
            if source == "world" and "weight" not in f:
                raise SystemExit(f"{path}: a world-drawn dataset without /weight (damaged, or not written by glad-collect)")
            weight = f["weight"][:].astype(np.float64) if source == "world" else np.ones(len(X))
            if not (np.all(np.isfinite(weight)) and np.all(weight > 0)):
                raise SystemExit(f"{path}: /weight holds a weight that is not finite and above 0")
            return (X, f["label"][:].astype(int), f["min_gap"][:], f["collision"][:].astype(bool),
                    weight)
    except (OSError, KeyError, ValueError, IndexError) as e:
        raise SystemExit(f"{path}: cannot read as a glad IM dataset: {e}")


def domain_auc(Xd, wd, Xw, seed, folds=5):
    """ROC AUC of a classifier separating the dataset's instances (weighted by `wd`) from the
    world's merges (weight 1) on their affordances, out of fold; each side's weights are scaled to
    the same total, so that neither wins by its size."""
    X = np.concatenate([Xd, Xw])
    y = np.concatenate([np.ones(len(Xd)), np.zeros(len(Xw))])
    w = np.concatenate([wd * len(Xw) / wd.sum(), np.ones(len(Xw))])
    fold = np.random.default_rng(seed).permutation(len(X)) % folds
    p = np.zeros(len(X))
    for k in range(folds):
        m = model(seed).fit(X[fold != k], y[fold != k], sample_weight=w[fold != k])
        p[fold == k] = m.predict_proba(X[fold == k])[:, 1]
    return float(roc_auc_score(y, p, sample_weight=w))


def model(seed):
    return HistGradientBoostingClassifier(max_iter=300, learning_rate=0.05, random_state=seed)


def nearest_target_gap(X, layout):
    return np.minimum(X[:, layout.col("target_ahead_gap_m")], X[:, layout.col("target_behind_gap_m")])


def occupied(X, metres, layout):
    return float(np.mean(nearest_target_gap(X, layout) < metres))


def main():
    a = parse()
    lay = read_layout(a.dataset)
    w = read_world(a.samples, lay)
    Xd, yd, dgap, dcoll, wd = read_dataset(a.dataset, lay)
    far = lay.no_vehicle_gap_m
    own_ahead, target_ahead = lay.col("own_ahead_gap_m"), lay.col("target_ahead_gap_m")
    pose = ("lateral_offset_m", "relative_yaw_rad")
    no_pose = lay.without(*pose)
    no_pose_own = lay.without(*pose, "own_ahead_gap_m", "own_ahead_rel_speed_mps")
    y = w["y"]
    if y.sum() == 0 or y.sum() == len(y):
        raise SystemExit(f"{a.samples}: needs safe and unsafe merges to rank (has {y.sum()} unsafe of {len(y)})")

    scores = {f"{k} raw P(unsafe)": p for k, p in w["p"].items()}
    scores["TMPUD rule: −nearest target-lane gap"] = -nearest_target_gap(w["X"], lay)
    gb = model(a.seed).fit(Xd, yd)
    scores["affordances, trained on the dataset"] = gb.predict_proba(w["X"])[:, 1]
    oof = np.zeros(len(y))
    for parity in (0, 1):
        fit = w["trip"] % 2 != parity
        m = model(a.seed).fit(w["X"][fit], y[fit])
        oof[~fit] = m.predict_proba(w["X"][~fit])[:, 1]
    scores["affordances, fitted on the world (out of fold)"] = oof
    share = np.zeros(len(y))
    prior = y.mean()
    for i, (lanes, t) in enumerate(zip(w["lanes"], w["trip"])):
        other = np.array([l == lanes and tt % 2 != t % 2 for l, tt in zip(w["lanes"], w["trip"])])
        share[i] = (y[other].sum() + 5 * prior) / (other.sum() + 5)
    scores["merge identity (out-of-fold unsafe share)"] = share
    auc = {k: float(roc_auc_score(y, s)) for k, s in scores.items()}

    out = {
        "samples": str(a.samples),
        "run": w["run"],
        "world": {
            "merges": int(len(y)), "unsafe": int(y.sum()), "unsafe_share": float(y.mean()),
            "unsafe_with_contact": int((w["contact"] & (y == 1)).sum()),
            "unsafe_event_after_merge_duration": int(((w["event_s"] > lay.merge_duration_s) & (y == 1)).sum()),
            "unsafe_event_median_s": float(np.median(w["event_s"][y == 1])),
            "target_lane_vehicle_within_10m": occupied(w["X"], 10.0, lay),
            "target_lane_vehicle_within_60m": occupied(w["X"], far, lay),
            "own_ahead_within_60m": float(np.mean(w["X"][:, own_ahead] < far)),
            "target_ahead_within_60m": float(np.mean(w["X"][:, target_ahead] < far)),
            "unsafe_with_target_lane_empty_60m": int(((nearest_target_gap(w["X"], lay) >= far) & (y == 1)).sum()),
        },
        "dataset": {
            "file": str(a.dataset), "instances": int(len(yd)), "unsafe_share": float(yd.mean()),
            "unsafe_with_contact": int((dcoll & (yd == 1)).sum()),
            "target_lane_vehicle_within_10m": occupied(Xd, 10.0, lay),
            "target_lane_vehicle_within_60m": occupied(Xd, far, lay),
            "weighted_unsafe_share": float(np.average(yd, weights=wd)),
            "domain_auc_vs_world_merges": domain_auc(Xd, wd, w["X"], a.seed),
            # What tells them apart: the AUC without the ego's pose (lateral offset, relative yaw),
            # and without the pose and the own lane ahead; how often a vehicle is ahead within 60 m.
            "domain_auc_without_pose": domain_auc(Xd[:, no_pose], wd, w["X"][:, no_pose], a.seed),
            "domain_auc_without_pose_and_own_ahead": domain_auc(Xd[:, no_pose_own], wd, w["X"][:, no_pose_own], a.seed),
            "weighted_own_ahead_within_60m": float(np.average(Xd[:, own_ahead] < far, weights=wd)),
            "weighted_target_ahead_within_60m": float(np.average(Xd[:, target_ahead] < far, weights=wd)),
        },
        "auc_on_world_merges": auc,
    }
    if a.fresh:
        Xf, yf, _, _, _ = read_dataset(a.fresh, lay)
        out["dataset"]["classifier_auc_on_fresh"] = float(roc_auc_score(yf, gb.predict_proba(Xf)[:, 1]))
        out["dataset"]["fresh_file"] = str(a.fresh)
        out["dataset"]["fresh_instances"] = int(len(yf))
    print(json.dumps(out, indent=2))
    if a.json:
        a.json.write_text(json.dumps(out, indent=2) + "\n")
    if a.png:
        draw(a.png, w, Xd, yd, scores, auc, lay)


def draw(png, w, Xd, yd, scores, auc, lay):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    y = w["y"]
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    for k, s in scores.items():
        fpr, tpr, _ = roc_curve(y, s)
        ax[0].plot(fpr, tpr, label=f"{k}: {auc[k]:.2f}")
    ax[0].plot([0, 1], [0, 1], color="grey", lw=0.8, ls=":")
    ax[0].set(title=f"ROC on the world's merges ({len(y)}, {y.sum()} unsafe)",
              xlabel="false positive rate", ylabel="true positive rate")
    ax[0].legend(fontsize=7, loc="lower right")
    bins = np.arange(0, 10.5, 0.5)
    ax[1].hist(w["event_s"][y == 1], bins=bins, color="tab:red")
    ax[1].axvline(lay.merge_duration_s, color="k", ls="--", lw=1)
    ax[1].text(lay.merge_duration_s + 0.1, ax[1].get_ylim()[1] * 0.9, "lane change over", fontsize=8)
    ax[1].set(title="unsafe world merges: when it happened",
              xlabel="s from the merge's beginning (contact, else smallest gap)", ylabel="merges")
    gbins = np.linspace(0, lay.no_vehicle_gap_m, 25)
    for X, lab, name, c in [(Xd, yd, "dataset", "tab:blue"), (w["X"], y, "world", "tab:orange")]:
        g = nearest_target_gap(X, lay)
        ax[2].hist(g[lab == 0], bins=gbins, density=True, histtype="step", color=c, label=f"{name}, safe")
        ax[2].hist(g[lab == 1], bins=gbins, density=True, histtype="step", color=c, ls="--",
                   label=f"{name}, unsafe")
    ax[2].set(title="nearest vehicle in the target lane as the merge begins",
              xlabel="body gap (m; 60 = none within 60 m)", ylabel="density")
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
