"""The search of a sweep, pure (no simulation): the largest value at which every seed survives,
assuming the outcome is monotone in the value (survives below a limit, falls above it)."""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass, field


@dataclass
class Bisection:
    """State of one bisection. ``next_value`` proposes what to try; ``record`` takes the
    outcome (True = every seed survived). The ends are tried first: if ``low`` already fails
    the limit is below the range; if ``high`` survives it is at least ``high``."""

    low: float
    high: float
    tolerance: float
    history: list[tuple[float, bool]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.high > self.low:
            raise ValueError(f"--high ({self.high}) must be greater than --low ({self.low})")
        if not self.tolerance > 0:
            raise ValueError(f"--tolerance must be > 0, got {self.tolerance}")
        self._passing: float | None = None  # largest value known to survive
        self._failing: float | None = None  # smallest value known to fall

    def record(self, value: float, survived: bool) -> None:
        self.history.append((value, survived))
        if survived:
            self._passing = value if self._passing is None else max(self._passing, value)
        else:
            self._failing = value if self._failing is None else min(self._failing, value)

    @property
    def done(self) -> bool:
        if self._failing is not None and self._failing <= self.low:
            return True  # even the low end falls
        if self._passing is not None and self._passing >= self.high:
            return True  # the high end survives
        if self._passing is None or self._failing is None:
            return False
        return self._failing - self._passing <= self.tolerance  # (negative if not monotone)

    def next_value(self, in_flight: Collection[float] = ()) -> float | None:
        """The next value worth trying while ``in_flight`` values are still being tried (by
        other workers): the untried ends first, then the middle of the widest gap that the
        known outcomes and the in-flight values leave in the bracket. None when the search is
        done, or when every gap is already narrower than the tolerance (wait for results)."""
        if self.done:
            return None
        busy = set(in_flight)
        for end, known in ((self.low, self._passing is not None), (self.high, self._failing is not None)):
            if not known and end not in busy and end not in self._tried:
                return end
        lo = self._passing if self._passing is not None else self.low
        hi = self._failing if self._failing is not None else self.high
        points = sorted({lo, hi, *(v for v in busy if lo < v < hi)})
        width, left = max((b - a, a) for a, b in zip(points, points[1:], strict=False))
        if width <= self.tolerance:
            return None
        return left + width / 2

    @property
    def _tried(self) -> set[float]:
        return {v for v, _ in self.history}

    @property
    def monotone(self) -> bool:
        """False if some value survived above one that fell (the assumption broke)."""
        return self._passing is None or self._failing is None or self._passing < self._failing

    @property
    def limit(self) -> float | None:
        """The largest value known to survive below the smallest known to fall (None if even
        ``low`` falls)."""
        if self._failing is None:
            return self._passing
        below = [v for v, ok in self.history if ok and v < self._failing]
        return max(below) if below else None

    @property
    def bracket(self) -> tuple[float | None, float | None]:
        return self._passing, self._failing


def bisect(survives: Callable[[float], bool], low: float, high: float, tolerance: float) -> Bisection:
    """Run a bisection to the end with a callable outcome (tests, small scripts)."""
    search = Bisection(low, high, tolerance)
    for value in iter_values(search):
        search.record(value, survives(value))
    return search


def iter_values(search: Bisection) -> Iterator[float]:
    while (value := search.next_value()) is not None:
        yield value
