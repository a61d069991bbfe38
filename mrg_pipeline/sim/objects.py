"""Build a library :class:`ObjectModel` as one dynamic SAPIEN entity.

Each :class:`Part` becomes its own ``RenderShapeTriangleMesh`` (crease-shaded normals), so the
camera's ``Segmentation`` picture (uint32 H×W×4: channel 0 the render shape's
``per_scene_id``, channel 1 the entity's) tells parts apart; :attr:`BuiltObject.part_ids`
maps those ids to (part name, affordance). Collisions are the model's convex compound on a
``PhysxRigidDynamicComponent``. PhysX computes the centre of mass and inertia from the shapes'
densities; mass and inertia are then scaled by m / m_physx so the body's mass is exactly
``model.physical.mass`` (inertia scales linearly with mass at fixed geometry). Blade and
food shapes get collision groups that never pair (:mod:`mrg_pipeline.sim.cutting`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import sapien

from mrg_pipeline.scene.library import mesh as meshlib
from mrg_pipeline.scene.library.model import Collision, ObjectModel
from mrg_pipeline.sim.cutting import configure_collision_groups
from mrg_pipeline.types import AFFORDANCES, Pose


@dataclass(frozen=True, eq=False)
class BuiltObject:
    """An object in a SAPIEN scene. ``part_ids``: render-shape per_scene_id → (part, affordance)."""

    entity: sapien.Entity
    name: str
    model: ObjectModel
    part_ids: Mapping[int, tuple[str, str]]

    @property
    def entity_id(self) -> int:
        """The id that appears in channel 1 of the Segmentation picture."""
        return int(self.entity.per_scene_id)

    @property
    def body(self) -> sapien.physx.PhysxRigidDynamicComponent:
        return self.entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)

    def pose(self) -> Pose:
        p = self.entity.pose
        return Pose(tuple(float(v) for v in p.p), tuple(float(v) for v in p.q))  # type: ignore[arg-type]

    def affordance_mask(self, segmentation: np.ndarray) -> np.ndarray:
        """(H, W) uint8 index into AFFORDANCES of this object's parts (0 elsewhere)."""
        seg = np.asarray(segmentation)[..., 0]
        out = np.zeros(seg.shape, dtype=np.uint8)
        for sid, (_, aff) in self.part_ids.items():
            out[seg == sid] = AFFORDANCES.index(aff)
        return out


def _sapien_pose(pose: Pose) -> sapien.Pose:
    return sapien.Pose(np.asarray(pose.p, dtype=np.float32), np.asarray(pose.q, dtype=np.float32))


def _collision_shape(c: Collision, material: sapien.physx.PhysxMaterial) -> sapien.physx.PhysxCollisionShape:
    px = sapien.physx
    if c.kind == "box":
        shape = px.PhysxCollisionShapeBox(np.asarray(c.half_size, dtype=np.float32), material)
    elif c.kind == "sphere":
        shape = px.PhysxCollisionShapeSphere(float(c.radius), material)
    elif c.kind == "capsule":
        shape = px.PhysxCollisionShapeCapsule(float(c.radius), float(c.half_length), material)
    else:
        assert c.points is not None
        shape = px.PhysxCollisionShapeConvexMesh(np.ascontiguousarray(c.points, dtype=np.float32),
                                                 np.ones(3, dtype=np.float32), material)
    if c.kind != "convex":
        shape.set_local_pose(_sapien_pose(c.pose))
    shape.set_density(float(c.density))
    return shape


def build_object(scene: sapien.Scene, model: ObjectModel, pose: Pose, name: str, *,
                 solver_position_iterations: int = 20, solver_velocity_iterations: int = 2,
                 crease_deg: float = 35.0, max_depenetration_velocity: float | None = None) -> BuiltObject:
    """Add ``model`` to ``scene`` at ``pose`` (object frame → world) as entity ``name``;
    ``max_depenetration_velocity`` (m/s) bounds how fast the solver pushes it out of an overlap
    (``sim.world.PhysicsConfig``; None: PhysX's unbounded default)."""
    entity = sapien.Entity()
    entity.set_name(name)
    render = sapien.render.RenderBodyComponent()
    shapes = []
    for part in model.parts:
        v, t, n = meshlib.crease_shading(part.mesh, crease_deg)
        mat = sapien.render.RenderMaterial(base_color=list(part.color_rgba), roughness=float(part.roughness),
                                           metallic=float(part.metallic))
        shape = sapien.render.RenderShapeTriangleMesh(v, t, n, np.zeros((len(v), 2), dtype=np.float32), mat)
        shape.set_name(f"{name}/{part.name}")
        render.attach(shape)
        shapes.append((shape, part))
    entity.add_component(render)
    phys = model.physical
    pmat = sapien.physx.PhysxMaterial(phys.static_friction, phys.dynamic_friction, phys.restitution)
    body = sapien.physx.PhysxRigidDynamicComponent()
    cshapes = [_collision_shape(c, pmat) for c in model.collisions]
    configure_collision_groups(model, cshapes)  # blades pass into foods (sim.cutting)
    for shape in cshapes:
        body.attach(shape)
    body.set_solver_position_iterations(solver_position_iterations)
    body.set_solver_velocity_iterations(solver_velocity_iterations)
    if max_depenetration_velocity is not None:
        body.set_max_depenetration_velocity(float(max_depenetration_velocity))
    entity.add_component(body)
    entity.set_pose(_sapien_pose(pose))
    scene.add_entity(entity)
    m0 = float(body.mass)
    if m0 > 0:
        inertia = np.asarray(body.inertia, dtype=np.float64) * (phys.mass / m0)
        body.set_mass(float(phys.mass))
        body.set_inertia(inertia.astype(np.float32))
    part_ids = {int(s.per_scene_id): (p.name, p.affordance) for s, p in shapes}
    return BuiltObject(entity, name, model, part_ids)
