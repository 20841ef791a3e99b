"""The threshold search converges on the margin's sign change, cheaply when it is smooth."""

from __future__ import annotations

import math

import pytest

from sim.search import Evaluation, SearchFailed, find_threshold


def _evaluate(root: float, jump: float = 0.0):
    calls: list[float] = []

    def evaluate(x: float) -> Evaluation:
        calls.append(x)
        margin = root**2 - x**2  # energy-like: ~ v*^2 - v^2 on both sides
        if x >= root:
            margin -= jump  # a tipped run may carry extra energy over: a jump at the root
        return Evaluation(x, margin, x >= root)

    return evaluate, calls


def test_smooth_margin_converges_within_resolution_in_few_simulations() -> None:
    evaluate, calls = _evaluate(1.6)
    found = find_threshold(evaluate, 1.3, 1.9, 0.005, 0.05, 2.5)
    assert abs(found.threshold - 1.6) < 0.005
    assert found.stable_below < 1.6 <= found.tipped_at
    bisection = math.ceil(math.log2(0.6 / 0.005)) + 2
    assert found.simulations == len(set(calls)) < bisection


def test_discontinuous_margin_still_brackets_the_threshold() -> None:
    evaluate, _ = _evaluate(1.6, jump=0.05)
    found = find_threshold(evaluate, 1.0, 2.4, 0.005, 0.05, 2.5)
    assert found.tipped_at - found.stable_below <= 0.01
    assert found.stable_below < 1.6 <= found.tipped_at


@pytest.mark.parametrize("guess", [(0.2, 0.5), (2.0, 2.4)])
def test_guesses_on_one_side_are_widened(guess: tuple[float, float]) -> None:
    evaluate, _ = _evaluate(1.6)
    found = find_threshold(evaluate, *guess, 0.005, 0.05, 2.5)
    assert abs(found.threshold - 1.6) < 0.005


def test_never_tipping_is_reported_not_looped() -> None:
    evaluate, _ = _evaluate(9.0)
    with pytest.raises(SearchFailed, match="upper limit"):
        find_threshold(evaluate, 1.0, 2.0, 0.005, 0.05, 2.5)
