"""An object's extent past its detected box, from depth: the crop the affordance stage segments.

A detector's box can stop short of the object: on the shipped AR-Net's inter split a ladle's
box often ends where its handle meets the head (17–32 px short on two sides, 13–35 % of the
box's width or height), so the crop that AffNet segments holds no scoop part and the scoop has
no head to plan with. AffNet itself
labels only the box's pixels (its training boxes were jittered by ±10 %, not cut by a quarter),
so the missing part has to be found another way. The table is the plane z = 0 of the world
frame, so whatever stands on it is seen in depth.

:func:`object_extent` grows a box to the object's depth-connected extent (the learned methods
call it for the grasped tool only, when its crop shows almost none of the part it works with:
:meth:`~mrg_pipeline.methods.arnet.LearnedMethod.segment`):

1. **Window.** The box widened by ``max_growth`` × its width and height on each side (clipped
   to the image): no side moves further than that.
2. **Height.** Each pixel's depth is lifted to the world frame; ``h(u, v)`` is the point's
   height above the table (pixels with no reading are below every threshold), median-filtered
   over 5 × 5 pixels so that a noisy table does not pass for an object.
3. **Object pixels.** ``h > min_height``, less the pixels on a *depth edge*: one whose depth
   differs from a 4-neighbour's by more than ``depth_step`` (where one object ends in front of
   another, or of the table, the depth jumps; along one object it changes by millimetres).
4. **Components.** 4-connected components of the object pixels; those holding the seed (the
   pixels AffNet labelled as the object in the box) are kept, except pieces holding fewer than
   a fifth of the largest one's seed pixels (seed pixels that spill onto a neighbour); then
   the object pixels 4-adjacent to them (the object's own edge pixels) are added back.
5. **Box.** Each side of the box moves out to the kept components' bounding box where that lies
   beyond it by more than ``min_gain`` × the box's size (and at least 3 px); the other sides
   stay, and no side moves in. Differences within AffNet's training jitter (±10 %) are left
   alone, so a box that is whole, or nearly, is kept as it is.
"""

from __future__ import annotations

import cv2
import numpy as np

from mrg_pipeline.stages.affordance import lift_pixels
from mrg_pipeline.types import Box, Capture

#: Height above the table (m) from which a pixel belongs to an object: the 5 × 5 median of a table
#: seen with the camera's depth noise stays under it; a flat blade lying on the table (seen 2–3.5
#: mm up) is partly under it, its spine and handle over it.
MIN_HEIGHT = 0.003
#: Depth jump (m) between 4-neighbours that separates two surfaces.
DEPTH_STEP = 0.02
#: How far a side may move out, as a fraction of the box's width or height.
MAX_GROWTH = 0.5
#: A side moves only where the object reaches past it by more than this fraction of the box's size
#: (AffNet was trained on boxes jittered by up to ±10 %: within that, the crop is as in training).
MIN_GAIN = 0.1
MIN_GAIN_PX = 3
#: Seeded components with fewer than this fraction of the largest one's seed pixels are dropped.
SEED_FRACTION = 0.2

_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def _heights(capture: Capture, u0: int, v0: int, u1: int, v1: int) -> np.ndarray:
    """Median-filtered height above the table of the pixels of the window (−1 where no reading)."""
    vs, us = np.mgrid[v0:v1 + 1, u0:u1 + 1]
    pts, ok = lift_pixels(us.ravel(), vs.ravel(), capture)
    z = np.full(us.size, -1.0)
    z[ok] = pts[:, 2]
    return cv2.medianBlur(z.reshape(us.shape).astype(np.float32), 5)


def _depth_edges(d: np.ndarray, step: float) -> np.ndarray:
    """Pixels whose depth differs from a 4-neighbour's by more than ``step``."""
    edge = np.zeros(d.shape, bool)
    dx = np.abs(np.diff(d, axis=1)) > step
    dy = np.abs(np.diff(d, axis=0)) > step
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:, :] |= dy
    edge[:-1, :] |= dy
    return edge


def object_extent(capture: Capture, box: Box, seed: np.ndarray, *, min_height: float = MIN_HEIGHT,
                  depth_step: float = DEPTH_STEP, max_growth: float = MAX_GROWTH,
                  min_gain: float = MIN_GAIN) -> Box:
    """``box`` grown to the depth-connected extent of the object whose pixels ``seed`` marks.

    ``seed`` is a boolean mask over the box's pixels (``(y1 − y0 + 1, x1 − x0 + 1)`` of the
    integer box, as a :class:`~mrg_pipeline.stages.affordance.PartMask`'s labels). The result
    contains ``box``; it is ``box`` itself when the seed is empty or nothing reaches past it
    (module docstring)."""
    height, width = capture.depth.shape
    bx0, by0, bx1, by1 = int(box.x0), int(box.y0), int(box.x1), int(box.y1)
    bw, bh = bx1 - bx0 + 1, by1 - by0 + 1
    if seed.shape != (bh, bw):
        raise ValueError(f"seed of shape {seed.shape} for a box of {bh}×{bw} pixels")
    if not seed.any():
        return box
    u0, v0 = max(0, int(bx0 - max_growth * bw)), max(0, int(by0 - max_growth * bh))
    u1, v1 = min(width - 1, int(bx1 + max_growth * bw)), min(height - 1, int(by1 + max_growth * bh))
    depth = capture.depth[v0:v1 + 1, u0:u1 + 1].astype(np.float32)
    object_px = _heights(capture, u0, v0, u1, v1) > min_height
    core = object_px & ~_depth_edges(depth, depth_step)
    _, comp = cv2.connectedComponents(core.astype(np.uint8), connectivity=4)
    seeds = np.zeros(core.shape, bool)
    seeds[by0 - v0:by1 - v0 + 1, bx0 - u0:bx1 - u0 + 1] = seed
    ids, counts = np.unique(comp[seeds & core], return_counts=True)
    counts, ids = counts[ids > 0], ids[ids > 0]
    if not len(ids):
        return box
    kept = np.isin(comp, ids[counts >= SEED_FRACTION * counts.max()])
    kept = cv2.dilate(kept.astype(np.uint8), _CROSS).astype(bool) & object_px  # the edge pixels back
    rows, cols = np.nonzero(kept)
    gain_x, gain_y = max(MIN_GAIN_PX, min_gain * bw), max(MIN_GAIN_PX, min_gain * bh)
    ex0, ey0, ex1, ey1 = cols.min() + u0, rows.min() + v0, cols.max() + u0, rows.max() + v0
    return Box(float(ex0) if box.x0 - ex0 > gain_x else box.x0,
               float(ey0) if box.y0 - ey0 > gain_y else box.y0,
               float(ex1) if ex1 - box.x1 > gain_x else box.x1,
               float(ey1) if ey1 - box.y1 > gain_y else box.y1)
