"""Stage dataclasses → the project's ``mrg.*`` protobuf messages.

One function per message, each a pure mapping of fields; nothing here touches a file.
"""

from __future__ import annotations

from typing import Mapping, Sequence

from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.scene.relations import RULES_VERSION
from mrg_pipeline.types import Box, Graph, Pose, Scene, StageEvent, TaskRequest, Triplet


def pose_msg(pose: Pose) -> mrg_pb2.Pose:
    x, y, z = pose.p
    w, qx, qy, qz = pose.q
    return mrg_pb2.Pose(position=mrg_pb2.Vec3(x=x, y=y, z=z), orientation=mrg_pb2.Quat(w=w, x=qx, y=qy, z=qz))


def box_msg(box: Box) -> mrg_pb2.Box:
    return mrg_pb2.Box(x0=box.x0, y0=box.y0, x1=box.x1, y1=box.y1)


def triplet_msg(t: Triplet) -> mrg_pb2.Triplet:
    return mrg_pb2.Triplet(subject=t.subject, relation=int(t.relation), relation_name=t.relation.label, object=t.object)


def _interior_msg(model) -> mrg_pb2.Interior:
    it = model.interior
    if it is None:
        return mrg_pb2.Interior(shape="")
    bottom = pose_msg(Pose((float(it.center[0]), float(it.center[1]), float(it.z_bottom))))
    depth = float(it.z_top - it.z_bottom)
    if it.kind == "box":
        return mrg_pb2.Interior(
            shape="box", pose=bottom, size=mrg_pb2.Vec3(x=2 * it.half_x, y=2 * it.half_y, z=depth),
            depth=depth, volume_m3=float(it.volume),
        )
    return mrg_pb2.Interior(
        shape="cylinder", pose=bottom, radius=float(it.opening_radius),
        bottom_radius=float(it.radius[0] * min(it.axis_scale)), depth=depth, volume_m3=float(it.volume),
    )


def scene_msg(scene: Scene, settled: Mapping[str, Pose]) -> mrg_pb2.Scene:
    """``/scene``: the spec text, every object's identity, geometry descriptor and settled pose."""
    msg = mrg_pb2.Scene(
        spec_yaml=scene.spec.to_yaml(),
        name=scene.spec.name,
        split=scene.spec.split,
        seed=scene.spec.seed,
        task=triplet_msg(scene.task),
        relation_rules_version=RULES_VERSION,
    )
    for o in scene.objects:
        m = o.model
        obj = msg.objects.add(
            index=o.index,
            name=o.name,
            category=o.category,
            kind=o.kind,
            split=scene.spec.split,
            pose=pose_msg(settled.get(o.name, o.pose)),
            footprint_radius=float(m.footprint_radius),
            height=float(m.height),
            interior=_interior_msg(m),
            bead_count=o.beads,
            crumb_count=o.crumbs,
            mass_kg=float(m.physical.mass),
        )
        for k, v in o.params.items():
            if isinstance(v, (int, float)):
                obj.params[k] = float(v)
            else:
                obj.text_params[k] = str(v)
        for part in m.parts:
            obj.parts.add(name=part.name, affordance=part.affordance)
    return msg


def graph_msg(graph: Graph, variant: str = "") -> mrg_pb2.Graph:
    msg = mrg_pb2.Graph(method=graph.method, checkpoint=graph.checkpoint, threshold=graph.threshold, variant=variant)
    for n in graph.nodes:
        msg.nodes.add(box=box_msg(n.box), score=n.score, object_index=n.object_index)
    for e in graph.edges:
        msg.edges.add(
            subject=e.subject, object=e.object, relation=int(e.relation), relation_name=e.relation.label,
            score=e.score, rank=e.rank,
        )
    return msg


def task_msg(task: TaskRequest, iou_threshold: float) -> mrg_pb2.Task:
    """``/task`` as pointed at; recognition (a later stage) fills the match fields."""
    t = task.triplet
    return mrg_pb2.Task(
        relation=int(t.relation),
        relation_name=t.relation.label,
        subject=t.subject,
        object=t.object,
        subject_box=box_msg(task.subject_box),
        object_box=box_msg(task.object_box),
        recognised=False,
        iou_threshold=iou_threshold,
    )


def stage_msg(ev: StageEvent) -> mrg_pb2.StageEvent:
    return mrg_pb2.StageEvent(
        stage=ev.stage, status=ev.status, start_ns=ev.start_ns, end_ns=ev.end_ns, wall_s=ev.wall_s, message=ev.message
    )

