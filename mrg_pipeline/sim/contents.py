"""Granular contents: the beads that containers hold (poured, scooped, dumped later).

Beads are 6 mm spheres (radius 3 mm, 0.25 g, friction 0.5), as in DESIGN §4. They are laid in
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


def bead_layout(model, count: int) -> np.ndarray:
    """``count`` bead centres in the object frame, inside ``model.interior``."""
    it = model.interior
    pitch = 2 * BEAD_RADIUS + 0.0008
    reach = it.radius - BEAD_RADIUS - 0.001
    n = int(math.floor(reach / pitch))
    grid = [(i * pitch, j * pitch) for i in range(-n, n + 1) for j in range(-n, n + 1) if math.hypot(i * pitch, j * pitch) <= reach]
    if not grid:
        grid = [(0.0, 0.0)]
    out = []
    z = it.z_bottom + BEAD_RADIUS + 0.001
    while len(out) < count:
        for x, y in grid:
            out.append((x, y, z))
            if len(out) == count:
                break
        z += pitch
    return np.array(out)


def add_beads(scene: sapien.Scene, model, pose: Pose, count: int, prefix: str) -> list[sapien.Entity]:
    """Add ``count`` dynamic beads inside the container ``model`` placed at ``pose``."""
    world = pose.matrix()
    mat = scene.create_physical_material(0.5, 0.5, 0.0)
    vis = sapien.render.RenderMaterial(base_color=list(BEAD_COLOR), roughness=0.4)
    beads = []
    for k, p in enumerate(bead_layout(model, count)):
        b = scene.create_actor_builder()
        b.add_sphere_collision(radius=BEAD_RADIUS, material=mat)
        b.add_sphere_visual(radius=BEAD_RADIUS, material=vis)
        b.set_mass_and_inertia(BEAD_MASS, sapien.Pose(), [0.4 * BEAD_MASS * BEAD_RADIUS**2] * 3)
        entity = b.build(name=f"{prefix}_{k}")
        entity.set_pose(sapien.Pose((world @ np.append(p, 1.0))[:3]))
        beads.append(entity)
    return beads
