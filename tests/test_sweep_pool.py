"""Sweeps on the kept pool of local processes: the chunk plan, the progress bar in points, a family warmed once
here and once per worker (counted by a family that counts its builds), a pool replaced when the kernel cache
folder changes, and tables bit-identical to serial under the default plan."""

from __future__ import annotations

import os
import struct
import zlib
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from goursat_sym.app.sweep import Table, close_pool, sweep
from goursat_sym.app.sweep.plan import chunk_plan, chunk_rule, largest_group, plan_tasks
from goursat_sym.app.sweep.pool import local_pool
from goursat_sym.app.sweep.warm import warmups
from goursat_sym.model.families import Family, Options, Parameter, Quantity

#: What this process did: members built, quantity values computed (each process counts its own).
COUNTS: Counter[str] = Counter()
#: The processes that evaluated a user's callable (this one must never appear for a sweep on processes).
SEEN: list[int] = []


def _state(member: Any, h: float | None, options: Options) -> tuple[float, ...]:
    """(pid, members built so far, values computed so far, family-quantity warm-ups so far) of this process."""
    COUNTS["values"] += 1
    return (float(os.getpid()), float(COUNTS["builds"]), float(COUNTS["values"]), float(sum(warmups().values())))


def _cache(member: Any, h: float | None, options: Options) -> tuple[float]:
    """The CRC-32 of this process's GOURSAT_SYM_CACHE (which kernel cache folder it reads)."""
    return (float(zlib.crc32(os.environ.get("GOURSAT_SYM_CACHE", "").encode())),)


@dataclass(frozen=True)
class Member:
    """A member without kernels: its own surface and compiled surface, as far as a sweep asks (h_max, v_range)."""

    values: dict[str, Any]
    h_max: float = 1.0
    v_range: tuple[float, float] = (0.0, 1.0)

    @property
    def compiled(self) -> Member:
        return self


@dataclass(frozen=True)
class Counting(Family):
    """A family with no kernels; it counts its builds in each process."""

    def build(self, values: Mapping[str, Any]) -> Member:
        COUNTS["builds"] += 1
        return Member(dict(self.values(values)))


COUNTING = Counting(
    "counting",
    (Parameter("a"),),
    {
        "state": Quantity("state", ("pid", "builds", "values", "warmups"), _state),
        "other": Quantity("other", ("pid", "builds", "values", "warmups"), _state),
        "cache": Quantity("cache", ("crc",), _cache),
    },
)


def seen(member: Any, h: float) -> float:
    """A user's callable that records the process evaluating it."""
    SEEN.append(os.getpid())
    return float(h)


def bits(t: Table) -> list[tuple]:
    return [tuple(struct.pack("<d", x) if isinstance(x, float) else x for x in r) for r in t.rows]


# ------------------------------------------------------------------ the plan (no processes)
def test_chunk_plan_is_guided_and_covers_every_point() -> None:
    # 480 points on 2 workers: ceil(left / 4), never below ceil(480 / 24) = 20, worked out by hand
    assert chunk_plan(480, 2) == [120, 90, 68, 51, 38, 29, 21, 20, 20, 20, 3]
    for n, w in ((1, 2), (7, 2), (40, 2), (480, 2), (480, 4), (1000, 8), (479, 3)):
        sizes = chunk_plan(n, w)
        assert sum(sizes) == n and all(s >= 1 for s in sizes)
        assert sizes == sorted(sizes, reverse=True)  # large tasks first
        assert sizes[0] <= -(-n // (2 * w)) and len(sizes) <= 12 * w  # a first task of about n / (2 w), few tasks
    assert chunk_plan(40, 1) == [5] * 8  # in this process: eight equal tasks pace the bar


def _plan(n_members: int, per: int, workers: int) -> tuple[list[int], list[float]]:
    """(points per task, the member of each segment in order) of the default plan of n_members x per points."""
    members = [{"m": float(k)} for k in range(n_members) for _ in range(per)]
    points = [{**m, "h_frac": (i % per) / per} for i, m in enumerate(members)]
    tasks = plan_tasks(points, members, chunk_rule(len(points), workers, largest_group(members)))
    assert [i for t in tasks for _, p in t for i, _, _ in p] == list(range(len(points)))  # every point once, in order
    return [sum(len(p) for _, p in t) for t in tasks], [v["m"] for t in tasks for v, _ in t]


def test_plan_keeps_each_member_in_one_task() -> None:
    # 48 members x 10 points on 2 workers: whole members, sizes by hand (ceil(left / 4), at least 20, whole members)
    sizes, segments = _plan(48, 10, 2)
    assert sizes == [120, 90, 60, 50, 40, 30, 20, 20, 20, 20, 10]
    assert segments == [float(k) for k in range(48)]  # each member in one task: built once
    # 8 members x 5 points: the floor is one member's points, so the tail never splits one
    assert _plan(8, 5, 2) == ([10, 5, 5, 5, 5, 5, 5], [float(k) for k in range(8)])
    # in this process: eight tasks of whole members; one large member is split only into quarters
    assert _plan(48, 10, 1) == ([60] * 8, [float(k) for k in range(48)])
    assert _plan(1, 480, 1)[0] == [120] * 4
    # one member of 480 points on 2 workers: split, since it alone is more than a first task
    assert _plan(1, 480, 2)[0] == [120] * 4


def test_progress_bar_counts_points(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("tqdm")
    sweep("state", {"a": [1.0, 2.0], "h": [0.1, 0.2]}, family=COUNTING, workers=1, chunk=2, progress=True)
    err = capsys.readouterr().err
    assert "4/4" in err and "point" in err


# ------------------------------------------------------------------ the kept pool (processes)
def _per_worker(t: Table) -> dict[float, tuple[float, float, float]]:
    """pid -> (builds, values, warm-ups) at the last point that worker evaluated in this sweep."""
    out: dict[float, tuple[float, float, float]] = {}
    for pid, b, v, w in zip(t.column("pid"), t.column("builds"), t.column("values"), t.column("warmups")):
        out[pid] = max(out.get(pid, (0.0, 0.0, 0.0)), (b, v, w))
    return out


@pytest.mark.slow
def test_a_family_is_warmed_once_here_and_once_per_worker() -> None:
    grid = {"a": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "h": [0.25, 0.5]}  # 6 members, 12 points; chunk=2: one per task
    close_pool()
    before = COUNTS.copy()
    first = _per_worker(sweep("state", grid, family=COUNTING, workers=2, chunk=2, progress=False))
    # here: the sample member built and evaluated once, before the tasks went out
    assert (COUNTS["builds"] - before["builds"], COUNTS["values"] - before["values"]) == (1, 1)
    assert float(os.getpid()) not in first
    # in the workers: each member once (6), plus one warm-up build and value per worker that ran a task
    assert sum(b for b, _, _ in first.values()) == 6 + len(first)
    assert sum(v for _, v, _ in first.values()) == 12 + len(first)
    assert all(w == 1 for _, _, w in first.values())

    mid = COUNTS.copy()
    second = _per_worker(sweep("state", grid, family=COUNTING, workers=2, chunk=2, progress=False))
    assert COUNTS == mid  # the kept pool was warmed for this family and quantity: nothing here
    new = [p for p in second if p not in first]  # a worker that ran no task before warms now, and only then
    assert sum(second[p][0] for p in second) - sum(first[p][0] for p in second if p in first) == 6 + len(new)
    assert all(second[p][2] == 1 for p in second)

    third = _per_worker(sweep("other", grid, family=COUNTING, workers=2, chunk=2, progress=False))
    assert COUNTS["builds"] - mid["builds"] == 1  # another quantity: warmed here once more
    for p, (_, _, w) in third.items():  # and once in each worker: its second warm-up, or its first
        assert w == (2 if p in first or p in second else 1)
    close_pool()


@pytest.mark.slow
def test_a_users_callable_is_never_evaluated_here() -> None:
    SEEN.clear()
    t = sweep(seen, {"a": [1.0, 2.0], "h": [0.25]}, family=COUNTING, workers=2, chunk=1, progress=False)
    assert t.column("value").tolist() == [0.25, 0.25] and SEEN == []


@pytest.mark.slow
def test_a_new_cache_folder_gets_a_new_pool(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    grid = {"a": [1.0, 2.0], "h": [0.5]}
    old = os.environ["GOURSAT_SYM_CACHE"]
    sweep("cache", grid, family=COUNTING, workers=2, chunk=1, progress=False)
    pool = local_pool(2)
    new = tmp_path / "cache"
    new.mkdir(mode=0o700)
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(new))
    t = sweep("cache", grid, family=COUNTING, workers=2, chunk=1, progress=False)
    assert local_pool(2) is not pool  # the workers of the old pool read the old folder
    assert t.column("crc").tolist() == [float(zlib.crc32(str(new).encode()))] * 2
    assert zlib.crc32(str(new).encode()) != zlib.crc32(old.encode())
    monkeypatch.setenv("GOURSAT_SYM_CACHE", old)
    close_pool()


@pytest.mark.slow
def test_default_plan_on_the_kept_pool_is_bit_identical_to_serial() -> None:
    # 6 shells (R1 x fold: two modules' kinds) x 4 deformations, default chunks: whole shells per task
    grid = {
        "R1": [0.71, 1.0, 1.23],
        "b": [0.5],
        "d": [10.0],
        "fold": ["tangent", "jun1"],
        "h_frac": [0.1, 0.4, 0.7, 0.9],
    }
    serial = sweep("total", grid, workers=1, rtol=1e-6, progress=False)
    for _ in range(2):  # the second call reuses the pool, warmed by the first
        par = sweep("total", grid, workers=2, rtol=1e-6, progress=False)
        assert par.columns == serial.columns and bits(par) == bits(serial)
