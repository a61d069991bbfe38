"""Re-running an episode from a stage of a recorded one (DESIGN §2, ``--from-episode``).

``rerun_episode(OLD, stage, NEW)`` writes a new episode whose stages before ``stage`` are the
parent's, copied from OLD, and whose later stages run again (with another method checkpoint,
say). Stages: ``mrg`` (reuse scene and capture), ``affordance`` (also reuse the MRG and the
recognition; the method must be the parent's, since its MRG is kept), ``motion`` (also reuse
the affordance stage's recorded part masks).

What is reused, and how:

* **the capture, bit for bit**: OLD's ``/camera/color``, ``/camera/depth`` and
  ``/camera/calibration`` messages of the capture, ``/robot_description``, the ``/tf`` of the
  settling phase, ``/scene`` and ``/gt/mrg`` are copied into the new file unchanged (a test
  compares the bytes). What the method is handed: the rebuilt world is rendered again (for
  the GT masks); when that render encodes to exactly OLD's recorded colour and depth bytes, the
  method gets the render's arrays, which are then exactly what the parent's method saw;
  otherwise (another machine's renderer, say) it gets the recording decoded (JPEG colour,
  millimetre depth as metres), and a learned method's MRG may differ slightly from the
  parent's. The capture stage's message says which it was.
* **the initial simulation state**: the world is rebuilt from the recorded scene spec and
  seed (``/scene``) and settled as the parent's was; every object's pose must then agree with
  the settled pose recorded in ``/scene`` within :data:`POSE_TOL_M` / :data:`POSE_TOL_RAD`, and
  objects and beads with OLD's first ``/sim/state`` sample (taken 10 physics steps after the
  capture) within :data:`STATE_TOL_M`, and the sim clock must be at the capture's stamp;
  otherwise it is a one-line error and no file is written. The GT boxes of a fresh render of
  the rebuilt world must equal the recorded ``/gt/mrg`` boxes; its GT instance and part masks
  (not recorded in the file) serve the oracle and the GT-part affordance stage.
* **the stages before**: their ``/stage`` events are recorded again with status ``reused``,
  their original status, wall time and message kept in the event's message. From ``motion``,
  the affordance stage's part masks are the recorded ones; its grasp and effect points are
  recomputed from them and the reused capture (the recorded message does not hold every
  quantity the primitives use) and must agree with the recorded points within
  :data:`POINT_TOL_M`.
* **the point choice** of the affordance stage (the ``episode`` record's ``point_choice``;
  ``centroid`` for files recorded before it was recorded) is the parent's unless another is
  given; from ``motion`` the recorded points are kept, so another one is an error.
* **the parent**: the new ``episode`` record holds ``parent_id`` (OLD's episode id),
  ``parent_path``, ``parent_sha256`` (of OLD's bytes) and ``from_stage``.

An episode file whose images were downscaled (the sample archive's) cannot be re-run: its
capture is not the one the calibration describes. That is a one-line error too.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import cv2
import numpy as np
import yaml

from mrg_pipeline.errors import MrgError, RecordingError
from mrg_pipeline.record import topics
from mrg_pipeline.record.foxglove import depth_from_raw, ros2_string_from_cdr
from mrg_pipeline.types import Box, Capture, CameraIntrinsics, GroundTruth, Pose, Recognition

FROM_STAGES: tuple[str, ...] = ("mrg", "affordance", "motion")
#: The runner's stages after capture that each choice copies from the parent.
REUSED_AFTER_CAPTURE: dict[str, tuple[str, ...]] = {
    "mrg": (),
    "affordance": ("mrg", "recognition"),
    "motion": ("mrg", "recognition", "affordance"),
}
REUSED = "reused"
POSE_TOL_M = 5e-4
POSE_TOL_RAD = 1e-2
STATE_TOL_M = 2e-3
POINT_TOL_M = 5e-3
CAMERA_FRAME = "camera_color_optical_frame"


class RestageError(MrgError):
    """OLD cannot be re-run from the asked stage (one line, names the file)."""


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def check_stage(stage: str) -> str:
    if stage not in FROM_STAGES:
        raise RestageError(f"--from-stage {stage!r}: expected one of {', '.join(FROM_STAGES)}")
    return stage


def _pose(msg: Any) -> Pose:
    p, q = msg.position, msg.orientation
    return Pose((p.x, p.y, p.z), (q.w, q.x, q.y, q.z))


def _box(msg: Any) -> Box:
    return Box(msg.x0, msg.y0, msg.x1, msg.y1)


def _angle(a: Pose, b: Pose) -> float:
    d = abs(float(np.dot(np.asarray(a.q), np.asarray(b.q))))
    return 2.0 * float(np.arccos(min(1.0, d)))


@dataclass
class Parent:
    """What a re-run takes from OLD."""

    path: Path
    sha256: str
    episode: dict[str, str]
    spec_yaml: str
    settled: dict[str, Pose]
    capture_ns: int
    copied: list[Any] = field(default_factory=list)  # EpisodeMessage of the copied stages, log order
    events: dict[str, Any] = field(default_factory=dict)  # stage -> recorded mrg.StageEvent
    color: Any = None
    depth: Any = None
    calibration: Any = None
    camera_pose: Pose | None = None
    gt_boxes: dict[int, Box] = field(default_factory=dict)
    graph: Any = None  # mrg.Graph
    task: Any = None  # mrg.Task (after recognition)
    affordance: Any = None  # mrg.Affordance
    first_state: Any = None  # the first mrg.SimState, or None


def read_parent(path: Path, stage: str, method: str | None = None) -> Parent:
    """Read and check OLD for a re-run from ``stage``; every problem is one line naming OLD."""
    from mrg_pipeline.record.reader import EpisodeReader

    check_stage(stage)
    path = Path(path)
    reader = EpisodeReader(path)  # RecordingError: missing, not MCAP, another tool's MCAP
    name = path.name
    if reader.partial:
        raise RestageError(f"{path}: a partial episode ({reader.problem}); re-run only from a complete file")
    ep = reader.episode
    if ep.get("downscale"):
        raise RestageError(f"{path}: its images were downscaled ({ep['downscale']}), so its capture is not the "
                           "one its calibration describes; re-run from a full recording")
    reused = ("scene", "capture", *REUSED_AFTER_CAPTURE[stage])
    if method is not None and stage != "mrg" and method != ep.get("method"):
        raise RestageError(f"{path}: from --from-stage {stage} the parent's MRG is kept, so the method must be "
                           f"its own ({ep.get('method')!r}), not {method!r}; use --from-stage mrg")
    events: dict[str, Any] = {}
    wanted = {topics.STAGE, topics.ROBOT_DESCRIPTION, topics.TF, topics.CAMERA_CALIBRATION, topics.CAMERA_COLOR,
              topics.CAMERA_DEPTH, topics.SCENE, topics.GT_MRG, topics.MRG_GRAPH, topics.TASK, topics.AFFORDANCE,
              topics.SIM_STATE}
    try:
        messages = list(reader.messages(wanted))
    except RecordingError as err:
        raise RestageError(f"{path}: cannot be read to the end ({err})") from None
    for m in messages:
        if m.topic == topics.STAGE and m.message.stage not in events:
            events[m.message.stage] = m.message
    for st in reused:
        ev = events.get(st)
        if ev is None or ev.status not in ("ok", REUSED) or (st == "recognition" and ev.status != "ok"):
            got = "not recorded" if ev is None else f"recorded as {ev.status!r}"
            raise RestageError(f"{path}: its {st} stage is {got}, so it cannot be reused for --from-stage {stage}")
    first = {t: next((m for m in messages if m.topic == t), None)
             for t in (topics.CAMERA_CALIBRATION, topics.SCENE, topics.GT_MRG)}
    missing = [t for t, m in first.items() if m is None]
    if missing:
        raise RestageError(f"{path}: no {missing[0]} message; not a recording of a capture")
    capture_ns = first[topics.CAMERA_CALIBRATION].log_time_ns
    scene_msg = first[topics.SCENE].message
    parent = Parent(path, file_sha256(path), ep, scene_msg.spec_yaml,
                    {o.name: _pose(o.pose) for o in scene_msg.objects}, capture_ns, events=events)
    copy_topics = {topics.ROBOT_DESCRIPTION, topics.CAMERA_CALIBRATION, topics.SCENE, topics.GT_MRG}
    if stage != "mrg":
        copy_topics |= {topics.MRG_GRAPH, topics.TASK}
    if stage == "motion":
        copy_topics.add(topics.AFFORDANCE)
    for m in messages:
        if m.topic == topics.TF and m.log_time_ns <= capture_ns:
            parent.copied.append(m)
        elif m.topic in (topics.CAMERA_COLOR, topics.CAMERA_DEPTH) and m.log_time_ns == capture_ns:
            if m.topic == topics.CAMERA_COLOR and parent.color is None:
                parent.color = m.message
                parent.copied.append(m)
            elif m.topic == topics.CAMERA_DEPTH and parent.depth is None:
                parent.depth = m.message
                parent.copied.append(m)
        elif m.topic in copy_topics and not any(c.topic == m.topic for c in parent.copied):
            parent.copied.append(m)
        if m.topic == topics.SIM_STATE and parent.first_state is None:
            parent.first_state = m.message
        if m.topic == topics.TF and m.log_time_ns == 0 and parent.camera_pose is None:
            for tr in m.message.transforms:
                if tr.child_frame_id == CAMERA_FRAME:
                    t, r = tr.translation, tr.rotation
                    parent.camera_pose = Pose((t.x, t.y, t.z), (r.w, r.x, r.y, r.z))
    by_topic = {m.topic: m.message for m in parent.copied}
    parent.calibration = by_topic[topics.CAMERA_CALIBRATION]
    parent.graph, parent.task, parent.affordance = (by_topic.get(topics.MRG_GRAPH), by_topic.get(topics.TASK),
                                                    by_topic.get(topics.AFFORDANCE))
    if parent.color is None or parent.depth is None or parent.camera_pose is None:
        raise RestageError(f"{name}: the capture's colour, depth or camera pose is not recorded")
    cal = parent.calibration
    if (parent.depth.width, parent.depth.height) != (cal.width, cal.height):
        raise RestageError(f"{path}: its depth image is {parent.depth.width}x{parent.depth.height}, its calibration "
                           f"{cal.width}x{cal.height}; re-run from a full recording")
    for n in by_topic[topics.GT_MRG].nodes:
        if n.object_index >= 0:
            parent.gt_boxes[n.object_index] = _box(n.box)
    if stage != "mrg" and (parent.graph is None or parent.task is None):
        raise RestageError(f"{path}: no recorded MRG or task to reuse for --from-stage {stage}")
    if stage == "motion" and parent.affordance is None:
        raise RestageError(f"{path}: no recorded affordance result to reuse for --from-stage motion")
    return parent


def recorded_capture(parent: Parent, rendered: Capture | None = None) -> tuple[Capture, str]:
    """The capture the method sees, and which one it is: the rebuilt world's render when its
    encodings equal OLD's recorded colour and depth messages byte for byte (then it is exactly
    what the parent's method saw), else OLD's recording decoded (colour from JPEG, depth in
    metres)."""
    from mrg_pipeline.record.foxglove import compressed_image, depth_image

    if rendered is not None:
        fmt = parent.color.format if parent.color.format in ("jpeg", "png") else "jpeg"
        same = (compressed_image(parent.capture_ns, CAMERA_FRAME, rendered.rgb, fmt).data == parent.color.data
                and depth_image(parent.capture_ns, CAMERA_FRAME, rendered.depth).data == parent.depth.data)
        if same:
            return rendered, "the rebuilt world's render, whose encoding equals the recorded images byte for byte"
    bgr = cv2.imdecode(np.frombuffer(parent.color.data, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise RestageError(f"{parent.path}: its /camera/color image does not decode")
    cal = parent.calibration
    if bgr.shape[:2] != (cal.height, cal.width):
        raise RestageError(f"{parent.path}: its colour image is {bgr.shape[1]}x{bgr.shape[0]}, its calibration "
                           f"{cal.width}x{cal.height}; re-run from a full recording")
    k = list(cal.K)
    intr = CameraIntrinsics(int(cal.width), int(cal.height), k[0], k[4], k[2], k[5])
    cap = Capture(np.ascontiguousarray(bgr[:, :, ::-1]), depth_from_raw(parent.depth), intr, parent.camera_pose,
                  parent.capture_ns)
    return cap, "the recorded images, decoded (the rebuilt render differs from them)"


@dataclass
class Rebuilt:
    world: Any
    settle: Any
    gt: GroundTruth
    check: str  # what the state check measured
    rendered: Capture | None = None
    wall_s: float = 0.0


def rebuild_world(parent: Parent, scene: Any, physics: Any) -> Rebuilt:
    """The parent's world, rebuilt and settled; checked against the recording (or an error)."""
    from mrg_pipeline.episode import capture_stream
    from mrg_pipeline.sim.world import World
    from mrg_pipeline.stages.capture import capture

    t0 = time.perf_counter()
    spec = scene.spec
    rng, cam_pose = capture_stream(spec)
    world = World(scene, cam_pose, physics)
    settle = world.settle()
    where = f"{parent.path}: the rebuilt world"
    if world.time_ns != parent.capture_ns:
        raise RestageError(f"{where} settled at {world.time_ns / 1e9:.3f} s, the recording captured at "
                           f"{parent.capture_ns / 1e9:.3f} s (another physics setup?)")
    poses = world.object_poses()
    dp, da = 0.0, 0.0
    for name, rec in parent.settled.items():
        if name not in poses:
            raise RestageError(f"{where} has no object {name!r}")
        dp = max(dp, float(np.linalg.norm(np.subtract(poses[name].p, rec.p))))
        da = max(da, _angle(poses[name], rec))
    if dp > POSE_TOL_M or da > POSE_TOL_RAD:
        raise RestageError(f"{where} does not match the recorded initial state: object poses differ by up to "
                           f"{dp * 1000:.3f} mm / {np.degrees(da):.3f} deg (tolerance {POSE_TOL_M * 1000:g} mm / "
                           f"{np.degrees(POSE_TOL_RAD):.2f} deg)")
    check = f"object poses within {dp * 1000:.4f} mm / {np.degrees(da):.4f} deg of the recorded settled ones"
    if parent.first_state is not None:
        ds = 0.0
        for o in parent.first_state.objects:
            if o.name in poses:
                ds = max(ds, float(np.linalg.norm(np.subtract(poses[o.name].p, _pose(o.pose).p))))
        beads = np.asarray(parent.first_state.bead_positions, float).reshape(-1, 3)
        ours = world.bead_positions()
        if len(beads) and len(beads) == len(ours):
            ds = max(ds, float(np.max(np.linalg.norm(ours - beads, axis=1))))
        if ds > STATE_TOL_M:
            raise RestageError(f"{where} does not match the recording's first /sim/state: objects or beads differ by "
                               f"up to {ds * 1000:.2f} mm (tolerance {STATE_TOL_M * 1000:g} mm)")
        check += f"; objects and beads within {ds * 1000:.3f} mm of the first /sim/state"
    dcam = float(np.linalg.norm(np.subtract(cam_pose.p, parent.camera_pose.p)))  # type: ignore[union-attr]
    if dcam > POSE_TOL_M:
        raise RestageError(f"{where}'s camera is {dcam * 1000:.3f} mm from the recorded camera pose")
    rendered, gt = capture(world, rng, depth_noise=spec.camera.depth_noise)  # for the GT masks
    if dict(gt.boxes) != parent.gt_boxes:
        raise RestageError(f"{where} renders other GT boxes than the recorded /gt/mrg ones")
    return Rebuilt(world, settle, gt, check, rendered, time.perf_counter() - t0)


def recognition_of(task_msg: Any, message: str) -> Recognition:
    """The recorded recognition (``/task`` after recognition)."""
    if not task_msg.recognised:
        return Recognition(False, iou_threshold=task_msg.iou_threshold, message=message)
    return Recognition(True, int(task_msg.matched_edge), _box(task_msg.matched_subject_box),
                       _box(task_msg.matched_object_box), float(task_msg.matched_score), task_msg.iou_threshold, message)


def recorded_masks(aff_msg: Any) -> tuple[Any, Any]:
    """The recorded (subject, object) part masks of ``/affordance/result``."""
    from mrg_pipeline.stages.affordance import PartMask

    masks = {}
    for o in aff_msg.objects:
        labels = cv2.imdecode(np.frombuffer(o.mask_png, np.uint8), cv2.IMREAD_UNCHANGED)
        if labels is None:
            raise RestageError("a recorded affordance mask does not decode")
        masks[o.role] = PartMask(_box(o.box), labels.astype(np.uint8))
    return masks["subject"], masks["object"]


class Reuse:
    """Hands the runner (:class:`mrg_pipeline.episode._Episode`) the parent's stages."""

    def __init__(self, parent: Parent, stage: str, rebuilt: Rebuilt) -> None:
        self.parent, self.stage, self.rebuilt = parent, stage, rebuilt
        self.stages = REUSED_AFTER_CAPTURE[stage]
        self.parent_id = parent.episode.get("episode_id", "")
        self.metadata = {"parent_id": self.parent_id, "parent_path": str(parent.path.resolve()),
                         "parent_sha256": parent.sha256, "from_stage": stage}
        self.graph = None
        self.recognition = None
        if stage != "mrg":
            from mrg_pipeline.scoring.archive import graph_from_msg

            self.graph = graph_from_msg(parent.graph, f"{parent.path.name} /mrg/graph")
            self.recognition = recognition_of(parent.task, parent.events["recognition"].message)

    def restore(self, episode: Any, scene: Any) -> tuple[Capture, GroundTruth, Any]:
        """Record the parent's copied messages and stage events; the capture, GT and world."""
        t0 = time.perf_counter()
        rec, parent = episode.rec, self.parent
        for m in parent.copied:
            if m.topic == topics.ROBOT_DESCRIPTION:
                rec.writer.write_robot_description(ros2_string_from_cdr(m.message), m.log_time_ns)
            else:
                rec(m.topic, (lambda msg=m.message: msg), m.log_time_ns)
        cap, seen = recorded_capture(parent, self.rebuilt.rendered)
        episode.settle = self.rebuilt.settle
        wall = time.perf_counter() - t0 + self.rebuilt.wall_s
        for st in ("scene", "capture", *self.stages):
            ev = parent.events[st]
            note = f"reused from {parent.path.name} (recorded {ev.status}, {ev.wall_s:.2f} s): {ev.message}"
            if st == "capture":
                note += f"; world rebuilt from the recorded scene and seed: {self.rebuilt.check}; the method sees {seen}"
            rec.event(st, REUSED, int(ev.start_ns), int(ev.end_ns), wall if st == "capture" else 0.0, note)
        return cap, self.rebuilt.gt, self.rebuilt.world

    def affordance_points(self, cap: Capture, choice: str = "centroid") -> Any:
        """From ``motion``: the points of the recorded masks (checked against the recorded ones)."""
        from mrg_pipeline.stages.affordance import affordance_points

        subject, obj = recorded_masks(self.parent.affordance)
        relation = self.rebuilt.world.scene.task.relation
        points = affordance_points(relation, subject, obj, cap, choice)
        recorded = {o.role: o for o in self.parent.affordance.objects}
        grasp_role = points.grasped
        effect_role = "object" if grasp_role == "subject" else "subject"
        g, e = recorded[grasp_role].grasp_point, recorded[effect_role].effect_point
        dg = float(np.linalg.norm(np.subtract(points.grasp_point, (g.x, g.y, g.z))))
        de = float(np.linalg.norm(np.subtract(points.effect_point, (e.x, e.y, e.z))))
        if max(dg, de) > POINT_TOL_M:
            raise RestageError(f"{self.parent.path}: the points of its recorded affordance masks are {dg * 1000:.1f} mm "
                               f"(grasp) and {de * 1000:.1f} mm (effect) from its recorded points")
        return points


def rerun_episode(old: Path, stage: str, out: Path, method: str | None = None, variant: str | None = None,
                  checkpoint: str | None = None, progress: Callable[[str, str, float], None] | None = None,
                  point_choice: str | None = None):
    """Re-run OLD from ``stage`` into ``out``; see the module docstring. Returns the
    :class:`~mrg_pipeline.episode.EpisodeResult`. ``point_choice``: None keeps OLD's."""
    from mrg_pipeline.episode import run_episode
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.spec import parse_scene
    from mrg_pipeline.sim.world import PhysicsConfig

    parent = read_parent(old, stage, method)
    method = method or parent.episode.get("method", "")
    recorded_choice = parent.episode.get("point_choice") or "centroid"  # older files: the only choice then
    if stage == "motion" and point_choice is not None and point_choice != recorded_choice:
        raise RestageError(f"{old}: from --from-stage motion its recorded affordance points (point choice "
                           f"{recorded_choice!r}) are kept, so the point choice cannot be {point_choice!r}; "
                           "use --from-stage affordance")
    point_choice = point_choice or recorded_choice
    try:
        spec = parse_scene(yaml.safe_load(parent.spec_yaml), source=f"{old}:/scene")
    except yaml.YAMLError as err:
        raise RestageError(f"{old}: its recorded scene spec is not YAML ({err})") from None
    if str(spec.seed) != parent.episode.get("seed", str(spec.seed)):
        spec = spec.with_overrides(seed=int(parent.episode["seed"]))
    physics = PhysicsConfig()
    rebuilt = rebuild_world(parent, instantiate(spec), physics)
    reuse = Reuse(parent, stage, rebuilt)
    return run_episode(spec, method, Path(out), progress=progress, physics=physics, variant=variant,
                       checkpoint=checkpoint, reuse=reuse, point_choice=point_choice)
