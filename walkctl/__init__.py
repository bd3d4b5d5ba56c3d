"""walkctl: an experiment runner for humanoid walking research (Faraji et al. 2014, Atlas v3).

The public API (imported on first use, so ``import walkctl`` and ``walkctl --help`` stay
fast and pull neither PyBullet nor pydantic)::

    import walkctl
    exp = walkctl.load_experiment("walk", overrides=["controller.v_ref=[0.3,0]"])  # path or bundled name
    summary = walkctl.run_experiment(exp, recording=None)   # the summary dict of `walkctl run`
    with walkctl.Session(exp) as session:                   # built, not yet stepped
        session.step(500)                                   # 500 ticks of 1 ms, stops early at a fall
        session.time, session.fell, session.summary()
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"


class WalkctlError(Exception):
    """Base of every error walkctl reports to a user (printed without a traceback)."""


#: public name -> the module that defines it (imported lazily by ``__getattr__``)
_LAZY = {
    "load_experiment": "walkctl.config",
    "ConfigError": "walkctl.config",
    "Experiment": "walkctl.config",
    "run_experiment": "walkctl.session",
    "Session": "walkctl.session",
    "bundled_experiments": "walkctl.resources",
}

__all__ = ["WalkctlError", "__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'walkctl' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once imported, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
