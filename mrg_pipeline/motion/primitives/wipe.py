"""Wipe: press a held tool's surface onto the target and stroke across and off it."""

from __future__ import annotations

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

#: Press the wiping surface this far below the observed target surface (m).
WIPE_PRESS = 0.004


def wipe(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the wiping tool, press its wiping surface onto the target's surface (4 mm into it)
    at one side, stroke across the surface and out over the far rim, lift. Stroke direction:
    tangential (``action`` 0/1: ±) or radial (2/3)."""
    g = grasp_frame(inputs, variant)
    lift = lift_height(inputs)
    f0 = functional_point(inputs)
    e = np.asarray(inputs.effect_point, float)
    dirs = target_directions(e)
    w = dirs[variant.action % 4]
    radius = max(inputs.target_opening_radius, 0.04)
    eye = np.eye(3)
    start, mid = e - 0.6 * radius * w, e + 0.6 * radius * w
    off = e + (radius + 0.02) * w
    z_s = inputs.floor_height - WIPE_PRESS
    return grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, eye, f0, np.array([start[0], start[1], f0[2] + lift]))),
        Waypoint("over", carry(g, eye, f0, np.array([start[0], start[1], inputs.rim_height + 0.03]))),
        Waypoint("press", carry(g, eye, f0, np.array([start[0], start[1], z_s])), linear=True, contact=True),
        Waypoint("stroke", carry(g, eye, f0, np.array([mid[0], mid[1], z_s])), linear=True, contact=True),
        Waypoint("stroke_off", carry(g, eye, f0, np.array([off[0], off[1], inputs.rim_height + 0.005])), linear=True, contact=True),
        Waypoint("retreat", carry(g, eye, f0, np.array([off[0], off[1], inputs.rim_height + 0.06])), linear=True),
    ]
