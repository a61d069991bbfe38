"""What every primitive shares: the observed inputs, waypoints, grasp variants, the grasp frame
and the held-body algebra (DESIGN §7).

Who is held, who is the target
------------------------------
For scoop, pour, cut, wipe and dump the robot holds the *subject* and acts on the *object*.
For contain the subject is the container: the robot holds the *object* (the item) and puts it
into the subject. :class:`PrimitiveInputs` therefore speaks of the **held** body (grasped) and
the **target** body (acted on); the motion stage maps subject/object to held/target by the
relation (:func:`held_and_target`).

Grasp conventions (tool frame: z = approach, out of the fingers; x = the direction the fingers
close along; y = z × x; origin between the pads, 1 cm above the fingertips)
-------------------------------------------------------------------------------------------
``grasp_axis`` is the principal axis of the grasp region's 3-D points (DESIGN §3.5): the
direction the grasped part extends along (a handle's length). The fingers close *across* it:
the grasp axis lies across the gap between the pads.

* **Top-down grasp** (``|axis_z| < cos 45°``: handles, rims of flat plates, foods): tool z =
  −world z, tool x = the horizontal direction perpendicular to the grasp axis, its sign the one
  nearer the arm's natural wrist yaw at that azimuth ψ, ``(sin ψ, −cos ψ, 0)``. The tool frame
  sits :data:`GRASP_DEPTH` below the observed (top) surface point, but never below
  :data:`MIN_GRASP_Z` (fingertips 3 mm above the table).
* **Rim grasp** (near-vertical grasp axis: the wrap-grasp region of a container's wall or a
  mug's loop handle): top-down pinch of the wall at the rim, on the side the grasp point was
  seen: tool x radial (across the wall), tool frame :data:`RIM_GRASP_DEPTH` below the rim at
  radius ``held_opening_radius`` from ``held_center``. Without ``held_center`` the grasp
  point's own x, y are taken to lie on the wall, pinched at the rim with the fingers closing
  along the horizontal line from the arm's base.
* Variants (tried in order by the planner, :func:`grasp_variants`): the gripper turned by π
  about its approach (the fingers are symmetric) and the approach tilted outward (away from
  the arm's base) by 25° or 45° about the tool x or y axis, for far targets where a vertical
  approach is out of reach.

Held-body motion: the held body is rigid in the hand, so if the tool is at ``(R_g, p_g)`` when
it closes, a body point ``b₀`` (world, at rest) is at ``p + R R_gᵀ (b₀ − p_g)`` when the tool is
at ``(R, p)``. To turn the body by a world rotation ``Q`` (relative to its rest orientation) and
bring its point ``b₀`` to ``t``: ``R = Q R_g``, ``p = t − Q (b₀ − p_g)`` (:func:`carry`).
Rotations ``Rot(u, θ)`` are Rodrigues': ``I + sin θ [u]ₓ + (1 − cos θ) [u]ₓ²``; tilting a
horizontal direction ``w`` about ``n = ẑ × w`` by +θ turns it *down* toward −ẑ, and ``ẑ``
about ``ẑ × w`` turns toward ``w``.

Heights: every object rests on the table, so the held body's lowest point is at z = 0 at
grasp time; lifting it by Δ puts its bottom at Δ. Transport lifts to clear the target's top by
:data:`CLEARANCE`. Apart from waypoints flagged ``contact`` (the held tool touches the target),
the tool frame stays ≥ 1 cm above the table; no arm geom comes within 2 mm of it (the IK's table
limit; the plan rejects < 1 mm anywhere on the trajectory).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mrg_pipeline.types import Pose, Relation

Vec3 = tuple[float, float, float]
GripperAction = Literal["open", "close", "hold"]

#: Tool frame below the observed top surface at a top-down grasp (m).
GRASP_DEPTH = 0.005
#: Lowest tool-frame height of a grasp (m): fingertips (1 cm beyond the tool frame) 3 mm up.
MIN_GRASP_Z = 0.013
#: The pads' middle beyond the tool frame, toward the wrist (m): they span 25 mm behind it to
#: 10 mm beyond it along the approach (robot_description.PAD_Z, tool frame at 0.130).
PAD_MID = 0.0075
#: A tilted approach raises the tool frame by this × sin(tilt) (m): the pads' corners, 10 mm
#: to each side of the tool axis, dip below the fingertips' centre.
TILT_RAISE = 0.012
#: Tool frame below the rim for a rim grasp (m).
RIM_GRASP_DEPTH = 0.015
#: Distance of the pre-grasp pose back along the approach (m).
PRE_GRASP = 0.10
#: Clearance of the held body over the target's top while carried (m).
CLEARANCE = 0.05
#: Smallest lift after grasping (m).
MIN_LIFT = 0.08
#: Time to close the gripper on the object (s), see trajectory.GRIPPER_RAMP_S.
CLOSE_DWELL_S = 0.6
#: Unobserved floor / surface height of a target, as a fraction of its height (kitchen vessels
#: and plates have 4–8 mm bottoms under 3–10 cm walls).
FLOOR_FRACTION = 0.15


@dataclass(frozen=True)
class PrimitiveInputs:
    """What the perception stages observed, in the world frame (m). See the module docstring.

    * ``grasp_point``: middle of the held body's grasp region (its observed top surface).
    * ``grasp_axis``: unit principal axis of the grasp region's points (fingers close across it).
    * ``effect_point``: middle of the target's region the relation acts on (contain region of a
      container, the body of a food, the wiped surface). Only its x, y are used: the
      affordance stage reports z = the target's top; heights come from the fields below.
    * ``held_height`` / ``target_height``: top of each body above the table.
    * ``target_rim_height``: rim of a target container (``None``: ``target_height``).
    * ``target_floor_height``: the target's interior floor or contents surface (containers), or
      its wiped surface (``None``: :data:`FLOOR_FRACTION` × ``target_height``).
    * ``target_opening_radius``: radius of the target's opening or wiped surface (0 if none).
    * ``functional_offset``: the held body's functional part (spoon head, blade centre, cup
      opening centre, wiping surface centre, plate/pan contents centre) minus ``grasp_point``.
    * ``functional_half_width``: half extent of the functional part across the grasp axis
      (knife: blade half-height); 0 = unknown (a default is used).
    * ``functional_half_length``: half extent of the functional part along the grasp axis
      (spoon head, blade length); 0 = unknown.
    * ``functional_tip``: horizontal distance along the grasp axis from the functional point
      to the part's far end (spoon tip, blade tip); 0 = unknown (``functional_half_length``).
    * ``edge_direction``: for blades, the horizontal direction from the blade's centre to its
      edge at rest (``None``: the part of ``functional_offset`` across the grasp axis).
    * ``held_center``: footprint centre of the held body (needed for rim grasps).
    * ``held_opening_radius``: rim radius of a held container (rim grasp, pour lip).
    * ``held_body_radius``: body radius of a held container about ``held_center``.
    * ``contents_point``: centroid of the target's seen contents (``None``: none seen). Not yet
      used by a primitive (a scoop aimed at it is the next step: beads settle to one side).
    """

    relation: Relation
    grasp_point: Vec3
    grasp_axis: Vec3
    effect_point: Vec3
    held_height: float
    target_height: float
    target_rim_height: float | None = None
    target_floor_height: float | None = None
    target_opening_radius: float = 0.0
    functional_offset: Vec3 = (0.0, 0.0, 0.0)
    functional_half_width: float = 0.0
    functional_half_length: float = 0.0
    functional_tip: float = 0.0
    edge_direction: Vec3 | None = None
    held_center: Vec3 | None = None
    held_opening_radius: float = 0.0
    grasp_part: str = "grasp"
    held_body_radius: float = 0.0
    contents_point: Vec3 | None = None
    #: Other observed objects as coarse obstacles (:class:`mrg_pipeline.motion.obstacles.Obstacle`),
    #: checked by the planner against the hand and held tool; () = none known.
    obstacles: tuple = ()

    @property
    def rim_height(self) -> float:
        return self.target_height if self.target_rim_height is None else self.target_rim_height

    @property
    def floor_height(self) -> float:
        if self.target_floor_height is not None:
            return self.target_floor_height
        return FLOOR_FRACTION * self.target_height


@dataclass(frozen=True)
class Waypoint:
    """A named tool-frame target; ``gripper`` acts on arrival, then the arm holds ``dwell_s``.

    ``linear``: reach it along a straight tool path from the previous waypoint.
    ``contact``: the held tool is designed to touch the target here.
    ``opening``: for ``gripper="open"``, open only this far (m; ``None``: fully), e.g. around
    a thin handle, so the fingers clear the table and neighbours (the planner then plans the
    whole motion with the fingers at the largest such opening).
    """

    name: str
    tool_pose: Pose
    gripper: GripperAction = "hold"
    dwell_s: float = 0.0
    linear: bool = False
    contact: bool = False
    opening: float | None = None


@dataclass(frozen=True)
class GraspVariant:
    """A grasp alternative: gripper turned by π about its approach (``flip``), approach tilted
    by ``tilt_rad`` about tool ``tilt_axis`` ('x' or 'y'), outward (away from the base) when
    positive, inward when negative, and a relation-specific
    alternative ``action`` (pour/dump tilt direction, cut pitch, wipe stroke direction)."""

    flip: bool = False
    tilt_rad: float = 0.0
    tilt_axis: str = "x"
    action: int = 0

    def label(self) -> str:
        return f"flip={int(self.flip)} tilt={math.degrees(self.tilt_rad):.0f}°/{self.tilt_axis} action={self.action}"


def held_and_target(relation: Relation) -> tuple[str, str]:
    """Which of ``("subject", "object")`` is held and which is the target, for ``relation``."""
    return ("object", "subject") if relation is Relation.CONTAIN else ("subject", "object")


# --------------------------------------------------------------------------------------------
# Geometry helpers
# --------------------------------------------------------------------------------------------

UP = np.array([0.0, 0.0, 1.0])


def unit(v: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        if fallback is None:
            raise ValueError("zero vector")
        return unit(fallback)
    return np.asarray(v, float) / n


def rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation matrix about unit ``axis`` by ``angle`` (rad)."""
    u = unit(np.asarray(axis, float))
    k = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def pose_of(r: np.ndarray, p: np.ndarray) -> Pose:
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = p
    return Pose.from_matrix(m)


def horizontal(v: np.ndarray) -> np.ndarray:
    return np.array([v[0], v[1], 0.0])


@dataclass(frozen=True)
class Grasp:
    """The tool frame at the grasp: rotation ``r`` (3×3) and position ``p`` (world)."""

    r: np.ndarray
    p: np.ndarray


#: A held container whose body radius is at most this is grasped across its body (m): the
#: fingers open 96 mm, so 82 mm leaves 7 mm each side.
BODY_GRASP_MAX_RADIUS = 0.041


def body_grasp(inputs: PrimitiveInputs) -> bool:
    """Whether the held body is a container small enough to close the hand across."""
    return (inputs.relation in (Relation.POUR, Relation.DUMP) and inputs.held_center is not None
            and 0.0 < inputs.held_body_radius <= BODY_GRASP_MAX_RADIUS)


#: Half a vessel wall (m): a rim pinch centres its pads this far inside the observed rim radius.
RIM_HALF_WALL = 0.002
#: Tool frame below the rim for a rim pinch of a poured container (m): the pads (35 mm along
#: the approach) then cover the top 35 mm of the wall, the lever over which their pressure
#: resists the body's weight turning it about a horizontal axis across the pads.
RIM_PINCH_DEPTH = 0.025
#: Lean of a bowl's rim pinch (rad): the approach turned toward the bowl's axis so that the
#: flat pads follow the chord of its wall, which curves inward below the rim (a vertical pinch
#: touched the outer wall only at the rim and the inner one only low down, a couple that let
#: the bowl's weight turn it 20° in the hand).
RIM_PINCH_LEAN = math.radians(12.0)


def rim_pinch(inputs: PrimitiveInputs) -> bool:
    """Whether a held container is poured (or dumped) from a top-down pinch of its wall at the
    rim: one too wide to close the hand across whose grasp region is its wall (a bowl, a plate's
    rim) or a handle seen with a horizontal axis (a pot's short side loop, a pan's long handle:
    a pinch of either pivots the body about the closing axis, where only the pads' torsional
    friction resists; a 0.44 kg pan's centre 12 cm from its handle grasp turned it out)."""
    if inputs.relation not in (Relation.POUR, Relation.DUMP) or inputs.held_center is None or inputs.held_opening_radius <= 0:
        return False
    if body_grasp(inputs):
        return False
    a = unit(np.asarray(inputs.grasp_axis, float), np.array([1.0, 0.0, 0.0]))
    return inputs.grasp_part == "wrap-grasp" or (inputs.grasp_part == "grasp" and abs(a[2]) < math.cos(math.radians(45.0)))


def rim_pinch_direction(inputs: PrimitiveInputs) -> np.ndarray:
    """Horizontal unit direction from the held container's centre to the rim point pinched: the
    side toward the arm's base (the hand stays near it), turned a quarter away from a handle
    (the grasp region's side, and the opposite one where a pot's second handle is); for a dump
    (a pan's single handle) an eighth."""
    c = np.asarray(inputs.held_center, float)
    toward_base = unit(-horizontal(c), np.array([-1.0, 0.0, 0.0]))
    if inputs.grasp_part != "grasp":
        return toward_base
    hd = horizontal(np.asarray(inputs.grasp_point, float) - c)
    if np.linalg.norm(hd) < 0.01:
        return toward_base
    d = unit(np.cross(UP, unit(hd)))
    d = d if d @ toward_base >= 0 else -d
    if inputs.relation is Relation.DUMP:
        # a pan's one long handle: pinched halfway toward it, nearer the centre of mass (the
        # handle's weight draws it from the pan's axis toward the handle)
        d = unit(d + unit(hd))
    return d


def loop_handle(inputs: PrimitiveInputs) -> bool:
    """Whether a poured container is held by an upright loop handle on its side (a teapot's: a
    grasp region whose axis is near vertical on a container too wide to close the hand across)."""
    if inputs.relation is not Relation.POUR or inputs.held_center is None or body_grasp(inputs):
        return False
    a = unit(np.asarray(inputs.grasp_axis, float), np.array([1.0, 0.0, 0.0]))
    hd = horizontal(np.asarray(inputs.grasp_point, float) - np.asarray(inputs.held_center, float))
    return inputs.grasp_part == "grasp" and abs(a[2]) >= math.cos(math.radians(45.0)) and float(np.linalg.norm(hd)) > 0.01


def loop_handle_direction(inputs: PrimitiveInputs) -> np.ndarray:
    """Horizontal unit direction from the held container's centre toward its loop handle."""
    return unit(horizontal(np.asarray(inputs.grasp_point, float) - np.asarray(inputs.held_center, float)))


#: Fingertips of a loop-handle grasp above the table, as a fraction of the body's height
#: (a mug's handle joins its body at 0.25 and 0.8 of its height).
LOOP_GRASP_TIP = 0.33
#: A loop-handled container whose body was seen at least this much wider than its opening
#: (m) has a shoulder (a teapot): its opening is pinched (:func:`shoulder_pinch`).
SHOULDER_MIN_RUN = 0.01
#: Tool frame down the shoulder from the lip at a teapot's opening pinch (m): the pads cover
#: 8–43 mm below the lip along it. Sensitive: at 25 mm (0–35 mm) paper-inter-14's 0.39 kg
#: teapot turned 15° in the hand and slipped 24 mm, at 33 mm paper-inter-02's dropped, at 29 mm
#: two of them turned and poured a quarter of their beads.
SHOULDER_PINCH_DEPTH = 0.033
#: Bounds of the lean of a teapot's opening pinch (rad), see :func:`shoulder_lean`.
SHOULDER_LEAN_RANGE = (math.radians(15.0), math.radians(40.0))
#: Opening of the fingers around a teapot's opening wall before the pinch (m): the inner
#: finger then passes through the opening (fully open, 96 mm, it met the far lip).
SHOULDER_PINCH_OPENING = 0.03
#: Largest tilt variant about the closing axis applied to a teapot's opening pinch (rad). It
#: turns the pads off the shoulder's slope: at 25° paper-inter-02's teapot (0.51 m from the
#: base) turned 36° in the hand during the lift and fell; at 20° it and paper.yaml's three
#: other teapots held and poured (at 15° paper-inter-14's planned only over a lip turned 45°,
#: pour.SHOULDER_SIDE_LIP, and poured 45%). Sensitive: measured on those four scenes only.
SHOULDER_MAX_TILT = math.radians(20.0)


def shoulder_pinch(inputs: PrimitiveInputs) -> bool:
    """Whether a poured container is a teapot to pinch at its opening: held by an upright loop
    handle (:func:`loop_handle`) with an opening seen narrower than its body (a shoulder)."""
    return loop_handle(inputs) and inputs.held_body_radius > inputs.held_opening_radius + SHOULDER_MIN_RUN


def shoulder_lean(inputs: PrimitiveInputs) -> float:
    """Lean from vertical of a teapot's shoulder below its opening, from what was seen: the wall
    falls from the opening (``held_opening_radius`` at ``held_height``) out to the widest body
    (``held_body_radius``) at about half the height, clamped to :data:`SHOULDER_LEAN_RANGE`
    (30–34° on paper.yaml's teapots, a few degrees under their wall's slope at the lip)."""
    lo, hi = SHOULDER_LEAN_RANGE
    run = inputs.held_body_radius - inputs.held_opening_radius
    if run <= 0 or inputs.held_height <= 0:
        return lo
    return float(np.clip(math.atan2(run, 0.5 * inputs.held_height), lo, hi))


def shoulder_pinch_direction(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> np.ndarray:
    """Horizontal unit direction from a teapot's centre to the point of its opening pinched: a
    quarter turn from its handle, on the side away from the arm's base (the approach, leaning
    outward down the shoulder, then points away from the base as the arm reaches out), or with
    ``variant.flip`` on the side toward it (the fingers are symmetric: for this pinch the flip
    picks the side instead), turned about the opening's axis by a tilt variant about y."""
    d = rim_pinch_direction(inputs)
    d = d if variant.flip else -d
    if variant.tilt_axis == "y" and variant.tilt_rad:
        # a tilt about the tool's y (the rim's tangent) would turn the pads off the shoulder's
        # slope: the pinch point is turned about the opening's axis by that angle instead
        d = rot(UP, variant.tilt_rad) @ d
    return d


def rim_opening_center(inputs: PrimitiveInputs) -> np.ndarray:
    """Centre of the held container's opening at its rim (rest, world)."""
    c = np.asarray(inputs.held_center, float)
    return np.array([c[0], c[1], inputs.held_height])


def grasp_frame(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> Grasp:
    """The tool frame that grasps the held body (module docstring: top-down or rim grasp)."""
    g = np.asarray(inputs.grasp_point, float)
    a = unit(np.asarray(inputs.grasp_axis, float), np.array([1.0, 0.0, 0.0]))
    psi = math.atan2(g[1], g[0])
    natural = np.array([math.sin(psi), -math.cos(psi), 0.0])
    if rim_pinch(inputs):
        # a person's pinch of a bowl's or pot's wall: fingers vertical across the wall at the
        # rim, closing radially, so the body's weight, whose lever is the radius, turns it about
        # a horizontal axis across the pads (resisted by the pads' pressure over their length)
        # and not about the closing axis
        d = rim_pinch_direction(inputs)
        c = np.asarray(inputs.held_center, float)
        p = np.array([c[0], c[1], 0.0]) + (inputs.held_opening_radius - RIM_HALF_WALL) * d
        rim = inputs.held_height
        if inputs.relation is Relation.DUMP and inputs.grasp_part == "grasp":
            # a pan's handle rises above its rim (the body's top seen is the handle's end):
            # the rim is taken no higher than the handle's middle seen
            rim = min(rim, float(g[2]))
        p[2] = max(rim - min(RIM_PINCH_DEPTH, 0.5 * rim), MIN_GRASP_Z)
        x = d if d @ natural >= 0 else -d
        z = -UP
        r = np.column_stack([x, np.cross(z, x), z])
        if inputs.grasp_part == "wrap-grasp" or inputs.relation is Relation.DUMP:  # a bowl's, plate's or pan's curved wall
            r = rot(np.cross(UP, d), RIM_PINCH_LEAN) @ r
        return _vary(r, p, variant)
    if shoulder_pinch(inputs):
        # a teapot: its loop handle held from above closes the fingers along the axis its
        # weight (centre 9 cm from the handle) turns it about, where only the pads' torsional
        # friction resists (0.28 N·m of the 0.37–0.42 N·m needed: it dropped). Its opening's
        # wall is pinched instead, a quarter turn from the handle (rim_pinch_direction), the
        # fingers closing across the wall: the approach leans outward by the shoulder's slope
        # so that the pads lie along the shoulder (a vertical pinch would touch only the lip's
        # edge), the tool frame SHOULDER_PINCH_DEPTH down the shoulder from the lip; the weight
        # then turns it about an axis across the pads, resisted by their pressure along them
        d = shoulder_pinch_direction(inputs, variant)
        c = np.asarray(inputs.held_center, float)
        lip = np.array([c[0], c[1], inputs.held_height]) + (inputs.held_opening_radius - RIM_HALF_WALL) * d
        x = d if d @ natural >= 0 else -d
        z = -UP
        r = rot(np.cross(UP, d), -shoulder_lean(inputs)) @ np.column_stack([x, np.cross(z, x), z])
        p = lip + SHOULDER_PINCH_DEPTH * r[:, 2]
        p[2] = max(p[2], MIN_GRASP_Z)
        # a tilt about x (the closing axis) turns the approach along the rim: by 45° the inner
        # finger, descending along a chord of the 6 cm opening, met its wall
        tilt = float(np.clip(variant.tilt_rad, -SHOULDER_MAX_TILT, SHOULDER_MAX_TILT)) if variant.tilt_axis == "x" else 0.0
        return _vary(r, p, GraspVariant(False, tilt, "x", variant.action))
    if loop_handle(inputs):
        # a wide mug's handle held as a hand holds it, from above: the fingers straddle the loop
        # and close across its width, the pads (35 mm along the approach) lying along its
        # outer bar, so the body's weight turns it about the closing axis against friction
        # spread over the pads' length
        radial = loop_handle_direction(inputs)
        x = unit(np.cross(UP, radial))
        if x @ natural < 0:
            x = -x
        p = np.array([g[0], g[1], max(LOOP_GRASP_TIP * inputs.held_height + 0.01, MIN_GRASP_Z)])
        z = -UP
        r = np.column_stack([x, np.cross(z, x), z])
        return _vary(r, p, variant)
    if body_grasp(inputs):
        # a small container, held as a person holds a cup: a horizontal approach toward its
        # axis, the fingers closing across its body at half its height (the hand clear of
        # the opening); from the arm's side, or for a mug from opposite its handle
        c = np.asarray(inputs.held_center, float)
        z = unit(horizontal(c), np.array([1.0, 0.0, 0.0]))
        hd = horizontal(g - c)
        if inputs.grasp_part == "grasp" and np.linalg.norm(hd) > 0.01:
            z = unit(hd)
        x = unit(np.cross(UP, z))
        if x @ natural < 0:
            x = -x
        p = np.array([c[0], c[1], max(0.5 * inputs.held_height, MIN_GRASP_Z + 0.01)])
        r = np.column_stack([x, np.cross(z, x), z])
        return _vary(r, p, variant)
    elif inputs.grasp_part == "body":
        # a food: across its axis (any horizontal direction for a round one), pads centred on
        # its middle height, where a round or lying body is widest
        ah = horizontal(a)
        x = unit(np.cross(UP, ah)) if np.linalg.norm(ah) > 0.5 else natural
        p = np.array([g[0], g[1], max(0.5 * inputs.held_height - PAD_MID, MIN_GRASP_Z)])
    elif abs(a[2]) < math.cos(math.radians(45.0)):
        x = unit(np.cross(UP, horizontal(a)))
        p = np.array([g[0], g[1], max(g[2] - GRASP_DEPTH, MIN_GRASP_Z)])
    else:
        c = np.asarray(inputs.held_center if inputs.held_center is not None else g, float)
        radial = unit(horizontal(g - c), -horizontal(c))
        r_rim = inputs.held_opening_radius if inputs.held_opening_radius > 0 else float(np.linalg.norm(horizontal(g - c)))
        x = radial
        p = np.array([c[0], c[1], 0.0]) + r_rim * radial
        p[2] = max(inputs.held_height - RIM_GRASP_DEPTH, MIN_GRASP_Z)
    if x @ natural < 0:
        x = -x
    z = -UP
    r = np.column_stack([x, np.cross(z, x), z])
    return _vary(r, p, variant)


def _vary(r: np.ndarray, p: np.ndarray, variant: GraspVariant) -> Grasp:
    """Apply a variant's flip (π about the approach) and tilt to the grasp frame ``(r, p)``."""
    p = p.copy()
    if variant.flip:
        r = r @ rot(np.array([0.0, 0.0, 1.0]), math.pi)
    if variant.tilt_rad:
        p[2] += TILT_RAISE * abs(math.sin(variant.tilt_rad))  # the fingers' lower corners dip
        u = r[:, 0] if variant.tilt_axis == "x" else r[:, 1]
        outward = unit(horizontal(p), np.array([1.0, 0.0, 0.0]))
        tilted = rot(u, variant.tilt_rad) @ r
        if (tilted[:, 2] @ outward - r[:, 2] @ outward) * variant.tilt_rad < 0:
            tilted = rot(u, -variant.tilt_rad) @ r
        r = tilted
    return Grasp(r, p)


def carry(grasp: Grasp, q: np.ndarray, body_point: np.ndarray, target: np.ndarray) -> Pose:
    """Tool pose that turns the held body by ``q`` and puts its rest point ``body_point`` at
    ``target``: ``R = Q R_g``, ``p = target − Q (body_point − p_g)``."""
    return pose_of(q @ grasp.r, np.asarray(target, float) - q @ (np.asarray(body_point, float) - grasp.p))


def grasp_phase(inputs: PrimitiveInputs, grasp: Grasp, lift: float) -> list[Waypoint]:
    """Pre-grasp (back along the approach), descend, close, lift straight up by ``lift``."""
    approach = grasp.r[:, 2]
    eye = np.eye(3)
    return [
        Waypoint("pre_grasp", pose_of(grasp.r, grasp.p - PRE_GRASP * approach), "open"),
        Waypoint("descend", pose_of(grasp.r, grasp.p), "open", linear=True),
        Waypoint("close", pose_of(grasp.r, grasp.p), "close", dwell_s=CLOSE_DWELL_S),
        Waypoint("lift", carry(grasp, eye, grasp.p, grasp.p + lift * UP), linear=True),
    ]


def lift_height(inputs: PrimitiveInputs) -> float:
    return max(MIN_LIFT, inputs.target_height + CLEARANCE)


def functional_point(inputs: PrimitiveInputs) -> np.ndarray:
    return np.asarray(inputs.grasp_point, float) + np.asarray(inputs.functional_offset, float)


def handle_direction(inputs: PrimitiveInputs) -> np.ndarray:
    """Horizontal unit direction along the handle, from the grasp point toward the functional
    part: the grasp axis signed by the offset (the offset's own direction if the axis is
    vertical)."""
    off = horizontal(np.asarray(inputs.functional_offset, float))
    a = horizontal(np.asarray(inputs.grasp_axis, float))
    if np.linalg.norm(a) < 0.3:
        return unit(off, np.array([1.0, 0.0, 0.0]))
    a = unit(a)
    return -a if a @ off < 0 else a


def target_directions(e: np.ndarray) -> list[np.ndarray]:
    """Horizontal candidate directions at ``e``: tangential (±), toward the base, away."""
    r = unit(horizontal(e), np.array([1.0, 0.0, 0.0]))
    t = np.cross(UP, r)
    return [t, -t, -r, r]


def yaw_to(d_from: np.ndarray, d_to: np.ndarray) -> np.ndarray:
    """The rotation about world z that turns horizontal direction ``d_from`` into ``d_to``."""
    a, b = unit(horizontal(d_from)), unit(horizontal(d_to))
    return rot(UP, math.atan2(float(np.cross(a, b)[2]), float(a @ b)))


def tool_directions(e: np.ndarray, dh: np.ndarray) -> list[np.ndarray]:
    """Horizontal directions to turn a held tool's handle→head direction ``dh`` into, in order of
    preference: the head pointing away from the arm's base at the effect point ``e`` (the hand
    then stays nearer the base and a head-down pitch tilts the approach back toward the base,
    away from the wrist singularity), ±45° from it, and the tool's own direction at rest."""
    r = unit(horizontal(e), np.array([1.0, 0.0, 0.0]))
    out = [r, rot(UP, math.radians(45)) @ r, rot(UP, -math.radians(45)) @ r, unit(horizontal(dh))]
    return out
