"""Independent, seeded jobs spread over this machine's cores or a Ray cluster.

A benchmark or a sweep is a list of episodes, each a function of its own parameters and
seed. A :class:`Runner` maps a top-level function over such a list and gives the results
back in the list's order, so the outcome is the same whatever runs it:

- :class:`Runner` (``Serial``): one after the other, in this process;
- :class:`Processes`: ``workers`` local processes (``--workers N``);
- :class:`RayRunner`: Ray tasks on a cluster (``--ray ADDRESS``), or on a local Ray
  started for the run (``--ray`` alone). Ray is the optional ``cluster`` extra.

A worker keeps what it builds for one job (a simulator, parsed plans) for the next; the
jobs must not depend on that (each resets the simulator and seeds itself).
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Callable, Iterable, Optional

from .resources import install_hint


class RunnerError(Exception):
    """The runner cannot start (Ray not installed, a cluster that does not answer)."""


class Runner:
    """Runs the jobs one after the other, in this process. The other runners give the
    same results, elsewhere."""

    name = "serial"
    workers = 1
    on_done: Optional[Callable[[], None]] = None  # told as each job's result comes back

    def map(self, fn: Callable, items: Iterable) -> list:
        out = []
        for item in items:
            out.append(fn(item))
            self._done()
        return out

    def _done(self) -> None:
        if self.on_done is not None:
            self.on_done()

    def close(self) -> None:
        pass

    def __enter__(self) -> "Runner":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def describe(self) -> str:
        return "this process"


Serial = Runner  # the name the benchmarks and tests use for it


class Processes(Runner):
    """``workers`` processes of this machine. Jobs go out in chunks, results come back in
    order."""

    name = "processes"

    def __init__(self, workers: int):
        if workers < 1:
            raise RunnerError(f"--workers must be at least 1, not {workers}")
        self.workers = workers
        # fork where there is one (quick: the workers share the parent's imports); the
        # parent has built no simulator or database connection before it forks
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        self._pool = ProcessPoolExecutor(max_workers=workers,
                                         mp_context=multiprocessing.get_context(method))

    def map(self, fn: Callable, items: Iterable) -> list:
        items = list(items)
        chunk = max(1, len(items) // (self.workers * 4))
        out = []
        for result in self._pool.map(fn, items, chunksize=chunk):  # in order, as they come
            out.append(result)
            self._done()
        return out

    def close(self) -> None:
        self._pool.shutdown()

    def describe(self) -> str:
        return f"{self.workers} local processes"


class RayRunner(Runner):
    """Ray tasks, one per job. ``address`` names a running cluster (``ray://host:10001``
    or ``host:6379``); None starts a local Ray for this run and stops it after."""

    name = "ray"

    def __init__(self, address: Optional[str] = None, workers: Optional[int] = None):
        try:
            import ray
        except ImportError as err:
            raise RunnerError(f"--ray needs Ray: {install_hint('cluster')} ({err})") from None
        self._ray = ray
        self.address = address
        options = {"ignore_reinit_error": True, "log_to_driver": False,
                   "include_dashboard": False, "configure_logging": False}
        if address is None and workers is not None:
            options["num_cpus"] = workers
        try:
            ray.init(address=address, **options)
        except Exception as err:  # noqa: BLE001 - Ray's errors name what went wrong
            raise RunnerError(f"cannot start Ray at {address or 'this machine'}: "
                              f"{type(err).__name__}: {err}") from None
        self.workers = int(ray.cluster_resources().get("CPU", 1))
        self._remote: dict = {}

    def map(self, fn: Callable, items: Iterable) -> list:
        remote = self._remote.get(fn)
        if remote is None:
            remote = self._remote[fn] = self._ray.remote(fn)
        refs = [remote.remote(item) for item in items]
        pending = list(refs)
        while pending:  # told as each task ends, whatever its place
            ready, pending = self._ray.wait(pending, num_returns=1)
            for _ in ready:
                self._done()
        return self._ray.get(refs)

    def close(self) -> None:
        self._ray.shutdown()

    def describe(self) -> str:
        where = self.address or "a local Ray"
        return f"Ray tasks on {where} ({self.workers} CPUs)"


def runner(workers: int = 1, ray: Optional[str] = None) -> Runner:
    """The runner the options ask for: ``ray`` (an address, or "" for a local Ray), else
    ``workers`` local processes, else serial."""
    if ray is not None:
        return RayRunner(ray or None, workers if workers > 1 else None)
    if workers > 1:
        return Processes(workers)
    return Serial()


def _span(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} m {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} m"


class Progress:
    """How far a long benchmark is, with an estimate of the time left from the jobs done so
    far. On a terminal, one line kept up to date in place; elsewhere (a log, CI), a line
    every ``every_s`` seconds at most, so that a log is not flooded."""

    def __init__(self, total: int, label: str = "episodes", stream=None,
                 every_s: float = 30.0, clock: Callable[[], float] = time.monotonic):
        self.total, self.label, self.every_s, self.clock = int(total), label, every_s, clock
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self.start = clock()
        self.shown = self.start  # when a line was last written
        try:
            self.tty = self.stream.isatty()
        except (AttributeError, ValueError):
            self.tty = False
        self.width = 0

    def add(self, n: int = 1) -> None:
        self.done += n
        now = self.clock()
        if self.tty and (now - self.shown >= 0.25 or self.done >= self.total):
            self.shown = now
            self._live()
        elif not self.tty and now - self.shown >= self.every_s and self.done < self.total:
            self.shown = now
            self.stream.write(f"  {self.status()}\n")
            self.stream.flush()

    def status(self) -> str:
        """``120 of 2,400 episodes (5%), 1 m 10 s so far, about 22 m 40 s left``."""
        elapsed = self.clock() - self.start
        pct = 100 * self.done // self.total if self.total else 100
        text = f"{self.done:,} of {self.total:,} {self.label} ({pct}%), {_span(elapsed)} so far"
        if 0 < self.done < self.total:
            text += f", about {_span(elapsed / self.done * (self.total - self.done))} left"
        return text

    def note(self, text: str) -> None:
        """A line of the benchmark's own (a row done), with where the whole run stands."""
        line = f"{text} ({self.status()})"
        if self.tty:
            self.stream.write("\r" + " " * self.width + "\r" + line + "\n")
            self.width = 0
            self.stream.flush()
            if self.done < self.total:
                self._live()
        else:
            self.stream.write(line + "\n")
            self.stream.flush()
        self.shown = self.clock()

    def _live(self) -> None:
        line = f"  {self.status()}"
        self.stream.write("\r" + line + " " * max(0, self.width - len(line)))
        self.width = len(line)
        self.stream.flush()
