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
    rim_opening_center,
    rim_pinch,
    rim_pinch_direction,
    target_directions,
    yaw_to,
)
from mrg_pipeline.motion.primitives.pour import RIM_PINCH_ACTIONS
from mrg_pipeline.motion.primitives.tilt import held_hull, tilt_sequence, untilt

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
    e = np.asarray(inputs.effect_point, float)
    target = np.array([e[0], e[1], inputs.target_height + DUMP_HEIGHT])
    if rim_pinch(inputs):
        # pinched at the rim (base.rim_pinch), flipped over the far side, turned about z on
        # the way so that side faces the chosen direction; carried along straight paths
        w = target_directions(e)[RIM_PINCH_ACTIONS[variant.action % 4]]
        f0 = rim_opening_center(inputs)
        yaw = yaw_to(-rim_pinch_direction(inputs), w)
        over = carry(g, yaw, f0, np.array([e[0], e[1], f0[2] + lift]))
        flip = tilt_sequence(inputs, g, f0, target, w, DUMP_ANGLE, "flip", 1.5, held_hull(inputs),
                             inputs.target_height + 0.01, yaw=yaw, linear_first=True)
        return grasp_phase(inputs, g, lift) + [
            Waypoint("transport", over, linear=True),
            *flip,
            *untilt(flip),
            Waypoint("upright", over),
        ]
    f0 = functional_point(inputs)
    w = target_directions(e)[variant.action % 4]
    over = carry(g, np.eye(3), f0, np.array([e[0], e[1], f0[2] + lift]))
    flip = tilt_sequence(inputs, g, f0, target, w, DUMP_ANGLE, "flip", 1.5)
    # back through the flip's own waypoints: a joint move straight back upright passed the
    # arm under the table
    return grasp_phase(inputs, g, lift) + [
        Waypoint("transport", over),
        *flip,
        *untilt(flip),
        Waypoint("upright", over, linear=True),
    ]
