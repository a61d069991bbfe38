"""Wipe: sweep a held tool's wiping surface over the target in overlapping strokes from its
middle outward in every direction, each up the wall and over the rim, pushing what lies on the
surface off it, as a person wipes crumbs off a plate with a folded cloth."""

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
    horizontal,
    lift_height,
    unit,
    yaw_to,
)

#: The wiping surface runs this far above the observed floor (m): on it, as a cloth is laid on
#: a plate without bearing down (the held tool sits ~1 mm lower in the fingers than seen and
#: the arm sags; measured on relation-wipe: 1 mm higher than planned), so that a 3 mm crumb
#: meets the leading face at least 1.5 mm up and is pushed, not passed over (with a 1 mm gap the
#: surface ran 2.5 mm over the floor and slid over the crumbs), while it does not press on the
#: target (pressed into a plate, the tool's friction drags the plate along).
WIPE_GAP = 0.0
#: ... and this far above the modelled wall at the rim (m), the gap growing with the wall's
#: rise: the wall's height is modelled less exactly than the floor's, and pressed into a
#: plate's wall the tool's corners drag the plate along.
WIPE_GAP_RIM = 0.0015  # 1 mm: the same 60 % off relation-wipe, but the cloth slipped 30 mm in the hand
#: Strokes of a round, evenly spread over all directions from the target's middle, and rounds
#: (each turned by half the spacing from the one before). One round: a second one, through the
#: directions between, had strokes out of the arm's reach on relation-wipe.
STROKES = 8
ROUNDS = 1
#: The flat floor of a plate or pan spans about this fraction of its opening radius.
FLOOR_FRACTION_OF_OPENING = 0.66
#: A stroke ends with the surface's centre this far beyond the rim (m): its leading edge well
#: past it, so what it pushed over the rim falls off outside.
OVERRUN = 0.02
#: Height deviations of the swept path that are worth a waypoint (m), its sampling along (m).
PATH_TOLERANCE = 0.0004
PATH_STEP = 0.01
#: The surface's lowest point between strokes, above the rim (m).
CLEAR = 0.03


def wall_height(inputs: PrimitiveInputs, r: np.ndarray) -> np.ndarray:
    """Modelled height of the target's surface at distance ``r`` from the effect point: the
    observed floor out to :data:`FLOOR_FRACTION_OF_OPENING` of the opening radius, then a wall
    rising as 0.3 u + 0.7 u³ of the way to the observed rim (u from the wall's foot to the
    opening radius: a plate's or pan's wall rises slowly at its foot and steeply at the rim);
    beyond, the rim."""
    radius = max(inputs.target_opening_radius, 0.04)
    r_f = FLOOR_FRACTION_OF_OPENING * radius
    u = np.clip((np.asarray(r, float) - r_f) / (radius - r_f), 0.0, 1.0)
    z_f, z_r = inputs.floor_height, inputs.rim_height
    return z_f + (z_r - z_f) * (0.3 * u + 0.7 * u ** 3)


def wipe_height(inputs: PrimitiveInputs, r: np.ndarray) -> np.ndarray:
    """Least height of the wiping surface over distance ``r``: :func:`wall_height` plus the gap
    (:data:`WIPE_GAP` over the floor, growing to :data:`WIPE_GAP_RIM` with the wall's rise)."""
    z = wall_height(inputs, r)
    rise = np.clip((z - inputs.floor_height) / max(inputs.rim_height - inputs.floor_height, 1e-3), 0.0, 1.0)
    return z + WIPE_GAP + (WIPE_GAP_RIM - WIPE_GAP) * rise


def _footprint(inputs: PrimitiveInputs) -> np.ndarray:
    """Points of the wiping part's underside at rest relative to its centre (a 9 × 9 grid over
    the observed half length along the grasp axis and half width across it)."""
    a = unit(horizontal(np.asarray(inputs.grasp_axis, float)), np.array([1.0, 0.0, 0.0]))
    c = np.cross(UP, a)
    hl = inputs.functional_half_length if inputs.functional_half_length > 0 else 0.03
    hw = inputs.functional_half_width if inputs.functional_half_width > 0 else 0.03
    s = np.linspace(-1.0, 1.0, 9)
    return np.array([i * hl * a + j * hw * c for i in s for j in s])


def _yaw_for(a: np.ndarray, d: np.ndarray, hand: np.ndarray) -> np.ndarray:
    """The turn about the vertical that puts the tool's grasp axis along or across stroke
    ``d`` (a pad wipes with any of its four edges leading) with the least turn of the hand
    from its grasp: the hand's closing direction ``hand`` turns least."""
    u = np.cross(UP, d)
    best, best_q = -2.0, np.eye(3)
    for t in (d, -d, u, -u):
        q = yaw_to(a, t)
        c = float((q @ hand) @ hand)
        if c > best:
            best, best_q = c, q
    return best_q


def wipe(inputs: PrimitiveInputs, variant: GraspVariant = GraspVariant()) -> list[Waypoint]:
    """Grasp the wiping tool and wipe the target in :data:`STROKES` strokes, one in each of
    evenly spread directions (starting away from the arm's base, turned by ``action`` × 1/4 of
    the spacing), so that each line through the middle is swept both ways. A stroke sets the
    wiping surface (the tool's underside: it lay on the table, z = 0 at rest under the wiping
    part's middle: ``grasp_point + functional_offset``, moved along the grasp axis to halfway
    between the observed far end and the extent's other end) down with its trailing edge at
    the floor's edge behind the middle (what it lands on is swept by the opposite stroke),
    sweeps across the floor, up the wall and over the rim until its centre is :data:`OVERRUN`
    beyond it, then rises :data:`CLEAR` over the rim. (Starting at the middle, 8 strokes
    removed 35 % of relation-wipe's crumbs: what the set-down landed on stayed under it; across
    the whole floor, 60 %.) Along a stroke the surface is level, turned so that one of its
    edges leads (:func:`_yaw_for`), at the least height that keeps its whole underside above
    :func:`wipe_height`: where its leading corners meet the wall it rises with them. The
    first set-down is ``press``."""
    g = grasp_frame(inputs, variant)
    lift = lift_height(inputs)
    f0 = functional_point(inputs)
    a = unit(horizontal(np.asarray(inputs.grasp_axis, float)), np.array([1.0, 0.0, 0.0]))
    hl = inputs.functional_half_length
    if 0.0 < inputs.functional_tip <= 2.0 * hl:
        # the centroid of what is seen leans toward the side the camera sees; along the grasp
        # axis the observed far end (functional_tip beyond the centroid) and the extent fix
        # the wiping part's middle
        f0 = f0 + (inputs.functional_tip - hl) * a
    b0 = np.array([f0[0], f0[1], 0.0])  # the underside's middle, on the table at rest
    e = np.asarray(inputs.effect_point, float)
    e = np.array([e[0], e[1], 0.0])
    hand = unit(horizontal(g.r[:, 0]), np.array([1.0, 0.0, 0.0]))
    foot = _footprint(inputs)
    radius = max(inputs.target_opening_radius, 0.04)
    z_top = inputs.rim_height + CLEAR
    out = grasp_phase(inputs, g, lift)
    away = unit(horizontal(e), np.array([1.0, 0.0, 0.0]))
    th0 = math.atan2(away[1], away[0]) + (variant.action % 4) * math.pi / (2.0 * STROKES)
    for k in range(STROKES * ROUNDS):
        th = th0 + 2.0 * math.pi * (k % STROKES) / STROKES + (k // STROKES) * 2.0 * math.pi / (STROKES * ROUNDS)
        d = np.array([math.cos(th), math.sin(th), 0.0])
        q = _yaw_for(a, d, hand)
        pts = foot @ q.T  # the underside's points, turned, relative to its centre
        along = float(np.max(pts @ d))

        def z_at(s: float) -> float:
            r = np.linalg.norm((e + s * d)[None, :2] + pts[:, :2] - e[None, :2], axis=1)
            return float(np.max(wipe_height(inputs, r)))

        def pose(s: float, z: float):
            p = e + s * d
            return carry(g, q, b0, np.array([p[0], p[1], z]))

        s0 = -max(FLOOR_FRACTION_OF_OPENING * radius - along, 0.0)
        s1 = radius + OVERRUN
        xs = list(np.arange(s0, s1, PATH_STEP)) + [s1]
        zs = [z_at(s) for s in xs]
        keep = [0]
        for i in range(1, len(xs) - 1):  # drop points on the straight line to the next kept
            j = keep[-1]
            z_lin = zs[j] + (zs[i + 1] - zs[j]) * (xs[i] - xs[j]) / (xs[i + 1] - xs[j])
            if abs(zs[i] - z_lin) > PATH_TOLERANCE:
                keep.append(i)
        keep.append(len(xs) - 1)
        if k == 0:  # turned at the lift, clear of everything, before it moves
            c0 = g.p + lift * UP
            out.append(Waypoint("turn", carry(g, q, g.p, np.array([c0[0], c0[1], max(c0[2], z_top + f0[2])]))))
        out.append(Waypoint(f"over_{k + 1}", pose(s0, z_top)))
        out.append(Waypoint("press" if k == 0 else f"down_{k + 1}", pose(s0, zs[0]), linear=True, contact=True))
        for j, i in enumerate(keep[1:]):
            out.append(Waypoint(f"sweep_{k + 1}.{j + 1}", pose(xs[i], zs[i]), linear=True, contact=True))
        out.append(Waypoint(f"up_{k + 1}", pose(s1, z_top), linear=True))
    return out
