"""AffNet: the project's AffordanceNet-style per-object affordance segmenter (DESIGN §6, issue 5).

AffordanceNet (Do et al. 2018) segments each *detected object* into affordance parts. Here the
detector (AR-Net's boxes) is given, and AffNet segments one object's crop at a time:

* **Input.** The object's box widened by ``margin`` (a fraction of the box's width and height on
  each side) is resampled to ``size × size`` (anisotropically: elongated tools fill the square).
  Channels: RGB (bilinear, normalised inside the net), and when ``use_depth``: the depth
  relative to the median valid depth inside the box, divided by ``depth_scale`` and clipped to
  ±3 (nearest-neighbour, so that missing readings never blend in) and a validity channel; last a
  *box channel* (1 inside the given box, 0 in the margin), which tells the net which object of
  the crop is meant (neighbours reaching into the crop are background).
* **Architecture.** A small fully convolutional U-Net, no pretrained weights (nothing can be
  downloaded; torchvision is not used): an encoder of four stages of two 3×3 conv–BatchNorm–ReLU
  layers of ``widths`` channels, each stage after the first halving the resolution (stride-2
  max pooling), then a decoder that upsamples ×2 (bilinear), concatenates the encoder's
  feature of that scale (skip connection) and applies one 3×3 conv–BN–ReLU, three times back to
  full resolution; a 1×1 conv gives per-pixel logits over :data:`NUM_CLASSES` = background + the
  8 affordances of :data:`mrg_pipeline.types.AFFORDANCES` (grasp, wrap-grasp, scoop, pour, cut,
  contain, wipe, support), in that order.
* **Loss** (:func:`segmentation_loss`): per-pixel cross-entropy over the ``size × size`` crop,
  class-weighted; the weights (:func:`class_weights`) are square-root median-frequency weights
  ``w_c = sqrt(median_f / f_c)`` of the training crops' pixel frequencies ``f_c``, clipped to
  [0.1, 10], stored in the checkpoint's config.
* **Target.** The GT part labels of the object's *own* instance inside the crop (other objects'
  parts are background), exactly what the oracle's ``segment`` returns for a GT box.

At inference (:class:`AffordanceSegmenter`), the logits (by default the mean of the crop's and
its mirror image's) are resampled (bilinearly) from the ``size × size`` crop back to the box's
pixels, and each pixel takes the argmax, cleaned of specks (:func:`clean_labels`), giving a
:class:`~mrg_pipeline.stages.affordance.PartMask` of the box, as the oracle's.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from mrg_pipeline.types import AFFORDANCES, Box, Capture

NUM_CLASSES = len(AFFORDANCES)  # background + 8 affordances
MODEL_NAME = "affnet"


@dataclass(frozen=True)
class AffNetConfig:
    """Model and crop settings (stored in the checkpoint's JSON)."""

    size: int = 64
    margin: float = 0.1
    widths: tuple[int, int, int, int] = (16, 32, 64, 96)
    use_depth: bool = True
    depth_scale: float = 0.05  # m: depth relative to the box's median, in these units
    class_weights: tuple[float, ...] = (1.0,) * NUM_CLASSES

    @property
    def in_channels(self) -> int:
        return 3 + (2 if self.use_depth else 0) + 1

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["widths"] = list(self.widths)
        d["class_weights"] = list(self.class_weights)
        return d

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "AffNetConfig":
        known = {f.name for f in dataclasses.fields(AffNetConfig)}
        kw = {k: v for k, v in d.items() if k in known}
        if "widths" in kw:
            kw["widths"] = tuple(int(w) for w in kw["widths"])
        if "class_weights" in kw:
            kw["class_weights"] = tuple(float(w) for w in kw["class_weights"])
        return AffNetConfig(**kw)


def _cbr(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, 1, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class AffNet(nn.Module):
    """The U-Net of the module docstring: ``(B, in_channels, S, S)`` → logits ``(B, NUM_CLASSES, S, S)``."""

    def __init__(self, cfg: AffNetConfig = AffNetConfig()):
        super().__init__()
        self.cfg = cfg
        w0, w1, w2, w3 = cfg.widths
        self.enc = nn.ModuleList([
            nn.Sequential(_cbr(cfg.in_channels, w0), _cbr(w0, w0)),
            nn.Sequential(_cbr(w0, w1), _cbr(w1, w1)),
            nn.Sequential(_cbr(w1, w2), _cbr(w2, w2)),
            nn.Sequential(_cbr(w2, w3), _cbr(w3, w3)),
        ])
        self.dec = nn.ModuleList([_cbr(w3 + w2, w2), _cbr(w2 + w1, w1), _cbr(w1 + w0, w0)])
        self.head = nn.Conv2d(w0, NUM_CLASSES, 1)
        self.register_buffer("mean", torch.tensor([0.5, 0.5, 0.5]).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor([0.25, 0.25, 0.25]).view(1, 3, 1, 1), persistent=False)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = torch.cat([(x[:, :3] - self.mean) / self.std, x[:, 3:]], dim=1)
        skips = []
        for k, stage in enumerate(self.enc):
            if k:
                x = F.max_pool2d(x, 2)
            x = stage(x)
            skips.append(x)
        for k, block in enumerate(self.dec):
            skip = skips[-2 - k]
            x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            x = block(torch.cat([x, skip], dim=1))
        return self.head(x)


# ----------------------------------------------------------------------------- crops


def crop_window(box: Sequence[float], margin: float) -> tuple[float, float, float, float]:
    """The continuous crop window ``(x0, y0, x1, y1)`` of an inclusive-pixel box widened by
    ``margin`` × its size on each side (pixel ``k`` covers ``[k, k + 1)``)."""
    x0, y0, x1, y1 = (float(v) for v in box)
    w, h = x1 + 1.0 - x0, y1 + 1.0 - y0
    return x0 - margin * w, y0 - margin * h, x1 + 1.0 + margin * w, y1 + 1.0 + margin * h


def sample_windows(src: torch.Tensor, windows: torch.Tensor, size: int, mode: str) -> torch.Tensor:
    """Resample continuous windows ``(B, 4)`` (source pixel units) of ``src`` ``(B, C, H, W)`` to
    ``(B, C, size, size)``; outside the source is 0. ``mode``: "bilinear" or "nearest"."""
    b, _, h, w = src.shape
    t = (torch.arange(size, dtype=torch.float32, device=src.device) + 0.5) / size
    xs = windows[:, 0:1] + t[None] * (windows[:, 2:3] - windows[:, 0:1])  # (B, size) continuous
    ys = windows[:, 1:2] + t[None] * (windows[:, 3:4] - windows[:, 1:2])
    gx = (2.0 * xs / w - 1.0)[:, None, :].expand(b, size, size)
    gy = (2.0 * ys / h - 1.0)[:, :, None].expand(b, size, size)
    grid = torch.stack([gx, gy], dim=-1)
    return F.grid_sample(src, grid, mode=mode, padding_mode="zeros", align_corners=False)


def box_channel(windows: torch.Tensor, boxes: torch.Tensor, size: int) -> torch.Tensor:
    """``(B, 1, size, size)``: 1 where the sample's centre lies inside its (inclusive-pixel) box."""
    t = (torch.arange(size, dtype=torch.float32, device=windows.device) + 0.5) / size
    xs = windows[:, 0:1] + t[None] * (windows[:, 2:3] - windows[:, 0:1])
    ys = windows[:, 1:2] + t[None] * (windows[:, 3:4] - windows[:, 1:2])
    inx = (xs >= boxes[:, 0:1]) & (xs < boxes[:, 2:3] + 1.0)
    iny = (ys >= boxes[:, 1:2]) & (ys < boxes[:, 3:4] + 1.0)
    return (iny[:, :, None] & inx[:, None, :]).float()[:, None]


def depth_channels(depth: torch.Tensor, inside: torch.Tensor, scale: float) -> torch.Tensor:
    """``(B, 2, S, S)``: relative depth and validity from sampled metric depth ``(B, 1, S, S)``
    (0 = no reading); relative to each crop's median valid depth inside its box (``inside``)."""
    valid = depth > 0
    out = torch.zeros_like(depth)
    for i in range(depth.shape[0]):
        sel = depth[i][valid[i] & (inside[i] > 0)]
        if sel.numel() == 0:
            sel = depth[i][valid[i]]
        if sel.numel():
            ref = sel.median()
            out[i] = torch.where(valid[i], ((depth[i] - ref) / scale).clamp(-3.0, 3.0), torch.zeros_like(depth[i]))
    return torch.cat([out, valid.float()], dim=1)


def make_input(rgb: torch.Tensor, depth: torch.Tensor | None, windows: torch.Tensor, boxes: torch.Tensor,
               cfg: AffNetConfig) -> torch.Tensor:
    """The net's input from sources ``rgb`` ``(B, 3, H, W)`` float in [0, 1] and ``depth``
    ``(B, 1, H, W)`` metres (or None), for ``windows`` and ``boxes`` in the sources' pixels."""
    s = cfg.size
    chans = [sample_windows(rgb, windows, s, "bilinear")]
    inside = box_channel(windows, boxes, s)
    if cfg.use_depth:
        if depth is None:
            raise ValueError("this AffNet uses depth, none given")
        chans.append(depth_channels(sample_windows(depth, windows, s, "nearest"), inside, cfg.depth_scale))
    chans.append(inside)
    return torch.cat(chans, dim=1)


def class_weights(counts: np.ndarray, lo: float = 0.1, hi: float = 10.0) -> np.ndarray:
    """Square-root median-frequency class weights ``sqrt(median_f / f_c)``, clipped to [lo, hi]
    (classes never seen get ``hi``)."""
    counts = np.asarray(counts, float)
    f = counts / max(counts.sum(), 1.0)
    med = float(np.median(f[f > 0])) if np.any(f > 0) else 1.0
    w = np.where(f > 0, np.sqrt(med / np.maximum(f, 1e-12)), hi)
    return np.clip(w, lo, hi)


def segmentation_loss(logits: torch.Tensor, labels: torch.Tensor, weights: torch.Tensor | None = None) -> torch.Tensor:
    """Per-pixel class-weighted cross-entropy (mean over pixels, normalised by their weights)."""
    return F.cross_entropy(logits, labels.long(), weight=weights)


# ----------------------------------------------------------------------------- inference


def capture_tensors(capture: Capture) -> tuple[torch.Tensor, torch.Tensor]:
    """``(1, 3, H, W)`` RGB in [0, 1] and ``(1, 1, H, W)`` depth (m) of a capture."""
    rgb = torch.from_numpy(np.ascontiguousarray(capture.rgb)).permute(2, 0, 1)[None].float() / 255.0
    depth = torch.from_numpy(np.ascontiguousarray(capture.depth, dtype=np.float32))[None, None]
    return rgb, depth


def predict_probabilities(net: AffNet, rgb: torch.Tensor, depth: torch.Tensor, boxes: Sequence[Box],
                          flip: bool = True) -> list[np.ndarray]:
    """Softmax probabilities ``(NUM_CLASSES, h, w)`` over each box's own pixels (full resolution).
    With ``flip``, the logits are the mean of the crop's and its mirror image's (mirrored back)."""
    cfg = net.cfg
    if not boxes:
        return []
    wins = torch.tensor([crop_window(b.as_tuple(), cfg.margin) for b in boxes], dtype=torch.float32)
    bx = torch.tensor([b.as_tuple() for b in boxes], dtype=torch.float32)
    n = len(boxes)
    x = make_input(rgb.expand(n, -1, -1, -1), depth.expand(n, -1, -1, -1) if cfg.use_depth else None, wins, bx, cfg)
    with torch.no_grad():
        if flip:
            both = net(torch.cat([x, x.flip(-1)]))
            logits = 0.5 * (both[:n] + both[n:].flip(-1))
        else:
            logits = net(x)
    out = []
    for i, b in enumerate(boxes):
        x0, y0, x1, y1 = wins[i].tolist()
        bw, bh = int(b.x1) - int(b.x0) + 1, int(b.y1) - int(b.y0) + 1
        # the box's pixel centres in the window's normalised coordinates → sample the logits there
        us = (torch.arange(bw, dtype=torch.float32) + int(b.x0) + 0.5 - x0) / (x1 - x0) * 2 - 1
        vs = (torch.arange(bh, dtype=torch.float32) + int(b.y0) + 0.5 - y0) / (y1 - y0) * 2 - 1
        grid = torch.stack([us[None, :].expand(bh, bw), vs[:, None].expand(bh, bw)], dim=-1)[None]
        li = F.grid_sample(logits[i:i + 1], grid, mode="bilinear", padding_mode="border", align_corners=False)
        out.append(torch.softmax(li[0], dim=0).numpy())
    return out


#: :func:`clean_labels`: object pieces and part pieces smaller than this fraction of the largest are dropped.
CLEAN_FRACTION = 0.2


def clean_labels(probs: np.ndarray, fraction: float = CLEAN_FRACTION) -> np.ndarray:
    """Labels of a box from its probabilities ``(C, h, w)``: the argmax, then (1) foreground
    pieces (8-connected) smaller than ``fraction`` × the largest become background (stray
    blobs of a neighbour), (2) for each affordance class, its pieces smaller than ``fraction`` ×
    that class's largest piece take the most probable *other* class (a few handle pixels on a
    head). A region's middle and extent are then not pulled by specks."""
    import cv2

    lab = probs.argmax(0).astype(np.uint8)
    n, cc, st, _ = cv2.connectedComponentsWithStats((lab > 0).astype(np.uint8), connectivity=8)
    if n > 2:
        areas = st[1:, cv2.CC_STAT_AREA]
        keep = np.zeros(n, bool)
        keep[1:] = areas >= fraction * areas.max()
        lab[~keep[cc]] = 0
    for c in range(1, probs.shape[0]):
        n, cc, st, _ = cv2.connectedComponentsWithStats((lab == c).astype(np.uint8), connectivity=8)
        if n <= 2:
            continue
        areas = st[1:, cv2.CC_STAT_AREA]
        drop = np.zeros(n, bool)
        drop[1:] = areas < fraction * areas.max()
        sel = drop[cc]
        if sel.any():
            q = probs[:, sel].copy()
            q[c] = -1.0
            lab[sel] = q.argmax(0).astype(np.uint8)
    return lab


class AffordanceSegmenter:
    """A loaded AffNet checkpoint: :meth:`segment` gives a box's :class:`PartMask`, labelled by
    :func:`clean_labels` (``clean``) or the plain argmax, from flip-averaged logits (``flip``)."""

    def __init__(self, net: AffNet, meta: dict[str, Any], clean: bool = True, flip: bool = True):
        self.net = net.eval()
        self.meta = meta
        self.checkpoint = str(meta.get("hash", ""))
        self.clean, self.flip = clean, flip

    @classmethod
    def load(cls, path: str | Path, clean: bool = True, flip: bool = True) -> "AffordanceSegmenter":
        net, meta = load_affnet(path)
        return cls(net, meta, clean, flip)

    def labels(self, probs: np.ndarray) -> np.ndarray:
        return clean_labels(probs) if self.clean else probs.argmax(0).astype(np.uint8)

    def probabilities(self, capture: Capture, boxes: Sequence[Box]) -> list[np.ndarray]:
        rgb, depth = capture_tensors(capture)
        return predict_probabilities(self.net, rgb, depth, boxes, self.flip)

    def segment_many(self, capture: Capture, boxes: Sequence[Box]):
        from mrg_pipeline.stages.affordance import PartMask

        return [PartMask(b, self.labels(p)) for b, p in zip(boxes, self.probabilities(capture, boxes))]

    def segment(self, capture: Capture, box: Box):
        return self.segment_many(capture, [box])[0]


CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"


def default_checkpoint() -> Path:
    return CHECKPOINT_DIR / "affnet.safetensors"


def load_affnet(path: str | Path) -> tuple[AffNet, dict[str, Any]]:
    """``(AffNet in eval mode, metadata)`` of a checkpoint; a missing or foreign file is a one-line error."""
    from mrg_pipeline.models.checkpoint import CheckpointError, load_model

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"affordance segmenter checkpoint {path} not found "
                              f"(train one with mrg-train affnet --data DIR --out {path})")
    net, meta = load_model(path, MODEL_NAME, AffNetConfig, AffNet, lambda cfg: "AffNet")
    return net.eval(), meta
