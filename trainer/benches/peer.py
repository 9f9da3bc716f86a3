"""The PyTorch / scikit-learn side of `cargo bench -p trainer --bench train`, on the same data and
threads: ResNet-18 encoder images/s, a pretraining step of the same network as glad's (encoder,
segmentation decoder, affordance head; forward + backward + Adam) in instances/s, SE-ANN seconds per
epoch, SE-SVM fit seconds; FLOPs per image and per training instance (FlopCounterMode) and the
reachable peak (GFLOP/s of a 4096² fp32 matrix product).

usage: peer.py DIR THREADS IMAGE_SIZE BATCH REPEATS STEP_SIZE STEP_BATCH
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
step_size, step_batch = int(sys.argv[6]), int(sys.argv[7])
from torch.utils.flop_counter import FlopCounterMode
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

def gflop(fn):
    counter = FlopCounterMode(display=False)
    with counter:
        fn()
    return counter.get_total_flops() / 1e9

with torch.no_grad():
    enc_gflop = gflop(lambda: enc(x[:1]))

# The pretraining network of trainer/src/pretrain.rs: the encoder per camera, a segmentation
# decoder on the trunk map (3x3 conv 512->128, BN, ReLU, x4 nearest, 1x1 conv to 4 frames x 6
# classes) and an affordance head on the instance's features (Linear -> 256 -> ReLU -> 4 x 10).
class PretrainNet(nn.Module):
    def __init__(self, s):
        super().__init__()
        t = torchvision.models.resnet18(weights=None)
        t.conv1 = nn.Conv2d(12, 64, 7, 2, 3, bias=False)
        self.trunk = nn.Sequential(t.conv1, t.bn1, t.relu, t.maxpool, t.layer1, t.layer2, t.layer3, t.layer4)
        self.reduce = nn.Sequential(nn.Conv2d(512, 512, 2, 2), nn.BatchNorm2d(512))
        self.seg = nn.Sequential(nn.Conv2d(512, 128, 3, padding=1), nn.BatchNorm2d(128), nn.ReLU(),
                                 nn.Upsample(scale_factor=4, mode="nearest"), nn.Conv2d(128, 24, 1))
        m = (s // 32) // 2
        self.aff = nn.Sequential(nn.Linear(4 * 512 * m * m, 256), nn.ReLU(), nn.Linear(256, 40))

    def forward(self, x):
        b, c = x.shape[:2]
        trunk = self.trunk(x.reshape(b * c, *x.shape[2:]))
        seg = self.seg(trunk)
        sh, sw = seg.shape[2:]
        seg = seg.reshape(b * c, 4, 6, sh, sw).permute(0, 1, 3, 4, 2).reshape(-1, 6)
        return seg, self.aff(self.reduce(trunk).reshape(b, -1))

net = PretrainNet(step_size).train()
popt = torch.optim.Adam(net.parameters(), lr=1e-3)
xs = torch.rand(step_batch, 4, 12, step_size, step_size)
seg_t = torch.arange(step_batch * 16 * (step_size // 8) ** 2) * 7 % 6
aff_t = torch.rand(step_batch, 40)
def pretrain_step(x=xs, seg_t=seg_t, aff_t=aff_t):
    popt.zero_grad()
    s, a = net(x)
    loss = nn.functional.cross_entropy(s, seg_t) + nn.functional.mse_loss(a, aff_t)
    loss.backward()
    popt.step()
    return loss.item()
pretrain_step()
t = time.perf_counter()
for _ in range(repeats):
    pretrain_step()
step_ips = step_batch * repeats / (time.perf_counter() - t)
step_gflop = gflop(lambda: pretrain_step(xs[:1], seg_t[: 16 * (step_size // 8) ** 2], aff_t[:1]))

a = torch.rand(4096, 4096)
a @ a
t = time.perf_counter()
for _ in range(3):
    a @ a
peak = 3 * 2 * 4096 ** 3 / (time.perf_counter() - t) / 1e9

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

print(json.dumps({"encoder_images_per_s": batch / enc_s, "ann_epoch_s": ann_s, "svm_fit_s": svm_s,
                  "pretrain_instances_per_s": step_ips, "encoder_gflop_per_image": enc_gflop,
                  "pretrain_gflop_per_instance": step_gflop, "peak_gflops": peak}))
