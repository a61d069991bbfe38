"""Motion primitives: one per relation (DESIGN §7), from observed points to Cartesian waypoints.

``base`` holds what they share (inputs, waypoints, grasp frames, held-body algebra; its
docstring states the conventions); each relation has its own module; this package maps
relations to primitives and lists the variants the planner tries.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from mrg_pipeline.motion.primitives.base import (
    GraspVariant,
    PrimitiveInputs,
    Waypoint,
    carry,
    grasp_frame,
    held_and_target,
    rot,
)
from mrg_pipeline.motion.primitives.contain import contain
from mrg_pipeline.motion.primitives.cut import cut
from mrg_pipeline.motion.primitives.dump import dump
from mrg_pipeline.motion.primitives.pour import POUR_ANGLE, pour
from mrg_pipeline.motion.primitives.scoop import scoop
from mrg_pipeline.motion.primitives.wipe import wipe
from mrg_pipeline.types import Relation

Primitive = Callable[[PrimitiveInputs, GraspVariant], list[Waypoint]]

#: The primitive of each relation.
PRIMITIVES: dict[Relation, Primitive] = {
    Relation.SCOOP: scoop,
    Relation.POUR: pour,
    Relation.CUT: cut,
    Relation.CONTAIN: contain,
    Relation.WIPE: wipe,
    Relation.DUMP: dump,
}

#: Number of relation-specific action alternatives.
ACTION_VARIANTS: dict[Relation, int] = {
    Relation.SCOOP: 12,  # 4 head yaws × (pitched high, pitched on the way down) + 4: scoop.SCOOP_YAWS, RUNG_YAWS
    Relation.POUR: 12,  # a teapot: 4 directions × 3 lips (pour.SHOULDER_SIDE_LIP)
    Relation.CUT: 3,
    Relation.CONTAIN: 5,
    Relation.WIPE: 4,
    Relation.DUMP: 4,
}


def grasp_variants(inputs: PrimitiveInputs) -> tuple[GraspVariant, ...]:
    """The variants the planner tries, in order: for each action alternative, vertical
    approach first (unflipped, flipped), then outward tilts of 25° and 45° about tool x then y
    (pour and dump also inward tilts of 45°, which leave the wrist room for the turn). Far grasps (more than 0.45 m from the base axis) try the tilts first."""
    tilts = [(0.0, "x"), (math.radians(25), "x"), (math.radians(25), "y"), (math.radians(45), "x"), (math.radians(45), "y")]
    if float(np.hypot(*inputs.grasp_point[:2])) > 0.45:
        tilts = tilts[1:] + tilts[:1]
    if inputs.relation in (Relation.POUR, Relation.DUMP, Relation.SCOOP, Relation.CUT):  # pre-tilt against the turn
        tilts += [(-math.radians(25), "x"), (-math.radians(25), "y"), (-math.radians(45), "x"), (-math.radians(45), "y")]
    out = []
    for action in range(ACTION_VARIANTS[inputs.relation]):
        for tilt, axis in tilts:
            for flip in (False, True):
                out.append(GraspVariant(flip=flip, tilt_rad=tilt, tilt_axis=axis, action=action))
    return tuple(out)


def waypoints(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """The waypoints of ``inputs.relation``'s primitive for one variant."""
    return PRIMITIVES[inputs.relation](inputs, variant)


__all__ = [
    "POUR_ANGLE",
    "PRIMITIVES",
    "GraspVariant",
    "PrimitiveInputs",
    "Waypoint",
    "carry",
    "grasp_frame",
    "grasp_variants",
    "held_and_target",
    "rot",
    "waypoints",
]
