"""Tilting a held container about a horizontal axis (pour and dump) and turning it back."""

from __future__ import annotations

import math

import numpy as np

from mrg_pipeline.motion.primitives.base import (
    UP,
    Grasp,
    PrimitiveInputs,
    Waypoint,
    carry,
    rot,
)

#: The wrist's centre behind the tool frame along the approach (m): the tool frame is 0.130 m
#: beyond the end-effector flange, the lower wrist's joint a further ~0.06 m back.
WRIST_REACH = 0.19
#: Height the wrist's centre keeps above the table while a held body is tilted (m): the wrist
#: links' radius (~4.5 cm) and a margin.
WRIST_CLEARANCE = 0.10


def held_hull(inputs: PrimitiveInputs) -> np.ndarray | None:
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


def tilt_sequence(inputs: PrimitiveInputs, g: Grasp, body_point: np.ndarray, target: np.ndarray,
                   w: np.ndarray, angle: float, name: str, dwell_s: float,
                   hull: np.ndarray | None = None, min_z: float = -np.inf,
                   yaw: np.ndarray | None = None, linear_first: bool = False) -> list[Waypoint]:
    """Turn the held body's up axis toward ``w`` by ``angle`` in three steps, keeping
    ``body_point`` at ``target`` — raised at a step where a ``hull`` point (rest) would come
    below ``min_z`` (a tilting cup's bottom swings down into the target); hold. ``yaw`` (a
    rotation about world z, default none) turns the body before the tilt: ``Q = Rot(u, a) · yaw``.
    ``linear_first``: the first step too along a straight tool path (a joint move to it swung a
    mug into the cup it poured into)."""
    u = np.cross(UP, w)
    steps = [angle * k / 3 for k in (1, 2, 3)]
    y = np.eye(3) if yaw is None else np.asarray(yaw, float)
    out = []
    for k, a in enumerate(steps):
        q = rot(u, a) @ y
        t = np.asarray(target, float).copy()
        if hull is not None:
            lowest = float(np.min(t[2] + (hull - body_point) @ q[2]))
            t[2] += max(0.0, min_z - lowest)
        # past a quarter turn a top-down hand points up and the wrist hangs below the tool:
        # raise the body so that the wrist stays clear of the table
        tool = t - q @ (np.asarray(body_point, float) - g.p)
        wrist_z = tool[2] - WRIST_REACH * float((q @ g.r[:, 2])[2])
        t[2] += max(0.0, WRIST_CLEARANCE - wrist_z)
        last = k == len(steps) - 1
        out.append(Waypoint(name if last else f"{name}_{round(math.degrees(a))}", carry(g, q, body_point, t),
                            dwell_s=dwell_s if last else 0.0, linear=k > 0 or linear_first))
    return out


def untilt(tilt: list[Waypoint]) -> list[Waypoint]:
    """The tilt's intermediate waypoints in reverse, for the way back upright (a joint-space
    move straight back swung a cup's body down into the target)."""
    return [Waypoint("un" + w.name, w.tool_pose, linear=True) for w in reversed(tilt[:-1])]
