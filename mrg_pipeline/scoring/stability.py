"""How stable an episode's outcome is across repeats that should not matter.

A *repeat* of an episode is the same scene and method run again under another placement
jitter seed (``mrg-bench --jitter 1,2``: every object moved by about a micrometre, far below
what any stage perceives; the scene as written counts as the repeat ``none``). The pipeline is
deterministic, but contact-rich physics amplifies such a change, so some outcomes flip. This
module measures how many, which is the noise floor a change to the pipeline is judged against.

For one scene with *n* repeats of which *k* succeed, the chance that two repeats drawn without
replacement disagree is

    d = 2·k·(n − k) / (n·(n − 1)),

an unbiased estimate of the flip probability 2p(1 − p) of a scene whose success has
probability p. For a set of scenes, D = Σ d is the expected number of outcomes a change that
does nothing flips between two runs; since Var(X_a − X_b) = 2p(1 − p) = d for independent
Bernoulli repeats, √D is the standard deviation of the net change in successes such a change
shows. A measured net change well inside ±2√D says nothing about the change.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from typing import Iterable

from mrg_pipeline.scoring.archive import EpisodeRecord
from mrg_pipeline.types import SPLITS


@dataclass(frozen=True)
class Stability:
    """One method × split's outcomes across repeats."""

    method: str
    split: str
    scenes: int  # with at least two repeats
    repeats: int  # episodes in all
    always: int  # scenes that succeed in every repeat
    never: int  # scenes that succeed in none
    mixed: int  # the rest
    successes_low: int  # the fewest successes of one repeat label (jitter seed) over its scenes
    successes_high: int  # the most
    expected_flips: float  # D = Σ d over the scenes (module docstring)

    @property
    def net_sd(self) -> float:
        """√D: the standard deviation of the net change in successes between two runs."""
        return math.sqrt(self.expected_flips)


def flip_probability(successes: int, repeats: int) -> float:
    """d = 2k(n − k) / (n(n − 1)): the chance two of the n repeats (k successes) disagree."""
    if repeats < 2:
        raise ValueError(f"a flip probability needs at least two repeats, got {repeats}")
    return 2.0 * successes * (repeats - successes) / (repeats * (repeats - 1))


#: The split of a row over every split.
ALL_SPLITS = "all"


def stability(records: Iterable[EpisodeRecord], per_split: bool = True) -> list[Stability]:
    """Per method × split (or per method, split :data:`ALL_SPLITS`), from scored episode records,
    each scene's repeats told apart by their jitter seed; a scene with one repeat is left out."""
    runs: dict[tuple[str, str], dict[str, dict[str, bool]]] = defaultdict(lambda: defaultdict(dict))
    for r in records:
        if r.outcome is None:
            continue
        by_scene = runs[(r.method, r.split if per_split else ALL_SPLITS)][r.scene]
        if r.jitter in by_scene:
            raise ValueError(f"{r.path}: a second episode of {r.scene} × {r.method} with jitter {r.jitter}")
        by_scene[r.jitter] = r.outcome.success
    out = []
    order = {name: i for i, name in enumerate(SPLITS)}
    for (method, split), scenes in sorted(runs.items(), key=lambda kv: (kv[0][0], order.get(kv[0][1], len(order)))):
        repeated = {s: reps for s, reps in scenes.items() if len(reps) >= 2}
        if not repeated:
            continue
        labels = sorted({lab for reps in repeated.values() for lab in reps})
        per_label = [sum(reps[lab] for reps in repeated.values() if lab in reps) for lab in labels]
        wins = [(sum(reps.values()), len(reps)) for reps in repeated.values()]
        out.append(Stability(
            method=method, split=split, scenes=len(repeated), repeats=sum(n for _, n in wins),
            always=sum(k == n for k, n in wins), never=sum(k == 0 for k, _ in wins),
            mixed=sum(0 < k < n for k, n in wins), successes_low=min(per_label), successes_high=max(per_label),
            expected_flips=sum(flip_probability(k, n) for k, n in wins)))
    return out
