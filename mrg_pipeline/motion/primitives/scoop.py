"""Scoop: dip a held tool's head into the target's contents, sweep, lift and hold."""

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
    lift_height,
    rot,
    tool_directions,
    yaw_to,
)

SCOOP_PITCH = math.radians(35.0)
#: Head-down pitches tried for the dip, smallest first (see :func:`scoop`).
SCOOP_PITCHES = (math.radians(35.0), math.radians(45.0), math.radians(55.0))
#: The handle's underside below the line through the observed head point (m), and the
#: clearance it keeps over the target's near rim (m).
SCOOP_HANDLE_THICKNESS = 0.008
SCOOP_RIM_CLEARANCE = 0.01
#: Height of the scoop head's lowest point above the target's observed floor at the dip (m).
SCOOP_DIP = -0.002
#: Half length of a scoop head when unobserved (m).
DEFAULT_HEAD_HALF_LENGTH = 0.025


def scoop(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the scooping tool, lift it, turn it about the vertical so its head points along
    ``variant.action``'s direction (:func:`tool_directions`: by default away from the base)
    and pitch the head down; dip it into the contents just short of the opening's centre,
    drag it toward the far side while easing the pitch and rising a little (the head's bowl
    runs under the beads), then lift it out while levelling it, and hold 1 s above the rim.

    Heights are those of the head's *lowest* point: at rest the head lies on the table, so its
    lowest point is ``f0_z`` below the observed head point, and pitched by θ about a horizontal
    axis through that point it drops a further ``hl·sin θ`` (``hl`` the head's half length).
    The pitch is the smallest of :data:`SCOOP_PITCHES` for which the handle, which rises from
    the head toward the hand at that angle, passes the near rim with :data:`SCOOP_RIM_CLEARANCE`
    (a flat spoon cannot be levelled at the bottom of a deep bowl)."""
    g = grasp_frame(inputs, variant)
    lift = lift_height(inputs)
    f0 = functional_point(inputs)
    e = np.asarray(inputs.effect_point, float)
    dh0 = handle_direction(inputs)
    d = tool_directions(e, dh0)[variant.action % 4]
    yaw = yaw_to(dh0, d)
    n = np.cross(UP, d)
    r = max(inputs.target_opening_radius, 0.03)
    hl = inputs.functional_tip or inputs.functional_half_length or DEFAULT_HEAD_HALF_LENGTH
    rim, floor = inputs.rim_height, inputs.floor_height

    def drop(theta: float) -> float:  # observed head point above the head's lowest point
        return hl * math.sin(theta) + f0[2] * math.cos(theta)

    def handle_clear(theta: float, a: float, low: float) -> bool:
        # head point at e + a·d, lowest point at ``low``; the near rim is r + a behind it
        return low + drop(theta) + (r + a) * math.tan(theta) - SCOOP_HANDLE_THICKNESS >= rim + SCOOP_RIM_CLEARANCE

    a_dip, a_end = -0.2 * r, 0.3 * r
    low_dip = floor + SCOOP_DIP
    low_end = low_dip + 0.004
    theta = next((t for t in SCOOP_PITCHES if handle_clear(t, a_dip, low_dip)), SCOOP_PITCHES[-1])
    theta_end = next((t for t in sorted(SCOOP_PITCHES + (theta * 0.6,)) if t <= theta and handle_clear(t, a_end, low_end)), theta)

    def at(a: float, low: float, th: float) -> np.ndarray:
        p = e + a * d
        return np.array([p[0], p[1], low + drop(th)])

    pitch = lambda th: rot(n, th) @ yaw
    above = rim + 0.02
    return grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, yaw, f0, np.array([e[0], e[1], max(lift + f0[2], rim + 0.04 + drop(theta))]) - 0.0 * d)),
        Waypoint("over", carry(g, pitch(theta), f0, at(a_dip, above, theta))),
        Waypoint("dip", carry(g, pitch(theta), f0, at(a_dip, low_dip, theta)), linear=True, contact=True),
        Waypoint("sweep", carry(g, pitch(theta_end), f0, at(a_end, low_end, theta_end)), linear=True, contact=True),
        Waypoint("scoop_up", carry(g, pitch(theta_end * 0.5), f0, at(0.45 * r, floor + 0.5 * (rim - floor), theta_end * 0.5)), linear=True, contact=True),
        Waypoint("scoop_lift", carry(g, yaw, f0, at(0.3 * r, rim + 0.03, 0.0)), dwell_s=1.0, linear=True),
    ]
