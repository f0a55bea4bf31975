"""How stops run: the execution options every campaign and tuner takes, and the backend
they pick.

:class:`Execution` holds them once (``--scheduler``, ``--workers``, ``--threads``,
``--max-stops``, the progress bar); :func:`execute` runs tasks on the backend it names
(:mod:`frabs.campaign.backends`): a Dask cluster, local worker processes, or this process.
"""

from __future__ import annotations

import os
from concurrent.futures import Executor
from dataclasses import dataclass

from frabs.campaign import budget
from frabs.errors import FrabsError

# frabs.campaign.backends (the worker side: the compiled loop, numba, pandas) is imported
# where a run starts, so that checking the options loads none of it.

#: Most local worker processes or threads per worker: far beyond any machine's cores, and
#: each process holds its own copy of the compiled kernels.
MAX_LOCAL = 256


def default_workers() -> int:
    """Local worker processes: one per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class Execution:
    """Where and how stops run.

    Attributes
    ----------
    scheduler
        ``tcp://HOST:PORT`` of a Dask scheduler; ``None`` runs locally.
    workers
        Local worker processes (default: one per core; 1 runs in this process).
    threads
        Threads per worker over a stop's modes (or candidates).
    max_stops
        Run budget in stops (:mod:`frabs.campaign.budget`; ``None``: the default).
    progress
        Show a progress bar on stderr (when it is a terminal).
    executor
        Local worker processes the caller keeps (a ``concurrent.futures`` executor whose
        processes import frabs, e.g. a pipeline's pool shared by its stages): the stops
        run there instead of on processes spawned for the run; ``workers`` still bounds
        the tasks in flight.
    """

    scheduler: str | None = None
    workers: int | None = None
    threads: int = 1
    max_stops: int | None = None
    progress: bool = True
    executor: Executor | None = None

    def check(self) -> None:
        """One-line errors for impossible execution options."""
        if self.scheduler is not None and self.workers is not None:
            raise FrabsError("--workers is for local runs; a Dask cluster has its own workers")
        if self.scheduler is not None:
            from frabs.campaign import backends

            backends.check_address(self.scheduler)
        for name, value in (("--workers", self.workers), ("--threads", self.threads)):
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_LOCAL
            ):
                raise FrabsError(f"{name} must be in 1..{MAX_LOCAL}, got {str(value)[:20]}")

    def check_stops(self, stops: int, what: str) -> None:
        """Refuse a run of ``stops`` stops over the budget (:func:`budget.check_stops`)."""
        budget.check_stops(stops, what, workers=self.workers, budget=self.max_stops)

    def connect(self):
        """A client of the Dask scheduler (:func:`backends.connect`), or None to run locally."""
        from frabs.campaign import backends

        return backends.connect(self.scheduler) if self.scheduler is not None else None


def execute(tasks: list[dict], controllers: dict, execution: Execution, client=None):
    """Run ``tasks`` on the backend ``execution`` names; yields each task's rows.

    ``client`` (a Dask client, :meth:`Execution.connect`) wins; else ``workers`` local
    processes (default: one per core), and one worker runs in this process.
    """
    if client is not None and execution.workers is not None:
        raise FrabsError("--workers is for local runs; a Dask cluster has its own workers")
    Execution(workers=execution.workers, threads=execution.threads).check()
    from frabs.campaign import backends

    threads = execution.threads
    if client is not None:
        return backends.run_dask(tasks, controllers, client=client, threads=threads)
    workers = default_workers() if execution.workers is None else execution.workers
    workers = min(workers, max(1, len(tasks)))
    if workers == 1:
        return backends.run_serial(tasks, controllers, threads=threads)
    return backends.run_local(
        tasks, controllers, workers=workers, threads=threads, executor=execution.executor
    )
