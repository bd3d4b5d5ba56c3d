"""The per-tick cost of the metrics (walkctl/metrics.py): a short run with them off, then on,
timing ``World.foot_contacts``, ``MetricsCollector.update`` and the fall rule's contact query
(which shares ``foot_contacts``' ``getContactPoints``) inside the loop, against the whole tick
(controller + simulator + loop). Thread CPU time as well as wall time: on a loaded machine the
wall clock of a 100 us call counts the other processes' time slices too. Prints figures,
asserts nothing.

    python benchmarks/metrics_cost.py [--experiment walk] [--seconds 3] [--engine pybullet]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this tree's walkctl, even where another is installed

import walkctl  # noqa: E402


def timed(function, totals: list[float]):
    """``function``, adding its wall and thread CPU seconds to ``totals[0]``, ``totals[1]``."""
    wall, cpu = time.perf_counter, time.thread_time

    def wrapper(*args, **kwargs):
        w0, c0 = wall(), cpu()
        result = function(*args, **kwargs)
        totals[1] += cpu() - c0
        totals[0] += wall() - w0
        return result

    return wrapper


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="walk")
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--engine", default="pybullet")
    args = parser.parse_args()
    print(f"walkctl from {Path(walkctl.__file__).parent}", flush=True)
    exp = walkctl.load_experiment(args.experiment, overrides=[f"world.engine={args.engine}"])
    fall_query_off = None
    for metrics in (False, True):
        with walkctl.Session(exp, metrics=metrics) as session:
            world = session.world
            contacts, update, fall_query = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
            world.non_foot_ground_contacts = timed(world.non_foot_ground_contacts, fall_query)
            if metrics:
                world.foot_contacts = timed(world.foot_contacts, contacts)
                session.loop.metrics.update = timed(session.loop.metrics.update, update)
            cpu0 = time.thread_time()
            n = session.run(args.seconds)
            tick = (session.loop.wall / n * 1e6, (time.thread_time() - cpu0) / n * 1e6)
            per = lambda totals, n=n: (totals[0] / n * 1e6, totals[1] / n * 1e6)  # noqa: E731
            line = f"{args.engine} {args.experiment} metrics {'on ' if metrics else 'off'}: tick {tick[0]:6.0f} us wall"
            line += f", {tick[1]:6.0f} us CPU"
            if not metrics:
                fall_query_off = per(fall_query)
            else:
                # the fall rule's query is cheaper with metrics on (it reuses foot_contacts' read)
                extra = [per(contacts)[k] + per(update)[k] + per(fall_query)[k] - fall_query_off[k] for k in (0, 1)]
                line += (
                    f"; foot_contacts {per(contacts)[1]:4.0f} + update {per(update)[1]:4.0f} us CPU"
                    f"; metrics add {extra[0]:4.0f} us wall ({100 * extra[0] / tick[0]:.1f} %),"
                    f" {extra[1]:4.0f} us CPU ({100 * extra[1] / tick[1]:.1f} %)"
                )
            print(line, flush=True)


if __name__ == "__main__":
    main()
