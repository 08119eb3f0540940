"""sweep(): serial, local processes, an executor and a Dask cluster give bit-identical tidy tables; typed errors."""

from __future__ import annotations

import itertools
import math
import multiprocessing
import os
import struct
import subprocess
import sys
import time
import warnings
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from goursat_sym.app.sweep import Table, close_pool, sweep
from goursat_sym.app.sweep.pool import local_pool
from goursat_sym.constants import FIG4_DEFAULTS
from goursat_sym.errors import GoursatError, SweepError
from goursat_sym.model.families import banana_family
from goursat_sym.model.families.banana import Banana

#: The banana family's defaults (what a sweep without family= fills in).
DEFAULTS = {p.name: p.default for p in banana_family().parameters if not p.required}

#: 8 points, 4 shells (R1 x d), 2 deformations each.
GRID = {"R1": [0.71, 1.23], "b": [0.5], "d": [10.0, 20.0], "h_frac": [0.2, 0.6]}


def many(sh: Banana, h: float) -> dict[str, float]:
    """Several quantities at once (a top-level function: picklable for worker processes)."""
    km, kl = sh.saddle_curvatures(h)
    return {
        "dS_bar": sh.opening_area(h, normalised=True),
        "lambda": sh.vertical_deformation(h),
        "W": float(sh.surface.total_energy(h, rtol=1e-6)),
        "k_mer": float(km),
        "k_lon": float(kl),
    }


def warns(sh: Banana, h: float) -> float:
    warnings.warn("look at me", UserWarning, stacklevel=1)
    return h


def pid(sh: Banana, h: float) -> float:
    """The id of the process that evaluates the point (a little work, so both workers get tasks)."""
    time.sleep(0.05)
    return float(os.getpid())


def crash(sh: Banana, h: float) -> float:
    """Kill the worker process that evaluates it (a broken pool)."""
    os._exit(3)


def bits(t: Table) -> list[tuple]:
    """Rows with every float replaced by its IEEE-754 bytes (exact comparison, NaN and -0.0 included)."""
    return [tuple(struct.pack("<d", x) if isinstance(x, float) else x for x in r) for r in t.rows]


@pytest.fixture(scope="module")
def serial() -> Table:
    return sweep(many, GRID, workers=1, progress=False)


def test_serial_table(serial: Table) -> None:
    assert serial.columns == ("R1", "b", "d", "h_frac", "h", "dS_bar", "lambda", "W", "k_mer", "k_lon")
    assert len(serial) == 8
    # grid order: cartesian product, last name fastest
    assert [r[:4] for r in serial.rows] == list(itertools.product(*GRID.values()))
    sh = Banana(1.23, DEFAULTS["alpha1"], DEFAULTS["alpha2"], 0.5, DEFAULTS["c"], 20.0, DEFAULTS["v0"], fold="tangent")
    row = serial.rows[-1]
    assert row[4] == 0.6 * sh.h_max
    assert row[5:] == tuple(many(sh, 0.6 * sh.h_max).values())


@pytest.mark.slow
def test_local_processes_identical(serial: Table) -> None:
    # chunk=1: every point is its own task, shells are rebuilt in other processes; the values must not move a bit
    par = sweep(many, GRID, workers=2, chunk=1, progress=False)
    assert par.columns == serial.columns
    assert bits(par) == bits(serial)


@pytest.mark.slow
def test_local_pool_outlives_a_call() -> None:
    grid = {"R1": [1.0, 1.2], "b": [0.5], "d": [10.0, 20.0], "h_frac": [0.2, 0.6]}
    close_pool()
    first = sweep(pid, grid, workers=2, chunk=1, progress=False)
    pool = local_pool(2)
    second = sweep(pid, grid, workers=2, chunk=1, progress=False)
    pids_1, pids_2 = set(first.column("value")), set(second.column("value"))
    # one pool of two workers served both calls: at most two processes in all, none of them this one
    assert local_pool(2) is pool and len(pids_1 | pids_2) <= 2 and float(os.getpid()) not in pids_1 | pids_2
    assert pids_2 <= pids_1 or len(pids_1) == 1
    close_pool()
    third = sweep(pid, grid, workers=2, chunk=1, progress=False)
    assert local_pool(2) is not pool and not set(third.column("value")) & (pids_1 | pids_2)  # a new pool after close


@pytest.mark.slow
def test_a_broken_pool_is_replaced() -> None:
    grid = {"R1": [1.0, 1.2], "b": [0.5], "d": [10.0], "h_frac": [0.5]}
    with pytest.raises(SweepError, match=r"a worker failed on the chunk.*BrokenProcessPool"):
        sweep(crash, grid, workers=2, chunk=1, progress=False)
    t = sweep("lambda", grid, workers=2, chunk=1, progress=False)  # a new pool
    assert t.column("lambda").tolist() == sweep("lambda", grid, workers=1).column("lambda").tolist()


@pytest.mark.slow
def test_local_pool_process_exits_cleanly(tmp_path: Path) -> None:
    script = tmp_path / "run.py"
    script.write_text(
        "from goursat_sym.app.sweep import sweep\n"
        "if __name__ == '__main__':\n"
        "    grid = {'R1': [1.0, 1.2], 'b': [0.5], 'd': [10.0], 'h_frac': [0.5]}\n"
        "    print(len(sweep('lambda', grid, workers=2, chunk=1, progress=False)))\n"
    )
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert (proc.returncode, proc.stdout, proc.stderr) == (0, "2\n", "")


def test_thread_pool_executor_gives_the_same_table(serial: Table) -> None:
    with ThreadPoolExecutor(max_workers=3) as ex:
        par = sweep(many, GRID, executor=ex, chunk=1, progress=False)
        again = sweep(lambda sh, h: h, GRID, executor=ex, progress=False)  # threads need no pickling
    assert par.columns == serial.columns and bits(par) == bits(serial)
    assert again.column("value").tolist() == serial.column("h").tolist()


def test_thread_pool_records_each_points_warnings_and_restores_the_filters() -> None:
    show, filters = warnings.showwarning, list(warnings.filters)
    grid = {"R1": [1.0], "b": [1.0], "d": [10.0], "h_frac": [0.1, 0.3, 0.5, 0.7, 0.9]}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with ThreadPoolExecutor(max_workers=4) as ex:
            sweep(warns, grid, executor=ex, chunk=1, progress=False)
    msgs = sorted(str(w.message) for w in caught)
    assert len(msgs) == 5 and all(m.endswith("): look at me") for m in msgs)
    assert len({m.split("h_frac=")[1] for m in msgs}) == 5  # one per point, each with its own point
    assert warnings.showwarning is show and warnings.filters == filters


def test_executor_errors() -> None:
    with ThreadPoolExecutor(max_workers=1) as ex:
        with pytest.raises(SweepError, match=r"workers= \(local processes\) or executor=, got both.*remove workers="):
            sweep("lambda", BASE, executor=ex, workers=2)
        with pytest.raises(SweepError, match=r"one of client= \(Dask\) or executor=, got both"):
            sweep("lambda", BASE, executor=ex, client=object())
    with pytest.raises(SweepError, match=r"executor: expected a concurrent.futures.Executor, got int"):
        sweep("lambda", BASE, executor=3)
    # a process pool needs a picklable quantity: refused before any process starts
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as ex:
        with pytest.raises(SweepError, match=r"picklable.*top level"):
            sweep(lambda sh, h: h, BASE, executor=ex)


@pytest.mark.slow
def test_dask_cluster_identical(serial: Table) -> None:
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        par = sweep(many, GRID, client=client, chunk=3, progress=False)
        with pytest.raises(SweepError, match=r"R1=0.71.*h=5.0.*DeformationError"):
            sweep("lambda", {"R1": [0.71], "b": [0.5], "d": [10.0], "h": [0.1, 5.0]}, client=client)
    assert bits(par) == bits(serial)


@pytest.mark.parametrize(
    "quantity, method",
    [
        ("opening", lambda sh, h: (sh.opening_area(h, normalised=True),)),
        ("lambda", lambda sh, h: (sh.vertical_deformation(h),)),
        ("bending", lambda sh, h: (float(sh.surface.bending_energy(h, rtol=1e-6)),)),
        ("fold", lambda sh, h: (float(sh.surface.fold_energy(h, rtol=1e-6)),)),
        ("total", lambda sh, h: (float(sh.surface.total_energy(h, rtol=1e-6)),)),
        ("volume", lambda sh, h: (sh.volume(),)),
        ("saddle", lambda sh, h: tuple(float(k) for k in sh.saddle_curvatures(h))),
    ],
)
def test_named_quantities(quantity: str, method: Callable) -> None:
    t = sweep(quantity, {"R1": [0.96], "b": [0.5], "d": [10.0], "h": [0.0, 0.3]}, workers=1, rtol=1e-6)
    sh = Banana(0.96, 0.54, 0.37, 0.5, 10.0, 10.0, 0.94, fold="tangent")
    assert [r[4:] for r in t.rows] == [method(sh, 0.0), method(sh, 0.3)]
    assert t.columns[:4] == ("R1", "b", "d", "h") and len(t.columns) == 4 + len(t.rows[0][4:])


def test_one_registry_of_quantities() -> None:
    # names, columns and which quantities need a deformation, from the family (the single registry)
    quantities = banana_family().quantities
    names = ("opening", "lambda", "bending", "fold", "total", "volume", "saddle")
    assert {n: (quantities[n].name, quantities[n].columns, quantities[n].needs_h) for n in names} == {
        "opening": ("opening", ("dS_bar",), True),
        "lambda": ("lambda", ("lambda",), True),
        "bending": ("bending", ("E_b",), True),
        "fold": ("fold", ("E_fold",), True),
        "total": ("total", ("W",), True),
        "volume": ("volume", ("volume",), False),
        "saddle": ("saddle", ("k_meridional", "k_longitudinal"), True),
    }
    assert DEFAULTS == FIG4_DEFAULTS == {"alpha1": 0.54, "alpha2": 0.37, "c": 10.0, "v0": 0.94, "fold": "tangent"}
    with pytest.raises(SweepError, match=r"missing parameter 'h'.*'saddle'"):
        sweep("saddle", {"R1": [1.0], "b": [1.0], "d": [10.0]}, workers=1)


def test_volume_needs_no_h_and_rows_in_grid_order() -> None:
    t = sweep("volume", {"d": [20.0, 10.0], "R1": [1.0], "b": [0.5, 1.0]}, workers=1, chunk=1)
    assert t.columns == ("d", "R1", "b", "volume")
    assert [r[:3] for r in t.rows] == [(20.0, 1.0, 0.5), (20.0, 1.0, 1.0), (10.0, 1.0, 0.5), (10.0, 1.0, 1.0)]
    v = t.column("volume")
    assert v[0] == pytest.approx(2 * v[2], rel=1e-12) and v[1] == pytest.approx(2 * v[0], rel=1e-12)  # Vol ~ b d


def test_row_list_and_fold_column() -> None:
    rows = [
        {"R1": 1.0, "b": 1.0, "d": 10.0, "fold": "tangent", "h_frac": 0.5},
        {"R1": 1.0, "b": 1.0, "d": 10.0, "fold": "jun1", "h_frac": 0.5},
        {"R1": 1.0, "b": 1.0, "d": 10.0, "fold": "tangent", "h_frac": 0.0},
    ]
    t = sweep("opening", rows, workers=1)
    assert [r[3] for r in t.rows] == ["tangent", "jun1", "tangent"]
    assert abs(t.rows[2][-1]) < 1e-12 and t.rows[0][-1] != t.rows[1][-1]
    arr = t.as_arrays()
    assert arr["fold"].dtype == object and arr["dS_bar"].dtype == np.float64


def test_csv_round_trip(tmp_path: Path, serial: Table) -> None:
    rows = [{"R1": 1.0, "b": 1.0, "d": 10.0, "fold": f, "h": 0.1} for f in ("tangent", "jun1")]
    for t in (serial, sweep("saddle", rows, workers=1)):
        p = t.to_csv(tmp_path / "out" / "t.csv")
        assert not [q for q in p.parent.iterdir() if q.name != "t.csv"]  # no temporary left behind
        back = Table.from_csv(p)
        assert back == t and bits(back) == bits(t)
        for k, a in t.as_arrays().items():
            assert np.array_equal(back.as_arrays()[k], a)
    assert (tmp_path / "out" / "t.csv").read_text().splitlines()[0] == "R1,b,d,fold,h,k_meridional,k_longitudinal"


def test_progress_bar(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("tqdm")
    sweep("lambda", {"R1": [1.0], "b": [1.0], "d": [10.0], "h_frac": [0.1, 0.2]}, workers=1, chunk=1, progress=True)
    assert "2/2" in capsys.readouterr().err
    sweep("lambda", {"R1": [1.0], "b": [1.0], "d": [10.0], "h_frac": [0.1]}, workers=1)  # stderr is not a TTY here
    assert capsys.readouterr().err == ""


def test_worker_warnings_are_reemitted_with_the_point() -> None:
    with pytest.warns(UserWarning, match=r"sweep point \(R1=1.0, b=1.0, d=10.0, h_frac=0.5, h=.*\): look at me"):
        t = sweep(warns, {"R1": [1.0], "b": [1.0], "d": [10.0], "h_frac": [0.5]}, workers=1)
    assert t.columns[-1] == "value"


# ------------------------------------------------------------------ errors

BASE = {"R1": [1.0], "b": [1.0], "d": [10.0], "h_frac": [0.5]}

ERRORS = [
    ("unknown quantity", "openin", BASE, r"quantity.*got 'openin'.*Did you mean 'opening'"),
    ("not a quantity", 3, BASE, r"quantity.*callable"),
    ("empty grid", "lambda", {}, r"empty mapping"),
    ("empty rows", "lambda", [], r"empty list"),
    ("empty axis", "lambda", {**BASE, "d": []}, r"grid 'd'.*at least one value"),
    ("scalar axis", "lambda", {**BASE, "d": 10.0}, r"grid 'd'.*1-D sequence.*Wrap it in a list"),
    ("unknown name", "lambda", {**BASE, "R2": [1.0]}, r"unknown parameter 'R2'.*Did you mean 'R1'"),
    ("missing R1", "lambda", {"b": [1.0], "d": [10.0], "h": [0.1]}, r"missing parameter 'R1'.*Add 'R1'"),
    ("missing h", "lambda", {"R1": [1.0], "b": [1.0], "d": [10.0]}, r"missing parameter 'h'.*h_frac"),
    ("h and h_frac", "lambda", {**BASE, "h": [0.1]}, r"got both"),
    (
        "negative R1",
        "lambda",
        {**BASE, "R1": [1.0, -1.0]},
        r"sweep R1: expected a finite number > 0, got -1.0 in grid\['R1'\]",
    ),
    ("nan d", "lambda", {**BASE, "d": [math.nan]}, r"sweep d: expected a finite number"),
    (
        "text b",
        "lambda",
        {**BASE, "b": ["1"]},
        r"sweep b: expected a finite number > 0, got '1' \(str\) in grid\['b'\]",
    ),
    ("h_frac > 1", "lambda", {**BASE, "h_frac": [1.5]}, r"sweep h_frac: expected 0 <= h_frac <= 1"),
    ("negative h", "lambda", {"R1": [1.0], "b": [1.0], "d": [10.0], "h": [-0.1]}, r"sweep h: expected h >= 0"),
    ("bad fold", "lambda", {**BASE, "fold": ["jun3"]}, r"sweep fold: expected a finite number or one of"),
    ("alpha order", "lambda", {**BASE, "alpha1": [0.3]}, r"alpha2 <= alpha1.*alpha1=0.3, alpha2=0.37"),
    ("alpha range", "lambda", {**BASE, "alpha1": [2.0]}, r"sweep alpha1: expected a finite number in \(0, 1.5708\)"),
    (
        "ragged rows",
        "lambda",
        [{"R1": 1.0, "b": 1.0, "d": 10.0, "h": 0.1}, {"R1": 1.0, "b": 1.0, "h": 0.1}],
        r"row 1.*missing \['d'\]",
    ),
]


@pytest.mark.parametrize("label, quantity, grid, match", ERRORS, ids=[e[0] for e in ERRORS])
def test_request_errors(label: str, quantity: object, grid: object, match: str) -> None:
    with pytest.raises(SweepError, match=match) as info:
        sweep(quantity, grid, workers=1)
    assert isinstance(info.value, GoursatError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "kw, match",
    [({"workers": 0}, "workers"), ({"chunk": 0}, "chunk"), ({"rtol": 1.0}, "rtol"), ({"workers": 2.0}, "workers")],
)
def test_option_errors(kw: dict, match: str) -> None:
    with pytest.raises(SweepError, match=match):
        sweep("lambda", BASE, **kw)


def test_failing_points_name_their_parameters() -> None:
    # h above h_max (0.533 for c = d = 10) fails in evaluation; fold="none" fails when building the shell
    grid = [
        {"R1": 1.0, "b": 1.0, "d": 10.0, "fold": "tangent", "h": 0.1},
        {"R1": 1.0, "b": 1.0, "d": 10.0, "fold": "tangent", "h": 5.0},
        {"R1": 0.71, "b": 0.5, "d": 10.0, "fold": "none", "h": 0.1},
    ]
    with pytest.raises(SweepError) as info:
        sweep("opening", grid, workers=1)
    e = info.value
    assert e.point == grid[1]
    msg = str(e)
    assert "point 1 failed (R1=1.0, b=1.0, d=10.0, fold='tangent', h=5.0, h_max=0.533" in msg
    assert "DeformationError: h: expected h <= h_max" in msg and "1 more failing point" in msg
    assert "Traceback" not in msg
    assert [f[0] for f in e.failures] == [1, 2]
    assert "fold='none'" in e.failures[1][2] and "building the shell: RangeError" in e.failures[1][2]


@pytest.mark.slow
def test_failing_point_in_worker_process_and_unpicklable_callable() -> None:
    grid = {"R1": [1.0], "b": [1.0], "d": [10.0], "h": [0.1, 0.2, 5.0]}
    with pytest.raises(SweepError, match=r"point 2 failed \(R1=1.0, b=1.0, d=10.0, h=5.0.*DeformationError"):
        sweep("lambda", grid, workers=2, chunk=1)
    with pytest.raises(SweepError, match=r"picklable.*top level"):
        sweep(lambda sh, h: h, grid, workers=2, chunk=1)
