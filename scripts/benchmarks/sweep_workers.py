"""Wall time of :func:`goursat_sym.app.sweep.sweep` on 1 and 2 workers: local processes and a Dask LocalCluster.

The grid is the Fig. 4 banana family (alpha1 = 0.54, alpha2 = 0.37, b = 0.5,
c = 10, v0 = 0.94, tangent fold): R1 (4 values) x d (2) x h (5 fractions of
h_max) = 40 points, 8 shells; the quantity is the total energy W at rtol = 1e-8.

* local, 1 worker: ``workers=1`` runs in this process (kernels warmed first);
* local, 2 workers: ``workers=2`` runs on the persistent pool of "spawn"
  processes (:mod:`goursat_sym.app.sweep.pool`); its start (spawn, imports,
  warm-up of each worker) is paid by the first call, measured alone on a
  2-point grid after :func:`~goursat_sym.app.sweep.close_pool`, and the timed
  calls reuse the pool;
* Dask: a LocalCluster(n_workers=1 or 2, threads_per_worker=1, processes=True);
  each cluster is warmed by one sweep, then timed (the cluster outlives a
  sweep, so its start-up is paid once; printed separately).

Every parallel table is checked bit for bit against the serial one.
"""

from __future__ import annotations

import os
import platform
import time
from typing import Any

import numpy as np

from goursat_sym.app.sweep import close_pool, sweep

from .common import best_time, timed

__all__ = ["GRID", "run_sweep_bench"]

GRID = {"R1": [0.71, 0.96, 1.23, 1.48], "b": [0.5], "d": [10.0, 20.0], "h_frac": [0.1, 0.3, 0.5, 0.7, 0.9]}


def run_sweep_bench(quantity: str = "total", rtol: float = 1e-8, repeat: int = 2, dask: bool = True) -> None:
    """Print the timings (best of ``repeat``); raise RuntimeError if a parallel table differs from the serial one."""
    q = quantity
    n = int(np.prod([len(v) for v in GRID.values()]))
    print(
        f"sweep {q!r} rtol={rtol:g}: {n} points, {len(GRID['R1']) * len(GRID['d'])} shells; "
        f"{os.cpu_count()} CPUs, Python {platform.python_version()}"
    )

    sweep(q, {"R1": [1.0], "b": [0.5], "d": [10.0], "h_frac": [0.5]}, workers=1, rtol=rtol)  # warm kernels here
    t1, ref = best_time(lambda: sweep(q, GRID, workers=1, rtol=rtol, progress=False), repeat)
    close_pool()
    t_up = timed(
        lambda: sweep(
            q,
            {"R1": [1.0, 1.1], "b": [0.5], "d": [10.0], "h_frac": [0.5]},
            workers=2,
            chunk=1,
            rtol=rtol,
            progress=False,
        )
    )
    t2, par = best_time(lambda: sweep(q, GRID, workers=2, rtol=rtol, progress=False), repeat)
    if par.rows != ref.rows:
        raise RuntimeError(
            "sweep benchmark: expected the 2-process table identical to the serial one, got a difference"
        )
    print("\nlocal processes (the persistent ProcessPoolExecutor, spawn)")
    print(f"  1 worker (in-process) : {t1:7.2f} s  ({1e3 * t1 / n:.1f} ms/point)")
    print(f"  2 workers             : {t2:7.2f} s  speed-up {t1 / t2:.2f}x  (identical: yes)")
    print(f"  pool start-up         : {t_up:7.2f} s  (the first 2-worker sweep, 2 points: spawn, imports, warm-up)")
    if not dask:
        return

    import dask as dask_

    # Nanny-started workers get MALLOC_TRIM_THRESHOLD_=65536 (dask's default pre-spawn-environ), which
    # turns off glibc's dynamic mmap threshold: the integrators' large temporary arrays are then mmapped
    # and page-faulted afresh each time, ~1.35x slower here. The second pass runs them with glibc's default.
    for label, cfg in (
        ("default config", {}),
        ("MALLOC_TRIM_THRESHOLD_ unset", {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}),
    ):
        saved = dict(os.environ)  # a LocalCluster's nannies write pre-spawn-environ into this process's environ
        os.environ.pop("MALLOC_TRIM_THRESHOLD_", None)
        try:
            with dask_.config.set(cfg):
                _dask_pass(label, q, rtol, repeat, ref, t1)
        finally:
            os.environ.clear()
            os.environ.update(saved)


def _dask_pass(label: str, q: str, rtol: float, repeat: int, ref: Any, t1: float) -> None:
    from distributed import Client, LocalCluster

    n = len(ref)
    times = {}
    print(f"\ndask LocalCluster ({label})")
    for nw in (1, 2):
        t0 = time.perf_counter()
        with (
            LocalCluster(
                n_workers=nw, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            client.wait_for_workers(nw)
            t_start = time.perf_counter() - t0
            t_warm, _ = best_time(lambda c=client: sweep(q, GRID, client=c, rtol=rtol, progress=False), 1)
            t, out = best_time(lambda c=client: sweep(q, GRID, client=c, rtol=rtol, progress=False), repeat)
        if out.rows != ref.rows:
            raise RuntimeError(
                f"sweep benchmark: expected the dask ({nw} workers) table identical to the serial one, got a difference"
            )
        times[nw] = t
        print(
            f"  {nw} worker(s): cluster start {t_start:5.2f} s, first sweep {t_warm:5.2f} s, warm sweep {t:5.2f} s "
            f"({1e3 * t / n:.1f} ms/point; identical: yes)"
        )
    print(
        f"  speed-up 2 vs 1 worker (warm): {times[1] / times[2]:.2f}x;  2 workers vs in-process serial: "
        f"{t1 / times[2]:.2f}x"
    )
