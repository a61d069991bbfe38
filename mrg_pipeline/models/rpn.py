"""A class-agnostic Region Proposal Network (Ren et al. 2015) on the stride-16 features.

Anchors are defined in *full-resolution* image pixels (inclusive corners, like every box of
the project): at feature cell (row i, col j) of an input resized by ``scale``, the anchor
centre is ``((j + 0.5)·16/scale, (i + 0.5)·16/scale)``; sizes × aspect ratios give ``A``
anchors per cell, ordered (row, col, anchor).

Training (one image per call): an anchor is positive when its IoU with some GT box is ≥ 0.7
or it is a GT box's best anchor, negative below 0.3, ignored in between or when it leaves the
image by more than ``border`` pixels; 256 anchors are sampled, at most half positive. Losses:
binary cross-entropy on objectness and smooth-L1 on the deltas of positives.

Proposals: decode all anchors, clip, drop boxes smaller than ``min_size``, keep the
``pre_nms`` best, NMS at 0.7, keep the ``post_nms`` best.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from mrg_pipeline.models.ops import box_iou, clip_boxes, decode_boxes, encode_boxes, nms


@dataclass(frozen=True)
class RPNConfig:
    sizes: tuple[float, ...] = (24.0, 48.0, 96.0, 192.0)
    ratios: tuple[float, ...] = (0.5, 1.0, 2.0)
    pos_iou: float = 0.7
    neg_iou: float = 0.3
    batch_anchors: int = 256
    pos_fraction: float = 0.5
    border: float = 16.0
    nms_iou: float = 0.7
    pre_nms_train: int = 600
    post_nms_train: int = 96
    pre_nms_test: int = 300
    post_nms_test: int = 48
    min_size: float = 6.0


def cell_anchors(sizes: tuple[float, ...], ratios: tuple[float, ...]) -> torch.Tensor:
    """``(A, 4)`` anchors centred at the origin (ratio = height / width, area = size²)."""
    out = []
    for size in sizes:
        for ratio in ratios:
            w = size / ratio**0.5
            h = size * ratio**0.5
            out.append([-0.5 * w, -0.5 * h, 0.5 * w - 1.0, 0.5 * h - 1.0])
    return torch.tensor(out, dtype=torch.float32)


def grid_anchors(base: torch.Tensor, fh: int, fw: int, step: float) -> torch.Tensor:
    """All anchors of an ``fh × fw`` map whose cells are ``step`` full-resolution pixels apart."""
    ys = (torch.arange(fh, dtype=torch.float32) + 0.5) * step
    xs = (torch.arange(fw, dtype=torch.float32) + 0.5) * step
    cy, cx = torch.meshgrid(ys, xs, indexing="ij")
    shifts = torch.stack([cx, cy, cx, cy], dim=-1).reshape(-1, 1, 4)
    return (shifts + base.reshape(1, -1, 4)).reshape(-1, 4)


class RPN(nn.Module):
    """Objectness and box deltas for every anchor, and the proposals they give."""

    def __init__(self, in_channels: int, stride: int = 16, config: RPNConfig = RPNConfig(), mid: int = 128):
        super().__init__()
        self.cfg = config
        self.stride = stride
        self.register_buffer("base", cell_anchors(config.sizes, config.ratios), persistent=False)
        a = len(config.sizes) * len(config.ratios)
        self.num_anchors = a
        self.conv = nn.Conv2d(in_channels, mid, 3, padding=1)
        self.cls = nn.Conv2d(mid, a, 1)
        self.reg = nn.Conv2d(mid, 4 * a, 1)
        for m in (self.conv, self.cls, self.reg):
            nn.init.normal_(m.weight, std=0.01)
            nn.init.zeros_(m.bias)

    def anchors(self, fh: int, fw: int, scale: float, device: torch.device) -> torch.Tensor:
        return grid_anchors(self.base.cpu(), fh, fw, self.stride / scale).to(device)

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(B, H·W·A)`` objectness logits and ``(B, H·W·A, 4)`` deltas."""
        b, _, fh, fw = features.shape
        x = F.relu(self.conv(features))
        logits = self.cls(x).permute(0, 2, 3, 1).reshape(b, -1)
        deltas = self.reg(x).reshape(b, self.num_anchors, 4, fh, fw).permute(0, 3, 4, 1, 2).reshape(b, -1, 4)
        return logits, deltas

    @torch.no_grad()
    def proposals(self, anchors: torch.Tensor, logits: torch.Tensor, deltas: torch.Tensor,
                  width: int, height: int, training: bool) -> tuple[torch.Tensor, torch.Tensor]:
        """Proposals of one image: ``(P, 4)`` boxes and ``(P,)`` objectness probabilities."""
        cfg = self.cfg
        pre, post = (cfg.pre_nms_train, cfg.post_nms_train) if training else (cfg.pre_nms_test, cfg.post_nms_test)
        scores = torch.sigmoid(logits.detach())
        k = min(pre, scores.numel())
        top = torch.topk(scores, k).indices
        boxes = clip_boxes(decode_boxes(anchors[top], deltas.detach()[top]), width, height)
        scores = scores[top]
        wh = boxes[:, 2:] - boxes[:, :2] + 1.0
        ok = (wh >= cfg.min_size).all(dim=1)
        boxes, scores = boxes[ok], scores[ok]
        keep = nms(boxes, scores, cfg.nms_iou)[:post]
        return boxes[keep], scores[keep]

    def loss(self, anchors: torch.Tensor, logits: torch.Tensor, deltas: torch.Tensor, gt: torch.Tensor,
             width: int, height: int, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(objectness loss, box loss) of one image against its GT boxes ``(G, 4)``."""
        cfg = self.cfg
        n = anchors.shape[0]
        labels = torch.full((n,), -1, dtype=torch.long, device=anchors.device)
        inside = ((anchors[:, 0] >= -cfg.border) & (anchors[:, 1] >= -cfg.border)
                  & (anchors[:, 2] < width + cfg.border) & (anchors[:, 3] < height + cfg.border))
        if gt.numel() == 0:
            labels[inside] = 0
            matched = torch.zeros(n, dtype=torch.long, device=anchors.device)
        else:
            iou = box_iou(anchors, gt)
            iou[~inside] = -1.0
            best, matched = iou.max(dim=1)
            labels[inside & (best < cfg.neg_iou)] = 0
            labels[best >= cfg.pos_iou] = 1
            gt_best = iou.max(dim=0).values
            is_best = (iou == gt_best[None, :]) & (gt_best[None, :] > 0)
            labels[is_best.any(dim=1) & inside] = 1
        pos = torch.nonzero(labels == 1).flatten()
        neg = torch.nonzero(labels == 0).flatten()
        n_pos = min(len(pos), int(cfg.batch_anchors * cfg.pos_fraction))
        pos = pos[torch.randperm(len(pos), generator=generator)[:n_pos].to(pos.device)]
        n_neg = min(len(neg), cfg.batch_anchors - n_pos)
        neg = neg[torch.randperm(len(neg), generator=generator)[:n_neg].to(neg.device)]
        idx = torch.cat([pos, neg])
        target = torch.cat([torch.ones(len(pos)), torch.zeros(len(neg))]).to(logits.device)
        cls_loss = F.binary_cross_entropy_with_logits(logits[idx], target) if len(idx) else logits.sum() * 0
        if len(pos):
            t = encode_boxes(anchors[pos], gt[matched[pos]])
            reg_loss = F.smooth_l1_loss(deltas[pos], t, beta=1.0 / 9.0, reduction="sum") / max(1, len(idx))
        else:
            reg_loss = deltas.sum() * 0
        return cls_loss, reg_loss
