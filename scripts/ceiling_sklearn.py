"""The perception ceiling's peers in scikit-learn, on the same file glad-train ceiling reads: the 40
ground-truth affordances + the merge direction of every instance, a 70/30 split of the same sizes
(numpy's own random permutation and road partition, seed 42, so not the same rows as glad-train's),
F1 of the unsafe class. Usage: python scripts/ceiling_sklearn.py D.h5"""
import sys
import time
import warnings

import h5py
import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier, RandomForestClassifier
from sklearn.metrics import f1_score
from sklearn.neural_network import MLPClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

warnings.filterwarnings("ignore")
f = h5py.File(sys.argv[1], "r")
n = len(f["label"])
X = np.concatenate([f["affordance"][:].reshape(n, -1), f["behavior"][:][:, None]], 1).astype(np.float32)
y = f["label"][:]
roads = f["road"][:]
rng = np.random.default_rng(42)
perm = rng.permutation(n)
cut = int(round(0.7 * n))
road_ids = np.unique(roads)
rng.shuffle(road_ids)
train_roads = set(road_ids[: int(round(0.7 * len(road_ids)))])
on_train = np.array([r in train_roads for r in roads])
splits = {
    "same-road": (perm[:cut], perm[cut:]),
    "cross-road": (np.flatnonzero(on_train), np.flatnonzero(~on_train)),
}
models = {
    "scikit-learn HistGradientBoosting": lambda: HistGradientBoostingClassifier(random_state=0),
    "scikit-learn RandomForest (300)": lambda: RandomForestClassifier(300, random_state=0, n_jobs=2),
    "scikit-learn SVC rbf, C=1, gamma=auto": lambda: make_pipeline(StandardScaler(), SVC(C=1, gamma="auto")),
    "scikit-learn MLP (1024), scaled": lambda: make_pipeline(StandardScaler(), MLPClassifier((1024,), max_iter=300, random_state=0)),
}
for name, make in models.items():
    for split, (a, b) in splits.items():
        t = time.time()
        p = make().fit(X[a], y[a]).predict(X[b])
        print(f"| {name} | {split} | {len(a)} / {len(b)} | {f1_score(y[b], p):.3f} | {time.time() - t:.1f} |")
