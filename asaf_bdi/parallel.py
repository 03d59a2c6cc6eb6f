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

    def map(self, fn: Callable, items: Iterable) -> list:
        return [fn(item) for item in items]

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
        return list(self._pool.map(fn, items, chunksize=chunk))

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
        return self._ray.get([remote.remote(item) for item in items])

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
