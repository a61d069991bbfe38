"""The measurements behind each relation's success predicate (DESIGN §7), from recorded state.

Every function reads only a :class:`Trace` (the recorded ``/sim/state`` samples) and the
scene's object models, so the same numbers can be recomputed from an archived episode. A
point p (world) is in an object's frame as ``T⁻¹ p`` with T the object's recorded pose.

* **scoop** ``beads_on_head``: beads, at the last sample, inside the subject's scoop region:
  its head's interior, or the box of its ``scoop`` part grown 3 mm sideways and 12 mm up;
  ``object_lift_m``: the highest rise of the object's frame origin (its base) above where it
  started, over all samples, so that a tool wedged in a bowl that lifts the bowl off the table
  does not count as a scoop.
* **pour** / **dump** ``fraction_in_target``: of the beads that started in the subject, the
  share inside the object's interior (grown 3 mm, a bead radius) at the last sample.
* **cut** ``blade_depth_fraction``: the lowest point of the subject's ``cut`` part (its
  vertices and points every 3 mm along its mesh edges) that came inside the object's
  footprint box, over all samples, as a fraction of the object's height, measured in the
  world's z from where the object's base rested at the first sample (0 = the table, 1 = its
  top; 1 when the blade never came over it). Measured in the object's own frame instead, a
  food lifted and tipped on the blade as it is withdrawn read 0 with the blade never below
  0.6 of its height (paper-inter-03's lemon, 2026-12-14); ``object_motion_m``: the
  object's horizontal displacement from the first to the last sample.
* **contain** ``centre_inside``: 1 when the object's centre (its frame origin lifted by half
  its height) lies in the subject's interior at the last sample, else 0; ``final_speed_mps``:
  the object's speed over the last two samples.
* **wipe** ``fraction_removed``: of the crumbs that started on the object's surface, the share
  no longer on it (outside its footprint box, or down on the table) at the last sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from mrg_pipeline.scene.library.mesh import edge_points
from mrg_pipeline.types import Pose, Relation, SceneObject, Triplet

BEAD_MARGIN = 0.003
ON_TABLE_Z = 0.006  # a crumb lower than this (its centre) lies on the table


@dataclass(frozen=True)
class StateSample:
    """One recorded simulator state."""

    t_ns: int
    object_poses: Mapping[str, Pose]
    beads: np.ndarray  # (B, 3) world
    crumbs: np.ndarray  # (C, 3) world


@dataclass(frozen=True)
class Trace:
    """The recorded states of an execution, with which object each bead and crumb started in."""

    samples: tuple[StateSample, ...]
    bead_owner: np.ndarray  # (B,) object index
    crumb_owner: np.ndarray  # (C,) object index


def to_frame(pose: Pose, points: np.ndarray) -> np.ndarray:
    """World points expressed in the frame of ``pose``."""
    inv = np.linalg.inv(pose.matrix())
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return pts @ inv[:3, :3].T + inv[:3, 3]


def _part_box(obj: SceneObject, affordance: str) -> tuple[np.ndarray, np.ndarray] | None:
    verts = [p.vertices for p in obj.model.parts if p.affordance == affordance]
    if not verts:
        return None
    v = np.concatenate(verts)
    return v.min(axis=0), v.max(axis=0)


def _footprint_box(obj: SceneObject) -> tuple[np.ndarray, np.ndarray]:
    v = np.concatenate([p.vertices for p in obj.model.parts])
    return v.min(axis=0), v.max(axis=0)


def _inside_interior(obj: SceneObject, pose: Pose, points: np.ndarray, margin: float = BEAD_MARGIN) -> np.ndarray:
    """Which world points lie in ``obj``'s interior (grown by ``margin`` upward and inward tolerance)."""
    if obj.model.interior is None or len(points) == 0:
        return np.zeros(len(points), dtype=bool)
    local = to_frame(pose, points)
    lowered = local - np.array([0.0, 0.0, margin])  # a bead resting just above the rim line counts
    return obj.model.interior.contains(local) | obj.model.interior.contains(lowered)


#: Largest spacing of the blade points the cut predicate measures, along the blade's mesh edges (m).
BLADE_POINT_SPACING = 0.003


def _blade_points(obj: SceneObject) -> np.ndarray:
    """The vertices of ``obj``'s ``cut`` parts and points at most :data:`BLADE_POINT_SPACING`
    apart along their mesh edges (object frame): a straight edge is one mesh edge between two
    vertices, and a food under its middle must count as under the blade."""
    pts = [np.concatenate([np.asarray(p.vertices, dtype=float), edge_points(p.vertices, p.triangles, BLADE_POINT_SPACING)])
           for p in obj.model.parts if p.affordance == "cut"]
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def beads_on_head(subject: SceneObject, pose: Pose, beads: np.ndarray) -> int:
    if len(beads) == 0:
        return 0
    inside = _inside_interior(subject, pose, beads)
    box = _part_box(subject, "scoop")
    if box is not None:
        local = to_frame(pose, beads)
        lo, hi = box[0] - [BEAD_MARGIN, BEAD_MARGIN, 0.0], box[1] + [BEAD_MARGIN, BEAD_MARGIN, 0.012]
        inside |= np.all((local >= lo) & (local <= hi), axis=1)
    return int(inside.sum())


def measure(relation: Relation, task: Triplet, objects: Sequence[SceneObject], trace: Trace) -> dict[str, float]:
    """The raw measurements of ``relation``'s predicate for ``task`` (module docstring)."""
    if not trace.samples:
        return {}
    subject, obj = objects[task.subject], objects[task.object]
    first, last = trace.samples[0], trace.samples[-1]
    if relation is Relation.SCOOP:
        z0 = first.object_poses[obj.name].p[2]
        lift = max(s.object_poses[obj.name].p[2] - z0 for s in trace.samples)
        return {"beads_on_head": float(beads_on_head(subject, last.object_poses[subject.name], last.beads)),
                "object_lift_m": float(lift)}
    if relation in (Relation.POUR, Relation.DUMP):
        mine = trace.bead_owner == task.subject
        if not mine.any():
            return {"fraction_in_target": 0.0}
        inside = _inside_interior(obj, last.object_poses[obj.name], last.beads[mine])
        return {"fraction_in_target": float(inside.mean())}
    if relation is Relation.CUT:
        lo, hi = _footprint_box(obj)
        blade_v = _blade_points(subject)
        base_z = float(first.object_poses[obj.name].p[2])
        lowest = np.inf
        for s in trace.samples:
            world = blade_v @ s.object_poses[subject.name].matrix()[:3, :3].T + s.object_poses[subject.name].matrix()[:3, 3]
            local = to_frame(s.object_poses[obj.name], world)
            over = np.all((local[:, :2] >= lo[:2]) & (local[:, :2] <= hi[:2]), axis=1)
            if over.any():
                lowest = min(lowest, float(world[over, 2].min()) - base_z)
        height = max(float(obj.model.height), 1e-6)
        fraction = 1.0 if not np.isfinite(lowest) else float(np.clip(lowest / height, 0.0, 1.0))
        moved = np.linalg.norm(np.array(last.object_poses[obj.name].p[:2]) - np.array(first.object_poses[obj.name].p[:2]))
        return {"blade_depth_fraction": fraction, "object_motion_m": float(moved)}
    if relation is Relation.CONTAIN:
        pose = last.object_poses[obj.name]
        centre = pose.matrix() @ np.array([0.0, 0.0, obj.model.height / 2, 1.0])
        inside = _inside_interior(subject, last.object_poses[subject.name], centre[None, :3], margin=0.0)
        speed = 0.0
        if len(trace.samples) >= 2:
            prev = trace.samples[-2]
            dt = max((last.t_ns - prev.t_ns) * 1e-9, 1e-9)
            speed = float(np.linalg.norm(np.array(pose.p) - np.array(prev.object_poses[obj.name].p)) / dt)
        return {"centre_inside": float(inside[0]), "final_speed_mps": speed}
    if relation is Relation.WIPE:
        mine = trace.crumb_owner == task.object
        if not mine.any():
            return {"fraction_removed": 0.0}

        def on_surface(sample: StateSample) -> np.ndarray:
            lo, hi = _footprint_box(obj)
            pts = sample.crumbs[mine]
            local = to_frame(sample.object_poses[obj.name], pts)
            within = np.all((local[:, :2] >= lo[:2]) & (local[:, :2] <= hi[:2]), axis=1)
            return within & (pts[:, 2] > ON_TABLE_Z)

        start = on_surface(first)
        if not start.any():
            return {"fraction_removed": 0.0}
        return {"fraction_removed": float(1.0 - (on_surface(last) & start).sum() / start.sum())}
    raise AssertionError(relation)
