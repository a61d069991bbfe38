"""Image-box geometry in numpy, with the IoU convention of Lu et al. 2016.

Boxes are pixel corners ``(x0, y0, x1, y1)`` with *inclusive* pixel indices, so a box's width
is ``x1 − x0 + 1`` (a one-pixel box has area 1) and

    IoU(a, b) = |a ∩ b| / (|a| + |b| − |a ∩ b|),  |a ∩ b| = max(0, min(x1) − max(x0) + 1) · max(0, min(y1) − max(y0) + 1).

This is the convention of Lu et al.'s visual-relationship evaluation code (the ``+1``), which
the paper's RR@k/PR@k follow; it is used for task recognition and for scoring alike.
"""

from __future__ import annotations

from mrg_pipeline.types import Box


def area(b: Box) -> float:
    return max(0.0, b.x1 - b.x0 + 1.0) * max(0.0, b.y1 - b.y0 + 1.0)


def intersection(a: Box, b: Box) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0) + 1.0
    h = min(a.y1, b.y1) - max(a.y0, b.y0) + 1.0
    return max(0.0, w) * max(0.0, h)


def iou(a: Box, b: Box) -> float:
    """Intersection over union with inclusive pixel corners (0 for empty boxes)."""
    inter = intersection(a, b)
    union = area(a) + area(b) - inter
    return inter / union if union > 0 else 0.0


def union_box(a: Box, b: Box) -> Box:
    """The smallest box holding both (the phrase box of a subject–object pair)."""
    return Box(min(a.x0, b.x0), min(a.y0, b.y0), max(a.x1, b.x1), max(a.y1, b.y1))
