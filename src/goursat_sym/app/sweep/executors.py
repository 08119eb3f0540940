"""Where a sweep runs: its tasks (:mod:`.plan`) evaluated in this process, on local processes, on any
:class:`concurrent.futures.Executor` or on Dask.

:func:`run_task` opens the task's :class:`~.payload.Payload` (the family, the quantity, the
options; kernel files to install first on a worker without this cache), warms the family in a
worker process the first time it serves it (:mod:`.warm`), builds each segment's member once
and evaluates its points one scalar h at a time, so every executor returns the same bits.
Local processes are the persistent pool of :mod:`.pool`; before a pool first serves a family,
the family is warmed here (its kernels derived, compiled or loaded once, into the cache the
workers share) while the workers start.  Tasks run compiled kernels (no twins: a sweep is many
calls).  Threads of one process evaluate one task at a time (:data:`EVALUATING`): warning
filters are process-wide, and the model sets them while it evaluates, so overlapping tasks would
lose or swap each other's warnings (e.g. an AccuracyWarning); processes run in parallel.  Progress bars count points.
"""

from __future__ import annotations

import sys
import threading
import warnings
from collections.abc import Callable
from concurrent.futures import BrokenExecutor, Executor, as_completed
from typing import Any

from ...errors import SweepError
from ...runtime.interpreted import compiled_calls
from ...runtime.validate import check_h
from .parameter_grid import describe_point
from .payload import Payload, open_payload, payload_key
from .plan import PointJob, Segment, Task, deformation, plan_tasks, task_size
from .pool import discard_pool, local_pool, mark_served, serves, start_workers
from .quantities import value_at
from .warm import warm_in_worker

__all__ = [
    "plan_tasks",
    "run_task",
    "run_serial",
    "run_local_processes",
    "run_on_executor",
    "run_on_dask",
    "progress_bar",
    "error_text",
    "deformation",
    "Task",
    "Segment",
    "PointJob",
    "PointResult",
    "EVALUATING",
]

#: (index, h, h_max, value or None, error text or None, [(warning category, message)]).
PointResult = tuple[int, float | None, float | None, Any, str | None, list[tuple[type, str]]]
#: Held while a task evaluates: one task at a time per process (uncontended in a worker process).
EVALUATING = threading.RLock()


def error_text(e: BaseException) -> str:
    """``"TypeName: message"``: an exception as plain (picklable) text."""
    return f"{type(e).__name__}: {e}"


def run_task(payload: Payload, task: Task) -> list[PointResult]:
    """Evaluate one task; returns (index, h, h_max, value or None, error text or None, warnings) per point.

    Top level (picklable by reference) for "spawn" worker processes and Dask.
    Errors are caught per point and returned as text, so a failing point never
    loses the rest of the task and nothing unpicklable crosses processes.  A sweep is many
    calls of the same kernels: they run compiled (and are saved for the next process), never
    by their twins (:func:`goursat_sym.runtime.interpreted.compiled_calls`).
    """
    with EVALUATING, compiled_calls():
        return _run_task(payload, task)


def _run_task(payload: Payload, task: Task) -> list[PointResult]:
    family, quantity, options = open_payload(payload)
    if payload.blob is not None and payload.warm:  # another process: warm the family once there
        warm_in_worker(payload_key(payload), family, quantity, options, payload.warm)
    out: list[PointResult] = []
    for values, pts in task:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                member, build_error = family.build(values), None
                h_max = family.h_max(member)
            except Exception as e:
                member, h_max, build_error = None, None, "building the shell: " + error_text(e)
        pending = [(w.category, str(w.message)) for w in caught]  # the build's warnings go with the first point
        for i, kind, x in pts:
            if member is None or h_max is None:
                out.append((i, None, None, None, build_error, pending))
                continue
            h = deformation(h_max, kind, x)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    if h is not None:
                        check_h(family.surface(member).compiled, h)
                    value, point_error = value_at(family, quantity, member, h, options), None
                except Exception as e:
                    value, point_error = None, error_text(e)
            caught_here = pending + [(w.category, str(w.message)) for w in caught]
            pending = []
            out.append((i, h, h_max, value, point_error, caught_here))
    return out


def progress_bar(total: int, progress: bool | None) -> Any:
    """A tqdm bar over ``total`` points, or None (``progress=None``: only when stderr is a terminal and tqdm is
    there).
    """
    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)())
        if not progress:
            return None
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return None
    elif not progress:
        return None
    else:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            raise SweepError(
                "sweep progress=True: expected tqdm to be installed, got ImportError. "
                "pip install tqdm, or pass progress=False."
            ) from None
    return tqdm(total=total, desc="sweep", unit="point", file=sys.stderr)


def _worker_failure(task: Task, points: list[dict[str, Any]], e: BaseException) -> SweepError:
    """The SweepError for a task that failed as a whole (not one of its points), naming its first point."""
    first = points[task[0][1][0][0]]
    return SweepError(
        f"sweep: a worker failed on the chunk starting at point ({describe_point(first)}): "
        f"{error_text(e)}. Check that the quantity is importable on the workers (a top-level function) "
        "and that goursat_sym is installed there.",
        point=first,
        cause=error_text(e),
    )


def run_serial(payload: Payload, tasks: list[Task], bar: Any) -> list[list[PointResult]]:
    """Every task in this process, in order."""
    results = []
    for task in tasks:
        results.append(run_task(payload, task))
        if bar is not None:
            bar.update(task_size(task))
    return results


def run_on_executor(
    payload: Payload, tasks: list[Task], points: list[dict[str, Any]], bar: Any, executor: Executor
) -> list[list[PointResult]]:
    """The tasks on a :class:`concurrent.futures.Executor` (``submit`` / ``as_completed``); results in task order."""
    results: dict[int, list[PointResult]] = {}
    futures = {executor.submit(run_task, payload, t): k for k, t in enumerate(tasks)}
    try:
        for f in as_completed(futures):
            k = futures[f]
            try:
                results[k] = f.result()
            except Exception as e:  # the task as a whole: e.g. BrokenProcessPool, an unpicklable quantity
                raise _worker_failure(tasks[k], points, e) from e
            if bar is not None:
                bar.update(task_size(tasks[k]))
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return [results[k] for k in range(len(tasks))]  # each future set its slot or raised


def run_local_processes(
    payload: Payload,
    tasks: list[Task],
    points: list[dict[str, Any]],
    bar: Any,
    workers: int,
    warm_here: Callable[[], Any] | None = None,
) -> list[list[PointResult]]:
    """The tasks on the persistent pool of ``workers`` local processes (:func:`.pool.local_pool`); in task order.

    The first time the pool serves this payload's family and quantity, ``warm_here()`` runs in this
    process while the workers start (:func:`.pool.start_workers`): whatever kernels the quantity calls
    are derived, compiled or loaded here once, so that each worker loads them from the shared cache
    instead of deriving them with all the others.  A pool that broke (a worker died) or whose sweep was
    interrupted is discarded, so the next sweep starts a new one rather than queueing behind it.
    """
    pool = local_pool(workers)
    try:
        key = payload_key(payload)
        if warm_here is not None and not serves(pool, key):
            start_workers(pool, workers)
            warm_here()
            mark_served(pool, key)
        return run_on_executor(payload, tasks, points, bar, pool)
    except SweepError as e:
        if isinstance(e.__cause__, BrokenExecutor):
            discard_pool(pool)
        raise
    except BaseException:
        discard_pool(pool)
        raise


def run_on_dask(
    payload: Payload, tasks: list[Task], points: list[dict[str, Any]], bar: Any, client: Any
) -> list[list[PointResult]]:
    """The tasks on a dask.distributed ``client`` (``client.map`` / ``client.gather``); results in task order.

    The payload (with its kernel files) is scattered to the workers once and handed to every task.
    """
    n = len(tasks)
    [shared] = client.scatter([payload], broadcast=True, hash=False)
    futures = client.map(run_task, [shared] * n, tasks, pure=False)
    try:
        if bar is not None:
            from distributed import as_completed

            sizes = {f.key: task_size(t) for f, t in zip(futures, tasks)}
            for f in as_completed(futures):
                bar.update(sizes[f.key])
        try:
            return client.gather(futures)
        except Exception as e:  # a task (not a point) failed
            for k, f in enumerate(futures):
                if f.status == "error":
                    raise _worker_failure(tasks[k], points, e) from e
            raise _worker_failure(tasks[0], points, e) from e
    finally:
        client.cancel([*futures, shared])
