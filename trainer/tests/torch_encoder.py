"""Builds GLAD's encoder in PyTorch (torchvision's resnet18 trunk on 12 channels, then a 2x2
stride-2 conv 512->512 and BatchNorm), gives it random weights and random BatchNorm statistics,
saves its state_dict, and writes a random input and the features PyTorch computes for it.

usage: torch_encoder.py OUT_DIR IMAGE_SIZE BATCH SEED
writes OUT_DIR/encoder.pt, OUT_DIR/input.f32 ([B, 4, 12, S, S]), OUT_DIR/features.f32 ([B, 4*512*s*s])
"""
import sys

import torch
import torch.nn as nn
import torchvision


class Encoder(nn.Module):
    def __init__(self):
        super().__init__()
        trunk = torchvision.models.resnet18(weights=None)
        trunk.conv1 = nn.Conv2d(12, 64, kernel_size=7, stride=2, padding=3, bias=False)
        del trunk.avgpool
        del trunk.fc
        self.trunk = trunk
        self.reduce = nn.Conv2d(512, 512, kernel_size=2, stride=2)
        self.reduce_bn = nn.BatchNorm2d(512)

    def forward_camera(self, x):
        t = self.trunk
        x = t.maxpool(t.relu(t.bn1(t.conv1(x))))
        x = t.layer4(t.layer3(t.layer2(t.layer1(x))))
        return self.reduce_bn(self.reduce(x))

    def forward(self, x):  # [B, 4, 12, S, S] -> [B, 4*512*s*s]
        b, c = x.shape[:2]
        y = self.forward_camera(x.reshape(b * c, *x.shape[2:]))
        return y.reshape(b, -1)


def main():
    out, size, batch, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    torch.manual_seed(seed)
    model = Encoder()
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, nn.BatchNorm2d):
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 1.5)
    model.eval()
    torch.save(model.state_dict(), f"{out}/encoder.pt")
    x = torch.rand(batch, 4, 12, size, size)
    with torch.no_grad():
        y = model(x)
    x.numpy().astype("<f4").tofile(f"{out}/input.f32")
    y.numpy().astype("<f4").tofile(f"{out}/features.f32")
    print(tuple(y.shape))


if __name__ == "__main__":
    main()
