from __future__ import annotations

import pytest

from walkctl.sweep.bisect import Bisection, bisect


@pytest.mark.parametrize("limit", [0.0, 3.3, 17.2, 39.99])
def test_bisection_finds_a_monotone_limit_within_tolerance(limit: float) -> None:
    tried = []

    def survives(value: float) -> bool:
        tried.append(value)
        return value <= limit

    search = bisect(survives, 0.0, 40.0, 0.25)
    assert search.limit is not None and limit - 0.25 <= search.limit <= limit
    assert len(tried) <= 2 + 8  # the two ends, then log2(40 / 0.25) halvings
    assert len(set(tried)) == len(tried), "no value tried twice"


def test_limit_above_the_range_and_below_it() -> None:
    assert bisect(lambda v: True, 0.0, 10.0, 0.1).limit == 10.0
    below = bisect(lambda v: False, 1.0, 10.0, 0.1)
    assert below.limit is None and below.history == [(1.0, False)]


def test_resume_from_recorded_trials_repeats_nothing() -> None:
    first = Bisection(0.0, 40.0, 1.0)
    done = []
    for _ in range(3):
        value = first.next_value()
        outcome = value <= 12.0
        first.record(value, outcome)
        done.append((value, outcome))
    resumed = Bisection(0.0, 40.0, 1.0)
    for value, outcome in done:
        resumed.record(value, outcome)
    assert resumed.next_value() not in [v for v, _ in done]
    assert resumed.next_value() == first.next_value()


def test_bad_ranges_are_rejected() -> None:
    with pytest.raises(ValueError, match="--high"):
        Bisection(5.0, 5.0, 0.1)
    with pytest.raises(ValueError, match="--tolerance"):
        Bisection(0.0, 5.0, 0.0)
