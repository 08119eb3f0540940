"""Where a sweep runs: its points cut into tasks, evaluated in this process, on local processes, on any
:class:`concurrent.futures.Executor` or on Dask.

A task is a list of segments ``(member values, [(index, kind, value), ...])``
where ``kind`` is ``"h"``, ``"h_frac"`` or ``None`` (no deformation).
:func:`run_task` opens the task's :class:`~.payload.Payload` (the family, the quantity, the
options; kernel files to install first on a worker without this cache), builds each
segment's member once and evaluates its points one scalar h at a time, so every executor
returns the same bits.  Local processes are the persistent pool of :mod:`.pool`.  Threads
of one process evaluate one task at a time (:data:`EVALUATING`): warning filters are
process-wide, and the model sets them while it evaluates, so overlapping tasks would lose
or swap each other's warnings (e.g. an AccuracyWarning); processes run in parallel.

>>> keys = [{"a": a} for a in (1.0, 2.0) for _ in range(2)]
>>> points = [{**k, "h_frac": f} for k, f in zip(keys, (0.1, 0.5, 0.1, 0.5))]
>>> [[(values["a"], [i for i, _, _ in pts]) for values, pts in task] for task in plan_tasks(points, keys, 3)]
[[(1.0, [0, 1])], [(2.0, [2, 3])]]
"""

from __future__ import annotations

import sys
import threading
import warnings
from concurrent.futures import BrokenExecutor, Executor, as_completed
from typing import Any

from ...errors import SweepError
from ...runtime.validate import check_h
from .parameter_grid import describe_point
from .payload import Payload, open_payload
from .pool import discard_pool, local_pool
from .quantities import value_at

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
    "PointResult",
    "EVALUATING",
]

#: (point index, "h" | "h_frac" | None, value of h or h_frac).
PointJob = tuple[int, str | None, float]
#: One member (its parameter values, every one) and the points evaluated on it.
Segment = tuple[dict[str, Any], list[PointJob]]
Task = list[Segment]
#: (index, h, h_max, value or None, error text or None, [(warning category, message)]).
PointResult = tuple[int, float | None, float | None, Any, str | None, list[tuple[type, str]]]
#: Held while a task evaluates: one task at a time per process (uncontended in a worker process).
EVALUATING = threading.RLock()


def plan_tasks(points: list[dict[str, Any]], members: list[dict[str, Any]], chunk: int) -> list[Task]:
    """Tasks of at most ``chunk`` points each; points of one member (``members[i]``: the values of point ``i``)
    stay in one task unless they are more than ``chunk``."""
    groups: dict[tuple, tuple[dict[str, Any], list[PointJob]]] = {}
    for i, (p, values) in enumerate(zip(points, members)):
        kind = "h" if "h" in p else "h_frac" if "h_frac" in p else None
        job = (i, kind, p.get(kind, 0.0) if kind else 0.0)
        groups.setdefault(tuple(values.items()), (values, []))[1].append(job)
    tasks: list[Task] = []
    current: Task = []
    n = 0
    for values, pts in groups.values():
        if n and n + len(pts) > chunk and len(pts) <= chunk:
            tasks.append(current)
            current, n = [], 0
        while pts:
            take = min(len(pts), chunk - n)
            current.append((values, pts[:take]))
            pts = pts[take:]
            n += take
            if n == chunk:
                tasks.append(current)
                current, n = [], 0
    if current:
        tasks.append(current)
    return tasks


def error_text(e: BaseException) -> str:
    """``"TypeName: message"``: an exception as plain (picklable) text."""
    return f"{type(e).__name__}: {e}"


def deformation(h_max: float, kind: str | None, x: float) -> float | None:
    """The h of a point job: ``x`` itself, ``x * h_max`` (``h_frac``), or None (no deformation)."""
    return x * h_max if kind == "h_frac" else x if kind == "h" else None


def run_task(payload: Payload, task: Task) -> list[PointResult]:
    """Evaluate one task; returns (index, h, h_max, value or None, error text or None, warnings) per point.

    Top level (picklable by reference) for "spawn" worker processes and Dask.
    Errors are caught per point and returned as text, so a failing point never
    loses the rest of the task and nothing unpicklable crosses processes.
    """
    with EVALUATING:
        return _run_task(payload, task)


def _run_task(payload: Payload, task: Task) -> list[PointResult]:
    family, quantity, options = open_payload(payload)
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
    """A tqdm bar over ``total`` tasks, or None (``progress=None``: only when stderr is a terminal and tqdm is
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
    return tqdm(total=total, desc="sweep", unit="chunk", file=sys.stderr)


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
            bar.update(1)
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
                bar.update(1)
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return [results[k] for k in range(len(tasks))]  # each future set its slot or raised


def run_local_processes(
    payload: Payload, tasks: list[Task], points: list[dict[str, Any]], bar: Any, workers: int
) -> list[list[PointResult]]:
    """The tasks on the persistent pool of ``workers`` local processes (:func:`.pool.local_pool`); in task order.

    A pool that broke (a worker died) or whose sweep was interrupted is
    discarded, so the next sweep starts a new one rather than queueing behind it.
    """
    pool = local_pool(workers)
    try:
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

            for _ in as_completed(futures):
                bar.update(1)
        try:
            return client.gather(futures)
        except Exception as e:  # a task (not a point) failed
            for k, f in enumerate(futures):
                if f.status == "error":
                    raise _worker_failure(tasks[k], points, e) from e
            raise _worker_failure(tasks[0], points, e) from e
    finally:
        client.cancel([*futures, shared])
