"""Tool-frame IK with mink: convergence over the workspace, unreachable targets, table
avoidance, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrg_pipeline.motion.ik import IKResult, IKSolver, build_planning_model, rotation_angle
from mrg_pipeline.sim.robot import HOME_Q
from mrg_pipeline.types import Pose


def _down(x: float, y: float, z: float, yaw: float = 0.0) -> Pose:
    """Tool pointing straight down (tool z = −world z), fingers closing along (cos yaw, sin yaw, 0)."""
    xd = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    zd = np.array([0.0, 0.0, -1.0])
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = xd, np.cross(zd, xd), zd, (x, y, z)
    return Pose.from_matrix(m)


@pytest.fixture(scope="module")
def solver() -> IKSolver:
    return IKSolver()


def test_planning_model_has_arm_joints_and_table() -> None:
    model = build_planning_model()
    assert model.nq == 6
    assert model.geom("table").type == 0  # mjGEOM_PLANE
    assert model.site("tool_frame") is not None


def test_home_forward_kinematics(solver: IKSolver) -> None:
    pose = solver.forward(HOME_Q)
    assert np.allclose(pose.p, (0.25, 0.0, 0.30), atol=1e-5)
    assert rotation_angle(pose.matrix()[:3, :3], _down(0, 0, 0, -math.pi / 2).matrix()[:3, :3]) < 1e-5


@pytest.mark.parametrize(
    "x,y,z,yaw",
    [
        (0.24, -0.30, 0.02, 0.0),
        (0.24, 0.30, 0.05, 1.0),
        (0.30, 0.00, 0.10, -math.pi / 2),
        (0.36, -0.15, 0.03, 0.5),
        (0.40, 0.15, 0.15, -1.2),
        (0.45, 0.00, 0.02, -math.pi / 2),
        (0.48, -0.15, 0.08, 0.3),
    ],
)
def test_converges_across_workspace(solver: IKSolver, x: float, y: float, z: float, yaw: float) -> None:
    target = _down(x, y, z, yaw)
    # the gripper is symmetric: a target and its π-turned twin are equivalent; one must converge
    results = [solver.solve(target, HOME_Q), solver.solve(_down(x, y, z, yaw + math.pi), HOME_Q)]
    best = min(results, key=lambda r: r.position_error_m)
    assert best.converged
    assert best.position_error_m <= 0.001 and best.angle_error_rad <= math.radians(0.5)
    assert best.clearance_m >= 0.002
    fk = solver.forward(best.q)
    assert np.allclose(fk.p, best.reached_pose.p, atol=1e-12)


def test_out_of_reach_is_reported_not_raised(solver: IKSolver) -> None:
    r = solver.solve(_down(1.2, 0.0, 0.2), HOME_Q)
    assert isinstance(r, IKResult)
    assert not r.converged
    assert r.position_error_m > 0.3
    assert r.iterations <= solver.settings.max_iterations
    lo, hi = solver.joint_limits[:, 0], solver.joint_limits[:, 1]
    assert np.all(np.asarray(r.q) >= lo - 1e-6) and np.all(np.asarray(r.q) <= hi + 1e-6)


def test_table_avoidance_keeps_gripper_above_table(solver: IKSolver) -> None:
    r = solver.solve(_down(0.40, 0.0, -0.05), HOME_Q)
    assert not r.converged
    assert r.clearance_m >= 0.001  # every arm/gripper geom stays above z = 0 (limit 2 mm, floor 1 mm)
    assert r.reached_pose.p[2] > 0.01  # the tool frame stops above the table (fingertips 1 cm beyond)


def test_deterministic(solver: IKSolver) -> None:
    target = _down(0.38, -0.12, 0.04, 0.7)
    a = solver.solve(target, HOME_Q)
    b = IKSolver().solve(target, HOME_Q)
    c = solver.solve(target, HOME_Q)
    assert np.max(np.abs(np.subtract(a.q, b.q))) <= 1e-12
    assert np.max(np.abs(np.subtract(a.q, c.q))) <= 1e-12
    assert a.iterations == b.iterations == c.iterations


def test_warm_start_takes_few_iterations(solver: IKSolver) -> None:
    first = solver.solve(_down(0.35, 0.0, 0.05, -math.pi / 2), HOME_Q)
    nearby = solver.solve(_down(0.35, 0.01, 0.05, -math.pi / 2), first.q)
    assert nearby.converged and nearby.iterations < first.iterations
