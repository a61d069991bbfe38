"""The replay's layout: 3-D scene, camera, MRG graphs, plots and logs (DESIGN §9).

::

    ┌──────────────── 3-D world ───────────────┬── camera | affordance | depth (tabs) ──┐
    │ robot, objects, beads, grasp/effect,     │ colour + predicted boxes + MRG edges   │
    │ waypoints, tool paths, camera + image    ├──── predicted MRG ───┬──── GT MRG ─────┤
    ├──── joints | gripper | IK | outcome ─────┼─ stages + outcome | all logs | spec ───┤
    └──────────────────────────────────────────┴────────────────────────────────────────┘

The 3-D view resolves everything into the ``world`` frame; the 2-D views into the pinhole's
image-plane frame. The time panel starts on the ``sim_time`` timeline; the ``stage`` timeline
steps through the pipeline's products (perception all happens at the capture's sim time).
"""

from __future__ import annotations

from typing import Sequence

import rerun as rr
import rerun.blueprint as rrb

from mrg_pipeline.replay import entities as E
from mrg_pipeline.replay.load import EpisodeContext


def eye_of(ctx: EpisodeContext | None) -> rrb.EyeControls3D | None:
    """An orbit eye above and beside the table, looking at the objects (None without a scene)."""
    if ctx is None or ctx.scene is None or not ctx.scene.objects:
        return None
    xs = [o.pose.position.x for o in ctx.scene.objects]
    ys = [o.pose.position.y for o in ctx.scene.objects]
    target = (0.75 * sum(xs) / len(xs), sum(ys) / len(ys), 0.08)
    position = (target[0] + 0.35, target[1] - 0.75, target[2] + 0.55)
    return rrb.EyeControls3D(position=position, look_target=target, eye_up=(0.0, 0.0, 1.0))


def make_blueprint(ctx: EpisodeContext | None = None, others: Sequence[EpisodeContext] = (), *,
                   follow: bool = False, tabs: dict[str, int] | None = None) -> rrb.Blueprint:
    """The replay blueprint. One blueprint serves every recording of the application, so it
    is made for all the episodes opened together: ``ctx`` (the first, whose scene places the
    3-D eye) and ``others`` (whose robots' collision geometry is hidden too).

    ``follow`` puts the time cursor at the end of the data and keeps it there (a replay cut
    with ``--until`` then shows its moment; by default the viewer plays a file from its start
    and follows a live stream). ``tabs`` picks the open tab of the ``"camera"``, ``"plots"``
    and ``"logs"`` tab groups (index; default 0 each)."""
    tabs = tabs or {}
    plane = E.IMAGE_PLANE_FRAME
    robots = sorted({c.robot_name for c in ([ctx] if ctx is not None else []) + list(others) if c.robot_name})
    hidden = [f"- {E.ROBOT}/{r}/collision_geometries/**" for r in robots]  # drawn over the visuals
    world = rrb.Spatial3DView(
        name="3-D world",
        origin="/",
        contents=[f"+ {E.WORLD}/**", f"+ {E.ROBOT}/**", *hidden, f"+ {E.TF}", "+ /tf_static", "+ /scene_poses/**",
                  f"+ {E.CAMERA}", f"+ {E.COLOR}"],  # depth's point cloud hides the meshes: add it in the viewer
        spatial_information=rrb.SpatialInformation(target_frame=E.WORLD_FRAME,
                                                   axes=rr.ViewCoordinates.RIGHT_HAND_Z_UP, show_axes=False),
        line_grid=rrb.LineGrid3D(visible=True, spacing=0.1),
        eye_controls=eye_of(ctx),
        # URDF primitives are wireframes by default: draw the robot solid
        defaults=[rr.Boxes3D.from_fields(fill_mode="solid"), rr.Cylinders3D.from_fields(fill_mode="solid")],
    )
    camera = rrb.Spatial2DView(
        name="camera + MRG",
        origin=E.CAMERA,
        contents=[f"+ {E.COLOR}", f"+ {E.GT_BOXES}", f"+ {E.PRED_BOXES}", f"+ {E.PRED_EDGES}",
                  f"+ {E.AFFORDANCE_POINTS}"],
        spatial_information=rrb.SpatialInformation(target_frame=plane),
    )
    affordance = rrb.Spatial2DView(
        name="affordance",
        origin=E.CAMERA,
        contents=[f"+ {E.COLOR}", f"+ {E.AFFORDANCE}/**"],
        spatial_information=rrb.SpatialInformation(target_frame=plane),
    )
    depth = rrb.Spatial2DView(
        name="depth",
        origin=E.CAMERA,
        contents=[f"+ {E.DEPTH}"],
        spatial_information=rrb.SpatialInformation(target_frame=plane),
    )
    graphs = rrb.Horizontal(
        rrb.GraphView(name="predicted MRG", origin=E.GRAPH_PRED),
        rrb.GraphView(name="GT MRG", origin=E.GRAPH_GT),
    )
    plots = rrb.Tabs(
        rrb.TimeSeriesView(name="joints", origin=E.PLOTS, contents=[f"+ {E.JOINTS}/**", f"+ {E.PLANNED_JOINTS}/**"]),
        rrb.TimeSeriesView(name="gripper", origin=E.GRIPPER),
        rrb.TimeSeriesView(name="IK residuals", origin=E.IK),
        rrb.TimeSeriesView(name="outcome", origin=E.MEASUREMENTS),
        active_tab=tabs.get("plots", 0),
    )
    logs = rrb.Tabs(
        rrb.TextLogView(name="stages + outcome", origin="/log", contents=[f"+ {E.LOG_STAGES}", f"+ {E.LOG_OUTCOME}"]),
        rrb.TextLogView(name="all logs", origin="/log"),
        rrb.TextDocumentView(name="scene spec", origin="/scene/spec"),
        active_tab=tabs.get("logs", 0),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(world, plots, row_shares=[3, 1]),
            rrb.Vertical(rrb.Tabs(camera, affordance, depth, active_tab=tabs.get("camera", 0)), graphs, logs, row_shares=[3, 2, 1.3]),
            column_shares=[1.1, 1],
        ),
        rrb.TimePanel(timeline=E.TIMELINE_SIM, state="collapsed", play_state="following" if follow else None),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        auto_views=False,
    )
