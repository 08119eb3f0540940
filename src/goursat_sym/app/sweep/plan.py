"""How a sweep's points are cut into tasks: points of one member together, large tasks first, small ones last.

A task is a list of segments ``(member values, [(index, kind, value), ...])`` where
``kind`` is ``"h"``, ``"h_frac"`` or ``None`` (no deformation); a task builds each
segment's member once.  Points of one member stay in one task unless they are more
than a task holds (a member split over two tasks is built twice).

What a task costs besides its points is small: on the 2-core AMD EPYC of
``docs/benchmarks.md`` a round trip to a kept worker process is 0.1-0.2 ms and a
task of a 480-point sweep costs no more CPU per point in 48 tasks than in 2
(building a member, ~23 ms, is the cost that matters, hence whole members per task).
What costs wall time is the tail: the last task of one worker still running while
the other has nothing left.  So the default plan (:func:`chunk_rule`) is guided:
each task holds about a ``2 * workers``-th of the points not yet planned, never fewer
than a ``12 * workers``-th of all points nor than one member's points: few large
tasks first, a few small ones last (480 points on 2 workers: 120, 90, 68, 51, 38, 29,
21, 20, 20, 20, 3; with 10 points per member, whole members: 120, 90, 60, 50, 40, 30,
20, 20, 20, 20, 10).  In this process (one worker) tasks cost nothing and only pace the
progress bar: eight equal tasks, of whole members where a member is at most a
quarter of the points.  The progress bar counts points,
whatever the tasks hold.

>>> chunk_plan(480, 2)
[120, 90, 68, 51, 38, 29, 21, 20, 20, 20, 3]
>>> chunk_plan(40, 1), chunk_plan(3, 2), chunk_plan(40, 2, group=5)
([5, 5, 5, 5, 5, 5, 5, 5], [1, 1, 1], [10, 8, 6, 5, 5, 5, 1])
>>> keys = [{"a": a} for a in (1.0, 2.0) for _ in range(2)]
>>> points = [{**k, "h_frac": f} for k, f in zip(keys, (0.1, 0.5, 0.1, 0.5))]
>>> [[(values["a"], [i for i, _, _ in pts]) for values, pts in task] for task in plan_tasks(points, keys, 3)]
[[(1.0, [0, 1])], [(2.0, [2, 3])]]
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

__all__ = [
    "PointJob",
    "Segment",
    "Task",
    "chunk_rule",
    "chunk_plan",
    "largest_group",
    "plan_tasks",
    "task_size",
    "samples",
    "deformation",
]

#: (point index, "h" | "h_frac" | None, value of h or h_frac).
PointJob = tuple[int, str | None, float]
#: One member (its parameter values, every one) and the points evaluated on it.
Segment = tuple[dict[str, Any], list[PointJob]]
Task = list[Segment]
#: Points per task given the points not yet planned.
ChunkRule = Callable[[int], int]


def chunk_rule(n: int, workers: int, group: int = 1) -> ChunkRule:
    """The default points per task of an ``n``-point sweep on ``workers`` workers, given the points left to plan;
    ``group``: the most points of one member (a member split over tasks is built once per task).

    One worker: ``max(ceil(n / 8), min(group, ceil(n / 4)))`` (eight tasks pace the progress bar; a member is
    split only where it alone is more than a quarter of the points, so the bar still moves).  More:
    ``max(ceil(left / (2 workers)), floor)`` with ``floor = max(ceil(n / (12 workers)), min(group, ceil(n / (2
    workers))))``: large tasks first and small ones last, so that workers finish together, and a member split
    only where it alone is more than a first task.
    """
    n, workers, group = max(1, int(n)), max(1, int(workers)), max(1, int(group))
    if workers == 1:
        fixed = max(math.ceil(n / 8), min(group, math.ceil(n / 4)))
        return lambda left: fixed
    floor = max(math.ceil(n / (12 * workers)), min(group, math.ceil(n / (2 * workers))))
    return lambda left: max(floor, math.ceil(left / (2 * workers)))


def chunk_plan(n: int, workers: int, group: int = 1) -> list[int]:
    """The task sizes of :func:`chunk_rule` for ``n`` points, were nothing kept together."""
    rule, sizes, left = chunk_rule(n, workers, group), [], int(n)
    while left > 0:
        sizes.append(min(rule(left), left))
        left -= sizes[-1]
    return sizes


def largest_group(members: list[dict[str, Any]]) -> int:
    """The most points on one member (``members[i]``: the values of point ``i``)."""
    counts: dict[tuple, int] = {}
    for values in members:
        key = tuple(values.items())
        counts[key] = counts.get(key, 0) + 1
    return max(counts.values(), default=1)


def plan_tasks(points: list[dict[str, Any]], members: list[dict[str, Any]], chunk: int | ChunkRule) -> list[Task]:
    """Tasks of at most ``chunk`` points each (an int, or a rule: points per task given the points left to plan);
    points of one member (``members[i]``: the values of point ``i``) stay in one task unless they are more than it
    holds."""
    rule: ChunkRule = (lambda left: int(chunk)) if isinstance(chunk, int) else chunk
    groups: dict[tuple, tuple[dict[str, Any], list[PointJob]]] = {}
    for i, (p, values) in enumerate(zip(points, members)):
        kind = "h" if "h" in p else "h_frac" if "h_frac" in p else None
        job = (i, kind, p.get(kind, 0.0) if kind else 0.0)
        groups.setdefault(tuple(values.items()), (values, []))[1].append(job)
    tasks: list[Task] = []
    current: Task = []
    n, left = 0, len(points)
    limit = max(1, rule(left))
    for values, pts in groups.values():
        if n and n + len(pts) > limit and len(pts) <= limit:
            tasks.append(current)
            current, n = [], 0
            limit = max(1, rule(left))
        while pts:
            take = min(len(pts), limit - n)
            current.append((values, pts[:take]))
            pts = pts[take:]
            n += take
            left -= take
            if n == limit:
                tasks.append(current)
                current, n = [], 0
                limit = max(1, rule(left)) if left else limit
    if current:
        tasks.append(current)
    return tasks


def task_size(task: Task) -> int:
    """The number of points of a task."""
    return sum(len(pts) for _, pts in task)


def samples(tasks: list[Task]) -> list[tuple[dict[str, Any], list[PointJob]]]:
    """Members to evaluate once before the tasks run elsewhere: the first, and the first of each other combination
    of the parameters that are not numbers (a choice may change the pieces, hence the module), each with up to three
    jobs."""
    picked: dict[tuple, tuple[dict[str, Any], list[PointJob]]] = {}
    for task in tasks:
        for values, jobs in task:
            kind = tuple((k, v) for k, v in values.items() if isinstance(v, str))
            picked.setdefault(kind, (values, jobs[:3]))
    return list(picked.values())


def deformation(h_max: float, kind: str | None, x: float) -> float | None:
    """The h of a point job: ``x`` itself, ``x * h_max`` (``h_frac``), or None (no deformation)."""
    return x * h_max if kind == "h_frac" else x if kind == "h" else None
