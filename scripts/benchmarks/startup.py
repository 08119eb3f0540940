"""Section 7: start-up against its targets; each row a whole-process median, per stage where the process reports it.

Every row runs new interpreters (:mod:`.start_children`): one warm-up, then
``runs`` timed ones, a bare ``python -c pass`` after each (its median is shown
beside the row: interpreter start and exit under the same load).  Cold rows get
a new empty ``GOURSAT_SYM_CACHE`` per run, and the user surface a new random
constant (a cache key nobody has seen); warm rows share one cache that their
warm-up filled.  A child marks ``time.time()`` after each stage and the parent
knows the launch time, so the stages add up to the process's life:
interpreter start (launch to the child's first statement), the child's own
stages, and exit (last mark to the end of the process).

``python scripts/bench.py --only start`` measures this section alone and
splices it into docs/benchmarks.md (:func:`benchmarks.run_only`).
"""

from __future__ import annotations

import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from .common import Config, Report, fresh_cache_env, run_python, table, timed
from .start_children import BANANA_CHILD, CLI_CHILD, USER_CHILD, readme_script
from .sweep_calls import measure_sweep_calls, speedups, sweep_lines

__all__ = ["HEADING", "StartConfig", "start_config", "section_startup"]

HEADING = "## 7. Start-up"
README = Path(__file__).resolve().parents[2] / "README.md"


@dataclass(frozen=True)
class StartConfig:
    """Runs per row (after ``warmup`` runs), sweep runs per configuration, and the swept quantities."""

    runs: int = 5
    warmup: int = 1
    sweep_runs: int = 3
    sweep_quantities: tuple[str, ...] = ("opening", "total")


def start_config(quick: bool) -> StartConfig:
    """The full section (5 runs after a warm-up, sweeps medians of 3) or a tiny one (1 run, 1 sweep quantity)."""
    return StartConfig(1, 0, 1, ("opening",)) if quick else StartConfig()


@dataclass
class Row:
    """One measured row: the median against its target."""

    what: str
    target: str
    limit: float
    value: float | None
    unit: str = "s"
    bare: float | None = None
    runs: int = 0
    stages: dict[str, float] = field(default_factory=dict)
    modules: dict[str, bool] | None = None
    note: str = ""

    @property
    def met(self) -> bool | None:
        if self.value is None:
            return None
        return self.value >= self.limit if self.unit == "x" else self.value <= self.limit


def _stages(res: dict[str, Any]) -> dict[str, float]:
    """Seconds per stage from a child's marks: interpreter start, each mark, exit."""
    marks = res["marks"]
    out = {"interpreter start": marks[0][1] - res["launched"]}
    for (_, t0), (label, t1) in zip(marks[:-1], marks[1:]):
        out[label] = t1 - t0
    out["exit"] = res["launched"] + res["wall"] - marks[-1][1]
    return out


def _to_mark(res: dict[str, Any], label: str) -> float:
    """Seconds from the launch of the process to the mark ``label``."""
    return next(t for name, t in res["marks"] if name == label) - res["launched"]


def _bare() -> float:
    return timed(lambda: subprocess.run([sys.executable, "-c", "pass"], check=True, capture_output=True))


def _series(
    cfg: StartConfig,
    code: str,
    args: Callable[[int], list[str]],
    env: Callable[[int], dict[str, str]],
    cwd: str,
    what: str,
    warmup: int | None = None,
) -> tuple[list[dict[str, Any]], list[float]]:
    """The timed runs' child outputs and the bare interpreter's times beside them (warm-up runs dropped)."""
    n_warm = cfg.warmup if warmup is None else warmup
    results, bare = [], []
    for i in range(n_warm + cfg.runs):
        res = run_python(code, *args(i), env=env(i), cwd=cwd, what=what)
        b = _bare()
        if i >= n_warm:
            results.append(res)
            bare.append(b)
    return results, bare


def _row(
    what: str,
    target: str,
    limit: float,
    results: list[dict[str, Any]],
    bare: list[float],
    value: Callable[[dict[str, Any]], float],
    note: str = "",
) -> Row:
    per_stage: dict[str, list[float]] = {}
    for r in results:
        for k, t in _stages(r).items():
            per_stage.setdefault(k, []).append(t)
    modules = {k: any(r["modules"][k] for r in results) for k in results[0]["modules"]}
    return Row(
        what,
        target,
        limit,
        statistics.median(value(r) for r in results),
        bare=statistics.median(bare),
        runs=len(results),
        stages={k: statistics.median(v) for k, v in per_stage.items()},
        modules=modules,
        note=note,
    )


def _wall(r: dict[str, Any]) -> float:
    return r["wall"]


#: (what, target text, limit, the value of one run, note): the rows one series of processes gives.
RowSpec = tuple[str, str, float, Callable[[dict[str, Any]], float], str]


def measure_rows(cfg: StartConfig, tmp: str) -> tuple[list[Row], dict[str, Any]]:
    """Every row but the sweep's, and the raw results the text needs (``raw["failures"]``: rows whose processes
    failed; they are kept as rows without a value, so the section still shows the others)."""
    rng = random.Random()
    warm_cache = tempfile.mkdtemp(prefix="warm_", dir=tmp)
    rows: list[Row] = []
    raw: dict[str, Any] = {"failures": [], "banana_energies": []}

    def fresh(i: int) -> dict[str, str]:
        return fresh_cache_env(tempfile.mkdtemp(prefix="cold_", dir=tmp))

    def warm(i: int) -> dict[str, str]:
        return fresh_cache_env(warm_cache)

    def cli(*argv: str) -> Callable[[int], list[str]]:
        return lambda i: [json.dumps(list(argv))]

    def series(
        specs: list[RowSpec],
        code: str,
        args: Callable[[int], list[str]],
        env: Callable[[int], dict[str, str]],
        what: str,
        warmup: int | None = None,
    ) -> list[dict[str, Any]]:
        try:
            res, bare = _series(cfg, code, args, env, tmp, what, warmup)
        except RuntimeError as e:
            last = [line for line in str(e).splitlines() if line.strip()][-1][:200]
            raw["failures"].append(f"{what}: {last}")
            rows.extend(Row(w, t, lim, None, note=f"failed: {last}") for w, t, lim, _, _ in specs)
            return []
        rows.extend(_row(w, t, lim, res, bare, value, note) for w, t, lim, value, note in specs)
        return res

    for argv in (["--help"], ["energy", "--help"]):
        series(
            [(f"`goursat-sym {' '.join(argv)}`", "<= 0.3 s", 0.3, _wall, "")], CLI_CHILD, cli(*argv), warm, "cli help"
        )
    series(
        [
            (
                "`goursat-sym energy --h 0.1 --rtol 1e-8` (built-in quickstart scene), warm cache",
                "<= 1.0 s",
                1.0,
                _wall,
                "",
            )
        ],
        CLI_CHILD,
        cli("energy", "--h", "0.1", "--rtol", "1e-8"),
        warm,
        "cli energy",
        warmup=max(1, cfg.warmup),
    )
    res = series(
        [
            (
                "new process to the first `total_energy` of a built-in banana, warm",
                "<= 1.0 s",
                1.0,
                lambda r: _to_mark(r, "first total_energy"),
                "time from launch to the energy",
            )
        ],
        BANANA_CHILD,
        lambda i: [],
        warm,
        "banana",
        warmup=max(1, cfg.warmup),
    )
    raw["banana_energies"] = [r["energy"] for r in res]
    constants = [repr(round(2.0 + 0.2 * rng.random(), 12)) for _ in range(cfg.warmup + cfg.runs)]
    surface = "new user surface `U1 = c + cos(u)` (random c), one piece, one fold, empty cache"
    series(
        [
            (
                f"{surface}: new process to the first `points`",
                "<= 4 s",
                4.0,
                lambda r: _to_mark(r, "first points"),
                "time from launch to the points",
            ),
            (
                f"{surface}: new process to the first `total_energy` (after the points)",
                "<= 8 s",
                8.0,
                lambda r: _to_mark(r, "first total_energy"),
                "same processes; launch to the energy",
            ),
        ],
        USER_CHILD,
        lambda i: [constants[i]],
        fresh,
        "user surface",
    )
    readme = 'README "Ten lines" (its pycon block as a script), empty cache'
    if README.is_file():
        series(
            [(readme, "<= 12 s", 12.0, _wall, "")],
            readme_script(README.read_text(encoding="utf-8")),
            lambda i: [],
            fresh,
            "README",
        )
    else:
        rows.append(Row(readme, "<= 12 s", 12.0, None, note=f"no README at {README}"))
    series(
        [("`goursat-sym run shape_only`, empty cache", "<= 6 s", 6.0, _wall, "")],
        CLI_CHILD,
        lambda i: [json.dumps(["run", "shape_only", "--out", f"shape_only_{i}"])],
        fresh,
        "run shape_only",
    )
    return rows, raw


def _fmt_stages(stages: dict[str, float]) -> str:
    return "; ".join(f"{k} {v:.2f}" for k, v in stages.items()) if stages else "-"


def _fmt_modules(m: dict[str, bool] | None) -> str:
    if m is None:
        return "-"
    return " / ".join("yes" if m[k] else "no" for k in ("sympy", "scipy.optimize"))


def _met(ok: bool | None) -> str:
    return "n/a" if ok is None else "**yes**" if ok else "**no**"


def section_startup(cfg: Config, rep: Report, tmp: str, start: StartConfig | None = None) -> None:
    """Measure the section and add its lines (and checks) to ``rep``; ``start`` defaults to :func:`start_config`."""
    sc = start or start_config(cfg.quick)
    t0, load0 = time.perf_counter(), os.getloadavg()[0]
    rows, raw = measure_rows(sc, tmp)
    first_q = sc.sweep_quantities[0]
    sweep_row = f"`sweep` of 40 points (`{first_q}`) on 2 local processes vs serial, second call"
    try:
        sweeps = measure_sweep_calls(
            sc.sweep_quantities, sc.sweep_runs, fresh_cache_env(tempfile.mkdtemp(dir=tmp)), cwd=tmp
        )
    except RuntimeError as e:
        sweeps, last = None, [line for line in str(e).splitlines() if line.strip()][-1][:200]
        raw["failures"].append(f"sweep: {last}")
        rows.append(Row(sweep_row, ">= 1.6x", 1.6, None, unit="x", note=f"failed: {last}"))
    else:
        ratio = speedups(sweeps)
        others = ", ".join(
            f"`{q}` {ratio[q]['second']:.2f}x (first call {ratio[q]['first']:.2f}x)" for q in sc.sweep_quantities[1:]
        )
        rows.append(
            Row(
                sweep_row,
                ">= 1.6x",
                1.6,
                ratio[first_q]["second"],
                unit="x",
                runs=sc.sweep_runs,
                note=f"first call {ratio[first_q]['first']:.2f}x" + (f"; {others}" if others else ""),
            )
        )
    for failure in raw["failures"]:
        rep.check(f"start-up: processes exit with status 0 ({failure}) (1 = not so)", 1.0, 0.0)
    e = raw["banana_energies"]
    if e:
        rep.check("start-up: the banana processes' energies agree (relative)", (max(e) - min(e)) / abs(e[0]), 1e-14)
    wall = time.perf_counter() - t0
    cells = []
    for r in rows:
        value = "n/a" if r.value is None else f"{r.value:.2f}x" if r.unit == "x" else f"{r.value:.2f}"
        bare = "-" if r.bare is None else f"{r.bare:.2f}"
        cells.append(
            [
                r.what,
                r.target,
                value,
                bare,
                str(r.runs or "-"),
                _fmt_modules(r.modules),
                _met(r.met),
                _fmt_stages(r.stages) + (f" ({r.note})" if r.note else ""),
            ]
        )
    rep.values["startup"] = {"rows": [(r.what, r.value, r.limit, r.met) for r in rows], "failures": raw["failures"]}
    rep.add(
        HEADING,
        "",
        f"Measured {datetime.now().isoformat(timespec='seconds')} by `python scripts/bench.py"
        f"{' --only ' + rep.values['only'] if 'only' in rep.values else ''}{' --quick' if cfg.quick else ''}`, "
        f"in {wall:.0f} s; load average "
        f"{load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end (2 cores: other work on the machine "
        "slows every row).",
        "",
        f"Each row: new processes, {sc.warmup} warm-up run(s) (at least one for the warm rows) then the median "
        f"of {sc.runs}; `python -c pass` is run after each and its median shown beside the row. Cold rows: a "
        "new empty `GOURSAT_SYM_CACHE` per run; the user surface also gets a new random constant c in "
        "U1 = c + cos(u) (a cache key no run has seen). Warm rows: one cache filled by the warm-up. The CLI "
        "rows run what the console script runs (`from goursat_sym.app.cli import main; main(argv)`). "
        "Stages (median seconds, from `time.time()` marks in the child): interpreter start (launch to its first "
        "statement), the child's stages, exit (last mark to the process's end); `s.compiled` is where the kernel "
        "module is generated (derive, CSE, print, write) and imported, and Numba compiles each family on its "
        'first call. "SymPy / scipy.optimize": whether the process had imported them by its end.',
        "",
        *table(
            (
                "what",
                "target",
                "median [s]",
                "`python -c pass` [s]",
                "runs",
                "SymPy / scipy.optimize",
                "met?",
                "stages [s]",
            ),
            cells,
        ),
        *(sweep_lines(sweeps, sc.sweep_runs, 2, rep) if sweeps is not None else []),
    )
