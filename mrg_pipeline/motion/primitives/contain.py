"""Contain: grasp the item and put it into the container (lying, or stood upright)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mrg_pipeline.motion.primitives.base import (
    CLEARANCE,
    CLOSE_DWELL_S,
    PAD_MID,
    Grasp,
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
#: Pitches of an item stood up for a narrow opening (rad): upright, steep, and leaning (a
#: utensil a little longer than the opening is wide comes to rest with its lower end on the
#: floor and its shaft on the rim, its middle inside; stood upright it topples to a steep lean
#: with its middle above the rim, as a fork in a bowl did).
CONTAIN_PITCHES = (math.radians(90.0), math.radians(60.0), math.radians(35.0))
#: Items up to this many opening radii in half length that are held by a handle lean in.
CONTAIN_LEAN_FIT = 1.3
#: A food up to this many opening radii in half length is let go lying over the opening (a
#: banana 1.05 radii long let go lying over a mug stayed on its rim).
CONTAIN_FOOD_LYING_FIT = 1.0
#: After the retreat the arm waits this long (s) for the item to come to rest in the container
#: (a carrot let go upright in a cup still slid along its wall 1 s later).
SETTLE_WAIT_S = 1.5
#: A food is approached with the fingers open this much wider than it (m), not fully (96 mm):
#: fully open, the lower finger of a far grasp (approach leaning outward, the fingers closing
#: in a tilted plane) dipped into the table beside a lying cucumber 0.56 m from the base,
#: where a vertical approach is out of reach. Opened at release only this far, too, the fingers
#: let an upright carrot go in a mug's 8 cm opening and it came to rest; opened fully there it
#: kept rocking (0.04 m/s after 1.5 s).
FOOD_OPENING_MARGIN = 0.03
#: Largest tilt about tool y of a food's grasp (rad) ...
FOOD_MAX_Y_TILT = math.radians(15.0)
#: ... the tool frame then backed off along the approach from the pads' middle (m; the pads
#: reach 10 mm beyond the tool frame) ...
FOOD_TILT_BACKOFF = 0.012
#: ... and raised until the lower open finger's tip is this high over the table (m).
FOOD_TIP_CLEARANCE = 0.006


def contain(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the item, carry it over the container, lower it straight down until its bottom is
    1 cm above the container's floor (or, if the fingers would not fit through the opening,
    until the fingertips are 1 cm above the rim), release, retreat 10 cm up.

    An item longer than the opening (``functional_half_length``, its half extent along the
    grasp axis, over :data:`CONTAIN_LYING_FIT` × the opening radius) is turned upright first:
    the hand pitches 90° about the closing direction (tool x) so that the item's axis is
    vertical, its centre (``grasp_point + functional_offset``) goes over the opening's centre,
    and it is lowered until its lower end is 1 cm above the floor or the fingers, now closing
    horizontally, are 1.5 cm above the rim; released there, it drops in end first. Before
    the carry a long item is turned at the lift, its lower end then as high over the table as
    it will be over the target (turned in the carry's joint move, its lower end swept through
    the container and knocked it over). The pitches: upright (90°), steep (60°), leaning (35°).
    ``variant.action`` picks the alternative: the preferred way first (lying if it fits or,
    for a food, up to :data:`CONTAIN_FOOD_LYING_FIT` opening radii long; leaning for a
    handle-held utensil up to :data:`CONTAIN_LEAN_FIT`; upright beyond), then the others in
    turn. After the retreat the arm waits :data:`SETTLE_WAIT_S` for the item to come to rest.
    A food is approached and let go with the fingers open only :data:`FOOD_OPENING_MARGIN` wider
    than it, and a far grasp tilted about tool y keeps the lower finger off the table (:func:`_grasp`)."""
    g = _grasp(inputs, variant)
    rim = inputs.rim_height
    lift = max(MIN_LIFT, rim + CLEARANCE)
    e = np.asarray(inputs.effect_point, float)
    gp = g.p
    eye = np.eye(3)
    hl = inputs.functional_half_length
    r_open = inputs.target_opening_radius
    lying_fits = not (hl > 0 and r_open > 0 and hl > CONTAIN_LYING_FIT * r_open)
    n_modes = 2 * len(CONTAIN_PITCHES) + 1
    # the preferred way first (measured on paper.yaml): lying if it fits, and a food up to
    # CONTAIN_FOOD_LYING_FIT opening radii long (let go just over the opening it falls in); a
    # utensil held by its handle up to CONTAIN_LEAN_FIT leans in (lying it meets the rim and
    # knocks the container over, upright it topples outward); anything longer stands upright
    rho = hl / r_open if hl > 0 and r_open > 0 else 0.0
    lean = 2 * (len(CONTAIN_PITCHES) - 1)
    food = inputs.grasp_part == "body"
    if lying_fits or (food and rho <= CONTAIN_FOOD_LYING_FIT):
        first = n_modes - 1
    elif rho <= CONTAIN_LEAN_FIT and not food:
        first = lean
    else:
        first = 0
    mode = (first + variant.action) % n_modes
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
        # turn upright above where it was lifted, its lower end as high as over the target, so
        # the swing of the turn and the carry never bring it down onto the table or the target
        item_lift = max(lift, hl + 0.02)
        turn: list[Waypoint] = []
        if not lying_fits or phi < math.radians(89.0):
            z_turn = max(c[2] + item_lift, centre[2] + raise_z)
            turn = [Waypoint("turn", carry(g, q, c, np.array([c[0], c[1], z_turn])))]
        return _food_opening(inputs, grasp_phase(inputs, g, item_lift) + turn + [
            Waypoint("transport", up),
            Waypoint("lower", down, linear=True),
            Waypoint("release", down, "open", dwell_s=CLOSE_DWELL_S),
            Waypoint("retreat", pose_of(q @ g.r, np.asarray(down.p) + PRE_GRASP * UP), linear=True,
                     dwell_s=SETTLE_WAIT_S),
        ])
    bottom = inputs.floor_height + 0.01
    if r_open < 0.07:
        bottom = max(bottom, rim + 0.02 - gp[2])
    over = np.array([e[0], e[1], gp[2] + lift])
    low = np.array([e[0], e[1], gp[2] + bottom])
    return _food_opening(inputs, grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, eye, gp, over)),
        Waypoint("lower", carry(g, eye, gp, low), linear=True),
        Waypoint("release", carry(g, eye, gp, low), "open", dwell_s=CLOSE_DWELL_S),
        Waypoint("retreat", carry(g, eye, gp, low + PRE_GRASP * UP), linear=True, dwell_s=SETTLE_WAIT_S),
    ])


def _grasp(inputs: PrimitiveInputs, variant: GraspVariant) -> Grasp:
    """:func:`base.grasp_frame`; for a food with the approach tilted about tool y (the fingers
    then close in a tilted plane, the lower one toward the table) the tilt is at most
    :data:`FOOD_MAX_Y_TILT` and the tool frame goes where the pads' middle line crosses the
    food's axis, backed off along the approach by :data:`FOOD_TILT_BACKOFF` and raised until the
    lower open finger's tip is :data:`FOOD_TIP_CLEARANCE` above the table."""
    if inputs.grasp_part != "body" or variant.tilt_axis != "y" or not variant.tilt_rad:
        return grasp_frame(inputs, variant)
    t = float(np.clip(variant.tilt_rad, -FOOD_MAX_Y_TILT, FOOD_MAX_Y_TILT))
    g = grasp_frame(inputs, replace(variant, tilt_rad=t))
    z = g.r[:, 2]
    c = np.array([g.p[0], g.p[1], 0.5 * inputs.held_height])
    p = c + (PAD_MID - FOOD_TILT_BACKOFF) * z
    half = 0.5 * (2.0 * inputs.functional_half_width + FOOD_OPENING_MARGIN) if inputs.functional_half_width > 0 else 0.048
    tip = p[2] - half * abs(float(g.r[2, 0])) + 0.01 * float(z[2])
    p[2] += max(0.0, FOOD_TIP_CLEARANCE - tip)
    return Grasp(g.r, p)


def _food_opening(inputs: PrimitiveInputs, wps: list[Waypoint]) -> list[Waypoint]:
    """A food's open waypoints open the fingers only :data:`FOOD_OPENING_MARGIN` wider than its
    observed width across the grasp axis (``2 × functional_half_width``; unknown: fully)."""
    if inputs.grasp_part != "body" or inputs.functional_half_width <= 0:
        return wps
    width = 2.0 * inputs.functional_half_width + FOOD_OPENING_MARGIN
    return [replace(w, opening=width) if w.gripper == "open" and (w.opening is None or w.opening > width) else w
            for w in wps]
