"""A sweep's first and second call in a new process: serial against the persistent pool of local processes.

Each measurement is a new interpreter (:data:`~.start_children.SWEEP_CHILD`)
that calls :func:`goursat_sym.app.sweep.sweep` twice on the 40-point grid of
:data:`.sweep_workers.GRID` (8 shells x 5 h fractions), with ``workers=1`` (in
the process) or ``workers=2``.  The first call pays the start: the imports and
kernel load of this process (serial) or the pool's start, its workers' imports
and warm-up (processes); the second call finds everything loaded (serial) or
the pool running.  With 2 workers the child then closes the pool and times a
new one until both workers answered: the workers' start.  Every table is
compared with the serial one by its CSV text (SHA-256).
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from typing import Any

from .common import Report, fmt_ratio, run_python, table
from .start_children import SWEEP_CHILD
from .sweep_workers import GRID

__all__ = ["measure_sweep_calls", "speedups", "sweep_lines"]


def measure_sweep_calls(
    quantities: Sequence[str], runs: int, env: dict[str, str], workers: int = 2, cwd: str | None = None
) -> dict[str, Any]:
    """quantity -> {"serial": [...], "pool": [...]} (each run's child output), the runs interleaved.

    One untimed serial run per quantity first fills the cache of ``env`` (a stale built-in module is
    regenerated there; Numba's cache of the families the quantity uses), so every timed run starts alike.
    """
    out: dict[str, Any] = {}
    for q in quantities:
        run_python(SWEEP_CHILD, json.dumps([q, 1, GRID]), env=env, cwd=cwd, what=f"sweep {q} warm-up")
        res: dict[str, list[dict[str, Any]]] = {"serial": [], "pool": []}
        for _ in range(runs):
            for kind, w in (("serial", 1), ("pool", workers)):
                res[kind].append(
                    run_python(SWEEP_CHILD, json.dumps([q, w, GRID]), env=env, cwd=cwd, what=f"sweep {q} workers={w}")
                )
        out[q] = res
    return out


def _median(runs: list[dict[str, Any]], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def speedups(measured: dict[str, Any]) -> dict[str, dict[str, float]]:
    """quantity -> {"first": serial / pool, "second": ...} from the medians."""
    return {
        q: {k: _median(r["serial"], k) / _median(r["pool"], k) for k in ("first", "second")}
        for q, r in measured.items()
    }


def sweep_lines(measured: dict[str, Any], runs: int, workers: int, rep: Report) -> list[str]:
    """The subsection: the table of calls, the workers' start, and the identity check (added to ``rep``)."""
    n_points = 1
    for values in GRID.values():
        n_points *= len(values)
    rows = []
    identical = True
    for q, r in measured.items():
        ref = r["serial"][0]["sha256"]
        same = all(x["sha256"] == ref for x in r["serial"] + r["pool"])
        identical &= same
        for k, label in (("first", "first call (new process)"), ("second", "second call")):
            s, p = _median(r["serial"], k), _median(r["pool"], k)
            rows.append([f"`{q}`", label, f"{s:.3f}", f"{p:.3f}", fmt_ratio(s / p), "yes" if same else "**NO**"])
    rep.check(
        "start-up: sweep tables on local processes identical to serial (1 = not so)", 0.0 if identical else 1.0, 0.0
    )
    ready = [x["worker_ready"] for r in measured.values() for x in r["pool"] if "worker_ready" in x]
    worker_sympy = any(x.get("worker_sympy") for r in measured.values() for x in r["pool"])
    parent_sympy = any(x["parent_modules"]["sympy"] for r in measured.values() for x in r["pool"])
    first = statistics.median(t[0] for t in ready) if ready else float("nan")
    last = statistics.median(t[-1] for t in ready) if ready else float("nan")
    return [
        "### Sweeps: serial against local processes",
        "",
        f"`sweep(q, grid, workers=1)` against `workers={workers}` on the {n_points}-point grid of "
        "`scripts/bench_sweep.py` (R1 x d x h_frac = 4 x 2 x 5, 8 shells; default tasks: whole shells, guided), "
        f"each call timed in a new process (medians of {runs}; serial and pool runs interleaved, after one untimed "
        "run that fills the kernel cache). The first call "
        "pays the start (serial: this process's imports and kernel load; processes: the pool's start, its "
        "workers' imports and warm-up); the second call reuses them (the pool outlives the call).",
        "",
        *table(("quantity", "call", "serial [s]", f"{workers} processes [s]", "speed-up", "identical to serial"), rows),
        f"Workers' start (a new pool after the two calls, `local_pool({workers})`, until each worker answered a "
        f"no-op task: spawn, imports, warm-up `Banana(...)`): first worker {first:.2f} s, last {last:.2f} s "
        f"(medians). Workers import SymPy: {'yes' if worker_sympy else 'no'}; the planning and collecting "
        f"process imports SymPy: {'yes' if parent_sympy else 'no'}.",
        "",
    ]
