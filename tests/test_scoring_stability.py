"""Outcome stability across jitter repeats: the flip probability by hand, the counts per method
and split, and a repeated label refused."""

from __future__ import annotations

import math

import pytest

from mrg_pipeline.scoring.archive import EpisodeRecord, OutcomeRecord
from mrg_pipeline.scoring.stability import ALL_SPLITS, flip_probability, stability


def _rec(scene: str, jitter: str, success: bool, split: str = "seen", method: str = "arnet") -> EpisodeRecord:
    outcome = OutcomeRecord(recognised=True, success=success, relation=1, measurements=(), thresholds=(),
                            failure_reason="" if success else "predicate not met")
    return EpisodeRecord(path=f"{scene}_{jitter}.mcap", file_size=1, bytes_read=1, episode_id=f"{scene}_{jitter}",
                         scene=scene, split=split, method=method, relation="pour", status="scored", jitter=jitter,
                         outcome=outcome)


def test_flip_probability_by_hand():
    assert flip_probability(0, 3) == 0.0 and flip_probability(3, 3) == 0.0
    assert flip_probability(1, 2) == 1.0  # two repeats that disagree
    assert flip_probability(1, 3) == pytest.approx(2 / 3)  # 2 of the 3 pairs disagree
    with pytest.raises(ValueError):
        flip_probability(1, 1)


def test_counts_per_method_and_split_and_over_all():
    recs = [
        _rec("a", "none", True), _rec("a", "1", True), _rec("a", "2", True),  # always
        _rec("b", "none", False), _rec("b", "1", True), _rec("b", "2", False),  # mixed: d = 2/3
        _rec("c", "none", False), _rec("c", "1", False),  # never (two repeats)
        _rec("d", "none", True),  # one repeat: left out
        _rec("e", "none", True, split="inter"), _rec("e", "1", False, split="inter"),  # mixed: d = 1
    ]
    seen, inter = stability(recs)
    assert (seen.split, seen.scenes, seen.repeats, seen.always, seen.never, seen.mixed) == ("seen", 3, 8, 1, 1, 1)
    assert (seen.successes_low, seen.successes_high) == (1, 2)  # jitter 2 and c's none: 1; jitter 1: 2
    assert seen.expected_flips == pytest.approx(2 / 3)
    assert inter.mixed == 1 and inter.expected_flips == pytest.approx(1.0)
    (every,) = stability(recs, per_split=False)
    assert every.split == ALL_SPLITS and every.scenes == 4 and every.mixed == 2
    assert every.net_sd == pytest.approx(math.sqrt(5 / 3))


def test_a_scene_repeated_under_the_same_jitter_is_refused():
    with pytest.raises(ValueError, match="a second episode of a × arnet with jitter 1"):
        stability([_rec("a", "1", True), _rec("a", "1", False)])
