"""The AS baseline's rule on hand-made part masks: a spoon and a bowl give scoop, a cup pours into
a bowl, a food gets no relation (as subject or object), cut never fires; scores from the part
pixel fractions; the factory's missing-checkpoint path."""

from __future__ import annotations

import numpy as np
import pytest

from mrg_pipeline.methods import MethodUnavailable, make_method
from mrg_pipeline.methods.as_ import OBJECT_PARTS, as_graph, as_triplets, object_accepts
from mrg_pipeline.stages.affordance import PartMask
from mrg_pipeline.types import AFFORDANCES, Box, Relation

A = {n: i for i, n in enumerate(AFFORDANCES)}
BOX = Box(0, 0, 9, 9)


def _mask(*parts: tuple[str, int]) -> PartMask:
    """A 10×10 mask filled row by row with ``(part, rows)``; the rest background."""
    labels = np.zeros((10, 10), np.uint8)
    row = 0
    for name, rows in parts:
        labels[row:row + rows] = A[name]
        row += rows
    return PartMask(BOX, labels)


SPOON = _mask(("grasp", 5), ("scoop", 5))
BOWL = _mask(("wrap-grasp", 2), ("pour", 2), ("contain", 6))
CUP = _mask(("wrap-grasp", 5), ("pour", 2), ("contain", 3))
KNIFE = _mask(("grasp", 4), ("cut", 6))
APPLE = _mask(("support", 8))


def _rels(masks, scores=None):
    return {(s, r, o) for s, o, r, _ in as_triplets(masks, scores or [1.0] * len(masks))}


def test_spoon_and_bowl_give_scoop_and_the_bowl_contains_the_spoon():
    assert _rels([SPOON, BOWL]) == {(0, Relation.SCOOP, 1), (1, Relation.CONTAIN, 0)}


def test_score_is_objectness_times_the_geometric_mean_of_the_part_fractions():
    (trip,) = [t for t in as_triplets([SPOON, BOWL], [0.9, 0.5]) if t[2] == Relation.SCOOP]
    assert trip[:3] == (0, 1, Relation.SCOOP)
    assert trip[3] == pytest.approx(0.9 * 0.5 * np.sqrt(0.5 * 0.6))


def test_a_food_gets_no_relation():
    assert _rels([APPLE]) == set()
    rels = _rels([KNIFE, APPLE, BOWL])
    assert not any(1 in (s, o) for s, _, o in rels)  # neither knife-cut-apple nor bowl-contain-apple
    assert not any(r == Relation.CUT for _, r, _ in rels)  # cut never fires: no part marks a cuttable
    assert (2, Relation.CONTAIN, 0) in rels  # the bowl can hold the (handled) knife


def test_containers_pour_dump_and_contain_but_never_contain_a_container():
    rels = _rels([CUP, BOWL])
    assert {(0, Relation.POUR, 1), (1, Relation.POUR, 0), (0, Relation.DUMP, 1), (1, Relation.DUMP, 0)} <= rels
    assert not any(r == Relation.CONTAIN for _, r, _ in rels)


def test_object_compatibility_table_and_min_pixels():
    assert set(OBJECT_PARTS) == set(Relation)
    assert object_accepts(BOWL, Relation.SCOOP) and not object_accepts(SPOON, Relation.SCOOP)
    assert object_accepts(SPOON, Relation.CONTAIN) and not object_accepts(BOWL, Relation.CONTAIN)
    assert not object_accepts(APPLE, Relation.CUT) and not object_accepts(BOWL, Relation.CUT)
    tiny_bowl = _mask(("contain", 1))  # 10 pixels < 20
    assert not object_accepts(tiny_bowl, Relation.SCOOP)
    assert object_accepts(tiny_bowl, Relation.SCOOP, min_pixels=5)


def test_graph_has_every_detection_as_a_node_and_threshold_zero():
    boxes = [Box(0, 0, 20, 40), Box(50, 50, 120, 110), Box(200, 10, 230, 40)]
    g = as_graph(boxes, [0.9, 0.8, 0.7], [SPOON, BOWL, APPLE])
    assert g.method == "as" and g.threshold == 0.0 and len(g.nodes) == 3
    assert [(e.subject, e.relation, e.object) for e in g.edges] == [(0, Relation.SCOOP, 1), (1, Relation.CONTAIN, 0)]
    assert [e.rank for e in g.edges] == [0, 1] and g.edges[0].score >= g.edges[1].score


def test_missing_arnet_checkpoint_makes_as_unavailable_in_one_line(tmp_path, monkeypatch):
    monkeypatch.setenv("MRG_AS_CHECKPOINT", str(tmp_path / "none.safetensors"))
    with pytest.raises(MethodUnavailable, match="mrg-train arnet") as err:
        make_method("as")
    assert "\n" not in str(err.value)


def test_fitted_threshold_is_used_only_with_the_checkpoints_it_was_fitted_with(tmp_path):
    import json

    from mrg_pipeline.methods.as_ import SCHEMA, fitted_threshold

    path = tmp_path / "as.json"
    assert fitted_threshold("sha256:a", "sha256:b", path) == (0.0, "as.json absent: τ = 0")
    path.write_text(json.dumps({"schema": SCHEMA, "threshold": 0.3, "images": 200,
                                "arnet_sha256": "sha256:a", "affnet_sha256": "sha256:b"}))
    tau, why = fitted_threshold("sha256:a", "sha256:b", path)
    assert tau == 0.3 and "200 training images" in why
    assert fitted_threshold("sha256:other", "sha256:b", path)[0] == 0.0
    assert "other checkpoints" in fitted_threshold("sha256:a", "sha256:other", path)[1]
