"""Where the runs of a sweep execute: here, in a process pool, or on a Dask cluster.  The
search needs of an executor only `submit(fn, item)`, `wait_any(handles)` and `width`."""
from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import contextmanager

from ..errors import ArgumentError, CLIError


class Executor:
    """Submit one run, wait for any to finish; `width` runs can progress at once."""

    width = 1

    def submit(self, fn, item):
        raise NotImplementedError

    def wait_any(self, handles) -> list:
        raise NotImplementedError

    def map_unordered(self, fn, items):
        """fn over items, results as they finish; at most 2 x width in flight, so each
        result reaches the caller (and its store) as soon as it is done."""
        items = iter(items)
        handles: set = set()
        while True:
            for it in items:
                handles.add(self.submit(fn, it))
                if len(handles) >= 2 * self.width:
                    break
            if not handles:
                return
            for h in self.wait_any(handles):
                handles.discard(h)
                yield h.result()

    def close(self) -> None:
        pass


class _Done:
    def __init__(self, value):
        self.value = value

    def result(self):
        return self.value


class SerialExecutor(Executor):
    """Runs each unit of work when it is submitted."""

    def submit(self, fn, item):
        return _Done(fn(item))

    def wait_any(self, handles):
        return list(handles)


def _die_with_parent() -> None:
    """A pool worker ends when the sweep's process ends, however it ends: the kernel sends
    it SIGTERM when its parent dies (Linux), and SIGTERM ends it (the parent's handler,
    inherited through fork, would only interrupt the run in progress); the stores' locks it
    inherited are let go (`store.release_inherited`)."""
    import signal
    from .store import release_inherited
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    release_inherited()
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGTERM))   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


class PoolExecutor(Executor):
    """Forked worker processes (they inherit what the parent designed before)."""

    def __init__(self, workers: int):
        import multiprocessing as mp
        self.width = workers
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork"),
                                        initializer=_die_with_parent)

    def submit(self, fn, item):
        return self.pool.submit(fn, item)

    def wait_any(self, handles):
        done, _ = wait(handles, return_when=FIRST_COMPLETED)
        return list(done)

    def close(self):
        self.pool.shutdown(cancel_futures=True)


class SchedulerLost(CLIError):
    """The Dask scheduler went away mid-sweep: the runs already stored are kept."""


class _DaskHandle:
    """A Dask future whose result, when the scheduler is lost, is one clear error."""

    def __init__(self, future, lost):
        self.future, self.lost = future, lost

    def result(self):
        try:
            return self.future.result()
        except Exception as exc:
            if self.future.status == "cancelled" or _is_lost(exc):
                raise self.lost(exc) from None
            raise


def _is_lost(exc: BaseException) -> bool:
    """A cancellation or a closed connection: the scheduler, not the run, failed."""
    from asyncio import CancelledError as AsyncCancelled
    from concurrent.futures import CancelledError
    from distributed.comm.core import CommClosedError
    return isinstance(exc, (CancelledError, AsyncCancelled, CommClosedError, OSError, TimeoutError))


def _connect(Client, address: str, timeout: float):
    """A client of the scheduler at `address` with a worker (each awaited for `timeout`),
    or CLIError saying why not.  The client is made in a daemon thread: against a server
    that accepts the connection and never answers, Client() waited with no end."""
    import struct
    import threading
    found: dict = {}
    wait = timeout + 1.0

    def connect():
        try:
            found["client"] = Client(address, timeout=timeout)
        except BaseException as exc:      # said in the caller's thread
            found["error"] = exc
    worker = threading.Thread(target=connect, name="dask-connect", daemon=True)
    worker.start()
    worker.join(wait)
    exc = found.get("error")
    if "client" in found:
        try:
            found["client"].wait_for_workers(1, timeout=timeout)
            return found["client"]
        except Exception as waiting:
            exc = waiting
    not_dask = f"cannot use {address!r} as a Dask scheduler: %s (give the address a Dask scheduler listens on, " \
               "e.g. tcp://host:8786)"
    if exc is None:
        raise CLIError(not_dask % f"it took the connection and said nothing for {wait:g} s")
    # the client read a message length from the first bytes that came back (and asked for
    # that much memory), or could not unpack them: not a Dask scheduler
    if isinstance(exc, (MemoryError, struct.error, UnicodeDecodeError, EOFError)):
        raise CLIError(not_dask % "something answers there, but not in Dask's protocol")
    raise CLIError(f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s "
                   f"({' '.join(str(exc).split()) or type(exc).__name__})")


class DaskExecutor(Executor):
    """The workers of a Dask scheduler at `address`."""

    # s: a scheduler that does not answer within this is named in one line (a dead address
    # once kept the tool silent for 10.7 s); one that answers waits as long for its first worker
    CONNECT_TIMEOUT = 5.0

    def __init__(self, address: str, timeout: float = CONNECT_TIMEOUT):
        if not isinstance(address, str) or not address.strip():
            raise ArgumentError("address", address, "give the scheduler's address, e.g. tcp://host:8786")
        self.address = address
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover
            raise CLIError("a Dask scheduler needs dask.distributed (pip install 'dask[distributed]')") from None
        self.client = _connect(Client, address, timeout)
        self.width = max(1, sum(self.client.nthreads().values()))
        # a lost scheduler is reported by the sweep in one line; the client's own logs of its
        # reconnection attempts and closed connections (tracebacks from its event loop, from
        # distributed.client, distributed.batched, ...) would bury it: every distributed
        # logger is quiet while the sweep runs
        import logging
        names = ["distributed"] + [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
        self._logs = {n: logging.getLogger(n).level for n in names}
        for n in names:
            logging.getLogger(n).setLevel(logging.CRITICAL)

    def lost(self, exc: BaseException) -> SchedulerLost:
        return SchedulerLost(f"lost the Dask scheduler at {self.address!r} mid-sweep "
                             f"({type(exc).__name__}): every run finished before it is kept in the "
                             "store; the same command resumes from them")

    def submit(self, fn, item):
        try:
            return _DaskHandle(self.client.submit(fn, item, pure=False), self.lost)
        except Exception as exc:
            if _is_lost(exc) or self.client.status not in ("running", "connecting"):
                raise self.lost(exc) from None
            raise

    def wait_any(self, handles):
        from distributed import wait as dwait
        by_future = {h.future: h for h in handles}
        try:
            done, _ = dwait(list(by_future), return_when="FIRST_COMPLETED")
        except Exception as exc:
            if _is_lost(exc):
                raise self.lost(exc) from None
            raise
        return [by_future[f] for f in done]

    def close(self):
        try:
            self.client.close(timeout=2)
        except Exception:   # a lost scheduler: nothing left to close
            pass
        import logging
        for n, level in self._logs.items():
            logging.getLogger(n).setLevel(level)


def warm_designs(settings, controllers, engines):
    """What a process pool's workers should inherit: every controller designed on every
    engine in this process first (forked workers then start with warm caches)."""
    def warm_all():
        from .runs import warm
        for c in controllers:
            for e in engines:
                warm(settings.spec(c, e, "UAN", 0.0))
    return warm_all


@contextmanager
def executing(workers: int, scheduler: str | None = None, warm=None):
    """The one lifecycle of a sweep's executor: the workers of the Dask scheduler at
    `scheduler`; else a process pool of `workers` (> 1), started after `warm()` has done
    in this process what the forked workers should inherit; else serial, here.  Closed
    however the block ends (an interrupt cancels what has not started)."""
    executor: Executor
    if scheduler is not None:
        executor = DaskExecutor(scheduler)
    elif workers > 1:
        if warm is not None:
            warm()
        executor = PoolExecutor(workers)
    else:
        executor = SerialExecutor()
    try:
        yield executor
    finally:
        executor.close()
