"""One pool of worker processes that a long experiment shares across its stages.

Spawning a worker costs its imports (torch, numba's cached kernels, about 2-4 s): a run
that maps drives, trainings, test-drive sweeps and its campaign over workers spawns them
once, when it starts, so that their imports overlap the main process's own. Results come
back in the order of the jobs, so they do not depend on how many workers ran them.

Figures are drawn in the main process and saved (rendered to PNG and SVG, the costly
part) on the workers, between the stages' jobs (:func:`save_figure`); the run waits for
them before its report (:func:`settle`). A stage's own serial work (reading its telemetry
back, one more run) goes to a worker too (:func:`submit`) while this process draws.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Any


class Pool:
    """``workers`` processes (spawned on first use), or this process for ``workers <= 1``."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._executor: ProcessPoolExecutor | None = None
        self._later: list[Future] = []

    def executor(self) -> Executor | None:
        """The worker processes (spawned on first use), or None for ``workers <= 1``."""
        if self.workers <= 1:
            return None
        if self._executor is None:
            import multiprocessing

            ctx = multiprocessing.get_context("spawn")
            self._executor = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx)
        return self._executor

    def prestart(self) -> None:
        """Spawn the workers now and let them import the simulator while this process
        does its own start (they load the compiled kernels with their first job)."""
        executor = self.executor()
        if executor is not None:
            self._later += [executor.submit(_import_simulator) for _ in range(self.workers)]

    def later(self, fn: Callable[..., Any], *args: Any) -> None:
        """``fn(*args)`` on a worker, queued behind the jobs already given, its result
        dropped (:meth:`settle` waits for it); here and now for ``workers <= 1``."""
        executor = self.executor()
        if executor is None:
            fn(*args)
        else:
            self._later.append(executor.submit(fn, *args))

    def settle(self) -> None:
        """Wait for everything :meth:`later` queued; raise its first error."""
        pending, self._later = self._later, []
        for future in pending:
            future.result()

    def map(self, fn: Callable[[Any], Any], jobs: Iterable[Any]) -> list[Any]:
        """``[fn(job) for job in jobs]``, in the jobs' order, on the workers; each
        result counted by the listener of :func:`counting`, if any."""
        jobs = list(jobs)
        executor = self.executor() if len(jobs) > 1 else None
        if executor is None:
            results: Iterable[Any] = (fn(job) for job in jobs)
        else:
            results = executor.map(fn, jobs)
        out = []
        for result in results:
            out.append(result)
            for listener in _LISTENERS:
                listener(len(out), len(jobs))
        return out

    def close(self, *, wait: bool = True) -> None:
        """Stop the workers (cancelling what has not started); ``wait=False`` returns
        at once and lets them exit in the background."""
        if self._executor is not None:
            self._executor.shutdown(wait=wait, cancel_futures=True)
            self._executor = None
        self._later = []

    def __enter__(self) -> Pool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


#: The pool the run in progress shares across its stages (:func:`shared`), if any.
_SHARED: list[Pool] = []
#: Called as ``listener(done, total)`` after each job of a :meth:`Pool.map` (:func:`counting`).
_LISTENERS: list[Callable[[int, int], None]] = []


@contextmanager
def counting(listener: Callable[[int, int], None]) -> Iterator[None]:
    """``listener(done, total)`` after each job that :func:`map_jobs` runs in the block."""
    _LISTENERS.append(listener)
    try:
        yield
    finally:
        _LISTENERS.remove(listener)


@contextmanager
def shared(workers: int) -> Iterator[Pool]:
    """A pool of ``workers``, spawned at once, that :func:`map_jobs`, :func:`executor`
    and :func:`save_figure` use until the block ends; everything it was given to do
    later is done when the block ends normally."""
    pool = Pool(workers)
    pool.prestart()
    _SHARED.append(pool)
    try:
        yield pool
        pool.settle()
    finally:
        _SHARED.pop().close(wait=False)  # its workers exit while the run writes its report


def executor() -> Executor | None:
    """The shared pool's worker processes, if a pool is shared and has workers."""
    return _SHARED[-1].executor() if _SHARED else None


def submit(fn: Callable[..., Any], *args: Any) -> Future:
    """``fn(*args)`` on the shared pool's workers, queued behind the jobs already given, as
    a future of its result, so that this process can go on meanwhile (computed here and
    now without a pool)."""
    workers = executor()
    if workers is not None:
        return workers.submit(fn, *args)
    done: Future = Future()
    try:
        done.set_result(fn(*args))
    except Exception as error:  # raised by result(), as a worker's would be
        done.set_exception(error)
    return done


def save_figure(fig, path: str | Path, formats: tuple[str, ...] = ("png",)) -> None:
    """:func:`frabs.plots.save` of ``fig`` on the shared pool's workers (here and now
    without one): the figure crosses as a pickle and is closed here."""
    from frabs import plots

    if executor() is None:
        plots.save(fig, path, formats)
        return
    blob = pickle.dumps(fig)
    plots.close(fig)
    _SHARED[-1].later(_save_pickled, blob, Path(path), formats)


def _save_pickled(blob: bytes, path: Path, formats: tuple[str, ...]) -> None:
    from frabs import plots

    plots.use_agg()  # before the figure is unpickled: it is given a canvas of this backend
    plots.save(pickle.loads(blob), path, formats)


def _import_simulator() -> None:
    import frabs.sim.simulator  # noqa: F401


def map_jobs(fn: Callable[[Any], Any], jobs: list, workers: int) -> list:
    """``fn`` over ``jobs`` on the shared pool (or on a pool of ``workers`` for this call)."""
    if _SHARED:
        return _SHARED[-1].map(fn, jobs)
    with Pool(workers) as pool:
        return pool.map(fn, jobs)
