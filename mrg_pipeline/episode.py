"""The episode runner: calls the stages in order, times them and records every output.

Stages (DESIGN §3): scene → capture → mrg → recognition → affordance → motion → execute →
outcome. A method this version cannot run yet is recorded honestly: its stages get ``/stage``
events with status ``"not available"`` and nothing is faked in their place. A stage that ends
the episode (task not recognised, unreachable waypoint) marks the remaining stages
``"skipped"`` and the outcome says why.

Validation and scene instantiation happen before the episode file is opened, so a bad spec
leaves no file behind. So does loading a learned method (every method but the oracle, which
needs the capture's ground truth): its checkpoint hashes go into the ``episode`` record's
``checkpoints`` (:func:`method_checkpoints`: ``{"arnet": <AR-Net hash>, "affnet": <AffNet
hash>}`` for ``arnet``), and a foreign checkpoint is an error before any file exists; a method
that is unavailable (no checkpoint) is recorded as such by the mrg stage. The ``episode``
record also holds the affordance stage's ``point_choice`` (:data:`POINT_CHOICES`), which a
re-run (``--from-episode``) keeps unless told otherwise. Once the file is open, an exception or Ctrl-C closes it as a readable
file whose ``result`` record says ``interrupted`` (or ``failed``).
"""

from __future__ import annotations

import datetime as _dt
import subprocess
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from mrg_pipeline import __version__
from mrg_pipeline.methods import METHODS, MethodUnavailable, make_method
from mrg_pipeline.methods.oracle import gt_graph
from mrg_pipeline.motion.plan import PlanTolerance
from mrg_pipeline.outcome.criteria import Criteria, load_criteria
from mrg_pipeline.outcome.predicates import StateSample, measure
from mrg_pipeline.record import encode, foxglove, topics
from mrg_pipeline.record.writer import EpisodeWriter
from mrg_pipeline.scene.instantiate import instantiate
from mrg_pipeline.scene.spec import SceneSpec
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.robot_description import build_urdf
from mrg_pipeline.sim.world import PhysicsConfig, SettleReport, World
from mrg_pipeline.stages.affordance import POINT_CHOICES, AffordanceError, observe
from mrg_pipeline.stages.capture import capture, sense
from mrg_pipeline.stages.execute import execute
from mrg_pipeline.stages.motion import observed_obstacles, plan_motion
from mrg_pipeline.stages.recognition import TASK_IOU, recognise
from mrg_pipeline.types import Box, Capture, EpisodeInfo, Outcome, Pose, Scene, StageEvent, TaskRequest

STAGES: tuple[str, ...] = ("scene", "capture", "mrg", "recognition", "affordance", "motion", "execute", "outcome")
WORLD_FRAME = "world"
CAMERA_FRAME = "camera_color_optical_frame"
#: Camera frames recorded during execution, for replay (every n-th 50 Hz state sample: 2 Hz).
CAMERA_EVERY_SAMPLES = 25

ProgressFn = Callable[[str, str, float], None]  # (stage, status, wall seconds)


@dataclass(frozen=True)
class EpisodeResult:
    """What a finished run reports: where the file is, how each stage went, the outcome."""

    path: Path
    info: EpisodeInfo
    stages: tuple[StageEvent, ...]
    settle: SettleReport | None
    outcome: Outcome | None
    recorder_wall_s: float
    total_wall_s: float
    status: str


def method_checkpoints(method) -> dict[str, str]:
    """The checkpoint hashes a loaded method runs with, by model: its own checkpoint under its
    name (``arnet``: AR-Net's), the segmenter whose part evidence its network reads under
    ``part_evidence``, and the AffNet segmenter's under ``affnet`` when its
    ``affordance_method`` is ``affnet@<hash>``; empty for the oracle."""
    out: dict[str, str] = {}
    if getattr(method, "checkpoint", ""):
        out[method.name] = str(method.checkpoint)
    evidence = getattr(getattr(method, "net", None), "evidence", None)
    if getattr(evidence, "checkpoint", ""):
        out["part_evidence"] = str(evidence.checkpoint)
    aff = str(getattr(method, "affordance_method", ""))
    if aff.startswith("affnet@"):
        out["affnet"] = aff[len("affnet@"):]
    return out


def git_revision() -> str:
    """The source tree's git revision, or "" when not in a checkout."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"], cwd=Path(__file__).parent, capture_output=True, text=True, timeout=5
        )
        return out.stdout.strip() if out.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


def machine() -> str:
    """The CPU model, its count and the architecture, e.g. ``"AMD EPYC 7B13 x2 (x86_64)"``.

    Recorded because outcomes depend on it: the software renderer's pixels (so the depth that
    lifts the affordance points) and PhysX's floating point differ between CPUs, and a scene
    whose plan is within millimetres of failing can succeed on one machine and fail on another."""
    import os
    import platform

    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model} x{os.cpu_count() or 0} ({platform.machine()})"


def capture_stream(spec: SceneSpec) -> tuple[np.random.Generator, Pose]:
    """The episode's random stream for its capture, from the scene's seed (``[seed, 4]``: it
    draws the camera's jitter, then the depth noise), and the camera pose it draws first. A
    re-run and ``bench.touched`` draw the same, so they see the recorded capture."""
    rng = np.random.default_rng([spec.seed, 4])
    return rng, layout.camera_pose(rng, spec.camera.jitter_m, spec.camera.jitter_deg)


def default_output(spec: SceneSpec, method: str) -> Path:
    """``episodes/runs/<scene>/<scene>_<method>_s<seed>[_j<jitter seed>]_<UTC time>.mcap`` in the
    source tree."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")
    root = Path(__file__).resolve().parents[1] / "episodes" / "runs" / spec.name
    jitter = f"_j{spec.placement_jitter.seed}" if spec.placement_jitter.active else ""
    return root / f"{spec.name}_{method}_s{spec.seed}{jitter}_{stamp}.mcap"


def tf_frames(world: World) -> list[tuple[str, str, Pose]]:
    """(parent, child, parent ← child) for every robot link and every object, now."""
    links = world.robot.link_poses()
    parents = world.robot.link_parents()
    frames = []
    for child, pose in links.items():
        parent = parents.get(child)
        if parent is None:
            frames.append((WORLD_FRAME, child, pose))
        else:
            frames.append((parent, child, Pose.from_matrix(np.linalg.inv(links[parent].matrix()) @ pose.matrix())))
    frames.extend((WORLD_FRAME, name, pose) for name, pose in world.object_poses().items())
    return frames


@dataclass
class _Recorder:
    """The writer plus the wall-clock accounting of the recorder's share of an episode."""

    writer: EpisodeWriter
    report: ProgressFn
    wall_s: float = 0.0
    events: list[StageEvent] = field(default_factory=list)

    def __call__(self, topic: str, build: Callable[[], object], t_ns: int) -> None:
        """Build a message and write it; both count as the recorder's time."""
        t = time.perf_counter()
        self.writer.write_proto(topic, build(), t_ns)
        self.wall_s += time.perf_counter() - t

    def event(self, stage: str, status: str, start_ns: int, end_ns: int, wall: float, message: str = "") -> None:
        ev = StageEvent(stage, status, start_ns, end_ns, wall, message)
        self.events.append(ev)
        self(topics.STAGE, lambda: encode.stage_msg(ev), end_ns)
        self.report(stage, status, wall)

    def frame(self, world: World) -> None:
        """/tf of every link and object at the world's current time."""
        self(topics.TF, lambda: foxglove.frame_transforms(world.time_ns, tf_frames(world)), world.time_ns)

    def camera(self, cap: Capture) -> None:
        ts = cap.stamp_ns
        self(topics.CAMERA_COLOR, lambda: foxglove.compressed_image(ts, CAMERA_FRAME, cap.rgb, "jpeg"), ts)
        self(topics.CAMERA_DEPTH, lambda: foxglove.depth_image(ts, CAMERA_FRAME, cap.depth), ts)


class _Episode:
    """One run: the state the stages hand on, and one method per stage."""

    def __init__(self, spec: SceneSpec, method: str, physics: PhysicsConfig, criteria: Criteria, rec: _Recorder,
                 variant: str | None = None, checkpoint: str | None = None, reuse=None, loaded=None,
                 point_choice: str = "centroid", load_wall: float = 0.0):
        self.spec, self.method_name, self.physics, self.criteria, self.rec = spec, method, physics, criteria, rec
        self.variant, self.checkpoint = variant, checkpoint
        #: The method loaded before the file was opened (None: the oracle, or unavailable), and
        #: the wall time that took (s; reported in the mrg stage's message, not in its time).
        self.loaded, self.load_wall = loaded, load_wall
        self.point_choice = point_choice
        #: A re-run from a recorded episode (mrg_pipeline.bench.restage.Reuse): it records the
        #: parent's stages before the chosen one and hands on their outputs; None for a fresh run.
        self.reuse = reuse
        self.settle: SettleReport | None = None
        self.outcome: Outcome | None = None

    def run(self, scene: Scene, scene_wall: float) -> None:
        rec, reuse = self.rec, self.reuse
        if reuse is None:
            rec.writer.write_robot_description(build_urdf(), 0)
            rec.event("scene", "ok", 0, 0, scene_wall, f"{len(scene.objects)} objects, {len(scene.triplets)} GT triplets, task {scene.task}")
            cap, gt, world = self._capture(scene)
        else:  # the parent's scene and capture (and later stages up to the chosen one), copied
            cap, gt, world = reuse.restore(self, scene)
            self.world = world
        reused = reuse.stages if reuse is not None else ()
        ts = cap.stamp_ns
        request = TaskRequest(scene.task, gt.boxes.get(scene.task.subject, Box(0, 0, -1, -1)), gt.boxes.get(scene.task.object, Box(0, 0, -1, -1)))
        remaining = list(STAGES[2:])

        def finish(status: str, message: str) -> None:
            for stage in remaining:
                rec.event(stage, status, world.time_ns, world.time_ns, 0.0, message)

        def end_early(outcome: Outcome, why: str) -> None:
            """The episode ends before execution: skip the stages left, then record the outcome."""
            remaining.remove("outcome")
            finish("skipped", why)
            self._outcome(outcome, world.time_ns)
            rec.event("outcome", "ok", world.time_ns, world.time_ns, 0.0, f"{outcome.failure_reason}: {outcome.message}")

        # ---- mrg
        t0 = time.perf_counter()
        try:
            method = self.loaded or make_method(self.method_name, ground_truth=gt, variant=self.variant,
                                                checkpoint=self.checkpoint)
        except MethodUnavailable as err:
            if "mrg" not in reused:  # a re-run from a later stage copied the parent's /task
                rec(topics.TASK, lambda: encode.task_msg(request, TASK_IOU), ts)
            finish("not available", f"{err}; nothing was run or faked")
            return
        rec.writer.write_metadata("method", {"name": method.name, "variant": method.variant, "checkpoint": method.checkpoint,
                                             "affordance": method.affordance_method})
        if "mrg" in reused:  # recorded by reuse.restore, with recognition
            graph, recog = reuse.graph, reuse.recognition
            del remaining[:2]
        else:
            graph = method.build_mrg(cap)
            rec(topics.MRG_GRAPH, lambda: encode.graph_msg(graph, variant=method.variant), ts)
            loaded_note = f"; models loaded in {self.load_wall:.2f} s before the episode" if self.loaded is not None else ""
            rec.event(remaining.pop(0), "ok", ts, ts, time.perf_counter() - t0,
                      f"{len(graph.nodes)} nodes, {len(graph.edges)} edges{loaded_note}")

            # ---- recognition
            t0 = time.perf_counter()
            recog = recognise(graph, request)
            rec(topics.TASK, lambda: encode.recognised_task_msg(request, recog), ts)
            rec.event(remaining.pop(0), "ok" if recog.recognised else "failed", ts, ts, time.perf_counter() - t0, recog.message)
        if not recog.recognised:
            end_early(Outcome(scene.task.relation, False, False, failure_reason="not recognised", message=recog.message),
                      "the task was not recognised")
            return

        # ---- affordance
        t0 = time.perf_counter()
        if "affordance" in reused:  # recorded by reuse.restore; the points from its recorded masks
            points = reuse.affordance_points(cap, self.point_choice)
            remaining.pop(0)
        else:
            try:
                points = observe(method, cap, scene.task.relation, recog.subject_box, recog.object_box, self.point_choice)
            except AffordanceError as err:
                rec.event(remaining.pop(0), "failed", ts, ts, time.perf_counter() - t0, str(err))
                end_early(Outcome(scene.task.relation, True, False, failure_reason="unreachable", message=f"no grasp or effect point: {err}"),
                          "no affordance points")
                return
            rec(topics.AFFORDANCE, lambda: encode.affordance_msg(points, scene.task, method.affordance_method, method.checkpoint), ts)
            rec.event(remaining.pop(0), "ok", ts, ts, time.perf_counter() - t0,
                      f"grasp {points.grasped} at {np.round(points.grasp_point, 3).tolist()}, effect on {points.effect_part}")

        # ---- motion
        t0 = time.perf_counter()
        obstacles = observed_obstacles(graph, recog, cap, points)
        plan = plan_motion(points, world.robot.qpos(), obstacles)
        tol = PlanTolerance()
        rec(topics.MOTION_PLAN, lambda: encode.motion_plan_msg(plan, tol.position_m, tol.angle_rad), ts)
        # the obstacles the plan was checked against (metadata: /motion/plan's schema is unchanged)
        rec.writer.write_metadata("motion_obstacles", {"obstacles": [o.as_dict() for o in obstacles],
                                                       "warning": plan.obstacle_warning})
        rec.event(remaining.pop(0), "ok" if plan.reachable else "failed", ts, ts, time.perf_counter() - t0,
                  (plan.error or f"{plan.primitive} ({plan.variant}), {len(plan.waypoints)} waypoints, {plan.trajectory.duration_s:.1f} s")
                  + f"; {len(obstacles)} obstacles" + (f" ({plan.obstacle_warning})" if plan.obstacle_warning else ""))
        if not plan.reachable:
            end_early(Outcome(scene.task.relation, True, False, failure_reason="unreachable", message=plan.error),
                      "the motion was unreachable")
            return

        # ---- execute
        t0 = time.perf_counter()
        held = scene.objects[scene.task.object if points.grasped == "object" else scene.task.subject].name
        counter = {"n": 0}

        def on_sample(sample: StateSample) -> None:
            names, q, qd = world.robot.joint_state()
            rec(topics.JOINT_STATES, lambda: encode.joint_states_msg(sample.t_ns, names, q, qd, world.robot.gripper_opening()), sample.t_ns)
            rec(topics.SIM_STATE, lambda: encode.sim_state_msg(sample, world.bead_owner), sample.t_ns)
            rec.frame(world)
            counter["n"] += 1
            if counter["n"] % CAMERA_EVERY_SAMPLES == 0:
                rec.camera(sense(world))

        ex = execute(world, plan.trajectory, held, on_sample=on_sample)  # type: ignore[arg-type]
        t_end = world.time_ns
        rec.event(remaining.pop(0), "failed" if ex.failure else "ok", ts, t_end, time.perf_counter() - t0,
                  f"{ex.sim_s:.1f} s sim; {ex.message}")

        # ---- outcome
        t0 = time.perf_counter()
        relation = scene.task.relation
        measurements = measure(relation, scene.task, scene.objects, ex.trace)
        success, failed = self.criteria.decide(relation, measurements)
        reason = "" if success else (ex.failure or "predicate not met")
        message = "success" if success else "; ".join(filter(None, [ex.message if ex.failure else "", ", ".join(failed)]))
        self._outcome(Outcome(relation, True, success, measurements, self.criteria.thresholds[relation], reason, message), t_end)
        rec.event(remaining.pop(0), "ok", t_end, t_end, time.perf_counter() - t0, message)

    def _capture(self, scene: Scene):
        """Build the world, let it settle (recording /tf at 50 Hz), render, record the capture."""
        rec, spec = self.rec, self.spec
        t0 = time.perf_counter()
        rng, cam_pose = capture_stream(spec)
        world = World(scene, cam_pose, self.physics)
        t_built = time.perf_counter()
        rec(topics.TF, lambda: foxglove.frame_transforms(0, [(WORLD_FRAME, CAMERA_FRAME, cam_pose)]), 0)
        rec.frame(world)
        self.settle = settle = world.settle(on_tick=lambda: rec.frame(world))
        t_settled = time.perf_counter()
        cap, gt = capture(world, rng, depth_noise=spec.camera.depth_noise)
        t_rendered = time.perf_counter()
        ts = cap.stamp_ns
        rec(topics.CAMERA_CALIBRATION, lambda: foxglove.camera_calibration(ts, CAMERA_FRAME, cap.intrinsics), ts)
        rec.camera(cap)
        rec(topics.SCENE, lambda: encode.scene_msg(scene, world.object_poses()), ts)
        rec(topics.GT_MRG, lambda: encode.graph_msg(gt_graph(gt)), ts)
        msg = (
            f"settled in {settle.sim_s:.2f} s sim (max motion {settle.max_motion_m * 1000:.2f} mm over the last "
            f"{settle.window_s} s); wall: build {t_built - t0:.2f} s, settle {t_settled - t_built:.2f} s, "
            f"render {t_rendered - t_settled:.2f} s"
        )
        hidden = [o.name for o in scene.objects if o.index not in gt.boxes]
        if hidden:
            msg += f"; not visible: {', '.join(hidden)}"
        rec.event("capture", "ok" if settle.settled else "failed", 0, ts, time.perf_counter() - t0, msg)
        self.world = world
        return cap, gt, world

    def _outcome(self, outcome: Outcome, t_ns: int) -> None:
        self.outcome = outcome
        self.rec(topics.OUTCOME, lambda: encode.outcome_msg(outcome), t_ns)


def run_episode(
    spec: SceneSpec,
    method: str,
    out: Path,
    progress: ProgressFn | None = None,
    physics: PhysicsConfig = PhysicsConfig(),
    criteria: Criteria | None = None,
    variant: str | None = None,
    checkpoint: str | None = None,
    reuse=None,
    point_choice: str = "centroid",
) -> EpisodeResult:
    """Run one episode of ``spec`` with ``method`` and write it to ``out`` (``.mcap``).

    ``reuse`` (:class:`mrg_pipeline.bench.restage.Reuse`): re-run from a stage of a recorded
    episode, its earlier stages copied and its parent named in the ``episode`` record.
    ``point_choice``: the grasp point's "middle" of the affordance stage (:data:`POINT_CHOICES`;
    the paper's centroid by default), recorded in the ``episode`` record."""
    from mrg_pipeline.errors import UnknownNameError

    if method not in METHODS:
        raise UnknownNameError(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    if point_choice not in POINT_CHOICES:
        raise UnknownNameError(f"unknown point choice {point_choice!r} (known: {', '.join(POINT_CHOICES)})")
    t_start = time.perf_counter()
    criteria = criteria or load_criteria()
    scene = instantiate(spec)  # validation errors surface here, before any file exists
    scene_wall = time.perf_counter() - t_start
    loaded = None
    t_load = time.perf_counter()
    if method != "oracle":  # the oracle needs the capture's GT; the others load now (their hashes are recorded)
        try:
            loaded = make_method(method, ground_truth=None, variant=variant, checkpoint=checkpoint)
        except MethodUnavailable:
            pass  # recorded as "not available" by the mrg stage
    load_wall = time.perf_counter() - t_load
    info = EpisodeInfo(episode_id=out.stem, scene=spec.name, split=spec.split, method=method, seed=spec.seed,
                       parent_id=reuse.parent_id if reuse is not None else "",
                       checkpoints=method_checkpoints(loaded) if loaded is not None else {})
    meta = {
        "episode_id": info.episode_id,
        "parent_id": info.parent_id,
        "scene": info.scene,
        "split": info.split,
        "method": info.method,
        "seed": str(info.seed),
        "task": str(scene.task),
        "package_version": __version__,
        "git_revision": git_revision(),
        "machine": machine(),
        "checkpoints": dict(info.checkpoints),
        "point_choice": point_choice,
        "criteria": criteria.source,
        "schema_version": topics.SCHEMA_VERSION,
        "physics": " ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in asdict(physics).items()),
    }
    if reuse is not None:
        meta.update(reuse.metadata)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = EpisodeWriter(out, meta)
    rec = _Recorder(writer, progress or (lambda stage, status, wall: None))
    episode = _Episode(spec, method, physics, criteria, rec, variant, checkpoint, reuse, loaded, point_choice, load_wall)
    with writer:
        episode.run(scene, scene_wall)
        o = episode.outcome
        writer.close(
            {
                "status": "finished",
                "stages_ok": ",".join(e.stage for e in rec.events if e.status == "ok"),
                "stages_not_available": ",".join(e.stage for e in rec.events if e.status == "not available"),
                "outcome": "not available" if o is None else ("success" if o.success else "failure"),
                "recognised": "" if o is None else str(o.recognised).lower(),
                "success": "" if o is None else str(o.success).lower(),
                "failure_reason": "" if o is None else o.failure_reason,
                "settled": str(episode.settle.settled).lower() if episode.settle else "",
                "sim_time_s": f"{episode.world.time_s:.3f}",
                "wall_time_s": f"{time.perf_counter() - t_start:.3f}",
                "recorder_wall_s": f"{rec.wall_s:.3f}",
            }
        )
    return EpisodeResult(
        path=out, info=info, stages=tuple(rec.events), settle=episode.settle, outcome=episode.outcome,
        recorder_wall_s=rec.wall_s, total_wall_s=time.perf_counter() - t_start, status="finished",
    )
