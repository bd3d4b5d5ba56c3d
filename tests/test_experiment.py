"""The closed loop's bookkeeping."""

from __future__ import annotations

import pytest


def test_timing_stats_percentiles_in_fixed_memory() -> None:
    import numpy as np

    from walkctl.experiment import TimingStats

    rng = np.random.default_rng(0)
    values = rng.gamma(2.0, 0.2, 20000)
    stats = TimingStats()
    for v in values:
        stats.add(float(v))
    summary = stats.summary()
    assert summary["mean"] == pytest.approx(values.mean(), abs=1e-3)
    assert summary["p50"] == pytest.approx(np.percentile(values, 50), abs=0.011)
    assert summary["p99"] == pytest.approx(np.percentile(values, 99), abs=0.011)
    zeros = TimingStats()
    zeros.add(0.0)
    assert zeros.summary(p50=False) == {"mean": 0.0, "p99": 0.0}
