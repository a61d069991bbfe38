"""The paper suite: 3 splits × 15 scenes, 3–7 GT relationships, every task relation per split;
its validation twin paper-val (3 × 30, no scene shared); the generator reproduces paper.yaml;
the wipe survey is relation-wipe re-drawn; and (slow) every scene of paper instantiates in
SAPIEN and settles."""

from __future__ import annotations

import dataclasses
from collections import Counter

import pytest

from mrg_pipeline.errors import SpecError
from mrg_pipeline.scene.instantiate import instantiate
from mrg_pipeline.scene.spec import load_scene, parse_scene
from mrg_pipeline.scene.suite import load_suite, parse_suite
from mrg_pipeline.sim import layout
from mrg_pipeline.sim.world import World
from mrg_pipeline.types import SPLITS, Relation


SCENES_PER_SPLIT = {"paper": 15, "paper-val": 30}


@pytest.fixture(scope="module", params=sorted(SCENES_PER_SPLIT))
def paper(request):
    suite = load_suite(request.param)
    return suite, {s.name: instantiate(s) for s in suite.scenes}


def test_paper_suite_follows_the_protocol(paper):
    suite, scenes = paper
    by_split = suite.by_split()
    n = SCENES_PER_SPLIT[suite.name]
    assert sorted(by_split) == sorted(SPLITS) and all(len(v) == n for v in by_split.values())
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


def test_the_validation_suite_shares_no_scene_with_the_test_suite():
    paper, val = load_suite("paper"), load_suite("paper-val")
    assert not {s.seed for s in paper.scenes} & {s.seed for s in val.scenes}
    assert not {s.name for s in paper.scenes} & {s.name for s in val.scenes}
    assert all(s.name.startswith("paper-val-") for s in val.scenes)


def test_the_generator_reproduces_the_committed_suite():
    from mrg_pipeline.scene.paper_suite import generate

    committed = {s.name: s.to_dict() for s in load_suite("paper").scenes}
    for data in generate(2026, per_split=1):  # the first scene of each split
        assert parse_scene(data).to_dict() == committed[data["name"]]


def test_a_bad_scene_count_is_a_one_line_error(tmp_path, capsys):
    from mrg_pipeline.scene.paper_suite import main

    assert main(["--scenes-per-split", "0", "--out", str(tmp_path / "s.yaml")]) != 0
    err = capsys.readouterr().err.strip()
    assert "--scenes-per-split" in err and len(err.splitlines()) == 1 and not list(tmp_path.iterdir())


def test_suite_scenes_run_by_name():
    assert load_scene("paper-intra-03").split == "intra"


def test_duplicate_scene_names_are_refused():
    one = {"name": "a", "objects": [{"category": "cup"}]}
    with pytest.raises(SpecError, match=r"scenes\[1\].name: duplicate"):
        parse_suite({"name": "s", "scenes": [one, one]}, source="s.yaml")


@pytest.mark.slow
def test_every_paper_scene_settles():
    # the reported suite; paper-val is drawn by the same generator (its 90 scenes would add ~2 min)
    for spec in load_suite("paper").scenes:
        world = World(instantiate(spec), layout.camera_pose())
        report = world.settle()
        assert report.settled and report.max_motion_m <= 0.001, (spec.name, report)


def test_the_wipe_survey_is_relation_wipe_redrawn():
    survey, scene = load_suite("relation-wipe-seeds"), load_scene("relation-wipe")
    assert [s.seed for s in survey.scenes] == list(range(8))
    for s in survey.scenes:  # the same scene but for its name, seed and file
        assert dataclasses.replace(s, name=scene.name, seed=scene.seed, source=scene.source) == scene
