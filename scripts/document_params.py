"""Write the controller-parameter table of docs/experiment-file.md from the dataclasses.

    python scripts/document_params.py          # print the table
    python scripts/document_params.py --write  # replace it between the markers in the doc

Every row comes from ``walkctl.config.parameter_rows`` (the ``param`` metadata of
``walkctl.control.params``), so the doc cannot drift from the code; tests/test_params.py checks
that the doc holds exactly this table.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
DOC = ROOT / "docs" / "experiment-file.md"
BEGIN, END = "<!-- parameters:begin -->", "<!-- parameters:end -->"


def _range(bounds: dict) -> str:
    low = f"> {bounds['gt']:g}" if "gt" in bounds else f">= {bounds['ge']:g}" if "ge" in bounds else ""
    high = f"< {bounds['lt']:g}" if "lt" in bounds else f"<= {bounds['le']:g}" if "le" in bounds else ""
    return ", ".join(x for x in (low, high) if x)


def _value(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{x:g}" for x in value) + "]"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def table() -> str:
    from walkctl.config import parameter_rows

    lines = ["| parameter | default | unit | range | meaning |", "| --- | --- | --- | --- | --- |"]
    for path, default, unit, doc, bounds in parameter_rows():
        lines.append(f"| `{path}` | {_value(default)} | {unit} | {_range(bounds)} | {doc} |")
    return "\n".join(lines)


def document(text: str) -> str:
    """``text`` with the table between the markers replaced by the current one."""
    head, _, rest = text.partition(BEGIN)
    _, _, tail = rest.partition(END)
    return f"{head}{BEGIN}\n{table()}\n{END}{tail}"


def main() -> None:
    if "--write" in sys.argv[1:]:
        DOC.write_text(document(DOC.read_text()))
    else:
        print(table())


if __name__ == "__main__":
    main()
