"""Trials that share a prefix: a sweep over a push's force runs the ticks before the push once.

Two trials whose experiments differ only in their pushes' forces (``push_free_tree``: the
force, or the magnitude and direction) run the same ticks up to the first push. A push acts
from its first tick only, and nothing before it (world, controller, gait, noise) reads its
force. So a worker process runs that prefix once and keeps the session there (parked, one per
experiment tree, the ``MAX_PARKED`` most recent); each trial then runs in a child process
forked from it (``os.fork``: a copy of the whole process, the simulator's and the controller's
state included), which goes on as the trial's experiment (``Session.continue_as``: its pushes
replace the parked ones, refused if one has begun) and runs the rest. The child's summary is
bitwise the summary of the trial run from the start (tests/test_prefix.py), and the trial's
record says how many simulated seconds it did not run itself (``prefix_s``; 0 for the trial
that built the prefix). The workers themselves are still spawned, never forked from the
driver; a child only simulates, writes its summary to a pipe and exits.

The fork point is a tick boundary before any push can have begun:
  - a push at ``start`` s: ``MARGIN_TICKS`` ticks before that time;
  - a push ``at_step`` K (single-support phase K, at ``phase``): the first boundary, checked
    every ``CHECK_TICKS`` ticks, at which the last tick was in single-support phase K - 1 or a
    later one (a step lasts hundreds of ticks, so that is phase K - 1, before phase K began);
    for K = 0 the start of the run;
  - the earliest of these over the experiment's pushes; the run's end if it comes first (a
    prefix that falls is kept too: every value then falls at the same tick).

The sweep runner uses it only for the rows that sweep pushes' forces
(``Row.sweeps_push_forces``), so no worker parks a prefix that no other trial can use.
Linux only (``os.fork``, and ``prctl`` to end a child whose worker died); elsewhere, and with
``walkctl sweep --no-share-prefix``, every trial runs from the start.
"""

from __future__ import annotations

import json
import math
import os
import pickle
import signal
import sys
from collections import OrderedDict
from typing import Any

from walkctl.config import Experiment, push_free_tree

#: Parked sessions a worker keeps (each ~40 MB); the least recently used is closed beyond it.
MAX_PARKED = 16
#: Ticks between the checks of the gait phase on the way to an ``at_step`` push's fork point.
CHECK_TICKS = 10
#: Ticks left between the fork point and a push at a fixed ``start``.
MARGIN_TICKS = 2

_PARKED: OrderedDict[str, Any] = OrderedDict()  # push-free tree (JSON) -> Session at its fork point


def available() -> bool:
    """Whether this process can share prefixes (Linux, ``os.fork``)."""
    return sys.platform.startswith("linux") and hasattr(os, "fork")


def shareable(exp: Experiment) -> bool:
    """Whether ``exp``'s trials can share a prefix: it has a push, and this is Linux."""
    return bool(exp.perturbations.pushes) and available()


def run_shared(exp: Experiment) -> dict[str, Any]:
    """The summary of ``exp``'s run (as ``run_experiment(exp)``, no recording), continued from
    this process's parked prefix of ``exp``'s push-free tree (built first if there is none),
    with ``prefix_s``: the simulated seconds taken from a prefix built before."""
    key = json.dumps(push_free_tree(exp), sort_keys=True)
    session = _PARKED.get(key)
    reused = session is not None
    if session is None:
        session = _build(exp)
        _PARKED[key] = session
        while len(_PARKED) > MAX_PARKED:
            _PARKED.popitem(last=False)[1].close()
    _PARKED.move_to_end(key)
    summary = _run_forked(session, exp)
    summary["prefix_s"] = round(session.time, 4) if reused else 0.0
    return summary


def _build(exp: Experiment):
    """A session of ``exp`` run to its fork point (module docstring)."""
    from walkctl.session import Session

    session = Session(exp, recording=None)
    try:
        loop, dt = session.loop, session.world.dt
        pushes = exp.perturbations.pushes
        first_start = min((p.start for p in pushes if p.start is not None), default=None)
        first_step = min((p.at_step for p in pushes if p.at_step is not None), default=None)
        while not loop.fell and loop.ticks < loop.n_ticks:
            n = loop.n_ticks - loop.ticks
            if first_start is not None:
                n = min(n, math.floor((first_start - loop.time) / dt) - MARGIN_TICKS)
            if first_step is not None:
                phase = loop.step_phase
                if first_step == 0 or (phase is not None and phase.index >= first_step - 1):
                    break
                n = min(n, CHECK_TICKS)
            if n <= 0:
                break
            loop.step(n)
        if loop.pushes_begun:  # (the rules above stop before any push; never continue past one)
            raise AssertionError(f"shared prefix of {exp.name!r}: a push began before the fork point")
    except BaseException:
        session.close()
        raise
    return session


def _run_forked(session, exp: Experiment) -> dict[str, Any]:
    """Fork; the child goes on as ``exp`` to its end and hands its summary back through a pipe
    (or the exception it raised, raised here again). ``session`` itself is not stepped."""
    from walkctl.sweep.executors import _die_with_parent

    parent = os.getpid()
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns
        try:
            os.close(read_fd)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)  # (a Ray worker's own handler would run here)
            _die_with_parent()  # (SIGTERM when the worker dies: the child is not left running)
            if os.getppid() != parent:
                os._exit(1)
            try:
                session.continue_as(exp)
                session.step(session.loop.n_ticks - session.loop.ticks)
                payload = pickle.dumps((True, session.summary()))
            except BaseException as err:  # noqa: BLE001 (handed to the parent, whatever it is)
                try:
                    payload = pickle.dumps((False, err))
                except Exception:  # (an exception that does not pickle: its text)
                    payload = pickle.dumps((False, RuntimeError(f"{type(err).__name__}: {err}")))
            view = memoryview(payload)
            while view:
                view = view[os.write(write_fd, view) :]
        finally:
            os._exit(0)  # no clean-up of the parent's objects (its sessions, its pool's pipes)
    os.close(write_fd)
    with os.fdopen(read_fd, "rb") as pipe:
        data = pipe.read()
    _, status = os.waitpid(pid, 0)
    if not data:
        raise RuntimeError(f"the trial's forked process ended without a result (wait status {status})")
    ok, value = pickle.loads(data)
    if not ok:
        raise value
    return value
