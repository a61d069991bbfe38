"""The shipped AR-Net checkpoint as the MRG method: it loads without pickle, its sidecar describes
it, and on a real SAPIEN capture of each relation's test scene it builds an MRG that recognises
the task from the RGB image alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mrg_pipeline.boxes import iou
from mrg_pipeline.methods import make_method
from mrg_pipeline.methods.arnet import (DEFAULT_VARIANT, HANDLE_FRACTION, WORKING_END_FRACTION, default_checkpoint,
                                        shows)
from mrg_pipeline.models.arnet import VARIANTS
from mrg_pipeline.models.checkpoint import file_hash, load_arnet, load_checkpoint
from mrg_pipeline.scene.instantiate import instantiate
from mrg_pipeline.scene.spec import load_scene
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.world import World
from mrg_pipeline.stages.capture import capture
from mrg_pipeline.stages.affordance import HANDLE_PARTS, TOOL_ENDS, PartMask, needed_parts
from mrg_pipeline.stages.recognition import recognise
from mrg_pipeline.types import AFFORDANCES, Box, TaskRequest


def test_shipped_checkpoint_is_small_and_described_by_its_sidecar():
    path = default_checkpoint(DEFAULT_VARIANT)
    assert path.is_file() and path.stat().st_size < 8 * 1024 * 1024
    _, meta = load_checkpoint(path)
    assert meta["sha256"] == file_hash(path)
    assert meta["config"]["variant"] == "att+ct" and 0.0 < meta["threshold"] < 1.0
    assert len(meta["data_hash"]) == 64 and meta["images"] >= 988
    for split in ("seen_test", "intra", "inter"):
        assert set(meta["evaluation"][split]) >= {"PR@1", "PR@5", "RR@1", "RR@5"}
    # its relation head reads part evidence: the RGB-only segmenter ships beside it, by a relative path
    assert meta["config"]["part_evidence"] == "mean+max"
    segmenter = path.parent / meta["part_evidence"]["path"]
    assert not Path(meta["part_evidence"]["path"]).is_absolute() and segmenter.is_file()
    assert file_hash(segmenter) == meta["part_evidence"]["sha256"]
    assert load_checkpoint(segmenter, "affnet")[1]["config"]["use_depth"] is False


@pytest.mark.parametrize("variant", VARIANTS)
def test_each_variant_ships_a_checkpoint_that_loads_with_its_segmenter(variant):
    net, meta = load_arnet(default_checkpoint(variant))
    assert net.cfg.variant == meta["variant"] == variant and net.evidence is not None
    assert meta["part_evidence"]["sha256"] == load_checkpoint(default_checkpoint(), "arnet")[1]["part_evidence"]["sha256"]
    assert set(meta["evaluation"]["seen_test"]) >= {"PR@1", "PR@5", "RR@1", "RR@5"}


@pytest.mark.parametrize("scene_name", ["kitchen-demo", "relation-pour", "relation-cut"])
def test_arnet_recognises_the_task_of_a_rendered_scene(scene_name):
    spec = load_scene(scene_name)
    scene = instantiate(spec)
    world = World(scene, layout.camera_pose())
    world.settle()
    cap, gt = capture(world, np.random.default_rng(spec.seed))
    method = make_method("arnet", gt)
    graph = method.build_mrg(cap)
    assert graph.method == "arnet" and graph.checkpoint == method.checkpoint == file_hash(default_checkpoint())
    assert graph.threshold == pytest.approx(method.threshold)
    t = scene.task
    rec = recognise(graph, TaskRequest(t, gt.boxes[t.subject], gt.boxes[t.object]))
    assert rec.recognised, rec.message
    edge = graph.edges[rec.matched_edge]
    assert edge.relation is t.relation and edge.score >= graph.threshold


def _relation_scene(name: str):
    """A relation test scene's spec, settled capture, GT and the shipped arnet method."""
    spec = load_scene(name)
    world = World(instantiate(spec), layout.camera_pose())
    world.settle()
    cap, gt = capture(world, np.random.default_rng(spec.seed))
    return spec, cap, gt, make_method("arnet", gt)


def test_a_tools_crop_that_lost_its_working_part_is_grown_back_to_it():
    # relation-scoop's spoon (a vertical box, its head at the bottom): a detection cut to its
    # top 60 % shows no head, and the crop is grown in depth until it does; one cut to the
    # bottom 60 % shows the head and is segmented as detected, as is every box asked for no part
    spec, cap, gt, method = _relation_scene("relation-scoop")
    spoon, bowl = gt.boxes[spec.task.subject], gt.boxes[spec.task.object]
    h = round(0.6 * (spoon.y1 - spoon.y0))
    handle, head = Box(spoon.x0, spoon.y0, spoon.x1, spoon.y0 + h), Box(spoon.x0, spoon.y1 - h, spoon.x1, spoon.y1)
    assert not shows(method.segmenter.segment(cap, handle), ("scoop",))
    grown = method.segment(cap, handle, (("scoop",),))
    assert shows(grown, ("scoop",)) and grown.box.y1 > handle.y1
    assert iou(grown.box, spoon) > 0.85 > iou(handle, spoon)
    assert grown.labels.shape == (int(grown.box.y1) - int(grown.box.y0) + 1, int(grown.box.x1) - int(grown.box.x0) + 1)
    assert method.segment(cap, head, (("scoop",),)).box == head
    assert method.segment(cap, handle).box == handle
    cut_bowl = Box(bowl.x0, bowl.y0, bowl.x0 + round(0.6 * (bowl.x1 - bowl.x0)), bowl.y1)
    assert method.segment(cap, cut_bowl).box == cut_bowl


def test_a_working_end_must_cover_more_of_the_crop_than_a_handle():
    # 1000 labelled pixels: a ladle's head on 8 % of them (paper-val-inter-13's box: 6.3 %) is
    # cut short, a cleaver's handle on 8 % (paper-val's: 6.9, 7.9 %) is shown
    assert HANDLE_FRACTION < 0.08 < WORKING_END_FRACTION
    labels = np.full((20, 50), AFFORDANCES.index("grasp"), np.uint8)
    labels.reshape(-1)[:80] = AFFORDANCES.index("scoop")
    head = PartMask(Box(0, 0, 49, 19), labels)
    assert not shows(head, TOOL_ENDS) and shows(head, HANDLE_PARTS)
    labels = np.full((20, 50), AFFORDANCES.index("cut"), np.uint8)
    labels.reshape(-1)[:80] = AFFORDANCES.index("grasp")
    cleaver = PartMask(Box(0, 0, 49, 19), labels)
    assert shows(cleaver, TOOL_ENDS) and shows(cleaver, HANDLE_PARTS)
    labels.reshape(-1)[:] = AFFORDANCES.index("cut")
    labels.reshape(-1)[:40] = AFFORDANCES.index("grasp")  # 4 %: a box that held only the blade
    assert not shows(PartMask(Box(0, 0, 49, 19), labels), HANDLE_PARTS)


def test_a_tools_crop_that_lost_its_handle_is_grown_toward_it():
    # relation-cut's knife (a vertical box, its handle at the top): a detection cut to its
    # bottom half shows the blade and no handle (paper-inter-11's cleaver), and is grown in depth
    # until the handle shows; cut to its bottom 60 % it shows some handle and stays as detected
    spec, cap, gt, method = _relation_scene("relation-cut")
    knife = gt.boxes[spec.task.subject]
    needs = needed_parts(spec.task.relation)
    blade = Box(knife.x0, knife.y0 + round(0.5 * (knife.y1 - knife.y0)), knife.x1, knife.y1)
    assert not shows(method.segmenter.segment(cap, blade), HANDLE_PARTS)
    grown = method.segment(cap, blade, needs)
    assert shows(grown, HANDLE_PARTS) and grown.box.y0 < blade.y0
    assert iou(grown.box, knife) > 0.7 > iou(blade, knife) + 0.15
    longer = Box(knife.x0, knife.y0 + round(0.4 * (knife.y1 - knife.y0)), knife.x1, knife.y1)
    assert method.segment(cap, longer, needs).box == longer
