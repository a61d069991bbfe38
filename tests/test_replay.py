"""``mrg-replay`` and the ``mrg_pipeline.replay`` modules (DESIGN §9).

End to end on synthetic episodes (every topic): the saved ``.rrd`` passes ``rerun rrd
verify``, ``rerun rrd print`` lists the expected entities, the blueprint is a valid ``.rbl``,
several files become several recordings, a cut file replays and says it is partial, a
missing file is one line and a non-zero exit. Then unit tests of load, frames, graph, meshes
and log helpers (sections below, one per module).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import rerun_cli

from mrg_pipeline.cli.replay import main
from mrg_pipeline.record import topics
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.synthetic import TWO_LINK_URDF, write_synthetic_episode
from mrg_pipeline.record.writer import EpisodeWriter
from mrg_pipeline.replay import entities as E
from mrg_pipeline.replay import graph as G
from mrg_pipeline.replay.blueprint import make_blueprint
from mrg_pipeline.replay.frames import FrameTree, pose_matrix
from mrg_pipeline.replay.load import PIPELINE_STAGES, StageSpan, StageTimeline, open_episode
from mrg_pipeline.replay.log import _paste, recording_id_for, replay_file, tool_frame_of
from mrg_pipeline.replay.meshes import fallback_box, object_meshes, vertex_normals


RERUN = rerun_cli.RERUN
_STORE = re.compile(r'StoreId\(\s*Recording,\s*"([^"]+)",\s*"([^"]+)",?\s*\)', re.S)
_rerun = rerun_cli.run_rerun
_entities = rerun_cli.entities


def _recordings(rrd: Path) -> set[str]:
    return {rid for app, rid in _STORE.findall(_rerun("rrd", "print", str(rrd)).stdout) if app == E.APPLICATION_ID}


@pytest.fixture(scope="module")
def episode(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_synthetic_episode(tmp_path_factory.mktemp("replay") / "ep.mcap", steps=60, image_every=30).path


@pytest.fixture(scope="module")
def saved(episode: Path) -> Path:
    out = episode.with_suffix(".rrd")
    assert main([str(episode), "--save", str(out), "--quiet"]) == 0
    return out


# -- mrg-replay end to end ------------------------------------------------------------------


def test_saved_rrd_passes_rrd_verify(saved: Path) -> None:
    _rerun("rrd", "verify", str(saved))


def test_rrd_print_lists_the_expected_entities(saved: Path) -> None:
    ent = _entities(saved)
    expect = {
        E.TF: {"Transform3D:child_frame", "Transform3D:parent_frame", "Transform3D:translation"},
        E.CAMERA: {"Pinhole:image_from_camera", "Pinhole:child_frame", "Pinhole:image_plane_distance"},
        E.COLOR: {"EncodedImage:blob", "CoordinateFrame:frame"},
        E.DEPTH: {"DepthImage:buffer", "DepthImage:meter"},
        E.PRED_BOXES: {"Boxes2D:half_sizes", "Boxes2D:labels"},
        E.PRED_EDGES: {"LineStrips2D:strips", "LineStrips2D:labels"},
        E.GT_BOXES: {"Boxes2D:half_sizes"},
        E.AFFORDANCE_MASK: {"SegmentationImage:buffer", "AnnotationContext:context"},  # one entity: see log.py
        E.AFFORDANCE_POINTS: {"Points2D:positions"},
        E.GRAPH_PRED: {"GraphNodes:node_ids", "GraphNodes:labels", "GraphEdges:edges"},
        E.GRAPH_GT: {"GraphNodes:node_ids", "GraphEdges:edges"},
        E.GRASP_POINT: {"Points3D:positions"},
        E.GRASP_AXIS: {"Arrows3D:vectors"},
        E.EFFECT_POINT: {"Points3D:positions"},
        E.WAYPOINTS: {"Points3D:positions", "Points3D:labels"},
        E.PLANNED_PATH: {"LineStrips3D:strips"},
        E.TOOL_PATH: {"LineStrips3D:strips"},
        E.BEADS: {"Points3D:positions"},
        f"{E.JOINTS}/joint1": {"Scalars:scalars"},
        f"{E.PLANNED_JOINTS}/joint2": {"Scalars:scalars"},
        E.GRIPPER: {"Scalars:scalars"},
        f"{E.IK}/position_error_mm": {"Scalars:scalars"},
        f"{E.MEASUREMENTS}/fraction_inside": {"Scalars:scalars"},
        E.LOG_STAGES: {"TextLog:text"},
        E.LOG_OUTCOME: {"TextLog:text"},
        f"{E.OBJECTS}/cup_0/box": {"Boxes3D:half_sizes", "CoordinateFrame:frame"},  # synthetic params: a box
        "/robot/two_link/visual_geometries/link2/visual_0": {"CoordinateFrame:frame"},  # the URDF
    }
    for entity, columns in expect.items():
        assert entity in ent, f"{entity} missing; have {sorted(ent)}"
        assert columns <= ent[entity], (entity, ent[entity])


def test_timelines_are_sim_time_and_stage(saved: Path) -> None:
    out = _rerun("rrd", "print", "-vvv", "--entity", E.LOG_STAGES, str(saved)).stdout
    assert E.TIMELINE_SIM in out and E.TIMELINE_STAGE in out
    assert "log_time" not in out and "1970" not in out


def test_blueprint_is_a_valid_rbl(tmp_path: Path, episode: Path) -> None:
    _, ctx = open_episode(episode)
    rbl = tmp_path / "replay.rbl"
    make_blueprint(ctx).save(E.APPLICATION_ID, rbl)
    _rerun("rrd", "verify", str(rbl))
    ent = _entities(rbl)
    assert "/viewport" in ent and any(e.startswith("/view/") for e in ent)
    views = _rerun("rrd", "print", "-vvv", str(rbl)).stdout
    for kind in ("3D", "2D", "Graph", "TimeSeries", "TextLog"):
        assert kind in views, kind


def test_several_files_give_several_recordings(tmp_path: Path) -> None:
    a = write_synthetic_episode(tmp_path / "a.mcap", steps=20, image_every=10, seed=1).path
    b = write_synthetic_episode(tmp_path / "b.mcap", steps=20, image_every=10, seed=2,
                                info={"method": "dkg"}).path
    out = tmp_path / "both.rrd"
    assert main([str(a), str(b), "--save", str(out), "--quiet"]) == 0
    _rerun("rrd", "verify", str(out))
    ids = _recordings(out)
    assert ids == {recording_id_for(open_episode(a)[1]), recording_id_for(open_episode(b)[1])}


def test_a_cut_file_replays_what_it_holds_and_says_partial(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    full = write_synthetic_episode(tmp_path / "long.mcap", steps=400, image_every=25).path
    data = full.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    out = tmp_path / "cut.rrd"
    assert main([str(cut), "--save", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "partial" in err and "cut.mcap" in err
    _rerun("rrd", "verify", str(out))
    assert E.TF in _entities(out)
    log = _rerun("rrd", "print", "-vvv", "--entity", E.LOG_REPLAY, str(out)).stdout
    assert "partial episode file" in log
    report = replay_file(cut, tmp_path / "cut2.rrd")
    assert report.partial and report.problem and report.messages > 0


def test_until_replays_only_up_to_a_sim_time(tmp_path: Path, episode: Path) -> None:
    out = tmp_path / "cut.rrd"
    assert main([str(episode), "--save", str(out), "--until", "0.5", "--quiet"]) == 0
    _rerun("rrd", "verify", str(out))
    ent = _entities(out)
    assert E.TF in ent and E.COLOR in ent and E.PRED_BOXES in ent  # perception is at t = 0 here
    assert not any(e.startswith(E.MEASUREMENTS) for e in ent)  # the outcome (t = 1.18 s) is cut
    times = _rerun("rrd", "print", "-vvv", "--entity", f"{E.PLANNED_JOINTS}/joint1", str(out)).stdout
    planned = [float(x) for x in re.findall(r"PT([0-9.]+)S", times)]
    assert planned and max(planned) <= 0.5  # the planned trajectory (sent as columns) is cut too
    log = _rerun("rrd", "print", "-vvv", "--entity", E.LOG_REPLAY, str(out)).stdout
    assert "replay cut at sim time 0.500 s" in log
    full = replay_file(episode, tmp_path / "full.rrd")
    cut = replay_file(episode, tmp_path / "cut2.rrd", until_ns=500_000_000)
    assert 0 < cut.messages < full.messages


def test_until_must_be_a_time(tmp_path: Path, episode: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(episode), "--save", str(tmp_path / "x.rrd"), "--until", "-1"]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--until" in err


def test_a_missing_file_is_one_line_and_nonzero(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main([str(tmp_path / "nope.mcap"), "--save", str(tmp_path / "x.rrd")])
    err = capsys.readouterr().err.strip()
    assert rc != 0
    assert len(err.splitlines()) == 1 and err.startswith("mrg-replay: error:") and "nope.mcap" in err
    assert not (tmp_path / "x.rrd").exists()


def test_a_file_that_is_not_mcap_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    assert main([str(bad), "--save", str(tmp_path / "x.rrd")]) != 0
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_an_episode_with_few_topics_replays(tmp_path: Path) -> None:
    from mrg_pipeline.record import foxglove as fx
    from mrg_pipeline.types import Pose

    w = EpisodeWriter(tmp_path / "few.mcap", {"episode_id": "few"})
    w.write_robot_description(TWO_LINK_URDF, 0)
    w.write_proto(topics.TF, fx.frame_transforms(0, [("world", "base_link", Pose())]), 0)
    w.write_proto(topics.STAGE, mrg_pb2.StageEvent(stage="mrg", status="not available"), 0)
    path = w.close({"status": "finished"})
    report = replay_file(path, tmp_path / "few.rrd")
    assert not report.partial
    assert topics.MRG_GRAPH in report.missing_topics and topics.CAMERA_COLOR in report.missing_topics
    _rerun("rrd", "verify", str(tmp_path / "few.rrd"))


# -- load.py ---------------------------------------------------------------------------------


def test_stage_timeline_orders_products_and_continuous_topics() -> None:
    spans = [StageSpan("scene", "ok", 0, 1_000, 0, ""), StageSpan("capture", "ok", 1_000, 1_000, 0, ""),
             StageSpan("execute", "ok", 2_000, 9_000, 0, ""), StageSpan("custom", "ok", 9_000, 9_500, 0, "")]
    tl = StageTimeline(spans)
    assert tl.names[: len(PIPELINE_STAGES)] == PIPELINE_STAGES and tl.names[-1] == "custom"
    assert tl.index_at(topics.CAMERA_COLOR, 1_000) == PIPELINE_STAGES.index("capture")
    assert tl.index_at(topics.MOTION_PLAN, 1_000) == PIPELINE_STAGES.index("motion")
    assert tl.index_at(topics.TF, 500) == 0  # settling, inside the scene stage
    assert tl.index_at(topics.TF, 1_000) == 0  # the first stage holding the time wins
    assert tl.index_at(topics.JOINT_STATES, 5_000) == PIPELINE_STAGES.index("execute")
    assert tl.index_at(topics.TF, 1_500) == PIPELINE_STAGES.index("capture")  # after capture ended
    assert StageTimeline([]).index_at(topics.TF, 123) == 0


def test_open_episode_reads_the_context(episode: Path) -> None:
    reader, ctx = open_episode(episode)
    assert ctx.scene is not None and ctx.calibration is not None and ctx.graph is not None
    assert ctx.task is not None and ctx.gt_graph is not None and not ctx.partial
    assert ctx.total_messages == sum(reader.counts().values()) and ctx.missing_topics == []
    assert [s.name for s in ctx.stages.spans][:2] == ["scene", "capture"]


# -- frames.py -------------------------------------------------------------------------------


def test_frame_tree_composes_to_the_world() -> None:
    tree = FrameTree("world")
    half = np.sqrt(0.5)
    tree.set("world", "a", pose_matrix((1.0, 0.0, 0.0), (half, 0.0, 0.0, half)))  # +90° about z
    tree.set("a", "b", pose_matrix((1.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)))
    world = tree.world("b")
    assert world is not None and np.allclose(world[:3, 3], [1.0, 1.0, 0.0])
    assert tree.world("unknown") is None and tree.depth("b") == 2
    tree.set("b", "a", np.eye(4))  # a loop
    assert tree.world("a") is None


# -- graph.py --------------------------------------------------------------------------------


def _two_node_graph() -> mrg_pb2.Graph:
    g = mrg_pb2.Graph(threshold=0.3)
    g.nodes.add(box=mrg_pb2.Box(x0=0, y0=0, x1=9, y1=9), score=0.9, object_index=-1)
    g.nodes.add(box=mrg_pb2.Box(x0=100, y0=0, x1=109, y1=9), score=0.8, object_index=-1)
    for rank, (rel, score) in enumerate([("pour", 0.8), ("contain", 0.1), ("scoop", 0.05)]):
        g.edges.add(subject=0, object=1, relation=rank + 1, relation_name=rel, score=score, rank=rank)
    return g


def test_graph_layout_adds_a_labelled_relation_node_per_edge_and_highlights_the_task() -> None:
    g = _two_node_graph()
    lay = G.graph_layout(g, ["a", "b"], task_edge=2, max_edges=1)
    assert lay.node_ids == ["n0", "n1", "e0", "e2"]  # the best edge, and the task edge always
    assert lay.labels[2] == "pour 0.80" and lay.labels[3].startswith("TASK scoop")
    assert lay.colors[3] == G.TASK_COLOR and lay.radii[3] > lay.radii[2]
    assert lay.edges == [("n0", "e0"), ("e0", "n1"), ("n0", "e2"), ("e2", "n1")]
    assert lay.positions[2] != lay.positions[3]  # parallel edges spread apart


def test_iou_labels_and_task_edges() -> None:
    g = _two_node_graph()
    gt = mrg_pb2.Graph()
    gt.nodes.add(box=mrg_pb2.Box(x0=0, y0=0, x1=9, y1=9), object_index=0)
    gt.nodes.add(box=mrg_pb2.Box(x0=100, y0=0, x1=109, y1=9), object_index=1)
    gt.edges.add(subject=0, object=1, relation=2, relation_name="contain")
    assert G.iou(g.nodes[0].box, gt.nodes[0].box) == pytest.approx(1.0)
    assert G.iou(g.nodes[0].box, gt.nodes[1].box) == 0.0
    assert G.node_labels(g, ["cup", "bowl"], gt) == ["#0 cup 0.90", "#1 bowl 0.80"]
    assert G.node_labels(gt, ["cup", "bowl"]) == ["cup", "bowl"]
    task = mrg_pb2.Task(relation=2, subject=0, object=1, matched_edge=1)
    assert G.gt_task_edge(gt, task) == 0 and G.predicted_task_edge(g, task) == 1
    assert G.predicted_task_edge(g, mrg_pb2.Task()) is None


# -- meshes.py -------------------------------------------------------------------------------


def test_vertex_normals_of_a_flat_triangle_point_up() -> None:
    n = vertex_normals(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32), np.array([[0, 1, 2]], np.uint32))
    assert np.allclose(n, [[0, 0, 1]] * 3)


def test_object_meshes_rebuild_a_library_object_or_say_why() -> None:
    bad = mrg_pb2.SceneObject(name="x", category="no-such-category", split="seen", footprint_radius=0.05, height=0.1)
    parts, why = object_meshes(bad)
    assert parts == [] and why
    centre, half = fallback_box(bad)
    assert np.allclose(centre, [0, 0, 0.05]) and np.allclose(half, [0.05, 0.05, 0.05])
    from mrg_pipeline.scene.library import make_instance

    model = make_instance("cup", "seen", np.random.default_rng(3))
    obj = mrg_pb2.SceneObject(name="cup_0", category="cup", split="seen")
    for key, value in model.params.items():
        if isinstance(value, str):
            obj.text_params[key] = value
        else:
            obj.params[key] = float(value)
    parts, why = object_meshes(obj)
    assert why == "" and len(parts) == len(model.parts)
    assert all(p.vertices.shape[1] == 3 and len(p.normals) == len(p.vertices) for p in parts)
    assert np.array_equal(parts[0].vertices, np.asarray(model.parts[0].vertices, np.float32))


# -- log.py ----------------------------------------------------------------------------------


def test_tool_frame_of_a_urdf() -> None:
    assert tool_frame_of(TWO_LINK_URDF) == "link2"
    assert tool_frame_of('<robot name="r"><link name="a"/><link name="tool_frame"/></robot>') == "tool_frame"
    assert tool_frame_of("not xml") is None


def test_paste_writes_a_crop_mask_into_the_image() -> None:
    full = np.zeros((20, 30), np.uint8)
    _paste(full, np.full((5, 4), 2, np.uint8), mrg_pb2.Box(x0=10, y0=2, x1=13, y1=6))
    assert full[2:7, 10:14].min() == 2 and full.sum() == 2 * 20
    _paste(full, np.full((3, 3), 1, np.uint8), mrg_pb2.Box(x0=25, y0=15, x1=34, y1=24))  # resized and clipped
    assert full[15:, 25:].min() == 1 and full[:, :25].max() == 2


def test_recording_ids_differ_per_file(tmp_path: Path, episode: Path) -> None:
    copy = tmp_path / "copy.mcap"
    copy.write_bytes(episode.read_bytes())
    assert recording_id_for(open_episode(episode)[1]) != recording_id_for(open_episode(copy)[1])
    assert recording_id_for(open_episode(episode)[1]) == recording_id_for(open_episode(episode)[1])

