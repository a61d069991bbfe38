"""Task rates with 95% Wilson score intervals: TRR and TC (DESIGN §10).

TRR = recognised tasks / episodes,  TC = successful tasks / episodes.

For x successes of n trials, p̂ = x / n and z = Φ⁻¹(0.975) ≈ 1.959964, the Wilson score
interval (Wilson 1927) is

    centre = (p̂ + z²/2n) / (1 + z²/n)
    half   = z / (1 + z²/n) · √( p̂(1 − p̂)/n + z²/4n² )
    [low, high] = [centre − half, centre + half]   (clipped to [0, 1] against rounding)

It stays inside [0, 1] and is sensible at x = 0 or x = n, where the normal interval collapses;
with the paper's 15 episodes per cell that matters. n = 0 has no rate (``None``).

Pooling: a rate over several cells adds their counts, ``Rate(x₁ + x₂, n₁ + n₂)``. With equal
cells (the paper's 15 scenes per split) the pooled rate equals the paper's overall figure,
the mean of the split rates (TRR 88.89% = mean(93.33, 93.33, 80.00) = 40/45);
:func:`mean_of_rates` gives that mean for unequal cells too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

#: Φ⁻¹(0.975): the two-sided 95% normal quantile.
Z95 = 1.959963984540054


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float] | None:
    """The Wilson score interval of ``successes`` / ``n`` (``None`` when n = 0)."""
    if n < 0 or successes < 0 or successes > n:
        raise ValueError(f"need 0 <= successes <= n, got {successes}/{n}")
    if n == 0:
        return None
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Rate:
    """``successes`` of ``n`` with its value and 95% Wilson interval (``None``s when n = 0)."""

    successes: int
    n: int

    def __post_init__(self) -> None:
        if self.n < 0 or not 0 <= self.successes <= self.n:
            raise ValueError(f"need 0 <= successes <= n, got {self.successes}/{self.n}")

    @property
    def value(self) -> float | None:
        return self.successes / self.n if self.n else None

    @property
    def interval(self) -> tuple[float, float] | None:
        return wilson_interval(self.successes, self.n)

    def __add__(self, other: "Rate") -> "Rate":
        return Rate(self.successes + other.successes, self.n + other.n)


def rate(flags: Iterable[bool]) -> Rate:
    """The rate of ``True`` among ``flags``."""
    values = list(flags)
    return Rate(sum(bool(v) for v in values), len(values))


def trr(recognised: Iterable[bool]) -> Rate:
    """Task recognition rate: recognised / episodes."""
    return rate(recognised)


def tc(success: Iterable[bool]) -> Rate:
    """Task completion rate: successes / episodes."""
    return rate(success)


def mean_of_rates(rates: Iterable[Rate]) -> float | None:
    """The unweighted mean of the defined rates (the paper's overall = mean of its splits)."""
    values = [r.value for r in rates if r.value is not None]
    return sum(values) / len(values) if values else None
