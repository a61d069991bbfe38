"""Dump: carry a held plate or pan over the target and flip it."""

from __future__ import annotations

import math

import numpy as np

from mrg_pipeline.motion.primitives.base import (
    GraspVariant,
    PrimitiveInputs,
    Waypoint,
    carry,
    functional_point,
    grasp_frame,
    grasp_phase,
    lift_height,
    target_directions,
)
from mrg_pipeline.motion.primitives.tilt import tilt_sequence, untilt

DUMP_ANGLE = math.radians(120.0)
#: Height of the held contents centre over the target's top while flipped (m).
DUMP_HEIGHT = 0.12


def dump(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the plate/pan, carry its contents centre over the target, flip it 120° (its surface 30°
    past vertical, so contents slide off) keeping the contents centre 12 cm above
    the target's top; hold 1.5 s; turn back upright. (135° needs ≥ 16 cm and is often out of
    the wrist's reach with a 10 cm handle offset.)"""
    g = grasp_frame(inputs, variant)
    lift = lift_height(inputs)
    f0 = functional_point(inputs)
    e = np.asarray(inputs.effect_point, float)
    w = target_directions(e)[variant.action % 4]
    over = carry(g, np.eye(3), f0, np.array([e[0], e[1], f0[2] + lift]))
    target = np.array([e[0], e[1], inputs.target_height + DUMP_HEIGHT])
    flip = tilt_sequence(inputs, g, f0, target, w, DUMP_ANGLE, "flip", 1.5)
    # back through the flip's own waypoints: a joint move straight back upright passed the
    # arm under the table
    return grasp_phase(inputs, g, lift) + [
        Waypoint("transport", over),
        *flip,
        *untilt(flip),
        Waypoint("upright", over, linear=True),
    ]
