"""What a sweep leaves beside its trials: the table of limits (printed, ``limits.json``,
``results.md``), a plot of every trial (``trials.png``) and, for a map sweep, the map
(``map.json``, ``map.png``: maps.py)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from walkctl.sweep.maps import build_map, map_markdown, write_maps
from walkctl.sweep.runner import RowResult
from walkctl.sweep.suite import MapSpec


def _num(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:.4g}"


def limit_text(result: RowResult) -> str:
    row = result.row
    if result.status == "below low":
        return f"< {_num(row.low)}"
    if result.status == "at or above high":
        return f">= {_num(row.high)}"
    if result.limit is None:
        return "-"
    return _num(result.limit)


def survival_by_value(result: RowResult) -> list[tuple[float, int, int]]:
    """(value, seeds that survived, seeds tried) for every value the row tried, ascending."""
    counts: dict[float, list[int]] = {}
    for trial in result.trials:
        c = counts.setdefault(float(trial["value"]), [0, 0])
        c[0] += bool(trial["survived"])
        c[1] += 1
    return [(v, s, n) for v, (s, n) in sorted(counts.items())]


def seed_bracket(result: RowResult, seed: int) -> tuple[float | None, float | None]:
    """What one seed's trials of the row say on their own: (the largest value it survived
    below the smallest at which it fell, that smallest fall); None where there is none."""
    mine = [(float(t["value"]), bool(t["survived"])) for t in result.trials if t["seed"] == seed]
    fell = min((v for v, ok in mine if not ok), default=None)
    below = [v for v, ok in mine if ok and (fell is None or v < fell)]
    return (max(below) if below else None), fell


def single_seed_limit(result: RowResult) -> float | None:
    """The limit the first seed alone gives from the same trials: the largest value it
    survived below the smallest value at which it fell (None if it survived none there)."""
    return seed_bracket(result, result.row.seeds[0])[0]


def weakest_seeds(result: RowResult) -> list[int]:
    """The seeds that fell at the row's smallest failing value: with ``per_seed``, the states
    that set the limit (empty where nothing fell)."""
    failing = result.bracket[1]
    if failing is None:
        return []
    fell = {int(t["seed"]) for t in result.trials if float(t["value"]) == float(failing) and not t["survived"]}
    return [seed for seed in result.row.seeds if seed in fell]


def _settings_text(settings: dict) -> str:
    return ", ".join(f"{path}={_num(v) if isinstance(v, float) else v}" for path, v in settings.items())


def _seed_label(result: RowResult, seed: int) -> str:
    """'seed k (path=value, ...)', or 'seed k' where the seed has no settings of its own."""
    settings = result.row.seed_settings(seed)
    return f"seed {seed}" + (f" ({_settings_text(settings)})" if settings else "")


def _weakest_note(result: RowResult) -> str:
    """For a ``per_seed`` row: which state(s) fell at the failing value."""
    seeds = weakest_seeds(result) if result.row.per_seed else []
    if not seeds:
        return ""
    return "weakest: " + "; ".join(_seed_label(result, k) for k in seeds)


def by_seed_text(result: RowResult) -> str:
    """'seed k (settings): survived / fell' for each seed of the row, from its own trials."""
    parts = []
    for seed in result.row.seeds:
        passing, failing = seed_bracket(result, seed)
        parts.append(f"{_seed_label(result, seed)}: {_num(passing)} / {_num(failing)}")
    return ", ".join(parts)


def unsolved_plans_at_limit(result: RowResult) -> tuple[int, int] | None:
    """(unconverged, held): the most walking ticks, over the trials at the row's passing value,
    whose footstep plan was not the footstep QP's solution (the trials' ``mpc_unconverged_ticks``
    and ``mpc_held_ticks``). None without a passing value or where its trials do not carry the
    counts (trials of an older walkctl)."""
    passing = result.bracket[0]
    if passing is None:
        return None
    at_limit = [t for t in result.trials if float(t["value"]) == float(passing) and "mpc_held_ticks" in t]
    if not at_limit:
        return None
    return max(t["mpc_unconverged_ticks"] for t in at_limit), max(t["mpc_held_ticks"] for t in at_limit)


def _unsolved_note(result: RowResult) -> str:
    counts = unsolved_plans_at_limit(result)
    if counts is None or not any(counts):
        return ""
    return f"footstep plans not solved at the limit: {counts[0]} unconverged, {counts[1]} held ticks"


def _several_seeds(results: list[RowResult]) -> bool:
    return any(len(r.row.seeds) > 1 for r in results)


def _same_run_note(result: RowResult) -> str:
    copies = sum("same_run_as_seed" in t for t in result.trials)
    if not copies:
        return ""
    return f" ({copies} of {len(result.trials)} trials are one run standing for every seed: no noise there)"


def survival_text(result: RowResult) -> str:
    """'value: survived/tried' for each value tried (the values where some seed fell and some
    survived show how much of the limit is luck)."""
    return ", ".join(f"{_num(v)}: {s}/{n}" for v, s, n in survival_by_value(result))


def table_rows(results: list[RowResult]) -> list[list[str]]:
    out = []
    for r in results:
        passing, failing = r.bracket
        ratio = "-" if r.ratio is None else f"{r.ratio:.2f}"
        if r.status == "at or above high" and r.row.paper:
            ratio = f">= {r.row.high / r.row.paper:.2f}"
        verdict = ""
        if r.row.paper is not None and r.status in ("bracketed", "below low", "not monotone"):
            verdict = "below the paper" if (r.limit is None or r.limit < r.row.paper) else ""
        cells = [
            r.row.name,
            r.row.param_label,
            limit_text(r),
            f"{_num(passing)} / {_num(failing)}",
            _num(r.row.paper),
            ratio,
            str(len(r.trials)),
        ]
        if _several_seeds(results):
            cells += [str(len(r.row.seeds)), _num(single_seed_limit(r))]
        notes = (r.status if r.status != "bracketed" else "", verdict, _weakest_note(r), _unsolved_note(r))
        cells.append(", ".join(x for x in notes if x))
        out.append(cells)
    return out


HEADER = ["row", "parameter", "limit", "survived / fell", "paper", "ratio", "trials", "note"]
SEED_COLUMNS = ["seeds", "1-seed limit"]  # with more than one seed per value, before "note"


def header(results: list[RowResult]) -> list[str]:
    return [*HEADER[:-1], *SEED_COLUMNS, HEADER[-1]] if _several_seeds(results) else HEADER


def text_table(results: list[RowResult]) -> str:
    head = header(results)
    rows = [head, *table_rows(results)]
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def markdown_table(results: list[RowResult]) -> str:
    rows = table_rows(results)
    head = header(results)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows]
    if _several_seeds(results):
        lines += ["", "Survival by value (seeds that survived / seeds tried):", ""]
        lines += [f"- {r.row.name}: {survival_text(r)}{_same_run_note(r)}" for r in results]
        if states := [r for r in results if r.row.per_seed]:
            lines += ["", "By state (each seed's own trials: largest survived / smallest fallen):", ""]
            lines += [f"- {r.row.name}: {by_seed_text(r)}" for r in states]
    return "\n".join(lines)


def _seed_entry(result: RowResult, seed: int) -> dict:
    """limits.json's ``by_seed`` entry: the seed's own bracket (and its ``per_seed`` mapping)."""
    passing, failing = seed_bracket(result, seed)
    entry = {"seed": seed, "survived": passing, "fell": failing}
    if result.row.per_seed:
        entry["per_seed"] = result.row.seed_settings(seed)
    return entry


def _row_dict(result: RowResult) -> dict:
    """limits.json's entry: the row's result, each value's survival and the first seed's limit."""
    return {
        **result.as_dict(),
        "survival": [{"value": v, "survived": k, "tried": n} for v, k, n in survival_by_value(result)],
        "single_seed_limit": single_seed_limit(result),
        "by_seed": [_seed_entry(result, seed) for seed in result.row.seeds],
        "weakest_seeds": weakest_seeds(result),
        "mpc_plans_at_limit": (
            None
            if (counts := unsolved_plans_at_limit(result)) is None
            else {"unconverged_ticks": counts[0], "held_ticks": counts[1]}
        ),
    }


def write_reports(
    directory: Path,
    name: str,
    results: list[RowResult],
    command: str,
    wall_s: float,
    maps: tuple[MapSpec, ...] | list[MapSpec] = (),
) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    limits = directory / "limits.json"
    limits.write_text(
        json.dumps({"sweep": name, "wall_time": round(wall_s, 1), "rows": [_row_dict(r) for r in results]}, indent=2)
        + "\n"
    )
    md = directory / "results.md"
    md.write_text(
        f"# Sweep `{name}`\n\n`{command}`, wall time {wall_s / 60:.1f} min.\n\n"
        "limit: the largest value tried at which every seed survived (bisection to the tolerance);\n"
        "survived / fell: the bracket. Trials: trials.jsonl; plot: trials.png.\n\n"
        + markdown_table(results)
        + "\n"
        + "".join("\n" + map_markdown(build_map(spec, results)) for spec in maps)
    )
    written = [limits, md, *write_maps(directory, maps, results)]
    png = plot_trials(directory / "trials.png", name, results)
    if png is not None:
        written.append(png)
    return written


def plot_trials(path: Path, name: str, results: list[RowResult]) -> Path | None:
    """One panel per row: each trial's value against how long the robot stayed up (the full
    duration if it survived), the limit and the paper's value as vertical lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(results)
    if n == 0:
        return None
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.2 * rows), squeeze=False)
    for ax, r in zip(axes.flat, results, strict=False):
        survived = [t for t in r.trials if t["survived"]]
        fell = [t for t in r.trials if not t["survived"]]
        ax.scatter([t["value"] for t in survived], [t["sim_time"] for t in survived], c="tab:green", marker="o",
                   label="survived")  # fmt: skip
        ax.scatter([t["value"] for t in fell], [t["fall_time"] for t in fell], c="tab:red", marker="x",
                   label="fell (fall time)")  # fmt: skip
        if r.limit is not None:
            ax.axvline(r.limit, color="tab:green", lw=1, label=f"limit {r.limit:.4g}")
        if r.row.paper is not None:
            ax.axvline(r.row.paper, color="k", ls="--", lw=1, label=f"paper {r.row.paper:.4g}")
        ax.set_title(r.row.name, fontsize=10)
        ax.set_xlabel(r.row.param_label, fontsize=7)
        ax.set_ylabel("time up [s]")
        ax.set_ylim(0, r.row.duration * 1.08)
        ax.set_xlim(r.row.low - 0.03 * (r.row.high - r.row.low), r.row.high + 0.03 * (r.row.high - r.row.low))
        ax.legend(fontsize=6, loc="lower left")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(f"sweep {name}: trials", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
