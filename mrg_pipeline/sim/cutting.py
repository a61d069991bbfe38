"""Cutting model: a blade passes into a food against a resisting force (DESIGN §7, *cut*).

Rigid-body PhysX cannot fracture a body, so a knife pressed on an apple would stop on its top.
Cutting is therefore modelled explicitly, in three parts:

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
   ``v_e = v · ê``, and is fed (moved by the knife itself) at ``u_e = u · ê``,
   ``u = v_k + ω_k × (p − c_k)``. When ``I`` is not empty, ``v_e > 0`` and ``u_e > 0`` the force

       ``F = −R · min(1, min(v_e, u_e) / V_REF) · u / |u|``

   (opposing the blade's own motion, as a cutting force opposes a tool's feed; its direction
   is the blade's velocity rather than ``v`` so that a light food, which the force itself
   moves, cannot feed back into it: an explicit force along ``v`` shook a 40 g carrot, since
   ``R / V_REF · dt / m`` ≫ 1 for it; its size is bounded by the feed ``u_e`` too, so that a food
   moving onto an edge the knife does not feed draws no resistance: with ``v_e`` alone,
   paper-seen-07's 20 g carrot, settling back onto the still blade after the cut, drew the
   full 5 N along the blade's incidental 1 mm/s drift and was thrown 0.35 m up) acts on the
   knife at ``p`` and ``−F`` on the food at ``p`` (Newton's third law, so the food is pushed
   — down into the table, or sideways when the blade is off its middle — and the grasp must
   hold the reaction). ``R`` is the food's cut resistance (:data:`CUT_RESISTANCE_N`, a
   property of its category); ``V_REF`` regularises the force's onset at zero speed (on the
   knife, held by the arm's stiff drives, it acts as a damping ``R / V_REF`` below ``V_REF``
   only). Outside the food, or when the edge stands still, moves out of the food or is not
   fed, this force is zero.

3. **Faces** (same call): while the edge cuts (``v_e > 0``) the cut's walls hold the food
   against the blade's faces: across the blade's plane (normal ``n̂ = R_k``
   :data:`FACE_NORMAL_LOCAL`) and against turning about ``n̂`` (the slit turning within the
   blade's plane, which the embedded edge and spine would have to cut sideways). Without a
   hold a light round food rolled about the embedded blade under the edge's push; held
   while the blade came back out too, a tomato was flung off the table; held across the plane
   alone, paper-intra-15's 62 g tomato was spun about ``n̂`` by the edge's off-centre push
   (20 rad/s; 8 rad/s under the former explicit hold, which let it turn back) and carried
   0.27 m off, hence the hold about ``n̂``. The hold is a constraint that
   PhysX's solver resolves, not an explicit force: a :class:`sapien.physx.PhysxDriveComponent`
   (a PxD6Joint with all six axes free) from the knife to the food, its frame at ``p`` on both
   bodies (re-anchored before every step) with x along ``n̂``, stiffness 0, damping
   :data:`FACE_DAMPING` along x and :data:`FACE_TWIST_DAMPING` about x, and limits
   ``|f| ≤ FACE_LIMIT · R`` and ``|τ| ≤ FACE_LIMIT · R · a`` (``a`` half the length of the
   blade inside the food, the lever of that force at the slit's ends). Its gains are zero
   while the edge does not advance. With ``J`` the constraint's row (the relative velocity
   ``v · n̂`` at ``p``, or the relative angular velocity about ``n̂``), ``m = (J M⁻¹ Jᵀ)⁻¹``
   the effective mass (inertia) of the two bodies along it, as the solver sees them with
   all other constraints (the pads' contacts on the knife, the table's on the food), and
   ``c`` the damping, the solver finds the impulse ``λ = −c·dt·(J v⁺)`` from the velocity at
   the *end* of the step, ``J v⁺ = J v⁻ + λ / m``, so

       ``J v⁺ = J v⁻ · m / (m + c·dt)``,   ``|λ| ≤ FACE_LIMIT · R · dt``  (resp. ``· a``),

   a factor in (0, 1) for every mass and every ``c``: the relative velocity across the blade
   decays and never changes sign. The explicit hold that this replaces,
   ``−clip(k · (v · n̂), ±FACE_LIMIT · R) n̂`` with ``k = 0.5 · m_food / dt``, scaled the same
   velocity by ``1 − k·dt / m``: 0.5 for the food alone, but −3.2 for a knife slipping in the
   pads (26 g free at the edge against the 218 g apple of paper-intra-11), so the force
   flipped sign every 2 ms step at its limits and ratcheted the knife 11° round in the
   fingers (the edge stopped at 0.254 of the apple's height; 0.118 with the drive). With
   ``c·dt`` (20 kg; 0.02 kg·m²) ≫ ``m`` (≤ 0.26 kg; ≤ 1.1e-3 kg·m²) the hold takes the
   relative velocity out within a step until it needs more than the bound. It is not a weld:
   one linear axis and one angular axis, damping only (no relative position or angle is
   restored: the food may end anywhere across the blade), each force- or torque-bounded, on
   only while the edge advances; the food slides freely along the blade's plane (no faces'
   friction), turns freely about the in-plane axes (the faces' resistance to that is not
   modelled) and is pushed along ``−F``. A PhysX joint turns off contacts between its two
   bodies (measured: a box falls through another it is jointed to, even with the drive
   disabled; removing the drive restores the contacts), so the drive exists only while blade points are in the food and no other part of
   the tool (its handle: :func:`other_hull_points`, sampled along their hull edges) is within
   :data:`FACE_CLEARANCE_M` (PhysX's contact offset) of the food's hull, nor a vertex of the
   food's hull within that of the tool's other hulls; otherwise it is removed (then the hold
   is off and the handle collides with the food as before). The blade itself never collides
   with the food (part 1). Not modelled: the faces' friction along the plane, and slicing (a
   lengthwise draw only tilts ``u`` once ``v_e > 0``). PhysX's drive limit is an impulse per
   step in SAPIEN 3.0.3 (measured: a 26 g body under a limit ``L`` gains ``L / 26 g`` per
   step), so the limits are set as the bounds times ``dt``.

The resistance is applied with ``add_force_at_point`` (PhysX clears it after each step);
the faces' drive is a damping constraint between two dynamic bodies; nothing is welded,
teleported or made kinematic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, Sequence

import numpy as np
import sapien
from scipy.spatial import ConvexHull

from mrg_pipeline.scene.library.foods import CUT_RESISTANCE_N, DEFAULT_CUT_RESISTANCE_N
from mrg_pipeline.scene.library.mesh import edge_points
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
#: Damping of the faces' hold (N·s/m; module docstring, part 3): ``FACE_DAMPING · dt`` = 20 kg
#: ≫ the masses involved (the paper scenes' foods 21–218 g, knives 61–255 g), so the solver
#: takes the relative velocity across the blade out within a step, up to the bound below.
FACE_DAMPING = 1.0e4
#: Damping of the faces' hold against turning about the blade's normal (N·m·s/rad):
#: ``FACE_TWIST_DAMPING · dt`` = 0.02 kg·m² ≫ the moments of inertia involved (the paper
#: scenes' foods ≤ 1.7e-4 kg·m², a cleaver's ≤ 1.1e-3 kg·m²).
FACE_TWIST_DAMPING = 10.0
#: The faces' hold is at most this share of the food's cut resistance.
FACE_LIMIT = 0.5
#: A part of the blade's tool other than the blade within this of the food (m) stops the faces'
#: hold (the drive that models it turns off PhysX's contacts between the two bodies).
FACE_CLEARANCE_M = 0.003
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
    pts = [blade_vertices(model)] + [edge_points(p.vertices, p.triangles, spacing)
                                     for p in model.parts if p.affordance == BLADE_AFFORDANCE]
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


def other_hull_points(body: sapien.physx.PhysxRigidDynamicComponent) -> list[np.ndarray]:
    """Per collision shape of a blade's tool that is not its blade (its collision group lacks
    :data:`BLADE_BIT`: the handle, a bolster), its points in the body's frame: a convex mesh's
    cooked vertices, a box's corners."""
    out = []
    for shape in body.collision_shapes:
        if int(shape.get_collision_groups()[0]) & BLADE_BIT:
            continue
        local = np.asarray(shape.local_pose.to_transformation_matrix(), float)
        if isinstance(shape, sapien.physx.PhysxCollisionShapeConvexMesh):
            pts = np.asarray(shape.vertices, float) * np.asarray(shape.scale, float)
        elif isinstance(shape, sapien.physx.PhysxCollisionShapeBox):
            h = np.asarray(shape.half_size, float)
            pts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * h
        else:
            continue
        out.append(pts @ local[:3, :3].T + local[:3, 3])
    return [p for p in out if len(p) >= 4]


def hull_edge_samples(points: np.ndarray, spacing: float = SAMPLE_SPACING_M) -> np.ndarray:
    """The convex hull's vertices and points at most ``spacing`` apart along its edges."""
    hull = ConvexHull(points)
    return np.concatenate([points[hull.vertices], edge_points(points, hull.simplices, spacing)])


def _x_to(axis: np.ndarray) -> sapien.Pose:
    """A rotation taking the x axis to the unit vector ``axis`` (about their common normal)."""
    x = np.array([1.0, 0.0, 0.0])
    a = np.asarray(axis, float) / float(np.linalg.norm(axis))
    c = float(x @ a)
    w = np.cross(x, a)
    if float(np.linalg.norm(w)) < 1e-9:  # axis = ±x
        return sapien.Pose() if c > 0 else sapien.Pose(q=[0.0, 0.0, 0.0, 1.0])
    q = np.concatenate([[1.0 + c], w])
    return sapien.Pose(q=(q / np.linalg.norm(q)).astype(np.float32))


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
    #: The tool's other shapes (handle, bolster): samples (tool frame) and half-spaces, and the
    #: food hull's vertices (food frame), to keep the faces' drive off while they touch.
    other_samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    other_halfspaces: list[np.ndarray] = field(default_factory=list)
    food_vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    #: The faces' hold (a PhysX drive, knife → food) while the blade is in the food, else None.
    drive: sapien.physx.PhysxDriveComponent | None = None


@dataclass
class CutState:
    """What the model did: the largest resistance applied (N), the number of steps with the
    blade in a food, and the largest depth of the blade's lowest point below the food's top (m)."""

    max_force_n: float = 0.0
    engaged_steps: int = 0
    max_depth_m: float = 0.0
    last_force_n: dict[str, float] = field(default_factory=dict)
    #: Steps with the faces' hold on (the edge cutting), and steps with the blade in the food
    #: but the hold off because another part of the tool was within FACE_CLEARANCE_M of it.
    face_steps: int = 0
    face_blocked_steps: int = 0


class _Contact(NamedTuple):
    """A blade in a food now (module docstring, part 2), in the world."""

    p: np.ndarray  # the edge point where the resistance acts
    u: np.ndarray  # the blade's velocity there
    edge_speed: float  # v_e = v · ê, the edge's speed into the food (v: relative to the food)
    feed: float  # u_e = u · ê, the speed at which the knife itself moves its edge forward
    half_length: float  # a, half the length of the blade inside the food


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
    """Applies the resistance of every food to every blade, and holds the food across the
    blade's plane while it cuts (module docstring)."""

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
            others = other_hull_points(b.body)
            other_samples = np.concatenate([hull_edge_samples(o) for o in others]) if others else np.zeros((0, 3))
            for f in foods:
                hulls = hull_points(f.body)
                if not hulls:
                    continue
                hs = hull_halfspaces(hulls)
                pts = np.concatenate(hulls)
                pairs.append(CutPair(b.body, f.body, samples, edge_samples(samples), hs, (pts.min(axis=0), pts.max(axis=0)),
                                     cut_resistance(f.model), f"{b.name}->{f.name}",
                                     other_samples, hull_halfspaces(others), pts))
        return cls(pairs, dt)

    def _contact(self, pair: CutPair) -> _Contact | None:
        """``None`` when no blade point is in the food, else the contact (module docstring)."""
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
        xs = pair.samples[ins, 0]  # along the blade's length (object x)
        return _Contact(p, u, float(v @ e), float(u @ e), 0.5 * float(xs.max() - xs.min()))

    def force(self, pair: CutPair) -> tuple[np.ndarray, np.ndarray] | None:
        """(the cut resistance on the blade, point) in the world for ``pair`` now, or ``None``
        (zero). The faces' hold is not part of it: the solver applies it (:meth:`apply`)."""
        c = self._contact(pair)
        return None if c is None else self._resistance(pair, c)

    @staticmethod
    def _resistance(pair: CutPair, c: _Contact) -> tuple[np.ndarray, np.ndarray] | None:
        rate = min(c.edge_speed, c.feed)
        if rate <= 0.0:
            return None
        return -pair.resistance_n * min(1.0, rate / V_REF) * c.u / max(float(np.linalg.norm(c.u)), 1e-9), c.p

    def _other_parts_touch(self, pair: CutPair) -> bool:
        """Whether a part of the tool other than its blade is within :data:`FACE_CLEARANCE_M`
        of the food (a sample of it inside the food's hull grown by that, or a vertex of the
        food's hull inside its hull grown by that)."""
        if not len(pair.other_samples):
            return False
        tb = _pose_matrix(pair.blade_body.entity.pose)
        tf = _pose_matrix(pair.food_body.entity.pose)
        rel = np.linalg.inv(tf) @ tb  # tool frame -> food frame
        local = pair.other_samples @ rel[:3, :3].T + rel[:3, 3]
        lo, hi = pair.box
        local = local[np.all((local >= lo - FACE_CLEARANCE_M) & (local <= hi + FACE_CLEARANCE_M), axis=1)]
        if len(local) and inside(pair.halfspaces, local, -FACE_CLEARANCE_M).any():
            return True
        inv = np.linalg.inv(rel)
        food = pair.food_vertices @ inv[:3, :3].T + inv[:3, 3]
        lo, hi = pair.other_samples.min(axis=0), pair.other_samples.max(axis=0)
        food = food[np.all((food >= lo - FACE_CLEARANCE_M) & (food <= hi + FACE_CLEARANCE_M), axis=1)]
        return bool(len(food)) and bool(inside(pair.other_halfspaces, food, -FACE_CLEARANCE_M).any())

    def _hold(self, pair: CutPair, c: _Contact | None) -> None:
        """Keep ``pair``'s faces' drive in step with the contact ``c`` (module docstring,
        part 3): it exists while the blade is in the food and no other part of the tool is
        within :data:`FACE_CLEARANCE_M` of it, its frame at the edge point with x along the
        blade's normal; it is on only while the edge advances: damping :data:`FACE_DAMPING`
        along x, impulse at most ``FACE_LIMIT · R · dt``, and :data:`FACE_TWIST_DAMPING` about
        x, angular impulse at most ``FACE_LIMIT · R · a · dt``."""
        blocked = c is not None and self._other_parts_touch(pair)
        if c is None or blocked:
            self.state.face_blocked_steps += int(blocked)
            if pair.drive is not None:
                pair.food_body.entity.remove_component(pair.drive)
                pair.drive = None
            return
        p, ve, half = c.p, c.edge_speed, c.half_length
        kp = pair.blade_body.entity.pose
        anchor = sapien.Pose(p.astype(np.float32), (kp * _x_to(FACE_NORMAL_LOCAL)).q)
        if pair.drive is None:
            pair.drive = pair.food_body.entity.scene.create_drive(
                pair.blade_body, kp.inv() * anchor, pair.food_body, pair.food_body.entity.pose.inv() * anchor)
        else:
            pair.drive.set_pose_in_parent(kp.inv() * anchor)
            pair.drive.set_pose_in_child(pair.food_body.entity.pose.inv() * anchor)
        on = ve > 0.0
        self.state.face_steps += int(on)
        # PhysX's drive limit is an impulse per step here (measured in SAPIEN 3.0.3: a body
        # of mass m under a limit L gains L / m per step), hence the · dt
        limit = FACE_LIMIT * pair.resistance_n * self.dt
        pair.drive.set_drive_property_x(0.0, FACE_DAMPING if on else 0.0, limit if on else 0.0)
        pair.drive.set_drive_property_twist(0.0, FACE_TWIST_DAMPING if on else 0.0, limit * half if on else 0.0)

    def apply(self) -> None:
        """Add this step's forces to the bodies and set the faces' drives (call before every
        physics step)."""
        for pair in self.pairs:
            c = self._contact(pair)
            self._hold(pair, c)
            out = None if c is None else self._resistance(pair, c)
            mag = 0.0
            if out is not None:
                f, p = out
                for body, g in ((pair.blade_body, f), (pair.food_body, -f)):
                    if not body.kinematic:  # a kinematic body (a test's driven knife) takes none
                        body.add_force_at_point(g.astype(np.float32), p.astype(np.float32))
                mag = float(np.linalg.norm(f))
            self.state.last_force_n[pair.name] = mag
            self.state.max_force_n = max(self.state.max_force_n, mag)
