"""Time-parameterisation of a joint path, and straight-line Cartesian paths through IK.

Segment profile
---------------
Each segment is a joint path ``q(u)``, ``u ∈ [0, 1]``, through knots ``q_0 … q_K`` placed at
``u_k = k / K`` (``K = 1`` for a joint-space move; ``K > 1`` for a straight Cartesian move whose
knots are IK solutions of intermediate poses) and linear between knots. Time enters through
the quintic (minimum-jerk) scaling

    u = s(τ) = 10τ³ − 15τ⁴ + 6τ⁵,   τ = t / T,

which starts and ends at rest (``ṡ = s̈ = 0`` at both ends). Its peaks are
``max ṡ = 15/8 · 1/T`` (at τ = ½) and ``max |s̈| = 10/√3 · 1/T²`` (at τ = ½ ∓ √3/6). With the
path slope ``g_i = max_k |q_{k+1,i} − q_{k,i}| · K`` of joint ``i``, the joint velocity is
``q̇_i = q'_i(u) ṡ`` and bounded by ``g_i · 15/(8T)``, so the shortest duration within the
velocity limit ``v_i`` and the acceleration limit ``a_i`` is

    T = max_i max( 15 g_i / (8 v_i),  sqrt(10 g_i / (√3 a_i)) ),

rounded *up* to a whole number of sample periods (which only lowers the peaks), and at least
one period. The acceleration bound is exact for ``K = 1``; for ``K > 1`` it ignores the slope
changes at the knots (the knots are 1 cm / 3° apart, so these are small). Acceleration limit:
:data:`ACCELERATION_LIMIT` = 2 rad/s² for every joint, a choice: it lets a 1 rad move take
1.9 s (velocity-bound) while a short 0.1 rad move takes 0.54 s instead of 0.19 s, gentle
enough for a held object and the PD drives.

Timeline
--------
Segments follow one another; a waypoint's dwell holds the arm still. A gripper event at a
waypoint ramps the opening target linearly from its previous value to the new one over
:data:`GRIPPER_RAMP_S` (0.5 s, DESIGN §4: close gradually) at the start of the dwell (the dwell
is lengthened to the ramp if shorter). Samples are at ``t_n = n / rate``; segment ends fall on
samples, so waypoint configurations appear exactly in ``positions``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np

from mrg_pipeline.motion.ik import IKResult
from mrg_pipeline.types import Pose

#: Default acceleration limit of every arm joint (rad/s²); see the module docstring.
ACCELERATION_LIMIT = 2.0
#: Default sample rate of the timeline (Hz).
RATE_HZ = 100.0
#: Duration of a gripper open/close ramp (s).
GRIPPER_RAMP_S = 0.5
#: Peak ṡ·T and peak |s̈|·T² of the quintic scaling.
QUINTIC_PEAK_VELOCITY = 15.0 / 8.0
QUINTIC_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
#: Spacing of the intermediate poses of a straight Cartesian move.
CARTESIAN_STEP_M = 0.01
CARTESIAN_STEP_RAD = math.radians(3.0)


@dataclass(frozen=True)
class PathSegment:
    """One segment of the joint path: knots (K+1 × 6, rad) ending at a waypoint.

    ``dwell_s`` holds still at the end; ``gripper`` is the new opening target (m) set there
    (``None`` keeps the current one). ``kind`` is ``"joint"`` or ``"linear"`` (informative).
    """

    name: str
    knots: np.ndarray
    dwell_s: float = 0.0
    gripper: float | None = None
    kind: str = "joint"


@dataclass(frozen=True)
class TrajectorySegment:
    """A labelled span of the timeline: samples ``start … end`` (inclusive indices)."""

    name: str
    kind: str  # "joint", "linear" or "dwell"
    start: int
    end: int


@dataclass(frozen=True)
class JointTrajectory:
    """A sampled joint trajectory (arrays are read-only).

    ``times_s`` (T,), ``positions`` and ``velocities`` (T × 6, rad, rad/s, joint order
    ``joint_names``), ``gripper`` (T,) the opening target (m, pad to pad), ``segments`` the
    labelled spans, ``rate_hz`` the sample rate.
    """

    joint_names: tuple[str, ...]
    rate_hz: float
    times_s: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    gripper: np.ndarray
    segments: tuple[TrajectorySegment, ...]

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1]) if len(self.times_s) else 0.0


def quintic(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`` and ``ds/dτ = 30τ² − 60τ³ + 30τ⁴``."""
    t = np.asarray(tau, dtype=float)
    return t**3 * (10.0 - 15.0 * t + 6.0 * t * t), 30.0 * t * t * (1.0 - t) ** 2


def segment_duration(
    knots: np.ndarray, velocity_limits: np.ndarray, acceleration_limits: np.ndarray, rate_hz: float = RATE_HZ
) -> float:
    """Shortest duration (s, whole sample periods) of a quintic-scaled segment within limits."""
    k = np.asarray(knots, dtype=float)
    if len(k) < 2:
        return 0.0
    n = len(k) - 1
    slope = np.abs(np.diff(k, axis=0)).max(axis=0) * n  # g_i = max |dq_i/du|
    if not np.any(slope > 0):
        return 0.0
    t_v = QUINTIC_PEAK_VELOCITY * slope / np.asarray(velocity_limits, float)
    t_a = np.sqrt(QUINTIC_PEAK_ACCELERATION * slope / np.asarray(acceleration_limits, float))
    t = float(max(t_v.max(), t_a.max()))
    steps = max(1, math.ceil(t * rate_hz - 1e-9))
    return steps / rate_hz


def _sample_segment(knots: np.ndarray, duration: float, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities at samples 1 … N of a segment (sample 0 is the previous end)."""
    n_samples = int(round(duration * rate_hz))
    tau = np.arange(1, n_samples + 1) / n_samples
    s, ds = quintic(tau)
    n = len(knots) - 1
    seg = np.minimum((s * n).astype(int), n - 1)
    frac = s * n - seg
    d = np.diff(knots, axis=0)  # (n, 6)
    pos = knots[seg] + frac[:, None] * d[seg]
    vel = d[seg] * n * (ds / duration)[:, None]
    pos[-1] = knots[-1]  # exact endpoint
    vel[-1] = 0.0
    return pos, vel


def time_parameterise(
    start_q: Sequence[float],
    segments: Sequence[PathSegment],
    start_gripper: float,
    joint_names: tuple[str, ...],
    velocity_limits: Sequence[float],
    acceleration_limits: Sequence[float] | None = None,
    rate_hz: float = RATE_HZ,
) -> JointTrajectory:
    """Sample the whole path: per segment the shortest quintic within limits, then its dwell.

    Each segment's first knot must equal the previous segment's last knot (or ``start_q``).
    """
    v_lim = np.asarray(velocity_limits, dtype=float)
    a_lim = np.full_like(v_lim, ACCELERATION_LIMIT) if acceleration_limits is None else np.asarray(acceleration_limits, float)
    q = np.asarray(start_q, dtype=float)
    pos, vel, grip = [q.copy()], [np.zeros_like(q)], [float(start_gripper)]
    labels: list[TrajectorySegment] = []
    for seg in segments:
        knots = np.asarray(seg.knots, dtype=float)
        if knots.ndim != 2 or knots.shape[1] != len(q) or len(knots) < 1:
            raise ValueError(f"segment {seg.name!r}: knots must be (K+1) × {len(q)}")
        if np.max(np.abs(knots[0] - pos[-1])) > 1e-9:
            raise ValueError(f"segment {seg.name!r} does not start where the previous one ended")
        duration = segment_duration(knots, v_lim, a_lim, rate_hz)
        start = len(pos) - 1
        if duration > 0:
            p, v = _sample_segment(knots, duration, rate_hz)
            pos.extend(p)
            vel.extend(v)
            grip.extend([grip[-1]] * len(p))
            labels.append(TrajectorySegment(seg.name, seg.kind, start, len(pos) - 1))
        dwell = float(seg.dwell_s)
        ramp = 0
        if seg.gripper is not None and abs(seg.gripper - grip[-1]) > 1e-12:
            ramp = max(1, math.ceil(GRIPPER_RAMP_S * rate_hz - 1e-9))
        n_dwell = max(ramp, math.ceil(dwell * rate_hz - 1e-9))
        if n_dwell > 0:
            g0 = grip[-1]
            g1 = g0 if seg.gripper is None else float(seg.gripper)
            d_start = len(pos) - 1
            for k in range(1, n_dwell + 1):
                pos.append(pos[-1].copy())
                vel.append(np.zeros_like(q))
                grip.append(g0 + (g1 - g0) * min(1.0, k / ramp) if ramp else g0)
            labels.append(TrajectorySegment(f"{seg.name}:dwell", "dwell", d_start, len(pos) - 1))
        elif seg.gripper is not None:
            grip[-1] = float(seg.gripper)
    times = np.arange(len(pos)) / rate_hz
    arrays = [times, np.array(pos), np.array(vel), np.array(grip)]
    for a in arrays:
        a.setflags(write=False)
    return JointTrajectory(joint_names, float(rate_hz), arrays[0], arrays[1], arrays[2], arrays[3], tuple(labels))


# --------------------------------------------------------------------------------------------
# Straight Cartesian moves
# --------------------------------------------------------------------------------------------


def _quat_slerp(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions (shortest arc)."""
    d = float(q0 @ q1)
    if d < 0:
        q1, d = -q1, -d
    if d > 1.0 - 1e-12:
        q = q0 + t * (q1 - q0)
        return q / np.linalg.norm(q)
    th = math.acos(min(1.0, d))
    return (math.sin((1 - t) * th) * q0 + math.sin(t * th) * q1) / math.sin(th)


def interpolate_poses(a: Pose, b: Pose, step_m: float = CARTESIAN_STEP_M, step_rad: float = CARTESIAN_STEP_RAD) -> list[Pose]:
    """Poses along the straight line from ``a`` to ``b`` (excluding ``a``, including ``b``).

    Position is interpolated linearly, orientation by slerp, with ``n = ⌈max(|Δp|/step_m,
    θ/step_rad)⌉`` equal steps (θ the rotation angle between them).
    """
    pa, pb = np.asarray(a.p, float), np.asarray(b.p, float)
    qa, qb = np.asarray(a.q, float), np.asarray(b.q, float)
    theta = 2.0 * math.acos(min(1.0, abs(float(qa @ qb))))
    n = max(1, math.ceil(max(np.linalg.norm(pb - pa) / step_m, theta / step_rad) - 1e-9))
    out = []
    for k in range(1, n + 1):
        t = k / n
        p = pa + t * (pb - pa)
        q = _quat_slerp(qa, qb, t)
        out.append(Pose(tuple(float(v) for v in p), tuple(float(v) for v in q)))  # type: ignore[arg-type]
    out[-1] = b
    return out


class PoseSolver(Protocol):
    """Anything with :meth:`IKSolver.solve`'s signature."""

    def solve(self, target: Pose, q_init: Sequence[float] | None = None) -> IKResult: ...


def solve_cartesian_path(
    solver: PoseSolver,
    poses: Sequence[Pose],
    q_start: Sequence[float],
    accept: Callable[[IKResult], bool] | None = None,
) -> list[IKResult]:
    """IK of each pose in turn, each warm-started from the previous solution.

    Stops early (the returned list is shorter than ``poses``) after the first pose whose
    result is not accepted; that result is the last one returned. ``accept`` defaults to the
    solver's own convergence (1 mm / 0.5°); the planner passes its acceptance tolerance
    (5 mm / 3°), so a pose the IK stalled on a millimetre short of is not a dead end.
    """
    ok = (lambda r: r.converged) if accept is None else accept
    out: list[IKResult] = []
    q = tuple(float(v) for v in q_start)
    for pose in poses:
        r = solver.solve(pose, q)
        out.append(r)
        if not ok(r):
            break
        q = r.q
    return out
