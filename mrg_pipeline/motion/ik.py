"""Inverse kinematics of the Gen3 Lite tool frame with mink, on the MuJoCo model of the URDF.

Planning model
--------------
:func:`build_planning_model` compiles ``robot/gen3_lite.urdf`` (the file SAPIEN loads) with
``mujoco.MjSpec`` and edits the spec for planning only (the URDF is not touched):

* a site ``tool_frame`` on body ``tool_frame`` (identity pose), the frame the task targets;
* the two prismatic finger joints are removed and the fingers welded fully open
  (``opening = 0.096`` m, each pad ``0.048`` m out along the gripper base's ±y): the planner's
  state is the six arm joints, and the open gripper is the widest collision shape;
* a plane geom ``table`` at z = 0 (normal +z), the table top of :mod:`mrg_pipeline.sim.layout`.

Differential IK (one iteration)
-------------------------------
mink solves, at the current configuration ``q``, the quadratic program in the step ``Δq``::

    min_Δq  ‖W_f (J_f Δq + e_f)‖² + ‖W_p (Δq + e_p)‖² + λ‖Δq‖²
    s.t.    q_min ≤ q + Δq ≤ q_max                         (ConfigurationLimit, gain 0.95)
            |Δq_i| ≤ v_max,i · dt                          (VelocityLimit, 1 rad/s, dt = 0.05 s)
            −n_kᵀ J_k Δq ≤ γ (d_k − d_min) (per geom k)    (CollisionAvoidanceLimit with the table)

``e_f = log(T_target⁻¹ T_tool)`` is the 6-D frame error (position m, orientation rad) of the
``tool_frame`` site, weighted by ``W_f = diag(1,1,1, c_o,c_o,c_o)``; ``e_p = q − q_nominal``
the posture error with a small weight (it only resolves the arm's remaining freedom near
singularities and keeps the elbow on the side of the nominal posture). ``d_k`` is the signed
distance of arm geom ``k`` to the table plane, ``n_k`` the contact normal, ``J_k`` the point
Jacobian: a geom within ``detection`` of the table may approach it by at most a fraction
``γ`` of its remaining margin per step, so it never goes below ``d_min`` (to first order;
mink's limit divides the margin by ``dt``, so it is given the gain ``γ·dt``). The linear
limit still lets a rotating geom drift down by second-order terms while the target pulls it
into the table, so a step that brings the clearance below ``d_min / 2`` and lower than before
is undone and the solve stops there (unconverged: the table blocks the target). The step is
integrated, ``q ← q + Δq``, and the iteration stops when the pose error is within tolerance
(default 1 mm and 0.5°), when it stalls (no improvement of the weighted error for
``stall_iterations``), or after ``max_iterations``. The QP solver is fixed (``daqp``) and every
input is a float array, so the same call gives bit-identical results.

Residuals reported: position error ``‖p_tool − p_target‖`` (m) and the geodesic angle
``θ = arccos((tr(R_targetᵀ R_tool) − 1) / 2)`` (rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import mink
import mujoco
import numpy as np
import qpsolvers

from mrg_pipeline.errors import SimulationError
from mrg_pipeline.motion.model import ARM_JOINTS, FINGER_JOINTS, TOOL_SITE, qpos_indices, robot_spec
from mrg_pipeline.sim.robot import HOME_Q
from mrg_pipeline.sim.robot_description import ARM_JOINT_FACTS, ARM_VELOCITY_LIMIT, FINGER_TRAVEL, URDF_PATH
from mrg_pipeline.types import Pose

#: Name of the table-top plane geom added to the planning model.
TABLE_GEOM = "table"
#: Bodies whose geoms are kept clear of the table (everything that can move near it).
CLEARANCE_BODIES: tuple[str, ...] = (
    "arm_link",
    "forearm_link",
    "lower_wrist_link",
    "upper_wrist_link",
    "end_effector_link",
    "gripper_base_link",
    "left_finger_link",
    "right_finger_link",
)
#: The QP solver (deterministic active-set solver; installed with mink).
QP_SOLVER = "daqp"


@dataclass(frozen=True)
class IKSettings:
    """Weights, limits and stopping rule of :class:`IKSolver` (units: m, rad, s)."""

    position_cost: float = 1.0
    orientation_cost: float = 0.5  # per rad; 0.5 makes 1° (0.0175 rad) weigh like ~9 mm
    posture_cost: float = 1e-3
    lm_damping: float = 1e-3  # Levenberg–Marquardt term of the frame task (∝ error², for unreachable targets)
    damping: float = 1e-9  # global QP damping λ
    dt: float = 0.05  # integration step: |Δq| ≤ v_max · dt per iteration (0.05 rad at 1 rad/s)
    position_tolerance_m: float = 0.001
    angle_tolerance_rad: float = float(np.radians(0.5))
    max_iterations: int = 300
    stall_iterations: int = 25  # stop when the weighted error has not dropped by 1e-9 in this many iterations
    table_min_distance_m: float = 0.002  # no arm geom closer than this to the table top
    table_detection_distance_m: float = 0.05
    collision_gain: float = 0.5


@dataclass(frozen=True)
class IKResult:
    """The outcome of one IK solve for a tool-frame target.

    ``q`` are the six arm joint angles (rad, order :data:`ARM_JOINTS`); ``reached_pose`` is the
    tool-frame pose at ``q`` (world); ``clearance_m`` the smallest signed distance of any arm
    geom to the table top at ``q`` (negative = penetration).
    """

    q: tuple[float, ...]
    reached_pose: Pose
    position_error_m: float
    angle_error_rad: float
    converged: bool
    iterations: int
    clearance_m: float


def build_planning_model(urdf_path: Path | str = URDF_PATH, gripper_opening_m: float = 2.0 * FINGER_TRAVEL) -> mujoco.MjModel:
    """The planning model: arm joints only, fingers welded at ``gripper_opening_m``, table plane.

    See the module docstring for the edits. Raises :class:`SimulationError` if the URDF is
    missing or does not compile.
    """
    spec = robot_spec(urdf_path)
    try:
        half = float(np.clip(gripper_opening_m, 0.0, 2.0 * FINGER_TRAVEL)) / 2.0
        for name in FINGER_JOINTS:
            joint = spec.joint(name)
            body = spec.body(name.replace("_joint", "_link"))
            body.pos = np.asarray(body.pos) + half * np.asarray(joint.axis)
            spec.delete(joint)
        spec.worldbody.add_geom(
            name=TABLE_GEOM,
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[2.0, 2.0, 0.01],
            pos=[0.0, 0.0, 0.0],
        )
        return spec.compile()
    except (ValueError, AttributeError, KeyError) as err:
        raise SimulationError(f"cannot build the planning model from {urdf_path}: {err}") from err


def rotation_angle(r_a: np.ndarray, r_b: np.ndarray) -> float:
    """Geodesic angle (rad) between two rotation matrices: ``arccos((tr(R_aᵀ R_b) − 1)/2)``."""
    c = (float(np.trace(np.asarray(r_a).T @ np.asarray(r_b))) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def _se3(pose: Pose) -> mink.SE3:
    return mink.SE3.from_rotation_and_translation(mink.SO3(np.asarray(pose.q, dtype=float)), np.asarray(pose.p, dtype=float))


class IKSolver:
    """Tool-frame IK on the planning model (one instance per thread; it owns an ``MjData``).

    ``solve(target, q_init)`` iterates mink's differential IK from ``q_init`` (warm start) to
    the target pose and returns an :class:`IKResult`; it never raises for an unreachable target.
    """

    def __init__(
        self,
        settings: IKSettings = IKSettings(),
        nominal_q: Sequence[float] = HOME_Q,
        model: mujoco.MjModel | None = None,
    ) -> None:
        self.settings = settings
        self.model = build_planning_model() if model is None else model
        self.joint_names: tuple[str, ...] = ARM_JOINTS
        self._qidx = qpos_indices(self.model, ARM_JOINTS)
        if self.model.nq != len(ARM_JOINTS):
            raise SimulationError(f"planning model has {self.model.nq} coordinates, expected {len(ARM_JOINTS)}")
        self.joint_limits = np.array([[j.lower, j.upper] for j in ARM_JOINT_FACTS])
        self.velocity_limits = np.full(len(ARM_JOINTS), ARM_VELOCITY_LIMIT)
        self.nominal_q = self._full(nominal_q)
        self.configuration = mink.Configuration(self.model, self.nominal_q.copy())
        s = settings
        self.frame_task = mink.FrameTask(
            TOOL_SITE, "site", position_cost=s.position_cost, orientation_cost=s.orientation_cost, lm_damping=s.lm_damping
        )
        self.posture_task = mink.PostureTask(self.model, cost=s.posture_cost)
        self.posture_task.set_target(self.nominal_q)
        self._clearance_geoms = tuple(
            g for g in range(self.model.ngeom) if self.model.body(self.model.geom_bodyid[g]).name in CLEARANCE_BODIES
        )
        self._table = int(self.model.geom(TABLE_GEOM).id)
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(self.model),
            mink.VelocityLimit(self.model, {n: float(v) for n, v in zip(ARM_JOINTS, self.velocity_limits)}),
            mink.CollisionAvoidanceLimit(
                self.model,
                [(list(self._clearance_geoms), [self._table])],
                # mink bounds the QP step by gain·(d − d_min)/dt; its variable is the step Δq
                # itself, so the gain is scaled by dt to bound Δq by γ·(d − d_min).
                gain=s.collision_gain * s.dt,
                minimum_distance_from_collisions=s.table_min_distance_m,
                collision_detection_distance=s.table_detection_distance_m,
            ),
        ]
        if QP_SOLVER not in qpsolvers.available_solvers:
            raise SimulationError(f"QP solver {QP_SOLVER!r} is not installed (have {qpsolvers.available_solvers})")
        self._fromto = np.zeros(6)

    # --- public -----------------------------------------------------------------------------

    def forward(self, q: Sequence[float]) -> Pose:
        """Tool-frame pose (world) at arm configuration ``q``."""
        self.configuration.update(self._full(q))
        return self._tool_pose()

    def clearance(self, q: Sequence[float]) -> float:
        """Smallest signed distance (m) of an arm geom to the table top at ``q``."""
        self.configuration.update(self._full(q))
        return self._clearance()

    def min_singular_value(self, q: Sequence[float]) -> float:
        """Smallest singular value of the tool frame's 6 × 6 Jacobian at ``q`` (rows: linear m/rad,
        angular rad/rad): ≈ 0.14 at :data:`HOME_Q`, below ~0.03 at a wrist or elbow singularity."""
        self.configuration.update(self._full(q))
        jac = self.configuration.get_frame_jacobian(TOOL_SITE, "site")
        return float(np.linalg.svd(jac, compute_uv=False)[-1])

    def solve(self, target: Pose, q_init: Sequence[float] | None = None) -> IKResult:
        """Iterate differential IK from ``q_init`` (default: the nominal posture) to ``target``."""
        s = self.settings
        q0 = self.nominal_q if q_init is None else self._full(q_init)
        q0 = np.clip(q0, self.joint_limits[:, 0], self.joint_limits[:, 1])
        cfg = self.configuration
        cfg.update(q0.copy())
        self.frame_task.set_target(_se3(target))
        tasks = [self.frame_task, self.posture_task]
        t_p = np.asarray(target.p, dtype=float)
        t_r = target.matrix()[:3, :3]
        best_cost, best_iter, iterations = np.inf, 0, 0
        pos_err, ang_err = self._errors(t_p, t_r)
        clearance_prev = self._clearance()
        while not (pos_err <= s.position_tolerance_m and ang_err <= s.angle_tolerance_rad):
            if iterations >= s.max_iterations or iterations - best_iter >= s.stall_iterations:
                break
            try:
                v = mink.solve_ik(cfg, tasks, s.dt, QP_SOLVER, damping=s.damping, limits=self.limits)
            except mink.NoSolutionFound:
                break
            q_prev = cfg.q.copy()
            cfg.integrate_inplace(v, s.dt)
            iterations += 1
            clearance = self._clearance()
            if clearance < 0.5 * s.table_min_distance_m and clearance < clearance_prev:
                cfg.update(q_prev)  # blocked by the table (second-order drift of the linear limit)
                break
            clearance_prev = clearance
            pos_err, ang_err = self._errors(t_p, t_r)
            cost = pos_err + s.orientation_cost * ang_err
            if cost < best_cost - 1e-9:
                best_cost, best_iter = cost, iterations
        converged = bool(pos_err <= s.position_tolerance_m and ang_err <= s.angle_tolerance_rad)
        q = cfg.q[self._qidx]
        return IKResult(
            q=tuple(float(v) for v in q),
            reached_pose=self._tool_pose(),
            position_error_m=float(pos_err),
            angle_error_rad=float(ang_err),
            converged=converged,
            iterations=iterations,
            clearance_m=self._clearance(),
        )

    # --- helpers ----------------------------------------------------------------------------

    def _full(self, q: Sequence[float]) -> np.ndarray:
        arm = np.asarray(q, dtype=float).reshape(-1)
        if arm.shape != (len(ARM_JOINTS),) or not np.all(np.isfinite(arm)):
            raise ValueError(f"arm configuration needs {len(ARM_JOINTS)} finite values, got {arm.tolist()}")
        full = np.zeros(self.model.nq)
        full[self._qidx] = arm
        return full

    def _tool_pose(self) -> Pose:
        d = self.configuration.data
        sid = self.model.site(TOOL_SITE).id
        m = np.eye(4)
        m[:3, :3] = d.site_xmat[sid].reshape(3, 3)
        m[:3, 3] = d.site_xpos[sid]
        return Pose.from_matrix(m)

    def _errors(self, t_p: np.ndarray, t_r: np.ndarray) -> tuple[float, float]:
        d = self.configuration.data
        sid = self.model.site(TOOL_SITE).id
        pos = float(np.linalg.norm(d.site_xpos[sid] - t_p))
        ang = rotation_angle(t_r, d.site_xmat[sid].reshape(3, 3))
        return pos, ang

    def _clearance(self) -> float:
        d = self.configuration.data
        out = np.inf
        for g in self._clearance_geoms:
            dist = mujoco.mj_geomDistance(self.model, d, g, self._table, 1.0, self._fromto)
            out = min(out, float(dist))
        return out
