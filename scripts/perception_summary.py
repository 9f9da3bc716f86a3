"""The summary of a perception run (scripts/perception.sh): reads what its steps wrote and prints
RUN/summary.json's content — F1 / precision / recall per head, split and sixth, the ceiling, the
pretraining set, F1 at 6/6 against the pretraining budget, wall time per step — or, with --table, a
Markdown table of F1 at 6/6 beside the authors' values.

Usage: perception_summary.py [--table] RUN "EPOCH STAGES"
"""

import json
import pathlib
import sys
import tomllib



def curves(path):
    data = json.loads(path.read_text())
    return data


def point(points, head, split, sixths=6):
    for p in points:
        if p["head"] == head and p["split"] == split and p["sixths"] == sixths:
            return p
    return None


def summary(run, stages):
    out = {"run": str(run), "steps": {}, "stages": [], "heads": {}, "no_direction": {}}
    for f in sorted((run / "steps").glob("*.done")):
        out["steps"][f.stem] = float(f.read_text())
    for e in stages:
        rec = run / f"encoder-e{e}.toml"
        if not rec.exists():
            continue
        prov = tomllib.loads(rec.read_text())
        stage = {
            "epochs": e,
            "pretrain_instances": prov["instances"],
            "pretrain_roads": len(prov["roads"]),
            "instance_epochs": e * prov["instances"],
            "label_weight": prov.get("label_weight", 0.0),
            "pretrain_seconds": sum(
                v for k, v in out["steps"].items() if k.startswith("pretrain-e") and int(k[10:]) <= e
            ),
        }
        c = run / f"curves-e{e}" / "curves.json"
        if c.exists():
            pts = curves(c)["points"]
            for head in ("se-ann", "se-svm", "ceiling"):
                for split in ("same-road", "cross-road"):
                    p = point(pts, head, split)
                    if p:
                        stage[f"{head} {split}"] = round(p["f1"], 4)
        out["stages"].append(stage)
    last = stages[-1]
    c = run / f"curves-e{last}" / "curves.json"
    if c.exists():
        data = curves(c)
        out["input"] = data.get("input")
        for p in data["points"]:
            out["heads"].setdefault(p["head"], {}).setdefault(p["split"], []).append(
                {k: p[k] for k in ("sixths", "train_len", "test_len", "f1", "precision", "recall", "accuracy", "authors_f1")}
            )
    c = run / f"curves-e{last}-no-direction" / "curves.json"
    if c.exists():
        for p in curves(c)["points"]:
            if p["sixths"] == 6:
                out["no_direction"][f"{p['head']} {p['split']}"] = round(p["f1"], 4)
    bundles = {}
    for b in sorted((run / "bundles").glob("*/estimator.toml")):
        m = tomllib.loads(b.read_text())
        cal = json.loads((b.parent / "calibration.json").read_text())
        bundles[b.parent.name] = {
            "split": m["provenance"]["split"],
            "test_len": m["provenance"]["test_len"],
            "f1": m["metrics"]["f1"],
            "precision": m["metrics"]["precision"],
            "recall": m["metrics"]["recall"],
            "direction_input": m.get("direction_input", False),
            "brier": cal["brier"],
            "ece": cal["ece"],
        }
    out["bundles"] = bundles
    prov = run / "pretrain" / "loss.csv"
    if prov.exists():
        out["pretrain_loss"] = prov.read_text().strip().splitlines()[1:]
    return out


def table(s):
    fmt = lambda v: "—" if v is None else f"{v:.3f}"
    rows = ["| head | split | ours, with direction | ours, without | ceiling | authors |", "|---|---|---|---|---|---|"]
    for head in ("se-ann", "se-svm"):
        for split in ("same-road", "cross-road"):
            pts = s["heads"].get(head, {}).get(split, [])
            ours = next((p["f1"] for p in pts if p["sixths"] == 6), None)
            authors = next((p["authors_f1"] for p in pts if p["sixths"] == 6), None)
            ceil = next((p["f1"] for p in s["heads"].get("ceiling", {}).get(split, []) if p["sixths"] == 6), None)
            rows.append(
                f"| {head.upper()} | {split} | {fmt(ours)} | {fmt(s['no_direction'].get(f'{head} {split}'))} | {fmt(ceil)} | {fmt(authors)} |"
            )
    rows.append("")
    rows.append("| pretraining epochs | instances × epochs | pretrain s | SE-ANN same / cross | SE-SVM same / cross | ceiling same / cross |")
    rows.append("|---|---|---|---|---|---|")
    for st in s["stages"]:
        g = lambda k: "—" if k not in st else f"{st[k]:.3f}"
        rows.append(
            f"| {st['epochs']} | {st['instance_epochs']:,} | {st['pretrain_seconds']:.0f} | {g('se-ann same-road')} / {g('se-ann cross-road')} | {g('se-svm same-road')} / {g('se-svm cross-road')} | {g('ceiling same-road')} / {g('ceiling cross-road')} |"
        )
    return "\n".join(rows)


if __name__ == "__main__":
    args = sys.argv[1:]
    as_table = args and args[0] == "--table"
    if as_table:
        args = args[1:]
    run, stages = pathlib.Path(args[0]), [int(e) for e in args[1].split()]
    s = summary(run, stages)
    print(table(s) if as_table else json.dumps(s, indent=2))
