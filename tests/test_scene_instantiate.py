"""Scene instantiation: determinism, placement, task choice and their errors."""

from __future__ import annotations

import numpy as np
import pytest

from mrg_pipeline.errors import PlacementError, TaskError
from mrg_pipeline.scene.instantiate import footprint_corners, instantiate, rectangles_overlap
from mrg_pipeline.scene.spec import PlacementJitterSpec, TaskSpec, load_scene, parse_scene
from mrg_pipeline.sim import layout
from mrg_pipeline.types import Relation, Triplet


def test_same_spec_and_seed_give_the_same_scene():
    spec = load_scene("kitchen-demo")
    a, b = instantiate(spec), instantiate(spec)
    assert [o.pose for o in a.objects] == [o.pose for o in b.objects]
    assert [o.params for o in a.objects] == [o.params for o in b.objects]
    assert a.triplets == b.triplets and a.task == b.task
    c = instantiate(spec.with_overrides(seed=spec.seed + 1))
    assert [o.pose for o in c.objects] != [o.pose for o in a.objects]


def test_placement_jitter_moves_each_object_within_its_radius_and_nothing_else():
    spec = load_scene("kitchen-demo")
    plain = instantiate(spec)
    radius = 2.0e-6
    moved = instantiate(spec.with_overrides(placement_jitter=PlacementJitterSpec(1, radius * 1e6)))
    again = instantiate(spec.with_overrides(placement_jitter=PlacementJitterSpec(1, radius * 1e6)))
    other = instantiate(spec.with_overrides(placement_jitter=PlacementJitterSpec(2, radius * 1e6)))
    assert [o.pose for o in moved.objects] == [o.pose for o in again.objects]  # deterministic per seed
    for a, b, c in zip(plain.objects, moved.objects, other.objects):
        shift = np.hypot(b.pose.p[0] - a.pose.p[0], b.pose.p[1] - a.pose.p[1])
        assert 0.0 < shift <= radius
        assert b.pose.p[2] == a.pose.p[2] and b.pose.q == a.pose.q and b.params == a.params
        assert b.pose != c.pose  # another seed, another shift
    assert moved.triplets == plain.triplets and moved.task == plain.task


def test_a_jitter_that_pushes_an_object_off_the_table_is_refused():
    def apple_at(x: float):
        return parse_scene({"name": "edge", "seed": 1, "task": "auto",
                            "objects": [{"category": "apple", "pose": {"x": x, "y": 0.1}},
                                        {"category": "bowl", "pose": {"x": 0.4, "y": -0.2}}]}, source="edge.yaml")

    model = instantiate(apple_at(0.5)).objects[0].model
    reach = footprint_corners(model, 0.0, 0.0, 0.0)[:, 0].max()
    spec = apple_at(layout.TABLE.x1 - reach - 0.0002)  # 0.2 mm inside the table's edge
    instantiate(spec)
    for seed in range(1, 40):
        try:
            instantiate(spec.with_overrides(placement_jitter=PlacementJitterSpec(seed, 1000.0)))
        except PlacementError as err:
            assert "placement_jitter" in str(err) and "objects[0]" in str(err)
            return
    pytest.fail("no jitter seed moved the apple off the table")


def test_kitchen_demo_has_its_task_and_a_few_relationships():
    scene = instantiate(load_scene("kitchen-demo"))
    assert scene.task == Triplet(0, Relation.SCOOP, 1)
    assert 3 <= len(scene.triplets) <= 12
    assert Triplet(3, Relation.CUT, 4) in scene.triplets  # knife cuts apple


def test_placed_objects_are_disjoint_and_in_the_workspace():
    for seed in range(5):
        scene = instantiate(load_scene("kitchen-demo").with_overrides(seed=seed))
        rects = []
        for o in scene.objects:
            yaw = 2 * np.arctan2(o.pose.q[3], o.pose.q[0])
            corners = footprint_corners(o.model, o.pose.p[0], o.pose.p[1], yaw)
            assert all(layout.WORKSPACE.contains(x, y) for x, y in corners)
            rects.append(corners)
        for i in range(len(rects)):
            for j in range(i + 1, len(rects)):
                assert not rectangles_overlap(rects[i], rects[j])


def test_rectangle_overlap_by_hand():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert rectangles_overlap(square, square + 0.5)
    assert not rectangles_overlap(square, square + [1.01, 0])
    diamond = np.array([[1.6, 0.5], [2.1, 1.0], [1.6, 1.5], [1.1, 1.0]])
    assert not rectangles_overlap(square, diamond)  # bounding boxes overlap, shapes do not


def test_explicit_overlapping_poses_are_refused():
    data = {
        "name": "clash",
        "objects": [
            {"category": "bowl", "pose": {"x": 0.4, "y": 0.0}},
            {"category": "pot", "pose": {"x": 0.42, "y": 0.0}},
            {"category": "apple"},
        ],
    }
    with pytest.raises(PlacementError) as err:
        instantiate(parse_scene(data, source="clash.yaml"))
    assert err.value.field == "objects[1].pose"


def test_too_many_large_objects_do_not_fit():
    data = {"name": "crowd", "objects": [{"category": "pan"}] * 7}
    with pytest.raises(PlacementError, match="no free place"):
        instantiate(parse_scene(data))


def test_a_task_that_is_not_gt_is_refused():
    spec = load_scene("kitchen-demo")
    with pytest.raises(TaskError, match="not a GT triplet"):
        instantiate(spec.with_overrides(task=TaskSpec(relation=Relation.CUT, subject=0, object=4)))


def test_auto_task_is_drawn_from_allowed_relations():
    spec = load_scene("kitchen-demo").with_overrides(task=TaskSpec(allowed=(Relation.CUT,)))
    scene = instantiate(spec)
    assert scene.task.relation is Relation.CUT and scene.task in scene.triplets
