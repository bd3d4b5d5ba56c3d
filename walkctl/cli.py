"""The walkctl command line: run, sweep, validate, list. It parses arguments, calls the
library (walkctl.session builds and runs an experiment, walkctl.sweep sweeps) and prints."""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path
from typing import Annotated

import typer

from walkctl import WalkctlError, resources
from walkctl.config import ConfigError, Experiment, experiment_to_yaml, load_experiment

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Run humanoid walking experiments (Faraji et al. 2014, Atlas v3) and record them.",
)

EXIT_OK, EXIT_FELL, EXIT_INVALID = 0, 1, 2


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(EXIT_INVALID)


def _load(path: Path, overrides: list[str] | None, duration: float | None = None) -> Experiment:
    try:
        exp = load_experiment(path, overrides or [])
        if duration is not None:
            exp = load_experiment(path, [*(overrides or []), f"duration={duration}"])
        return exp
    except ConfigError as err:
        _fail(str(err))
        raise  # unreachable


@app.command()
def validate(
    experiment: Annotated[
        Path, typer.Argument(help="experiment YAML file, sweep file (rows: or param:), or a bundled name")
    ],
    set_: Annotated[list[str] | None, typer.Option("--set", help="override PATH=VALUE")] = None,
) -> None:
    """Parse and check an experiment file and print the resolved experiment; or check a sweep
    file as `sweep` would (every row's experiment at its low and high) and print its rows."""
    from walkctl.sweep.suite import format_value, is_suite_file, load_suite

    target = resources.resolve_experiment(experiment) or experiment
    if target.is_file() and is_suite_file(target):
        try:
            plan = load_suite(target, set_ or [])
        except ConfigError as err:
            _fail(str(err))
            raise
        maps = f", {len(plan.maps)} map(s)" if plan.maps else ""
        typer.echo(f"sweep {plan.name}: {len(plan.rows)} row(s){maps}")
        for row in plan.rows:
            paper = "" if row.paper is None else f", paper {row.paper:g}"
            states = ""
            if row.per_seed:  # each seed's own settings, in seed order
                settings = (", ".join(f"{p}={format_value(v)}" for p, v in entry.items()) for entry in row.per_seed)
                states = f" (per seed: {' / '.join(settings)})"
            typer.echo(
                f"  {row.name}: {row.param_label} over [{row.low:g}, {row.high:g}] to {row.tolerance:g}, "
                f"{len(row.seeds)} seed(s){states}, {row.duration:g} s runs{paper}"
            )
        return
    exp = _load(experiment, set_)
    typer.echo(experiment_to_yaml(exp), nl=False)


@app.command()
def run(
    experiment: Annotated[Path, typer.Argument(help="experiment YAML file, or a bundled experiment's name")],
    set_: Annotated[list[str] | None, typer.Option("--set", help="override one field: PATH=VALUE (YAML value)")] = None,
    duration: Annotated[float | None, typer.Option(help="simulated seconds (overrides the file)")] = None,
    output: Annotated[Path | None, typer.Option(help="recording file (.rrd)")] = None,
    summary: Annotated[Path | None, typer.Option(help="write the summary JSON here")] = None,
    no_recording: Annotated[bool, typer.Option("--no-recording", help="do not write a recording")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="no progress bar, no summary print")] = False,
    gui: Annotated[bool, typer.Option("--gui", help="show the PyBullet GUI")] = False,
    metrics: Annotated[
        Path | None,
        typer.Option(help="write Eurobench-style indicator files (one YAML each, with time series) to this folder"),
    ] = None,
) -> None:
    """Run one experiment closed-loop at 1 kHz; exit 0 if the robot did not fall, 1 if it fell."""
    exp = _load(experiment, set_, duration)
    recording = None if no_recording else (output or exp.recording_path)
    if recording is not None and recording.suffix != ".rrd":
        _fail(f"--output: expected a .rrd file, got {recording}")
    from walkctl.session import run_experiment

    try:
        result = run_experiment(exp, recording=recording, quiet=quiet, gui=gui, metrics_dir=metrics)
    except WalkctlError as err:
        _fail(str(err))
        raise
    text = json.dumps(result, indent=None)
    if summary is not None:
        summary.parent.mkdir(parents=True, exist_ok=True)
        summary.write_text(json.dumps(result, indent=2) + "\n")
    if not quiet:
        typer.echo(text)
    raise typer.Exit(EXIT_FELL if result["fell"] else EXIT_OK)


@app.command("list")
def list_() -> None:
    """The bundled experiments (usable by name: walkctl run NAME), each with its header's first line."""
    names = resources.bundled_experiments()
    width = max((len(n) for n in names), default=0)
    for name in names:
        typer.echo(f"{name:{width}s}  {resources.header_line(resources.bundled_experiment(name))}".rstrip())


@app.command()
def sweep(
    target: Annotated[
        Path,
        typer.Argument(
            help="experiment YAML (with --param), sweep file YAML (rows: a suite, param: one sweep), or a bundled name"
        ),
    ],
    param: Annotated[str | None, typer.Option(help="dotted path of the swept field")] = None,
    low: Annotated[float | None, typer.Option(help="low end of the range")] = None,
    high: Annotated[float | None, typer.Option(help="high end of the range")] = None,
    tolerance: Annotated[float | None, typer.Option(help="bracket width to stop at (default (high-low)/32)")] = None,
    seeds: Annotated[
        int | None,
        typer.Option(help="seeds per value; a value passes if every seed survives (default 1, or the sweep file's)"),
    ] = None,
    jobs: Annotated[
        int | None,
        typer.Option(
            help="trials at once: worker processes or a local Ray's CPUs (default 1; on a Ray cluster: its CPUs)"
        ),
    ] = None,
    output: Annotated[Path | None, typer.Option(help="output folder (default runs/sweep-NAME)")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="continue the sweep in the output folder")] = False,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override a field of the experiment")] = None,
    grid: Annotated[
        list[str] | None,
        typer.Option(
            "--grid", help="a map: PATH=[V1,V2,...] (repeatable); bisect --param in every combination of the values"
        ),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="no progress bar and no per-trial lines")] = False,
    executor: Annotated[
        str,
        typer.Option(help="where trials run: local (worker processes) or ray (Ray tasks; needs the ray extra)"),
    ] = "local",
    address: Annotated[
        str | None,
        typer.Option(help="Ray cluster: auto, ray://HOST:10001, HOST:6379 (default: a local Ray with --jobs CPUs)"),
    ] = None,
    share_prefix: Annotated[
        bool,
        typer.Option(
            help="trials that differ only in a push's force run the ticks before the push once (Linux; same results)"
        ),
    ] = True,
) -> None:
    """Bisect for the largest perturbation the controller tolerates (every seed survives)."""
    import time

    from walkctl.sweep.executors import ExecutorUnavailable, make_executor
    from walkctl.sweep.maps import build_map, direction_text, map_text
    from walkctl.sweep.report import text_table, write_reports
    from walkctl.sweep.runner import SweepError, SweepRunner
    from walkctl.sweep.suite import is_suite_file, load_suite, single_sweep

    if jobs is not None and jobs < 1:
        _fail(f"--jobs must be at least 1 (given: {jobs})")
    try:
        pool = make_executor(executor, jobs, address)
    except ExecutorUnavailable as err:
        _fail(str(err))
        raise
    target = resources.resolve_experiment(target) or target  # a file, else a bundled name
    try:
        if target.is_file() and is_suite_file(target):
            given = [n for n, v in (("--param", param), ("--low", low), ("--high", high), ("--tolerance", tolerance))
                     if v is not None] + (["--grid"] if grid else [])  # fmt: skip
            if given:
                _fail(f"{target} is a sweep file (it has rows: or param:); {', '.join(given)} belong in the file")
            plan = load_suite(target, set_ or [], seeds=seeds)
        else:
            missing = [n for n, v in (("--param", param), ("--low", low), ("--high", high)) if v is None]
            if missing:
                _fail(f"{target}: sweeping one experiment needs {', '.join(missing)} (or pass a suite file with rows:)")
            plan = single_sweep(target, param, low, high, tolerance, seeds or 1, set_ or [], _grid(grid))  # type: ignore[arg-type]
    except ConfigError as err:
        _fail(str(err))
        raise
    directory = output or Path("runs") / f"sweep-{_slug(plan.name)}"
    printer = _SweepPrinter(quiet)
    try:
        runner = SweepRunner(
            plan,
            directory,
            resume=resume,
            on_trial=printer.trial,
            executor=pool,
            share_prefix=share_prefix,
        )
    except FileExistsError as err:
        _fail(str(err))
        raise
    if not quiet:
        typer.echo(
            f"sweep {plan.name}: {len(plan.rows)} row(s)"
            + "".join(f" (map {m.name!r}: {len(m.cells)} cells)" for m in plan.maps)
            + f", {pool.describe()}, trials in {directory}/trials.jsonl"
            + (f"; {runner.resumed} finished trial(s) resumed" if resume else "")
            + (f"; {runner.ignored} trial(s) of other row definitions ignored" if runner.ignored else ""),
            err=True,
        )
    printer.start(runner)
    start = time.monotonic()

    def _terminate(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # SIGTERM (kill, a batch system's time limit) stops as Ctrl-C does

    previous_sigterm = signal.signal(signal.SIGTERM, _terminate)
    try:
        results = runner.run()
    except KeyboardInterrupt:
        printer.stop()
        typer.echo(
            f"interrupted: {runner.trials_done} finished trial(s) are in {runner.log.path}; "
            f"continue with the same command and --resume",
            err=True,
        )
        raise typer.Exit(130) from None
    except SweepError as err:
        printer.stop()
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(EXIT_FELL) from None
    except ExecutorUnavailable as err:
        printer.stop()
        _fail(str(err))
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)
    printer.stop()
    wall = time.monotonic() - start
    command = "walkctl sweep " + " ".join(sys.argv[2:]) if len(sys.argv) > 2 else f"walkctl sweep {target}"
    written = write_reports(directory, plan.name, results, command, wall, plan.maps)
    plain = [r for r in results if r.row.map is None]
    if plain or not plan.maps:
        typer.echo(text_table(plain))
    for spec in plan.maps:
        data = build_map(spec, results)
        typer.echo(("\n" if plain or spec is not plan.maps[0] else "") + map_text(data))
        summary = direction_text(data)
        if summary:
            typer.echo("\n" + summary)
    if not quiet:
        typer.echo(f"wall time {wall / 60:.1f} min; wrote " + ", ".join(str(p) for p in written), err=True)


def _grid(assignments: list[str] | None) -> dict[str, list] | None:
    """``--grid PATH=[V1,V2]`` (repeatable) -> {PATH: [V1, V2]}."""
    from walkctl.config import parse_override

    if not assignments:
        return None
    out: dict[str, list] = {}
    for assignment in assignments:
        try:
            path, values = parse_override(assignment)
        except ConfigError as err:
            _fail(str(err).replace("--set", "--grid", 1))
            raise
        if not isinstance(values, list) or not values:
            _fail(f"--grid {path}: expected a non-empty list of values, e.g. {path}=[0.1,0.2] (given: {values!r})")
        if path in out:
            _fail(f"--grid {path}: given twice")
        out[path] = values
    return out


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in text)


class _SweepPrinter:
    """Each trial as it lands (above a Rich progress bar of trials done) unless quiet."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.progress = None
        self.runner = None
        self._pending: list[str] = []

    def start(self, runner) -> None:
        self.runner = runner
        if self.quiet:
            return
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.progress = Progress(
            TextColumn("[bold]trials"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("(total estimated)"),
            TimeElapsedColumn(),
            console=Console(stderr=True),
            transient=True,
        )
        self.task = self.progress.add_task("trials", total=runner.trials_estimated, completed=runner.trials_done)
        self.progress.start()

    def trial(self, record: dict, cached: bool) -> None:
        if self.quiet:
            return
        if record["survived"]:
            outcome = f"survived {record['sim_time']:.1f} s"
        else:
            outcome = f"FELL at {record['fall_time']:.2f} s ({record['fall_reason']})"
        same = record.get("same_run_as_seed")
        if same is None:
            cost = f"wall {record['wall_time']:.0f} s"
        else:
            cost = f"the run of seed {same} (no noise there: every seed alike)"
        line = (
            f"{'resumed ' if cached else ''}[{record['row']}] {record['value']:.5g}  seed {record['seed']}: "
            f"{outcome}, {cost}"
        )
        if self.progress is None:  # resumed trials replayed before the bar starts
            typer.echo(line, err=True)
            return
        self.progress.console.print(line, highlight=False, markup=False, soft_wrap=True)
        self.progress.update(self.task, completed=self.runner.trials_done, total=self.runner.trials_estimated)

    def stop(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None


def main() -> None:  # pragma: no cover
    sys.exit(app())


if __name__ == "__main__":  # pragma: no cover  (python -m walkctl.cli ...)
    app(prog_name="walkctl")
