"""Criteria files: the default loads, decisions by hand, errors name the field."""

from __future__ import annotations

import pytest

from mrg_pipeline.errors import SpecError
from mrg_pipeline.outcome.criteria import load_criteria, parse_criteria
from mrg_pipeline.types import Relation


def test_default_criteria_cover_every_relation():
    c = load_criteria()
    assert set(c.thresholds) == set(Relation)
    assert c.thresholds[Relation.POUR] == {"min_fraction_in_target": 0.5}


def test_decisions_by_hand():
    c = load_criteria()
    assert c.decide(Relation.POUR, {"fraction_in_target": 0.5}) == (True, [])
    ok, failed = c.decide(Relation.POUR, {"fraction_in_target": 0.49})
    assert not ok and failed == ["fraction_in_target=0.49 (≥ 0.5)"]
    assert c.decide(Relation.CUT, {"blade_depth_fraction": 0.2, "object_motion_m": 0.01})[0]
    assert not c.decide(Relation.CUT, {"blade_depth_fraction": 0.1, "object_motion_m": 0.06})[0]
    assert not c.decide(Relation.SCOOP, {})[0]  # a missing measurement fails
    assert c.decide(Relation.SCOOP, {"beads_on_head": 1, "object_lift_m": 0.004})[0]
    assert not c.decide(Relation.SCOOP, {"beads_on_head": 3, "object_lift_m": 0.05})[0]  # the bowl was lifted


def test_bad_criteria_name_the_field():
    base = {r.label: {"min_fraction_in_target": 0.5} for r in (Relation.POUR, Relation.DUMP)}
    with pytest.raises(SpecError, match="scoop"):
        parse_criteria(base, "c.yaml")
    with pytest.raises(SpecError, match=r"pour.min_beads: unknown criterion"):
        parse_criteria({"pour": {"min_beads": 1}}, "c.yaml")
    with pytest.raises(SpecError, match="stir: unknown relation"):
        parse_criteria({"stir": {"min_x": 1}}, "c.yaml")
