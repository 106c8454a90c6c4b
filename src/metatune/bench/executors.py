"""Where bench cells run: a local process pool, or a Dask cluster.

An executor maps a picklable function over cell specs and yields results as they finish,
in any order; the bench orders nothing by completion, so the table does not depend on
which executor ran it. Executors are registered plugins (`local`, `dask`): a third party
can add its own (a batch scheduler, a thread pool for debugging) with the same shape.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Executor(ABC):
    """Runs `fn` over items, yielding results as they complete."""

    name: str = ""

    @abstractmethod
    def imap_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        """Results of fn(item) for every item, in completion order."""

    def close(self) -> None:  # noqa: B027 (optional hook)
        """Release workers."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def describe(self) -> str:
        return self.name


def _cpu_count() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


class LocalExecutor(Executor):
    """A pool of worker processes on this machine (`--workers`, default: one per CPU).

    Workers are spawned, not forked: the bench's main process runs a progress display
    thread, and forking a threaded process can deadlock the child. As with any spawned
    pool, a script that runs a bench needs an `if __name__ == "__main__":` guard.
    """

    name = "local"

    def __init__(self, workers: int | None = None):
        if workers is not None and workers < 1:
            raise ValueError(f"--workers must be at least 1 (got {workers})")
        self.workers = workers or _cpu_count()
        self._pool: ProcessPoolExecutor | None = None

    def imap_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                self.workers, mp_context=multiprocessing.get_context("spawn"))
        pending: set[Future[R]] = {self._pool.submit(fn, item) for item in items}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()
        finally:
            for future in pending:
                future.cancel()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def describe(self) -> str:
        return f"local pool of {self.workers} worker{'s' * (self.workers != 1)}"


class DaskExecutor(Executor):
    """Dask distributed: the scheduler at `scheduler` (`--scheduler tcp://HOST:8786`), or a
    LocalCluster of `workers` single-threaded workers when none is given.

    Workers write the cells' run directories themselves, so on a remote cluster the bench
    directory must be on a filesystem the workers share with the bench's machine.
    `processes=False` runs a LocalCluster's workers as threads of this process (tests).
    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 processes: bool = True):
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:
            raise ValueError("--executor dask needs dask distributed: "
                             "pip install 'metatune[dask]'") from exc
        if workers is not None and workers < 1:
            raise ValueError(f"--workers must be at least 1 (got {workers})")
        self._cluster: Any = None
        if logging.getLogger().getEffectiveLevel() >= logging.WARNING:
            # distributed logs every start, connection and worker at INFO on its own; the
            # bench has its progress display (run with -v to see them)
            logging.getLogger("distributed").setLevel(logging.WARNING)
        if scheduler:
            if workers is not None:
                raise ValueError("--workers applies to a local Dask cluster; with --scheduler "
                                 "the cluster has the workers it has")
            self.client: Any = Client(scheduler)
            self._where = f"Dask scheduler {scheduler}"
        else:
            n = workers or _cpu_count()
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1,
                                         processes=processes, dashboard_address=None,
                                         scheduler_kwargs={"dashboard": False})
            self.client = Client(self._cluster)
            self._where = f"Dask LocalCluster of {n} worker{'s' * (n != 1)}"

    def imap_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        from distributed import as_completed

        futures = self.client.map(fn, list(items), pure=False)
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            self.client.cancel(futures)

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()

    def describe(self) -> str:
        return self._where
