"""TRR/TC rates and Wilson intervals, checked against hand computations."""

from __future__ import annotations

import math

import pytest

from mrg_pipeline.scoring.rates import Z95, Rate, mean_of_rates, rate, tc, trr, wilson_interval


def test_wilson_14_of_15_by_hand():
    # p = 14/15 = 0.933333, z² = 3.841459, z²/n = 0.256097, 1 + z²/n = 1.256097
    # centre = (0.933333 + 3.841459/30) / 1.256097 = 1.061382 / 1.256097 = 0.844984
    # half   = 1.959964 / 1.256097 · √(0.933333·0.066667/15 + 3.841459/900)
    #        = 1.560361 · √(0.0041481 + 0.0042683) = 1.560361 · 0.091741 = 0.143149
    low, high = wilson_interval(14, 15)
    assert low == pytest.approx(0.844984 - 0.143149, abs=1e-5)
    assert high == pytest.approx(0.844984 + 0.143149, abs=1e-5)
    assert (round(low, 4), round(high, 4)) == (0.7018, 0.9881)


def test_wilson_at_the_ends_stays_inside_0_1():
    # x = 0: [0, z²/(n + z²)];  x = n: [n/(n + z²), 1]
    low, high = wilson_interval(0, 15)
    assert low == 0.0 and high == pytest.approx(Z95**2 / (15 + Z95**2))
    low, high = wilson_interval(15, 15)
    assert low == pytest.approx(15 / (15 + Z95**2)) and high == 1.0


def test_wilson_is_symmetric_and_contains_the_estimate():
    for x, n in [(3, 10), (12, 15), (1, 2), (50, 100)]:
        low, high = wilson_interval(x, n)
        low2, high2 = wilson_interval(n - x, n)
        assert low == pytest.approx(1 - high2) and high == pytest.approx(1 - low2)
        assert low < x / n < high


def test_no_trials_no_rate_and_bad_counts_refused():
    assert wilson_interval(0, 0) is None
    assert Rate(0, 0).value is None and Rate(0, 0).interval is None
    with pytest.raises(ValueError):
        Rate(3, 2)
    with pytest.raises(ValueError):
        wilson_interval(-1, 4)


def test_trr_tc_and_pooling_reproduce_the_papers_overall():
    # the paper: TRR 93.33, 93.33, 80.00 on the three splits of 15 -> overall 88.89
    splits = [trr([True] * 14 + [False]), trr([True] * 14 + [False]), trr([True] * 12 + [False] * 3)]
    assert [round(100 * s.value, 2) for s in splits] == [93.33, 93.33, 80.0]
    pooled = splits[0] + splits[1] + splits[2]
    assert (pooled.successes, pooled.n) == (40, 45)
    assert round(100 * pooled.value, 2) == 88.89 == round(100 * mean_of_rates(splits), 2)
    assert tc([True, False, False, True]) == Rate(2, 4) == rate([1, 0, 0, 1])


def test_mean_of_rates_skips_undefined_cells():
    assert mean_of_rates([Rate(1, 2), Rate(0, 0), Rate(1, 1)]) == pytest.approx(0.75)
    assert mean_of_rates([Rate(0, 0)]) is None
    assert not math.isnan(Rate(2, 3).value)
