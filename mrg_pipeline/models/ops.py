"""Box and region operations of the detectors, in plain torch (no torchvision).

Box convention (as everywhere in the project, :mod:`mrg_pipeline.boxes`): a box is
``(x0, y0, x1, y1)`` in *inclusive* pixel corners of the full-resolution image, so its width is
``x1 − x0 + 1`` and IoU is Lu et al.'s (``+1``). A box covers the continuous image region
``[x0, x1 + 1) × [y0, y1 + 1)`` (pixel u spans ``[u, u + 1)``); :func:`to_continuous` gives that
region, which is what :func:`roi_align` samples.

* :func:`box_iou` — the IoU matrix (``plus_one=True`` by default);
* :func:`encode_boxes` / :func:`decode_boxes` — Faster R-CNN deltas (dx, dy, dw, dh), with
  widths ``x1 − x0 + 1`` and centres ``x0 + w/2`` (py-faster-rcnn), optional weights;
* :func:`nms` — greedy non-maximum suppression (drop IoU > threshold against a kept box);
* :func:`roi_align` — RoIAlign (He et al. 2017) with bilinear sampling, a fixed sampling ratio
  and the ``aligned`` half-pixel offset, matching torchvision's definition (computed as one
  interpolation matrix times the feature map; gradients flow to the features, not the boxes);
* :func:`union_boxes`, :func:`clip_boxes`, :func:`box_area`, :func:`intersection_over_first`.
"""

from __future__ import annotations

import math

import numpy as np
import torch

#: Largest log-scale a decoded width/height may take (as in Detectron: log(1000/16)).
BBOX_CLIP = math.log(1000.0 / 16.0)


def box_area(b: torch.Tensor, plus_one: bool = True) -> torch.Tensor:
    """Areas of ``(N, 4)`` boxes (0 for empty ones)."""
    e = 1.0 if plus_one else 0.0
    return (b[:, 2] - b[:, 0] + e).clamp(min=0) * (b[:, 3] - b[:, 1] + e).clamp(min=0)


def box_intersection(a: torch.Tensor, b: torch.Tensor, plus_one: bool = True) -> torch.Tensor:
    """``(N, M)`` intersection areas of ``(N, 4)`` and ``(M, 4)`` boxes."""
    e = 1.0 if plus_one else 0.0
    lt = torch.maximum(a[:, None, :2], b[None, :, :2])
    rb = torch.minimum(a[:, None, 2:], b[None, :, 2:])
    wh = (rb - lt + e).clamp(min=0)
    return wh[..., 0] * wh[..., 1]


def box_iou(a: torch.Tensor, b: torch.Tensor, plus_one: bool = True) -> torch.Tensor:
    """``(N, M)`` IoU matrix; with ``plus_one`` (default) inclusive pixel corners, Lu et al.'s."""
    inter = box_intersection(a, b, plus_one)
    union = box_area(a, plus_one)[:, None] + box_area(b, plus_one)[None, :] - inter
    return torch.where(union > 0, inter / union.clamp(min=1e-12), torch.zeros_like(inter))


def intersection_over_first(a: torch.Tensor, b: torch.Tensor, plus_one: bool = True) -> torch.Tensor:
    """``(N, M)``: the fraction of each box of ``a`` that lies inside each box of ``b``."""
    inter = box_intersection(a, b, plus_one)
    return inter / box_area(a, plus_one)[:, None].clamp(min=1e-12)


def union_boxes(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Row-wise union boxes of two ``(N, 4)`` tensors (the subgraph / phrase box of a pair)."""
    return torch.cat([torch.minimum(a[:, :2], b[:, :2]), torch.maximum(a[:, 2:], b[:, 2:])], dim=1)


def clip_boxes(b: torch.Tensor, width: int, height: int) -> torch.Tensor:
    """Clip inclusive-corner boxes to an image of ``width × height`` pixels."""
    x = b[:, 0::2].clamp(0, width - 1)
    y = b[:, 1::2].clamp(0, height - 1)
    return torch.stack([x[:, 0], y[:, 0], x[:, 1], y[:, 1]], dim=1)


def to_continuous(b: torch.Tensor) -> torch.Tensor:
    """The continuous region ``[x0, x1 + 1) × [y0, y1 + 1)`` that an inclusive box covers."""
    return torch.cat([b[:, :2], b[:, 2:] + 1.0], dim=1)


def encode_boxes(boxes: torch.Tensor, targets: torch.Tensor,
                 weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)) -> torch.Tensor:
    """Regression deltas that take ``boxes`` (the references) to ``targets``."""
    w = boxes[:, 2] - boxes[:, 0] + 1.0
    h = boxes[:, 3] - boxes[:, 1] + 1.0
    cx = boxes[:, 0] + 0.5 * w
    cy = boxes[:, 1] + 0.5 * h
    tw = targets[:, 2] - targets[:, 0] + 1.0
    th = targets[:, 3] - targets[:, 1] + 1.0
    tcx = targets[:, 0] + 0.5 * tw
    tcy = targets[:, 1] + 0.5 * th
    wx, wy, ww, wh = weights
    return torch.stack([wx * (tcx - cx) / w, wy * (tcy - cy) / h, ww * torch.log(tw / w), wh * torch.log(th / h)], dim=1)


def decode_boxes(boxes: torch.Tensor, deltas: torch.Tensor,
                 weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)) -> torch.Tensor:
    """Apply ``deltas`` to reference ``boxes`` (the inverse of :func:`encode_boxes`)."""
    w = boxes[:, 2] - boxes[:, 0] + 1.0
    h = boxes[:, 3] - boxes[:, 1] + 1.0
    cx = boxes[:, 0] + 0.5 * w
    cy = boxes[:, 1] + 0.5 * h
    wx, wy, ww, wh = weights
    dx, dy = deltas[:, 0] / wx, deltas[:, 1] / wy
    dw = (deltas[:, 2] / ww).clamp(max=BBOX_CLIP)
    dh = (deltas[:, 3] / wh).clamp(max=BBOX_CLIP)
    pcx, pcy = dx * w + cx, dy * h + cy
    pw, ph = torch.exp(dw) * w, torch.exp(dh) * h
    return torch.stack([pcx - 0.5 * pw, pcy - 0.5 * ph, pcx + 0.5 * pw - 1.0, pcy + 0.5 * ph - 1.0], dim=1)


def nms(boxes: torch.Tensor, scores: torch.Tensor, iou_threshold: float) -> torch.Tensor:
    """Greedy NMS: indices of the kept boxes, best score first.

    Boxes are visited by score (descending; ties by index); a box is dropped when its IoU
    (``+1`` convention) with an already kept box is *greater than* ``iou_threshold``.
    """
    if boxes.numel() == 0:
        return torch.zeros(0, dtype=torch.long, device=boxes.device)
    # stable descending order (ties keep the input order)
    order = torch.from_numpy(np.argsort(-scores.detach().cpu().numpy(), kind="stable").copy()).to(boxes.device)
    iou = box_iou(boxes[order], boxes[order]).detach().cpu().numpy()
    n = len(order)
    removed = np.zeros(n, dtype=bool)
    keep = []
    for i in range(n):
        if removed[i]:
            continue
        keep.append(i)
        removed |= iou[i] > iou_threshold
    return order[torch.as_tensor(keep, dtype=torch.long, device=boxes.device)]


def batched_nms(boxes: torch.Tensor, scores: torch.Tensor, groups: torch.Tensor, iou_threshold: float) -> torch.Tensor:
    """NMS applied within each group separately (boxes of different groups never suppress)."""
    if boxes.numel() == 0:
        return torch.zeros(0, dtype=torch.long, device=boxes.device)
    offset = groups.to(boxes.dtype)[:, None] * (boxes.max() + 2.0)
    return nms(boxes + offset, scores, iou_threshold)


def _bilinear_taps(y: torch.Tensor, x: torch.Tensor, h: int, w: int):
    """The 4 neighbour indices (into a flattened h×w map) and weights of bilinear samples at
    ``y, x``, with torchvision's rules: a point more than one pixel outside the map gives 0,
    the others are clamped to the border."""
    valid = ((y >= -1.0) & (y <= h) & (x >= -1.0) & (x <= w)).to(y.dtype)
    y = y.clamp(min=0.0)
    x = x.clamp(min=0.0)
    y0 = y.floor().long()
    x0 = x.floor().long()
    y_top = y0 >= h - 1
    x_top = x0 >= w - 1
    y0 = torch.where(y_top, torch.full_like(y0, h - 1), y0)
    x0 = torch.where(x_top, torch.full_like(x0, w - 1), x0)
    y1 = torch.where(y_top, y0, y0 + 1)
    x1 = torch.where(x_top, x0, x0 + 1)
    y = torch.where(y_top, y0.to(y.dtype), y)
    x = torch.where(x_top, x0.to(x.dtype), x)
    ly, lx = y - y0, x - x0
    hy, hx = 1.0 - ly, 1.0 - lx
    idx = torch.stack([y0 * w + x0, y0 * w + x1, y1 * w + x0, y1 * w + x1], dim=-1)
    wts = torch.stack([hy * hx, hy * lx, ly * hx, ly * lx], dim=-1) * valid[..., None]
    return idx, wts


def roi_align(features: torch.Tensor, rois: torch.Tensor, output_size: int | tuple[int, int],
              spatial_scale: float, sampling_ratio: int = 2, aligned: bool = True) -> torch.Tensor:
    """RoIAlign: ``(R, C, oh, ow)`` features of the regions ``rois`` on ``features`` (B, C, H, W).

    ``rois`` is ``(R, 5)``: ``(batch index, x0, y0, x1, y1)`` in *continuous* image coordinates
    (use :func:`to_continuous` for inclusive pixel boxes); ``spatial_scale`` maps them onto the
    feature map (1/stride). Each output bin averages ``sampling_ratio²`` bilinear samples at the
    bin's regular sub-grid; with ``aligned`` the box is shifted by −0.5 feature pixel so that
    sample points land on pixel centres (torchvision's ``aligned=True``); without it, a region
    is at least one feature pixel wide (the original Mask R-CNN code).
    """
    if isinstance(output_size, int):
        output_size = (output_size, output_size)
    oh, ow = output_size
    if sampling_ratio < 1:
        raise ValueError("sampling_ratio must be >= 1 (adaptive sampling is not supported)")
    c = features.shape[1]
    r = rois.shape[0]
    if r == 0:
        return features.new_zeros((0, c, oh, ow))
    offset = 0.5 if aligned else 0.0
    x0 = rois[:, 1] * spatial_scale - offset
    y0 = rois[:, 2] * spatial_scale - offset
    x1 = rois[:, 3] * spatial_scale - offset
    y1 = rois[:, 4] * spatial_scale - offset
    rw, rh = x1 - x0, y1 - y0
    if not aligned:
        rw, rh = rw.clamp(min=1.0), rh.clamp(min=1.0)
    bw, bh = rw / ow, rh / oh
    sr = sampling_ratio
    # sample offsets within the roi, in bins: (bin + (k + 0.5) / sr)
    gy = (torch.arange(oh, dtype=features.dtype, device=features.device)[:, None]
          + (torch.arange(sr, dtype=features.dtype, device=features.device)[None, :] + 0.5) / sr).reshape(-1)
    gx = (torch.arange(ow, dtype=features.dtype, device=features.device)[:, None]
          + (torch.arange(sr, dtype=features.dtype, device=features.device)[None, :] + 0.5) / sr).reshape(-1)
    ys = y0[:, None] + gy[None, :] * bh[:, None]  # (R, oh*sr)
    xs = x0[:, None] + gx[None, :] * bw[:, None]  # (R, ow*sr)
    # Every output bin is a fixed linear combination of feature pixels (boxes carry no gradient):
    # build that interpolation matrix A (R·oh·ow × H·W) and take A @ features, so that the
    # backward pass is one matrix product too (scattered index gradients are slow on CPUs).
    h, w = features.shape[2], features.shape[3]
    py = ys.detach()[:, :, None].expand(r, oh * sr, ow * sr)
    px = xs.detach()[:, None, :].expand(r, oh * sr, ow * sr)
    idx, wts = _bilinear_taps(py, px, h, w)  # (R, oh*sr, ow*sr, 4)
    # row of each sample: its roi and output bin
    rows = (torch.arange(r, device=features.device)[:, None, None] * (oh * ow)
            + (torch.arange(oh * sr, device=features.device) // sr)[None, :, None] * ow
            + (torch.arange(ow * sr, device=features.device) // sr)[None, None, :])
    rows = rows[..., None].expand_as(idx)
    batch = rois[:, 0].long()
    cols = idx + (batch * (h * w))[:, None, None, None]
    a = torch.zeros(r * oh * ow, features.shape[0] * h * w, dtype=features.dtype, device=features.device)
    a.index_put_((rows.reshape(-1), cols.reshape(-1)), wts.reshape(-1) / (sr * sr), accumulate=True)
    flat = features.permute(0, 2, 3, 1).reshape(-1, c)  # (B·H·W, C)
    return (a @ flat).reshape(r, oh, ow, c).permute(0, 3, 1, 2)
