"""The SAPIEN world of an episode: kitchen room, table, Gen3 Lite, objects, beads and camera.

The world is built once from a :class:`~mrg_pipeline.types.Scene` (SAPIEN-builder style: the
scene collects the description, :class:`World` builds it) and then only stepped. Physics
settings follow DESIGN §4: timestep 1/500 s, ≥ 20 solver position iterations, friction 1.0 on
the table; the arm's initial joint positions are set before the first step so that nothing
starts interpenetrating.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import sapien

from mrg_pipeline.errors import SimulationError
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.camera import RGBDCamera
from mrg_pipeline.sim.contents import BEAD, CRUMB, add_particles
from mrg_pipeline.sim.objects import BuiltObject, build_object
from mrg_pipeline.sim.robot import Robot, load_robot
from mrg_pipeline.types import Pose, Scene


@dataclass(frozen=True)
class PhysicsConfig:
    """Solver settings of the world (serialisable; recorded with the episode)."""

    timestep: float = 1.0 / 500.0
    position_iterations: int = 25
    velocity_iterations: int = 2
    table_friction: float = 1.0
    enhanced_determinism: bool = True
    #: PhysX starts generating contacts within this distance of a shape (SAPIEN's default is
    #: 1 cm). With 1 cm, a held spoon near a bowl's rim got a spurious contact impulse that
    #: spun it at 600 rad/s in one step; 3 mm keeps contacts physical at our speeds.
    contact_offset: float = 0.003
    #: Fastest speed (m/s) at which the solver may push an object out of another body it
    #: overlaps (PhysX's default is unbounded; beads have their own bound,
    #: ``sim.contents.MAX_DEPENETRATION_VELOCITY``). Rigid objects never overlap by more than
    #: the solver's slop, so any overlap is a contact-generation artefact: in kitchen-demo's
    #: arnet episode a spoon-head piece and a bowl-rim piece 2–5 mm apart got, in one step and
    #: with neither moving, a new contact pair 9.6 mm deep with its normal flipped (the
    #: neighbouring pieces' pairs kept their +2–6 mm); resolved at once it threw the bowl and
    #: spoon at 11 m/s ("physics unstable"). Bounded, the spurious pair is gone in a few steps
    #: and that episode succeeds (0.3 and 1 m/s both did). Real motions here are ≤ 0.5 m/s.
    max_depenetration_velocity: float = 1.0


@dataclass(frozen=True)
class SettleReport:
    """How the objects came to rest: sim time used and the largest motion in the last window."""

    sim_s: float
    max_motion_m: float  # largest displacement of any object over the last ``window_s``
    window_s: float
    settled: bool


def pose_from_sapien(pose: sapien.Pose) -> Pose:
    return Pose(tuple(float(v) for v in pose.p), tuple(float(v) for v in pose.q))  # type: ignore[arg-type]


class World:
    """A built SAPIEN scene for one episode."""

    def __init__(self, scene: Scene, camera_pose: Pose, physics: PhysicsConfig = PhysicsConfig()):
        self.scene = scene
        self.physics = physics
        sapien.physx.set_scene_config(enable_enhanced_determinism=physics.enhanced_determinism)
        sapien.physx.set_shape_config(contact_offset=physics.contact_offset, rest_offset=0.0)
        sapien.physx.set_body_config(
            solver_position_iterations=physics.position_iterations,
            solver_velocity_iterations=physics.velocity_iterations,
        )
        try:
            self.sim = sapien.Scene()
        except RuntimeError as err:  # typically: no Vulkan device (lavapipe not installed)
            raise SimulationError(f"SAPIEN could not start its renderer ({err}); run scripts/install.sh") from None
        self.sim.set_timestep(physics.timestep)
        self._build_room()
        self.robot: Robot = load_robot(self.sim, layout.ROBOT_BASE)
        self.robot.set_qpos(self.robot.HOME_Q, self.robot.OPEN)
        self.objects: list[BuiltObject] = [
            build_object(self.sim, o.model, o.pose, o.name, max_depenetration_velocity=physics.max_depenetration_velocity)
            for o in scene.objects
        ]
        self.beads: list[sapien.Entity] = []
        self.crumbs: list[sapien.Entity] = []
        bead_owner: list[int] = []
        crumb_owner: list[int] = []
        for o in scene.objects:
            if o.beads:
                self.beads.extend(add_particles(self.sim, o.model, o.pose, o.beads, f"{o.name}/bead", BEAD))
                bead_owner += [o.index] * o.beads
            if o.crumbs:
                self.crumbs.extend(add_particles(self.sim, o.model, o.pose, o.crumbs, f"{o.name}/crumb", CRUMB))
                crumb_owner += [o.index] * o.crumbs
        self.bead_owner = np.array(bead_owner, dtype=int)
        self.crumb_owner = np.array(crumb_owner, dtype=int)
        self.camera = RGBDCamera(self.sim, layout.D435I_COLOR, camera_pose)
        self.time_ns = 0
        self._dt_ns = int(round(physics.timestep * 1e9))

    # ------------------------------------------------------------------ building

    def _build_room(self) -> None:
        s = self.sim
        s.set_ambient_light([0.38, 0.38, 0.38])
        s.add_directional_light([-0.4, 0.3, -1.0], [1.6, 1.55, 1.45], shadow=True, position=[0.3, 0, 1.5],
                                shadow_scale=2.0, shadow_map_size=2048)
        s.add_point_light([0.4, -0.8, 1.6], [1.2, 1.2, 1.1])
        wood = sapien.render.RenderMaterial(base_color=[0.62, 0.45, 0.30, 1.0], roughness=0.7)
        floor = sapien.render.RenderMaterial(base_color=[0.55, 0.55, 0.52, 1.0], roughness=0.9)
        wall = sapien.render.RenderMaterial(base_color=[0.86, 0.86, 0.80, 1.0], roughness=0.8)
        mat = s.create_physical_material(self.physics.table_friction, self.physics.table_friction, 0.0)
        t = layout.TABLE
        half = [(t.x1 - t.x0) / 2, (t.y1 - t.y0) / 2, layout.TABLE_THICKNESS / 2]
        centre = [(t.x0 + t.x1) / 2, (t.y0 + t.y1) / 2, -layout.TABLE_THICKNESS / 2]
        b = s.create_actor_builder()
        b.add_box_collision(sapien.Pose(centre), half, material=mat)
        b.add_box_visual(sapien.Pose(centre), half, material=wood, name="table_top")
        leg = [0.03, 0.03, (layout.TABLE_HEIGHT - layout.TABLE_THICKNESS) / 2]
        zc = -layout.TABLE_THICKNESS - leg[2]
        for x in (t.x0 + 0.06, t.x1 - 0.06):
            for y in (t.y0 + 0.06, t.y1 - 0.06):
                b.add_box_visual(sapien.Pose([x, y, zc]), leg, material=wood, name="table_leg")
        b.add_box_visual(sapien.Pose([0.35, 0.0, -layout.TABLE_HEIGHT - 0.01]), [3.0, 3.0, 0.01], material=floor, name="floor")
        b.add_box_visual(sapien.Pose([-1.2, 0.0, 0.5]), [0.01, 3.0, 1.3], material=wall, name="wall")
        b.add_box_visual(sapien.Pose([0.35, 1.6, 0.5]), [3.0, 0.01, 1.3], material=wall, name="wall")
        b.add_box_visual(sapien.Pose([0.35, -1.6, 0.5]), [3.0, 0.01, 1.3], material=wall, name="wall")
        self.table = b.build_static(name="table")

    def table_render_shapes(self, name: str) -> list:
        """The table's render shapes called ``name`` (e.g. "table_top"), for tests and GT."""
        body = self.table.find_component_by_type(sapien.render.RenderBodyComponent)
        return [s for s in body.render_shapes if s.name == name]

    # ------------------------------------------------------------------ stepping

    @property
    def time_s(self) -> float:
        return self.time_ns * 1e-9

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` timesteps (with the arm's gravity compensation)."""
        for _ in range(n):
            self.robot.compensate_gravity()
            self.sim.step()
            self.time_ns += self._dt_ns

    def object_positions(self) -> np.ndarray:
        return np.array([o.entity.get_pose().p for o in self.objects], dtype=float)

    def object_poses(self) -> dict[str, Pose]:
        return {o.name: pose_from_sapien(o.entity.get_pose()) for o in self.objects}

    def bead_positions(self) -> np.ndarray:
        return np.array([b.get_pose().p for b in self.beads], dtype=float).reshape(-1, 3)

    def crumb_positions(self) -> np.ndarray:
        return np.array([c.get_pose().p for c in self.crumbs], dtype=float).reshape(-1, 3)

    def particle_positions(self) -> np.ndarray:
        return np.concatenate([self.bead_positions(), self.crumb_positions()])

    def run(self, n: int, on_tick: Callable[[], None] | None = None, tick_every: int = 10) -> None:
        """Step ``n`` times, calling ``on_tick`` after every ``tick_every`` steps (recording)."""
        for k in range(1, n + 1):
            self.step()
            if on_tick is not None and k % tick_every == 0:
                on_tick()

    def settle(
        self,
        min_s: float = 1.0,
        max_s: float = 4.0,
        window_s: float = 0.5,
        tol_m: float = 0.001,
        on_tick: Callable[[], None] | None = None,
        tick_every: int = 10,
    ) -> SettleReport:
        """Step until no object moved more than ``tol_m`` over the last ``window_s`` (≥ ``min_s``).

        The check compares positions one window apart, so a slow creep is caught as well as a
        bounce. Non-finite poses (an exploded simulation) raise :class:`SimulationError`.
        ``on_tick`` is called every ``tick_every`` steps (50 Hz at the default timestep).
        """
        steps_per_window = max(1, int(round(window_s / self.physics.timestep)))
        self.run(max(0, int(round(min_s / self.physics.timestep)) - steps_per_window), on_tick, tick_every)
        ref = np.concatenate([self.object_positions(), self.particle_positions()])
        while True:
            self.run(steps_per_window, on_tick, tick_every)
            now = np.concatenate([self.object_positions(), self.particle_positions()])
            if not np.all(np.isfinite(now)):
                raise SimulationError("the simulation became unstable while settling (non-finite poses)")
            motion = float(np.max(np.linalg.norm(now - ref, axis=1))) if len(now) else 0.0
            if motion <= tol_m or self.time_s >= max_s:
                return SettleReport(self.time_s, motion, window_s, motion <= tol_m)
            ref = now
