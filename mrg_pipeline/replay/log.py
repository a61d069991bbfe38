"""Log an episode's messages to a Rerun recording (entity layout: :mod:`.entities`).

Every message is logged at its sim time (timeline ``sim_time``) and its stage (timeline
``stage``, see :mod:`.load`). The high-rate topics (``/tf``, joint states) are collected and
sent as columns at the end, which keeps a long episode's conversion to a few seconds.
Topics a file does not hold are skipped and listed in the ``/log/replay`` text log, as is a
partial file's problem and every object whose mesh could not be rebuilt.
"""

from __future__ import annotations

import os
import tempfile
import uuid
import xml.etree.ElementTree as ET
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import cv2
import numpy as np
import rerun as rr

from mrg_pipeline.record import topics
from mrg_pipeline.record.foxglove import ros2_string_from_cdr
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.reader import EpisodeMessage, EpisodeReader
from mrg_pipeline.replay import entities as E
from mrg_pipeline.replay import graph as G
from mrg_pipeline.replay.frames import FrameTree, pose_matrix
from mrg_pipeline.replay.load import EpisodeContext, open_episode
from mrg_pipeline.replay.meshes import fallback_box, object_meshes

#: Distance (m) at which the pinhole's image plane is drawn in the 3-D view.
IMAGE_PLANE_DISTANCE = 0.25
#: Pin graph nodes at their boxes' image positions (else Rerun's force layout places them).
FIXED_GRAPH_POSITIONS = False
#: The executed tool path is re-logged every this many /tf messages (and at the end).
TOOL_PATH_EVERY = 10

AFFORDANCE_COLORS: dict[str, tuple[int, int, int]] = {
    "grasp": (255, 200, 0), "wrap-grasp": (255, 120, 0), "contain": (40, 120, 255),
    "scoop": (0, 200, 200), "cut": (230, 30, 60), "pound": (160, 60, 200), "support": (120, 200, 60),
    "wipe": (200, 100, 200), "pour": (0, 160, 255),
}
STAGE_LEVELS = {"ok": "INFO", "not available": "WARN", "skipped": "DEBUG", "failed": "ERROR",
                "interrupted": "ERROR"}
OBJECT_PALETTE = [(230, 80, 80), (80, 170, 240), (90, 200, 110), (240, 190, 60), (180, 110, 220),
                  (240, 130, 190), (120, 210, 210), (200, 160, 110)]


@dataclass
class ReplayReport:
    """What one file's replay logged."""

    path: str
    recording_id: str
    label: str
    partial: bool
    problem: str
    messages: int = 0
    notes: list[str] = field(default_factory=list)
    missing_topics: list[str] = field(default_factory=list)


def recording_id_for(ctx: EpisodeContext) -> str:
    """A stable recording id per file: a UUID of the file's absolute path and episode id."""
    key = f"{os.path.abspath(ctx.path)}|{ctx.episode.get('episode_id', '')}"
    return str(uuid.uuid5(uuid.NAMESPACE_URL, key))


def make_recording(ctx: EpisodeContext) -> rr.RecordingStream:
    """A recording stream of application :data:`~.entities.APPLICATION_ID` for one episode."""
    rec = rr.RecordingStream(E.APPLICATION_ID, recording_id=recording_id_for(ctx))
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    return rec


def _affordance_color(label: str, index: int) -> tuple[int, int, int, int]:
    rgb = AFFORDANCE_COLORS.get(label)
    if rgb is None:
        rgb = OBJECT_PALETTE[index % len(OBJECT_PALETTE)]
    return (*rgb, 255)  # the image's opacity blends it


def _vec(v: Any) -> list[float]:
    return [float(v.x), float(v.y), float(v.z)]


def _urdf_links(urdf: str) -> tuple[list[str], dict[str, str]]:
    """Link names in file order and child → parent link, from the URDF text."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError:
        return [], {}
    links = [el.get("name", "") for el in root.findall("link")]
    parents = {}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            parents[child.get("link", "")] = parent.get("link", "")
    return links, parents


def tool_frame_of(urdf: str) -> str | None:
    """The tool frame of a URDF: ``tool_frame`` when it has one, else its deepest link."""
    links, parents = _urdf_links(urdf)
    if not links:
        return None
    if "tool_frame" in links:
        return "tool_frame"

    def depth(link: str) -> int:
        n, seen = 0, set()
        while link in parents and link not in seen:
            seen.add(link)
            link = parents[link]
            n += 1
        return n

    return max(links, key=depth)


class EpisodeLogger:
    """Turns the messages of one episode into Rerun data on ``rec``."""

    def __init__(self, rec: rr.RecordingStream, ctx: EpisodeContext, until_ns: int | None = None) -> None:
        self.rec = rec
        self.ctx = ctx
        #: Replay only up to this sim time (ns): later messages, and the parts of the plan
        #: (trajectory, IK residual points) timed after it, are not logged.
        self.until_ns = until_ns
        self.notes: list[str] = []
        self.frames = FrameTree(E.WORLD_FRAME)
        self.tool_frame: str | None = None
        self.tool_path: list[list[float]] = []
        self._tf_seen = 0
        self._tf_last: tuple[int, int] = (0, 0)
        self._tf_rows: dict[str, list[Any]] = defaultdict(list)
        self._joint_rows: dict[str, list[tuple[int, int, float]]] = defaultdict(list)
        self._gripper_rows: list[tuple[int, int, float]] = []
        self._graph: mrg_pb2.Graph | None = None
        self._graph_at: tuple[int, int] = (0, 0)
        self._plane: str | None = None
        self._handlers: dict[str, Callable[[EpisodeMessage], None]] = {
            topics.ROBOT_DESCRIPTION: self._robot_description,
            topics.TF: self._tf,
            topics.CAMERA_CALIBRATION: self._calibration,
            topics.CAMERA_COLOR: self._color,
            topics.CAMERA_DEPTH: self._depth,
            topics.SCENE: self._scene,
            topics.GT_MRG: self._gt_graph,
            topics.MRG_GRAPH: self._pred_graph,
            topics.TASK: self._task,
            topics.AFFORDANCE: self._affordance,
            topics.MOTION_PLAN: self._motion_plan,
            topics.JOINT_STATES: self._joint_states,
            topics.SIM_STATE: self._sim_state,
            topics.OUTCOME: self._outcome,
            topics.STAGE: self._stage,
        }

    # -- time ------------------------------------------------------------------------------

    def _at(self, t_ns: int, stage: int) -> None:
        self.rec.set_time(E.TIMELINE_SIM, duration=np.timedelta64(int(t_ns), "ns"))
        self.rec.set_time(E.TIMELINE_STAGE, sequence=int(stage))

    def _at_msg(self, msg: EpisodeMessage) -> tuple[int, int]:
        stage = self.ctx.stages.index_at(msg.topic, msg.log_time_ns)
        self._at(msg.log_time_ns, stage)
        return msg.log_time_ns, stage

    def note(self, text: str, level: str = "WARN") -> None:
        """A remark about the replay itself (shown in ``/log/replay`` and the report)."""
        self.notes.append(text)
        self._at(0, 0)
        self.rec.log(E.LOG_REPLAY, rr.TextLog(text, level=level))

    # -- before and after the messages -----------------------------------------------------

    def begin(self) -> None:
        """Recording name and properties, static layout data, and the file's problems."""
        ctx = self.ctx
        self.rec.send_recording_name(ctx.label)
        props = {k: v for k, v in ctx.episode.items() if v}
        props["file"] = ctx.path
        props["partial"] = str(ctx.partial).lower()
        self.rec.send_property("episode", rr.AnyValues(**props))
        if ctx.result:
            self.rec.send_property("result", rr.AnyValues(**ctx.result))
        self.rec.log(E.WORLD, rr.CoordinateFrame(E.WORLD_FRAME), static=True)
        if ctx.calibration is not None:
            self._set_plane(ctx.calibration.frame_id)
        if ctx.partial:
            self.note(f"partial episode file: {ctx.problem}; replaying what it holds", "WARN")
        missing = ctx.missing_topics
        if missing:
            self.note("not in this file: " + ", ".join(missing), "INFO")
        if self.until_ns is not None:
            self.note(f"replay cut at sim time {self.until_ns / 1e9:.3f} s (--until): later data not shown", "INFO")

    def before_end(self, t_ns: int) -> bool:
        """Whether data at sim time ``t_ns`` is shown (always, without a cut)."""
        return self.until_ns is None or t_ns <= self.until_ns

    def finish(self) -> None:
        """Send the collected columns; place objects /tf never mentioned at their /scene pose."""
        rows = self._tf_rows
        if rows["t"]:
            self.rec.send_columns(
                E.TF,
                indexes=[rr.TimeColumn(E.TIMELINE_SIM, duration=np.asarray(rows["t"], dtype="timedelta64[ns]")),
                         rr.TimeColumn(E.TIMELINE_STAGE, sequence=np.asarray(rows["stage"], dtype=np.int64))],
                columns=rr.Transform3D.columns(
                    translation=np.asarray(rows["xyz"], dtype=np.float32),
                    quaternion=np.asarray(rows["xyzw"], dtype=np.float32),
                    parent_frame=rows["parent"], child_frame=rows["child"]),
            )
        for name, samples in self._joint_rows.items():
            self._send_scalars(f"{E.JOINTS}/{rr.escape_entity_path_part(name)}", samples)
        if self._gripper_rows:
            self._send_scalars(E.GRIPPER, self._gripper_rows)
        if self.tool_path:
            self.rec.log(E.TOOL_PATH, rr.CoordinateFrame(E.WORLD_FRAME), static=True)
            self._at(*self._tf_last)
            self.rec.log(E.TOOL_PATH, rr.LineStrips3D([self.tool_path], colors=[(255, 255, 255)], radii=0.002))
        if self.ctx.scene is not None:
            seen = self.frames.frames()
            for obj in self.ctx.scene.objects:
                if obj.name not in seen:
                    p = obj.pose.position
                    q = obj.pose.orientation
                    self.rec.log(f"/scene_poses/{rr.escape_entity_path_part(obj.name)}", rr.Transform3D(
                        translation=[p.x, p.y, p.z], quaternion=rr.Quaternion(xyzw=[q.x, q.y, q.z, q.w]),
                        parent_frame=E.WORLD_FRAME, child_frame=obj.name), static=True)
                    self.note(f"object {obj.name} is not on /tf; drawn at its /scene pose", "INFO")

    def _send_scalars(self, entity: str, samples: list[tuple[int, int, float]]) -> None:
        samples = [s for s in samples if self.before_end(s[0])]
        if not samples:
            return
        arr = np.asarray(samples, dtype=np.float64)
        self.rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(E.TIMELINE_SIM, duration=arr[:, 0].astype(np.int64).astype("timedelta64[ns]")),
                     rr.TimeColumn(E.TIMELINE_STAGE, sequence=arr[:, 1].astype(np.int64))],
            columns=rr.Scalars.columns(scalars=arr[:, 2]),
        )

    def handle(self, msg: EpisodeMessage) -> None:
        """Log one message (messages of topics replay does not know are ignored)."""
        handler = self._handlers.get(msg.topic)
        if handler is not None:
            handler(msg)

    # -- robot and transforms --------------------------------------------------------------

    def _robot_description(self, msg: EpisodeMessage) -> None:
        urdf = ros2_string_from_cdr(msg.message) if isinstance(msg.message, (bytes, bytearray)) else str(msg.message)
        self.tool_frame = tool_frame_of(urdf)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "robot.urdf"
            path.write_text(urdf, encoding="utf-8")
            try:
                tree = rr.urdf.UrdfTree.from_file_path(path, entity_path_prefix=E.ROBOT.lstrip("/"))
                tree.log_urdf_to_recording(self.rec)
            except Exception as err:  # a URDF Rerun cannot load: the rest still replays
                self.note(f"/robot_description not loaded by Rerun: {err}")

    def _tf(self, msg: EpisodeMessage) -> None:
        t = msg.log_time_ns
        stage = self.ctx.stages.index_at(msg.topic, t)
        rows = self._tf_rows
        for tr in msg.message.transforms:
            xyz = (tr.translation.x, tr.translation.y, tr.translation.z)
            q = tr.rotation
            rows["t"].append(t)
            rows["stage"].append(stage)
            rows["xyz"].append(xyz)
            rows["xyzw"].append((q.x, q.y, q.z, q.w))
            rows["parent"].append(tr.parent_frame_id)
            rows["child"].append(tr.child_frame_id)
            self.frames.set(tr.parent_frame_id, tr.child_frame_id, pose_matrix(xyz, (q.w, q.x, q.y, q.z)))
        self._tf_last = (t, stage)
        if self.tool_frame is not None:
            world = self.frames.world(self.tool_frame)
            if world is not None:
                p = [float(v) for v in world[:3, 3]]
                if not self.tool_path or np.linalg.norm(np.subtract(p, self.tool_path[-1])) > 1e-4:
                    self.tool_path.append(p)
                    self._tf_seen += 1
                    if self._tf_seen % TOOL_PATH_EVERY == 0:
                        self._at(t, stage)
                        self.rec.log(E.TOOL_PATH, rr.LineStrips3D([self.tool_path], colors=[(255, 255, 255)],
                                                                  radii=0.002))

    # -- camera ----------------------------------------------------------------------------

    def _set_plane(self, camera_frame: str) -> None:
        if self._plane is not None or not camera_frame:
            return
        self._plane = E.IMAGE_PLANE_FRAME
        for entity in (E.COLOR, E.DEPTH, E.GT_BOXES, E.PRED_BOXES, E.PRED_EDGES, E.AFFORDANCE_MASK,
                       E.AFFORDANCE_POINTS):
            self.rec.log(entity, rr.CoordinateFrame(self._plane), static=True)

    def _calibration(self, msg: EpisodeMessage) -> None:
        cal = msg.message
        self._set_plane(cal.frame_id)
        self._at_msg(msg)
        if not cal.frame_id:
            self.note("/camera/calibration without a frame_id: no pinhole")
            return
        k = np.asarray(cal.K, dtype=np.float64).reshape(3, 3)
        self.rec.log(E.CAMERA, rr.Pinhole(
            image_from_camera=k, resolution=[cal.width, cal.height],
            parent_frame=cal.frame_id, child_frame=self._plane, image_plane_distance=IMAGE_PLANE_DISTANCE,
            color=(255, 255, 255), line_width=0.002,
        ))

    def _color(self, msg: EpisodeMessage) -> None:
        img = msg.message
        self._set_plane(img.frame_id)
        self._at_msg(msg)
        fmt = (img.format or "jpeg").lower()
        media = {"jpeg": "image/jpeg", "jpg": "image/jpeg", "png": "image/png"}.get(fmt, f"image/{fmt}")
        self.rec.log(E.COLOR, rr.EncodedImage(contents=img.data, media_type=media))

    def _depth(self, msg: EpisodeMessage) -> None:
        img = msg.message
        self._set_plane(img.frame_id)
        self._at_msg(msg)
        if img.encoding == "16UC1":
            arr = np.frombuffer(img.data, dtype="<u2").reshape(img.height, img.step // 2)[:, : img.width]
            meter = 1000.0
        elif img.encoding == "32FC1":
            arr = np.frombuffer(img.data, dtype="<f4").reshape(img.height, img.step // 4)[:, : img.width]
            meter = 1.0
        else:
            self.note(f"depth image encoding {img.encoding!r} not shown")
            return
        self.rec.log(E.DEPTH, rr.DepthImage(np.ascontiguousarray(arr), meter=meter))

    # -- scene and graphs ------------------------------------------------------------------

    def _scene(self, msg: EpisodeMessage) -> None:
        scene: mrg_pb2.Scene = msg.message
        self._at_msg(msg)
        self.rec.log("/scene/spec", rr.TextDocument(scene.spec_yaml or "", media_type="text/plain"))
        for obj in scene.objects:
            base = f"{E.OBJECTS}/{rr.escape_entity_path_part(obj.name)}"
            color = OBJECT_PALETTE[obj.index % len(OBJECT_PALETTE)]
            parts, why = object_meshes(obj)
            if parts:
                for part in parts:
                    entity = f"{base}/{rr.escape_entity_path_part(part.name)}"
                    self.rec.log(entity, rr.Mesh3D(vertex_positions=part.vertices, triangle_indices=part.triangles,
                                                   vertex_normals=part.normals, albedo_factor=part.color),
                                 rr.CoordinateFrame(obj.name), static=True)
            else:
                centre, half = fallback_box(obj)
                self.rec.log(f"{base}/box", rr.Boxes3D(centers=[centre], half_sizes=[half], colors=[color],
                                                      fill_mode="solid"),
                             rr.CoordinateFrame(obj.name), static=True)
                self.note(f"object {obj.name} ({obj.category}): mesh not rebuilt ({why}); drawn as a box", "INFO")
            self.rec.log(f"{base}/label", rr.Points3D([[0.0, 0.0, max(obj.height, 0.02) + 0.02]], radii=0.004,
                                                      colors=[color], labels=[f"{obj.name} ({obj.category})"]),
                         rr.CoordinateFrame(obj.name), static=True)

    def _names(self) -> list[str]:
        if self.ctx.scene is None:
            return []
        return [o.name for o in self.ctx.scene.objects]

    def _gt_graph(self, msg: EpisodeMessage) -> None:
        gt: mrg_pb2.Graph = msg.message
        self._at_msg(msg)
        names = self._names()
        labels = G.node_labels(gt, names)
        self.rec.log(E.GT_BOXES, rr.Boxes2D(
            mins=[(n.box.x0, n.box.y0) for n in gt.nodes],
            sizes=[(n.box.x1 - n.box.x0 + 1, n.box.y1 - n.box.y0 + 1) for n in gt.nodes],
            labels=labels, colors=[G.GT_COLOR] * len(gt.nodes), radii=1.0, show_labels=False))
        task = None
        if self.ctx.scene is not None and self.ctx.scene.HasField("task"):
            t = self.ctx.scene.task
            task = mrg_pb2.Task(relation=t.relation, subject=t.subject, object=t.object)
        elif self.ctx.task is not None:
            task = self.ctx.task
        self._log_graph(E.GRAPH_GT, gt, labels, G.gt_task_edge(gt, task), G.GT_COLOR, max_edges=len(gt.edges))

    def _log_graph(self, entity: str, graph: mrg_pb2.Graph, labels: list[str], task_edge: int | None,
                   color: tuple[int, int, int, int], max_edges: int = G.MAX_EDGES) -> None:
        lay = G.graph_layout(graph, labels, task_edge, color, max_edges)
        positions = lay.positions if FIXED_GRAPH_POSITIONS else None
        self.rec.log(entity, rr.GraphNodes(lay.node_ids, positions=positions, labels=lay.labels,
                                           colors=lay.colors, radii=lay.radii, show_labels=True),
                     rr.GraphEdges(lay.edges, graph_type="directed"))

    def _pred_graph(self, msg: EpisodeMessage) -> None:
        self._graph = msg.message
        self._graph_at = self._at_msg(msg)
        self._draw_prediction(None)

    def _draw_prediction(self, task_edge: int | None) -> None:
        graph = self._graph
        if graph is None:
            return
        labels = G.node_labels(graph, self._names(), self.ctx.gt_graph)
        self.rec.log(E.PRED_BOXES, rr.Boxes2D(
            mins=[(n.box.x0, n.box.y0) for n in graph.nodes],
            sizes=[(n.box.x1 - n.box.x0 + 1, n.box.y1 - n.box.y0 + 1) for n in graph.nodes],
            labels=labels, colors=[OBJECT_PALETTE[i % len(OBJECT_PALETTE)] for i in range(len(graph.nodes))],
            radii=2.0, show_labels=True))
        strips, colors, texts, radii = [], [], [], []
        for k in G.shown_edges(graph, task_edge):
            edge = graph.edges[k]
            above = graph.threshold <= 0 or edge.score >= graph.threshold
            if not above and k != task_edge:
                continue
            a = np.array(G.box_centre(graph.nodes[edge.subject].box))
            b = np.array(G.box_centre(graph.nodes[edge.object].box))
            strips.append(_arrow_strip(a, b))
            colors.append(G.TASK_COLOR if k == task_edge else G.EDGE_COLOR)
            radii.append(3.0 if k == task_edge else 1.5)
            texts.append(("TASK " if k == task_edge else "") + G.edge_label(edge))
        if strips:
            self.rec.log(E.PRED_EDGES, rr.LineStrips2D(strips, colors=colors, labels=texts, radii=radii,
                                                       show_labels=True))
        else:
            self.rec.log(E.PRED_EDGES, rr.Clear(recursive=False))
        self._log_graph(E.GRAPH_PRED, graph, labels, task_edge, G.NODE_COLOR)

    def _task(self, msg: EpisodeMessage) -> None:
        task: mrg_pb2.Task = msg.message
        self._at_msg(msg)
        names = self._names()
        subj = names[task.subject] if 0 <= task.subject < len(names) else str(task.subject)
        obj = names[task.object] if 0 <= task.object < len(names) else str(task.object)
        text = f"task: {subj} -{task.relation_name or task.relation}-> {obj}; "
        if task.recognised:
            text += f"recognised (edge {task.matched_edge}, score {task.matched_score:.2f})"
        else:
            text += "not recognised"
        self.rec.log(E.LOG_OUTCOME, rr.TextLog(text, level="INFO" if task.recognised else "WARN"))
        if self._graph is not None:
            self._draw_prediction(G.predicted_task_edge(self._graph, task))

    # -- affordance and motion -------------------------------------------------------------

    def _affordance(self, msg: EpisodeMessage) -> None:
        aff: mrg_pb2.Affordance = msg.message
        self._at_msg(msg)
        labels = list(aff.labels) or ["background"]
        infos = [rr.AnnotationInfo(id=0, label=labels[0], color=(0, 0, 0, 0))]
        infos += [rr.AnnotationInfo(id=i, label=name, color=_affordance_color(name, i))
                  for i, name in enumerate(labels) if i > 0]
        # on the mask's own entity: Rerun 0.41 applies a *temporal* annotation context logged
        # on a parent entity to none of its children (the mask then took automatic colours,
        # background included, and tinted the whole camera image)
        context = rr.AnnotationContext(infos)
        cal = self.ctx.calibration
        size = (int(cal.height), int(cal.width)) if cal is not None and cal.width else None
        full = np.zeros(size, dtype=np.uint8) if size else None
        pts2, lab2, col2 = [], [], []
        for o in aff.objects:
            name = self.ctx.object_name(o.object_index)
            kind = o.WhichOneof("mask")
            if kind == "mask_png" and full is not None:
                mask = cv2.imdecode(np.frombuffer(o.mask_png, np.uint8), cv2.IMREAD_UNCHANGED)
                if mask is None:
                    self.note(f"affordance mask of {name} does not decode")
                else:
                    _paste(full, mask if mask.ndim == 2 else mask[..., 0], o.box)
            elif kind == "mask_ref":
                self.note(f"affordance mask of {name} is a reference ({o.mask_ref}); not shown", "INFO")
            if o.HasField("grasp_point_px"):
                pts2.append((o.grasp_point_px.x, o.grasp_point_px.y)); lab2.append(f"grasp {name}")
                col2.append(G.TASK_COLOR)
            if o.HasField("effect_point_px"):
                pts2.append((o.effect_point_px.x, o.effect_point_px.y))
                lab2.append(f"effect {name} ({o.effect_part})" if o.effect_part else f"effect {name}")
                col2.append((0, 220, 255, 255))
            if o.HasField("grasp_point"):
                g = _vec(o.grasp_point)
                self.rec.log(E.GRASP_POINT, rr.Points3D([g], radii=0.008, colors=[G.TASK_COLOR],
                                                        labels=[f"grasp {name}"]))
                if o.HasField("grasp_axis"):
                    self.rec.log(E.GRASP_AXIS, rr.Arrows3D(origins=[g], vectors=[np.multiply(_vec(o.grasp_axis), 0.08)],
                                                           colors=[G.TASK_COLOR], radii=0.003))
            if o.HasField("effect_point"):
                self.rec.log(E.EFFECT_POINT, rr.Points3D([_vec(o.effect_point)], radii=0.008, colors=[(0, 220, 255)],
                                                         labels=[f"effect {name}"]))
        for entity in (E.GRASP_POINT, E.GRASP_AXIS, E.EFFECT_POINT):
            self.rec.log(entity, rr.CoordinateFrame(E.WORLD_FRAME), static=True)
        if full is not None:
            self.rec.log(E.AFFORDANCE_MASK, context, rr.SegmentationImage(full, opacity=0.6, draw_order=5.0))
        elif aff.objects:
            self.note("affordance masks not shown: no /camera/calibration for the image size")
        if pts2:
            self.rec.log(E.AFFORDANCE_POINTS, rr.Points2D(pts2, labels=lab2, colors=col2, radii=5.0,
                                                          draw_order=20.0, show_labels=True))

    def _motion_plan(self, msg: EpisodeMessage) -> None:
        plan: mrg_pb2.MotionPlan = msg.message
        t_plan, stage = self._at_msg(msg)
        for entity in (E.WAYPOINTS, E.PLANNED_PATH, E.TOOL_PATH):
            self.rec.log(entity, rr.CoordinateFrame(E.WORLD_FRAME), static=True)
        targets = [_vec(w.target.position) for w in plan.waypoints]
        reached = [_vec(w.reached.position) for w in plan.waypoints]
        if targets:
            self.rec.log(E.WAYPOINTS, rr.Points3D(
                targets, radii=0.006, labels=[w.name for w in plan.waypoints],
                colors=[(90, 220, 90) if w.reached_ok else (230, 40, 40) for w in plan.waypoints]))
            self.rec.log(E.PLANNED_PATH, rr.LineStrips3D([reached], colors=[(255, 220, 0)], radii=0.003))
        status = "reachable" if plan.reachable else f"NOT reachable: {plan.error}"
        self.rec.log(E.LOG_PLAN, rr.TextLog(f"plan {plan.primitive}: {status}", level="INFO" if plan.reachable else "ERROR"))
        for w in plan.waypoints:
            self.rec.log(E.LOG_PLAN, rr.TextLog(
                f"waypoint {w.name}: IK error {w.position_error_m * 1000:.2f} mm, "
                f"{np.degrees(w.angle_error_rad):.2f} deg ({'ok' if w.reached_ok else 'outside tolerance'})",
                level="INFO" if w.reached_ok else "WARN"))
        # the joint trajectory, from the start of execution (or the plan's own time)
        start = t_plan
        for span in self.ctx.stages.spans:
            if span.name == "execute":
                start = span.start_ns
        traj = plan.trajectory
        n_j = len(plan.joint_names)
        times = np.asarray(traj.times_ns, dtype=np.int64) + start
        positions = np.asarray(traj.positions, dtype=np.float64)
        if n_j and len(times) and positions.size == len(times) * n_j:
            positions = positions.reshape(len(times), n_j)
            exec_stage = self.ctx.stages.index_of("execute")
            for j, name in enumerate(plan.joint_names):
                self._send_scalars(f"{E.PLANNED_JOINTS}/{rr.escape_entity_path_part(name)}",
                                   [(int(t), exec_stage, float(v)) for t, v in zip(times, positions[:, j])])
        # IK residuals at the time the trajectory passes each waypoint's solution
        for i, w in enumerate(plan.waypoints):
            t_w, s_w = t_plan, stage
            if n_j and len(times) and positions.ndim == 2 and len(w.joints) == n_j:
                k = int(np.argmin(np.linalg.norm(positions - np.asarray(w.joints), axis=1)))
                t_w, s_w = int(times[k]), self.ctx.stages.index_of("execute")
            if not self.before_end(t_w):
                continue
            self._at(t_w, s_w)
            self.rec.log(f"{E.IK}/position_error_mm", rr.Scalars(w.position_error_m * 1000.0))
            self.rec.log(f"{E.IK}/angle_error_deg", rr.Scalars(float(np.degrees(w.angle_error_rad))))
        for name in ("position_error_mm", "angle_error_deg"):
            self.rec.log(f"{E.IK}/{name}", rr.SeriesPoints(names=[name], marker_sizes=[4.0]), static=True)

    # -- execution -------------------------------------------------------------------------

    def _joint_states(self, msg: EpisodeMessage) -> None:
        js: mrg_pb2.JointStates = msg.message
        stage = self.ctx.stages.index_at(msg.topic, msg.log_time_ns)
        t = msg.log_time_ns
        for name, value in zip(js.names, js.positions):
            self._joint_rows[name].append((t, stage, float(value)))
        self._gripper_rows.append((t, stage, float(js.gripper_opening_m)))

    def _sim_state(self, msg: EpisodeMessage) -> None:
        st: mrg_pb2.SimState = msg.message
        self._at_msg(msg)
        for entity, flat, owners in ((E.BEADS, st.bead_positions, st.bead_owners), (E.CRUMBS, st.crumb_positions, None)):
            if not flat:
                continue
            pts = np.asarray(flat, dtype=np.float32).reshape(-1, 3)
            if owners is not None and len(owners) == len(pts):
                colors = [OBJECT_PALETTE[o % len(OBJECT_PALETTE)] for o in owners]
            else:
                colors = [(250, 250, 120)] * len(pts)
            self.rec.log(entity, rr.Points3D(pts, radii=0.004, colors=colors), rr.CoordinateFrame(E.WORLD_FRAME))

    def _outcome(self, msg: EpisodeMessage) -> None:
        out: mrg_pb2.Outcome = msg.message
        self._at_msg(msg)
        verdict = "SUCCESS" if out.success else f"FAILURE ({out.failure_reason or 'no reason given'})"
        meas = ", ".join(
            f"{k}={v:.3g}" + (f" (threshold {out.thresholds[k]:.3g})" if k in out.thresholds else "")
            for k, v in sorted(out.measurements.items()))
        text = f"outcome: {verdict}; {out.relation_name or out.relation}" + (f"; {meas}" if meas else "")
        if out.message:
            text += f"; {out.message}"
        self.rec.log(E.LOG_OUTCOME, rr.TextLog(text, level="INFO" if out.success else "ERROR"))
        for key, value in out.measurements.items():
            entity = f"{E.MEASUREMENTS}/{rr.escape_entity_path_part(key)}"
            self.rec.log(entity, rr.Scalars(float(value)))
            self.rec.log(entity, rr.SeriesPoints(names=[key], marker_sizes=[6.0]), static=True)
            if key in out.thresholds:
                self.rec.log(f"{entity}_threshold", rr.Scalars(float(out.thresholds[key])))
                self.rec.log(f"{entity}_threshold", rr.SeriesPoints(names=[f"{key} threshold"], marker_sizes=[6.0],
                                                                     markers=["cross"]), static=True)

    def _stage(self, msg: EpisodeMessage) -> None:
        ev: mrg_pb2.StageEvent = msg.message
        self._at(msg.log_time_ns, self.ctx.stages.index_of(ev.stage))
        text = f"[{ev.stage}] {ev.status}, {ev.wall_s:.2f} s wall, sim {ev.start_ns / 1e9:.3f}-{ev.end_ns / 1e9:.3f} s"
        if ev.message:
            text += f": {ev.message}"
        self.rec.log(E.LOG_STAGES, rr.TextLog(text, level=STAGE_LEVELS.get(ev.status, "INFO")))


def _arrow_strip(a: np.ndarray, b: np.ndarray, head: float = 12.0) -> list[tuple[float, float]]:
    """A line from ``a`` to ``b`` with an arrow head at ``b``, as one 2-D strip."""
    d = b - a
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        return [tuple(a), tuple(b)]  # type: ignore[list-item]
    u = d / n
    v = np.array([-u[1], u[0]])
    tip = b - u * min(10.0, n / 4)  # stop short of the object's centre point
    left, right = tip - u * head + v * head / 2, tip - u * head - v * head / 2
    return [tuple(map(float, p)) for p in (a, tip, left, tip, right)]  # type: ignore[misc]


def _paste(full: np.ndarray, mask: np.ndarray, box: mrg_pb2.Box) -> None:
    """Write a crop's label mask into the full image, resized (nearest) to the box when needed."""
    h_img, w_img = full.shape
    x0, y0 = int(round(box.x0)), int(round(box.y0))
    x1, y1 = int(round(box.x1)), int(round(box.y1))
    w, h = x1 - x0 + 1, y1 - y0 + 1
    if w <= 0 or h <= 0:
        return
    if mask.shape != (h, w):
        mask = cv2.resize(mask.astype(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST)
    cx0, cy0, cx1, cy1 = max(x0, 0), max(y0, 0), min(x1 + 1, w_img), min(y1 + 1, h_img)
    if cx0 >= cx1 or cy0 >= cy1:
        return
    crop = mask[cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0]
    region = full[cy0:cy1, cx0:cx1]
    np.copyto(region, crop.astype(np.uint8), where=crop > 0)


def replay(reader: EpisodeReader, ctx: EpisodeContext, rec: rr.RecordingStream,
           on_message: Callable[[EpisodeMessage], None] | None = None, until_ns: int | None = None) -> ReplayReport:
    """Log every message of an opened episode to ``rec`` (whose sinks are already set); with
    ``until_ns``, only those logged at or before that sim time (messages come in log order)."""
    logger = EpisodeLogger(rec, ctx, until_ns)
    logger.begin()
    n = 0
    for item in reader.messages():
        if not logger.before_end(item.log_time_ns):
            break
        logger.handle(item)
        n += 1
        if on_message is not None:
            on_message(item)
    logger.finish()
    rec.flush()
    return ReplayReport(path=ctx.path, recording_id=recording_id_for(ctx), label=ctx.label, partial=ctx.partial,
                        problem=ctx.problem, messages=n, notes=list(logger.notes),
                        missing_topics=ctx.missing_topics)


def replay_file(path: str | os.PathLike[str], save: str | os.PathLike[str],
                until_ns: int | None = None) -> ReplayReport:
    """Replay one episode file (up to ``until_ns`` of sim time) into an ``.rrd`` file, with
    the replay blueprint (default and active)."""
    from mrg_pipeline.replay.blueprint import make_blueprint

    reader, ctx = open_episode(path)
    rec = make_recording(ctx)
    rec.save(str(save))
    rec.send_blueprint(make_blueprint(ctx, follow=until_ns is not None), make_active=True, make_default=True)
    try:
        return replay(reader, ctx, rec, until_ns=until_ns)
    finally:
        rec.disconnect()
