"""Box geometry, by hand, with Lu et al.'s inclusive-pixel (+1) convention."""

from __future__ import annotations

import pytest

from mrg_pipeline.boxes import area, iou, union_box
from mrg_pipeline.types import Box


def test_one_pixel_box_has_area_one():
    assert area(Box(3, 4, 3, 4)) == 1
    assert area(Box(0, 0, 9, 4)) == 50
    assert area(Box(5, 5, 4, 4)) == 0  # empty


def test_iou_by_hand():
    a = Box(0, 0, 9, 9)  # 100 px
    b = Box(5, 0, 14, 9)  # 100 px, overlap 5 x 10 = 50
    assert iou(a, b) == pytest.approx(50 / 150)
    assert iou(a, a) == 1.0
    assert iou(a, Box(10, 10, 19, 19)) == 0.0  # touching corners do not overlap
    assert iou(a, Box(9, 9, 18, 18)) == pytest.approx(1 / 199)  # one shared pixel


def test_iou_exactly_one_half():
    # a 10x10 box against a 10x20 box containing it: 100 / 200
    assert iou(Box(0, 0, 9, 9), Box(0, 0, 9, 19)) == 0.5


def test_union_box():
    assert union_box(Box(0, 5, 3, 9), Box(2, 0, 8, 4)) == Box(0, 0, 8, 9)
