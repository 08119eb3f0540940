"""The local worker processes of sweeps: one pool, created on first use, reused by later sweeps, closed at exit.

Starting a "spawn" worker costs an interpreter, the imports and the load of the
kernel module; a pool that lives across :func:`~goursat_sym.app.sweep.sweep`
calls pays that once.  :func:`local_pool` returns the pool for a worker count
(a different count replaces it); each worker runs :func:`warm_worker` once, so
its first task finds the model imported and the default family's kernels loaded
(a worker keeps every module it loads: a second sweep of any family finds them).  :func:`close_pool` shuts the
pool down (registered with :mod:`atexit`); a pool that broke (a worker died) or
whose sweep was interrupted is discarded with :func:`discard_pool`, and the next
sweep starts a new one.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import threading
from concurrent.futures import ProcessPoolExecutor

__all__ = ["warm_worker", "local_pool", "discard_pool", "close_pool"]

_lock = threading.Lock()
_pool: ProcessPoolExecutor | None = None
_key: tuple[int, int] | None = None  # (workers, pid of the process that created the pool)


def warm_worker() -> None:
    """Initializer of a worker: import the model and load the default family's kernels once (its member at the
    family's defaults, when every parameter has one; else the first member a task asks for loads them).

    Imported here, not at the top: the pool module is imported by processes that never start one.
    """
    import numpy  # noqa: F401  (what every task uses)

    from ...model.families import DEFAULT_FAMILY, family_of

    family = family_of(DEFAULT_FAMILY)
    if not any(p.required for p in family.parameters):
        family.build({})


def local_pool(workers: int) -> ProcessPoolExecutor:
    """The persistent pool of ``workers`` "spawn" processes (created, or re-created for another count, on demand)."""
    global _pool, _key
    key = (int(workers), os.getpid())
    with _lock:
        if _pool is not None and _key == key:
            return _pool
        old = _pool if _key is not None and _key[1] == key[1] else None  # a forked child does not own its parent's pool
        _pool = ProcessPoolExecutor(
            max_workers=key[0], mp_context=multiprocessing.get_context("spawn"), initializer=warm_worker
        )
        _key = key
    if old is not None:
        old.shutdown(wait=False, cancel_futures=True)
    return _pool


def discard_pool(pool: ProcessPoolExecutor) -> None:
    """Forget ``pool`` (if it is the current one) and shut it down without waiting: a broken or interrupted pool."""
    global _pool, _key
    with _lock:
        if _pool is pool:
            _pool, _key = None, None
    pool.shutdown(wait=False, cancel_futures=True)


def close_pool() -> None:
    """Shut the pool down and wait for its workers to exit; the next sweep on local processes starts a new one."""
    global _pool, _key
    with _lock:
        pool = _pool if _key is not None and _key[1] == os.getpid() else None
        _pool, _key = None, None
    if pool is not None:
        pool.shutdown(wait=True, cancel_futures=True)


atexit.register(close_pool)
