"""Contain: grasp the item and put it into the container (lying, or stood upright)."""

from __future__ import annotations

import math

import numpy as np

from mrg_pipeline.motion.primitives.base import (
    CLEARANCE,
    CLOSE_DWELL_S,
    MIN_LIFT,
    PRE_GRASP,
    UP,
    GraspVariant,
    PrimitiveInputs,
    Waypoint,
    carry,
    functional_point,
    grasp_frame,
    grasp_phase,
    horizontal,
    pose_of,
    rot,
    unit,
)

#: An item whose half length exceeds this fraction of the target's opening radius does not
#: fit lying down: it is stood upright and lowered in end first (a utensil stands in a cup).
CONTAIN_LYING_FIT = 0.8
#: Pitches of an item stood up for a narrow opening, most upright first (rad).
CONTAIN_PITCHES = (math.radians(90.0), math.radians(60.0))


def contain(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the item, carry it over the container, lower it straight down until its bottom is
    1 cm above the container's floor (or, if the fingers would not fit through the opening,
    until the fingertips are 1 cm above the rim), release, retreat 10 cm up.

    An item longer than the opening (``functional_half_length``, its half extent along the
    grasp axis, over :data:`CONTAIN_LYING_FIT` × the opening radius) is turned upright first:
    the hand pitches 90° about the closing direction (tool x) so that the item's axis is
    vertical, its centre (``grasp_point + functional_offset``) goes over the opening's centre,
    and it is lowered until its lower end is 1 cm above the floor or the fingers, now closing
    horizontally, are 1.5 cm above the rim; released there, it drops in end first.
    ``variant.action`` picks the alternative: the preferred way (lying if it fits, else
    upright), then the others (upright with either end down, lying)."""
    g = grasp_frame(inputs, variant)
    rim = inputs.rim_height
    lift = max(MIN_LIFT, rim + CLEARANCE)
    e = np.asarray(inputs.effect_point, float)
    gp = g.p
    eye = np.eye(3)
    hl = inputs.functional_half_length
    r_open = inputs.target_opening_radius
    lying_fits = not (hl > 0 and r_open > 0 and hl > CONTAIN_LYING_FIT * r_open)
    n_modes = 2 * len(CONTAIN_PITCHES) + 1
    mode = variant.action % n_modes if not lying_fits else (variant.action + n_modes - 1) % n_modes
    if mode < n_modes - 1:  # upright: pitch CONTAIN_PITCHES[mode // 2], either end down
        phi = CONTAIN_PITCHES[mode // 2]
        sign = 1.0 if mode % 2 == 0 else -1.0
        c = functional_point(inputs)
        c = np.array([c[0], c[1], 0.5 * inputs.held_height])  # on the item's axis
        q = rot(g.r[:, 0], sign * phi)
        outward = unit(horizontal(e), np.array([1.0, 0.0, 0.0]))
        if (q @ g.r[:, 2]) @ outward < 0:  # approach turned outward first, the other end next
            q = rot(g.r[:, 0], -sign * phi)
        axis = unit(q @ horizontal(np.asarray(inputs.grasp_axis, float)), np.array([1.0, 0.0, 0.0]))
        if axis[2] < 0:
            axis = -axis  # from the lower end up
        tool_rel = q @ (gp - c)  # the tool frame relative to the item's centre
        sin_phi = max(math.sin(phi), 0.2)
        # the axis crosses the rim's plane over the opening's centre, the centre a distance s
        # up the axis from there: the lower end 1 cm over the floor, the fingers over the rim
        s_axis = max(hl - (rim - inputs.floor_height - 0.01) / sin_phi, (0.027 - tool_rel[2]) / sin_phi)
        centre = np.array([e[0], e[1], rim]) + s_axis * axis
        raise_z = 0.03 + max(hl - s_axis, 0.0) * sin_phi
        up = carry(g, q, c, centre + raise_z * UP)
        down = carry(g, q, c, centre)
        return grasp_phase(inputs, g, max(lift, hl + 0.02)) + [
            Waypoint("transport", up),
            Waypoint("lower", down, linear=True),
            Waypoint("release", down, "open", dwell_s=CLOSE_DWELL_S),
            Waypoint("retreat", pose_of(q @ g.r, np.asarray(down.p) + PRE_GRASP * UP), linear=True),
        ]
    bottom = inputs.floor_height + 0.01
    if r_open < 0.07:
        bottom = max(bottom, rim + 0.02 - gp[2])
    over = np.array([e[0], e[1], gp[2] + lift])
    low = np.array([e[0], e[1], gp[2] + bottom])
    return grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, eye, gp, over)),
        Waypoint("lower", carry(g, eye, gp, low), linear=True),
        Waypoint("release", carry(g, eye, gp, low), "open", dwell_s=CLOSE_DWELL_S),
        Waypoint("retreat", carry(g, eye, gp, low + PRE_GRASP * UP), linear=True),
    ]
