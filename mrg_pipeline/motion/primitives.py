"""Motion primitives: one per relation (DESIGN §7), from observed points to Cartesian waypoints.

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
from typing import Callable, Literal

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
POUR_ANGLE = math.radians(125.0)
#: Height of the pouring lip over the target rim (m).
POUR_LIP_HEIGHT = 0.05
DUMP_ANGLE = math.radians(120.0)
#: Height of the held contents centre over the target's top while flipped (m).
DUMP_HEIGHT = 0.12
CUT_PITCH = math.radians(30.0)
#: Press the blade edge to this fraction of the target's height (success: ≤ 20%).
CUT_DEPTH_FRACTION = 0.1
#: Press the wiping surface this far below the observed target surface (m).
WIPE_PRESS = 0.004
DEFAULT_BLADE_HALF_WIDTH = 0.015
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
    """

    name: str
    tool_pose: Pose
    gripper: GripperAction = "hold"
    dwell_s: float = 0.0
    linear: bool = False
    contact: bool = False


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

_Z = np.array([0.0, 0.0, 1.0])


def _unit(v: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        if fallback is None:
            raise ValueError("zero vector")
        return _unit(fallback)
    return np.asarray(v, float) / n


def rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation matrix about unit ``axis`` by ``angle`` (rad)."""
    u = _unit(np.asarray(axis, float))
    k = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def pose_of(r: np.ndarray, p: np.ndarray) -> Pose:
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = p
    return Pose.from_matrix(m)


def _horizontal(v: np.ndarray) -> np.ndarray:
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


def grasp_frame(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> Grasp:
    """The tool frame that grasps the held body (module docstring: top-down or rim grasp)."""
    g = np.asarray(inputs.grasp_point, float)
    a = _unit(np.asarray(inputs.grasp_axis, float), np.array([1.0, 0.0, 0.0]))
    psi = math.atan2(g[1], g[0])
    natural = np.array([math.sin(psi), -math.cos(psi), 0.0])
    if body_grasp(inputs):
        # a small container, held as a person holds a cup: a horizontal approach toward its
        # axis, the fingers closing across its body at half its height (the hand clear of
        # the opening); from the arm's side, or for a mug from opposite its handle
        c = np.asarray(inputs.held_center, float)
        z = _unit(_horizontal(c), np.array([1.0, 0.0, 0.0]))
        hd = _horizontal(g - c)
        if inputs.grasp_part == "grasp" and np.linalg.norm(hd) > 0.01:
            z = _unit(hd)
        x = _unit(np.cross(_Z, z))
        if x @ natural < 0:
            x = -x
        p = np.array([c[0], c[1], max(0.5 * inputs.held_height, MIN_GRASP_Z + 0.01)])
        r = np.column_stack([x, np.cross(z, x), z])
        return _vary(r, p, variant)
    elif inputs.grasp_part == "body":
        # a food: across its axis (any horizontal direction for a round one), pads centred on
        # its middle height, where a round or lying body is widest
        ah = _horizontal(a)
        x = _unit(np.cross(_Z, ah)) if np.linalg.norm(ah) > 0.5 else natural
        p = np.array([g[0], g[1], max(0.5 * inputs.held_height - PAD_MID, MIN_GRASP_Z)])
    elif abs(a[2]) < math.cos(math.radians(45.0)):
        x = _unit(np.cross(_Z, _horizontal(a)))
        p = np.array([g[0], g[1], max(g[2] - GRASP_DEPTH, MIN_GRASP_Z)])
    else:
        c = np.asarray(inputs.held_center if inputs.held_center is not None else g, float)
        radial = _unit(_horizontal(g - c), -_horizontal(c))
        r_rim = inputs.held_opening_radius if inputs.held_opening_radius > 0 else float(np.linalg.norm(_horizontal(g - c)))
        x = radial
        p = np.array([c[0], c[1], 0.0]) + r_rim * radial
        p[2] = max(inputs.held_height - RIM_GRASP_DEPTH, MIN_GRASP_Z)
    if x @ natural < 0:
        x = -x
    z = -_Z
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
        outward = _unit(_horizontal(p), np.array([1.0, 0.0, 0.0]))
        tilted = rot(u, variant.tilt_rad) @ r
        if (tilted[:, 2] @ outward - r[:, 2] @ outward) * variant.tilt_rad < 0:
            tilted = rot(u, -variant.tilt_rad) @ r
        r = tilted
    return Grasp(r, p)


def carry(grasp: Grasp, q: np.ndarray, body_point: np.ndarray, target: np.ndarray) -> Pose:
    """Tool pose that turns the held body by ``q`` and puts its rest point ``body_point`` at
    ``target``: ``R = Q R_g``, ``p = target − Q (body_point − p_g)``."""
    return pose_of(q @ grasp.r, np.asarray(target, float) - q @ (np.asarray(body_point, float) - grasp.p))


def _grasp_phase(inputs: PrimitiveInputs, grasp: Grasp, lift: float) -> list[Waypoint]:
    """Pre-grasp (back along the approach), descend, close, lift straight up by ``lift``."""
    approach = grasp.r[:, 2]
    eye = np.eye(3)
    return [
        Waypoint("pre_grasp", pose_of(grasp.r, grasp.p - PRE_GRASP * approach), "open"),
        Waypoint("descend", pose_of(grasp.r, grasp.p), "open", linear=True),
        Waypoint("close", pose_of(grasp.r, grasp.p), "close", dwell_s=CLOSE_DWELL_S),
        Waypoint("lift", carry(grasp, eye, grasp.p, grasp.p + lift * _Z), linear=True),
    ]


def _lift_height(inputs: PrimitiveInputs) -> float:
    return max(MIN_LIFT, inputs.target_height + CLEARANCE)


def _functional(inputs: PrimitiveInputs) -> np.ndarray:
    return np.asarray(inputs.grasp_point, float) + np.asarray(inputs.functional_offset, float)


def _handle_direction(inputs: PrimitiveInputs) -> np.ndarray:
    """Horizontal unit direction along the handle, from the grasp point toward the functional
    part: the grasp axis signed by the offset (the offset's own direction if the axis is
    vertical)."""
    off = _horizontal(np.asarray(inputs.functional_offset, float))
    a = _horizontal(np.asarray(inputs.grasp_axis, float))
    if np.linalg.norm(a) < 0.3:
        return _unit(off, np.array([1.0, 0.0, 0.0]))
    a = _unit(a)
    return -a if a @ off < 0 else a


def _directions(e: np.ndarray) -> list[np.ndarray]:
    """Horizontal candidate directions at ``e``: tangential (±), toward the base, away."""
    r = _unit(_horizontal(e), np.array([1.0, 0.0, 0.0]))
    t = np.cross(_Z, r)
    return [t, -t, -r, r]


# --------------------------------------------------------------------------------------------
# Primitives
# --------------------------------------------------------------------------------------------


def _yaw_to(d_from: np.ndarray, d_to: np.ndarray) -> np.ndarray:
    """The rotation about world z that turns horizontal direction ``d_from`` into ``d_to``."""
    a, b = _unit(_horizontal(d_from)), _unit(_horizontal(d_to))
    return rot(_Z, math.atan2(float(np.cross(a, b)[2]), float(a @ b)))


def _tool_directions(e: np.ndarray, dh: np.ndarray) -> list[np.ndarray]:
    """Horizontal directions to turn a held tool's handle→head direction ``dh`` into, in order of
    preference: the head pointing away from the arm's base at the effect point ``e`` (the hand
    then stays nearer the base and a head-down pitch tilts the approach back toward the base,
    away from the wrist singularity), ±45° from it, and the tool's own direction at rest."""
    r = _unit(_horizontal(e), np.array([1.0, 0.0, 0.0]))
    out = [r, rot(_Z, math.radians(45)) @ r, rot(_Z, -math.radians(45)) @ r, _unit(_horizontal(dh))]
    return out


def scoop(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the scooping tool, lift it, turn it about the vertical so its head points along
    ``variant.action``'s direction (:func:`_tool_directions`: by default away from the base)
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
    lift = _lift_height(inputs)
    f0 = _functional(inputs)
    e = np.asarray(inputs.effect_point, float)
    dh0 = _handle_direction(inputs)
    d = _tool_directions(e, dh0)[variant.action % 4]
    yaw = _yaw_to(dh0, d)
    n = np.cross(_Z, d)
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

    pitch = lambda th: rot(n, th) @ yaw  # noqa: E731
    above = rim + 0.02
    return _grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, yaw, f0, np.array([e[0], e[1], max(lift + f0[2], rim + 0.04 + drop(theta))]) - 0.0 * d)),
        Waypoint("over", carry(g, pitch(theta), f0, at(a_dip, above, theta))),
        Waypoint("dip", carry(g, pitch(theta), f0, at(a_dip, low_dip, theta)), linear=True, contact=True),
        Waypoint("sweep", carry(g, pitch(theta_end), f0, at(a_end, low_end, theta_end)), linear=True, contact=True),
        Waypoint("scoop_up", carry(g, pitch(theta_end * 0.5), f0, at(0.45 * r, floor + 0.5 * (rim - floor), theta_end * 0.5)), linear=True, contact=True),
        Waypoint("scoop_lift", carry(g, yaw, f0, at(0.3 * r, rim + 0.03, 0.0)), dwell_s=1.0, linear=True),
    ]


def _held_hull(inputs: PrimitiveInputs) -> np.ndarray | None:
    """Rest points of a held container's outline: its footprint circle at the table and at its
    top (``held_center``, radius the larger of its body and opening radii); ``None`` if unknown."""
    if inputs.held_center is None:
        return None
    r = max(inputs.held_body_radius, inputs.held_opening_radius)
    if r <= 0:
        return None
    c = np.asarray(inputs.held_center, float)
    a = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
    ring = np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a), np.zeros_like(a)])
    top = ring + np.array([0.0, 0.0, inputs.held_height])
    return np.vstack([ring, top])


def _tilt_sequence(inputs: PrimitiveInputs, g: Grasp, body_point: np.ndarray, target: np.ndarray,
                   w: np.ndarray, angle: float, name: str, dwell_s: float,
                   hull: np.ndarray | None = None, min_z: float = -np.inf) -> list[Waypoint]:
    """Turn the held body's up axis toward ``w`` by ``angle`` in three steps, keeping
    ``body_point`` at ``target`` — raised at a step where a ``hull`` point (rest) would come
    below ``min_z`` (a tilting cup's bottom swings down into the target); hold."""
    u = np.cross(_Z, w)
    steps = [angle * k / 3 for k in (1, 2, 3)]
    out = []
    for k, a in enumerate(steps):
        q = rot(u, a)
        t = np.asarray(target, float).copy()
        if hull is not None:
            lowest = float(np.min(t[2] + (hull - body_point) @ q[2]))
            t[2] += max(0.0, min_z - lowest)
        last = k == len(steps) - 1
        out.append(Waypoint(name if last else f"{name}_{round(math.degrees(a))}", carry(g, q, body_point, t),
                            dwell_s=dwell_s if last else 0.0, linear=k > 0))
    return out


def _untilt(tilt: list[Waypoint]) -> list[Waypoint]:
    """The tilt's intermediate waypoints in reverse, for the way back upright (a joint-space
    move straight back swung a cup's body down into the target)."""
    return [Waypoint("un" + w.name, w.tool_pose, linear=True) for w in reversed(tilt[:-1])]


def pour(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the container, carry its opening over the target, tilt it 110° so that its lip
    (the rim point that goes lowest) stays 3 cm above the target's rim over the effect point;
    hold 2 s; turn upright. ``variant.action`` picks the tilt direction (:func:`_directions`)."""
    g = grasp_frame(inputs, variant)
    lift = _lift_height(inputs)
    f0 = _functional(inputs)
    e = np.asarray(inputs.effect_point, float)
    w = _directions(e)[variant.action % 4]
    r_lip = inputs.held_opening_radius if inputs.held_opening_radius > 0 else 0.03
    lip0 = f0 + r_lip * w
    lip_target = np.array([e[0], e[1], inputs.rim_height + POUR_LIP_HEIGHT])
    over = carry(g, np.eye(3), f0, np.array([e[0], e[1], f0[2] + lift]))
    tilt = _tilt_sequence(inputs, g, lip0, lip_target, w, POUR_ANGLE, "tilt", 2.0,
                          _held_hull(inputs), inputs.rim_height + 0.01)
    return _grasp_phase(inputs, g, lift) + [
        Waypoint("transport", over),
        *tilt,
        *_untilt(tilt),
        Waypoint("upright", over, linear=True),
    ]


def dump(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the plate/pan, carry its contents centre over the target, flip it 120° (its surface 30°
    past vertical, so contents slide off) keeping the contents centre 12 cm above
    the target's top; hold 1.5 s; turn back upright. (135° needs ≥ 16 cm and is often out of
    the wrist's reach with a 10 cm handle offset.)"""
    g = grasp_frame(inputs, variant)
    lift = _lift_height(inputs)
    f0 = _functional(inputs)
    e = np.asarray(inputs.effect_point, float)
    w = _directions(e)[variant.action % 4]
    over = carry(g, np.eye(3), f0, np.array([e[0], e[1], f0[2] + lift]))
    target = np.array([e[0], e[1], inputs.target_height + DUMP_HEIGHT])
    return _grasp_phase(inputs, g, lift) + [
        Waypoint("transport", over),
        *_tilt_sequence(inputs, g, f0, target, w, DUMP_ANGLE, "flip", 1.5),
        Waypoint("upright", over),
    ]


def cut(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the knife, roll it 90° about its handle so the edge faces down, pitch the blade
    tip down (30°, or 45°/15° by ``variant.action``), bring the edge point under the blade
    centre 3 cm over the target at the effect point, press it down to 10% of the target's
    height (linear, 0.5 s hold), withdraw."""
    g = grasp_frame(inputs, variant)
    lift = _lift_height(inputs)
    f0 = _functional(inputs)
    e = np.asarray(inputs.effect_point, float)
    dh = _handle_direction(inputs)
    if inputs.edge_direction is not None:
        ed = _unit(_horizontal(np.asarray(inputs.edge_direction, float)))
    else:
        off = _horizontal(np.asarray(inputs.functional_offset, float))
        ed = _unit(off - (off @ dh) * dh, np.cross(_Z, dh))
    hw = inputs.functional_half_width if inputs.functional_half_width > 0 else DEFAULT_BLADE_HALF_WIDTH
    roll = rot(np.cross(ed, -_Z), math.pi / 2)
    pitch = (CUT_PITCH, math.radians(45.0), math.radians(15.0))[variant.action % 3]
    q = rot(np.cross(_Z, dh), pitch) @ roll
    edge0 = f0 + hw * ed
    above = np.array([e[0], e[1], inputs.target_height + 0.03])
    press = np.array([e[0], e[1], CUT_DEPTH_FRACTION * inputs.target_height])
    return _grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, np.eye(3), f0, np.array([e[0], e[1], f0[2] + lift]))),
        Waypoint("align", carry(g, q, edge0, above)),
        Waypoint("press", carry(g, q, edge0, press), dwell_s=0.5, linear=True, contact=True),
        Waypoint("withdraw", carry(g, q, edge0, above), linear=True),
    ]


def wipe(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the wiping tool, press its wiping surface onto the target's surface (4 mm into it)
    at one side, stroke across the surface and out over the far rim, lift. Stroke direction:
    tangential (``action`` 0/1: ±) or radial (2/3)."""
    g = grasp_frame(inputs, variant)
    lift = _lift_height(inputs)
    f0 = _functional(inputs)
    e = np.asarray(inputs.effect_point, float)
    dirs = _directions(e)
    w = dirs[variant.action % 4]
    radius = max(inputs.target_opening_radius, 0.04)
    eye = np.eye(3)
    start, mid = e - 0.6 * radius * w, e + 0.6 * radius * w
    off = e + (radius + 0.02) * w
    z_s = inputs.floor_height - WIPE_PRESS
    return _grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, eye, f0, np.array([start[0], start[1], f0[2] + lift]))),
        Waypoint("over", carry(g, eye, f0, np.array([start[0], start[1], inputs.rim_height + 0.03]))),
        Waypoint("press", carry(g, eye, f0, np.array([start[0], start[1], z_s])), linear=True, contact=True),
        Waypoint("stroke", carry(g, eye, f0, np.array([mid[0], mid[1], z_s])), linear=True, contact=True),
        Waypoint("stroke_off", carry(g, eye, f0, np.array([off[0], off[1], inputs.rim_height + 0.005])), linear=True, contact=True),
        Waypoint("retreat", carry(g, eye, f0, np.array([off[0], off[1], inputs.rim_height + 0.06])), linear=True),
    ]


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
        c = _functional(inputs)
        c = np.array([c[0], c[1], 0.5 * inputs.held_height])  # on the item's axis
        q = rot(g.r[:, 0], sign * phi)
        outward = _unit(_horizontal(e), np.array([1.0, 0.0, 0.0]))
        if (q @ g.r[:, 2]) @ outward < 0:  # approach turned outward first, the other end next
            q = rot(g.r[:, 0], -sign * phi)
        axis = _unit(q @ _horizontal(np.asarray(inputs.grasp_axis, float)), np.array([1.0, 0.0, 0.0]))
        if axis[2] < 0:
            axis = -axis  # from the lower end up
        tool_rel = q @ (gp - c)  # the tool frame relative to the item's centre
        sin_phi = max(math.sin(phi), 0.2)
        # the axis crosses the rim's plane over the opening's centre, the centre a distance s
        # up the axis from there: the lower end 1 cm over the floor, the fingers over the rim
        s_axis = max(hl - (rim - inputs.floor_height - 0.01) / sin_phi, (0.027 - tool_rel[2]) / sin_phi)
        centre = np.array([e[0], e[1], rim]) + s_axis * axis
        raise_z = 0.03 + max(hl - s_axis, 0.0) * sin_phi
        up = carry(g, q, c, centre + raise_z * _Z)
        down = carry(g, q, c, centre)
        return _grasp_phase(inputs, g, max(lift, hl + 0.02)) + [
            Waypoint("transport", up),
            Waypoint("lower", down, linear=True),
            Waypoint("release", down, "open", dwell_s=CLOSE_DWELL_S),
            Waypoint("retreat", pose_of(q @ g.r, np.asarray(down.p) + PRE_GRASP * _Z), linear=True),
        ]
    bottom = inputs.floor_height + 0.01
    if r_open < 0.07:
        bottom = max(bottom, rim + 0.02 - gp[2])
    over = np.array([e[0], e[1], gp[2] + lift])
    low = np.array([e[0], e[1], gp[2] + bottom])
    return _grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, eye, gp, over)),
        Waypoint("lower", carry(g, eye, gp, low), linear=True),
        Waypoint("release", carry(g, eye, gp, low), "open", dwell_s=CLOSE_DWELL_S),
        Waypoint("retreat", carry(g, eye, gp, low + PRE_GRASP * _Z), linear=True),
    ]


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
    Relation.SCOOP: 4,
    Relation.POUR: 4,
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
    "GraspVariant",
    "PrimitiveInputs",
    "Waypoint",
    "PRIMITIVES",
    "carry",
    "grasp_frame",
    "grasp_variants",
    "held_and_target",
    "waypoints",
]
