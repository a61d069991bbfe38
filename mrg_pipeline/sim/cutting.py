"""Cutting model: a blade passes into a food against a resisting force (DESIGN §7, *cut*).

Rigid-body PhysX cannot fracture a body, so a knife pressed on an apple would stop on its top.
Cutting is therefore modelled explicitly, in two parts:

1. **Collision filtering** (:func:`configure_collision_groups`, applied when a body is built in
   :mod:`mrg_pipeline.sim.objects`): the collision shapes of a blade (the shapes of an object
   lying inside the box of its ``cut`` part) and of a food (``model.kind == "food"``) get
   PhysX collision groups that never pair with each other. SAPIEN pairs shapes A and B iff
   ``(A.g0 & B.g1) or (B.g0 & A.g1)`` (and their ignore groups g2/g3 do not match). Every
   other shape keeps SAPIEN's default ``g0 = g1 = 1``. A food gets ``g0 = FOOD_BIT`` and
   ``g1 = all bits but BLADE_BIT``, a blade ``g0 = BLADE_BIT`` and ``g1 = all bits but
   FOOD_BIT``: blade × food is the only pair that does not collide; the handle, the fingers,
   the arm, the table, other foods and other blades all still collide with both.

2. **Resistance** (:class:`CuttingModel`, called by :func:`mrg_pipeline.stages.execute.execute`
   before every physics step): the blade is sampled as points ``b_i`` (its mesh vertices and
   points every :data:`SAMPLE_SPACING_M` along its mesh edges, in the tool's object frame).
   With ``T_k``, ``T_f`` the knife's and the food's poses, a point is *in the food* when
   ``T_f⁻¹ T_k b_i`` satisfies every half-space ``n_j · x + d_j ≤ 0`` of the food's convex
   collision hull (the hull PhysX cooked and simulates). Let ``I`` be the points in the food,
   ``ê`` the blade's edge direction in the world (``R_k`` times :data:`EDGE_LOCAL`: the library
   draws blades edge toward −y of the object frame, see ``tools._blade_tool``), ``p`` the
   centroid of the points of ``I`` on the blade's edge (:func:`edge_samples`: the edge inside
   the food, where the cut's resistance acts; applied at the centroid of all of ``I``, a
   leaned blade's push rolled a carrot, and at the most advanced points, a pitched blade's
   push rolled a tomato), and
   ``v = (v_k + ω_k × (p − c_k)) − (v_f + ω_f × (p − c_f))`` the blade's velocity relative to
   the food at ``p`` (``c`` the centres of mass). The edge moves into the food at
   ``v_e = v · ê``. When ``I`` is not empty and ``v_e > 0`` the force

       ``F = −R · min(1, v_e / V_REF) · u / |u|``,   ``u = v_k + ω_k × (p − c_k)``

   (opposing the blade's own motion, as a cutting force opposes a tool's feed; its direction
   is the blade's velocity rather than ``v`` so that a light food, which the force itself
   moves, cannot feed back into it: an explicit force along ``v`` shook a 40 g carrot, since
   ``R / V_REF · dt / m`` ≫ 1 for it) acts on the knife at ``p`` and ``−F`` on the food at
   ``p`` (Newton's third law, so the food is pushed — down into the table, or sideways when
   the blade is off its middle — and the grasp must hold the reaction). ``R`` is the food's
   cut resistance (:data:`CUT_RESISTANCE_N`, a property of its category); ``V_REF``
   regularises the force's onset at zero speed (on the knife, held by the arm's stiff
   drives, it acts as a damping ``R / V_REF`` below ``V_REF`` only). Outside the food, or
   when the edge stands still or moves out of the food, this force is zero.

3. **Faces** (same call): while the edge cuts (``v_e > 0``) the blade holds the food across
   the blade's plane (normal ``n̂ = R_k`` :data:`FACE_NORMAL_LOCAL`), as the cut's walls do:
   ``−clip(FACE_HOLD · m_f / dt · (v · n̂), ±FACE_LIMIT · R) n̂`` is added to ``F`` (the
   food's mass ``m_f``; ``FACE_HOLD`` ≤ 1 takes at most that share of the relative velocity
   across the blade out in one step, so the explicit force is stable). Without it a light
   round food rolled about the embedded blade under the edge's push; held while the blade
   came back out too, a tomato was flung off the table. Not modelled: the faces' friction
   along the plane, and slicing (a lengthwise draw only tilts ``u`` once ``v_e > 0``).

The forces are applied with ``add_force_at_point`` (PhysX clears them after each step);
nothing is welded, teleported or made kinematic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import sapien
from scipy.spatial import ConvexHull

from mrg_pipeline.scene.library.foods import CUT_RESISTANCE_N, DEFAULT_CUT_RESISTANCE_N
from mrg_pipeline.scene.library.model import Collision, ObjectModel

#: Affordance of a blade part (scene library), and the object kind of foods.
BLADE_AFFORDANCE = "cut"
FOOD_KIND = "food"
#: Contact-type bits of blades and foods (SAPIEN's default type bit is 1 << 0).
BLADE_BIT = 1 << 1
FOOD_BIT = 1 << 2
_ALL = 0xFFFFFFFF
#: The blade's edge direction in its object frame (the library's convention).
EDGE_LOCAL = np.array([0.0, -1.0, 0.0])
#: The blade plane's normal in its object frame (blades lie flat in the library).
FACE_NORMAL_LOCAL = np.array([0.0, 0.0, 1.0])
#: Share of the food's velocity across the blade plane (relative to the blade) that the
#: blade's faces take out per step (≤ 1 keeps the explicit force stable for the food; not for
#: a knife slipping in the pads, whose free effective mass at the edge is 9–26 g: see the note
#: at ``motion.primitives.cut.CUT_DEPTH_FRACTION``).
FACE_HOLD = 0.5
#: The faces' hold is at most this share of the food's cut resistance.
FACE_LIMIT = 0.5
#: Points within this of the most advanced one along the edge direction make the edge (m).
EDGE_BAND_M = 0.002
#: Spacing of the blade's sample points along its mesh edges (m).
SAMPLE_SPACING_M = 0.003
#: Edge speed into the food at which the resistance reaches its full value (m/s).
V_REF = 0.05
#: A collision shape belongs to the blade when all its points lie within the blade part's
#: box grown by this (m).
_BOX_TOL = 1e-4


def is_food(model: ObjectModel) -> bool:
    return model.kind == FOOD_KIND


def blade_vertices(model: ObjectModel) -> np.ndarray:
    """Vertices (object frame) of the model's ``cut`` parts; (0, 3) when it has none."""
    v = [np.asarray(p.vertices, float) for p in model.parts if p.affordance == BLADE_AFFORDANCE]
    return np.concatenate(v) if v else np.zeros((0, 3))


def _collision_points(c: Collision) -> np.ndarray:
    return np.asarray(c.world_points(), float)


def blade_collisions(model: ObjectModel) -> list[bool]:
    """Per collision shape of ``model``: whether it is (part of) the blade, i.e. lies inside
    the box of the model's ``cut`` part."""
    v = blade_vertices(model)
    if len(v) == 0:
        return [False] * len(model.collisions)
    lo, hi = v.min(axis=0) - _BOX_TOL, v.max(axis=0) + _BOX_TOL
    out = []
    for c in model.collisions:
        pts = _collision_points(c)
        out.append(bool(len(pts)) and bool(np.all((pts >= lo) & (pts <= hi))))
    return out


def collision_groups(model: ObjectModel, index: int, groups: Sequence[int]) -> list[int]:
    """The collision groups of ``model``'s collision shape ``index`` given its current
    ``groups`` (g2, g3 are kept): food and blade shapes never pair (module docstring)."""
    g = [int(x) for x in groups]
    if is_food(model):
        return [FOOD_BIT, _ALL & ~BLADE_BIT, g[2], g[3]]
    if blade_collisions(model)[index]:
        return [BLADE_BIT, _ALL & ~FOOD_BIT, g[2], g[3]]
    return g


def configure_collision_groups(model: ObjectModel, shapes: Sequence[sapien.physx.PhysxCollisionShape]) -> None:
    """Set the groups of ``shapes`` (built from ``model.collisions``, in order)."""
    if not is_food(model) and not any(blade_collisions(model)):
        return
    for k, shape in enumerate(shapes):
        shape.set_collision_groups(collision_groups(model, k, shape.get_collision_groups()))


def cut_resistance(model: ObjectModel) -> float:
    """The food's cut resistance R (N), by category."""
    return float(CUT_RESISTANCE_N.get(model.category, DEFAULT_CUT_RESISTANCE_N))


def blade_samples(model: ObjectModel, spacing: float = SAMPLE_SPACING_M) -> np.ndarray:
    """Sample points of the blade (object frame): its vertices and points at most ``spacing``
    apart along every edge of its triangle mesh."""
    pts = [blade_vertices(model)]
    for p in model.parts:
        if p.affordance != BLADE_AFFORDANCE:
            continue
        v = np.asarray(p.vertices, float)
        t = np.asarray(p.triangles, int)
        edges = np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)
        for a, b in edges:
            n = int(np.ceil(np.linalg.norm(v[b] - v[a]) / spacing))
            if n > 1:
                s = np.linspace(0.0, 1.0, n + 1)[1:-1, None]
                pts.append(v[a] + s * (v[b] - v[a]))
    return np.unique(np.round(np.concatenate(pts), 6), axis=0)


def edge_samples(samples: np.ndarray, bin_m: float = SAMPLE_SPACING_M) -> np.ndarray:
    """Which blade samples (object frame) lie on its edge: in slices ``bin_m`` long along the
    blade's length (object x), those within :data:`EDGE_BAND_M` of the slice's most advanced
    point along :data:`EDGE_LOCAL`."""
    lead = samples @ EDGE_LOCAL
    key = np.floor(samples[:, 0] / bin_m).astype(int)
    out = np.zeros(len(samples), dtype=bool)
    for k in np.unique(key):
        m = key == k
        out[m] = lead[m] >= lead[m].max() - EDGE_BAND_M
    return out


def hull_points(body: sapien.physx.PhysxRigidDynamicComponent) -> list[np.ndarray]:
    """Per convex-mesh collision shape of ``body``, its vertices as PhysX cooked them (at most
    255), in the body's frame."""
    out = []
    for shape in body.collision_shapes:
        if isinstance(shape, sapien.physx.PhysxCollisionShapeConvexMesh):
            local = np.asarray(shape.local_pose.to_transformation_matrix(), float)
            pts = np.asarray(shape.vertices, float) * np.asarray(shape.scale, float)
            out.append(pts @ local[:3, :3].T + local[:3, 3])
    return [p for p in out if len(p) >= 4]


def hull_halfspaces(points: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Per point set: its convex hull's half-spaces (K, 4), ``[n | d]`` with ``n · x + d ≤ 0``
    inside."""
    return [np.asarray(ConvexHull(p).equations, float) for p in points]


def inside(halfspaces: Sequence[np.ndarray], local: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Which points (food frame) lie inside any of the hulls (shrunk by ``margin``)."""
    mask = np.zeros(len(local), dtype=bool)
    for h in halfspaces:
        mask |= np.all(local @ h[:, :3].T + h[:, 3] <= -margin, axis=1)
    return mask


@dataclass
class CutPair:
    """A blade tool and a food it may cut, with the model's precomputed geometry."""

    blade_body: sapien.physx.PhysxRigidDynamicComponent
    food_body: sapien.physx.PhysxRigidDynamicComponent
    samples: np.ndarray  # (N, 3) blade points, blade object frame
    edge: np.ndarray  # (N,) bool: the sample lies on the blade's edge (edge_samples)
    halfspaces: list[np.ndarray]
    box: tuple[np.ndarray, np.ndarray]  # the food hull's box (food frame), a cheap first test
    resistance_n: float
    name: str


@dataclass
class CutState:
    """What the model did: the largest force applied (N), the number of steps with the blade
    in a food, and the largest depth of the blade's lowest point below the food's top (m)."""

    max_force_n: float = 0.0
    engaged_steps: int = 0
    max_depth_m: float = 0.0
    last_force_n: dict[str, float] = field(default_factory=dict)


def _pose_matrix(pose: sapien.Pose) -> np.ndarray:
    return np.asarray(pose.to_transformation_matrix(), float)


def _point_velocity(body: sapien.physx.PhysxRigidDynamicComponent, point: np.ndarray) -> np.ndarray:
    """Velocity of the body's material point at world ``point``: v + ω × (point − com)."""
    com = np.asarray((body.entity.pose * body.cmass_local_pose).p, float)
    w = np.asarray(body.angular_velocity, float)
    r = point - com
    return np.asarray(body.linear_velocity, float) + np.array(
        [w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]])


class CuttingModel:
    """Applies the resistance of every food to every blade (module docstring)."""

    def __init__(self, pairs: Sequence[CutPair], dt: float):
        self.pairs = list(pairs)
        self.dt = float(dt)
        self.state = CutState()

    @classmethod
    def for_objects(cls, objects: Sequence, dt: float) -> "CuttingModel | None":
        """The model for a world's :class:`~mrg_pipeline.sim.objects.BuiltObject` list and
        physics timestep ``dt`` (s), or ``None`` when it holds no blade or no food."""
        blades = [o for o in objects if len(blade_vertices(o.model))]
        foods = [o for o in objects if is_food(o.model)]
        if not blades or not foods:
            return None
        pairs = []
        for b in blades:
            samples = blade_samples(b.model)
            for f in foods:
                hulls = hull_points(f.body)
                if not hulls:
                    continue
                hs = hull_halfspaces(hulls)
                pts = np.concatenate(hulls)
                pairs.append(CutPair(b.body, f.body, samples, edge_samples(samples), hs, (pts.min(axis=0), pts.max(axis=0)),
                                     cut_resistance(f.model), f"{b.name}->{f.name}"))
        return cls(pairs, dt)

    def force(self, pair: CutPair) -> tuple[np.ndarray, np.ndarray] | None:
        """(force on the blade, point) in the world for ``pair`` now, or ``None`` (zero)."""
        tb = _pose_matrix(pair.blade_body.entity.pose)
        tf = _pose_matrix(pair.food_body.entity.pose)
        world = pair.samples @ tb[:3, :3].T + tb[:3, 3]
        inv = np.linalg.inv(tf)
        local = world @ inv[:3, :3].T + inv[:3, 3]
        lo, hi = pair.box
        near = np.all((local >= lo) & (local <= hi), axis=1)
        if not near.any():
            return None
        idx = np.flatnonzero(near)
        ins = idx[inside(pair.halfspaces, local[idx])]
        if len(ins) == 0:
            return None
        self.state.engaged_steps += 1
        self.state.max_depth_m = max(self.state.max_depth_m, float(hi[2] - local[ins, 2].min()))
        e = tb[:3, :3] @ EDGE_LOCAL
        on_edge = ins[pair.edge[ins]]
        if len(on_edge):
            p = world[on_edge].mean(axis=0)  # the edge, where the cut's resistance acts
        else:  # the blade entered spine or face first
            lead = world[ins] @ e
            p = world[ins][lead >= lead.max() - EDGE_BAND_M].mean(axis=0)
        u = _point_velocity(pair.blade_body, p)
        v = u - _point_velocity(pair.food_body, p)
        ve = float(v @ e)
        if ve <= 0.0:
            return None
        f = -pair.resistance_n * min(1.0, ve / V_REF) * u / max(float(np.linalg.norm(u)), 1e-9)
        # while it cuts, the blade's faces hold the food across the blade's plane (normal n)
        n = tb[:3, :3] @ FACE_NORMAL_LOCAL
        face = FACE_HOLD * float(pair.food_body.mass) / self.dt * float(v @ n)
        limit = FACE_LIMIT * pair.resistance_n
        return f - float(np.clip(face, -limit, limit)) * n, p

    def apply(self) -> None:
        """Add this step's forces to the bodies (call before every physics step)."""
        for pair in self.pairs:
            out = self.force(pair)
            mag = 0.0
            if out is not None:
                f, p = out
                for body, g in ((pair.blade_body, f), (pair.food_body, -f)):
                    if not body.kinematic:  # a kinematic body (a test's driven knife) takes none
                        body.add_force_at_point(g.astype(np.float32), p.astype(np.float32))
                mag = float(np.linalg.norm(f))
            self.state.last_force_n[pair.name] = mag
            self.state.max_force_n = max(self.state.max_force_n, mag)
