"""The cut's edge side from the observed offsets, with the handle's side-face bias removed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrg_pipeline.motion.primitives import PrimitiveInputs
from mrg_pipeline.motion.primitives.cut import CAMERA_POSITION, edge_rest_direction, on_handle_axis, side_face_bias
from mrg_pipeline.types import Relation


def test_side_face_bias_points_to_the_camera_and_is_a_few_mm() -> None:
    g = np.array([0.35, -0.22, 0.02])
    inputs = PrimitiveInputs(Relation.CUT, tuple(g), (0.0, 1.0, 0.0), (0.5, -0.2, 0.05), 0.021, 0.05)
    b = side_face_bias(inputs)
    toward = np.asarray(CAMERA_POSITION) - g
    toward[2] = 0.0
    assert b[2] == 0.0 and b @ toward > 0.99 * np.linalg.norm(b) * np.linalg.norm(toward)
    assert 0.003 < np.linalg.norm(b) < 0.008


def test_edge_side_survives_the_side_face_bias() -> None:
    # a knife along world y, its blade centre 3 mm toward +x (the edge side) of the handle's
    # axis; the camera (at +x) sees the handle's +x side face, so the handle's seen middle lies
    # a few mm toward +x, past the blade's centre: the raw offset points to -x
    axis_pt = np.array([0.35, -0.22, 0.02])
    base = PrimitiveInputs(Relation.CUT, tuple(axis_pt), (0.0, 1.0, 0.0), (0.5, -0.2, 0.05), 0.021, 0.05)
    seen = axis_pt + side_face_bias(base)
    blade = axis_pt + np.array([0.003, 0.1, -0.015])
    inputs = PrimitiveInputs(Relation.CUT, tuple(seen), (0.0, 1.0, 0.0), (0.5, -0.2, 0.05), 0.021, 0.05,
                             functional_offset=tuple(blade - seen))
    assert (blade - seen)[0] < 0
    assert edge_rest_direction(inputs)[0] > 0.99


def test_on_handle_axis_takes_the_bias_off_across_the_handle_only() -> None:
    # a handle along (cos 20°, sin 20°): the seen middle lies off its axis toward the camera
    axis = np.array([math.cos(math.radians(20.0)), math.sin(math.radians(20.0)), 0.0])
    axis_pt = np.array([0.35, -0.22, 0.02])
    base = PrimitiveInputs(Relation.CUT, tuple(axis_pt), tuple(axis), (0.5, -0.2, 0.05), 0.021, 0.05)
    bias = side_face_bias(base)
    seen = axis_pt + bias
    blade = axis_pt + 0.1 * axis + np.array([0.0, 0.0, -0.015])
    inputs = PrimitiveInputs(Relation.CUT, tuple(seen), tuple(axis), (0.5, -0.2, 0.05), 0.021, 0.05,
                             functional_offset=tuple(blade - seen))
    on = on_handle_axis(inputs)
    moved = np.asarray(on.grasp_point) - seen
    across = np.array([-axis[1], axis[0], 0.0])
    assert moved @ axis == pytest.approx(0.0, abs=1e-12)  # along the handle: left as seen
    assert (np.asarray(on.grasp_point) - axis_pt) @ across == pytest.approx(0.0, abs=1e-6)  # on the axis
    assert np.asarray(on.grasp_point) + np.asarray(on.functional_offset) == pytest.approx(blade)  # blade put
    assert on.edge_direction == pytest.approx(tuple(edge_rest_direction(inputs)))  # from the seen point
