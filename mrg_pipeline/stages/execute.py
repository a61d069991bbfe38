"""Stage 7, *execute*: the simulated Gen3 Lite runs the planned trajectory with physics.

At every physics step (1/500 s) the arm's joint PD drives get the trajectory's position and
velocity at that time (linear interpolation of the 100 Hz samples, with velocity feed-forward)
and the fingers get the trajectory's opening target (the planner ramps closing over 0.5 s); a
blade in a food meets the food's cut resistance (:mod:`mrg_pipeline.sim.cutting`);
the fingers' drive has a 20 N force limit, so a grasp holds by friction alone — nothing is
welded, attached or teleported. After the trajectory the targets are held for
:data:`SETTLE_AFTER_S` so that the contents come to rest before the outcome is measured; if an
object moved faster than :data:`REST_SPEED` in any record interval of the last
:data:`REST_WINDOW_S` (a rocking object's speed passes zero at each turn, so one slow interval is
not rest), the hold goes on, sample by sample, until none did, at most :data:`MAX_SETTLE_S`
after the trajectory: the outcome is read when the scene has come to rest, as in a lab, not at
an arbitrary instant.

Grasp monitoring: from the moment the fingers finished closing until they open again, the held
object's position in the tool frame is tracked against its value at that moment. A drift over
:data:`DROP_DRIFT_M` means the object left the hand ("dropped"), over :data:`SLIP_DRIFT_M`
that it moved in the hand ("grasp slipped"). Non-finite poses, an object faster than
:data:`UNSTABLE_SPEED` or below the table mean "physics unstable".
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Callable

import numpy as np

from mrg_pipeline.motion.trajectory import JointTrajectory
from mrg_pipeline.outcome.predicates import StateSample, Trace
from mrg_pipeline.sim.cutting import CuttingModel
from mrg_pipeline.sim.robot import GRIPPER_MAX_OPENING
from mrg_pipeline.sim.world import World

SETTLE_AFTER_S = 1.0
#: An object slower than this (m/s) is at rest; half the contain predicate's final-speed bound.
REST_SPEED = 0.01
#: At rest: no object faster than REST_SPEED over this long (s).
REST_WINDOW_S = 0.5
#: The longest hold after the trajectory while something is still moving (s).
MAX_SETTLE_S = 4.0
SLIP_DRIFT_M = 0.015
DROP_DRIFT_M = 0.05
UNSTABLE_SPEED = 5.0  # m/s
#: Record a state sample every this many physics steps (50 Hz at 1/500 s).
RECORD_EVERY = 10


@dataclass(frozen=True)
class ExecutionResult:
    """What happened: the recorded trace, grasp drift and a failure from the fixed list."""

    trace: Trace
    sim_s: float
    max_grasp_drift_m: float
    failure: str  # "", "grasp slipped", "dropped" or "physics unstable"
    message: str


def sample_state(world: World) -> StateSample:
    return StateSample(world.time_ns, world.object_poses(), world.bead_positions(), world.crumb_positions())


def _hold_window(traj: JointTrajectory) -> tuple[float, float] | None:
    """(closed, release) times of the first grasp: when the opening target reached its
    minimum after first dropping below half open, and when it starts rising from there (a
    held body is let go as soon as the target passes its width, well before half open)."""
    g = traj.gripper
    below = np.flatnonzero(g < 0.5 * GRIPPER_MAX_OPENING)
    if below.size == 0:
        return None
    start = int(below[0])
    after = np.flatnonzero(g[start:] >= 0.5 * GRIPPER_MAX_OPENING)
    end = start + int(after[0]) if after.size else len(g) - 1
    closed = start + int(np.argmin(g[start : end + 1]))
    rising = np.flatnonzero(g[closed : end + 1] > g[closed] + 1e-6)
    if rising.size:
        end = closed + int(rising[0])
    return float(traj.times_s[closed]), float(traj.times_s[end])


def execute(
    world: World,
    traj: JointTrajectory,
    held: str,
    on_sample: Callable[[StateSample], None] | None = None,
    settle_after_s: float = SETTLE_AFTER_S,
    max_settle_s: float = MAX_SETTLE_S,
) -> ExecutionResult:
    """Run ``traj`` on the world's robot; ``held`` names the object meant to be grasped."""
    robot = world.robot
    dt = world.physics.timestep
    t0 = world.time_s
    n_steps = int(np.ceil(traj.duration_s / dt)) + int(round(settle_after_s / dt))
    n_max = int(np.ceil(traj.duration_s / dt)) + int(round(max(max_settle_s, settle_after_s) / dt))
    rest_window = max(1, int(round(REST_WINDOW_S / (RECORD_EVERY * dt))))
    speeds: deque[float] = deque(maxlen=rest_window)  # the fastest object's speed, per record interval
    window = _hold_window(traj)
    samples: list[StateSample] = [sample_state(world)]
    ref: np.ndarray | None = None
    drift = 0.0
    failure, message = "", ""
    cutter = CuttingModel.for_objects(world.objects, dt)  # blades cut foods (sim.cutting)
    for k in range(1, n_max + 1):
        if k > n_steps and max(speeds, default=0.0) <= REST_SPEED and (k == n_steps + 1 or (k - 1) % RECORD_EVERY == 0):
            break  # at rest after the settle time: at once when it already was, else after the sample that says so
        t = min((k - 1) * dt, traj.duration_s)
        q = np.array([np.interp(t, traj.times_s, traj.positions[:, j]) for j in range(traj.positions.shape[1])])
        qd = np.array([np.interp(t, traj.times_s, traj.velocities[:, j]) for j in range(traj.velocities.shape[1])])
        if k * dt > traj.duration_s:
            qd[:] = 0.0
        robot.set_arm_target(q, qd)
        robot.set_gripper_target(float(np.interp(t, traj.times_s, traj.gripper)), coupled=True)
        if cutter is not None:
            cutter.apply()
        world.step()
        if window is not None and window[0] + 0.2 <= t <= window[1]:
            tool = robot.tool_pose().matrix()
            obj = world.object_poses()[held].p
            rel = np.linalg.inv(tool) @ np.append(obj, 1.0)
            if ref is None:
                ref = rel[:3]
            drift = max(drift, float(np.linalg.norm(rel[:3] - ref)))
        if k % RECORD_EVERY == 0:
            s = sample_state(world)
            samples.append(s)
            if on_sample is not None:
                on_sample(s)
            pos = np.array([p.p for p in s.object_poses.values()])
            if not np.all(np.isfinite(pos)) or np.any(pos[:, 2] < -0.05):
                failure, message = "physics unstable", f"an object left the table or became non-finite at t={world.time_s - t0:.2f} s"
                break
            if len(samples) >= 2:
                prev = np.array([p.p for p in samples[-2].object_poses.values()])
                speed = float(np.max(np.linalg.norm(pos - prev, axis=1))) / (RECORD_EVERY * dt)
                speeds.append(speed)
                if speed > UNSTABLE_SPEED:
                    failure, message = "physics unstable", f"an object moved at {speed:.1f} m/s at t={world.time_s - t0:.2f} s"
                    break
    if not failure:
        if drift > DROP_DRIFT_M:
            failure, message = "dropped", f"the {held} left the hand (drift {drift * 1000:.0f} mm in the tool frame)"
        elif drift > SLIP_DRIFT_M:
            failure, message = "grasp slipped", f"the {held} moved {drift * 1000:.0f} mm in the hand"
        else:
            message = f"grasp drift {drift * 1000:.1f} mm"
    if cutter is not None and cutter.state.engaged_steps:
        c = cutter.state
        message += f"; cut: blade {c.max_depth_m * 1000:.0f} mm into the food, resistance up to {c.max_force_n:.1f} N"
    trace = Trace(tuple(samples), world.bead_owner, world.crumb_owner)
    return ExecutionResult(trace, world.time_s - t0, drift, failure, message)
