"""Map sweeps: a row with ``grid:`` is bisected in every cell (combination of the grid's values;
suite.py expands it into one row per cell). This module gathers the cells' results into the
map (``map.json``), draws it (``map.png``: a polar plot of the limit against a push direction,
else a heat map, or for one axis a line or bar plot) and prints it as a table.

When the swept parameter is a push's size (``perturbations.pushes.I.magnitude`` or
``perturbations.pushes.I.force.K``), each cell also gets the push's impulse at the limit
(|force| x duration, N s) and the velocity change it gives the whole robot (impulse / robot
mass, m/s; the mass of the robot model plus the experiment's ``robot.added_mass``).
"""

from __future__ import annotations

import json
import math
import re
import textwrap
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path
from typing import Any

from walkctl import WalkctlError
from walkctl.config import validate_tree
from walkctl.sweep.runner import RowResult
from walkctl.sweep.suite import MapSpec, Row, axis_labels, format_value

MAP_FILE, MAP_PLOT = "map.json", "map.png"

#: The fields whose value is a push's size: the swept param must be only these for the map to
#: carry impulse and delta-v.
PUSH_SIZE = re.compile(r"^perturbations\.pushes\.(\d+)\.(magnitude|force\.[0-2])$")


# --- impulse and delta-v --------------------------------------------------------------------


def pushes_sized_by(param: Mapping[str, float]) -> dict[int, str] | None:
    """The pushes whose size the param sets: push index -> ``magnitude`` or ``force``; None if
    any path of the param is not a push's size."""
    out: dict[int, str] = {}
    for path in param:
        m = PUSH_SIZE.match(path)
        if m is None:
            return None
        index = int(m.group(1))
        if out.get(index) != "magnitude":  # (a push's magnitude sets its size, whatever its force)
            out[index] = "magnitude" if m.group(2) == "magnitude" else "force"
    return out or None


@cache
def model_mass(model: str) -> float:
    """The robot model's total mass [kg] (Pinocchio, from the URDF)."""
    from walkctl.robot.model import RobotModel, urdf_path

    return RobotModel(urdf_path(model)).total_mass


def push_impulse(tree: dict, pushes: Mapping[int, str]) -> float:
    """The impulse [N s] of the pushes of an experiment tree: the sum of |force| x duration (or
    |magnitude| x duration) over the pushes the param sizes. The push's fields as the tree gives
    them, else (a field left to its default) as the validated experiment has them."""
    total = 0.0
    for index, kind in pushes.items():
        push = tree["perturbations"]["pushes"][index]
        if "duration" not in push or kind not in push:
            checked = validate_tree(tree, "map cell").perturbations.pushes[index]
            push = {"duration": checked.duration, kind: getattr(checked, kind, None) or 0.0, **push}
        if kind == "magnitude":
            size = abs(float(push["magnitude"]))
        else:
            size = math.sqrt(sum(float(f) ** 2 for f in push["force"]))
        total += size * float(push["duration"])
    return total


def robot_mass(tree: dict) -> float:
    """The simulated robot's mass [kg]: the model's plus the experiment's added mass."""
    exp = validate_tree(tree, "map cell")
    return model_mass(exp.robot.model) + sum(exp.robot.added_mass.values())


def delta_v(impulse: float, mass: float) -> float:
    """The velocity change [m/s] an impulse [N s] gives a free body of ``mass`` [kg]."""
    return impulse / mass


# --- the map --------------------------------------------------------------------------------


def _plain(value: float | None) -> float | None:
    return None if value is None else float(value)


def build_map(spec: MapSpec, results: Sequence[RowResult]) -> dict[str, Any]:
    """The map of ``spec`` from the sweep's results (those of its cells are picked by name)."""
    by_name = {r.row.name: r for r in results}
    first: Row = spec.cells[0]
    pushes = pushes_sized_by(spec.param)
    out: dict[str, Any] = {
        "name": spec.name,
        "param": spec.param_label,
        "axes": spec.axes,
        "low": first.low,
        "high": first.high,
        "tolerance": first.tolerance,
        "seeds": list(first.seeds),
    }
    cells = []
    for row in spec.cells:
        r = by_name[row.name]
        passing, failing = r.bracket
        cell: dict[str, Any] = {
            "coords": row.cell,
            "limit": _plain(r.limit),
            "survived": _plain(passing),
            "fell": _plain(failing),
            "trials": len(r.trials),
            "status": r.status,
        }
        if pushes is not None:
            if r.limit is None:
                cell["impulse"] = cell["delta_v"] = None
            else:
                tree = row.tree_at(r.limit, row.seeds[0])
                impulse = push_impulse(tree, pushes)
                cell["impulse"] = round(impulse, 6)
                cell["delta_v"] = round(delta_v(impulse, robot_mass(tree)), 6)
            placed = push_placement(row.tree_at(row.low, row.seeds[0]), next(iter(pushes)))
            if placed is not None:
                cell["push_duration"], cell["swing"] = placed
        cells.append(cell)
    if pushes is not None:
        out["robot_mass"] = round(robot_mass(first.tree_at(first.low, first.seeds[0])), 3)
        if first.paper is not None:
            out["paper"] = first.paper
    out["cells"] = cells
    return out


def push_placement(tree: dict, index: int) -> tuple[float, str | None] | None:
    """(duration [s], the foot swinging when it begins: "left" | "right" | None) of push
    ``index``: the swinging foot of a push placed at_step K follows from the gait (the first
    stance foot stands on even K); a push at a time says nothing about it here."""
    try:
        exp = validate_tree(tree, "map cell")
        push = exp.perturbations.pushes[index]
    except (WalkctlError, IndexError):
        return None
    if push.at_step is None:
        return push.duration, None
    first = exp.controller.to_params().gains.gait.first_stance
    stance = first if push.at_step % 2 == 0 else ("right" if first == "left" else "left")
    return push.duration, "right" if stance == "left" else "left"


#: IHMC's Atlas push-recovery tests (the figures issue #15 quotes): the delta-v [m/s] their
#: controller passes, quick pushes (0.05 s) and long ones (0.8 of a swing), by direction in
#: the robot's frame; "outward": pushed towards the swinging foot's side, "inward": towards
#: the stance foot's.
IHMC_DELTA_V = {
    "quick": {"forward": 0.8, "backward": 0.8, "outward": 0.6, "inward": 0.3},
    "long": {"forward": 0.6, "backward": 0.6, "outward": 0.5, "inward": 0.3},
}
QUICK_PUSH_MAX_S = 0.1  # pushes this short or shorter are compared with IHMC's quick pushes


def direction_class(direction_deg: float, swing: str | None) -> str | None:
    """forward / backward / outward / inward for the four axis directions (None between them,
    or for a lateral push whose swinging foot is not known)."""
    a = round(float(direction_deg)) % 360
    if a == 0:
        return "forward"
    if a == 180:
        return "backward"
    if a in (90, 270) and swing is not None:
        towards = "left" if a == 90 else "right"
        return "outward" if towards == swing else "inward"
    return None


def direction_summary(data: Mapping[str, Any]) -> list[dict[str, Any]] | None:
    """Per value of the map's direction axis: the weakest cell (lowest limit over the other
    axes: the phase, the step), its limit [N] and delta-v [m/s], beside the paper's value
    (the row's ``paper``, as delta-v for the same push duration) and IHMC's delta-v for that
    direction and push length. None unless the map sizes a push and has a direction axis."""
    direction = direction_axis(data["axes"])
    if direction is None or "robot_mass" not in data:
        return None
    mass, paper = data["robot_mass"], data.get("paper")
    out = []
    for value in data["axes"][direction]:
        cells = [c for c in data["cells"] if c["coords"][direction] == value]
        known = [c for c in cells if c["limit"] is not None]
        weakest = min(known, key=lambda c: c["limit"]) if len(known) == len(cells) and known else None
        entry: dict[str, Any] = {"direction_deg": value, "cells": len(cells), "weakest": None}
        if weakest is None:
            entry["note"] = "a cell has no limit (fell at low)" if cells else "no cells"
            out.append(entry)
            continue
        duration = weakest.get("push_duration")
        entry.update(
            weakest={k: v for k, v in weakest["coords"].items() if k != direction},
            limit=weakest["limit"],
            delta_v=weakest["delta_v"],
            swing=weakest.get("swing"),
        )
        if paper is not None and duration:
            entry["paper"], entry["paper_delta_v"] = paper, round(paper * duration / mass, 4)
        kind = direction_class(value, weakest.get("swing"))
        if kind is not None and duration:
            length = "quick" if duration <= QUICK_PUSH_MAX_S + 1e-9 else "long"
            entry["ihmc"] = f"{length} {kind}"
            entry["ihmc_delta_v"] = IHMC_DELTA_V[length][kind]
        out.append(entry)
    return out


def direction_text(data: Mapping[str, Any]) -> str:
    """The per-direction summary as a text table ('' when the map has none)."""
    rows = direction_summary(data)
    if not rows:
        return ""
    header = ["direction [deg]", "weakest cell", "swing", "limit [N]", "delta-v [m/s]", "paper", "IHMC"]
    table = [header]
    for r in rows:
        paper = f"{r['paper']:g} N = {r['paper_delta_v']:.3g} m/s" if "paper" in r else "-"
        ihmc = f"{r['ihmc_delta_v']:g} m/s ({r['ihmc']})" if "ihmc" in r else "-"
        if r["weakest"] is None:
            table.append([format_value(r["direction_deg"]), r.get("note", "-"), "-", "-", "-", paper, ihmc])
            continue
        where = ", ".join(f"{axis_labels([k])[k]}={format_value(v)}" for k, v in r["weakest"].items()) or "-"
        table.append(
            [
                format_value(r["direction_deg"]),
                where,
                r["swing"] or "-",
                _num(r["limit"]),
                _num(r["delta_v"]),
                paper,
                ihmc,
            ]
        )
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in table]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "per direction, the weakest phase:\n" + "\n".join(lines)


def map_files(directory: Path, spec: MapSpec, count: int) -> tuple[Path, Path]:
    """``map.json`` / ``map.png``; with several maps in one sweep, ``map-NAME.json`` / ``.png``."""
    if count == 1:
        return directory / MAP_FILE, directory / MAP_PLOT
    slug = "".join(c if c.isalnum() or c in "-_." else "_" for c in spec.name)
    return directory / f"map-{slug}.json", directory / f"map-{slug}.png"


def write_maps(directory: Path, maps: Sequence[MapSpec], results: Sequence[RowResult]) -> list[Path]:
    written = []
    for spec in maps:
        data = build_map(spec, results)
        json_path, png_path = map_files(directory, spec, len(maps))
        json_path.write_text(json.dumps(data, indent=2) + "\n")
        written.append(json_path)
        plot_map(png_path, data)
        written.append(png_path)
    return written


# --- the table ------------------------------------------------------------------------------


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


def _limit_text(cell: Mapping[str, Any], data: Mapping[str, Any]) -> str:
    if cell["status"] == "below low":
        return f"< {_num(data['low'])}"
    if cell["status"] == "at or above high":
        return f">= {_num(data['high'])}"
    return _num(cell["limit"])


def map_rows(data: Mapping[str, Any]) -> tuple[list[str], list[list[str]]]:
    labels = axis_labels(list(data["axes"]))
    push = "robot_mass" in data
    header = [*labels.values(), "limit", "survived / fell", "trials"]
    header += ["impulse [N s]", "delta-v [m/s]"] if push else []
    header += ["note"]
    rows = []
    for cell in data["cells"]:
        row = [format_value(cell["coords"][p]) for p in labels]
        row += [_limit_text(cell, data), f"{_num(cell['survived'])} / {_num(cell['fell'])}", str(cell["trials"])]
        if push:
            row += [_num(cell["impulse"]), _num(cell["delta_v"])]
        row += [cell["status"] if cell["status"] != "bracketed" else ""]
        rows.append(row)
    return header, rows


def _title(data: Mapping[str, Any], mass: bool = True) -> str:
    name = "" if data["name"] == data["param"] else f" {data['name']}"
    title = f"map{name}: limit of {data['param']}"
    if mass and "robot_mass" in data:
        title += f" (delta-v for a robot of {data['robot_mass']:.1f} kg)"
    return title


def map_text(data: Mapping[str, Any]) -> str:
    header, rows = map_rows(data)
    table = [header, *rows]
    widths = [max(len(r[i]) for r in table) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in table]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return _title(data) + "\n" + "\n".join(lines)


def map_markdown(data: Mapping[str, Any]) -> str:
    header, rows = map_rows(data)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows]
    summary = direction_text(data)
    tail = f"\n```\n{summary}\n```\n" if summary else ""
    return f"### {_title(data)}\n\n" + "\n".join(lines) + "\n" + tail


# --- the plot -------------------------------------------------------------------------------


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def direction_axis(axes: Mapping[str, Sequence[Any]]) -> str | None:
    """The first axis that is a direction in degrees (its path ends in ``direction_deg``)."""
    for path, values in axes.items():
        if path.endswith("direction_deg") and all(_is_number(v) for v in values):
            return path
    return None


def _others(data: Mapping[str, Any], skip: Sequence[str]) -> list[tuple[str, list[dict]]]:
    """The cells grouped by their coordinates on the axes not in ``skip`` (label, cells)."""
    labels = axis_labels(list(data["axes"]))
    rest = [p for p in data["axes"] if p not in skip]
    groups: dict[str, list[dict]] = {}
    for cell in data["cells"]:
        key = ", ".join(f"{labels[p]}={format_value(cell['coords'][p])}" for p in rest)
        groups.setdefault(key, []).append(cell)
    return list(groups.items())


def plot_map(path: Path, data: Mapping[str, Any]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = data["axes"]
    labels = axis_labels(list(axes))
    direction = direction_axis(axes)
    title = _title(data, mass=False)
    if direction is not None:
        fig = _polar(plt, data, direction, labels)
    elif len(axes) == 1:
        fig = _line(plt, data, next(iter(axes)), labels)
    else:
        fig = _heat(plt, data, list(axes)[:2], labels)
    fig.suptitle("\n".join(textwrap.wrap(title, 70)), fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _polar(plt, data: Mapping[str, Any], direction: str, labels: Mapping[str, str]):
    """Limit (radius) against the push direction (0 forward, up; 90 left, counter-clockwise),
    one curve per value of the other axes; a cell that fell even at ``low`` is an x at the
    centre, one that survived ``high`` a triangle."""
    fig = plt.figure(figsize=(6.4, 6.0))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    for label, cells in _others(data, [direction]):
        cells = sorted(cells, key=lambda c: c["coords"][direction] % 360)
        theta = [math.radians(c["coords"][direction]) for c in cells]
        radius = [c["limit"] if c["limit"] is not None else 0.0 for c in cells]
        if len(cells) > 2:  # a closed curve when the directions go round
            gaps = [b - a for a, b in zip(theta, theta[1:], strict=False)]
            if 2 * math.pi - (theta[-1] - theta[0]) <= max(gaps) + 1e-9:
                theta, radius = [*theta, theta[0] + 2 * math.pi], [*radius, radius[0]]
        (line,) = ax.plot(theta, radius, marker="o", ms=4, label=label or data["param"])
        for c in cells:
            if c["status"] == "below low":
                ax.plot(math.radians(c["coords"][direction]), 0.0, "x", color=line.get_color())
            elif c["status"] == "at or above high":
                ax.plot(math.radians(c["coords"][direction]), c["limit"], "^", color=line.get_color())
    ax.set_rlim(0, max(data["high"], 1e-9) * 1.05)
    ax.set_title(f"limit vs {labels[direction]} (0 forward, 90 left)", fontsize=9)
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(-0.1, -0.12))
    return fig


def _line(plt, data: Mapping[str, Any], axis: str, labels: Mapping[str, str]):
    """One axis: the limit against the axis' values, a line for numbers, bars otherwise; the
    bar above each point reaches the bracket's falling end."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    cells = data["cells"]
    values = [c["coords"][axis] for c in cells]
    limits = [c["limit"] if c["limit"] is not None else 0.0 for c in cells]
    up = [max(0.0, (c["fell"] - c["limit"])) if c["fell"] is not None and c["limit"] is not None else 0.0
          for c in cells]  # fmt: skip
    if all(_is_number(v) for v in values):
        order = sorted(range(len(values)), key=lambda i: values[i])
        xs = [values[i] for i in order]
        ax.errorbar(xs, [limits[i] for i in order], yerr=[[0] * len(order), [up[i] for i in order]], marker="o",
                    capsize=3)  # fmt: skip
    else:
        xs = list(range(len(values)))
        ax.bar(xs, limits, yerr=[[0] * len(xs), up], capsize=3, color="tab:blue", alpha=0.8)
        ax.set_xticks(xs, [format_value(v) for v in values], rotation=30, fontsize=8)
    ax.set_xlabel(labels[axis])
    ax.set_ylabel(f"limit: {data['param']}", fontsize=8)
    ax.set_ylim(0, data["high"] * 1.05 if data["high"] > 0 else None)
    ax.grid(alpha=0.3)
    return fig


def _heat(plt, data: Mapping[str, Any], pair: list[str], labels: Mapping[str, str]):
    """Two or more axes: a heat map of the limit over the first two (rows, columns), one panel
    per combination of the others; each cell labelled with its limit (and a push's impulse)."""
    import numpy as np

    ya, xa = pair
    ys, xs = data["axes"][ya], data["axes"][xa]
    groups = _others(data, pair)
    n = len(groups)
    cols = min(3, n)
    nrows = math.ceil(n / cols)
    fig, grid = plt.subplots(nrows, cols, figsize=(max(5.6, 0.9 * len(xs) + 2.4) * cols, (0.6 * len(ys) + 2.0) * nrows),
                             squeeze=False)  # fmt: skip
    key = json.dumps
    for ax, (label, cells) in zip(grid.flat, groups, strict=False):
        at = {(key(c["coords"][ya]), key(c["coords"][xa])): c for c in cells}
        z = np.full((len(ys), len(xs)), np.nan)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                c = at.get((key(yv), key(xv)))
                if c is not None and c["limit"] is not None:
                    z[i, j] = c["limit"]
                elif c is not None:
                    z[i, j] = data["low"]
        image = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis", vmin=data["low"], vmax=data["high"])
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                c = at.get((key(yv), key(xv)))
                if c is not None:
                    light = not np.isnan(z[i, j]) and z[i, j] > data["low"] + 0.6 * (data["high"] - data["low"])
                    text = _limit_text(c, data)
                    if c.get("impulse") is not None:
                        text += f"\n{c['impulse']:.3g} N s"
                    ax.text(j, i, text, ha="center", va="center", fontsize=7, color="k" if light else "w")
        ax.set_xticks(range(len(xs)), [format_value(v) for v in xs], fontsize=7)
        ax.set_yticks(range(len(ys)), [format_value(v) for v in ys], fontsize=7)
        ax.set_xlabel(labels[xa])
        ax.set_ylabel(labels[ya])
        if label:
            ax.set_title(label, fontsize=8)
        fig.colorbar(image, ax=ax, label="limit", shrink=0.9)
    for ax in list(grid.flat)[n:]:
        ax.axis("off")
    return fig
