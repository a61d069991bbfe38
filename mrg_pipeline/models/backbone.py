"""A small CNN backbone trained from scratch (no pretrained weights exist for this project).

The paper's VGG16 pretrained on ImageNet cannot be used (nothing may be downloaded), so the
backbone is a compact VGG-like stack that runs in tens of milliseconds on 2 CPU cores:
four stages of 3×3 convolutions, each halving the resolution, so the output has stride 16
with respect to its input. BatchNorm (GroupNorm costs 4× the whole network's
convolutions on a CPU); with one image per step its training statistics are taken over the
image's spatial positions. ``image_stats=True`` (AR-Net's ``bn_stats = "image"``) keeps
doing so at inference, so that a frame is normalised exactly as every training image was (no
running averages are kept); ``image_stats=False`` normalises at inference by the running
averages of training (an exponential average that, at one image per step, follows the last
few dozen training images). Input: RGB float in [0, 1], ``(B, 3, H, W)``; it is normalised inside.
"""

from __future__ import annotations

import torch
from torch import nn

STRIDE = 16


def _conv(cin: int, cout: int, stride: int = 1, image_stats: bool = False) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False),
                         nn.BatchNorm2d(cout, track_running_stats=not image_stats), nn.ReLU(inplace=True))


class Backbone(nn.Module):
    """Stride-16 feature extractor; ``widths`` are the channels of the four stages."""

    stride = STRIDE

    def __init__(self, widths: tuple[int, int, int, int] = (16, 32, 64, 128), image_stats: bool = False):
        super().__init__()
        c1, c2, c3, c4 = widths
        self.out_channels = c4
        b = image_stats
        self.body = nn.Sequential(
            _conv(3, c1, 2, b),
            _conv(c1, c2, 2, b), _conv(c2, c2, 1, b),
            _conv(c2, c3, 2, b), _conv(c3, c3, 1, b),
            _conv(c3, c4, 2, b), _conv(c4, c4, 1, b),
        )
        self.register_buffer("mean", torch.tensor([0.5, 0.5, 0.5]).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor([0.25, 0.25, 0.25]).view(1, 3, 1, 1), persistent=False)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.body((images - self.mean) / self.std)
