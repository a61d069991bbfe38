"""Coarse obstacles from observed geometry, and the planner's hand / held-tool check against them.

Extraction (:func:`obstacles_from_graph`): every MRG node other than the recognised task's
subject and object is another object on the table (for the oracle its GT box, for a learned
method its detection). Its box's pixels are lifted with the recorded depth and camera pose
(:func:`mrg_pipeline.stages.affordance.lift_pixels`), pixels of the subject's and object's
part masks left out (their boxes may overlap), and the points above :data:`ABOVE_TABLE` kept.
The points nearest the camera-facing median of those points (within :data:`MAX_RADIUS` of it,
which leaves out a neighbour seen inside the same box) give a vertical cylinder
(:class:`Obstacle`): the camera sees an object's near half, so the radius is half the points'
extent across the camera's horizontal view direction, and the centre lies that radius behind
their nearest points along it; the top is the 98th percentile of their heights. Flat objects
(top below :data:`MIN_TOP`: cloths, sponges, thin boards) are left out — a gripper brushing a
cloth is not a collision that matters — and so is an object whose footprint holds the grasp
point or the target's effect point (the held body or the target rests on or in it: a pan
under an apple is a support, not an obstacle), and one whose centre lies within the held
container's observed footprint (:func:`held_body`: a duplicate detection of the held body).
The task's target itself (:func:`target_obstacle`, from its part mask's pixels) is an
obstacle for the hand until the fingers close (:attr:`Obstacle.until_grasp`): the held tool
then works in or over it. Nothing here reads the simulator's state.

Check (:func:`hand_hits`): the Gen3 Lite hand is :data:`HAND_BOXES` in the tool frame (the
planning model's gripper geoms); their surfaces are sampled every ~1 cm (:func:`hand_samples`,
which scoop uses too) and a sample is in
collision when it lies within an obstacle's cylinder grown by :data:`MARGIN` and below its top
plus :data:`MARGIN`. Held-tool points (a polyline through the held body's observed grasp
point, functional point and tip) are carried rigidly with the tool after the grasp and checked
the same way (:func:`points_hit`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from mrg_pipeline.types import Pose

#: Points lower than this above the table are the table (depth noise, shadows) (m).
ABOVE_TABLE = 0.01
#: Obstacles lower than this are left out (cloths, sponges) (m).
MIN_TOP = 0.025
#: Largest footprint radius of one obstacle (m): kitchen objects on the table are ≤ 12 cm across
#: their narrow side; seen points farther than this from the median belong to a neighbour.
MAX_RADIUS = 0.12
#: Fewest lifted points for an obstacle.
MIN_POINTS = 30
#: Neighbouring pixels whose points are farther apart than this belong to different surfaces (m).
JOIN_M = 0.015
#: Clearance kept between the hand / held tool and an obstacle's cylinder (m).
MARGIN = 0.01

#: The Gen3 Lite hand as boxes in the tool frame (m): (x range, y range, z range) of the
#: gripper base (two boxes) and of the fingers closed on a handle (the planning model's
#: geoms, robot_description / motion.model). From ``robot/gen3_lite.urdf``: the tool frame
#: lies 0.130 m beyond END_EFFECTOR along its z, turned +π/2 about it, so the gripper base's
#: 0.13 × 0.05 × 0.04 m box (END_EFFECTOR z 0.03–0.07) spans tool x ±0.065, y ±0.025,
#: z −0.100 … −0.060 (:data:`HAND_BASE`); behind it the 0.04 m-radius collar (:data:`HAND_COLLAR`)
#: and in front the fingers (:data:`HAND_FINGERS`). The one model of the hand: obstacle checks
#: (:func:`hand_hits`), cut's hand height and scoop's rim check all use it
#: (:func:`hand_samples`).
HAND_BOXES: tuple[tuple[tuple[float, float], tuple[float, float], tuple[float, float]], ...] = (
    ((-0.065, 0.065), (-0.025, 0.025), (-0.10, -0.06)),
    ((-0.04, 0.04), (-0.04, 0.04), (-0.14, -0.10)),
    ((-0.03, 0.03), (-0.01, 0.01), (-0.06, 0.01)),
)
#: Indices of :data:`HAND_BOXES`: the gripper base, its collar, the fingers.
HAND_BASE, HAND_COLLAR, HAND_FINGERS = 0, 1, 2


@dataclass(frozen=True)
class Obstacle:
    """A vertical cylinder standing on the table (world, m): footprint centre, radius, top.
    ``until_grasp``: checked against the hand only until the fingers close (the task's target,
    which the held tool then works in or over)."""

    center: tuple[float, float]
    radius: float
    top: float
    label: str = ""
    until_grasp: bool = False

    def as_dict(self) -> dict:
        return {"label": self.label, "center": [round(float(c), 4) for c in self.center],
                "radius": round(float(self.radius), 4), "top": round(float(self.top), 4),
                "until_grasp": self.until_grasp}


def cylinder_from_points(pts: np.ndarray, camera_xy: Sequence[float], label: str = "") -> Obstacle | None:
    """The vertical cylinder of an object's lifted points (world, above the table), seen from a
    camera at horizontal position ``camera_xy`` (module docstring); ``None`` if too few."""
    pts = np.asarray(pts, float).reshape(-1, 3)
    pts = pts[pts[:, 2] > ABOVE_TABLE]
    if len(pts) < MIN_POINTS:
        return None
    med = np.median(pts[:, :2], axis=0)
    pts = pts[np.linalg.norm(pts[:, :2] - med, axis=1) <= MAX_RADIUS]
    if len(pts) < MIN_POINTS:
        return None
    view = med - np.asarray(camera_xy, float)[:2]
    view = view / (np.linalg.norm(view) or 1.0)
    across = np.array([-view[1], view[0]])
    a, b = pts[:, :2] @ view, pts[:, :2] @ across
    b_lo, b_hi = np.percentile(b, [2, 98])
    a_lo, a_hi = np.percentile(a, [2, 98])
    r = 0.5 * float(b_hi - b_lo)
    a_c = max(float(a_lo) + r, 0.5 * float(a_lo + a_hi))
    centre = a_c * view + 0.5 * float(b_lo + b_hi) * across
    r = max(r, 0.5 * float(a_hi - a_lo))
    return Obstacle((float(centre[0]), float(centre[1])), r, float(np.percentile(pts[:, 2], 98)), label)


def largest_component(world: np.ndarray, keep: np.ndarray, others: np.ndarray | None = None) -> np.ndarray:
    """The largest 4-connected region of a box's lifted pixels ``world`` (h, w, 3; NaN: no
    depth) among ``keep`` that lie above :data:`ABOVE_TABLE`, neighbours joined only where their
    points are within :data:`JOIN_M` of each other (an object in front of another is cut off
    from it by the depth jump at its outline). Size counts only pixels outside ``others`` (the
    other nodes' boxes) where some are: a neighbour that reaches into the box is mostly inside
    its own box, the box's object mostly not."""
    valid = keep & np.isfinite(world[..., 2]) & (np.nan_to_num(world[..., 2], nan=-1.0) > ABOVE_TABLE)
    if not valid.any():
        return valid
    near_r = np.zeros_like(valid)
    near_d = np.zeros_like(valid)
    near_r[:, :-1] = valid[:, :-1] & valid[:, 1:] & (np.linalg.norm(world[:, :-1] - world[:, 1:], axis=-1) < JOIN_M)
    near_d[:-1] = valid[:-1] & valid[1:] & (np.linalg.norm(world[:-1] - world[1:], axis=-1) < JOIN_M)
    # regions: the connected components of the graph of near neighbour pairs
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    h, w = valid.shape
    idx = np.arange(h * w).reshape(h, w)
    rows = np.concatenate([idx[:, :-1][near_r[:, :-1]], idx[:-1][near_d[:-1]]])
    cols = np.concatenate([idx[:, 1:][near_r[:, :-1]], idx[1:][near_d[:-1]]])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(h * w, h * w))
    _, lab = connected_components(graph, directed=False)
    lab = lab.reshape(h, w)
    counts = np.bincount(lab[valid], minlength=h * w)
    if others is not None and (valid & ~others).any():
        counts = np.bincount(lab[valid & ~others], minlength=h * w)
    return valid & (lab == int(np.argmax(counts)))


def inside_footprint(ob: Obstacle, point: Sequence[float]) -> bool:
    return float(np.hypot(point[0] - ob.center[0], point[1] - ob.center[1])) <= ob.radius


def held_body(ob: Obstacle, points) -> bool:
    """Whether an obstacle's centre lies within the held container's observed footprint
    (``held_center``, ``held_body_radius``): it is the held body itself, seen beyond its mask
    (a learned method's second, larger box of paper-inter-02's teapot held the top of the
    teapot that its task box cut off, and that 'obstacle' 5 cm from the teapot's axis blocked
    every pour variant)."""
    r = float(getattr(points, "held_body_radius", 0.0) or 0.0)
    c = getattr(points, "held_center", None)
    return r > 0 and c is not None and float(np.hypot(ob.center[0] - c[0], ob.center[1] - c[1])) < r


def obstacles_from_graph(graph, recognition, capture, points) -> tuple[Obstacle, ...]:
    """Obstacles of the MRG's nodes other than the recognised edge's subject and object
    (module docstring). ``points`` are the affordance stage's :class:`AffordancePoints` (their
    masks are left out of the boxes; their grasp and effect points drop supports)."""
    from mrg_pipeline.stages.affordance import lift_pixels

    if recognition is None or not getattr(recognition, "recognised", False) or recognition.matched_edge is None:
        return ()
    e = graph.edges[recognition.matched_edge]
    h, w = capture.depth.shape
    task_px = np.zeros((h, w), bool)
    for m in (points.subject_mask, points.object_mask):
        y0, x0 = int(m.box.y0), int(m.box.x0)
        lab = np.asarray(m.labels) > 0
        hh, ww = min(lab.shape[0], h - y0), min(lab.shape[1], w - x0)
        if hh > 0 and ww > 0:
            task_px[y0:y0 + hh, x0:x0 + ww] |= lab[:hh, :ww]
    cam = np.asarray(capture.camera_pose.p, float)
    boxes = [tuple(int(v) for v in (n.box.x0, n.box.y0, n.box.x1, n.box.y1)) for n in graph.nodes]
    out: list[Obstacle] = []
    for k, node in enumerate(graph.nodes):
        if k in (e.subject, e.object):
            continue
        b = node.box
        x0, y0 = max(int(b.x0), 0), max(int(b.y0), 0)
        x1, y1 = min(int(b.x1), w - 1), min(int(b.y1), h - 1)
        if x1 < x0 or y1 < y0:
            continue
        vs, us = np.mgrid[y0:y1 + 1, x0:x1 + 1]
        keep = ~task_px[vs, us]
        pts, ok = lift_pixels(us.ravel().astype(float), vs.ravel().astype(float), capture)
        world = np.full((vs.size, 3), np.nan)
        world[ok] = pts
        world = world.reshape(vs.shape + (3,))
        others = np.zeros(vs.shape, bool)
        for j, (a0, b0, a1, b1) in enumerate(boxes):
            if j != k:
                others |= (us >= a0) & (us <= a1) & (vs >= b0) & (vs <= b1)
        pts = world[largest_component(world, keep, others)]
        label = f"node {k}" + (f" (object {node.object_index})" if node.object_index >= 0 else "")
        ob = cylinder_from_points(pts, cam[:2], label)
        if ob is None or ob.top < MIN_TOP:
            continue
        if inside_footprint(ob, points.grasp_point) or inside_footprint(ob, points.effect_point):
            continue
        if held_body(ob, points):
            continue
        out.append(ob)
    target = target_obstacle(points, capture)
    return tuple(out) + ((target,) if target is not None else ())


def target_obstacle(points, capture) -> Obstacle | None:
    """The task's target (the body not grasped) as an obstacle for the hand until the grasp
    (:attr:`Obstacle.until_grasp`), from its mask's lifted pixels; ``None`` when too few are
    seen, it is flat, or the grasp point lies in its footprint (the held body rests on or in
    it). paper-val-seen-22: the mug's grasp, approached from the side opposite its handle,
    which was the target pot's side, put the gripper base on the pot's rim; the fingers never
    reached the mug."""
    from mrg_pipeline.stages.affordance import lift_pixels

    m = points.object_mask if points.grasped == "subject" else points.subject_mask
    vs, us = np.nonzero(np.asarray(m.labels) > 0)
    if vs.size == 0:
        return None
    pts, _ = lift_pixels((us + int(m.box.x0)).astype(float), (vs + int(m.box.y0)).astype(float), capture)
    ob = cylinder_from_points(pts, np.asarray(capture.camera_pose.p, float)[:2], "target (until the grasp)")
    if ob is None or ob.top < MIN_TOP or inside_footprint(ob, points.grasp_point):
        return None
    return Obstacle(ob.center, ob.radius, ob.top, ob.label, until_grasp=True)


def _face_samples(lo: np.ndarray, hi: np.ndarray, step: float = 0.01) -> np.ndarray:
    """Points on the surface of the box [lo, hi] about ``step`` apart (corners included)."""
    axes = [np.linspace(lo[i], hi[i], max(2, int(np.ceil((hi[i] - lo[i]) / step)) + 1)) for i in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    on = np.zeros(len(g), bool)
    for i in range(3):
        on |= np.isclose(g[:, i], lo[i]) | np.isclose(g[:, i], hi[i])
    return g[on]


def hand_samples(boxes: Sequence[int] | None = None, step: float = 0.01) -> np.ndarray:
    """Surface samples (tool frame, m), about ``step`` apart, of :data:`HAND_BOXES` (all of them,
    or those at the indices ``boxes``, e.g. ``(HAND_BASE, HAND_COLLAR)``)."""
    chosen = range(len(HAND_BOXES)) if boxes is None else boxes
    return np.concatenate([_face_samples(np.array([b[0][0], b[1][0], b[2][0]]), np.array([b[0][1], b[1][1], b[2][1]]), step)
                           for b in (HAND_BOXES[i] for i in chosen)])


#: The hand's surface samples in the tool frame (every box of :data:`HAND_BOXES`).
HAND_SAMPLES = hand_samples()


def points_hit(pts: np.ndarray, obstacles: Iterable[Obstacle], margin: float = MARGIN) -> Obstacle | None:
    """The first obstacle that one of the world points ``pts`` comes within ``margin`` of."""
    pts = np.asarray(pts, float).reshape(-1, 3)
    for ob in obstacles:
        d = np.hypot(pts[:, 0] - ob.center[0], pts[:, 1] - ob.center[1])
        if np.any((d < ob.radius + margin) & (pts[:, 2] < ob.top + margin)):
            return ob
    return None


def hand_points(tool: Pose, samples: np.ndarray | None = None) -> np.ndarray:
    """World points of the hand's surface samples (:data:`HAND_SAMPLES`, or ``samples`` from
    :func:`hand_samples`) with the tool frame at ``tool``."""
    m = tool.matrix()
    return (HAND_SAMPLES if samples is None else samples) @ m[:3, :3].T + m[:3, 3]


def hand_hits(tool: Pose, obstacles: Sequence[Obstacle], margin: float = MARGIN) -> Obstacle | None:
    """The first obstacle the hand (:data:`HAND_BOXES`) at ``tool`` comes within ``margin`` of."""
    if not obstacles:
        return None
    return points_hit(hand_points(tool), obstacles, margin)


def held_points(grasp_point, functional_offset, grasp_axis, functional_tip: float, step: float = 0.01) -> np.ndarray:
    """World points (at rest) along the held body: grasp point → functional point → its tip."""
    g = np.asarray(grasp_point, float)
    f = g + np.asarray(functional_offset, float)
    a = np.asarray(grasp_axis, float)
    a = a / (np.linalg.norm(a) or 1.0)
    tip = f + max(float(functional_tip), 0.0) * a
    out = [g]
    for p, q in ((g, f), (f, tip)):
        n = int(np.ceil(np.linalg.norm(q - p) / step))
        out += [p + (q - p) * t for t in np.linspace(0, 1, n + 1)[1:]] if n > 0 else []
    return np.array(out)


def carried(points: np.ndarray, grasp_tool: Pose, tool: Pose) -> np.ndarray:
    """Body points ``points`` (world at grasp time, tool at ``grasp_tool``) with the tool at ``tool``."""
    rel = tool.matrix() @ np.linalg.inv(grasp_tool.matrix())
    return np.asarray(points, float) @ rel[:3, :3].T + rel[:3, 3]
