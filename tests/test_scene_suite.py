"""The paper suite: 3 splits × 15 scenes, 3–7 GT relationships, every task relation per split;
and (slow) every scene instantiates in SAPIEN and settles."""

from __future__ import annotations

from collections import Counter

import pytest

from mrg_pipeline.errors import SpecError
from mrg_pipeline.scene.instantiate import instantiate
from mrg_pipeline.scene.spec import load_scene
from mrg_pipeline.scene.suite import load_suite, parse_suite
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.world import World
from mrg_pipeline.types import SPLITS, Relation


@pytest.fixture(scope="module")
def paper():
    suite = load_suite("paper")
    return suite, {s.name: instantiate(s) for s in suite.scenes}


def test_paper_suite_follows_the_protocol(paper):
    suite, scenes = paper
    by_split = suite.by_split()
    assert sorted(by_split) == sorted(SPLITS) and all(len(v) == 15 for v in by_split.values())
    for split, specs in by_split.items():
        relations = Counter(scenes[s.name].task.relation for s in specs)
        assert set(relations) == {Relation.SCOOP, Relation.POUR, Relation.CUT, Relation.CONTAIN}, split
        for s in specs:
            scene = scenes[s.name]
            assert 3 <= len(scene.triplets) <= 7, s.name
            assert 3 <= len(scene.objects) <= 7, s.name
            assert scene.task in scene.triplets


def test_inter_scenes_use_only_novel_tools(paper):
    _, scenes = paper
    from mrg_pipeline.scene.library import CATEGORIES

    for name, scene in scenes.items():
        novel = {CATEGORIES[o.category].novel for o in scene.objects if o.kind == "tool"}
        assert novel == ({True} if scene.spec.split == "inter" else {False}), name


def test_suite_scenes_run_by_name():
    assert load_scene("paper-intra-03").split == "intra"


def test_duplicate_scene_names_are_refused():
    one = {"name": "a", "objects": [{"category": "cup"}]}
    with pytest.raises(SpecError, match=r"scenes\[1\].name: duplicate"):
        parse_suite({"name": "s", "scenes": [one, one]}, source="s.yaml")


@pytest.mark.slow
def test_every_paper_scene_settles(paper):
    suite, scenes = paper
    for spec in suite.scenes:
        world = World(scenes[spec.name], layout.camera_pose())
        report = world.settle()
        assert report.settled and report.max_motion_m <= 0.001, (spec.name, report)
