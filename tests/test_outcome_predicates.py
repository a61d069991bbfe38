"""Predicate measurements on hand-made traces with real library models."""

from __future__ import annotations

import numpy as np
import pytest

from mrg_pipeline.outcome.predicates import StateSample, Trace, measure
from mrg_pipeline.scene.library import make_instance
from mrg_pipeline.types import Pose, Relation, SceneObject, Triplet


def obj(index, category):
    model = make_instance(category, "seen", np.random.default_rng(index))
    return SceneObject(index, f"{category}_{index}", category, model.kind, dict(model.params), model, Pose())


CUP, BOWL, KNIFE, APPLE, SPOON = obj(0, "cup"), obj(1, "bowl"), obj(2, "knife"), obj(3, "apple"), obj(4, "spoon")
OBJECTS = [CUP, BOWL, KNIFE, APPLE, SPOON]
AT = {"cup_0": Pose((0.3, -0.2, 0)), "bowl_1": Pose((0.4, 0.1, 0)), "knife_2": Pose((0.3, 0.3, 0)),
      "apple_3": Pose((0.5, -0.1, 0)), "spoon_4": Pose((0.25, 0.0, 0))}


def sample(t, poses=AT, beads=np.zeros((0, 3)), crumbs=np.zeros((0, 3))):
    return StateSample(t, dict(poses), np.asarray(beads, float).reshape(-1, 3), np.asarray(crumbs, float).reshape(-1, 3))


def in_bowl(n):
    bottom = BOWL.model.interior.z_bottom
    return np.array([[0.4 + 0.01 * (k % 3), 0.1, bottom + 0.004 + 0.007 * (k // 3)] for k in range(n)])


def test_pour_counts_the_subjects_beads_in_the_target():
    owner = np.zeros(10, int)  # all started in the cup
    beads = np.vstack([in_bowl(6), np.tile([[0.7, 0.0, 0.003]], (4, 1))])  # 6 in the bowl, 4 on the table
    trace = Trace((sample(0), sample(1, beads=beads)), owner, np.zeros(0, int))
    assert measure(Relation.POUR, Triplet(0, Relation.POUR, 1), OBJECTS, trace) == {"fraction_in_target": pytest.approx(0.6)}


def test_cut_depth_and_motion():
    # the knife's blade lowered over the apple to 1 cm above the table, the apple pushed 2 cm
    height = APPLE.model.height
    blade_low = min(v[:, 2].min() for v in [p.vertices for p in KNIFE.model.parts if p.affordance == "cut"])
    over = Pose((0.5, -0.1, 0.01 - blade_low))
    moved = dict(AT, apple_3=Pose((0.52, -0.1, 0)))
    trace = Trace((sample(0), sample(1, dict(AT, knife_2=over)), sample(2, moved)), np.zeros(0, int), np.zeros(0, int))
    m = measure(Relation.CUT, Triplet(2, Relation.CUT, 3), OBJECTS, trace)
    assert m["blade_depth_fraction"] == pytest.approx(0.01 / height, abs=1e-6)
    assert m["object_motion_m"] == pytest.approx(0.02)
    never = Trace((sample(0), sample(1)), np.zeros(0, int), np.zeros(0, int))
    assert measure(Relation.CUT, Triplet(2, Relation.CUT, 3), OBJECTS, never)["blade_depth_fraction"] == 1.0


def test_cut_depth_is_measured_from_the_table_not_in_a_lifted_food():
    # the blade stays 0.6 of the apple's height up while the apple is lifted 2 cm on it and
    # tipped 90° (in the apple's own frame the blade then lies near its base)
    height = APPLE.model.height
    blade_low = min(v[:, 2].min() for v in [p.vertices for p in KNIFE.model.parts if p.affordance == "cut"])
    over = Pose((0.5, -0.1, 0.6 * height - blade_low))
    s, c = np.sin(np.pi / 4), np.cos(np.pi / 4)
    tipped = Pose((0.5, -0.1 - 0.5 * height, 0.02 + 0.5 * height), (c, s, 0.0, 0.0))  # 90° about x
    trace = Trace((sample(0), sample(1, dict(AT, knife_2=over)), sample(2, dict(AT, knife_2=over, apple_3=tipped))),
                  np.zeros(0, int), np.zeros(0, int))
    m = measure(Relation.CUT, Triplet(2, Relation.CUT, 3), OBJECTS, trace)
    assert m["blade_depth_fraction"] == pytest.approx(0.6, abs=1e-6)


def test_contain_centre_and_rest():
    bottom = BOWL.model.interior.z_bottom
    inside = dict(AT, apple_3=Pose((0.4, 0.1, bottom)))
    trace = Trace((sample(0), sample(10_000_000, inside), sample(20_000_000, inside)), np.zeros(0, int), np.zeros(0, int))
    assert measure(Relation.CONTAIN, Triplet(1, Relation.CONTAIN, 3), OBJECTS, trace) == {"centre_inside": 1.0, "final_speed_mps": 0.0}
    outside = Trace((sample(0), sample(10_000_000), sample(20_000_000)), np.zeros(0, int), np.zeros(0, int))
    assert measure(Relation.CONTAIN, Triplet(1, Relation.CONTAIN, 3), OBJECTS, outside)["centre_inside"] == 0.0


def test_scoop_counts_beads_on_the_head():
    head = [p for p in SPOON.model.parts if p.affordance == "scoop"][0].vertices
    centre = (head.min(axis=0) + head.max(axis=0)) / 2 + [0.25, 0.0, 0.004]
    beads = np.array([centre, centre + [0.0, 0.0, 0.2]])  # one on the head, one far above
    trace = Trace((sample(0), sample(1, beads=beads)), np.array([1, 1]), np.zeros(0, int))
    assert measure(Relation.SCOOP, Triplet(4, Relation.SCOOP, 1), OBJECTS, trace) == {"beads_on_head": 1.0, "object_lift_m": 0.0}


def test_scoop_measures_how_far_the_target_was_lifted():
    # the bowl carried 3 cm up on the way (a tool wedged in it), then set down 1 cm up
    up, down = dict(AT, bowl_1=Pose((0.4, 0.1, 0.03))), dict(AT, bowl_1=Pose((0.4, 0.1, 0.01)))
    trace = Trace((sample(0), sample(1, up), sample(2, down)), np.zeros(0, int), np.zeros(0, int))
    assert measure(Relation.SCOOP, Triplet(4, Relation.SCOOP, 1), OBJECTS, trace)["object_lift_m"] == pytest.approx(0.03)


def test_wipe_fraction_removed():
    top = BOWL.model.height
    start = np.array([[0.4, 0.1, top], [0.41, 0.1, top], [0.39, 0.1, top], [0.4, 0.11, top]])
    end = start.copy()
    end[:3] = [[0.6, 0.3, 0.003]] * 3  # three pushed onto the table
    trace = Trace((sample(0, crumbs=start), sample(1, crumbs=end)), np.zeros(0, int), np.full(4, 1))
    assert measure(Relation.WIPE, Triplet(0, Relation.WIPE, 1), OBJECTS, trace) == {"fraction_removed": 0.75}
