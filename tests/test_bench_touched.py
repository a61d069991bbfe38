"""Which episodes a perception change touches: a record keeps every field of the points exactly
and each mask's digest, the comparison names exactly the fields that changed (a sub-micrometre
change and a relabelled pixel included), and a real scene's records repeat to the bit."""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from mrg_pipeline.bench.touched import flatten, observe_scene, point_record, touched
from mrg_pipeline.methods import make_method
from mrg_pipeline.scene.spec import load_scene
from mrg_pipeline.stages.affordance import AffordancePoints, PartMask
from mrg_pipeline.types import Box, Relation


def _points(**change) -> AffordancePoints:
    mask = PartMask(Box(10, 20, 29, 39), np.zeros((20, 20), np.uint8))
    base = AffordancePoints(
        relation=Relation.SCOOP, grasped="subject", grasp_px=(12.0, 30.0), grasp_point=(0.4, -0.2, 0.018),
        grasp_axis=(1.0, 0.0, 0.0), effect_px=(300.0, 200.0), effect_point=(0.41, 0.11, 0.09), effect_part="contain",
        grasped_top_z=0.019, target_top_z=0.09, target_floor_z=0.021, target_radius=0.096,
        functional_offset=(0.084, 0.044, -0.009), functional_half_width=0.035, functional_half_length=0.035,
        functional_tip=0.04, held_center=(0.43, -0.19, 0.0), held_opening_radius=0.0, point_choice="centroid",
        subject_mask=mask, object_mask=mask, contents_point=(0.41, 0.11, 0.024), target_rim_z=0.063)
    return dataclasses.replace(base, **change)


def test_a_record_has_every_field_and_each_masks_box_and_digest():
    rec = point_record(_points())
    fields = {f.name for f in dataclasses.fields(AffordancePoints)}
    masks = {f"{m}_{k}" for m in ("subject_mask", "object_mask") for k in ("box", "sha256")}
    assert set(rec) == (fields - {"subject_mask", "object_mask"}) | masks
    assert rec["subject_mask_box"] == [10.0, 20.0, 29.0, 39.0] and rec["relation"] == "SCOOP"
    assert json.loads(json.dumps(rec)) == rec  # JSON-able as it is, floats exactly


def test_a_sub_micrometre_change_and_a_mask_change_are_touched():
    # paper-intra-14's plan moved 0.03 µm (from the held mug's points) under 5768f63 and its
    # pour went from 0.0 to 0.45 of the beads: a record rounded to the micrometre hid it
    old = flatten([("s", {"arnet": point_record(_points())})])
    tiny = flatten([("s", {"arnet": point_record(_points(grasped_top_z=0.019 + 3e-8))})])
    assert touched(old, tiny) == [("s:arnet", {"grasped_top_z": "0.03 µm"})]
    labels = np.zeros((20, 20), np.uint8)
    labels[5, 5] = 1  # one pixel relabelled, the box the same: the obstacles change
    relabelled = flatten([("s", {"arnet": point_record(_points(object_mask=PartMask(Box(10, 20, 29, 39), labels)))})])
    assert touched(old, relabelled) == [("s:arnet", {"object_mask_sha256": "labels changed"})]


def test_touched_names_the_changed_fields_and_nothing_else():
    old = flatten([("s1", {"arnet": point_record(_points()), "dkg": "not recognised"}),
                   ("s2", {"arnet": point_record(_points())})])
    new = flatten([("s1", {"arnet": point_record(_points(contents_point=None)), "dkg": "not recognised"}),
                   ("s2", {"arnet": point_record(_points(grasp_point=(0.4, -0.2005, 0.018)))})])
    assert touched(old, old) == []
    assert touched(old, new) == [("s1:arnet", {"contents_point": "[0.41, 0.11, 0.024] -> None"}),
                                 ("s2:arnet", {"grasp_point": "0.5 mm"})]
    recognised = dict(old, **{"s1:dkg": point_record(_points())})
    assert touched(old, recognised) == [("s1:dkg", {"record": "not recognised -> points"})]


def test_a_scenes_records_repeat_for_the_same_code():
    # relation-scoop, rendered twice: the oracle's and AR-Net's points and masks are the same to the bit
    spec = load_scene("relation-scoop")
    arnet = make_method("arnet")
    methods = {"oracle": lambda gt: make_method("oracle", ground_truth=gt), "arnet": lambda gt: arnet}
    first, second = observe_scene(spec, methods), observe_scene(spec, methods)
    assert isinstance(first["oracle"], dict) and isinstance(first["arnet"], dict)
    assert first["oracle"]["effect_part"] in ("contain", "pour")
    assert touched(flatten([("r", first)]), flatten([("r", second)])) == []
