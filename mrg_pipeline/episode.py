"""The episode runner: calls the stages in order, times them and records every output.

Stages (DESIGN §3): scene → capture → mrg → recognition → affordance → motion → execute →
outcome. A stage that this version does not implement yet is recorded honestly as a
``/stage`` event with status ``"not available"``; nothing is faked in its place.

Validation and scene instantiation happen before the episode file is opened, so a bad spec
leaves no file behind. Once the file is open, an exception or Ctrl-C closes it as a readable
file whose ``result`` record says ``interrupted`` (or ``failed``).
"""

from __future__ import annotations

import datetime as _dt
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from mrg_pipeline import __version__
from mrg_pipeline.methods import METHODS
from mrg_pipeline.record import encode, foxglove, topics
from mrg_pipeline.record.writer import EpisodeWriter
from mrg_pipeline.scene.instantiate import instantiate
from mrg_pipeline.scene.spec import SceneSpec
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.robot_description import build_urdf
from mrg_pipeline.sim.world import PhysicsConfig, SettleReport, World, pose_from_sapien
from mrg_pipeline.methods.oracle import gt_graph
from mrg_pipeline.stages.capture import capture
from mrg_pipeline.stages.recognition import TASK_IOU
from mrg_pipeline.types import Box, EpisodeInfo, Pose, StageEvent, TaskRequest

STAGES: tuple[str, ...] = ("scene", "capture", "mrg", "recognition", "affordance", "motion", "execute", "outcome")
WORLD_FRAME = "world"
CAMERA_FRAME = "camera_color_optical_frame"
NOT_AVAILABLE = "not implemented in mrg-pipeline {version} yet; nothing was run or faked"

ProgressFn = Callable[[str, str, float], None]  # (stage, status, wall seconds)


@dataclass(frozen=True)
class EpisodeResult:
    """What a finished run reports: where the file is and how each stage went."""

    path: Path
    info: EpisodeInfo
    stages: tuple[StageEvent, ...]
    settle: SettleReport | None
    recorder_wall_s: float
    total_wall_s: float
    status: str


@dataclass
class _Clock:
    """Wall-clock accounting of the recorder's share of an episode."""

    recorder_s: float = 0.0
    events: list[StageEvent] = field(default_factory=list)


def git_revision() -> str:
    """The source tree's git revision, or "" when not in a checkout."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"], cwd=Path(__file__).parent, capture_output=True, text=True, timeout=5
        )
        return out.stdout.strip() if out.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


def default_output(spec: SceneSpec, method: str) -> Path:
    """``episodes/runs/<scene>/<scene>_<method>_s<seed>_<UTC time>.mcap`` in the source tree."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")
    root = Path(__file__).resolve().parents[1] / "episodes" / "runs" / spec.name
    return root / f"{spec.name}_{method}_s{spec.seed}_{stamp}.mcap"


def _relative(parent: Pose, child: Pose) -> Pose:
    return Pose.from_matrix(np.linalg.inv(parent.matrix()) @ child.matrix())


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
            frames.append((parent, child, _relative(links[parent], pose)))
    frames.extend((WORLD_FRAME, name, pose) for name, pose in world.object_poses().items())
    return frames


def run_episode(
    spec: SceneSpec,
    method: str,
    out: Path,
    progress: ProgressFn | None = None,
    physics: PhysicsConfig = PhysicsConfig(),
) -> EpisodeResult:
    """Run one episode of ``spec`` and write it to ``out`` (``.mcap``). Returns its summary."""
    t_start = time.perf_counter()
    report = progress or (lambda stage, status, wall: None)
    clock = _Clock()

    t0 = time.perf_counter()
    scene = instantiate(spec)  # validation errors surface here, before any file exists
    scene_wall = time.perf_counter() - t0

    info = EpisodeInfo(
        episode_id=out.stem,
        scene=spec.name,
        split=spec.split,
        method=method,
        seed=spec.seed,
    )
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
        "checkpoints": "",
        "schema_version": topics.SCHEMA_VERSION,
        "physics": f"dt={physics.timestep:.6g}s pos_iters={physics.position_iterations} vel_iters={physics.velocity_iterations}",
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = EpisodeWriter(out, meta)
    settle: SettleReport | None = None
    with writer:

        def rec(topic: str, build: Callable[[], object], t_ns: int) -> None:
            """Build a message and write it; both count as the recorder's time."""
            t = time.perf_counter()
            writer.write_proto(topic, build(), t_ns)
            clock.recorder_s += time.perf_counter() - t

        def event(stage: str, status: str, start_ns: int, end_ns: int, wall: float, message: str = "") -> None:
            ev = StageEvent(stage, status, start_ns, end_ns, wall, message)
            clock.events.append(ev)
            rec(topics.STAGE, lambda: encode.stage_msg(ev), end_ns)
            report(stage, status, wall)

        t = time.perf_counter()
        writer.write_robot_description(build_urdf(), 0)
        clock.recorder_s += time.perf_counter() - t
        event("scene", "ok", 0, 0, scene_wall, f"{len(scene.objects)} objects, {len(scene.triplets)} GT triplets, task {scene.task}")

        # ---- capture: build the world, let it settle (recording /tf at 50 Hz), render
        t0 = time.perf_counter()
        rng = np.random.default_rng([spec.seed, 4])
        cam_pose = layout.camera_pose(rng, spec.camera.jitter_m, spec.camera.jitter_deg)
        world = World(scene, cam_pose, physics)
        t_built = time.perf_counter()
        rec(topics.TF, lambda: foxglove.frame_transforms(0, [(WORLD_FRAME, CAMERA_FRAME, cam_pose)]), 0)

        def tick() -> None:
            rec(topics.TF, lambda: foxglove.frame_transforms(world.time_ns, tf_frames(world)), world.time_ns)

        tick()
        settle = world.settle(on_tick=tick)
        t_settled = time.perf_counter()
        cap, gt = capture(world, rng, depth_noise=spec.camera.depth_noise)
        t_rendered = time.perf_counter()
        ts = cap.stamp_ns
        rec(topics.CAMERA_CALIBRATION, lambda: foxglove.camera_calibration(ts, CAMERA_FRAME, cap.intrinsics), ts)
        rec(topics.CAMERA_COLOR, lambda: foxglove.compressed_image(ts, CAMERA_FRAME, cap.rgb, "jpeg"), ts)
        rec(topics.CAMERA_DEPTH, lambda: foxglove.depth_image(ts, CAMERA_FRAME, cap.depth), ts)
        rec(topics.SCENE, lambda: encode.scene_msg(scene, world.object_poses()), ts)
        rec(topics.GT_MRG, lambda: encode.graph_msg(gt_graph(gt)), ts)
        empty = Box(0.0, 0.0, -1.0, -1.0)
        request = TaskRequest(scene.task, gt.boxes.get(scene.task.subject, empty), gt.boxes.get(scene.task.object, empty))
        rec(topics.TASK, lambda: encode.task_msg(request, TASK_IOU), ts)
        msg = (
            f"settled in {settle.sim_s:.2f} s sim (max motion {settle.max_motion_m * 1000:.2f} mm over the last "
            f"{settle.window_s} s); wall: build {t_built - t0:.2f} s, settle {t_settled - t_built:.2f} s, "
            f"render {t_rendered - t_settled:.2f} s"
        )
        hidden = [scene.objects[i].name for i in range(len(scene.objects)) if i not in gt.boxes]
        if hidden:
            msg += f"; not visible: {', '.join(hidden)}"
        event("capture", "ok" if settle.settled else "failed", 0, ts, time.perf_counter() - t0, msg)

        # ---- the stages of later versions
        for stage in STAGES[2:]:
            event(stage, "not available", ts, ts, 0.0, NOT_AVAILABLE.format(version=__version__))

        total = time.perf_counter() - t_start
        writer.close(
            {
                "status": "finished",
                "stages_ok": ",".join(e.stage for e in clock.events if e.status == "ok"),
                "stages_not_available": ",".join(e.stage for e in clock.events if e.status == "not available"),
                "outcome": "not available",
                "settled": str(settle.settled).lower(),
                "sim_time_s": f"{world.time_s:.3f}",
                "wall_time_s": f"{total:.3f}",
                "recorder_wall_s": f"{clock.recorder_s:.3f}",
            }
        )
    return EpisodeResult(
        path=out,
        info=info,
        stages=tuple(clock.events),
        settle=settle,
        recorder_wall_s=clock.recorder_s,
        total_wall_s=time.perf_counter() - t_start,
        status="finished",
    )
