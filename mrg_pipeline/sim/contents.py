"""Granular contents: the beads that containers hold (poured, scooped, dumped later).

Beads are 6 mm spheres (radius 3 mm, 0.25 g, friction 0.8), as in DESIGN §4. A rigid sphere
has no rolling resistance in PhysX, so a bead on a curved bowl bottom would rock for many
seconds; angular damping (:data:`BEAD_ANGULAR_DAMPING`, 1/s) stands in for the rolling
friction of real granular material. They are laid in
a square grid, layer by layer, inside the container's interior (shrunk by one bead radius plus
a 1 mm margin from its walls), then fall the last millimetre when the world settles.
"""

from __future__ import annotations

import math

import numpy as np
import sapien

from mrg_pipeline.types import Pose

BEAD_RADIUS = 0.003
BEAD_MASS = 0.00025
BEAD_COLOR = (0.95, 0.78, 0.20, 1.0)
BEAD_FRICTION = 0.8
BEAD_ANGULAR_DAMPING = 8.0
BEAD_LINEAR_DAMPING = 0.5


def bead_layout(model, count: int) -> np.ndarray:
    """``count`` bead centres in the object frame, inside ``model.interior``.

    Candidates lie on a square grid of pitch 2r + 0.8 mm, layer above layer from the bottom;
    a candidate is kept when the bead's centre and its four horizontal extremes (grown by
    1 mm) are all inside the interior, so no bead starts inside a wall.
    """
    it = model.interior
    pitch = 2 * BEAD_RADIUS + 0.0008
    reach = it.opening_radius + BEAD_RADIUS
    n = int(math.ceil(reach / pitch))
    cx, cy = it.center
    offsets = np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1]], dtype=float) * (BEAD_RADIUS + 0.001)
    out: list[tuple[float, float, float]] = []
    z = it.z_bottom + BEAD_RADIUS + 0.001
    while len(out) < count and z < it.z_top:
        for i in range(-n, n + 1):
            for j in range(-n, n + 1):
                x, y = cx + i * pitch, cy + j * pitch
                probe = np.column_stack([x + offsets[:, 0], y + offsets[:, 1], np.full(len(offsets), z)])
                if np.all(it.contains(probe)):
                    out.append((x, y, z))
                    if len(out) == count:
                        return np.array(out)
        z += pitch
    if len(out) < count:
        from mrg_pipeline.errors import SpecError

        raise SpecError("contents", f"{model.category}.beads", f"only {len(out)} beads fit in this {model.category}, {count} asked")
    return np.array(out)


def add_beads(scene: sapien.Scene, model, pose: Pose, count: int, prefix: str) -> list[sapien.Entity]:
    """Add ``count`` dynamic beads inside the container ``model`` placed at ``pose``."""
    world = pose.matrix()
    mat = scene.create_physical_material(BEAD_FRICTION, BEAD_FRICTION, 0.0)
    vis = sapien.render.RenderMaterial(base_color=list(BEAD_COLOR), roughness=0.4)
    beads = []
    for k, p in enumerate(bead_layout(model, count)):
        b = scene.create_actor_builder()
        b.add_sphere_collision(radius=BEAD_RADIUS, material=mat)
        b.add_sphere_visual(radius=BEAD_RADIUS, material=vis)
        b.set_mass_and_inertia(BEAD_MASS, sapien.Pose(), [0.4 * BEAD_MASS * BEAD_RADIUS**2] * 3)
        entity = b.build(name=f"{prefix}_{k}")
        body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        body.set_angular_damping(BEAD_ANGULAR_DAMPING)
        body.set_linear_damping(BEAD_LINEAR_DAMPING)
        entity.set_pose(sapien.Pose((world @ np.append(p, 1.0))[:3]))
        beads.append(entity)
    return beads
