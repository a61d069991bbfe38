"""Stage 1, *scene*: turn a validated :class:`SceneSpec` into a concrete :class:`Scene`.

Everything is drawn from generators seeded by ``(spec.seed, purpose, index)``, so the same
spec and seed always give the same objects, poses, GT MRG and task:

* object *i*'s instance parameters: ``default_rng([seed, 1, i])`` within the split's ranges;
* placements: ``default_rng([seed, 2])``; rejection sampling of (x, y, yaw) in the workspace
  until every object's footprint rectangle (grown by :data:`CLEARANCE`) is disjoint from the
  others' and from the arm's base keep-out disc;
* the task, when ``auto``: ``default_rng([seed, 3])``, uniform over the GT triplets whose
  relation is allowed;
* the placement jitter, when the spec asks for one: ``default_rng([seed, 4, jitter seed, i])``
  (:class:`~mrg_pipeline.scene.spec.PlacementJitterSpec`), applied after placement and checked
  like a requested pose.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from mrg_pipeline.errors import PlacementError, SpecError, TaskError
from mrg_pipeline.scene.library import make_instance
from mrg_pipeline.scene.relations import gt_triplets
from mrg_pipeline.scene.spec import SceneSpec
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.contents import BEAD, CRUMB, particle_layout
from mrg_pipeline.types import Pose, Scene, SceneObject, Triplet

CLEARANCE = 0.02  # m between footprints
MAX_TRIES = 4000


def footprint_corners(model, x: float, y: float, yaw: float) -> np.ndarray:
    """The 4 corners (world xy) of the model's footprint rectangle at (x, y, yaw)."""
    pts = np.concatenate([p.vertices[:, :2] for p in model.parts], axis=0)
    lo, hi = pts.min(axis=0) - CLEARANCE / 2, pts.max(axis=0) + CLEARANCE / 2
    local = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def rectangles_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Separating-axis test for two convex quadrilaterals given by their corners."""
    for poly in (a, b):
        for k in range(4):
            edge = poly[(k + 1) % 4] - poly[k]
            axis = np.array([-edge[1], edge[0]])
            pa, pb = a @ axis, b @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _fits(corners: np.ndarray, placed: list[np.ndarray], region: layout.Rect) -> bool:
    if not all(region.contains(float(x), float(y)) for x, y in corners):
        return False
    # keep-out disc around the arm's base: distance from origin to the rectangle
    centre = corners.mean(axis=0)
    if np.linalg.norm(centre) < layout.BASE_KEEPOUT or any(np.linalg.norm(c) < layout.BASE_KEEPOUT for c in corners):
        return False
    return not any(rectangles_overlap(corners, other) for other in placed)


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def place_objects(spec: SceneSpec, models: list) -> list[Pose]:
    """Poses for every object: the requested ones checked, the others sampled."""
    rng = np.random.default_rng([spec.seed, 2])
    poses: list[Pose | None] = [None] * len(models)
    placed: list[np.ndarray] = []
    for i, (o, model) in enumerate(zip(spec.objects, models)):
        if o.pose is None:
            continue
        yaw = math.radians(o.pose.yaw_deg)
        corners = footprint_corners(model, o.pose.x, o.pose.y, yaw)
        if not _fits(corners, placed, layout.TABLE):
            raise PlacementError(spec.source, f"objects[{i}].pose", "overlaps another object, the arm's base or leaves the table")
        placed.append(corners)
        poses[i] = Pose((o.pose.x, o.pose.y, 0.0), _yaw_quat(yaw))
    # place the largest free objects first: it makes rejection sampling far likelier to succeed
    order = sorted((i for i in range(len(models)) if poses[i] is None), key=lambda i: -models[i].footprint_radius)
    for i in order:
        for _ in range(MAX_TRIES):
            x = rng.uniform(layout.WORKSPACE.x0, layout.WORKSPACE.x1)
            y = rng.uniform(layout.WORKSPACE.y0, layout.WORKSPACE.y1)
            yaw = rng.uniform(-math.pi, math.pi)
            corners = footprint_corners(models[i], x, y, yaw)
            if _fits(corners, placed, layout.WORKSPACE):
                placed.append(corners)
                poses[i] = Pose((float(x), float(y), 0.0), _yaw_quat(yaw))
                break
        else:
            raise PlacementError(
                spec.source, f"objects[{i}]", f"no free place on the table for this {spec.objects[i].category} after {MAX_TRIES} tries"
            )
    return [p for p in poses if p is not None]


def jitter_poses(spec: SceneSpec, models: list, poses: list[Pose]) -> list[Pose]:
    """The poses moved by the spec's placement jitter (unchanged when it is off), each checked
    against the table, the arm's base and the other objects' footprints."""
    jitter = spec.placement_jitter
    if not jitter.active:
        return poses
    moved: list[Pose] = []
    placed: list[np.ndarray] = []
    for i, (model, pose) in enumerate(zip(models, poses)):
        rng = np.random.default_rng([spec.seed, 4, jitter.seed, i])
        radius = jitter.radius_um * 1e-6 * math.sqrt(rng.uniform())
        angle = rng.uniform(0.0, 2.0 * math.pi)
        x, y = pose.p[0] + radius * math.cos(angle), pose.p[1] + radius * math.sin(angle)
        w, _, _, z = pose.q
        corners = footprint_corners(model, x, y, 2.0 * math.atan2(z, w))
        if not _fits(corners, placed, layout.TABLE):
            raise PlacementError(spec.source, "placement_jitter",
                                 f"moves objects[{i}] onto another object, the arm's base or off the table")
        placed.append(corners)
        moved.append(Pose((float(x), float(y), pose.p[2]), pose.q))
    return moved


def choose_task(spec: SceneSpec, triplets: tuple[Triplet, ...]) -> Triplet:
    """The spec's task checked against the GT, or one drawn by seed among the allowed ones."""
    t = spec.task
    if not t.auto:
        wanted = Triplet(t.subject, t.relation, t.object)  # type: ignore[arg-type]
        if wanted not in triplets:
            listing = ", ".join(map(str, triplets)) or "none"
            raise TaskError(spec.source, "task", f"{wanted} is not a GT triplet of this scene (GT: {listing})")
        return wanted
    allowed = [tr for tr in triplets if tr.relation in t.allowed]
    if not allowed:
        names = ", ".join(r.label for r in t.allowed)
        raise TaskError(spec.source, "task", f"the scene has no GT triplet of the allowed relations ({names})")
    rng = np.random.default_rng([spec.seed, 3])
    return allowed[int(rng.integers(len(allowed)))]


def instantiate(spec: SceneSpec) -> Scene:
    """Build the scene's objects, place them, derive the GT MRG and choose the task."""
    models = []
    for i, o in enumerate(spec.objects):
        try:
            models.append(make_instance(o.category, spec.split, np.random.default_rng([spec.seed, 1, i]), o.params or None))
        except SpecError as err:  # name the field in the scene file, not in the library
            raise SpecError(spec.source, f"objects[{i}].params", err.problem) from None
        if (o.beads or o.crumbs) and models[-1].interior is None:
            raise SpecError(spec.source, f"objects[{i}].contents", f"a {o.category} has no interior to hold beads or crumbs")
        for count, particle in ((o.beads, BEAD), (o.crumbs, CRUMB)):
            if count:
                try:
                    particle_layout(models[-1], count, particle)
                except SpecError as err:
                    raise SpecError(spec.source, f"objects[{i}].contents", err.problem) from None
    poses = jitter_poses(spec, models, place_objects(spec, models))
    triplets = gt_triplets(models)
    task = choose_task(spec, triplets)
    counts: Counter[str] = Counter()
    objects = []
    for i, (o, model, pose) in enumerate(zip(spec.objects, models, poses)):
        counts[o.category] += 1
        objects.append(
            SceneObject(
                index=i,
                name=f"{o.category}_{counts[o.category]}",
                category=o.category,
                kind=model.kind,
                params=dict(model.params),
                model=model,
                pose=pose,
                beads=o.beads,
                crumbs=o.crumbs,
            )
        )
    return Scene(spec=spec, objects=tuple(objects), triplets=triplets, task=task)
