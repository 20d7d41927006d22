"""A small ResNet for ACT's vision encoder, trained from scratch on the CPU.

LeRobot's ACT takes its backbone by name from ``torchvision.models`` and keeps
``layer4``'s feature map; ResNet-18, the smallest torchvision offers, makes a
45 MB checkpoint and a slow CPU step, and without pretrained weights its
frozen batch norms are identities. This one has the same shape of interface
(``conv1 .. layer4``, ``fc.in_features``), 32-128 channels, GroupNorm (it
trains from zero), and a stride of 16 instead of 32 so a 64 x 80 image gives a
4 x 5 grid of tokens; the early layers work at low resolution, which keeps a
CPU training step short (about 21 M multiply-adds per 64 x 80 image). :func:`register` adds it to ``torchvision.models`` under
:data:`NAME` (ACT requires the name to start with "resnet"); a checkpoint made
with it loads wherever :func:`omniact_lerobot._compat.require_lerobot` ran.
"""

from __future__ import annotations

from typing import Any

__all__ = ["NAME", "register"]

NAME = "resnet_omniact_tiny"
WIDTHS = (32, 64, 96, 128)


def _build(**_: Any) -> Any:  # ACT passes weights/norm_layer/dilation; none apply here
    import torch.nn as nn
    from torchvision.models.resnet import BasicBlock

    def norm(c: int) -> nn.Module:
        return nn.GroupNorm(8, c)

    class TinyResNet(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.conv1 = nn.Conv2d(3, WIDTHS[0], 5, stride=2, padding=2, bias=False)
            self.bn1 = norm(WIDTHS[0])
            self.relu = nn.ReLU(inplace=True)
            self.maxpool = nn.MaxPool2d(3, stride=2, padding=1)
            ins = WIDTHS[0]
            for i, (w, stride) in enumerate(zip(WIDTHS, (1, 2, 2, 1)), start=1):
                down = None
                if stride != 1 or ins != w:
                    down = nn.Sequential(nn.Conv2d(ins, w, 1, stride=stride, bias=False), norm(w))
                setattr(self, f"layer{i}", nn.Sequential(BasicBlock(ins, w, stride, down, norm_layer=norm)))
                ins = w
            self.avgpool = nn.AdaptiveAvgPool2d(1)
            self.fc = nn.Linear(ins, 1)  # only its in_features is read (ACT drops avgpool and fc)

        def forward(self, x: Any) -> Any:
            x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
            for i in range(1, 5):
                x = getattr(self, f"layer{i}")(x)
            return self.fc(self.avgpool(x).flatten(1))

    return TinyResNet()


def register() -> None:
    import torchvision.models

    if not hasattr(torchvision.models, NAME):
        setattr(torchvision.models, NAME, _build)
