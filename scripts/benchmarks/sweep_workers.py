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

:func:`kept_pool_rounds` is the target row of issue 24: a 480-point banana sweep
(:data:`GRID_480`: R1 (12) x d (4) x h (10 fractions of h_max) = 48 shells) in one
process, serial against ``workers=2`` on the kept pool (its first call, which starts
the pool, is timed apart), interleaved rounds, best of each; with the ideal
(serial / 2) and the CPU time each side got, so that a machine shared with other
sessions (Linux gives each session its fair share: another busy session leaves
this one about one core, whatever its number of processes) can be told apart from
the pool's own overhead.
"""

from __future__ import annotations

import multiprocessing
import os
import platform
import time
from typing import Any

import numpy as np

from goursat_sym.app.sweep import close_pool, sweep

from .common import best_time, timed

__all__ = ["GRID", "GRID_480", "run_sweep_bench", "kept_pool_rounds", "kept_pool_lines"]

GRID = {"R1": [0.71, 0.96, 1.23, 1.48], "b": [0.5], "d": [10.0, 20.0], "h_frac": [0.1, 0.3, 0.5, 0.7, 0.9]}
#: 480 points, 48 shells: R1 (12 values) x d (4) x h_frac (10), b = 0.5, the Fig. 4 defaults otherwise.
GRID_480 = {
    "R1": [round(0.71 + 0.07 * k, 2) for k in range(12)],
    "b": [0.5],
    "d": [10.0, 13.0, 16.0, 20.0],
    "h_frac": [round(0.05 + 0.1 * k, 2) for k in range(10)],
}


def run_sweep_bench(
    quantity: str = "total", rtol: float = 1e-8, repeat: int = 2, dask: bool = True, kept_rounds: int = 5
) -> None:
    """Print the timings (best of ``repeat``), then the kept pool on :data:`GRID_480` (``kept_rounds`` interleaved
    rounds; 0: not measured); raise RuntimeError if a parallel table differs from the serial one."""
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
    if kept_rounds > 0:
        print()
        print("\n".join(kept_pool_lines(kept_pool_rounds(q, GRID_480, rtol, kept_rounds))))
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


def _per_child_cpu() -> dict[int, float]:
    """pid -> CPU seconds (user + system) so far of each live child process of this one (Linux /proc; none
    elsewhere)."""
    out = {}
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    for p in multiprocessing.active_children():
        try:
            with open(f"/proc/{p.pid}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[p.pid] = (int(fields[11]) + int(fields[12])) / tick
    return out


def _machine_busy() -> float:
    """CPU seconds the whole machine has been busy (all CPUs, Linux /proc/stat; NaN elsewhere)."""
    try:
        with open("/proc/stat") as fh:
            fields = [int(x) for x in fh.readline().split()[1:9]]
    except (OSError, ValueError):
        return float("nan")
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    return (sum(fields) - fields[3] - fields[4]) / tick  # all but idle and iowait


def kept_pool_rounds(
    quantity: str = "total", grid: Any = None, rtol: float = 1e-8, rounds: int = 5, workers: int = 2
) -> dict[str, Any]:
    """Serial against ``workers`` processes on the kept pool, ``rounds`` interleaved rounds (after one untimed
    serial call and the pool's first call, timed apart); raises RuntimeError if a table differs from the serial one.

    Each measurement records its wall time, the CPU time of this side (this process; the pool's workers from
    /proc, and this process) and the cores the rest of the machine used meanwhile (``others``: its busy CPU time
    from /proc/stat, less ours, over the wall time).
    """
    grid = GRID_480 if grid is None else grid
    load0 = os.getloadavg()
    ref = sweep(quantity, grid, workers=1, rtol=rtol, progress=False)  # kernels loaded here
    close_pool()
    t0 = time.perf_counter()
    first = sweep(quantity, grid, workers=workers, rtol=rtol, progress=False)
    t_first = time.perf_counter() - t0
    if first.rows != ref.rows:
        raise RuntimeError("sweep benchmark: expected the pool's table identical to the serial one, got a difference")
    serial, pool = [], []
    for _ in range(max(1, rounds)):
        m0, c0, t0 = _machine_busy(), time.process_time(), time.perf_counter()
        a = sweep(quantity, grid, workers=1, rtol=rtol, progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        serial.append({"wall": wall, "cpu": cpu, "others": (_machine_busy() - m0 - cpu) / wall})
        w0, m0, c0, t0 = _per_child_cpu(), _machine_busy(), time.process_time(), time.perf_counter()
        b = sweep(quantity, grid, workers=workers, rtol=rtol, progress=False)
        wall, parent = time.perf_counter() - t0, time.process_time() - c0
        busy, w1 = _machine_busy() - m0, _per_child_cpu()
        per_worker = sorted(w1[k] - w0.get(k, 0.0) for k in w1)
        others = (busy - parent - sum(per_worker)) / wall
        pool.append({"wall": wall, "parent": parent, "workers": per_worker, "others": others})
        if a.rows != ref.rows or b.rows != ref.rows:
            raise RuntimeError("sweep benchmark: expected every table identical to the serial one, got a difference")
    return {
        "quantity": quantity,
        "rtol": rtol,
        "points": len(ref),
        "workers": workers,
        "rounds": rounds,
        "serial": serial,
        "pool": pool,
        "first": t_first,
        "load": (load0, os.getloadavg()),
    }


def kept_pool_lines(m: dict[str, Any], quiet: float = 0.25) -> list[str]:
    """The kept-pool measurement in words: best walls, their ratio, the ideal, the CPU each side got, and the
    rounds in which the rest of the machine used less than ``quiet`` cores during both halves."""
    ser = min(m["serial"], key=lambda r: r["wall"])
    par = min(m["pool"], key=lambda r: r["wall"])
    s_wall, s_cpu, p_wall = ser["wall"], ser["cpu"], par["wall"]
    w_cpu = sum(par["workers"])
    busiest = max(par["workers"]) if par["workers"] else float("nan")
    paired = sorted(a["wall"] / b["wall"] for a, b in zip(m["serial"], m["pool"]))
    calm = [
        a["wall"] / b["wall"] for a, b in zip(m["serial"], m["pool"]) if a["others"] < quiet and b["others"] < quiet
    ]
    n, w = m["points"], m["workers"]
    lines = [
        f"kept pool: {n} points, {m['quantity']!r} rtol={m['rtol']:g}, best of {m['rounds']} interleaved rounds; "
        f"load average {m['load'][0][0]:.2f} -> {m['load'][1][0]:.2f} on {os.cpu_count()} CPUs",
        f"  serial (in-process)    : {s_wall:7.3f} s  ({1e3 * s_wall / n:.2f} ms/point; CPU {s_cpu:.3f} s = "
        f"{s_cpu / s_wall:.2f} cores; the rest of the machine {ser['others']:.2f} cores)",
        f"  {w} workers, pool kept  : {p_wall:7.3f} s  speed-up {s_wall / p_wall:.2f}x  (identical: yes)",
        f"  ideal (serial / {w})     : {s_wall / w:7.3f} s  speed-up {w:.2f}x",
        f"  same-round ratios: best {paired[-1]:.2f}x, median {paired[len(paired) // 2]:.2f}x",
        f"  best pool round: workers' CPU {' + '.join(f'{c:.3f}' for c in par['workers'])} s over {p_wall:.3f} s "
        f"(= {w_cpu / p_wall:.2f} cores; the rest of the machine {par['others']:.2f} cores), planning/collecting "
        f"process {par['parent']:.3f} s; pool CPU / serial CPU {(w_cpu + par['parent']) / s_cpu:.2f}; on {w} free "
        f"cores the pool would take about its busiest worker's CPU: serial CPU / that = {s_cpu / busiest:.2f}x",
        "  rounds (serial, pool) [s] (others' cores): "
        + ", ".join(
            f"({a['wall']:.2f}, {b['wall']:.2f}) ({a['others']:.1f}, {b['others']:.1f})"
            for a, b in zip(m["serial"], m["pool"])
        ),
        f"  first call on a new pool: {m['first']:7.3f} s  (spawn, imports, kernel load in each worker)",
    ]
    if calm:
        calm.sort()
        lines.insert(
            5,
            f"  quiet rounds (the rest of the machine < {quiet:g} cores in both halves): {len(calm)} of "
            f"{len(paired)}, ratio best {calm[-1]:.2f}x, median {calm[len(calm) // 2]:.2f}x",
        )
    else:
        lines.insert(5, f"  quiet rounds (the rest of the machine < {quiet:g} cores in both halves): none")
    return lines
