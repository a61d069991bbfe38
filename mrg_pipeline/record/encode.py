"""Stage dataclasses → the project's ``mrg.*`` protobuf messages.

One function per message, each a pure mapping of fields; nothing here touches a file.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping

import cv2
import numpy as np

from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.scene.relations import RULES_VERSION
from mrg_pipeline.types import AFFORDANCES, Box, Graph, Outcome, Pose, Recognition, Scene, StageEvent, TaskRequest, Triplet

if TYPE_CHECKING:  # pragma: no cover
    from mrg_pipeline.motion.plan import MotionPlan
    from mrg_pipeline.outcome.predicates import StateSample
    from mrg_pipeline.stages.affordance import AffordancePoints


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



def _vec3(v) -> mrg_pb2.Vec3:
    return mrg_pb2.Vec3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _vec2(v) -> mrg_pb2.Vec2:
    return mrg_pb2.Vec2(x=float(v[0]), y=float(v[1]))


def recognised_task_msg(task: TaskRequest, rec: Recognition) -> mrg_pb2.Task:
    """``/task`` after recognition: the request plus the matched edge (or none)."""
    msg = task_msg(task, rec.iou_threshold)
    msg.recognised = rec.recognised
    if rec.recognised:
        msg.matched_edge = int(rec.matched_edge)  # type: ignore[arg-type]
        msg.matched_subject_box.CopyFrom(box_msg(rec.subject_box))  # type: ignore[arg-type]
        msg.matched_object_box.CopyFrom(box_msg(rec.object_box))  # type: ignore[arg-type]
        msg.matched_score = rec.score
    return msg


def _png(labels: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", labels.astype(np.uint8))
    if not ok:  # pragma: no cover - cv2 always encodes uint8 images
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def affordance_msg(points: AffordancePoints, task: Triplet, method: str, checkpoint: str = "") -> mrg_pb2.Affordance:
    """``/affordance/result``: both crops' part masks (PNG), grasp and effect points, 2-D and 3-D."""
    msg = mrg_pb2.Affordance(labels=list(AFFORDANCES), method=method, checkpoint=checkpoint)
    grasped_is_subject = points.grasped == "subject"
    for role, index, mask in (("subject", task.subject, points.subject_mask), ("object", task.object, points.object_mask)):
        o = msg.objects.add(object_index=index, role=role, box=box_msg(mask.box), mask_png=_png(mask.labels))
        if (role == "subject") == grasped_is_subject:
            o.grasp_point_px.CopyFrom(_vec2(points.grasp_px))
            o.grasp_point.CopyFrom(_vec3(points.grasp_point))
            o.grasp_axis.CopyFrom(_vec3(points.grasp_axis))
        else:
            o.effect_point_px.CopyFrom(_vec2(points.effect_px))
            o.effect_point.CopyFrom(_vec3(points.effect_point))
            o.effect_part = points.effect_part
    return msg


def motion_plan_msg(plan: MotionPlan, tolerance_m: float, tolerance_rad: float) -> mrg_pb2.MotionPlan:
    """``/motion/plan``: every waypoint's target, reached pose and residuals, and the trajectory."""
    msg = mrg_pb2.MotionPlan(
        primitive=plan.primitive, joint_names=list(plan.joint_names), reachable=plan.reachable, error=plan.error,
        position_tolerance_m=tolerance_m, angle_tolerance_rad=tolerance_rad,
    )
    for w in plan.waypoints:
        msg.waypoints.add(
            name=w.waypoint.name, target=pose_msg(w.waypoint.tool_pose), reached=pose_msg(w.reached_pose),
            position_error_m=w.position_error_m, angle_error_rad=w.angle_error_rad, joints=list(w.q), reached_ok=w.accepted,
        )
    if plan.trajectory is not None:
        t = plan.trajectory
        msg.trajectory.times_ns.extend(int(round(x * 1e9)) for x in t.times_s)
        msg.trajectory.positions.extend(np.asarray(t.positions, float).ravel().tolist())
        msg.trajectory.velocities.extend(np.asarray(t.velocities, float).ravel().tolist())
    return msg


def joint_states_msg(stamp_ns: int, names, positions, velocities, gripper_m: float) -> mrg_pb2.JointStates:
    return mrg_pb2.JointStates(
        stamp_ns=stamp_ns, names=list(names), positions=[float(x) for x in positions],
        velocities=[float(x) for x in velocities], gripper_opening_m=gripper_m,
    )


def sim_state_msg(sample: StateSample, bead_owner: np.ndarray) -> mrg_pb2.SimState:
    msg = mrg_pb2.SimState(stamp_ns=sample.t_ns)
    for name, pose in sample.object_poses.items():
        msg.objects.add(name=name, pose=pose_msg(pose))
    msg.bead_positions.extend(np.asarray(sample.beads, float).ravel().tolist())
    msg.bead_owners.extend(int(x) for x in bead_owner)
    msg.crumb_positions.extend(np.asarray(sample.crumbs, float).ravel().tolist())
    return msg


def outcome_msg(outcome: Outcome) -> mrg_pb2.Outcome:
    msg = mrg_pb2.Outcome(
        recognised=outcome.recognised, success=outcome.success, relation=int(outcome.relation),
        relation_name=outcome.relation.label, failure_reason=outcome.failure_reason, message=outcome.message,
    )
    msg.measurements.update({k: float(v) for k, v in outcome.measurements.items()})
    msg.thresholds.update({k: float(v) for k, v in outcome.thresholds.items()})
    return msg
