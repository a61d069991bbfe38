"""Granular contents: beads that containers hold (poured, scooped, dumped) and crumbs on
surfaces (wiped off).

* Beads are 6 mm spheres (radius 3 mm, 0.25 g, friction 0.8), as in DESIGN §4.
* Crumbs are 4 × 4 × 3 mm boxes (0.05 g, friction 0.6), flat so they do not roll.

A rigid sphere has no rolling resistance in PhysX, so a bead on a curved bowl bottom would rock
for many seconds; angular damping (:attr:`Particle.angular_damping`, 1/s) stands in for the
rolling friction of real granular material.

Faceted beads (tried 2026-12-14, not the default): the damping is only viscous, so a spherical
bead never rests on a tilted surface: it rolls off a near-level fork or turner and back down a
dish's rim, unlike lentils, rice or beans. :attr:`Particle.shape` can make a bead a convex
polyhedron of the same 3 mm circumradius and 0.25 g, built from computed vertices (no file; the
visual is the same polyhedron, flat-shaded; the inertia is the solid's, :func:`solid_inertia`):
``"icosahedron"`` (inradius 2.38 mm; it tips over an edge only beyond 20.9°, half the 41.8°
between neighbouring faces' normals, and slides beyond atan 0.8 = 38.7°; inertia
φ²/10 · m · a² = 0.289 m R², a sphere's is 0.4 m R²) or ``"geodesic"`` (the icosahedron split
once: 42 vertices, 80 faces, inradius ≥ 2.80 mm, 7.2–10.8° from a face's centre to its nearest
edge; 0.366 m R²). On ``tests/test_sim_contents.py``'s tilted plane, 1 s after settling, the
icosahedral bead moves 0.0 mm at 5°, 10° and 15° and 32 mm at 20°, the geodesic one 0.0 mm up
to 15°, the sphere 0.4 m at 5°. But in the scoop episodes (``benchmarks/oracle_suite.py``'s
run_scene on the 12 scoop scenes of paper.yaml + kitchen-demo + relation-scoop, against 4/14 with
spheres: inter-01 1 bead, inter-05 2, kitchen-demo 1, relation-scoop 1) the icosahedron gave
0/14 (kitchen-demo and relation-scoop "physics unstable", inter-01 and inter-05 0 beads), the
geodesic bead 1/4 of inter-01, inter-05, kitchen-demo, relation-scoop (inter-05 1 bead; the two
others unstable), also with friction 0.4 (0/4) or a 1 mm contact offset (kitchen-demo and
relation-scoop still unstable). Spheres that hardly roll (angular damping 200/s or 1000/s)
carried more (inter-01 2 beads, inter-05 3–4) but made kitchen-demo and relation-scoop unstable
as well, even at 40/s (200/s with friction 0.3: 1/4). Cause, from per-step contact impulses in
kitchen-demo (200/s spheres; the geodesic beads' blow-up, in the climb, looked alike): a bead
that cannot roll, caught between the spoon and the bowl's wall as the head rides up it (0.7 mm from both), is
jammed (a wedge with friction 0.8 jams below 2·atan 0.8 = 77°) and one step's impulses
(0.07 N·s on a 0.25 g bead) throw it at 18 m/s and the spoon and bowl at 12–14 m/s (the check's limit is 5 m/s). A rolling
sphere rolls out of that wedge. So the beads stay spheres until the scoop motion stops
squeezing them against the wall.

Beads are laid on a square grid, layer by layer, inside the container's interior: a
candidate is kept when the particle's centre and its four horizontal extremes (grown by 1 mm)
are all inside the interior, so none starts inside a wall; they fall the last millimetre when
the world settles.

Crumbs lie scattered over the surface, as crumbs on a plate do, not heaped in a corner
(:func:`crumb_layout`): one layer, 0.5 mm over the interior's floor, on a sunflower (Vogel)
spiral spread evenly over the flat floor less :data:`CRUMB_WALL_MARGIN` from where the wall
starts to rise (the wall's convex collision pieces fill the curved foot of the wall, so a crumb
placed there starts inside them and is shot out when the world settles: a grid laid from one
side did that with 12 of a plate's 20 crumbs). Every corner of a crumb (grown 1 mm sideways) is
checked to lie inside the interior; when the floor is too small for ``count`` crumbs at least
one crumb's diagonal apart, they are laid on the beads' grid instead.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import sapien

from mrg_pipeline.errors import SpecError
from mrg_pipeline.types import Pose


@dataclass(frozen=True)
class Particle:
    """A kind of granular content: its shape, mass and surface."""

    kind: str  # "bead" (sphere) or "crumb" (box)
    half_size: float  # radius of a bead, horizontal half side of a crumb (m)
    half_height: float
    mass: float  # kg
    friction: float
    color: tuple[float, float, float, float]
    angular_damping: float
    linear_damping: float
    shape: str = "sphere"  # a bead's collision (and visual) shape: "sphere" or "icosahedron"


BEAD = Particle("bead", 0.003, 0.003, 0.00025, 0.8, (0.95, 0.78, 0.20, 1.0), 8.0, 0.5)
CRUMB = Particle("crumb", 0.002, 0.0015, 0.00005, 0.6, (0.55, 0.35, 0.15, 1.0), 2.0, 0.5)


#: Fastest speed (m/s) at which PhysX may push a particle out of a body it overlaps (PhysX's
#: default is unbounded). A bead caught between a tool pressed toward a floor and the floor
#: overlaps both for a step; resolved at once, the overlap shot it out at tens of m/s and the
#: reaction kicked the container off the table (kitchen-demo's spoon dipping into its bowl:
#: "physics unstable", 5.7 m/s). Bounded, it is squeezed out over a few steps, as a real bead
#: rolls away from under a spoon. 0.3 m/s is a bead's diameter in 20 ms.
MAX_DEPENETRATION_VELOCITY = 0.3


def icosahedron(circumradius: float) -> tuple[np.ndarray, np.ndarray]:
    """The vertices (12, 3) and outward triangles (20, 3) of a regular icosahedron centred at
    the origin with the given circumradius: the cyclic permutations of (0, ±1, ±φ), scaled."""
    phi = (1.0 + math.sqrt(5.0)) / 2.0
    v = np.array([p for s1 in (-1.0, 1.0) for s2 in (-1.0, 1.0)
                  for p in ((0.0, s1, s2 * phi), (s1, s2 * phi, 0.0), (s2 * phi, 0.0, s1))])
    v *= circumradius / math.hypot(1.0, phi)
    edge = 2.0 * circumradius / math.hypot(1.0, phi)
    faces = []
    for t in itertools.combinations(range(12), 3):
        a, b, c = v[list(t)]
        if all(abs(np.linalg.norm(x - y) - edge) < 1e-9 * edge + 1e-12 for x, y in ((a, b), (b, c), (c, a))):
            faces.append(t if np.dot(np.cross(b - a, c - a), a + b + c) > 0 else (t[0], t[2], t[1]))
    return v, np.array(faces, dtype=np.int32)


def icosahedron_inertia(mass: float, circumradius: float) -> float:
    """Principal moment (isotropic) of a solid regular icosahedron: φ²/10 · m · a², with the edge
    a = 2R/√(1 + φ²) (≈ 0.289 m R², a sphere's is 0.4 m R²)."""
    phi = (1.0 + math.sqrt(5.0)) / 2.0
    edge = 2.0 * circumradius / math.hypot(1.0, phi)
    return phi * phi / 10.0 * mass * edge * edge


def geodesic(circumradius: float, subdivisions: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """A geodesic polyhedron: the icosahedron's faces split into four ``subdivisions`` times,
    the new vertices pushed out onto the circumsphere (1: 42 vertices, 80 faces)."""
    v, f = icosahedron(1.0)
    for _ in range(subdivisions):
        verts = list(v)
        mids: dict[tuple[int, int], int] = {}

        def mid(i: int, j: int) -> int:
            key = (min(i, j), max(i, j))
            if key not in mids:
                mids[key] = len(verts)
                verts.append((verts[i] + verts[j]) / 2.0)
            return mids[key]

        nf = []
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        v = np.array(verts)
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        f = np.array(nf, dtype=np.int32)
    return v * circumradius, f


def solid_inertia(v: np.ndarray, faces: np.ndarray, mass: float) -> np.ndarray:
    """Inertia tensor (3, 3) about the origin of the uniform solid bounded by the outward
    triangles ``faces`` (a star-shaped solid about the origin): summed over the tetrahedra from
    the origin to each face."""
    cov, vol = np.zeros((3, 3)), 0.0
    for t in faces:
        p = v[t]
        d = float(np.linalg.det(p))
        vol += d / 6.0
        s = p.sum(0)
        cov += d / 120.0 * (p.T @ p + np.outer(s, s))
    return (np.trace(cov) * np.eye(3) - cov) * mass / vol


def bead_mesh(particle: "Particle") -> tuple[np.ndarray, np.ndarray]:
    """The vertices and outward faces of a faceted bead of ``particle.shape``."""
    if particle.shape == "icosahedron":
        return icosahedron(particle.half_size)
    if particle.shape == "geodesic":
        return geodesic(particle.half_size, 1)
    raise ValueError(f"no mesh for a {particle.shape} bead")


#: Crumbs are spread over the floor this far inside the radius where the wall begins (m).
CRUMB_WALL_MARGIN = 0.004
_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


def crumb_layout(model, count: int, particle: Particle = CRUMB) -> np.ndarray | None:
    """``count`` crumb centres spread over ``model.interior``'s floor (module docstring), or
    ``None`` when they do not fit there."""
    it = model.interior
    h, hz = particle.half_size, particle.half_height
    z = it.z_bottom + hz + 0.0005
    edge = CRUMB_WALL_MARGIN + math.sqrt(2.0) * h + 0.001
    if it.kind == "box":
        ax, ay = it.half_x - edge, it.half_y - edge
    else:
        ax, ay = (it.radius[0] * s - edge for s in it.axis_scale)
    if min(ax, ay) <= 0 or count <= 0:
        return None
    k = np.arange(count)
    rho = np.sqrt((k + 0.5) / count)
    th = k * _GOLDEN_ANGLE
    cx, cy = it.center
    xy = np.column_stack([cx + ax * rho * np.cos(th), cy + ay * rho * np.sin(th)])
    if count > 1:
        d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2) + np.eye(count)
        if d.min() < 2.0 * math.sqrt(2.0) * h + 0.001:
            return None
    g = h + 0.001
    corners = np.array([[sx * g, sy * g, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    pts = np.column_stack([xy, np.full(count, z)])
    if not np.all(it.contains((pts[:, None, :] + corners[None, :, :]).reshape(-1, 3))):
        return None
    return pts


def particle_layout(model, count: int, particle: Particle = BEAD) -> np.ndarray:
    """``count`` particle centres in the object frame, inside ``model.interior``."""
    if particle.kind == "crumb":
        spread = crumb_layout(model, count, particle)
        if spread is not None:
            return spread
    it = model.interior
    pitch = 2 * particle.half_size + 0.0008
    n = int(math.ceil((it.opening_radius + particle.half_size) / pitch))
    cx, cy = it.center
    offsets = np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1]], dtype=float) * (particle.half_size + 0.001)
    out: list[tuple[float, float, float]] = []
    z = it.z_bottom + particle.half_height + 0.001
    while len(out) < count and z < it.z_top:
        for i in range(-n, n + 1):
            for j in range(-n, n + 1):
                x, y = cx + i * pitch, cy + j * pitch
                probe = np.column_stack([x + offsets[:, 0], y + offsets[:, 1], np.full(len(offsets), z)])
                if np.all(it.contains(probe)):
                    out.append((x, y, z))
                    if len(out) == count:
                        return np.array(out)
        z += 2 * particle.half_height + 0.0008
    raise SpecError("contents", f"{model.category}.{particle.kind}s",
                    f"only {len(out)} {particle.kind}s fit in this {model.category}, {count} asked")


def add_particles(scene: sapien.Scene, model, pose: Pose, count: int, prefix: str,
                  particle: Particle = BEAD) -> list[sapien.Entity]:
    """Add ``count`` dynamic particles inside the container ``model`` placed at ``pose``."""
    world = pose.matrix()
    mat = scene.create_physical_material(particle.friction, particle.friction, 0.0)
    vis = sapien.render.RenderMaterial(base_color=list(particle.color), roughness=0.5)
    out = []
    for k, p in enumerate(particle_layout(model, count, particle)):
        entity = build_particle(scene, particle, f"{prefix}_{k}", mat, vis)
        entity.set_pose(sapien.Pose((world @ np.append(p, 1.0))[:3]))
        out.append(entity)
    return out


def build_particle(scene: sapien.Scene, particle: Particle, name: str, material=None,
                   render_material=None) -> sapien.Entity:
    """One dynamic particle (at the origin) in ``scene``: its shape, mass, inertia, damping."""
    mat = material or scene.create_physical_material(particle.friction, particle.friction, 0.0)
    vis = render_material or sapien.render.RenderMaterial(base_color=list(particle.color), roughness=0.5)
    h, hz, m = particle.half_size, particle.half_height, particle.mass
    if particle.kind == "bead" and particle.shape != "sphere":
        entity = _faceted_bead(scene, particle, mat, vis, name)
    else:
        b = scene.create_actor_builder()
        if particle.kind == "bead":
            b.add_sphere_collision(radius=h, material=mat)
            b.add_sphere_visual(radius=h, material=vis)
            inertia = [0.4 * m * h * h] * 3
        else:
            b.add_box_collision(half_size=[h, h, hz], material=mat)
            b.add_box_visual(half_size=[h, h, hz], material=vis)
            inertia = [m * (h * h + hz * hz) / 3, m * (h * h + hz * hz) / 3, m * 2 * h * h / 3]
        b.set_mass_and_inertia(m, sapien.Pose(), inertia)
        entity = b.build(name=name)
    body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    body.set_angular_damping(particle.angular_damping)
    body.set_linear_damping(particle.linear_damping)
    body.set_max_depenetration_velocity(MAX_DEPENETRATION_VELOCITY)
    return entity


def _faceted_bead(scene: sapien.Scene, particle: Particle, mat, vis, name: str) -> sapien.Entity:
    """One icosahedral bead (module docstring): a convex collision mesh built from the computed
    vertices (no file), a flat-shaded visual of the same polyhedron, the solid's inertia."""
    v, faces = bead_mesh(particle)
    entity = sapien.Entity()
    entity.set_name(name)
    tri = v[faces].reshape(-1, 3).astype(np.float32)  # three own vertices per face: flat shading
    nrm = np.repeat(np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]]), 3, axis=0)
    nrm = (nrm / np.linalg.norm(nrm, axis=1, keepdims=True)).astype(np.float32)
    render = sapien.render.RenderBodyComponent()
    render.attach(sapien.render.RenderShapeTriangleMesh(
        tri, np.arange(len(tri), dtype=np.uint32).reshape(-1, 3), nrm, np.zeros((len(tri), 2), dtype=np.float32), vis))
    entity.add_component(render)
    body = sapien.physx.PhysxRigidDynamicComponent()
    body.attach(sapien.physx.PhysxCollisionShapeConvexMesh(np.ascontiguousarray(v, dtype=np.float32),
                                                           np.ones(3, dtype=np.float32), mat))
    entity.add_component(body)
    scene.add_entity(entity)
    body.set_mass(float(particle.mass))
    body.set_cmass_local_pose(sapien.Pose())
    body.set_inertia(np.diag(solid_inertia(v, faces, particle.mass)).astype(np.float32))  # isotropic
    return entity
