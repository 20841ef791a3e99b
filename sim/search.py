"""Threshold search on a continuous stability margin.

A scenario maps its control value x (speed, device height) to one simulation whose outcome carries
a signed stability margin: positive when the lift stayed upright (how much energy, expressed as CG
height, it still lacked to pass the tipping point), negative when it tipped (the kinetic energy it
carried over the tipping point, again as CG height). Near the threshold both are ~ (x* - x), so the
margin is continuous across it and Brent's method (scipy.optimize.brentq) converges in a handful of
simulations instead of the ~log2(range/resolution) of bisection on a yes/no outcome.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from scipy.optimize import brentq


@dataclass
class Evaluation:
    """One simulation's outcome at control value x."""

    x: float
    margin: float  # > 0 upright, < 0 tipped (same sign convention for every scenario)
    tipped: bool
    details: dict[str, Any] = field(default_factory=dict)


class SearchFailed(RuntimeError):
    """No bracket found inside the allowed range (the lift never, or always, tips)."""


@dataclass
class SearchResult:
    threshold: float  # the root estimate of the margin, within `resolution` of the bracket
    stable_below: float  # largest x simulated that stayed upright
    tipped_at: float  # smallest x simulated that tipped
    evaluations: list[Evaluation]

    @property
    def simulations(self) -> int:
        return len(self.evaluations)


def find_threshold(
    evaluate: Callable[[float], Evaluation],
    guess_low: float,
    guess_high: float,
    resolution: float,
    lower_limit: float,
    upper_limit: float,
) -> SearchResult:
    """Bracket the sign change of the margin between guess_low and guess_high (widening inside
    [lower_limit, upper_limit]), then root-find it to `resolution`."""
    cache: dict[float, Evaluation] = {}

    def run(x: float) -> Evaluation:
        if x not in cache:
            cache[x] = evaluate(x)
        return cache[x]

    lo, hi = max(guess_low, lower_limit), min(guess_high, upper_limit)
    width = hi - lo
    while run(lo).margin <= 0:  # tipped already: step down
        if lo <= lower_limit:
            raise SearchFailed(f"tips over even at the lower limit {lower_limit:g}")
        hi, lo = lo, max(lower_limit, lo - width)
        width *= 2
    while run(hi).margin > 0:  # still upright: step up
        if hi >= upper_limit:
            raise SearchFailed(f"does not tip over up to the upper limit {upper_limit:g}")
        lo, hi = hi, min(upper_limit, hi + width)
        width *= 2
    root = brentq(lambda x: run(x).margin, lo, hi, xtol=resolution / 2, rtol=1e-12, maxiter=40)
    evaluations = sorted(cache.values(), key=lambda e: e.x)
    stable = max((e.x for e in evaluations if e.margin > 0), default=lo)
    tipped = min((e.x for e in evaluations if e.margin <= 0), default=hi)
    return SearchResult(float(root), stable, tipped, list(cache.values()))
