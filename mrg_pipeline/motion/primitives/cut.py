"""Cut: turn a held blade edge-down over the target and press it through."""

from __future__ import annotations

import math

import numpy as np

from mrg_pipeline.motion.primitives.base import (
    UP,
    GraspVariant,
    PrimitiveInputs,
    Waypoint,
    carry,
    functional_point,
    grasp_frame,
    grasp_phase,
    handle_direction,
    horizontal,
    lift_height,
    rot,
    unit,
)

CUT_PITCH = math.radians(30.0)
#: Press the blade edge to this fraction of the target's height (success: ≤ 20%).
CUT_DEPTH_FRACTION = 0.1
DEFAULT_BLADE_HALF_WIDTH = 0.015


def cut(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the knife, roll it 90° about its handle so the edge faces down, pitch the blade
    tip down (30°, or 45°/15° by ``variant.action``), bring the edge point under the blade
    centre 3 cm over the target at the effect point, press it down to 10% of the target's
    height (linear, 0.5 s hold), withdraw."""
    g = grasp_frame(inputs, variant)
    lift = lift_height(inputs)
    f0 = functional_point(inputs)
    e = np.asarray(inputs.effect_point, float)
    dh = handle_direction(inputs)
    if inputs.edge_direction is not None:
        ed = unit(horizontal(np.asarray(inputs.edge_direction, float)))
    else:
        off = horizontal(np.asarray(inputs.functional_offset, float))
        ed = unit(off - (off @ dh) * dh, np.cross(UP, dh))
    hw = inputs.functional_half_width if inputs.functional_half_width > 0 else DEFAULT_BLADE_HALF_WIDTH
    roll = rot(np.cross(ed, -UP), math.pi / 2)
    pitch = (CUT_PITCH, math.radians(45.0), math.radians(15.0))[variant.action % 3]
    q = rot(np.cross(UP, dh), pitch) @ roll
    edge0 = f0 + hw * ed
    above = np.array([e[0], e[1], inputs.target_height + 0.03])
    press = np.array([e[0], e[1], CUT_DEPTH_FRACTION * inputs.target_height])
    return grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, np.eye(3), f0, np.array([e[0], e[1], f0[2] + lift]))),
        Waypoint("align", carry(g, q, edge0, above)),
        Waypoint("press", carry(g, q, edge0, press), dwell_s=0.5, linear=True, contact=True),
        Waypoint("withdraw", carry(g, q, edge0, above), linear=True),
    ]
