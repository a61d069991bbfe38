"""Time-parameterisation: limits at every sample, hand-checked durations, exact endpoints,
dwell and gripper ramps, straight Cartesian paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrg_pipeline.motion.ik import IKSolver
from mrg_pipeline.motion.trajectory import (
    ACCELERATION_LIMIT,
    GRIPPER_RAMP_S,
    PathSegment,
    interpolate_poses,
    segment_duration,
    solve_cartesian_path,
    time_parameterise,
)
from mrg_pipeline.sim.robot import HOME_Q
from mrg_pipeline.types import Pose

NAMES = tuple(f"joint_{i}" for i in range(1, 7))
V = np.ones(6)
A = np.full(6, ACCELERATION_LIMIT)


def test_duration_velocity_bound() -> None:
    # Δ = 1 rad: T_v = 15/8 · 1 / 1 = 1.875 s; T_a = sqrt(10/√3 / 2) = 1.699 s → 1.88 s on the 10 ms grid
    knots = np.array([np.zeros(6), np.r_[1.0, np.zeros(5)]])
    assert segment_duration(knots, V, A, 100.0) == pytest.approx(1.88)


def test_duration_acceleration_bound() -> None:
    # Δ = 0.1 rad: T_v = 0.1875 s; T_a = sqrt(10/√3 · 0.1 / 2) = 0.5373 s → 0.54 s
    knots = np.array([np.zeros(6), np.r_[0.0, -0.1, np.zeros(4)]])
    assert segment_duration(knots, V, A, 100.0) == pytest.approx(0.54)


def test_duration_of_multi_knot_path_uses_steepest_piece() -> None:
    # knots at u = 0, ½, 1; the second half moves 0.6 rad: slope 1.2 rad per unit u → T_v = 2.25 s
    knots = np.array([np.zeros(6), np.r_[0.2, np.zeros(5)], np.r_[0.8, np.zeros(5)]])
    assert segment_duration(knots, V, np.full(6, 100.0), 100.0) == pytest.approx(2.25)


def _trajectory():
    q0 = np.asarray(HOME_Q)
    q1 = q0 + np.array([0.8, -0.3, 0.5, 0.0, 0.2, -1.1])
    line = np.linspace(q1, q1 + np.array([0.05, 0.1, -0.05, 0.0, 0.0, 0.02]), 6)
    segs = [
        PathSegment("move", np.array([q0, q1]), dwell_s=0.2, gripper=0.0),
        PathSegment("line", line, dwell_s=1.0, gripper=None, kind="linear"),
        PathSegment("open", np.array([line[-1], line[-1]]), dwell_s=0.0, gripper=0.096),
    ]
    return q0, q1, line, time_parameterise(q0, segs, 0.096, NAMES, V)


def test_limits_respected_at_every_sample() -> None:
    _, _, _, traj = _trajectory()
    assert np.all(np.abs(traj.velocities) <= V + 1e-9)
    # finite-difference velocity agrees with the analytic one and also stays within the limit
    fd = np.diff(traj.positions, axis=0) * traj.rate_hz
    assert np.all(np.abs(fd) <= V + 1e-6)
    acc = np.diff(traj.velocities, axis=0) * traj.rate_hz
    assert np.max(np.abs(acc[: traj.segments[0].end])) <= ACCELERATION_LIMIT * 1.05


def test_endpoints_exact_and_timeline() -> None:
    q0, q1, line, traj = _trajectory()
    assert np.array_equal(traj.positions[0], q0)
    move = traj.segments[0]
    assert move.name == "move" and np.array_equal(traj.positions[move.end], q1)
    assert np.array_equal(traj.positions[-1], line[-1])
    assert np.all(traj.velocities[[0, move.end, -1]] == 0.0)
    assert np.allclose(np.diff(traj.times_s), 0.01)
    assert traj.positions.shape == (len(traj.times_s), 6) and traj.gripper.shape == traj.times_s.shape
    assert not traj.positions.flags.writeable


def test_gripper_ramps_during_dwell() -> None:
    _, _, _, traj = _trajectory()
    names = [s.name for s in traj.segments]
    assert names == ["move", "move:dwell", "line", "line:dwell", "open:dwell"]
    dwell = traj.segments[1]
    # closing ramp lengthens the 0.2 s dwell to 0.5 s and goes 0.096 → 0 linearly
    assert (dwell.end - dwell.start) == round(GRIPPER_RAMP_S * 100)
    g = traj.gripper[dwell.start : dwell.end + 1]
    assert g[0] == pytest.approx(0.096) and g[-1] == 0.0 and np.all(np.diff(g) <= 0)
    assert traj.gripper[-1] == pytest.approx(0.096)
    assert np.all(traj.velocities[dwell.start : dwell.end + 1] == 0.0)


def test_discontinuous_segments_rejected() -> None:
    with pytest.raises(ValueError):
        time_parameterise(np.zeros(6), [PathSegment("x", np.ones((2, 6)))], 0.0, NAMES, V)


def test_straight_cartesian_path() -> None:
    solver = IKSolver()
    a = solver.forward(HOME_Q)
    b = Pose((a.p[0] + 0.1, a.p[1] - 0.05, a.p[2] - 0.2), a.q)
    poses = interpolate_poses(a, b)
    assert len(poses) == math.ceil(np.linalg.norm(np.subtract(b.p, a.p)) / 0.01) and poses[-1] == b
    results = solve_cartesian_path(solver, poses, HOME_Q)
    assert len(results) == len(poses) and all(r.converged for r in results)
    # every intermediate tool position lies on the segment a → b
    d = np.subtract(b.p, a.p) / np.linalg.norm(np.subtract(b.p, a.p))
    for r in results:
        v = np.subtract(r.reached_pose.p, a.p)
        assert np.linalg.norm(v - (v @ d) * d) <= 0.001
