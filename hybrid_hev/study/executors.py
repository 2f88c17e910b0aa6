"""Where a study's runs execute: in this process, on a local process pool, or on a Dask cluster.

Every executor yields ``(index, result)`` pairs as runs finish, in any order. The runs are
deterministic, so the results do not depend on the executor. Executors are context managers: a
process pool or a Dask client lives until the ``with`` block ends and can serve several sweeps.
"""

from __future__ import annotations

import abc
import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from ..plots import MissingExtraError

__all__ = ["Executor", "ExecutorError", "SerialExecutor", "ProcessExecutor", "DaskExecutor"]


class ExecutorError(ValueError):
    """An executor cannot be set up as asked, or lost its workers."""


class Executor(abc.ABC):
    """The interface: ``map_unordered(fn, tasks)`` yields ``(index, fn(tasks[index]))`` as each ends."""

    name = ""
    workers = 1

    @abc.abstractmethod
    def map_unordered(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
        """Run ``fn`` on every task; yield each index with its result as it finishes."""

    def close(self, wait: bool = True) -> None:
        """Release the workers; ``wait=False`` (on an interruption) does not wait for running runs."""

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(wait=exc_type is None)


class SerialExecutor(Executor):
    """Runs one after another in this process."""

    name = "serial"

    def map_unordered(self, fn, tasks):
        for i, task in enumerate(tasks):
            yield i, fn(task)


class ProcessExecutor(Executor):
    """A pool of ``workers`` local processes (default: one per core), started by spawning.

    Each new worker loads the compiled code from the on-disk cache on its first run (it compiles it,
    a few seconds, only when the cache is empty).
    """

    name = "processes"

    def __init__(self, workers: int | None = None):
        self.workers = (os.cpu_count() or 1) if workers is None else workers
        if self.workers < 1:
            raise ExecutorError(f"the number of worker processes must be at least 1, got {self.workers}")
        self._pool: ProcessPoolExecutor | None = None

    def map_unordered(self, fn, tasks):
        if self._pool is None:
            # spawned, not forked: a fork would copy this process's threads' locks (the progress bar's)
            self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_worker_init)
        pending = {self._pool.submit(fn, task): i for i, task in enumerate(tasks)}
        interrupted = _DeferredInterrupt()
        try:
            while pending:
                done, _ = wait(pending, timeout=_INTERRUPT_POLL_S, return_when=FIRST_COMPLETED)
                if interrupted.is_set():
                    raise KeyboardInterrupt
                for future in done:
                    i = pending.pop(future)
                    yield i, future.result()
        except BrokenProcessPool:
            self.close()
            raise ExecutorError("a worker process died; the finished runs are stored, rerun to compute "
                                "the rest") from None
        finally:
            interrupted.restore()
            for future in pending:
                future.cancel()

    def close(self, wait: bool = True) -> None:
        if self._pool is None:
            return
        if not wait:  # interrupted: stop the running runs too, or the interpreter's exit would wait for them
            if hasattr(self._pool, "terminate_workers"):  # Python >= 3.14
                self._pool.terminate_workers()
            else:
                for process in list(self._pool._processes.values()):
                    process.terminate()
        self._pool.shutdown(wait=wait, cancel_futures=True)
        self._pool = None


_INTERRUPT_POLL_S = 0.1  # how often the pool's wait looks for a deferred Ctrl-C [s]


class _DeferredInterrupt(threading.Event):
    """Ctrl-C while waiting on the pool, raised at a safe point: a KeyboardInterrupt inside
    concurrent.futures' own locking can leave a future's lock held, and the pool's manager thread, which
    the interpreter joins at exit, then waits on it for ever. In the main thread SIGINT only sets this
    event until ``restore()``; elsewhere signals cannot be handled, and nothing changes."""

    def __init__(self):
        super().__init__()
        self._previous = None
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, lambda signum, frame: self.set())

    def restore(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


def _worker_init() -> None:
    """Worker initializer. Ctrl-C is the coordinating process's to handle (it stores what finished),
    so workers ignore SIGINT. A worker ends as soon as that process dies: an orphaned pool worker
    would otherwise wait on the pool's queue for ever (it holds both ends of the pipe)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


class DaskExecutor(Executor):
    """A Dask distributed cluster: the scheduler at ``address``, or a local cluster of
    ``local_workers`` processes. The workers need hybrid_hev installed."""

    name = "dask"

    def __init__(self, address: str | None = None, local_workers: int | None = None):
        if (address is None) == (local_workers is None):
            raise ExecutorError("give either a Dask scheduler address or a number of local workers")
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise MissingExtraError('the Dask executor needs dask.distributed; install it with: '
                                    'pip install "hybrid_hev[dask]"') from None
        self._cluster = None
        if address is None:
            if local_workers < 1:
                raise ExecutorError(f"the number of local Dask workers must be at least 1, got {local_workers}")
            self._cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self._client = Client(self._cluster)
        else:
            self._client = Client(address)
        self.workers = len(self._client.scheduler_info()["workers"])

    def map_unordered(self, fn, tasks):
        from dask.distributed import as_completed
        from distributed import KilledWorker

        futures = [self._client.submit(fn, task, pure=False) for task in tasks]
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in as_completed(futures):
                yield index[future.key], future.result()
        except KilledWorker as err:
            raise ExecutorError(f"Dask workers died running a task ({err}); the finished runs are stored, "
                                "rerun to compute the rest") from None
        finally:
            self._client.cancel(futures)

    def close(self, wait: bool = True) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()
