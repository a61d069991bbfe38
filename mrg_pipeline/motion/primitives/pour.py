"""Pour: carry a held container's opening over the target and tilt its lip down."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mrg_pipeline.motion.primitives.base import (
    PRE_GRASP,
    SHOULDER_PINCH_OPENING,
    UP,
    GraspVariant,
    PrimitiveInputs,
    Waypoint,
    body_grasp,
    carry,
    functional_point,
    grasp_frame,
    grasp_phase,
    lift_height,
    loop_handle,
    loop_handle_direction,
    pose_of,
    rim_opening_center,
    rim_pinch,
    rim_pinch_direction,
    rot,
    shoulder_pinch,
    shoulder_pinch_direction,
    target_directions,
    yaw_to,
)
from mrg_pipeline.motion.primitives.tilt import held_hull, tilt_sequence, untilt

POUR_ANGLE = math.radians(140.0)
#: Tilt of a teapot pinched at its opening (base.grasp_frame): its beads lie under a shoulder
#: sloping 30–40° from vertical up to the opening and slide out only near inversion (at 140°
#: they stayed in the shoulder; 155°, about 150° reached under the load, poured them; at 165°
#: the wrist, under the upturned teapot, came within 2 mm of the table).
SHOULDER_POUR_ANGLE = math.radians(155.0)
#: Height of the pouring lip over the target rim (m).
POUR_LIP_HEIGHT = 0.05
#: The lip is held this far short of the target's centre, against the pour direction (m) ...
POUR_LEAD = 0.025
#: ... but at most this fraction of the target's opening radius.
POUR_LEAD_FRACTION = 0.4
#: Order of :func:`target_directions` tried for a rim-pinched container: away from the base
#: first (the container then stays between the hand and the target, no turn of the wrist),
#: then tangential, then toward the base.
RIM_PINCH_ACTIONS = (3, 0, 1, 2)
#: A body grasp's pre-grasp is raised this much over the grasp height (m): the hand then comes
#: down onto the cup from above and behind, not along the table, where the joint move to a
#: low pre-grasp swept the arm through a neighbouring pot.
BODY_PRE_GRASP_RISE = 0.08
#: Turn (about world z, rad) of the lip a teapot pours over in its alternative actions (4–11:
#: either way) from the lip opposite its pinch: with the lip opposite, the approach ends
#: pointing straight up and the upper wrist came within 2 mm of the table (paper-inter-10's
#: teapot, 0.43 m from the base: no variant planned); turned −45° it planned and poured 65%
#: of its beads into the wok (over the pinched lip instead, the finger inside the opening
#: dammed them: 10%). The tilt's axis is then 45° off the
#: pads' length, so part of the body's turning moment is taken by the pads' torsional friction.
SHOULDER_SIDE_LIP = math.radians(-45.0)


def pour(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the container, carry its opening over the target, tilt it 140° (beads stick to a
    vertical wall tilted less than ~131°) so that its lip (the rim point that goes lowest) stays
    5 cm above the target's rim, :data:`POUR_LEAD` short of the effect point;
    hold 2 s; turn upright. ``variant.action`` picks the tilt direction (:func:`target_directions`).

    A rim-pinched container (:func:`base.rim_pinch`) pours over the lip opposite the pinch,
    turned about world z on the way (``yaw``) so that this lip faces the chosen direction: the
    tilt then turns it about a horizontal axis across the pads, never about the closing axis.
    A teapot (:func:`base.shoulder_pinch`) is pinched at its opening's wall likewise
    (:func:`base.shoulder_pinch`) and tilted :data:`SHOULDER_POUR_ANGLE`; its actions 4–11 pour
    over a lip turned :data:`SHOULDER_SIDE_LIP` one way or the other from the opposite one
    (other containers: actions 4–11 repeat 0–3)."""
    g = grasp_frame(inputs, variant)
    lift = lift_height(inputs)
    e = np.asarray(inputs.effect_point, float)
    dirs = target_directions(e)
    yaw = np.eye(3)
    if rim_pinch(inputs) or shoulder_pinch(inputs):
        # a teapot too: pinched at its opening (base.grasp_frame), it pours over the opening's
        # lip opposite the pinch, its spout and handle to the sides
        w = dirs[RIM_PINCH_ACTIONS[variant.action % 4]]
        f0 = rim_opening_center(inputs)
        w0 = -(shoulder_pinch_direction(inputs, variant) if shoulder_pinch(inputs) else rim_pinch_direction(inputs))
        if shoulder_pinch(inputs) and variant.action >= 4:
            # a teapot poured over its opposite lip ends with the approach pointing straight up
            # (the pinch's lean plus the tilt, 185°), the wrist under the hand near the table:
            # the alternatives pour over a lip turned SHOULDER_SIDE_LIP either way from it
            w0 = rot(UP, SHOULDER_SIDE_LIP if (variant.action // 4) % 2 == 1 else -SHOULDER_SIDE_LIP) @ w0
        yaw = yaw_to(w0, w)
        lip0 = f0 + inputs.held_opening_radius * w0
    elif loop_handle(inputs):
        # a wide mug pours away from its handle
        w = dirs[RIM_PINCH_ACTIONS[variant.action % 4]]
        f0 = functional_point(inputs)
        w0 = -loop_handle_direction(inputs)
        yaw = yaw_to(w0, w)
        r_lip = inputs.held_opening_radius if inputs.held_opening_radius > 0 else 0.03
        lip0 = f0 + r_lip * w0
    else:
        w = dirs[variant.action % 4]
        f0 = functional_point(inputs)
        r_lip = inputs.held_opening_radius if inputs.held_opening_radius > 0 else 0.03
        lip0 = f0 + r_lip * w
    # the beads leave the lip moving along w (they slide out down the tilted wall) and fell
    # 5 cm beyond the lip onto a pot's rim: the lip is held short of the target's centre
    lead = min(POUR_LEAD, POUR_LEAD_FRACTION * inputs.target_opening_radius)
    lip_target = np.array([e[0], e[1], inputs.rim_height + POUR_LIP_HEIGHT]) - lead * w
    over = carry(g, yaw, f0, np.array([e[0], e[1], f0[2] + lift]))
    angle = SHOULDER_POUR_ANGLE if shoulder_pinch(inputs) else POUR_ANGLE
    tilt = tilt_sequence(inputs, g, lip0, lip_target, w, angle, "tilt", 2.0,
                          held_hull(inputs), inputs.rim_height + 0.01, yaw=yaw, linear_first=True)
    phase = grasp_phase(inputs, g, lift)
    if shoulder_pinch(inputs):  # the inner finger passes through a teapot's opening
        phase = [replace(w_, opening=SHOULDER_PINCH_OPENING) if w_.gripper == "open" else w_ for w_ in phase]
    if body_grasp(inputs):
        pre = g.p - PRE_GRASP * g.r[:, 2] + BODY_PRE_GRASP_RISE * UP
        phase[0] = Waypoint("pre_grasp", pose_of(g.r, pre), "open")
    return phase + [
        # a turned body is carried along a straight path (a joint move swung a pot 50° off
        # upright and into the target on the way)
        Waypoint("transport", over, linear=bool(rim_pinch(inputs) or loop_handle(inputs))),
        *tilt,
        *untilt(tilt),
        Waypoint("upright", over, linear=bool(rim_pinch(inputs) or loop_handle(inputs))),
    ]
