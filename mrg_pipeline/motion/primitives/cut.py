"""Cut: turn a held blade edge-down over the target and press it through.

The knife is grasped top-down across its handle (``base.grasp_frame``), so once the blade is
turned edge-down the fingers close along the blade's plane and the hand approaches the handle
from the side (the approach is the blade plane's normal). The held-body rotation is
``Q = P · L · Y`` (all world-frame rotations, applied right to left):

* ``Y``: a yaw about world z that turns the blade so that the hand, whose approach after the
  roll points along ``−Y ê₀`` (``ê₀`` the edge's horizontal rest direction), reaches *away
  from the arm's base* at the target (azimuth ψ of the effect point, plus an action's
  offset): ``Y ê₀ = −(cos(ψ + δ), sin(ψ + δ), 0)``.
* ``L``: a roll about the handle by ``90° − λ`` turning the edge down: ``ê = cos(90° − λ) Y ê₀
  − sin(90° − λ) ẑ``. A lean λ > 0 leaves the blade plane λ off vertical and points the
  approach λ below the horizontal, which lifts the gripper's base (13 cm wide along the
  closing axis, which the roll turns toward vertical) off the table.
* ``P``: a tip-down pitch γ about ``ẑ × d`` (``d`` the handle→blade direction after ``Y``),
  which raises the hand (held ``|functional_offset|`` behind the blade centre) by about
  ``|offset| sin γ`` above the edge.

The edge point ``edge₀ = functional point + functional_half_width · ê₀`` (the edge under the
blade's centre) is carried to ``(e_x, e_y, CUT_DEPTH_FRACTION · h)`` at the end of the
press; the press is a straight line down the blade's own plane (its steepest descent
within it) from where the edge is :data:`ABOVE` over the target's top, as a knife is pushed
through food (pressed straight down, a leaned blade's faces would shove the food sideways);
the withdrawal goes back along it. Transport carries the knife, already turned, to
:data:`TRANSPORT_ABOVE` over that start. The blade passes into foods (they are cuttable:
:mod:`mrg_pipeline.sim.cutting`); the handle and the hand must stay clear of the food, which
the pitch's raise of the handle and the lean provide.

The pitch is the smallest of :data:`PITCHES_DEG` that keeps the hand (:data:`HAND_BOXES`,
the gripper's own geometry) :data:`HAND_CLEARANCE` above the table at the end of the press: a
tall cleaver blade needs none (its straight edge then stays level, tip off the table), a short
knife blade needs 15–30° (its edge curves up to the tip, which keeps the tip off the table).
Where none does and even 30° leaves the hand at the table's top, the blade is leaned
:data:`EXTRA_LEAN_DEG` more at the smallest pitch that clears the hand (:func:`_blade_rotation`).
Actions (``variant.action``, :data:`CUT_STYLES`): (lean, azimuth offset) in degrees, the
planner taking the first that is reachable.

A grasp variant's tilt about the tool's y (the handle's direction: the approach leans across
the handle, which turns the fingers' closing axis off the horizontal) is scaled by
:data:`CROSS_TILT_SCALE`: a flat knife handle pinched along a closing axis 25° off the table's
plane was wedged out between the pads as they closed (paper-seen-03, -11: the fingers closed
on nothing during the lift), at 15° it held. A tilt about the tool's x (the approach leaning
along the handle, the closing axis staying horizontal) is kept.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mrg_pipeline.motion.obstacles import HAND_BOXES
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
from mrg_pipeline.sim.layout import camera_pose
from mrg_pipeline.types import Pose

#: The capture camera's nominal position (:func:`mrg_pipeline.sim.layout.camera_pose`; a scene's jitter of
#: a few cm turns the side-face bias by a few degrees only).
CAMERA_POSITION = tuple(camera_pose().p)

#: Press the blade edge to this fraction of the target's height (success: ≤ 20%). The outcomes
#: hang on it, scene by scene, without a trend (``benchmarks/oracle_suite.py`` on the 12 cut
#: scenes of paper.yaml, 2026-12-14): 0.1 gives 11/12 (paper-intra-11's knife turns ~10° in the
#: fingers and its edge stops at 0.246); 0.0 11/12 (intra-11 passes at 0.189, intra-15's knife
#: dropped), 0.04 11/12 (seen-07's food pushed 0.14 m), 0.06 11/12 (intra-15's pushed 0.23 m),
#: 0.08 12/12 with intra-11 at 0.199. Not changed: a pass by 0.001 of the limit is no fix.
#: (Those, and what follows, were measured with ``sim.cutting``'s former explicit face hold.)
#: Why intra-11's knife turned (diagnosed 2026-12-14): no contact but the pads
#: (handle, hand clear of apple and table); it turns 11° about the closing axis (tool x) during
#: the press, in step-to-step chatter of the blade across its plane (u·n ±0.2 m/s, ω ±5 rad/s
#: each 2 ms step). ``sim.cutting``'s explicit face hold (gain FACE_HOLD·m_food/dt, 0.5·218 g)
#: far exceeds the knife's free effective mass at the edge (26 g; 9 g for intra-15's), so once
#: the pinch slips the force flips sign every step at its limits (face ±2 N plus ±3 N of the
#: resistance's own across-blade part), ~5 N at 80 mm from the pinch = 0.45 N·m > the pads'
#: ~0.37 N·m torsional hold, and the knife ratchets round. Tried and reverted: resistance along
#: the in-plane feed and/or face gain by the pair's reduced effective mass fix intra-11 (0.11–0.19)
#: but intra-15's 62 g tomato then rolls off (0.25–0.36 m; its hold needs the strong gain) and
#: seen-07 / inter-03 break (both: 9/12; each alone: ≤ 10/12); GRASP_SHIFT_MAX 0.06 (lever
#: 80→55 mm): intra-11 0.121 but 8/12 (seen-15, inter-07 slip, seen-11 pushed, inter-03 0.249);
#: a press in 1 cm steps: intra-11 0 but intra-15 pushed 0.21 m; the across-blade force low-passed
#: (α 0.25, 0.5): intra-11 0, 0.029 but intra-15 pushed 0.28 m, seen-07 flung. inter-03 passes
#: only because its hand stalls on the basket and the lemon lifts on the blade (0 at the end;
#: the predicate now measures from the table, and it fails at 0.546: 10/12 at this value).
#: A fix needs an implicit (constraint-like) face hold, stable for both bodies. Done
#: (2026-12-14, ``sim.cutting`` part 3): the hold is now a force-limited damping drive that
#: PhysX's solver resolves, across the blade and about its normal; at 0.1 the 12 cut scenes
#: give 11/12, intra-11 at 0.118 (grasp drift 0.5 mm, was 6.1), intra-15 0.091 and every
#: food moved ≤ 11 mm; inter-03 still fails at 0.547 (the hand on the basket).
CUT_DEPTH_FRACTION = 0.1
DEFAULT_BLADE_HALF_WIDTH = 0.015
#: Height of the edge over the target's top where the press starts (m).
ABOVE = 0.02
#: Height of the edge over the target's top at the end of the transport (m).
TRANSPORT_ABOVE = 0.06
#: (lean λ, approach azimuth offset δ) of each action, degrees.
CUT_STYLES: tuple[tuple[float, float], ...] = ((30.0, 0.0), (30.0, 30.0), (30.0, -30.0))
#: Tip-down pitches tried, smallest first (degrees): the first that keeps the hand
#: :data:`HAND_CLEARANCE` above the table at the end of the press is used.
PITCHES_DEG: tuple[float, ...] = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
HAND_CLEARANCE = 0.02
#: Where no pitch keeps the hand :data:`HAND_CLEARANCE` up at the action's lean and even the
#: steepest leaves it below the table's top, the lean is raised by this
#: (degrees; a leaner blade lifts the hand without lowering the tip, which the pitch does) and
#: the smallest pitch that clears the hand taken: the steepest pitch drove paper-seen-15's short
#: knife's tip ~2 cm into the table (the press stalled ~1.5 cm above the banana's bottom), with
#: the hand at the table's top; a hand :data:`HAND_MIN_CLEARANCE` (m) up is then accepted (the
#: IK keeps every hand geom ≥ 2 mm off the table anyway).
EXTRA_LEAN_DEG = 15.0
HAND_MIN_CLEARANCE = 0.005
# HAND_BOXES (the Gen3 Lite hand as boxes in the tool frame) is imported from
# mrg_pipeline.motion.obstacles, whose planner-side obstacle check uses the same boxes.

#: Largest move of the handle grasp toward the blade (m) and the distance it keeps from the
#: blade's observed heel (m): half the fingers' 2 cm width along the handle, so the pads' edge
#: stops at the heel. At 2 cm, paper-inter-11's cleaver (observed heel 2.6 cm from the grasp
#: region's middle, pad friction 0.66) was moved only 6 mm and turned out of the pinch about
#: the closing axis during the lift; at 1 cm it holds (9 mm drift) and the 12 paper cut scenes
#: keep or gain (paper-seen-07 too: the blade lands 1 cm nearer its heel on the carrot).
GRASP_SHIFT_MAX = 0.025
HEEL_CLEARANCE = 0.01
#: Opening of the gripper around a handle before it closes (m): knife and cleaver handles are
#: 17–25 mm wide, so 38 mm leaves 6.5–10.5 mm each side for a grasp centred on the handle's
#: axis (:func:`on_handle_axis`); fully open (96 mm), a finger tilted for a far grasp dips into
#: the table, and a wide finger lands on the food or a neighbour.
PRE_GRASP_OPENING = 0.038
#: Scale of a grasp variant's tilt about the tool's y (across the handle; module docstring):
#: the planner's 25° and 45° become 15° and 27°.
CROSS_TILT_SCALE = 0.6
#: Hold at the end of the press (s).
PRESS_DWELL_S = 0.5


def side_face_bias(inputs: PrimitiveInputs) -> np.ndarray:
    """Horizontal shift of the observed grasp point toward the camera (world, m): the seen
    surface of a handle is its top and the side facing the camera, so the middle of its seen
    points lies off the handle's axis toward the camera by half its width times the side's
    share of the seen surface, ``cos α / (sin α + cos α)`` for a handle as wide as it is thick
    (``held_height``) seen at elevation ``α``. A 2 mm blade shows no such side."""
    g = np.asarray(inputs.grasp_point, float)
    cam = np.asarray(CAMERA_POSITION, float)
    hz = horizontal(cam - g)
    dist = float(np.linalg.norm(hz))
    if dist < 1e-6 or inputs.held_height <= 0:
        return np.zeros(3)
    alpha = math.atan2(float(cam[2]) - inputs.held_height, dist)
    share = math.cos(alpha) / (math.sin(alpha) + math.cos(alpha))
    return share * 0.5 * inputs.held_height * hz / dist


def edge_rest_direction(inputs: PrimitiveInputs) -> np.ndarray:
    """Horizontal unit direction from the blade's centre to its edge at rest: the observed
    ``edge_direction``, else the part of the functional offset across the handle (a knife's
    handle is on the spine side of its blade), measured from the handle's axis (the grasp point
    less :func:`side_face_bias`): the handle sits only 3–10 mm toward the spine from the blade's
    centre, about the size of that bias (paper-intra-15's knife, the camera on its spine side,
    was turned spine-down)."""
    dh = handle_direction(inputs)
    if inputs.edge_direction is not None:
        return unit(horizontal(np.asarray(inputs.edge_direction, float)))
    off = horizontal(np.asarray(inputs.functional_offset, float)) + side_face_bias(inputs)
    return unit(off - (off @ dh) * dh, np.cross(UP, dh))


def cut_rotation(inputs: PrimitiveInputs, lean: float, pitch: float, azimuth_offset: float) -> tuple[np.ndarray, np.ndarray]:
    """(Q, ê): the held knife's rotation from rest (module docstring) and the edge direction
    it gives (world, unit)."""
    e = np.asarray(inputs.effect_point, float)
    ed = edge_rest_direction(inputs)
    psi = math.atan2(e[1], e[0]) + azimuth_offset
    want = -np.array([math.cos(psi), math.sin(psi), 0.0])  # Y ê₀: the hand reaches outward
    yaw = rot(UP, math.atan2(float(np.cross(ed, want)[2]), float(ed @ want)))
    ed_y = yaw @ ed
    dh_y = yaw @ handle_direction(inputs)
    roll = rot(np.cross(ed_y, -UP), math.pi / 2 - lean)
    tip = rot(np.cross(UP, dh_y), pitch)
    q = tip @ roll @ yaw
    edge = q @ ed  # the in-plane direction of the edge after the rotation
    return q, unit(edge)


def hand_lowest(tool: Pose) -> float:
    """Height of the hand's lowest point (:data:`HAND_BOXES`) with the tool frame at ``tool``."""
    m = tool.matrix()
    low = np.inf
    for xs, ys, zs in HAND_BOXES:
        corners = np.array([[x, y, z] for x in xs for y in ys for z in zs])
        low = min(low, float((corners @ m[:3, :3].T + m[:3, 3])[:, 2].min()))
    return low


def on_handle_axis(inputs: PrimitiveInputs) -> PrimitiveInputs:
    """``inputs`` with the grasp point moved across the handle onto its axis: by the part of
    −:func:`side_face_bias` across the grasp axis (along the handle the bias is harmless), the
    functional offset updated so the functional point stays put. The edge's rest direction is
    fixed first, from the seen point (:func:`edge_rest_direction` takes the bias off itself).

    The grasp point is the middle of the handle's seen points, which include its side facing
    the camera: on paper-val's 21 cuts the tool was 2–10 mm off the handle's axis, toward the
    camera's side in every one (5.4–7.6 mm predicted where the camera looks across the
    handle). With the fingers 38 mm apart (:data:`PRE_GRASP_OPENING`) around a 25 mm handle,
    more than 6.5 mm put a fingertip on the handle's top: the fingers closed above it and the
    knife stayed on the table (paper-val-intra-11, -23, inter-23: 9.3–9.9 mm off)."""
    bias = side_face_bias(inputs)
    a = horizontal(np.asarray(inputs.grasp_axis, float))
    if np.linalg.norm(a) < 0.5 or not np.any(bias):
        return inputs
    a = unit(a)
    across = bias - (bias @ a) * a
    g = np.asarray(inputs.grasp_point, float) - across
    off = np.asarray(inputs.functional_offset, float) + across
    edge = inputs.edge_direction if inputs.edge_direction is not None else tuple(float(x) for x in edge_rest_direction(inputs))
    return replace(inputs, grasp_point=tuple(float(x) for x in g), functional_offset=tuple(float(x) for x in off),
                   edge_direction=edge)


def near_blade_grasp(inputs: PrimitiveInputs) -> PrimitiveInputs:
    """``inputs`` with the grasp point moved along the handle toward the blade, by up to
    :data:`GRASP_SHIFT_MAX` while staying :data:`HEEL_CLEARANCE` from the blade's heel (the
    grasp-to-blade-centre distance along the handle less the blade's half length), along the
    grasp axis (so its height follows the handle's slope); the functional offset is updated
    so the functional point stays put. A cleaver's blade, centred ~10 cm from the handle's
    middle, turns a pinch about the closing axis with more torque than the pads' friction
    holds; held nearer the blade, as a person holds it, the lever is shorter."""
    if inputs.functional_half_length <= 0:
        return inputs
    dh = handle_direction(inputs)
    off = np.asarray(inputs.functional_offset, float)
    along = float(horizontal(off) @ dh)
    shift = float(np.clip(along - inputs.functional_half_length - HEEL_CLEARANCE, 0.0, GRASP_SHIFT_MAX))
    a = np.asarray(inputs.grasp_axis, float)
    ah = horizontal(a)
    if shift <= 0 or np.linalg.norm(ah) < 0.5:
        return inputs
    step = shift * (a if a @ dh >= 0 else -a) / float(np.linalg.norm(ah))
    g = np.asarray(inputs.grasp_point, float) + step
    return replace(inputs, grasp_point=tuple(float(x) for x in g), functional_offset=tuple(float(x) for x in off - step))


def handle_grasp(inputs: PrimitiveInputs) -> PrimitiveInputs:
    """The inputs the cut grasps with: the grasp point on the handle's axis
    (:func:`on_handle_axis`), near the blade (:func:`near_blade_grasp`)."""
    return near_blade_grasp(on_handle_axis(inputs))


def _blade_rotation(inputs: PrimitiveInputs, g, edge0: np.ndarray, press: np.ndarray, lean: float, dpsi: float) -> np.ndarray:
    """The held knife's rotation at the press (module docstring): the smallest pitch that keeps
    the hand :data:`HAND_CLEARANCE` above the table at the action's lean; where none does, the
    steepest pitch if it keeps the hand above the table; else the smallest pitch
    that keeps the hand :data:`HAND_CLEARANCE`, then :data:`HAND_MIN_CLEARANCE`, up at the lean
    or :data:`EXTRA_LEAN_DEG` more; else the steepest pitch."""
    def clear(pitch_deg: float, extra_deg: float, need: float) -> np.ndarray | None:
        q, _ = cut_rotation(inputs, lean + math.radians(extra_deg), math.radians(pitch_deg), dpsi)
        return q if hand_lowest(carry(g, q, edge0, press)) >= need else None

    for pitch_deg in PITCHES_DEG:
        q = clear(pitch_deg, 0.0, HAND_CLEARANCE)
        if q is not None:
            return q
    steepest = clear(PITCHES_DEG[-1], 0.0, 0.0)
    if steepest is not None:  # the steepest pitch keeps the hand off the table at least
        return steepest
    for need in (HAND_CLEARANCE, HAND_MIN_CLEARANCE):
        for pitch_deg in PITCHES_DEG:
            for extra in (0.0, EXTRA_LEAN_DEG):
                q = clear(pitch_deg, extra, need)
                if q is not None:
                    return q
    return cut_rotation(inputs, lean, math.radians(PITCHES_DEG[-1]), dpsi)[0]


def cut(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the knife's handle on its axis near the blade, turn it edge-down over the target
    (transport), press the edge along its own direction to :data:`CUT_DEPTH_FRACTION` of the
    target's height, hold, withdraw (module docstring)."""
    inputs = handle_grasp(inputs)
    if variant.tilt_axis == "y":
        variant = replace(variant, tilt_rad=CROSS_TILT_SCALE * variant.tilt_rad)
    g = grasp_frame(inputs, variant)
    lift = lift_height(inputs)
    f0 = functional_point(inputs)
    e = np.asarray(inputs.effect_point, float)
    hw = inputs.functional_half_width if inputs.functional_half_width > 0 else DEFAULT_BLADE_HALF_WIDTH
    lean, dpsi = (math.radians(a) for a in CUT_STYLES[variant.action % len(CUT_STYLES)])
    edge0 = f0 + hw * edge_rest_direction(inputs)
    h = inputs.target_height
    press = np.array([e[0], e[1], CUT_DEPTH_FRACTION * h])
    q = _blade_rotation(inputs, g, edge0, press, lean, dpsi)
    n = q @ UP  # the blade plane's normal (the blade lies flat at rest)
    down = unit(-UP + n[2] * n)  # the steepest way down within the blade's plane
    start = press - ((1.0 - CUT_DEPTH_FRACTION) * h + ABOVE) / float(-down[2]) * down
    high = start + (TRANSPORT_ABOVE - ABOVE) * UP
    approach = [replace(w, opening=PRE_GRASP_OPENING) if w.gripper == "open" else w for w in grasp_phase(inputs, g, lift)]
    return approach + [
        Waypoint("transport", carry(g, q, edge0, high)),
        Waypoint("align", carry(g, q, edge0, start), linear=True),
        Waypoint("press", carry(g, q, edge0, press), dwell_s=PRESS_DWELL_S, linear=True, contact=True),
        Waypoint("withdraw", carry(g, q, edge0, high), linear=True),
    ]
