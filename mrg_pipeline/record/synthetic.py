"""A synthetic episode with every topic of DESIGN §8, for tests of the recorder, scorer and replay.

No simulator is involved: a tiny two-link primitive robot (:data:`TWO_LINK_URDF`) waves on
``/tf``, two box objects sit on the table, the camera looks down at them, and every ``mrg.*``
message is filled with plausible values. The content is deterministic for a given ``seed``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import cv2
import numpy as np

from mrg_pipeline.record import foxglove as fx
from mrg_pipeline.record import topics
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.writer import EpisodeWriter
from mrg_pipeline.types import CameraIntrinsics, Pose

#: A two-link arm of primitive shapes: base_link -joint1(z)-> link1 -joint2(y)-> link2.
TWO_LINK_URDF = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base_link">
    <visual><geometry><box size="0.10 0.10 0.05"/></geometry></visual>
  </link>
  <link name="link1">
    <visual><origin xyz="0 0 0.10"/><geometry><cylinder radius="0.02" length="0.20"/></geometry></visual>
  </link>
  <link name="link2">
    <visual><origin xyz="0 0 0.075"/><geometry><box size="0.03 0.03 0.15"/></geometry></visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/><origin xyz="0 0 0.025"/>
    <axis xyz="0 0 1"/><limit lower="-3.1" upper="3.1" effort="10" velocity="1"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0 0 0.20"/>
    <axis xyz="0 1 0"/><limit lower="-2.0" upper="2.0" effort="10" velocity="1"/>
  </joint>
</robot>
"""

WORLD_FRAME = "world"
CAMERA_FRAME = "camera"  # the OpenCV optical frame of the colour camera (x right, y down, z forward)
INTRINSICS = CameraIntrinsics(width=640, height=480, fx=615.0, fy=615.0, cx=320.0, cy=240.0)
#: World <- camera: 0.7 m behind and above the table's centre, looking down at 45°.
CAMERA_POSE = Pose((0.35, -0.45, 0.55), (0.3826834, -0.9238795, 0.0, 0.0))
STEP_NS = 20_000_000  # 50 Hz


@dataclass(frozen=True)
class SyntheticEpisode:
    """What :func:`write_synthetic_episode` wrote: the path and the message count per topic."""

    path: Path
    counts: Mapping[str, int]


def _quat_axis(axis: tuple[float, float, float], angle: float) -> tuple[float, float, float, float]:
    s = math.sin(angle / 2.0)
    return (math.cos(angle / 2.0), axis[0] * s, axis[1] * s, axis[2] * s)


def _pose_msg(pose: Pose) -> mrg_pb2.Pose:
    msg = mrg_pb2.Pose()
    msg.position.x, msg.position.y, msg.position.z = pose.p
    msg.orientation.w, msg.orientation.x, msg.orientation.y, msg.orientation.z = pose.q
    return msg


def _box(x0: float, y0: float, x1: float, y1: float) -> mrg_pb2.Box:
    return mrg_pb2.Box(x0=x0, y0=y0, x1=x1, y1=y1)


def _rgb(rng: np.random.Generator, frame: int) -> np.ndarray:
    yy, xx = np.mgrid[0:INTRINSICS.height, 0:INTRINSICS.width]
    img = np.stack([(xx + 7 * frame) % 256, (yy + 3 * frame) % 256, (xx + yy) % 256], axis=-1)
    img = img + rng.integers(0, 24, img.shape)
    img[150:330, 180:300] = (200, 40, 40)  # a red "cup"
    img[200:300, 380:520] = (40, 160, 60)  # a green "bowl"
    return img.clip(0, 255).astype(np.uint8)


def _depth(rng: np.random.Generator) -> np.ndarray:
    yy = np.mgrid[0:INTRINSICS.height, 0:INTRINSICS.width][0]
    depth = 0.55 + 0.4 * yy / INTRINSICS.height + rng.normal(0.0, 0.002, yy.shape)
    depth[:8, :] = 0.0  # no reading
    return depth.astype(np.float32)


def _scene(seed: int) -> mrg_pb2.Scene:
    scene = mrg_pb2.Scene(
        spec_yaml="name: synthetic\nsplit: seen\nobjects: [cup, bowl]\ntask: auto\n",
        name="synthetic",
        split="seen",
        seed=seed,
        relation_rules_version="1",
    )
    for index, (name, category, x) in enumerate((("cup_0", "cup", 0.30), ("bowl_1", "bowl", 0.45))):
        obj = scene.objects.add(
            index=index, name=name, category=category, kind="tool", split="seen",
            footprint_radius=0.04 + 0.03 * index, height=0.09 - 0.03 * index, mass_kg=0.2,
            bead_count=30 if index == 0 else 0,
        )
        obj.params["radius"] = obj.footprint_radius
        obj.text_params["material"] = "ceramic"
        obj.pose.CopyFrom(_pose_msg(Pose((x, 0.1, 0.0))))
        obj.interior.shape = "cylinder"
        obj.interior.radius = obj.footprint_radius - 0.005
        obj.interior.depth = obj.height - 0.01
        obj.parts.add(name="body", affordance="wrap-grasp")
        obj.parts.add(name="interior", affordance="contain")
    scene.task.CopyFrom(mrg_pb2.Triplet(subject=0, relation=2, relation_name="pour", object=1))
    return scene


def _graph(method: str) -> mrg_pb2.Graph:
    graph = mrg_pb2.Graph(method=method, checkpoint="" if method == "gt" else "sha256:00ff", threshold=0.3)
    graph.nodes.add(box=_box(180, 150, 299, 329), score=1.0 if method == "gt" else 0.93,
                    object_index=0 if method == "gt" else -1)
    graph.nodes.add(box=_box(380, 200, 519, 299), score=1.0 if method == "gt" else 0.88,
                    object_index=1 if method == "gt" else -1)
    graph.edges.add(subject=0, object=1, relation=2, relation_name="pour", score=0.81, rank=0)
    graph.edges.add(subject=0, object=1, relation=4, relation_name="contain", score=0.12, rank=1)
    return graph


def _affordance() -> mrg_pb2.Affordance:
    msg = mrg_pb2.Affordance(labels=["background", "grasp", "wrap-grasp", "contain"], method="affnet")
    mask = np.zeros((180, 120), np.uint8)
    mask[20:160, 10:110] = 2
    ok, png = cv2.imencode(".png", mask)
    assert ok
    subject = msg.objects.add(object_index=0, role="subject", box=_box(180, 150, 299, 329),
                              mask_png=png.tobytes())
    subject.grasp_point_px.x, subject.grasp_point_px.y = 240.0, 240.0
    subject.grasp_point.x, subject.grasp_point.y, subject.grasp_point.z = 0.30, 0.10, 0.05
    subject.grasp_axis.z = 1.0
    obj = msg.objects.add(object_index=1, role="object", box=_box(380, 200, 519, 299), mask_ref="mask/1")
    obj.effect_point_px.x, obj.effect_point_px.y = 450.0, 250.0
    obj.effect_point.x, obj.effect_point.y, obj.effect_point.z = 0.45, 0.10, 0.04
    obj.effect_part = "contain"
    return msg


def _plan(steps: int) -> mrg_pb2.MotionPlan:
    plan = mrg_pb2.MotionPlan(primitive="pour", joint_names=["joint1", "joint2"], reachable=True,
                              position_tolerance_m=0.005, angle_tolerance_rad=0.05)
    for name in ("pregrasp", "grasp", "lift", "tilt"):
        plan.waypoints.add(name=name, target=_pose_msg(Pose((0.3, 0.1, 0.2))),
                           reached=_pose_msg(Pose((0.3, 0.1, 0.2005))), position_error_m=0.0005,
                           angle_error_rad=0.001, joints=[0.1, 0.2], reached_ok=True)
    for i in range(steps):
        plan.trajectory.times_ns.append(i * STEP_NS)
        plan.trajectory.positions.extend([0.02 * i, 0.01 * i])
    return plan


def write_synthetic_episode(
    path: str | os.PathLike[str],
    *,
    steps: int = 100,
    image_every: int = 25,
    seed: int = 0,
    info: Mapping[str, Any] | None = None,
) -> SyntheticEpisode:
    """Write a synthetic episode of ``steps`` 50 Hz steps (one /tf, /robot/joint_states and
    /sim/state message each) and a colour + depth frame every ``image_every`` steps."""
    rng = np.random.default_rng(seed)
    counts: dict[str, int] = {}

    meta = {"episode_id": f"synthetic-{seed}", "parent_id": "", "scene": "synthetic", "split": "seen",
            "method": "arnet", "seed": seed, "git_revision": "synthetic"}
    meta.update(info or {})
    writer = EpisodeWriter(path, meta)

    def put(topic: str, msg: Any, t_ns: int) -> None:
        writer.write_proto(topic, msg, t_ns)
        counts[topic] = counts.get(topic, 0) + 1

    def stage(name: str, start: int, end: int) -> None:
        put(topics.STAGE, mrg_pb2.StageEvent(stage=name, status="ok", start_ns=start, end_ns=end,
                                             wall_s=0.01), end)

    writer.write_robot_description(TWO_LINK_URDF, 0)
    counts[topics.ROBOT_DESCRIPTION] = 1
    put(topics.SCENE, _scene(seed), 0)
    stage("scene", 0, 0)
    put(topics.TF, fx.frame_transforms(0, [(WORLD_FRAME, "base_link", Pose()),
                                           (WORLD_FRAME, CAMERA_FRAME, CAMERA_POSE)]), 0)
    put(topics.CAMERA_CALIBRATION, fx.camera_calibration(0, CAMERA_FRAME, INTRINSICS), 0)
    put(topics.GT_MRG, _graph("gt"), 0)
    put(topics.MRG_GRAPH, _graph("arnet"), 0)
    put(topics.TASK, mrg_pb2.Task(relation=2, relation_name="pour", subject=0, object=1,
                                  subject_box=_box(180, 150, 299, 329), object_box=_box(380, 200, 519, 299),
                                  recognised=True, matched_edge=0, matched_score=0.81, iou_threshold=0.5), 0)
    put(topics.AFFORDANCE, _affordance(), 0)
    put(topics.MOTION_PLAN, _plan(steps), 0)
    for name in ("capture", "mrg", "recognition", "affordance", "motion"):
        stage(name, 0, 0)
    for i in range(steps):
        t = i * STEP_NS
        a1, a2 = 0.02 * i, 0.01 * i
        put(topics.TF, fx.frame_transforms(t, [
            ("base_link", "link1", Pose((0.0, 0.0, 0.025), _quat_axis((0.0, 0.0, 1.0), a1))),
            ("link1", "link2", Pose((0.0, 0.0, 0.20), _quat_axis((0.0, 1.0, 0.0), a2))),
            (WORLD_FRAME, "cup_0", Pose((0.30, 0.10, 0.001 * i))),
            (WORLD_FRAME, "bowl_1", Pose((0.45, 0.10, 0.0))),
        ]), t)
        put(topics.JOINT_STATES, mrg_pb2.JointStates(stamp_ns=t, names=["joint1", "joint2"],
                                                     positions=[a1, a2], velocities=[1.0, 0.5],
                                                     efforts=[0.1, 0.2], gripper_opening_m=0.04), t)
        state = mrg_pb2.SimState(stamp_ns=t)
        state.objects.add(name="cup_0", pose=_pose_msg(Pose((0.30, 0.10, 0.001 * i))))
        state.objects.add(name="bowl_1", pose=_pose_msg(Pose((0.45, 0.10, 0.0))))
        state.bead_positions.extend(rng.normal(0.3, 0.01, 3 * 30).tolist())
        state.bead_owners.extend([0] * 30)
        put(topics.SIM_STATE, state, t)
        if i % image_every == 0:
            put(topics.CAMERA_COLOR, fx.compressed_image(t, CAMERA_FRAME, _rgb(rng, i)), t)
            put(topics.CAMERA_DEPTH, fx.depth_image(t, CAMERA_FRAME, _depth(rng)), t)
    end = max(steps - 1, 0) * STEP_NS
    stage("execute", 0, end)
    outcome = mrg_pb2.Outcome(recognised=True, success=True, relation=2, relation_name="pour")
    outcome.measurements["fraction_inside"] = 0.8
    outcome.thresholds["fraction_inside"] = 0.5
    put(topics.OUTCOME, outcome, end)
    stage("outcome", end, end)
    final = writer.close({"status": "finished", "success": True})
    return SyntheticEpisode(final, counts)
