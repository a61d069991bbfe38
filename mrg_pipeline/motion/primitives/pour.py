"""Pour: carry a held container's opening over the target and tilt its lip down."""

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
from mrg_pipeline.motion.primitives.tilt import held_hull, tilt_sequence, untilt

POUR_ANGLE = math.radians(125.0)
#: Height of the pouring lip over the target rim (m).
POUR_LIP_HEIGHT = 0.05


def pour(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the container, carry its opening over the target, tilt it 110° so that its lip
    (the rim point that goes lowest) stays 3 cm above the target's rim over the effect point;
    hold 2 s; turn upright. ``variant.action`` picks the tilt direction (:func:`target_directions`)."""
    g = grasp_frame(inputs, variant)
    lift = lift_height(inputs)
    f0 = functional_point(inputs)
    e = np.asarray(inputs.effect_point, float)
    w = target_directions(e)[variant.action % 4]
    r_lip = inputs.held_opening_radius if inputs.held_opening_radius > 0 else 0.03
    lip0 = f0 + r_lip * w
    lip_target = np.array([e[0], e[1], inputs.rim_height + POUR_LIP_HEIGHT])
    over = carry(g, np.eye(3), f0, np.array([e[0], e[1], f0[2] + lift]))
    tilt = tilt_sequence(inputs, g, lip0, lip_target, w, POUR_ANGLE, "tilt", 2.0,
                          held_hull(inputs), inputs.rim_height + 0.01)
    return grasp_phase(inputs, g, lift) + [
        Waypoint("transport", over),
        *tilt,
        *untilt(tilt),
        Waypoint("upright", over, linear=True),
    ]
