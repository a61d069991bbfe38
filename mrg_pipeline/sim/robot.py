"""The simulated Gen3 Lite in a SAPIEN scene: loading, PD drives, gravity compensation, frames.

Control model (per arm joint ``i``, PhysX articulation drive, force mode)::

    τ_i = clip(K_i (q*_i − q_i) + D_i (q̇*_i − q̇_i), −τmax_i, τmax_i) + g_i(q) + c_i(q, q̇)

``K, D`` are :data:`ARM_DRIVE` gains, ``τmax`` the published joint efforts, ``q*``/``q̇*`` the
drive targets, and ``g + c`` the gravity and Coriolis/centrifugal generalized forces of the
robot's own links (``PhysxArticulation.compute_passive_force``), applied as joint forces by
:meth:`Robot.compensate_gravity`, which the sim loop calls before every ``scene.step()``
(SAPIEN keeps the last ``qf`` between steps, but ``g`` and ``c`` depend on ``q, q̇``). With
exact compensation the static error is zero; without it, it would be ``g_i / K_i`` (about
1 mm at the tool at :data:`HOME_Q`). Joint speed limits are not enforced by the simulator;
trajectories must respect :attr:`Robot.velocity_limits`.

Each finger is a prismatic joint (0 … 0.048 m along the gripper base's ±y) with a drive of
stiffness 5000 N/m and a 20 N force limit (DESIGN §4). The gripper *opening* is the distance
between the two flat pads, ``opening = q_left + q_right``; a target opening ``w`` sets both
finger targets to ``w / 2``. Close gradually (ramp the target over ~0.5 s) when grasping.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Sequence

import numpy as np
import sapien

from mrg_pipeline.errors import SimulationError
from mrg_pipeline.sim.robot_description import (
    ARM_JOINT_FACTS,
    ARM_JOINT_NAMES,
    ARM_VELOCITY_LIMIT,
    FINGER_EFFORT,
    FINGER_JOINT_NAMES,
    FINGER_TRAVEL,
    FINGER_VELOCITY,
    URDF_PATH,
)
from mrg_pipeline.types import Pose

ROOT_LINK = "base_link"
TOOL_LINK = "tool_frame"
FINGER_LINKS: tuple[str, str] = ("left_finger_link", "right_finger_link")


@dataclass(frozen=True)
class DriveGains:
    """A PD joint drive: stiffness (N·m/rad or N/m), damping (N·m·s/rad or N·s/m), force limit."""

    stiffness: float
    damping: float
    force_limit: float


#: Arm drives: stiff enough that a 0.5 kg payload at full reach (≈ 3.7 N·m at joint_2) moves
#: the joint by < 2 mrad, damped so a step settles without overshoot on the ~0.1 kg·m² shoulder;
#: the force limits are the published efforts.
ARM_DRIVE: tuple[DriveGains, ...] = tuple(
    DriveGains(stiffness=k, damping=d, force_limit=j.effort)
    for (k, d), j in zip(
        ((2000.0, 100.0), (2000.0, 100.0), (1500.0, 75.0), (500.0, 25.0), (500.0, 25.0), (300.0, 15.0)),
        ARM_JOINT_FACTS,
    )
)
#: Finger drives (DESIGN §4: stiffness 5000 with a 20 N limit held a 12 mm spoon handle).
FINGER_DRIVE = DriveGains(stiffness=5000.0, damping=100.0, force_limit=FINGER_EFFORT)

#: Radius (m) of the contact patch that PhysX gives each finger contact for torsional friction
#: (``PxShape::setTorsionalPatchRadius`` / ``setMinTorsionalPatchRadius``): the rubber pads of
#: the real gripper deform into a patch, while two rigid shapes touch at single points that
#: resist no twist about the contact normal — a cup whose tapered wall met each flat pad at one
#: point turned freely about the closing axis and fell out when tilted. 10 mm: half the pads'
#: 20 mm width, the patch a compliant pad makes on a flat-sided handle (8 mm let a mug held by
#: its loop handle turn 13° in the hand as it was carried).
PAD_PATCH_RADIUS = 0.010
#: Squeeze of each pad on a held body with the coupled gripper (N), under the drive's limit.
GRIP_FORCE = 18.0
#: Centring gain of the coupled gripper (see :meth:`Robot.set_gripper_target`).
COUPLING = 0.5

#: Friction (static, dynamic) and restitution of the finger pads, and of the other robot links.
#: The pads are rubber: 1.3 (rubber on dry ceramic, metal or plastic measures about 1–1.5).
FINGER_MATERIAL: tuple[float, float, float] = (1.3, 1.3, 0.0)
LINK_MATERIAL: tuple[float, float, float] = (0.5, 0.5, 0.0)

#: A collision "ignore" bit and id used only to keep the two fingers from colliding with each
#: other (their pads touch at opening 0). See ``PhysxCollisionShape.set_collision_groups``.
_FINGER_IGNORE_BIT = 1 << 30
_FINGER_COLLISION_ID = 0x6E3

#: Ready configuration (rad): tool frame 0.25 m in front of the base (base x), on its x axis,
#: 0.30 m above the table, pointing straight down (tool z = −world z), fingers opening along
#: the base y axis; upper arm vertical, forearm horizontal, clear of the workspace centre.
#: Solved with mink (tool pose error < 1e-6 m at these 6-digit values).
HOME_Q: tuple[float, ...] = (-0.189121, -0.002944, 1.51987, 1.570804, 1.618778, 1.381675)

#: Full opening of the gripper (m): both fingers at their travel limit.
GRIPPER_MAX_OPENING = 2.0 * FINGER_TRAVEL


def _to_pose(p: sapien.Pose) -> Pose:
    return Pose(tuple(float(v) for v in p.p), tuple(float(v) for v in p.q))  # type: ignore[arg-type]


def _to_sapien(p: Pose) -> sapien.Pose:
    return sapien.Pose(p=np.asarray(p.p, dtype=np.float64), q=np.asarray(p.q, dtype=np.float64))


class Robot:
    """A loaded Gen3 Lite articulation with its drives configured.

    Arm joint vectors are in the order :data:`ARM_JOINT_NAMES` (joint_1 … joint_6). Solver
    iterations are the scene's (``sapien.physx.set_body_config``, set by the world before
    loading; DESIGN §4 asks ≥ 20 where grasps must hold).
    """

    #: The ready configuration (:data:`HOME_Q`) and the open / closed gripper openings (m).
    HOME_Q: ClassVar[tuple[float, ...]] = HOME_Q
    OPEN: ClassVar[float] = GRIPPER_MAX_OPENING
    CLOSED: ClassVar[float] = 0.0

    def __init__(self, scene: sapien.Scene, articulation: sapien.physx.PhysxArticulation) -> None:
        self.scene = scene  # held: SAPIEN detaches the entities when the scene is collected
        self.articulation = articulation
        joints = {j.name: j for j in articulation.get_active_joints()}
        missing = [n for n in (*ARM_JOINT_NAMES, *FINGER_JOINT_NAMES) if n not in joints]
        if missing:
            raise SimulationError(f"robot articulation lacks joints {missing}")
        order = [j.name for j in articulation.get_active_joints()]
        self._arm_idx = np.array([order.index(n) for n in ARM_JOINT_NAMES])
        self._finger_idx = np.array([order.index(n) for n in FINGER_JOINT_NAMES])
        self._arm_joints = [joints[n] for n in ARM_JOINT_NAMES]
        self._finger_joints = [joints[n] for n in FINGER_JOINT_NAMES]
        self._links = {link.name: link for link in articulation.get_links()}
        self._tool = self._links[TOOL_LINK]
        self.joint_names: tuple[str, ...] = tuple(order)
        self.joint_limits: np.ndarray = np.array([[j.lower, j.upper] for j in ARM_JOINT_FACTS])
        self.velocity_limits: np.ndarray = np.full(len(ARM_JOINT_NAMES), ARM_VELOCITY_LIMIT)
        self.gripper_opening_limits: tuple[float, float] = (0.0, GRIPPER_MAX_OPENING)
        self.finger_velocity_limit: float = FINGER_VELOCITY
        for joint in (*self._arm_joints, *self._finger_joints):
            joint.set_friction(0.0)  # SAPIEN's default joint friction (0.05) would bias holding
        for joint, g in zip(self._arm_joints, ARM_DRIVE):
            joint.set_drive_property(g.stiffness, g.damping, g.force_limit, "force")
        for joint in self._finger_joints:
            joint.set_drive_property(FINGER_DRIVE.stiffness, FINGER_DRIVE.damping, FINGER_DRIVE.force_limit, "force")
        for name in FINGER_LINKS:
            for shape in self._links[name].collision_shapes:
                shape.set_patch_radius(PAD_PATCH_RADIUS)
                shape.set_min_patch_radius(PAD_PATCH_RADIUS)
                g = shape.get_collision_groups()
                shape.set_collision_groups([g[0], g[1], g[2] | _FINGER_IGNORE_BIT, _FINGER_COLLISION_ID])
        self.set_qpos(np.asarray(HOME_Q), GRIPPER_MAX_OPENING)

    # --- state ------------------------------------------------------------------------------

    def set_qpos(self, arm_q: Sequence[float], gripper_opening: float) -> None:
        """Teleport the robot: joint positions and drive targets, zero velocities.

        Call before stepping (overlapping bodies at the first step explode, DESIGN §4).
        """
        arm = self._check_arm(arm_q)
        finger = self._finger_q(gripper_opening)
        q = np.zeros(len(self.joint_names))
        q[self._arm_idx] = arm
        q[self._finger_idx] = finger
        self.articulation.set_qpos(q.astype(np.float32))
        self.articulation.set_qvel(np.zeros(len(q), dtype=np.float32))
        self.set_arm_target(arm)
        self.set_gripper_target(gripper_opening)

    def set_arm_target(self, q: Sequence[float], qd: Sequence[float] | None = None) -> None:
        """Set the arm drive position targets (rad) and, optionally, velocity targets (rad/s).

        Velocity targets default to zero; pass the trajectory velocity to remove tracking lag.
        """
        arm = self._check_arm(q)
        vel = np.zeros(len(arm)) if qd is None else np.asarray(qd, dtype=float)
        if vel.shape != arm.shape:
            raise ValueError(f"arm velocity target needs {len(arm)} values, got {vel.shape}")
        for joint, target, v in zip(self._arm_joints, arm, vel):
            joint.set_drive_target(float(target))
            joint.set_drive_velocity_target(float(v))

    def set_gripper_target(self, opening_m: float, coupled: bool = False) -> None:
        """Set the target opening (m, pad to pad), clipped to ``gripper_opening_limits``.

        ``coupled`` (call it again before every step): the two fingers act as one linkage,
        as the real gripper's are (one motor drives both): each finger's target is
        ``max(w/2, m − s) − COUPLING · (q_i − m)`` with ``m`` the current mean finger position
        and ``s = GRIP_FORCE / stiffness``. Closing on nothing this is the plain target; on a
        held body each pad squeezes with ``GRIP_FORCE`` (under the 20 N limit) and the pair is
        held centred. Without it both drives saturate at 20 N on a held body and the body and
        fingers float together along the closing axis (a neutral equilibrium: no force
        returns them), so a lemon slid 2 cm in the hand as the arm accelerated."""
        if not coupled:
            for joint, target in zip(self._finger_joints, self._finger_q(opening_m)):
                joint.set_drive_target(float(target))
            return
        q = self.finger_qpos()
        m = float(q.mean())
        half = float(self._finger_q(opening_m)[0])
        base = max(half, m - GRIP_FORCE / FINGER_DRIVE.stiffness)
        for joint, qi in zip(self._finger_joints, q):
            joint.set_drive_target(float(np.clip(base - COUPLING * (qi - m), 0.0, FINGER_TRAVEL)))

    def compensate_gravity(self) -> None:
        """Apply the robot's own gravity + Coriolis forces as joint forces for the next step.

        Call once before every ``scene.step()``: ``qf = g(q) + c(q, q̇)``.
        """
        self.articulation.set_qf(self.articulation.compute_passive_force(True, True))

    def qpos(self) -> np.ndarray:
        """Arm joint positions (rad), shape (6,)."""
        return np.asarray(self.articulation.get_qpos(), dtype=float)[self._arm_idx]

    def qvel(self) -> np.ndarray:
        """Arm joint velocities (rad/s), shape (6,)."""
        return np.asarray(self.articulation.get_qvel(), dtype=float)[self._arm_idx]

    def finger_qpos(self) -> np.ndarray:
        """Finger joint positions (m), order :data:`FINGER_JOINT_NAMES`."""
        return np.asarray(self.articulation.get_qpos(), dtype=float)[self._finger_idx]

    def joint_state(self) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """Names, positions and velocities of every active joint (for /joint_states)."""
        return (
            self.joint_names,
            np.asarray(self.articulation.get_qpos(), dtype=float),
            np.asarray(self.articulation.get_qvel(), dtype=float),
        )

    def gripper_opening(self) -> float:
        """The current distance between the pads (m): ``q_left + q_right``."""
        return float(self.finger_qpos().sum())

    # --- frames -----------------------------------------------------------------------------

    def tool_pose(self) -> Pose:
        """World pose of ``tool_frame`` (between the pads, z along the fingers)."""
        return _to_pose(self._tool.get_entity_pose())

    def base_pose(self) -> Pose:
        """World pose of ``base_link``."""
        return _to_pose(self.articulation.get_root_pose())

    def link_poses(self) -> dict[str, Pose]:
        """World pose of every link (including ``tool_frame``), by link name."""
        return {name: _to_pose(link.get_entity_pose()) for name, link in self._links.items()}

    def link_parents(self) -> dict[str, str]:
        """Parent link of every link but the root (``base_link``, attached to the world)."""
        out = {}
        for name, link in self._links.items():
            parent = link.get_parent()
            if parent is not None:
                out[name] = parent.name
        return out

    # --- helpers ----------------------------------------------------------------------------

    def _check_arm(self, q: Sequence[float]) -> np.ndarray:
        """``q`` as a (6,) array; ``ValueError`` (a caller bug) if malformed or out of limits."""
        arm = np.asarray(q, dtype=float).reshape(-1)
        if arm.shape != (len(ARM_JOINT_NAMES),):
            raise ValueError(f"arm configuration needs {len(ARM_JOINT_NAMES)} values, got {arm.shape}")
        if not np.all(np.isfinite(arm)):
            raise ValueError(f"arm configuration is not finite: {arm.tolist()}")
        lo, hi = self.joint_limits[:, 0], self.joint_limits[:, 1]
        bad = np.flatnonzero((arm < lo - 1e-9) | (arm > hi + 1e-9))
        if bad.size:
            names = [ARM_JOINT_NAMES[i] for i in bad]
            raise ValueError(f"arm configuration outside joint limits at {names}: {arm[bad].tolist()}")
        return arm

    def _finger_q(self, opening_m: float) -> np.ndarray:
        half = float(np.clip(opening_m, 0.0, GRIPPER_MAX_OPENING)) / 2.0
        return np.array([half, half])


def load_robot(scene: sapien.Scene, base_pose: Pose, urdf_path: Path | str = URDF_PATH) -> Robot:
    """Load the Gen3 Lite (fixed base at ``base_pose``) into ``scene``, drives set, at :data:`HOME_Q`.

    The gripper starts fully open. Finger links get :data:`FINGER_MATERIAL`, the others
    :data:`LINK_MATERIAL`.
    """
    path = Path(urdf_path)
    if not path.is_file():
        raise SimulationError(f"robot description not found: {path} (run python -m mrg_pipeline.sim.robot_description)")
    loader = scene.create_urdf_loader()
    loader.fix_root_link = True
    loader.set_material(*LINK_MATERIAL)
    for name in FINGER_LINKS:
        loader.set_link_material(name, *FINGER_MATERIAL)
    articulation = loader.load(str(path))
    if articulation is None:
        raise SimulationError(f"SAPIEN could not load {path}")
    articulation.set_name("gen3_lite")
    articulation.set_root_pose(_to_sapien(base_pose))
    return Robot(scene, articulation)
