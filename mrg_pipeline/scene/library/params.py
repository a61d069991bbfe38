"""Parameter declarations of object categories: numeric ranges and categorical choices per split.

A numeric parameter holds, for each split it is defined on, a union of closed intervals
I = ∪_k [a_k, b_k]. Sampling draws interval k with probability (b_k − a_k) / Σ_j (b_j − a_j)
and then a value uniformly in it, so the draw is uniform over I (a zero-length interval is a
fixed value). A categorical parameter holds a tuple of options per split, drawn uniformly.
All draws use the given ``numpy.random.Generator`` in declaration order, so a seed fixes them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence, Union

import numpy as np

Interval = tuple[float, float]


def _intervals(spec: Interval | Sequence[Interval]) -> tuple[Interval, ...]:
    if len(spec) == 2 and all(isinstance(v, (int, float)) for v in spec):  # type: ignore[arg-type]
        spec = [spec]  # type: ignore[list-item]
    out = tuple((float(a), float(b)) for a, b in spec)  # type: ignore[misc]
    for a, b in out:
        if b < a:
            raise ValueError(f"interval [{a}, {b}] is empty")
    return out


@dataclass(frozen=True)
class FloatParam:
    """A numeric parameter: ``ranges[split]`` is a union of intervals (SI units: m, kg/m³…)."""

    name: str
    ranges: Mapping[str, tuple[Interval, ...]]
    unit: str = "m"

    def sample(self, rng: np.random.Generator, split: str) -> float:
        ivs = self.ranges[split]
        lengths = np.array([b - a for a, b in ivs])
        if lengths.sum() > 0:
            k = int(rng.choice(len(ivs), p=lengths / lengths.sum()))
        else:
            k = int(rng.integers(len(ivs)))
        a, b = ivs[k]
        return float(a + (b - a) * rng.random())

    def in_split(self, value: float, split: str, tol: float = 1e-12) -> bool:
        return any(a - tol <= value <= b + tol for a, b in self.ranges[split])

    def allowed(self, value: object) -> bool:
        """True when ``value`` is a number inside the range of some split."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        return any(self.in_split(float(value), s) for s in self.ranges)

    def describe(self) -> str:
        parts = []
        for s, ivs in self.ranges.items():
            parts.append(f"{s} " + " ∪ ".join(f"[{a:g}, {b:g}]" for a, b in ivs))
        return "; ".join(parts) + (f" ({self.unit})" if self.unit else "")


@dataclass(frozen=True)
class ChoiceParam:
    """A categorical parameter: ``options[split]`` are the names it may take in that split."""

    name: str
    options: Mapping[str, tuple[str, ...]]

    def sample(self, rng: np.random.Generator, split: str) -> str:
        opts = self.options[split]
        return opts[int(rng.integers(len(opts)))]

    def in_split(self, value: str, split: str) -> bool:
        return value in self.options[split]

    def allowed(self, value: object) -> bool:
        return isinstance(value, str) and any(value in o for o in self.options.values())

    def describe(self) -> str:
        return "; ".join(f"{s} {{{', '.join(o)}}}" for s, o in self.options.items())


Param = Union[FloatParam, ChoiceParam]


def F(name: str, unit: str = "m", **ranges: Interval | Sequence[Interval]) -> FloatParam:
    """Shorthand: ``F("diameter", seen=(0.06, 0.07), intra=[(0.05, 0.059), (0.071, 0.08)])``."""
    return FloatParam(name, {s: _intervals(r) for s, r in ranges.items()}, unit)


def C(name: str, **options: Sequence[str]) -> ChoiceParam:
    """Shorthand: ``C("color", seen=("white", "red"), intra=("green",))``."""
    return ChoiceParam(name, {s: tuple(o) for s, o in options.items()})
