"""The motion stage's planner: primitive waypoints → IK per waypoint → timed joint trajectory.

``plan(inputs, start_q)`` tries the primitive's variants (:func:`primitives.grasp_variants`)
in order. For one variant it solves every waypoint in sequence, each IK warm-started from the
previous solution (a joint-space waypoint that does not converge from there is retried once
from the nominal posture); a ``linear`` waypoint is reached through IK of intermediate poses
every 1 cm / 3° along the straight tool path (:func:`trajectory.interpolate_poses`). A waypoint
(or intermediate pose) is accepted when its residuals are within :class:`PlanTolerance`
(5 mm, 3°) and no arm geom is closer to the table than the IK's limit allows. The first variant
whose every waypoint is accepted is time-parameterised, and the sampled trajectory is checked
for table clearance between waypoints too. If no variant is accepted the plan is
``reachable=False`` with an error that names the waypoint and its residual, from the variant
that got furthest; nothing is raised for an unreachable task.

Obstacles (``inputs.obstacles``: the other observed objects as vertical cylinders,
:mod:`mrg_pipeline.motion.obstacles`): a waypoint (every intermediate pose of a straight path
too) is also rejected when the hand (the gripper's boxes) or, once grasped, the held tool (a
polyline through its observed grasp point, functional point and tip, carried rigidly with the
tool) comes within :data:`obstacles.MARGIN` of one, and so is a trajectory that does so at a
checked sample, so the planner tries the next variant. An obstacle the held body already
touches at rest (a mis-estimated or supporting one) is not checked against the held tool; the
task's target (``until_grasp``) is checked against the hand until the fingers close. When
no variant is obstacle-free the variants are planned again without obstacles (the earlier
behaviour) and :attr:`MotionPlan.obstacle_warning` says which obstacle the first pass hit: a
coarse cylinder is conservative, and an unreachable task would end the episode.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from mrg_pipeline.motion import obstacles as obst
from mrg_pipeline.motion.ik import IKResult, IKSolver, build_planning_model
from mrg_pipeline.motion.primitives import (
    GraspVariant,
    PrimitiveInputs,
    Waypoint,
    grasp_variants,
    waypoints,
)
from mrg_pipeline.motion.trajectory import (
    CARTESIAN_STEP_M,
    JointTrajectory,
    PathSegment,
    interpolate_poses,
    solve_cartesian_path,
    time_parameterise,
)
from mrg_pipeline.sim.robot import GRIPPER_MAX_OPENING, HOME_Q
from mrg_pipeline.types import Pose

#: Gripper opening targets (m) of the waypoint gripper actions.
GRIPPER_TARGETS: dict[str, float | None] = {"open": GRIPPER_MAX_OPENING, "close": 0.0, "hold": None}


@dataclass(frozen=True)
class PlanTolerance:
    """Acceptance of a waypoint: residuals and the table clearance of every arm geom (m)."""

    position_m: float = 0.005
    angle_rad: float = math.radians(3.0)
    clearance_m: float = 0.001
    trajectory_check_stride: int = 5  # check every n-th trajectory sample for clearance
    #: Largest joint change between consecutive knots of a straight path (1 cm / 3° apart):
    #: more means the path crosses a singularity and the tool leaves the line between knots.
    max_joint_step_rad: float = 0.15
    #: Joint-space waypoints prefer solutions whose tool Jacobian's smallest singular value is
    #: at least this (≈ 0.14 at the home posture, < 0.03 near a wrist or elbow singularity).
    min_singular_value: float = 0.04


@dataclass(frozen=True)
class PlannedWaypoint:
    """A waypoint with its IK outcome: target and reached tool poses, residuals, solution."""

    waypoint: Waypoint
    reached_pose: Pose
    position_error_m: float
    angle_error_rad: float
    q: tuple[float, ...]
    converged: bool
    clearance_m: float
    accepted: bool

    @property
    def name(self) -> str:
        return self.waypoint.name

    @property
    def target_pose(self) -> Pose:
        return self.waypoint.tool_pose


@dataclass(frozen=True)
class MotionPlan:
    """The motion stage's output.

    ``waypoints`` hold every planned waypoint up to (and including) the first rejected one;
    ``trajectory`` is ``None`` unless ``reachable``; ``error`` is empty when reachable.
    ``variant`` describes the grasp/action alternative used (or the furthest one tried).
    """

    primitive: str
    joint_names: tuple[str, ...]
    start_q: tuple[float, ...]
    waypoints: tuple[PlannedWaypoint, ...]
    trajectory: JointTrajectory | None
    reachable: bool
    error: str
    variant: str
    variants_tried: int
    planning_time_s: float
    #: The obstacles the plan was checked against (inputs.obstacles).
    obstacles: tuple = ()
    #: Non-empty when no variant kept clear of the obstacles and the plan ignores them.
    obstacle_warning: str = ""

    @property
    def max_position_error_m(self) -> float:
        return max((w.position_error_m for w in self.waypoints), default=0.0)

    @property
    def max_angle_error_rad(self) -> float:
        return max((w.angle_error_rad for w in self.waypoints), default=0.0)


@dataclass(frozen=True)
class _Attempt:
    planned: tuple[PlannedWaypoint, ...]
    segments: tuple[PathSegment, ...]
    error: str


class _MemoSolver:
    """``IKSolver.solve`` memoised on (target, warm start): variants share their grasp phase,
    and a solve is a pure function of its inputs, so reusing a result changes nothing."""

    def __init__(self, solver: IKSolver) -> None:
        self.solver = solver
        self.nominal_q = tuple(float(v) for v in solver.nominal_q)
        self._cache: dict[tuple, IKResult] = {}

    def forward(self, q: Sequence[float]) -> Pose:
        return self.solver.forward(q)

    def min_singular_value(self, q: Sequence[float]) -> float:
        return self.solver.min_singular_value(q)

    def solve(self, target: Pose, q_init: Sequence[float] | None = None) -> IKResult:
        q = self.nominal_q if q_init is None else tuple(float(v) for v in q_init)
        key = (target.p, target.q, q)
        if key not in self._cache:
            self._cache[key] = self.solver.solve(target, q)
        return self._cache[key]


def _accept(r: IKResult, tol: PlanTolerance) -> bool:
    return r.position_error_m <= tol.position_m and r.angle_error_rad <= tol.angle_rad and r.clearance_m >= tol.clearance_m


def _describe(name: str, r: IKResult, tol: PlanTolerance, where: str = "") -> str:
    at = f" ({where})" if where else ""
    return (
        f"waypoint {name!r}{at} unreachable: position error {r.position_error_m * 1000:.1f} mm, "
        f"angle error {math.degrees(r.angle_error_rad):.2f}°, table clearance {r.clearance_m * 1000:.1f} mm "
        f"(tolerance {tol.position_m * 1000:.0f} mm / {math.degrees(tol.angle_rad):.0f}° / ≥ {tol.clearance_m * 1000:.0f} mm)"
    )


def _planned(wp: Waypoint, r: IKResult, ok: bool) -> PlannedWaypoint:
    return PlannedWaypoint(wp, r.reached_pose, r.position_error_m, r.angle_error_rad, r.q, r.converged, r.clearance_m, ok)


#: Range of the last (tool-roll) joint, from the joint facts.
_WRIST_LIMIT = 2.67


def _seeds(q: tuple[float, ...], nominal: tuple[float, ...], target: Pose) -> list[tuple[float, ...]]:
    """Warm starts for a joint-space waypoint, in order: ``q`` itself; ``q`` with the last joint
    turned by ±π (the tool frame's z is that joint's axis, so a grasp turned by π about its
    approach is the same arm posture with the roll joint half a turn away — a local solver
    cannot find it by itself); the nominal posture with the base joint turned to the target's
    azimuth, and its ±π twins; the nominal posture itself."""
    psi = math.atan2(target.p[1], target.p[0])
    yawed = (nominal[0] + psi,) + nominal[1:]
    out: list[tuple[float, ...]] = []
    for base in (q, yawed):
        out.append(base)
        for d in (math.pi, -math.pi):
            if abs(base[-1] + d) <= _WRIST_LIMIT:
                out.append(base[:-1] + (base[-1] + d,))
    out.append(nominal)
    return out


def _solve_waypoint(solver: "_MemoSolver", target: Pose, q: tuple[float, ...], tol: PlanTolerance) -> IKResult:
    """IK of a joint-space waypoint from the seeds of :func:`_seeds`: the first accepted
    solution that keeps off singularities (:attr:`PlanTolerance.min_singular_value`), else the
    first accepted one, else the one nearest the target."""
    best: IKResult | None = None
    fallback: IKResult | None = None
    for seed in _seeds(q, solver.nominal_q, target):
        r = solver.solve(target, seed)
        if _accept(r, tol):
            if solver.min_singular_value(r.q) >= tol.min_singular_value:
                return r
            fallback = fallback or r
        elif best is None or r.position_error_m < best.position_error_m:
            best = r
    assert best is not None or fallback is not None
    return fallback if fallback is not None else best  # type: ignore[return-value]


@dataclass(frozen=True)
class _Obstacles:
    """What a plan is checked against: the obstacles for the hand, the held body's points at
    rest (world) and the obstacles for them (those it does not touch at rest)."""

    hand: tuple
    held_points: np.ndarray
    held: tuple
    #: The hand's obstacles once grasped (those not ``until_grasp``).
    hand_after: tuple = ()

    @staticmethod
    def of(inputs: PrimitiveInputs) -> "_Obstacles | None":
        if not inputs.obstacles:
            return None
        pts = obst.held_points(inputs.grasp_point, inputs.functional_offset, inputs.grasp_axis,
                               inputs.functional_tip or inputs.functional_half_length)
        after = tuple(o for o in inputs.obstacles if not o.until_grasp)
        held = tuple(o for o in after if obst.points_hit(pts, (o,)) is None)
        return _Obstacles(tuple(inputs.obstacles), pts, held, after)

    def hit(self, tool: Pose, grasp_tool: Pose | None) -> str:
        """Empty if the hand at ``tool`` (and the held body, grasped at ``grasp_tool``) stays
        clear, else what hits what. Until the grasp (``grasp_tool`` None) the hand is checked
        against every obstacle, the target's too; after it, not against the target's."""
        ob = obst.hand_hits(tool, self.hand if grasp_tool is None else self.hand_after)
        if ob is not None:
            return f"the hand comes within {obst.MARGIN * 100:.0f} cm of obstacle {ob.label}"
        if grasp_tool is not None and self.held:
            ob = obst.points_hit(obst.carried(self.held_points, grasp_tool, tool), self.held)
            if ob is not None:
                return f"the held tool comes within {obst.MARGIN * 100:.0f} cm of obstacle {ob.label}"
        return ""


def _attempt(solver: _MemoSolver, wps: Sequence[Waypoint], start_q: tuple[float, ...], tol: PlanTolerance,
             obstacles: _Obstacles | None = None) -> _Attempt:
    q = start_q
    prev_pose = solver.forward(start_q)
    planned: list[PlannedWaypoint] = []
    segments: list[PathSegment] = []
    grasp_tool: Pose | None = None  # the tool pose at which the gripper closed
    for wp in wps:
        if wp.linear:
            poses = interpolate_poses(prev_pose, wp.tool_pose)
            results = solve_cartesian_path(solver, poses, q, lambda r: _accept(r, tol))
            bad = next((k for k, r in enumerate(results) if not _accept(r, tol)), None)
            if bad is not None or len(results) < len(poses):
                k = len(results) - 1 if bad is None else bad
                r = results[k]
                planned.append(_planned(wp, r, False))
                where = "" if k == len(poses) - 1 else f"straight path, step {k + 1} of {len(poses)}"
                return _Attempt(tuple(planned), tuple(segments), _describe(wp.name, r, tol, where))
            knots = np.array([q] + [r.q for r in results])
            jump = np.abs(np.diff(knots, axis=0)).max(axis=1)
            if jump.max() > tol.max_joint_step_rad:
                k = int(np.argmax(jump))
                planned.append(_planned(wp, results[k], False))
                return _Attempt(tuple(planned), tuple(segments), (
                    f"waypoint {wp.name!r} (straight path, step {k + 1} of {len(poses)}): a joint turns "
                    f"{jump[k]:.2f} rad in one {CARTESIAN_STEP_M * 100:.0f} cm step (a wrist singularity on the way; "
                    f"limit {tol.max_joint_step_rad:.2f} rad)"))
            r = results[-1]
            kind = "linear"
            if obstacles is not None:
                for k, rk in enumerate(results):
                    why = obstacles.hit(rk.reached_pose, grasp_tool)
                    if why:
                        planned.append(_planned(wp, rk, False))
                        return _Attempt(tuple(planned), tuple(segments),
                                        f"waypoint {wp.name!r} (straight path, step {k + 1} of {len(poses)}): {why}")
        else:
            r = _solve_waypoint(solver, wp.tool_pose, q, tol)
            if not _accept(r, tol):
                planned.append(_planned(wp, r, False))
                return _Attempt(tuple(planned), tuple(segments), _describe(wp.name, r, tol))
            knots = np.array([q, r.q])
            kind = "joint"
            why = obstacles.hit(r.reached_pose, grasp_tool) if obstacles is not None else ""
            if why:
                planned.append(_planned(wp, r, False))
                return _Attempt(tuple(planned), tuple(segments), f"waypoint {wp.name!r}: {why}")
        planned.append(_planned(wp, r, True))
        opening = wp.opening if wp.gripper == "open" and wp.opening is not None else GRIPPER_TARGETS[wp.gripper]
        segments.append(PathSegment(wp.name, knots, wp.dwell_s, opening, kind))
        q, prev_pose = r.q, wp.tool_pose
        if wp.gripper == "close":
            grasp_tool = r.reached_pose
    return _Attempt(tuple(planned), tuple(segments), "")


def _check_obstacles(solver: IKSolver, traj: JointTrajectory, attempt: _Attempt, obstacles: _Obstacles,
                     tol: PlanTolerance) -> str:
    """Empty if every checked trajectory sample keeps the hand and held tool clear of the
    obstacles, else the error. The held tool counts from the end of the closing waypoint."""
    closing = next((w for w in attempt.planned if w.waypoint.gripper == "close"), None)
    held_from = max((s.end for s in traj.segments if closing is not None and s.name in (closing.name, f"{closing.name}:dwell")),
                    default=None)
    n = len(traj.times_s)
    idx = list(range(0, n, max(1, tol.trajectory_check_stride)))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    for i in idx:
        grasp = closing.reached_pose if closing is not None and held_from is not None and i > held_from else None
        why = obstacles.hit(solver.forward(traj.positions[i]), grasp)
        if why:
            seg = next((s.name for s in traj.segments if s.start <= i <= s.end), "?")
            return f"trajectory segment {seg!r}: {why} at t = {traj.times_s[i]:.2f} s"
    return ""


def _check_clearance(solver: IKSolver, traj: JointTrajectory, tol: PlanTolerance) -> str:
    """Empty if every checked sample keeps the arm clear of the table, else the error."""
    n = len(traj.times_s)
    idx = list(range(0, n, max(1, tol.trajectory_check_stride)))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    for i in idx:
        c = solver.clearance(traj.positions[i])
        if c < tol.clearance_m:
            seg = next((s.name for s in traj.segments if s.start <= i <= s.end), "?")
            return (
                f"trajectory segment {seg!r} passes {c * 1000:.1f} mm from the table at t = {traj.times_s[i]:.2f} s "
                f"(≥ {tol.clearance_m * 1000:.0f} mm required)"
            )
    return ""


def plan(
    inputs: PrimitiveInputs,
    start_q: Sequence[float] = HOME_Q,
    solver: IKSolver | None = None,
    tolerance: PlanTolerance = PlanTolerance(),
    variants: Sequence[GraspVariant] | None = None,
) -> MotionPlan:
    """Plan ``inputs.relation``'s primitive from arm configuration ``start_q`` (never raises for
    an unreachable task; see the module docstring)."""
    t0 = time.perf_counter()
    q0 = tuple(float(v) for v in start_q)
    tried = tuple(grasp_variants(inputs) if variants is None else variants)
    if solver is None:  # fingers at the primitive's widest opening (Waypoint.opening)
        openings = [w.opening if w.opening is not None else GRIPPER_MAX_OPENING
                    for w in waypoints(inputs, tried[0]) if w.gripper == "open"]
        widest = max(openings, default=GRIPPER_MAX_OPENING)
        solver = IKSolver() if widest >= GRIPPER_MAX_OPENING else IKSolver(model=build_planning_model(gripper_opening_m=widest))
    memo = _MemoSolver(solver)
    checked = _Obstacles.of(inputs)
    first_error = ""
    for obstacles in ((checked, None) if checked is not None else (None,)):
        best: tuple[int, _Attempt, GraspVariant] | None = None
        for k, variant in enumerate(tried):
            attempt = _attempt(memo, waypoints(inputs, variant), q0, tolerance, obstacles)
            if not attempt.error:
                traj = time_parameterise(
                    q0, attempt.segments, GRIPPER_MAX_OPENING, solver.joint_names, solver.velocity_limits
                )
                err = _check_clearance(solver, traj, tolerance)
                if not err and obstacles is not None:
                    err = _check_obstacles(solver, traj, attempt, obstacles, tolerance)
                if not err:
                    warning = ""
                    if checked is not None and obstacles is None:
                        warning = f"no variant kept clear of the obstacles (first: {first_error}); planned without them"
                    return MotionPlan(
                        inputs.relation.label, solver.joint_names, q0, attempt.planned, traj, True, "",
                        variant.label(), k + 1, time.perf_counter() - t0, tuple(inputs.obstacles), warning,
                    )
                attempt = _Attempt(attempt.planned, attempt.segments, err)
            if obstacles is not None and not first_error and "obstacle" in attempt.error:
                first_error = f"{variant.label()}: {attempt.error}"
            score = sum(w.accepted for w in attempt.planned)
            if best is None or score > best[0]:
                best = (score, attempt, variant)
    assert best is not None
    _, attempt, variant = best
    return MotionPlan(
        inputs.relation.label, solver.joint_names, q0, attempt.planned, None, False,
        f"{inputs.relation.label}: {attempt.error} [best of {len(tried)} grasp variants: {variant.label()}]",
        variant.label(), len(tried), time.perf_counter() - t0, tuple(inputs.obstacles),
    )
