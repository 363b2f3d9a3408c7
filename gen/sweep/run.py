"""Where a sweep's chunks run: in this process, on a LocalCluster the sweep starts and
closes, or on an existing dask.distributed scheduler.

    options = SweepOptions(workers=2)                 # or serial=True, or scheduler="tcp://host:8786"
    with open_sweep(options, n_tasks=len(tasks), say=print) as sweep:
        results = sweep.map(check_chunk, tasks, on_result=lambda i, r: ...)   # in task order

``fn`` must be a module-level function (the workers import it by name) and each task a
small picklable object (seeds, box corners, a :class:`gen.sweep.KernelRef` — no large
arrays). Results come back in task order whatever order the chunks finish in; a chunk lost
with a worker is recomputed by the scheduler (dask.distributed keeps each task's recipe
until its result has reached the client), so the results do not depend on the scheduling.

Which mode (:func:`resolve_mode`): ``serial`` → this process, no dask at all; else
``scheduler`` (or, unless ``workers`` is given, the ``NHGEN_SCHEDULER`` environment
variable) → that cluster; else a LocalCluster of ``workers`` processes (default: the cores
this process may use) with one thread each, no dashboard and quiet logs — except that a
sweep of a single task runs serially when nothing was asked for (starting processes for one
chunk only costs time).
"""

from __future__ import annotations

import contextlib
import logging
import os
import uuid
from dataclasses import dataclass
from typing import Callable

__all__ = ["SweepOptions", "Sweep", "SweepError", "open_sweep", "local_cluster", "resolve_mode", "machine_workers", "ENV_SCHEDULER"]

ENV_SCHEDULER = "NHGEN_SCHEDULER"
DEFAULT_CHUNK = 10_000
CONNECT_TIMEOUT = "10s"


class SweepError(RuntimeError):
    """The sweep could not run: no connection to the scheduler, or a task failed (the message
    says which and why)."""


@dataclass(frozen=True)
class SweepOptions:
    """``serial`` [False] run in this process; ``workers`` [None: the machine's cores] size of
    the LocalCluster; ``scheduler`` [None: $NHGEN_SCHEDULER, else a LocalCluster] address of
    an existing scheduler; ``chunk_size`` [10 000] samples per task (a multiple of
    :data:`gen.sweep.BLOCK`)."""

    serial: bool = False
    workers: int | None = None
    scheduler: str | None = None
    chunk_size: int = DEFAULT_CHUNK

    def __post_init__(self):
        if self.serial and (self.workers is not None or self.scheduler):
            raise ValueError("serial excludes workers and scheduler")
        if self.workers is not None and self.scheduler:
            raise ValueError("workers sizes a local cluster; a scheduler's cluster has its own workers")
        if self.workers is not None and (int(self.workers) != self.workers or self.workers < 1):
            raise ValueError(f"workers must be a whole number >= 1; got {self.workers}")


def machine_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def resolve_mode(options: SweepOptions, n_tasks: int, environ=None):
    """``("serial", None)``, ``("scheduler", address)`` or ``("local", n_workers)``."""
    environ = os.environ if environ is None else environ
    if options.serial:
        return "serial", None
    address = options.scheduler or (None if options.workers is not None else environ.get(ENV_SCHEDULER) or None)
    if address:
        return "scheduler", address
    if options.workers is None and n_tasks <= 1:
        return "serial", None
    return "local", max(1, min(options.workers or machine_workers(), max(n_tasks, 1)))


class Sweep:
    """An open sweep (from :func:`open_sweep`): ``map`` runs tasks; ``mode``, ``where`` say how."""

    def __init__(self, mode, client=None, where="this process"):
        self.mode, self.client, self.where = mode, client, where

    @property
    def in_process(self) -> bool:
        """True when tasks run here (serial): they may hold loaded modules instead of references."""
        return self.client is None

    def map(self, fn: Callable, tasks, on_result: Callable | None = None) -> list:
        """``[fn(t) for t in tasks]``, computed where the sweep runs; ``on_result(i, result)``
        on this process as each result arrives."""
        tasks = list(tasks)
        results = [None] * len(tasks)
        if self.client is None:
            for i, task in enumerate(tasks):
                results[i] = fn(task)
                if on_result:
                    on_result(i, results[i])
            return results
        from distributed import as_completed

        token = uuid.uuid4().hex[:12]
        name = getattr(fn, "__name__", "task").replace("_", "-")
        keys = [f"{name}-{token}-{i}" for i in range(len(tasks))]
        futures = self.client.map(fn, tasks, key=keys, pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future, result in as_completed(futures, with_results=True):
                i = index[future.key]
                results[i] = result
                future.release()  # the result is here: the cluster may forget it
                if on_result:
                    on_result(i, result)
        except BaseException as err:  # an error in a task or Ctrl-C: stop the rest
            with contextlib.suppress(Exception):
                self.client.cancel(futures)
            if isinstance(err, Exception):
                raise SweepError(f"a chunk failed on {self.where}: {type(err).__name__}: {err}") from err
            raise
        return results


@contextlib.contextmanager
def _worker_environ():
    """The environment of the LocalCluster's worker processes: dask's defaults (one BLAS/OpenMP
    thread) without its ``MALLOC_TRIM_THRESHOLD_``, which pins glibc's mmap threshold
    (mallopt(3): setting it disables the dynamic mmap threshold), so large numpy temporaries are
    presumably mapped afresh at every kernel call (measured: 1.3–1.7× the CPU time of the same
    chunk in a plain process). Nannies copy this environment into this process's
    ``os.environ`` before spawning, so it must be right for the first cluster already."""
    import dask

    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
        yield


@contextlib.contextmanager
def local_cluster(n_workers: int):
    """A LocalCluster of ``n_workers`` processes, one thread each, no dashboard, quiet logs,
    the workers' environment of :func:`_worker_environ`; closed on exit."""
    _quiet_logs()
    from distributed import LocalCluster

    # no dashboard; the scheduler's small HTTP server (health, metrics) still starts, so put
    # it on a free local port rather than 8787, which another cluster may hold
    with _worker_environ(), LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                         dashboard_address=None, silence_logs=logging.ERROR,
                                         scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as cluster:
        yield cluster


def _quiet_logs():
    for name in ("distributed", "tornado", "bokeh"):
        logging.getLogger(name).setLevel(logging.ERROR)


@contextlib.contextmanager
def open_sweep(options: SweepOptions | None, n_tasks: int, say: Callable | None = None):
    """A :class:`Sweep` for ``n_tasks`` tasks: starts (and at the end closes) a LocalCluster,
    connects to a scheduler, or runs serially (:func:`resolve_mode`). ``say(message)`` hears
    where the sweep runs."""
    options = options or SweepOptions()
    say = say or (lambda message: None)
    mode, arg = resolve_mode(options, n_tasks)
    if mode == "serial":
        yield Sweep("serial")
        return
    _quiet_logs()
    from distributed import Client

    if mode == "scheduler":
        try:
            client = Client(arg, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as err:
            raise SweepError(f"cannot reach the scheduler at {arg} within {CONNECT_TIMEOUT}: {err}") from None
        with client:
            n = len(client.scheduler_info(n_workers=-1).get("workers", {}))
            say(f"sweep: {n_tasks} chunks on the scheduler at {arg} ({n} workers)")
            yield Sweep("scheduler", client, f"the scheduler at {arg}")
        return
    with local_cluster(arg) as cluster, Client(cluster) as client:
        say(f"sweep: {n_tasks} chunks on a local cluster of {arg} worker processes (1 thread each)")
        yield Sweep("local", client, f"a local cluster of {arg} workers")
