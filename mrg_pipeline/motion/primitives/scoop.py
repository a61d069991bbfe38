"""Scoop: dip the held tool's head into the target's bed of beads, scoop along the head's
opening, lift out and hold (:data:`DIP`, the default); or push the head under the contents
against the wall, level it under them, lift and hold (the motion before the dip).

The dip
-------
The scoop targets hold a bed of beads 3 layers deep (``scene.paper_suite.SCOOP_LAYERS``). The
head is brought over the bed at the flattest tip-down pitch at which the tool clears the rim
with the head's lowest point :data:`DIP_DEPTH` under the seen contents' surface (the centroid
of the seen contents' height, ``contents_point``), but not lower than :data:`DIP_FLOOR_MIN`
over the table (the floor under the bed is not seen; a container's bottom is ≥ 5 mm thick):
with 3 layers that is the bed's bottom layer. Its tip is placed at the first of
:data:`DIP_TIPS` (fractions of the opening's radius from its centre, away from the robot's
base) that gives the flattest such pitch. It goes straight down to :data:`DIP_ENTRY` over the
surface, then in along the tool's axis (tip first, the head edge-on) to the bottom of the dip,
dwells :data:`DIP_DWELL`, sweeps forward along the head's direction by up to :data:`DIP_SWEEP`,
rising at :data:`DIP_SWEEP_SLOPE` (``sweep``: a shovel's stroke, the beads ahead of the tip
flowing over its rim into the cavity), moves along the head's opening normal (forward and up)
until the tip is :data:`DIP_OUT` over the surface (``scoop``: the beads in front of the opening
enter it), then is lifted out in :data:`LIFT_STEPS` straight steps, each as flat as the rim
allows (down to :data:`HOLD_PITCH`, tipped up), and held 1 s. The fallback rung (actions 4–7, tried after
every variant of actions 0–3; pitched on the straight way down, :data:`SCOOP_YAWS`) models
the wall's cone from the container's floor under the bed (:data:`DIP_FLOOR_MIN` over the
table, the dip's own prior) instead of from the observed floor, which with a bed is its
surface: the same dip at a flatter pitch. Where no pitch clears the cone (a deep pot), the
cylinder under the rim is the wall, with the tip further out (:data:`DIP_POT_TIPS`).

A dish pitched 36–52° (what the handle allows over a bowl's or wok's rim) is only partly
submerged in a bed: dipped 10 mm under the surface (relation-scoop, 300 or 500 beads) its
cavity stayed empty (the beads flowed round it); dipped to the bed's bottom layer of 3 it took
6–8 beads (2 layers, 300 beads: none).

The push
--------

Why against the wall
--------------------
The contents are a sparse layer of 6 mm beads that roll to one side of the floor. A head
pushed slowly under a lone bead does not lift it: the bead rolls ahead of the leading edge (it
would have to be hit at about 0.5 m/s to ride up the head). Pinned between the leading edge
and the container's wall it cannot roll away, so the thin edge (a spoon's rim, a fork's or
turner's ground tip, see ``scene/library/tools.py``) slides under it; levelling the head then
rolls it into the bowl (or onto the blade). This is how one gathers the last peas of a plate.

The motion, from what the affordance stage observed
---------------------------------------------------
``contents_point`` (the centroid of the seen contents) gives where the beads lie; the head is
turned so that its tip points from the opening's centre toward them (or up to ±40° off that,
``variant.action``), pitched tip-down, dipped behind them to just above the floor, pushed
along the floor until the tip is :data:`PUSH_PAST` beyond their centroid, then :data:`RIDE`
further rising at :data:`RIDE_SLOPE` (up the floor's rounded edge), levelled about its tip to
the flattest pitch at which the tool still clears the rim and a conservative wall (raising the
tip so the head's bottom stays above the floor), then climbs the wall (:data:`CLIMB_STEPS`
straight steps): the tip follows a rounded wall, a quarter ellipse from where the ride ended to
the opening's radius at the rim, up to :data:`CLIMB_TOP` of the wall's height while the pitch
falls to :data:`CLIMB_PITCH` (the beads heaped against the wall stay pinned between it and the
head while the head levels under them: a bowl's, pot's or wok's wall is steepest at the rim),
is lifted straight out, levelled, and held 1 s.
The pitch and the run-up are the flattest and longest for which sample points of the head and
handle stay inside the opening (the head's front half) or inside the cone from the floor's
edge to the rim (the rest; where no pitch keeps inside it, the cylinder under the rim: a
pot's wall), or above the rim.

Flat heads in pans (2026-12-14): a flat head takes the rim seen over the target's opening
(``target_rim_height``: ``stages.affordance``'s ``target_rim_z``, the pan's handle left out:
seen-05 4.2 cm, was 6.1 with the handle; intra-13 5.3, was 6.9), and each lift step may move it
out along its direction by up to :data:`LIFT_REACH` where that lets it be flatter (the handle
crosses the near rim further behind the tip). paper-intra-13 (fork in a pan) then carries 12
beads (was 0: the beads rolled off the fork's tines tipped 15–20° down in the first lift steps,
now 12° and 7°); seen-09 still 23 (its plan changed, lift3–4 further out); seen-05's turner
still loses its 19 beads in the first lift step (tipped 24° → 8° down: a flat blade keeps no
rolling bead tipped down). A dish keeps the target's top as its rim: its plans are unchanged.

What was measured on the suite's scoop scenes (the outcome of every version, each failure's
cause) and what was tried and not kept: ``docs/scoop_history.md``.

Head model: the tip is ``functional_tip`` ahead of the head's observed centroid along the
handle. A head whose observed centroid stands more than :data:`DISH_MIN_Z` above the table is
a dish (spoon, ladle): its outer profile along the axis is modelled as the parabola
z = h·(x/ℓ)² with ``h`` = :data:`DISH_LIP_RATIO` × the centroid's height (the rim's height;
seen from above, a bowl's visible points centre about ⅔ of the way up) and ℓ the tip
distance. Pitched tip-down by θ its lowest point is the tip's rim when tan θ ≥ 2h/ℓ, else a
point of its bottom (:func:`_below_tip`). Otherwise the head is flat (fork, turner) and its
tip's lower edge is its lowest point at any tip-down pitch.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from mrg_pipeline.motion.obstacles import HAND_BASE, HAND_COLLAR, hand_points, hand_samples
from mrg_pipeline.motion.primitives.base import (
    UP,
    Grasp,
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
    yaw_to,
)

#: Head yaws tried (variant.action modulo their number), relative to the direction from the
#: opening's centre toward the contents (deg). Actions 0–3 pitch the head tip-down high over
#: the target (``tip_down``), then lower it; actions 4–7 pitch it on the straight way down, for
#: targets so far out that the high pitched pose is out of reach (paper-intra-13, -inter-13);
#: with the dip they also model the wall from the container's floor (module docstring).
SCOOP_YAWS = (0.0, 40.0, -40.0, 70.0)
#: Further head yaws of the fallback rung (actions from 2·len(SCOOP_YAWS) on, tried after every
#: other variant; deg): the head pointing sideways, so that the tip-down pitch leans the
#: gripper's approach sideways instead of out beyond the target, where the arm is stretched
#: (paper-seen-01: the elbow straight, 5.1 mm residual, at yaw 70; paper-intra-01 plans at 120).
RUNG_YAWS = (90.0, -90.0, 120.0, -120.0)
#: Tip-down pitch of a dish while it is pushed (rad): past its rim's slope (≈ 50°), so its rim
#: leads at the floor.
DISH_PUSH_PITCH = math.radians(58.0)
#: Tip-down pitch of a flat head while it is pushed (rad).
FLAT_PUSH_PITCH = math.radians(18.0)
#: Observed head centroid heights above this (m) mean a dish (module docstring).
DISH_MIN_Z = 0.006
#: A dish's rim height over its observed centroid's height.
DISH_LIP_RATIO = 1.5
#: Height of the head's lowest point over the observed floor while pushing (m).
PUSH_CLEARANCE = 0.002
#: How far the tip is pushed along the floor beyond the contents' centroid (m), and how far
#: behind it it starts (m; within the floor, :data:`FLOOR_RADIUS`).
PUSH_PAST = 0.0
PUSH_FROM = 0.045
#: Then on, how far it goes rising toward the wall, and at what slope (m, rad): pushed
#: straight into the floor's rounded edge (PUSH_PAST 4–10 mm with the stiff grasp of 10 mm
#: pad patches) the tip jams the beads against the wall and the solver kicks the bowl away.
RIDE = 0.008
RIDE_SLOPE = math.radians(40.0)
#: The handle's underside below the line through the tip along the tool, and its clearance
#: over the rim (m).
HANDLE_DROP = 0.008
RIM_CLEARANCE = 0.008
#: Clearance of the gripper base and collar (:data:`HAND_POINTS`) over the target's rim, or
#: beyond its opening's radius (m: the wall's thickness and a margin).
HAND_CLEARANCE = 0.012
HAND_OUTSIDE = 0.02
#: Clearance of the head's back half and the handle from the target's wall (m).
WALL_CLEARANCE = 0.004
#: Height of the tip above the observed floor after levelling, on top of the head's depth
#: below it (m).
LEVEL_RAISE = 0.002
#: The floor reaches at least this fraction of the opening's radius, or the contents.
FLOOR_RADIUS = 0.3
#: The climb up the wall after the level (module docstring): in how many straight steps, to
#: what fraction of the wall's height, ending at what tip-down pitch (rad; the pitch falls
#: linearly from the level's), and how far in from the wall the head is lifted out (m).
CLIMB_STEPS = 4
CLIMB_TOP = 0.8
CLIMB_PITCH = 0.0
CLIMB_OUT_IN = 0.02
#: Pitch at which the loaded head is lifted out and held (rad; negative: tip up), so that the
#: beads roll toward the head's root rather than off its tip.
HOLD_PITCH = math.radians(-5.0)
#: A tilt about the closing axis (the approach leaning along the handle) lowers the grasp by
#: this × sin(tilt) (m), taking back part of base.TILT_RAISE: raised by all of it, a 45° pinch
#: of a spoon's 15 mm-high handle closed above it (seen-01).
TILT_DROP = 0.006
#: Default tip distance of an unobserved head (m).
DEFAULT_TIP = 0.025
#: The dip (module docstring): the head lowered into the bed of beads, moved along its opening's
#: normal through it, lifted out tipped up. ``DIP``: use it (else the push along the floor).
DIP = True
#: How far the head's lowest point goes below the seen contents' surface (m) ...
DIP_DEPTH = 0.030
#: ... but not lower than this over the table (m): a container's bottom (≥ 5 mm) and a margin.
DIP_FLOOR_MIN = 0.009
#: Where the tip goes down, as fractions of the opening's radius from its centre along the
#: head's direction (the one at which the flattest pitch clears is kept, the first if equal).
DIP_TIPS = (0.3, 0.15, 0.45, 0.0)
#: ... and where no pitch clears the cone, with the cylinder under the rim as the wall (a pot's):
#: the tip further out, so that the handle crosses the near rim further behind it (flatter).
DIP_POT_TIPS = (0.7, 0.6, 0.45, 0.3)
#: Unseen contents (deep pots): their surface taken this far over the observed floor (m).
DIP_UNSEEN = 0.004
#: ``DIP_AWAY``: point the head away from the robot's base (else toward the seen contents).
DIP_AWAY = True
#: Pitches above this (rad) enter the bed along the tool's axis, flatter ones straight down ...
DIP_AXIS_MIN = math.radians(20.0)
#: ... from this far over the seen surface (straight down to there) (m).
DIP_ENTRY = 0.01
#: Dwell at the bottom of the dip (s).
DIP_DWELL = 0.3
#: The scoop along the opening's normal ends with the tip this far over the seen surface (m):
#: 4 mm gave kitchen-demo 3 beads, relation-scoop 8, inter-01 2, inter-05 7, intra-05 27;
#: 10 mm 5, 9, 5, 6, 28.
DIP_OUT = 0.010
#: Straight steps of the lift out of the bed, each as flat as the rim allows (8: inter-01 lost
#: its beads).
LIFT_STEPS = 4
#: How far a flat head may move out along its direction during each lift step (m).
LIFT_REACH = 0.02
#: The sweep after the dwell (m): the head moved forward along its direction from the bottom
#: of the dip (the first of 1, ¾, ½, ¼ of this that clears, with the wall's cone from the
#: container's floor, :data:`DIP_FLOOR_MIN`, as in the fallback rung) ...
DIP_SWEEP = 0.02
#: ... its tip staying within this fraction of the opening's radius from the centre.
DIP_SWEEP_REACH = 0.6
#: ... rising at this slope (rad): swept level, 3 mm over a bowl's floor, the beads jam between
#: the head and the wall (kitchen-demo's bowl was flung by the solver, relation-scoop's lifted
#: 2.8 cm); rising, they flow over the head.
DIP_SWEEP_SLOPE = math.radians(30.0)


#: Sample points of the gripper base and its collar in the tool frame, from the one model of the
#: hand (``motion.obstacles.HAND_BOXES``, :func:`~mrg_pipeline.motion.obstacles.hand_samples`),
#: checked against the target's rim. The fingers' box is left out: the fingers are closed on the
#: handle, which is checked with the tool's own samples (its underside :data:`HANDLE_DROP` below
#: the tool's line, :data:`RIM_CLEARANCE` over the rim) and may pass lower over the rim than the
#: hand's :data:`HAND_CLEARANCE`.
HAND_POINTS = hand_samples((HAND_BASE, HAND_COLLAR))


def _below_tip(theta: float, h: float, ell: float) -> float:
    """How far a dish's lowest point lies below its tip's rim, pitched tip-down by ``theta``
    (profile z = h·(x/ℓ)², x along the tool from the head's centre, tip at x = ℓ)."""
    if h <= 0.0:
        return 0.0
    c, s = math.cos(theta), math.sin(theta)
    tip = h * c - ell * s
    if s <= 0.0:
        return tip  # level (or tip-up): the bottom, h below the rim when level
    x = min(ell, ell * ell * s / (2.0 * h * c)) if c > 1e-9 else ell
    x = max(-ell, x)
    return tip - (h * (x / ell) ** 2 * c - x * s)


def _flattest(points: list[np.ndarray], pitches: np.ndarray,
              clears_at: Callable[[np.ndarray, float], bool]) -> tuple[np.ndarray, float] | None:
    """Of ``points``, the one that clears at the smallest of ``pitches`` (ascending: flattest
    first), with that pitch; the earlier point when equal; None when none clears at any."""
    best: tuple[np.ndarray, float] | None = None
    for p in points:
        for th in pitches:
            if clears_at(p, float(th)):
                if best is None or th < best[1] - 1e-9:
                    best = (p, float(th))
                break
    return best


def scoop(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the scooping tool, lift it, push its head under the contents against the wall,
    level it, lift it out and hold 1 s (module docstring)."""
    g = grasp_frame(inputs, variant)
    if variant.tilt_rad and variant.tilt_axis == "x":
        g = Grasp(g.r, g.p - np.array([0.0, 0.0, TILT_DROP * abs(math.sin(variant.tilt_rad))]))
    lift = lift_height(inputs)
    f0 = functional_point(inputs)
    e = np.asarray(inputs.effect_point, float)
    c = horizontal(e)
    dh0 = handle_direction(inputs)
    R = max(inputs.target_opening_radius, 0.03)
    rim, floor = inputs.rim_height, inputs.floor_height
    ell = inputs.functional_tip or inputs.functional_half_length or DEFAULT_TIP
    dish = f0[2] > DISH_MIN_Z
    h = DISH_LIP_RATIO * f0[2] if dish else 0.0
    if dish:
        # a dish keeps the target's seen top as its rim (a pan's or wok's handle included; its
        # plans were measured so): beads stay in its cavity tipped down. A flat head takes the
        # rim seen over the opening (``target_rim_height``), so that it levels sooner
        rim = inputs.target_height
    # the tool's tip at rest: a dish's rim, a flat head's lower edge
    tip0 = np.array([f0[0], f0[1], h]) + ell * dh0

    cp = horizontal(np.asarray(inputs.contents_point, float)) if inputs.contents_point is not None else c
    toward = cp - c
    if np.linalg.norm(toward) < 0.15 * R or (DIP and DIP_AWAY):  # contents in the middle: push away from the base
        toward = horizontal(c)
    u = unit(toward, np.array([1.0, 0.0, 0.0]))
    extra = variant.action - 2 * len(SCOOP_YAWS)
    yaw_deg = RUNG_YAWS[extra % len(RUNG_YAWS)] if extra >= 0 else SCOOP_YAWS[variant.action % len(SCOOP_YAWS)]
    d = rot(UP, math.radians(yaw_deg)) @ u
    yaw = yaw_to(dh0, d)
    n = np.cross(UP, d)

    end = cp + PUSH_PAST * d
    start = cp - PUSH_FROM * d
    if np.linalg.norm(start - c) > 0.6 * R:  # keep the start over the floor
        # the point on the line through cp along d, 0.6 R from the centre, behind cp
        b = float((cp - c) @ d)
        q = float((cp - c) @ (cp - c)) - (0.6 * R) ** 2
        s = b + math.sqrt(max(b * b - q, 0.0))
        start = cp - max(min(s, PUSH_FROM), 0.01) * d

    w = max(inputs.functional_half_width, 0.01)
    # sample points of the tool, as (distance behind the tip along the tool, sideways, depth
    # below the line through the tip along the tool): the head's outline and bottom, then the
    # handle (its underside HANDLE_DROP below that line) up to the hand
    body = [(a, sd * w * math.sqrt(max(0.0, 1.0 - ((ell - a) / ell) ** 2)), h * (1.0 - ((ell - a) / ell) ** 2))
            for a in np.linspace(0.0, 2.0 * ell, 9) for sd in (-1.0, 0.0, 1.0)]
    body += [(2.0 * ell + a, sd * 0.008, HANDLE_DROP) for a in np.linspace(0.0, 0.12, 13) for sd in (-1.0, 1.0)]

    floor_r = max(float(np.linalg.norm(cp - c)), FLOOR_RADIUS * R)  # the beads lie on the floor

    # the dip's fallback rung (actions from len(SCOOP_YAWS) on, tried after every variant of the
    # first) and the sweep: the cone's foot at the container's floor under the bed
    # (DIP_FLOOR_MIN over the table) instead of the observed floor (with a bed, its surface)
    rung = DIP and variant.action >= len(SCOOP_YAWS)
    container_floor = min(floor, DIP_FLOOR_MIN)
    wall = {"cone": True, "floor": container_floor if rung else floor}

    def wall_r(z: float) -> float:
        """A conservative radius of the target's inner wall at height z: the cone from the
        floor's edge (``floor_r``) to the rim (a bowl's or wok's wall bulges outside it, a pot's
        stands outside it); or, where no motion keeps inside that, the cylinder under the rim
        (a pot's wall)."""
        if not wall["cone"]:
            return R - RIM_CLEARANCE
        wf = wall["floor"]
        f = min(max((z - wf) / max(rim - wf, 1e-3), 0.0), 1.0)
        return floor_r + (R - RIM_CLEARANCE - floor_r) * f

    def clears(p: np.ndarray, z_tip: float, theta: float) -> bool:
        """Whether every sample point of the tool, with its tip at (p, z_tip) pitched tip-down by
        theta, is inside the target's conservative wall (:func:`wall_r`; the head's front half,
        which is to reach the wall, only inside the rim) or above the rim."""
        ct, st = math.cos(theta), math.sin(theta)
        for a, side, depth in body:
            q = p - a * ct * d + side * n
            z = z_tip + a * st - depth * ct
            if z >= rim + RIM_CLEARANCE:
                continue
            limit = R - RIM_CLEARANCE if a < ell else wall_r(z) - WALL_CLEARANCE
            if np.linalg.norm(q - c) > limit:
                return False
        # the hand: above the rim, or outside the target's wall
        hp = hand_points(pose(p, z_tip, theta), HAND_POINTS)
        low = hp[:, 2] < rim + HAND_CLEARANCE
        return not np.any(low & (np.linalg.norm(hp[:, :2] - c[:2], axis=1) < R + HAND_OUTSIDE))

    def pose(p: np.ndarray, z_tip: float, theta: float):
        return carry(g, rot(n, theta) @ yaw, tip0, np.array([p[0], p[1], z_tip]))

    if DIP:
        surf = float(inputs.contents_point[2]) if inputs.contents_point is not None else floor + DIP_UNSEEN
        z_low = max(surf - DIP_DEPTH, DIP_FLOOR_MIN)
        pitches = np.arange(0.0, math.radians(82.0), math.radians(4.0))
        zt = lambda th, zl=z_low: zl + _below_tip(float(th), h, ell)
        best = None
        for cone in (True, False):  # the cone; where no pitch clears it, the cylinder (a pot)
            wall["cone"] = cone
            best = _flattest([c + k * R * d for k in (DIP_TIPS if cone else DIP_POT_TIPS)], pitches,
                             lambda q, th: clears(q, zt(th), th))
            if best is not None:
                break
        if best is None:
            best = (c + DIP_TIPS[0] * R * d, float(DISH_PUSH_PITCH if dish else FLAT_PUSH_PITCH))
        p, th_d = best
        z_dip = zt(th_d)
        above = rim + 0.03 + _below_tip(th_d, h, ell)
        # in along the tool's axis (tip first, the head edge-on to the beads), where the pitch
        # allows; else straight down
        back = (surf + DIP_ENTRY - z_dip) / math.tan(th_d) if th_d > DIP_AXIS_MIN else 0.0
        p_over = p - back * d
        if back > 0.0 and not clears(p_over, z_dip + back * math.tan(th_d), th_d):
            p_over, back = p, 0.0
        z_tr = max(lift + f0[2], above + 0.03)
        wps = grasp_phase(inputs, g, lift) + [
            Waypoint("transport", carry(g, yaw, f0, np.array([p_over[0], p_over[1], z_tr]))),
            *([Waypoint("tip_down", pose(p_over, z_tr, th_d), linear=True)] if variant.action < len(SCOOP_YAWS) else []),
            Waypoint("over", pose(p_over, above, th_d), linear=True),
            *([Waypoint("entry", pose(p_over, z_dip + back * math.tan(th_d), th_d), linear=True)] if back > 0.0 else []),
            Waypoint("dip", pose(p, z_dip, th_d), linear=True, contact=True, dwell_s=DIP_DWELL),
        ]
        # sweep: forward along the head's direction, rising, the beads ahead of the tip flowing
        # over its rim into the cavity (a shovel's stroke)
        if DIP_SWEEP > 0.0:
            wall_floor, wall["floor"] = wall["floor"], container_floor
            for f in (1.0, 0.75, 0.5, 0.25):
                q = p + f * DIP_SWEEP * d
                zq = z_dip + f * DIP_SWEEP * math.tan(DIP_SWEEP_SLOPE)
                if np.linalg.norm(q - c) <= DIP_SWEEP_REACH * R and clears(q, zq, th_d):
                    p, z_dip = q, zq
                    wps.append(Waypoint("sweep", pose(p, z_dip, th_d), linear=True, contact=True))
                    break
            wall["floor"] = wall_floor
        # scoop: along the head's opening normal (forward and up) out through the bed's surface,
        # the beads in front of the opening entering it
        nrm = math.sin(th_d) * d + math.cos(th_d) * UP
        S = max(surf + DIP_OUT - z_dip, 0.0) / max(math.cos(th_d), 0.2)
        for f in (1.0, 0.75, 0.5, 0.25, 0.0):
            q = p + f * S * nrm
            if clears(horizontal(q), z_dip + f * S * nrm[2], th_d):
                break
        p, z0 = horizontal(q), float(z_dip + f * S * nrm[2])
        if f > 0.0:
            wps.append(Waypoint("scoop", pose(p, z0, th_d), linear=True, contact=True))
        th = th_d
        z_out = rim + 0.02 + _below_tip(0.0, h, ell)
        for k in range(1, LIFT_STEPS + 1):
            z = z0 + (z_out - z0) * k / LIFT_STEPS
            # a flat head also moves out toward the far wall where that lets it be flatter
            # (the handle crosses the near rim further behind the tip): tipped down, the beads
            # roll off it (LIFT_REACH)
            lifted = _flattest([p + s * d for s in ((0.0,) if dish else np.linspace(0.0, LIFT_REACH, 5))],
                               np.linspace(HOLD_PITCH, th, 12), lambda q, t, z=z: clears(q, z, t))
            if lifted is not None:
                p, th = lifted
            wps.append(Waypoint(f"lift{k}", pose(p, z, th), linear=True))
        return wps + [
            Waypoint("scoop_up", pose(p, z_out, HOLD_PITCH), linear=True),
            Waypoint("scoop_lift", pose(p, z_out + 0.02, HOLD_PITCH), linear=True, dwell_s=1.0),
        ]

    push_pitch = DISH_PUSH_PITCH if dish else FLAT_PUSH_PITCH
    z_at = lambda theta, raise_=0.0: floor + PUSH_CLEARANCE + raise_ + _below_tip(theta, h, ell)
    # the flattest pitch from push_pitch up, and the longest run-up, at which the tool clears
    # the rim both at the start and at the end of the push
    # (none clears either wall model: the push pitch, from PUSH_FROM behind the contents)
    theta_in, start, found = push_pitch, cp - PUSH_FROM * d, False
    for cone in (True, False):
        wall["cone"] = cone
        for th in np.arange(push_pitch, math.radians(80.0), math.radians(4.0)):
            runs = [k for k in (PUSH_FROM, 0.035, 0.025, 0.015)
                    if np.linalg.norm(cp - k * d - c) <= floor_r and clears(cp - k * d, z_at(th), th)]
            if runs and clears(end, z_at(th), th):
                theta_in, start, found = float(th), cp - runs[0] * d, True
                break
        if found:
            break
    z_in = z_at(theta_in)
    # level about the tip, as flat as the far rim lets the tool go
    theta_lv = theta_in
    for k in range(13):
        th = theta_in * k / 12
        if clears(end, z_at(th, LEVEL_RAISE), th):
            theta_lv = th
            break
    z_lv = z_at(theta_lv, LEVEL_RAISE)
    # the last RIDE of the push rises at RIDE_SLOPE: the tip follows the floor's rounded edge
    # up the wall instead of driving into it (the beads are pinned there)
    ride = end + RIDE * d
    z_ride = z_in + RIDE * math.tan(RIDE_SLOPE)
    theta_mid = 0.5 * (theta_in + theta_lv)
    z_mid = floor + PUSH_CLEARANCE + 0.5 * LEVEL_RAISE + _below_tip(theta_mid, h, ell)
    above = rim + 0.03 + _below_tip(theta_in, h, ell)
    out_z = rim + 0.04 + _below_tip(0.0, h, ell)
    z_tr = max(lift + f0[2], above + 0.03)
    wps = grasp_phase(inputs, g, lift) + [
        Waypoint("transport", carry(g, yaw, f0, np.array([start[0], start[1], z_tr]))),
        # pitch tip-down high above the rim, then straight down to it: pitched during the
        # joint-space move down to "over", seen-13's spoon moved 23 mm in the hand there (and
        # fell out during the climb); pitched first, it holds
        *([Waypoint("tip_down", pose(start, z_tr, theta_in), linear=True)] if variant.action < len(SCOOP_YAWS) else []),
        Waypoint("over", pose(start, above, theta_in), linear=True),
        Waypoint("dip", pose(start, z_in, theta_in), linear=True, contact=True),
        Waypoint("push", pose(end, z_in, theta_in), linear=True, contact=True),
        Waypoint("ride", pose(ride, z_ride, theta_in), linear=True, contact=True),
        Waypoint("tuck", pose(ride, max(z_ride, z_mid), theta_mid), linear=True, contact=True),
        Waypoint("level", pose(ride, max(z_ride, z_lv), theta_lv), linear=True, contact=True),
    ]
    # climb the wall: the tip follows a rounded wall (a quarter ellipse from where the ride
    # ended to the rim's radius at the rim) up to CLIMB_TOP of the wall's height while the head
    # levels, the beads pinned between the head and the wall; then up out of the target, a
    # little in from the wall
    z0 = max(z_ride, z_lv)
    r0 = float(np.linalg.norm(ride - c))
    dw = unit(ride - c, d)
    top = floor + CLIMB_TOP * (rim - floor)
    p_top, z_top, th_top = ride, z0, theta_lv
    for k in range(1, CLIMB_STEPS + 1):
        f = k / CLIMB_STEPS
        z = z0 + (top - z0) * f
        uu = min(max((z - z0) / max(rim - z0, 1e-3), 0.0), 1.0)
        r = r0 + (R - r0) * math.sqrt(max(0.0, 1.0 - (1.0 - uu) ** 2))
        p_top, z_top, th_top = c + max(r, r0) * dw, z, theta_lv + (CLIMB_PITCH - theta_lv) * f
        wps.append(Waypoint(f"climb{k}", pose(p_top, z_top, th_top), linear=True, contact=True))
    return wps + [
        Waypoint("scoop_up", pose(p_top, max(z_top, rim + 0.02 + _below_tip(th_top, h, ell)), HOLD_PITCH), linear=True),
        Waypoint("scoop_lift", pose(p_top - CLIMB_OUT_IN * dw, out_z + 0.01, HOLD_PITCH), linear=True, dwell_s=1.0),
    ]

