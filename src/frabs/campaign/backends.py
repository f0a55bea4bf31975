"""Where campaign tasks run: in this process, in local worker processes, or on Dask.

Every backend takes the same tasks and the same controllers and yields each
task's rows as it finishes (in completion order; the caller sorts). Results
never depend on the backend: a task's rows depend only on its data.

- :func:`run_serial`: one after another in this process.
- :func:`run_local`: ``workers`` processes on this machine (no server), each
  loading the compiled loop once, or the processes of a caller's executor; a
  task's modes can run on ``threads`` threads inside a worker.
- :func:`run_dask`: an existing ``dask.distributed`` cluster at a scheduler
  address (``tcp://HOST:PORT``); the controllers are scattered to every
  worker once. The workers need frabs installed, not the models or files.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from typing import Any

from frabs.campaign import runner
from frabs.errors import DependencyNotInstalled, FrabsError

Rows = list[dict[str, Any]]

_WORKER: dict[str, Any] = {}


def run_serial(tasks: list[dict], controllers: dict, *, threads: int = 1) -> Iterator[Rows]:
    """Run the tasks one after another in this process."""
    runner.warm_up(controllers)
    for task in tasks:
        yield runner.run_task(task, controllers, threads)


def _init_worker(controllers: dict, threads: int, parent: int) -> None:
    _WORKER["controllers"] = controllers
    _WORKER["threads"] = threads
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    runner.warm_up(controllers)


def _watch_parent(parent: int) -> None:
    """End this worker when the campaign process is gone (killed: nobody shuts us down)."""
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(1)


def _local_task(task: dict) -> Rows:
    return runner.run_task(task, _WORKER["controllers"], _WORKER["threads"])


def run_local(
    tasks: list[dict],
    controllers: dict,
    *,
    workers: int,
    threads: int = 1,
    executor: Executor | None = None,
) -> Iterator[Rows]:
    """Run the tasks on ``workers`` local processes (spawned: no state is inherited), or
    on ``executor``: worker processes the caller keeps (a pipeline's shared pool), to
    which the controllers go with each task (a few hundred kB: far less than a spawn)."""
    if workers < 1:
        raise FrabsError(f"--workers must be at least 1, got {workers}")
    runner.warm_up(controllers)  # compile here once (on a cold cache); the workers load it
    if executor is not None:
        yield from _bounded(
            lambda task: executor.submit(_task_with_controllers, task, controllers, threads),
            tasks,
            workers,
        )
        return
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=_init_worker,
        initargs=(controllers, threads, os.getpid()),
    )
    try:
        yield from _bounded(lambda task: pool.submit(_local_task, task), tasks, workers)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _bounded(submit: Callable[[dict], Future], tasks: list[dict], workers: int) -> Iterator[Rows]:
    """Each task's rows as it finishes, with a bounded number of tasks in flight (memory
    stays flat on long campaigns)."""
    pending = iter(tasks)
    running = set()
    try:
        for task in pending:
            running.add(submit(task))
            if len(running) >= 4 * workers:
                break
        while running:
            finished, running = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                yield future.result()
                task = next(pending, None)
                if task is not None:
                    running.add(submit(task))
    finally:
        for future in running:
            future.cancel()


def _task_with_controllers(task: dict, controllers: dict, threads: int) -> Rows:
    """A task whose controllers come with it (a caller's executor, a Dask cluster)."""
    runner.warm_up()
    return runner.run_task(task, controllers, threads)


def check_address(address: str) -> None:
    """A one-line error unless ``address`` looks like ``tcp://HOST:PORT``."""
    scheme, _, rest = address.partition("://")
    host, _, port = rest.rpartition(":")
    if scheme not in ("tcp", "tls", "ucx") or not host or not port.isdigit():
        raise FrabsError(f"--scheduler {address!r}: expected tcp://HOST:PORT")


#: How long a campaign waits for the first worker of a Dask scheduler [s].
WORKER_WAIT_S = 30.0


def connect(address: str, worker_wait_s: float | None = None):
    """A ``dask.distributed`` client of the scheduler at ``address`` (one-line errors).

    The scheduler must have a worker within ``worker_wait_s`` seconds
    (default :data:`WORKER_WAIT_S`).
    """
    if worker_wait_s is None:
        worker_wait_s = WORKER_WAIT_S
    check_address(address)
    try:
        from dask.distributed import Client
    except ImportError:
        raise DependencyNotInstalled("dask.distributed", "--scheduler") from None
    try:
        client = Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FrabsError(f"--scheduler {address}: cannot connect ({first})") from None
    try:  # a scheduler without workers would queue the tasks forever
        client.wait_for_workers(1, timeout=worker_wait_s)
    except (OSError, TimeoutError):
        client.close()
        raise FrabsError(
            f"--scheduler {address}: no worker joined within {worker_wait_s:g} s "
            "(start dask workers against it)"
        ) from None
    return client


def run_dask(tasks: list[dict], controllers: dict, *, client, threads: int = 1) -> Iterator[Rows]:
    """Run the tasks on the Dask cluster of ``client`` (:func:`connect`); closes it at the end."""
    from dask.distributed import as_completed

    try:
        [shared] = client.scatter([controllers], broadcast=True, hash=False)
        futures = client.map(
            _task_with_controllers,
            tasks,
            controllers=shared,
            threads=threads,
            pure=False,
            retries=1,
        )
        for future in as_completed(futures, loop=client.loop):
            yield future.result()
            future.release()
    finally:
        client.close()
