"""``param``: a dataclass field that carries its unit, range and meaning.

The controller's parameters are plain frozen dataclasses (``walkctl.control.params``). Their
fields are declared with :func:`param`, so the experiment file's schema (``walkctl.config``),
its range checks and the parameter table in docs/experiment-file.md are all derived from the
one declaration, and a default cannot drift between them.
"""

from __future__ import annotations

import dataclasses
from typing import Any


def param(
    default: Any,
    unit: str,
    doc: str,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
) -> Any:
    """A dataclass field with ``default`` (``dataclasses.MISSING``: required) and its metadata:
    ``unit`` ("" for none), a one-line ``doc`` and the bounds an experiment file may set it to
    (inclusive ``ge``/``le``, strict ``gt``/``lt``)."""
    bounds = {k: v for k, v in (("ge", ge), ("gt", gt), ("le", le), ("lt", lt)) if v is not None}
    metadata = {"unit": unit, "doc": doc, "bounds": bounds}
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)
