"""The local worker processes of sweeps: one pool, created on first use, reused by later sweeps, closed at exit.

Starting a "spawn" worker costs an interpreter and the imports; a pool that lives
across :func:`~goursat_sym.app.sweep.sweep` calls pays that once.  :func:`local_pool`
returns the pool for a worker count and kernel cache folder (another count, or a
changed ``GOURSAT_SYM_CACHE``, replaces it: workers read the cache folder they were
started with).  Each worker runs :func:`warm_worker` once (the imports every task
needs); a family is warmed when the pool first serves it (:mod:`.warm`: in the
planning process while :func:`start_workers` starts the workers, then in each worker
before its first task of that family), and the pool remembers which it served
(:func:`serves`, :func:`mark_served`), so a second sweep pays neither.  :func:`close_pool` shuts the
pool down (registered with :mod:`atexit`); a pool that broke (a worker died) or whose
sweep was interrupted is discarded with :func:`discard_pool`, and the next sweep starts
a new one.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import threading
from concurrent.futures import ProcessPoolExecutor

from ...cachedir import cache_dir

__all__ = ["warm_worker", "local_pool", "start_workers", "serves", "mark_served", "discard_pool", "close_pool"]

_lock = threading.Lock()
_pool: ProcessPoolExecutor | None = None
_key: tuple[int, int, str] | None = None  # (workers, pid of the process that created the pool, cache folder)
_served: set[str] = set()  # payload keys (family and quantity) the current pool has been warmed for


def warm_worker() -> None:
    """Initializer of a worker: import what every task needs (NumPy and the model's families; unpickling this
    function imported the sweep package, hence its tasks).

    Imported here, not at the top: the pool module is imported by processes that never start one.  No member
    is built: a family's kernels are loaded when the pool first serves it (:func:`~.warm.warm_in_worker`).
    """
    import numpy  # noqa: F401  (what every task uses)

    from ...model import families  # noqa: F401  (every family's code)


def _pool_key(workers: int) -> tuple[int, int, str]:
    return int(workers), os.getpid(), os.fspath(cache_dir())


def local_pool(workers: int) -> ProcessPoolExecutor:
    """The persistent pool of ``workers`` "spawn" processes (created, or re-created for another count or cache
    folder, on demand)."""
    global _pool, _key
    key = _pool_key(workers)
    with _lock:
        if _pool is not None and _key == key:
            return _pool
        old = _pool if _key is not None and _key[1] == key[1] else None  # a forked child does not own its parent's pool
        _pool = ProcessPoolExecutor(
            max_workers=key[0], mp_context=multiprocessing.get_context("spawn"), initializer=warm_worker
        )
        _key = key
        _served.clear()
    if old is not None:
        old.shutdown(wait=False, cancel_futures=True)
    return _pool


def start_workers(pool: ProcessPoolExecutor, workers: int) -> None:
    """Have ``pool`` start its ``workers`` processes now (a no-op task each), without waiting for them.

    A pool starts a process per task it cannot give to an idle one: ``workers`` no-ops start them all,
    and their interpreters and imports run while this process goes on (warming the family here).
    """
    for _ in range(int(workers)):
        pool.submit(int)


def serves(pool: ProcessPoolExecutor, key: str) -> bool:
    """Whether ``pool`` (the current pool) was warmed for the family and quantity ``key``."""
    with _lock:
        return pool is _pool and key in _served


def mark_served(pool: ProcessPoolExecutor, key: str) -> None:
    """Record that ``pool`` (if it is the current pool) has been warmed for ``key``."""
    with _lock:
        if pool is _pool:
            _served.add(key)


def discard_pool(pool: ProcessPoolExecutor) -> None:
    """Forget ``pool`` (if it is the current one) and shut it down without waiting: a broken or interrupted pool."""
    global _pool, _key
    with _lock:
        if _pool is pool:
            _pool, _key = None, None
            _served.clear()
    pool.shutdown(wait=False, cancel_futures=True)


def close_pool() -> None:
    """Shut the pool down and wait for its workers to exit; the next sweep on local processes starts a new one."""
    global _pool, _key
    with _lock:
        pool = _pool if _key is not None and _key[1] == os.getpid() else None
        _pool, _key = None, None
        _served.clear()
    if pool is not None:
        pool.shutdown(wait=True, cancel_futures=True)


atexit.register(close_pool)
