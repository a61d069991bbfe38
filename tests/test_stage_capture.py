"""Capture: real SAPIEN rendering of a settled scene; depth geometry and GT from the masks."""

from __future__ import annotations

import numpy as np
import pytest

from mrg_pipeline.scene.instantiate import instantiate
from mrg_pipeline.scene.spec import load_scene
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.world import World
from mrg_pipeline.stages.capture import capture, mask_box
from mrg_pipeline.types import AFFORDANCES, Box


@pytest.fixture(scope="module")
def captured():
    scene = instantiate(load_scene("kitchen-demo"))
    world = World(scene, layout.camera_pose())
    report = world.settle()
    cap, gt = capture(world, np.random.default_rng(0))
    return world, report, cap, gt


def test_mask_box_by_hand():
    m = np.zeros((5, 6), bool)
    assert mask_box(m) is None
    m[1, 2] = True
    assert mask_box(m) == Box(2, 1, 2, 1)  # one pixel: inclusive corners coincide
    m[3, 4] = True
    assert mask_box(m) == Box(2, 1, 4, 3)


def test_capture_is_a_d435i_frame(captured):
    _, report, cap, _ = captured
    assert report.settled and report.max_motion_m <= 0.001
    assert cap.rgb.shape == (480, 640, 3) and cap.rgb.dtype == np.uint8
    assert cap.depth.shape == (480, 640) and cap.depth.dtype == np.float32
    assert cap.intrinsics == layout.D435I_COLOR
    assert cap.rgb.std() > 10  # a real image, not a blank one


def test_depth_back_projects_the_table_onto_its_plane(captured):
    world, _, cap, _ = captured
    top_ids = [s.per_scene_id for s in world.table_render_shapes("table_top")]
    frame = world.camera.render(world.sim)
    table = np.isin(frame.shape_ids, top_ids) & (cap.depth > 0)
    assert table.sum() > 20_000
    v, u = np.nonzero(table)
    z = cap.depth[v, u].astype(float)
    k = cap.intrinsics
    pts_cam = np.column_stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z, np.ones_like(z)])
    pts_world = pts_cam @ cap.camera_pose.matrix().T
    heights = pts_world[:, 2]
    assert abs(np.median(heights)) < 0.003
    assert np.percentile(np.abs(heights), 99) < 0.003


def test_gt_boxes_are_the_tight_boxes_of_the_instance_masks(captured):
    world, _, _, gt = captured
    assert set(gt.boxes) == set(range(len(world.objects)))  # every object of the demo is visible
    for index, box in gt.boxes.items():
        mask = gt.instance_mask == index
        v, u = np.nonzero(mask)
        assert (box.x0, box.y0, box.x1, box.y1) == (u.min(), v.min(), u.max(), v.max())
        inside = np.zeros_like(mask)
        inside[int(box.y0) : int(box.y1) + 1, int(box.x0) : int(box.x1) + 1] = True
        assert not np.any(mask & ~inside)


def test_part_mask_labels_the_objects_affordances(captured):
    world, _, _, gt = captured
    assert gt.part_mask.max() < len(AFFORDANCES)
    spoon = gt.instance_mask == 0
    labels = {AFFORDANCES[i] for i in np.unique(gt.part_mask[spoon])}
    assert {"grasp", "scoop"} <= labels
    assert np.all(gt.part_mask[gt.instance_mask < 0] == 0)  # nothing but objects carries parts
