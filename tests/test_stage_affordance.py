"""Affordance points: region middles by hand, and the oracle's points on a real capture."""

from __future__ import annotations

import numpy as np
import pytest

from mrg_pipeline.methods import make_method
from mrg_pipeline.scene.instantiate import instantiate
from mrg_pipeline.scene.spec import load_scene
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.world import World
from mrg_pipeline.stages.affordance import AffordanceError, affordance_points, region_point
from mrg_pipeline.stages.capture import capture
from mrg_pipeline.types import Relation


def test_region_middles_by_hand():
    rect = np.zeros((11, 21), bool)
    rect[2:9, 3:18] = True  # rows 2..8, cols 3..17: centre (5, 10)
    for choice in ("centroid", "medoid"):
        assert region_point(rect, choice) == (5, 10)
    square = np.zeros((11, 11), bool)
    square[2:9, 2:9] = True
    assert region_point(square, "peak") == (5, 5)
    ring = np.zeros((21, 21), bool)
    yy, xx = np.mgrid[:21, :21]
    r = np.hypot(yy - 10, xx - 10)
    ring[(r >= 6) & (r <= 8)] = True
    p = region_point(ring, "centroid")  # the mean (10, 10) is not in the ring: nearest ring pixel
    assert ring[p] and abs(np.hypot(p[0] - 10, p[1] - 10) - 6) < 0.5
    with pytest.raises(AffordanceError):
        region_point(np.zeros((3, 3), bool), "peak")
    with pytest.raises(AffordanceError, match="unknown point choice"):
        region_point(rect, "mode")


def _world_vertices(world, index, part):
    pose = world.objects[index].entity.get_pose().to_transformation_matrix()
    v = world.objects[index].model.part(part).vertices
    return v @ pose[:3, :3].T + pose[:3, 3]


@pytest.fixture(scope="module")
def demo():
    scene = instantiate(load_scene("kitchen-demo"))
    world = World(scene, layout.camera_pose())
    world.settle()
    cap, gt = capture(world, np.random.default_rng(0))
    return world, cap, gt


@pytest.mark.parametrize("choice", ["centroid", "medoid", "peak"])
def test_oracle_scoop_points_lie_on_the_right_parts(demo, choice):
    world, cap, gt = demo
    oracle = make_method("oracle", ground_truth=gt)
    sub, obj = oracle.segment(cap, gt.boxes[0]), oracle.segment(cap, gt.boxes[1])
    pts = affordance_points(Relation.SCOOP, sub, obj, cap, choice)
    handle = _world_vertices(world, 0, "handle")
    assert np.min(np.linalg.norm(handle - np.array(pts.grasp_point), axis=1)) < 0.006
    # the grasp axis runs along the spoon, toward its head
    head = _world_vertices(world, 0, "head").mean(axis=0)
    along = head - np.array(pts.grasp_point)
    assert np.dot(pts.grasp_axis, along / np.linalg.norm(along)) > 0.9
    # the effect point is in the bowl's contain region, near its middle
    bowl = world.objects[1].entity.get_pose().p
    assert np.linalg.norm(np.array(pts.effect_point[:2]) - bowl[:2]) < 0.2 * world.objects[1].model.opening_radius
    assert pts.effect_part == "contain" and pts.grasped == "subject"
    assert pts.target_top_z == pytest.approx(world.objects[1].model.height, abs=0.01)


def test_contents_point_is_where_the_beads_lie(demo):
    # the bowl's mask holes over its opening, lifted with depth, centre on its beads
    world, cap, gt = demo
    oracle = make_method("oracle", ground_truth=gt)
    sub, obj = oracle.segment(cap, gt.boxes[0]), oracle.segment(cap, gt.boxes[1])
    pts = affordance_points(Relation.SCOOP, sub, obj, cap)
    assert pts.contents_point is not None
    beads = world.bead_positions()
    assert np.linalg.norm(np.array(pts.contents_point[:2]) - beads[:, :2].mean(axis=0)) < 0.01
    assert pts.target_floor_z < pts.contents_point[2] < pts.target_top_z


def test_contain_grasps_the_item_and_targets_the_container(demo):
    world, cap, gt = demo
    oracle = make_method("oracle", ground_truth=gt)
    # bowl (1) contains apple (4): the apple is grasped, the bowl's interior is the target
    pts = affordance_points(Relation.CONTAIN, oracle.segment(cap, gt.boxes[1]), oracle.segment(cap, gt.boxes[4]), cap)
    apple = world.objects[4].entity.get_pose().p
    assert np.linalg.norm(np.array(pts.grasp_point[:2]) - apple[:2]) < 0.04
    assert pts.grasped == "object" and pts.effect_part == "contain"
