"""Granular contents: beads that containers hold (poured, scooped, dumped) and crumbs on
surfaces (wiped off).

* Beads are 6 mm spheres (radius 3 mm, 0.25 g, friction 0.8), as in DESIGN §4.
* Crumbs are 4 × 4 × 3 mm boxes (0.05 g, friction 0.6), flat so they do not roll.

A rigid sphere has no rolling resistance in PhysX, so a bead on a curved bowl bottom would rock
for many seconds; angular damping (:attr:`Particle.angular_damping`, 1/s) stands in for the
rolling friction of real granular material.

Beads that do not roll were tried (2026-12-14) and not kept: a viscous damping never lets a
sphere rest on a tilted surface (it rolls off a near-level fork or turner, and back down a
dish's rim), so convex polyhedral beads of the same 3 mm circumradius and 0.25 g were built
from computed vertices: an icosahedron (tips over an edge only beyond 20.9°; on a 15° plane it
stayed put for 1 s where a sphere rolled 0.4 m at 5°) and an 80-face geodesic polyhedron; and
spheres with angular damping 40–1000 /s. On the 12 scoop scenes of paper.yaml + kitchen-demo +
relation-scoop (4/14 with these spheres) the icosahedron gave 0/14, the others 0–2 of 4 probe
scenes, and all made kitchen-demo and relation-scoop "physics unstable": per-step contact
impulses show a bead that cannot roll, caught 0.7 mm from both the spoon and the bowl's wall
as the head rides up it, jammed (a wedge with friction 0.8 jams below 2·atan 0.8 = 77°), and
one step threw it at 18 m/s and the spoon and bowl at 12–14 m/s. A rolling sphere rolls out of
that wedge, so the beads stay spheres while the scoop motion presses them against the wall.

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


BEAD = Particle("bead", 0.003, 0.003, 0.00025, 0.8, (0.95, 0.78, 0.20, 1.0), 8.0, 0.5)
CRUMB = Particle("crumb", 0.002, 0.0015, 0.00005, 0.6, (0.55, 0.35, 0.15, 1.0), 2.0, 0.5)


#: Fastest speed (m/s) at which PhysX may push a particle out of a body it overlaps (PhysX's
#: default is unbounded). A bead caught between a tool pressed toward a floor and the floor
#: overlaps both for a step; resolved at once, the overlap shot it out at tens of m/s and the
#: reaction kicked the container off the table (kitchen-demo's spoon dipping into its bowl:
#: "physics unstable", 5.7 m/s). Bounded, it is squeezed out over a few steps, as a real bead
#: rolls away from under a spoon. 0.3 m/s is a bead's diameter in 20 ms.
MAX_DEPENETRATION_VELOCITY = 0.3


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


def _grid(model, particle: Particle):
    """The beads' grid positions inside ``model.interior``, layer by layer (module docstring),
    as (layer index, (x, y, z))."""
    it = model.interior
    pitch = 2 * particle.half_size + 0.0008
    n = int(math.ceil((it.opening_radius + particle.half_size) / pitch))
    cx, cy = it.center
    offsets = np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1]], dtype=float) * (particle.half_size + 0.001)
    z, layer = it.z_bottom + particle.half_height + 0.001, 0
    while z < it.z_top:
        for i in range(-n, n + 1):
            for j in range(-n, n + 1):
                x, y = cx + i * pitch, cy + j * pitch
                probe = np.column_stack([x + offsets[:, 0], y + offsets[:, 1], np.full(len(offsets), z)])
                if np.all(it.contains(probe)):
                    yield layer, (x, y, z)
        z += 2 * particle.half_height + 0.0008
        layer += 1


def layers_count(model, layers: int, particle: Particle = BEAD) -> int:
    """How many particles fill the first ``layers`` layers of :func:`particle_layout`'s grid in
    ``model``'s interior (a bed that deep; the scoop targets of ``episodes/suites/paper.yaml``
    hold 3 layers, which the scoop's dip needs to submerge a tipped head)."""
    return sum(1 for layer, _ in _grid(model, particle) if layer < layers)


def particle_layout(model, count: int, particle: Particle = BEAD) -> np.ndarray:
    """``count`` particle centres in the object frame, inside ``model.interior``."""
    if particle.kind == "crumb":
        spread = crumb_layout(model, count, particle)
        if spread is not None:
            return spread
    out: list[tuple[float, float, float]] = []
    if count > 0:
        for _, p in _grid(model, particle):
            out.append(p)
            if len(out) == count:
                return np.array(out)
    raise SpecError("contents", f"{model.category}.{particle.kind}s",
                    f"only {len(out)} {particle.kind}s fit in this {model.category}, {count} asked")


def add_particles(scene: sapien.Scene, model, pose: Pose, count: int, prefix: str,
                  particle: Particle = BEAD) -> list[sapien.Entity]:
    """Add ``count`` dynamic particles inside the container ``model`` placed at ``pose``."""
    world = pose.matrix()
    mat = scene.create_physical_material(particle.friction, particle.friction, 0.0)
    vis = sapien.render.RenderMaterial(base_color=list(particle.color), roughness=0.5)
    h, hz, m = particle.half_size, particle.half_height, particle.mass
    out = []
    for k, p in enumerate(particle_layout(model, count, particle)):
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
        entity = b.build(name=f"{prefix}_{k}")
        body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        body.set_angular_damping(particle.angular_damping)
        body.set_linear_damping(particle.linear_damping)
        body.set_max_depenetration_velocity(MAX_DEPENETRATION_VELOCITY)
        entity.set_pose(sapien.Pose((world @ np.append(p, 1.0))[:3]))
        out.append(entity)
    return out
