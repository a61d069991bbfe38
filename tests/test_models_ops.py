"""Box ops of the models, against hand-worked cases: IoU (+1), encode/decode, NMS, RoIAlign."""

from __future__ import annotations

import math

import pytest
import torch

from mrg_pipeline.boxes import iou as np_iou
from mrg_pipeline.models.ops import (box_area, box_iou, clip_boxes, decode_boxes, encode_boxes, intersection_over_first,
                                     nms, roi_align, to_continuous, union_boxes)
from mrg_pipeline.types import Box


def test_iou_matrix_uses_inclusive_pixels():
    a = torch.tensor([[0.0, 0.0, 9.0, 9.0], [5.0, 5.0, 5.0, 5.0]])
    b = torch.tensor([[0.0, 0.0, 9.0, 9.0], [5.0, 0.0, 14.0, 9.0], [20.0, 20.0, 29.0, 29.0]])
    m = box_iou(a, b)
    assert m.shape == (2, 3)
    assert box_area(a).tolist() == [100.0, 1.0]  # a one-pixel box has area 1
    assert m[0, 0] == pytest.approx(1.0)
    # 10×10 boxes overlapping on columns 5..9: 50 / (100 + 100 − 50)
    assert m[0, 1] == pytest.approx(50 / 150)
    assert m[0, 2] == 0.0
    assert m[1, 0] == pytest.approx(1 / 100)  # the pixel (5, 5) inside a 10×10 box
    # without +1 the same numbers differ (continuous corners)
    assert box_iou(a, b, plus_one=False)[0, 1] == pytest.approx(36 / (81 + 81 - 36))  # 4 × 9 overlap of 9 × 9
    # agrees with the project's numpy IoU
    for i in range(2):
        for j in range(3):
            assert m[i, j] == pytest.approx(np_iou(Box(*a[i].tolist()), Box(*b[j].tolist())))


def test_union_clip_and_inside():
    a = torch.tensor([[10.0, 20.0, 30.0, 40.0]])
    b = torch.tensor([[0.0, 25.0, 15.0, 60.0]])
    assert union_boxes(a, b).tolist() == [[0.0, 20.0, 30.0, 60.0]]
    assert clip_boxes(torch.tensor([[-5.0, -1.0, 700.0, 479.5]]), 640, 480).tolist() == [[0.0, 0.0, 639.0, 479.0]]
    # b's part inside a: x 10..15 (6) × y 25..40 (16) of b's 16 × 36
    assert intersection_over_first(b, a)[0, 0] == pytest.approx(6 * 16 / (16 * 36))
    assert to_continuous(a).tolist() == [[10.0, 20.0, 31.0, 41.0]]


def test_encode_decode_round_trip_and_hand_values():
    ref = torch.tensor([[0.0, 0.0, 9.0, 19.0]])  # w 10, h 20, centre (5, 10)
    tgt = torch.tensor([[5.0, 0.0, 14.0, 39.0]])  # w 10, h 40, centre (10, 20)
    d = encode_boxes(ref, tgt)
    assert d[0].tolist() == pytest.approx([0.5, 0.5, 0.0, math.log(2.0)])
    assert decode_boxes(ref, d)[0].tolist() == pytest.approx(tgt[0].tolist(), abs=1e-5)
    g = torch.Generator().manual_seed(0)
    boxes = torch.rand(50, 2, generator=g) * 300
    boxes = torch.cat([boxes, boxes + 5 + torch.rand(50, 2, generator=g) * 100], dim=1)
    targets = boxes + torch.randn(50, 4, generator=g) * 3
    w = (10.0, 10.0, 5.0, 5.0)
    back = decode_boxes(boxes, encode_boxes(boxes, targets, w), w)
    assert torch.allclose(back, targets, atol=1e-3)


def test_nms_on_a_handmade_set():
    boxes = torch.tensor([
        [0.0, 0.0, 9.0, 9.0],  # 0: score .9, kept
        [1.0, 0.0, 10.0, 9.0],  # 1: IoU with 0 = 90/110 = .818 -> dropped
        [5.0, 0.0, 14.0, 9.0],  # 2: IoU with 0 = 50/150 = .333 -> kept at 0.5
        [20.0, 20.0, 29.0, 29.0],  # 3: disjoint -> kept
        [6.0, 0.0, 15.0, 9.0],  # 4: IoU with 2 = 90/110 -> dropped
    ])
    scores = torch.tensor([0.9, 0.8, 0.7, 0.3, 0.75])
    assert nms(boxes, scores, 0.5).tolist() == [0, 4, 3]  # 4 (.75) beats 2 (.7), then suppresses it
    assert nms(boxes, scores, 0.3).tolist() == [0, 4, 3]
    assert nms(boxes, scores, 0.85).tolist() == [0, 1, 4, 2, 3]
    assert nms(boxes[:0], scores[:0], 0.5).tolist() == []
    # ties keep the input order
    assert nms(boxes[:2], torch.tensor([0.5, 0.5]), 0.5).tolist() == [0]


def _bilinear(f, y, x):
    """Hand bilinear interpolation on a 2-D list (points inside the map)."""
    y0, x0 = int(math.floor(y)), int(math.floor(x))
    y1, x1 = min(y0 + 1, len(f) - 1), min(x0 + 1, len(f[0]) - 1)
    ly, lx = y - y0, x - x0
    return (f[y0][x0] * (1 - ly) * (1 - lx) + f[y0][x1] * (1 - ly) * lx
            + f[y1][x0] * ly * (1 - lx) + f[y1][x1] * ly * lx)


def test_roi_align_against_hand_computed_bilinear_values():
    # f(y, x) = 10 y + x on a 4×5 map: bilinear interpolation is exact for a linear function
    f = [[10.0 * y + x for x in range(5)] for y in range(4)]
    feat = torch.tensor(f).view(1, 1, 4, 5)
    # aligned: roi (1, 1)–(3, 3) in map pixels -> shifted to (0.5, 0.5)–(2.5, 2.5);
    # one output bin with sampling ratio 1 samples the centre (1.5, 1.5)
    out = roi_align(feat, torch.tensor([[0.0, 1.0, 1.0, 3.0, 3.0]]), 1, 1.0, sampling_ratio=1, aligned=True)
    assert out.item() == pytest.approx(10 * 1.5 + 1.5)
    # 2×2 bins, sampling ratio 2: bin (0, 0) averages samples at y, x ∈ {0.75, 1.25} (shifted box 0.5..2.5)
    out = roi_align(feat, torch.tensor([[0.0, 1.0, 1.0, 3.0, 3.0]]), 2, 1.0, sampling_ratio=2, aligned=True)
    pts = [0.75, 1.25]
    want00 = sum(_bilinear(f, y, x) for y in pts for x in pts) / 4
    assert out[0, 0, 0, 0].item() == pytest.approx(want00)
    assert out[0, 0, 1, 1].item() == pytest.approx(sum(_bilinear(f, y, x) for y in (1.75, 2.25) for x in (1.75, 2.25)) / 4)
    # a non-linear map checks the interpolation weights themselves
    g = [[float((3 * y + x) ** 2 % 7) for x in range(5)] for y in range(4)]
    gt = torch.tensor(g).view(1, 1, 4, 5)
    out = roi_align(gt, torch.tensor([[0.0, 0.2, 0.6, 3.8, 2.9]]), (1, 2), 1.0, sampling_ratio=1, aligned=False)
    # not aligned: box (0.2, 0.6)–(3.8, 2.9), bins 1.8 wide and 2.3 high; centres x = 1.1, 2.9; y = 1.75
    assert out[0, 0, 0, 0].item() == pytest.approx(_bilinear(g, 1.75, 1.1))
    assert out[0, 0, 0, 1].item() == pytest.approx(_bilinear(g, 1.75, 2.9))
    # spatial scale: the same roi given in image pixels of a stride-2 map
    out2 = roi_align(gt, torch.tensor([[0.0, 0.4, 1.2, 7.6, 5.8]]), (1, 2), 0.5, sampling_ratio=1, aligned=False)
    assert torch.allclose(out, out2)


def test_roi_align_border_rules_batches_and_gradients():
    feat = torch.arange(2 * 3 * 4 * 4, dtype=torch.float32).view(2, 3, 4, 4).requires_grad_(True)
    # a sample more than one pixel outside the map contributes 0; one within a pixel is clamped
    far = roi_align(feat, torch.tensor([[0.0, -10.0, -10.0, -8.0, -8.0]]), 1, 1.0, 1, aligned=False)
    assert far.abs().sum().item() == 0.0
    near = roi_align(feat, torch.tensor([[0.0, -1.0, -1.0, 0.0, 0.0]]), 1, 1.0, 1, aligned=False)
    assert near[0, :, 0, 0].tolist() == pytest.approx(feat[0, :, 0, 0].tolist())  # clamped to pixel (0, 0)
    # rois of different images read their own image
    rois = torch.tensor([[1.0, 0.0, 0.0, 2.0, 2.0], [0.0, 0.0, 0.0, 2.0, 2.0]])
    out = roi_align(feat, rois, 2, 1.0, 2, aligned=True)
    assert out.shape == (2, 3, 2, 2)
    assert torch.allclose(out[0], roi_align(feat[1:], rois[:1] * torch.tensor([0.0, 1, 1, 1, 1]), 2, 1.0, 2)[0])
    out.sum().backward()
    assert feat.grad is not None and feat.grad[0].sum() > 0 and feat.grad[1].sum() > 0
