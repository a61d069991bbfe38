"""Scene specs: parsing, validation messages that name the field, round trips."""

from __future__ import annotations

import pytest

from mrg_pipeline.errors import SpecError, UnknownNameError
from mrg_pipeline.scene.spec import PlacementJitterSpec, TaskSpec, load_scene, parse_scene, parse_task_option
from mrg_pipeline.types import Relation


def spec(**over):
    data = {
        "name": "t",
        "split": "seen",
        "seed": 3,
        "objects": [{"category": "spoon"}, {"category": "bowl", "contents": {"beads": 10}}, {"category": "apple"}],
        "task": {"relation": "scoop", "subject": 0, "object": 1},
    }
    data.update(over)
    return data


def test_kitchen_demo_loads_by_name():
    s = load_scene("kitchen-demo")
    assert s.name == "kitchen-demo" and s.split == "seen"
    assert s.task == TaskSpec(relation=Relation.SCOOP, subject=0, object=1)
    assert s.objects[1].beads == 459


def test_round_trip_through_yaml_data():
    s = parse_scene(spec())
    again = parse_scene(s.to_dict())
    assert again == s
    jittered = parse_scene(spec(placement_jitter={"seed": 2, "radius_um": 3.5}))
    assert jittered.placement_jitter == PlacementJitterSpec(2, 3.5)
    assert parse_scene(jittered.to_dict()) == jittered


def test_no_jitter_leaves_the_spec_as_written():
    s = parse_scene(spec(placement_jitter={"seed": 0}))
    assert not s.placement_jitter.active and "placement_jitter" not in s.to_dict()


@pytest.mark.parametrize(
    "data, field",
    [
        (spec(colour="red"), "colour"),
        (spec(split="train"), "split"),
        (spec(seed=-1), "seed"),
        (spec(objects=[]), "objects"),
        (spec(objects=[{"category": "spork"}]), "objects[0].category"),
        (spec(objects=[{"category": "spoon", "size": 2}]), "objects[0].size"),
        (spec(objects=[{"category": "spoon", "pose": {"x": 0.3}}]), "objects[0].pose.y"),
        (spec(objects=[{"category": "spoon", "pose": {"x": 0.3, "y": "left"}}]), "objects[0].pose.y"),
        (spec(objects=[{"category": "bowl", "contents": {"beads": 5000}}]), "objects[0].contents.beads"),
        (spec(objects=[{"category": "ladle"}], task="auto"), "objects[0].category"),
        (spec(task={"relation": "stir", "subject": 0, "object": 1}), "task.relation"),
        (spec(task={"relation": "scoop", "subject": 0, "object": 9}), "task.object"),
        (spec(task={"relation": "scoop", "subject": 1, "object": 1}), "task.object"),
        (spec(camera={"jitter_m": 0.5}), "camera.jitter_m"),
        (spec(placement_jitter={"radius_um": 1.0}), "placement_jitter.seed"),
        (spec(placement_jitter={"seed": 1, "radius_um": 2000.0}), "placement_jitter.radius_um"),
        (spec(placement_jitter={"seed": 1, "size": 1}), "placement_jitter.size"),
    ],
)
def test_errors_name_the_field(data, field):
    with pytest.raises(SpecError) as err:
        parse_scene(data, source="s.yaml")
    assert err.value.field == field, str(err.value)
    assert str(err.value).startswith(f"s.yaml: {field}: ")
    assert "\n" not in str(err.value)


def test_seen_categories_are_refused_in_the_inter_split():
    with pytest.raises(SpecError, match="novel tools"):
        parse_scene(spec(split="inter", task="auto"))


def test_task_option_forms():
    assert parse_task_option("auto", 3).auto
    assert parse_task_option("pour", 3) == TaskSpec(allowed=(Relation.POUR,))
    assert parse_task_option("cut:2:0", 3) == TaskSpec(relation=Relation.CUT, subject=2, object=0)
    with pytest.raises(SpecError):
        parse_task_option("cut:2", 3)
    with pytest.raises(SpecError):
        parse_task_option("cut:5:0", 3)


def test_unknown_scene_names_the_known_ones(tmp_path):
    with pytest.raises(UnknownNameError, match="kitchen-demo"):
        load_scene("no-such-scene")
    with pytest.raises(SpecError, match="no such file"):
        load_scene(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(SpecError, match="not valid YAML"):
        load_scene(str(bad))
