"""An object's extent past its detected box (stages/extent.py), on depth images rendered by hand:
a camera 0.7 m above the table looking straight down (about the scenes' distance), so a surface
h above the table reads 0.7 − h."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mrg_pipeline.sim.camera import add_depth_noise
from mrg_pipeline.stages.extent import MAX_GROWTH, object_extent
from mrg_pipeline.types import Box, CameraIntrinsics, Capture, Pose

W, H = 200, 120
CAMERA_HEIGHT = 0.7


def _capture(*blocks: tuple[int, int, int, int, float]) -> Capture:
    """Table at depth CAMERA_HEIGHT with blocks ``(u0, v0, u1, v1, height)`` (inclusive pixels) on it."""
    depth = np.full((H, W), CAMERA_HEIGHT, np.float32)
    for u0, v0, u1, v1, h in blocks:
        depth[v0:v1 + 1, u0:u1 + 1] = CAMERA_HEIGHT - h
    # optical frame: x right, y down, z forward = world −z
    return Capture(rgb=np.zeros((H, W, 3), np.uint8), depth=depth,
                   intrinsics=CameraIntrinsics(W, H, 100.0, 100.0, W / 2, H / 2),
                   camera_pose=Pose((0.0, 0.0, CAMERA_HEIGHT), (0.0, 1.0, 0.0, 0.0)), stamp_ns=0)


def _seed(cap: Capture, box: Box) -> np.ndarray:
    """Every pixel of the box above the table (what a segmenter would label as the object)."""
    return cap.depth[int(box.y0):int(box.y1) + 1, int(box.x0):int(box.x1) + 1] < CAMERA_HEIGHT - 0.001


BAR = (40, 50, 140, 60, 0.01)  # a 1 cm high bar, 101 × 11 px
CUT = Box(40.0, 50.0, 90.0, 60.0)  # a detection that stops halfway along it


def test_a_box_that_stops_short_is_grown_to_the_object_along_the_missing_side_only():
    cap = _capture(BAR)
    assert object_extent(cap, CUT, _seed(cap, CUT)) == Box(40.0, 50.0, 115.0, 60.0)  # capped: 90 + 0.5 × 51
    whole = Box(40.0, 50.0, 140.0, 60.0)
    assert object_extent(cap, whole, _seed(cap, whole)) == whole
    assert object_extent(cap, CUT, _seed(cap, CUT), max_growth=2.0) == whole


def test_no_side_moves_further_than_max_growth_nor_in():
    cap = _capture((10, 10, 190, 110, 0.05))
    box = Box(80.0, 50.0, 119.0, 69.0)
    grown = object_extent(cap, box, _seed(cap, box))
    assert grown == Box(80.0 - int(MAX_GROWTH * 40), 50.0 - int(MAX_GROWTH * 20),
                        119.0 + int(MAX_GROWTH * 40), 69.0 + int(MAX_GROWTH * 20))
    big = Box(20.0, 20.0, 180.0, 100.0)  # larger than the object seen in it: kept
    assert object_extent(_capture(BAR), big, _seed(_capture(BAR), big)) == big


def test_a_neighbour_behind_a_depth_jump_is_not_taken():
    # a 6 cm block touches the 1 cm bar's end: 5 cm of depth between them
    cap = _capture(BAR, (141, 40, 170, 70, 0.06))
    box = Box(40.0, 50.0, 130.0, 60.0)
    assert object_extent(cap, box, _seed(cap, box), max_growth=2.0) == Box(40.0, 50.0, 140.0, 60.0)
    # a gentle slope (1 mm a pixel) is one surface: followed
    ramp = _capture(BAR)
    ramp.depth[50:61, 141:171] = CAMERA_HEIGHT - 0.01 - 0.001 * np.arange(1, 31)[None, :]
    assert object_extent(ramp, box, _seed(ramp, box), max_growth=2.0).x1 == 170.0


def test_small_differences_and_empty_seeds_leave_the_box_as_it_is():
    cap = _capture(BAR)
    near = Box(40.0, 50.0, 132.0, 60.0)  # 8 px short of a 93 px box: within 10 %
    assert object_extent(cap, near, _seed(cap, near)) == near
    assert object_extent(cap, CUT, np.zeros((11, 51), bool)) == CUT
    flat = _capture()  # nothing stands on the table: nothing to grow to
    assert object_extent(flat, CUT, np.ones((11, 51), bool)) == CUT
    with pytest.raises(ValueError, match="seed of shape"):
        object_extent(cap, CUT, np.ones((10, 51), bool))


def test_pixels_without_a_reading_are_not_the_object():
    cap = _capture(BAR)
    cap.depth[50:61, 100:141] = 0.0  # the bar's far half unseen
    assert object_extent(cap, CUT, _seed(cap, CUT), max_growth=2.0) == Box(40.0, 50.0, 99.0, 60.0)


def test_the_extent_survives_the_cameras_depth_noise():
    # D435i-like noise (σ = 0.005 d² = 2.5 mm at 0.7 m, rounded to mm) on a 1 cm bar: the median
    # filter keeps the table out and the bar whole, to within the 3 px a side may differ unmoved
    clean = _capture(BAR)
    noisy = dataclasses.replace(clean, depth=add_depth_noise(clean.depth, np.random.default_rng(3)))
    grown = object_extent(noisy, CUT, _seed(clean, CUT), max_growth=2.0)
    assert (grown.x0, grown.y0, grown.y1) == (40.0, 50.0, 60.0)
    assert abs(grown.x1 - 140.0) <= 3
