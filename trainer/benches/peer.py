"""The PyTorch / scikit-learn side of `cargo bench -p trainer --bench train`, on the same data and
threads: ResNet-18 encoder images/s, SE-ANN seconds per epoch, SE-SVM fit seconds.

usage: peer.py DIR THREADS IMAGE_SIZE BATCH REPEATS
reads DIR/features.f32 [N, F] and DIR/labels.u8 [N], DIR/shape.txt ("N F"); prints one JSON line.
"""
import json, sys, time

import numpy as np
import torch
import torch.nn as nn
import torchvision
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

d, threads, size, batch, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
torch.set_num_threads(threads)
torch.manual_seed(0)

trunk = torchvision.models.resnet18(weights=None)
trunk.conv1 = nn.Conv2d(12, 64, 7, 2, 3, bias=False)
trunk.avgpool = nn.Identity()
trunk.fc = nn.Identity()
enc = nn.Sequential(trunk.conv1, trunk.bn1, trunk.relu, trunk.maxpool, trunk.layer1, trunk.layer2, trunk.layer3, trunk.layer4,
                    nn.Conv2d(512, 512, 2, 2), nn.BatchNorm2d(512)).eval()
x = torch.rand(batch, 12, size, size)
with torch.no_grad():
    enc(x)
    t = time.perf_counter()
    for _ in range(repeats):
        enc(x)
    enc_s = (time.perf_counter() - t) / repeats

n, f = map(int, open(f"{d}/shape.txt").read().split())
X = np.fromfile(f"{d}/features.f32", dtype="<f4").reshape(n, f)
y = np.fromfile(f"{d}/labels.u8", dtype=np.uint8).astype(np.int64)

model = nn.Sequential(nn.Linear(f, 1024), nn.ReLU(), nn.Dropout(0.5), nn.Linear(1024, 2), nn.LogSoftmax(dim=1))
opt = torch.optim.Adadelta(model.parameters(), lr=0.05)
Xt, yt = torch.from_numpy(X), torch.from_numpy(y)
def epoch():
    perm = torch.randperm(n)
    for i in range(0, n, 16):
        idx = perm[i:i + 16]
        opt.zero_grad()
        loss = nn.functional.nll_loss(model(Xt[idx]), yt[idx], reduction="sum")
        loss.backward()
        opt.step()
epoch()
t = time.perf_counter()
epoch()
ann_s = time.perf_counter() - t

t = time.perf_counter()
Z = StandardScaler().fit_transform(X)
SVC(kernel="rbf", gamma="auto", probability=True, random_state=42).fit(Z, y)
svm_s = time.perf_counter() - t

print(json.dumps({"encoder_images_per_s": batch / enc_s, "ann_epoch_s": ann_s, "svm_fit_s": svm_s}))
