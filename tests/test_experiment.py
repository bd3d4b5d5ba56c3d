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


def test_the_seed_changes_a_run_only_through_its_noise() -> None:
    """``Experiment.seed_matters``: without noise two seeds give the same run, bit for bit
    (what lets a sweep run one seed for all); with noise they do not."""
    from pathlib import Path

    from walkctl.config import load_experiment
    from walkctl.session import Session

    stepping = Path(__file__).resolve().parents[1] / "experiments" / "stepping.yaml"

    def final_state(*sets: str) -> tuple[bool, list[float]]:
        exp = load_experiment(stepping, ["duration=0.6", *sets])
        with Session(exp, metrics=False) as session:
            session.run()
            return exp.seed_matters, session.observation.position_base_in_world.tolist()

    quiet = [final_state(f"seed={s}") for s in (0, 1)]
    assert quiet[0] == (False, quiet[1][1])
    noisy = [final_state(f"seed={s}", "perturbations.noise.torque_nm=1.0") for s in (0, 1)]
    assert noisy[0][0] and noisy[0][1] != noisy[1][1]
    rough = load_experiment(stepping, ["world.terrain={kind: rough, amplitude: 0.02, wavelength: 1.0}"])
    assert (
        rough.seed_matters
        and not load_experiment(
            stepping, ["world.terrain={kind: rough, amplitude: 0.02, wavelength: 1.0, seed: 3}"]
        ).seed_matters
    )
