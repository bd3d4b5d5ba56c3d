"""Where a sweep's trials run: local worker processes, or Ray tasks on a cluster. Both have the
same small interface, so the scheduler (runner.py) does not know which one it drives:

- ``open()``: start the workers (or connect to the cluster); ``slots`` is then how many trials
  the scheduler keeps in flight at once.
- ``submit(key, fn, tree, source)``: run ``fn(tree, source)`` (a trial: returns its summary)
  somewhere; ``key`` is the caller's handle for it.
- ``collect(timeout)``: the trials finished so far as ``(key, Finished)`` pairs, waiting up to
  ``timeout`` seconds for the first one. Each finished trial is returned exactly once.
- ``close()``: every trial is done, release the workers. ``abort()``: stop now (Ctrl-C, an
  error): trials still running are stopped and lost, never half-reported.

The trial itself is the same function in every case (``runner.run_trial`` builds the experiment
from its tree and runs it through ``walkctl.session.run_experiment``), so an outcome does not
depend on the executor: the tests compare the trials of one sweep run both ways.

Ray is an optional extra (``pip install 'walkctl[ray]'``); :func:`make_executor` reports a
missing one as :class:`ExecutorUnavailable` (the CLI exits 2) before any trial starts.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Hashable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from walkctl import WalkctlError, __version__

TrialFn = Callable[[dict, str], dict]

EXECUTORS = ("local", "ray")
RAY_INSTALL = "pip install 'walkctl[ray]'  (from a source tree: pip install -e '.[ray]'; or pip install 'ray>=2.40')"


class ExecutorUnavailable(WalkctlError):
    """The executor cannot be used here (Ray not installed, no cluster at the address)."""


class WorkerMismatch(WalkctlError):
    """A Ray worker runs different walkctl code than the driver: its outcomes would not be
    comparable, so the trial is refused rather than recorded."""


@dataclass(frozen=True)
class Finished:
    """A trial that ended: its summary, or the exception it raised (``error``)."""

    summary: dict | None = None
    error: BaseException | None = None


class Executor(Protocol):
    slots: int

    def open(self) -> None: ...
    def submit(self, key: Hashable, fn: TrialFn, tree: dict, source: str) -> None: ...
    def collect(self, timeout: float) -> list[tuple[Hashable, Finished]]: ...
    @property
    def running(self) -> int: ...
    def close(self) -> None: ...
    def abort(self) -> None: ...
    def describe(self) -> str: ...


# --- local worker processes ---------------------------------------------------------------


_PR_SET_PDEATHSIG = 1  # prctl(2) option: a signal the kernel sends when the parent dies


def _die_with_parent() -> None:
    """Linux: SIGTERM this process when its parent dies (also by SIGKILL, which the parent
    cannot catch to stop its workers); elsewhere nothing."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    except (OSError, AttributeError):  # no libc prctl: the parent's own clean-up still applies
        pass


def _worker_init() -> None:
    # A terminal's Ctrl-C goes to its foreground process group. Workers leave it (OSQP would
    # otherwise catch the SIGINT and abort a QP mid-trial): the parent alone decides what
    # stops, and stops the workers itself. Having left the group, a worker would outlive a
    # parent killed outright; the parent-death signal ends it then.
    os.setpgrp()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent()


class LocalExecutor:
    """``jobs`` spawned worker processes (fresh interpreters, not forks of the driver), each
    building its own world and model per trial, or going on from a prefix it parked, in a
    child it forks for the trial (prefix.py)."""

    def __init__(self, jobs: int = 1) -> None:
        self.slots = max(1, jobs)
        self._pool: ProcessPoolExecutor | None = None
        self._futures: dict[Future, Hashable] = {}

    def describe(self) -> str:
        return f"{self.slots} local worker process(es)"

    def open(self) -> None:
        context = multiprocessing.get_context("spawn")
        self._pool = ProcessPoolExecutor(self.slots, mp_context=context, initializer=_worker_init)

    def submit(self, key: Hashable, fn: TrialFn, tree: dict, source: str) -> None:
        assert self._pool is not None, "open() first"
        self._futures[self._pool.submit(fn, tree, source)] = key

    @property
    def running(self) -> int:
        return len(self._futures)

    def collect(self, timeout: float) -> list[tuple[Hashable, Finished]]:
        if not self._futures:
            return []
        done, _ = wait(list(self._futures), timeout=timeout, return_when=FIRST_COMPLETED)
        out = []
        for future in done:
            error = future.exception()
            finished = Finished(error=error) if error is not None else Finished(summary=future.result())
            out.append((self._futures[future], finished))
        for future in done:  # (only now: a Ctrl-C above leaves them to be collected again)
            del self._futures[future]
        return out

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def abort(self) -> None:
        """Stop the workers now (trials in progress are lost, never half-written)."""
        pool, self._pool = self._pool, None
        self._futures.clear()
        if pool is None:
            return
        processes = list((getattr(pool, "_processes", None) or {}).values())
        for process in processes:
            if process.is_alive():
                process.terminate()
        for process in processes:
            process.join(timeout=5)
        for process in processes:  # one that did not end on SIGTERM in time (a loaded machine)
            if process.is_alive():
                process.kill()
                process.join(timeout=5)
        # The pool's own manager thread reaps its workers too: when it wins the race for a
        # worker's exit status, this thread's join returns while is_alive() still says True
        # until that thread has recorded it (a few ms). Wait for the record, not only the exit.
        deadline = time.monotonic() + 5.0
        while any(p.is_alive() for p in processes) and time.monotonic() < deadline:
            time.sleep(0.005)
        pool.shutdown(wait=False, cancel_futures=True)


# --- Ray ----------------------------------------------------------------------------------


def code_fingerprint() -> str:
    """A hash of what decides a trial's outcome besides its experiment tree: walkctl's Python
    files and the robot models (``urdf/``). Two processes with the same fingerprint run the same
    trial code; the version number alone would not catch a worker with an older checkout of the
    same version. The same files hash the same in a checkout, an editable install and a wheel
    (the experiments are not hashed: a trial carries its whole tree)."""
    from walkctl.resources import urdf_dir

    package = Path(__file__).resolve().parents[1]
    files = [("walkctl", p) for p in package.rglob("*.py") if "__pycache__" not in p.parts]
    files = [(kind, p) for kind, p in files if p.relative_to(package).parts[0] not in ("urdf", "experiments")]
    models = urdf_dir()
    files += [("urdf", p) for p in models.rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    digest = hashlib.sha1()
    for kind, path in sorted(files, key=lambda f: (f[0], f[1].as_posix())):
        root = package if kind == "walkctl" else models
        digest.update(f"{kind}/{path.relative_to(root).as_posix()}".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


_FINGERPRINT: str | None = None


def _ray_trial(fn: TrialFn, tree: dict, source: str, version: str, fingerprint: str) -> dict:
    """The body of a Ray task: refuse to run other walkctl code than the driver's, then run the
    trial exactly as a local worker does (SIGINT ignored, as in ``_worker_init``: Ray workers
    already sit in their own process group, this keeps a stray SIGINT from aborting a QP)."""
    global _FINGERPRINT
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread of the worker: nothing to protect there
        pass
    if _FINGERPRINT is None:
        _FINGERPRINT = code_fingerprint()
    if version != __version__ or fingerprint != _FINGERPRINT:
        import socket

        raise WorkerMismatch(
            f"the Ray worker on {socket.gethostname()} runs walkctl {__version__} ({_FINGERPRINT}) from "
            f"{Path(__file__).resolve().parents[1]}, the driver walkctl {version} ({fingerprint}): install the "
            "same walkctl on every node"
        )
    return fn(tree, source)


def _cause(err: BaseException) -> BaseException:
    """A Ray task's own exception instead of Ray's wrapper (which carries a remote traceback)."""
    cause = getattr(err, "cause", None)
    return cause if isinstance(cause, BaseException) else err


class RayExecutor:
    """Each trial is one Ray task (1 CPU). With ``address`` (``auto``, ``ray://host:10001``,
    ``host:6379``) the tasks go to that cluster and walkctl only connects to it; without one,
    walkctl starts a local Ray with ``jobs`` CPUs and shuts it down at the end (also after
    Ctrl-C or an error).

    The scheduler keeps ``slots`` tasks in flight, not the whole sweep: a bisection decides its
    next value from the results, so queueing ahead would only run values the search no longer
    needs. ``slots`` is ``jobs`` for a local Ray; on a cluster it is ``jobs`` when given, else
    the cluster's CPU count when walkctl connects.

    Workers import walkctl themselves. On the local Ray that walkctl starts, they are given the
    driver's ``PYTHONPATH`` with the folder walkctl was imported from in front, so they run the
    same tree (a source checkout as well as an install). On a cluster, every node needs the same
    walkctl installed (``pip install 'walkctl[ray]'`` at the same version, which brings PyBullet,
    Pinocchio and OSQP): each task compares its walkctl with the driver's (version and a hash of
    the package's files) and fails with :class:`WorkerMismatch` when they differ."""

    def __init__(self, jobs: int | None = None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ExecutorUnavailable(f"--executor ray needs Ray, which is not installed: {RAY_INSTALL}") from None
        self._ray = ray
        self.address = address
        self.jobs = jobs
        self.slots = max(1, jobs or 1)
        self._started = False  # walkctl started the Ray it uses (and shuts it down)
        self._connected = False  # walkctl connected to a cluster (and disconnects)
        self._refs: dict[Any, Hashable] = {}
        self._remote = None
        self._fingerprint = code_fingerprint()

    def describe(self) -> str:
        if self.address is None:
            return f"Ray tasks on a local Ray with {self.slots} CPU(s)"
        at_once = (
            "one per CPU of the cluster" if self.jobs is None and not self._connected else f"{self.slots} at a time"
        )
        return f"Ray tasks on the cluster at {self.address}, {at_once}"

    def open(self) -> None:
        import logging

        ray = self._ray
        if ray.is_initialized():  # (a caller's own Ray session, e.g. a notebook: use it as is)
            pass
        elif self.address is None:
            package_parent = str(Path(__file__).resolve().parents[2])
            pythonpath = os.pathsep.join(p for p in (package_parent, os.environ.get("PYTHONPATH")) if p)
            # Ray's GCS and raylet are started as children of this process, in its process group:
            # a terminal's Ctrl-C would reach them too and kill the cluster under the driver while
            # it cancels. Started with SIGINT ignored (inherited across exec), they wait for the
            # driver's ray.shutdown(); workers started by them ignore it as well.
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                ray.init(
                    address="local",  # a new instance, even with RAY_ADDRESS set or a cluster running here
                    num_cpus=self.slots,
                    num_gpus=0,
                    include_dashboard=False,
                    log_to_driver=False,
                    logging_level=logging.WARNING,
                    object_store_memory=128 * 2**20,  # trials pass small dicts
                    runtime_env={"env_vars": {"PYTHONPATH": pythonpath}},
                )
            except Exception as err:
                raise ExecutorUnavailable(f"could not start a local Ray: {type(err).__name__}: {err}") from None
            finally:
                signal.signal(signal.SIGINT, previous)
            self._started = True
        else:
            try:
                ray.init(address=self.address, log_to_driver=False, logging_level=logging.WARNING)
            except Exception as err:
                raise ExecutorUnavailable(
                    f"could not connect to the Ray cluster at {self.address}: {type(err).__name__}: {err}"
                ) from None
            self._connected = True
            if self.jobs is None:
                self.slots = max(1, int(ray.cluster_resources().get("CPU", 1)))
        # max_retries: a task lost with its node (preempted, crashed) runs again; an exception
        # raised by the trial itself is not retried (retry_exceptions stays False).
        self._remote = ray.remote(num_cpus=1, max_retries=2)(_ray_trial)

    def submit(self, key: Hashable, fn: TrialFn, tree: dict, source: str) -> None:
        assert self._remote is not None, "open() first"
        ref = self._remote.remote(fn, tree, source, __version__, self._fingerprint)
        self._refs[ref] = key

    @property
    def running(self) -> int:
        return len(self._refs)

    def collect(self, timeout: float) -> list[tuple[Hashable, Finished]]:
        if not self._refs:
            return []
        ray = self._ray
        refs = list(self._refs)
        ready, rest = ray.wait(refs, num_returns=1, timeout=timeout)
        if ready and rest:
            more, _ = ray.wait(rest, num_returns=len(rest), timeout=0)
            ready += more
        out = []
        for ref in ready:
            try:
                out.append((self._refs[ref], Finished(summary=ray.get(ref))))
            except Exception as err:
                out.append((self._refs[ref], Finished(error=_cause(err))))
        for ref in ready:  # (only now: a Ctrl-C above leaves them to be collected again)
            del self._refs[ref]
        return out

    def close(self) -> None:
        self._shutdown()

    def abort(self) -> None:
        """Cancel every task in flight (``force``: its worker process is killed, so nothing goes
        on running on the cluster), then disconnect, or shut down the local Ray walkctl started."""
        refs, self._refs = list(self._refs), {}
        for ref in refs:
            try:
                self._ray.cancel(ref, force=True)
            except Exception:  # already finished, or the cluster is gone
                pass
        self._shutdown()

    def _shutdown(self) -> None:
        self._remote = None
        if self._started or self._connected:
            self._started = self._connected = False
            self._ray.shutdown()


def make_executor(kind: str, jobs: int | None = None, address: str | None = None) -> Executor:
    """The executor named on the command line. Checked at once (Ray importable, ``--address``
    only with Ray) so that a bad choice fails before any trial; nothing starts until ``open``."""
    if kind not in EXECUTORS:
        raise ExecutorUnavailable(f"--executor: expected one of {', '.join(EXECUTORS)}, given {kind!r}")
    if kind == "local":
        if address is not None:
            raise ExecutorUnavailable("--address is the Ray cluster's address: it needs --executor ray")
        return LocalExecutor(jobs or 1)
    return RayExecutor(jobs, address)
