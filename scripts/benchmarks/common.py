"""What every benchmark shares: the run's sizes, timers, agreement metrics, fresh-process runners, markdown.

>>> print("\\n".join(table(("a", "b"), [[1, "x"]])))
| a | b |
|---|---|
| 1 | x |
<BLANKLINE>
>>> fmt_ratio(2.345), fmt_ratio(250.0), fmt_ratio(None)
('2.35x', '250x', 'n/a')
>>> round(fit_exponent([1.0, 10.0, 100.0], [2.0, 20.0, 200.0]), 12)
1.0
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "Config",
    "make_config",
    "Check",
    "Report",
    "table",
    "fmt_ratio",
    "reached",
    "fit_exponent",
    "timed",
    "best_time",
    "best_of_interleaved",
    "time_budget",
    "max_rel_diff",
    "rel1d",
    "fresh_cache_env",
    "run_python",
    "SCRIPTS_DIR",
    "child_import",
    "render_document",
    "splice_section",
]


# --------------------------------------------------------------------------- the run
@dataclass(frozen=True)
class Config:
    """Sizes of one run of the full benchmark (``--quick`` shrinks them)."""

    quick: bool
    repeats: int
    seed: int
    sizes: tuple[int, ...]
    nocse_budget: float
    hs: tuple[float, ...]
    rtols: tuple[float, ...]
    rtol_ladder: tuple[float, ...]
    epsrels: tuple[float, ...]
    grids: tuple[int, ...]
    h_counts: tuple[int, ...]
    scaling_rtol: float
    grid_sides: tuple[int, ...]
    rss_n: int
    rss_methods: tuple[str, ...]
    profile_n: int
    #: False when the in-process sections run in a kernel cache the caller gave (``--cache``), which may
    #: hold compiled kernels already: the rows of first calls say so.
    fresh_cache: bool = True


def make_config(quick: bool, repeats: int | None, seed: int) -> Config:
    """The sizes of a full run, or of a quick one (small sizes, 1 repeat); ``repeats`` overrides the default."""
    if quick:
        return Config(
            True,
            repeats or 1,
            seed,
            (10_000, 100_000),
            1.0,
            (0.1,),
            (1e-4, 1e-8, 1e-12),
            (1e-6, 1e-7),
            (1e-4,),
            (50, 200),
            (10, 30, 100),
            1e-4,
            (32, 100, 316),
            1_000_000,
            ("numba1", "symengine"),
            20_000,
        )
    return Config(
        False,
        repeats or 5,
        seed,
        (10_000, 100_000, 1_000_000),
        4.0,
        (0.1, 1e-4),
        tuple(10.0**-k for k in range(4, 13)),
        (1e-5, 1e-6, 1e-7),
        (1e-4, 1e-8, 1e-12),
        (50, 100, 200, 400, 800, 1600),
        (10, 100, 1000, 10_000),
        1e-6,
        (32, 100, 316, 1000),
        1_000_000,
        ("numba1", "lambdify_cse", "symengine"),
        100_000,
    )


@dataclass
class Check:
    """One cross-check between methods: passed if ``value <= tol``."""

    label: str
    value: float
    tol: float

    @property
    def ok(self) -> bool:
        return bool(self.value <= self.tol)


@dataclass
class Report:
    """What the sections produce: markdown lines, checks and the numbers later sections and the targets need."""

    lines: list[str] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)
    values: dict[str, Any] = field(default_factory=dict)

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def check(self, label: str, value: float, tol: float) -> None:
        self.checks.append(Check(label, float(value), tol))


# --------------------------------------------------------------------------- markdown
def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """A markdown table (cells already formatted), followed by a blank line."""
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out + [""]


def splice_section(document: str | None, section: Sequence[str], before: str = "## Cross-checks") -> str:
    """``document`` with the section whose heading is ``section[0]`` replaced by ``section`` (up to the next
    ``## `` heading), or inserted before the line ``before`` (appended if there is none); a new document if None.

    >>> splice_section("# T\\n\\n## 7. A\\n\\nold\\n\\n## Cross-checks\\n", ["## 7. A", "", "new", ""])
    '# T\\n\\n## 7. A\\n\\nnew\\n\\n## Cross-checks\\n'
    """
    lines = [] if document is None else document.splitlines()
    new = list(section)
    if section[0] in lines:
        i = lines.index(section[0])
        j = next((k for k in range(i + 1, len(lines)) if lines[k].startswith("## ")), len(lines))
        lines[i:j] = new
    elif before in lines:
        i = lines.index(before)
        lines[i:i] = new
    else:
        lines += ([""] if lines and lines[-1] else []) + new
    return "\n".join(lines).rstrip("\n") + "\n"


def fmt_ratio(x: float | None) -> str:
    """``2.35x`` below 100, ``250x`` above, ``n/a`` for None or non-finite."""
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.2f}x" if x < 100 else f"{x:.0f}x"


def reached(ok: bool | None) -> str:
    return "n/a" if ok is None else "**reached**" if ok else "**not reached**"


def render_document(cfg: Config, rep: Report, machine: list[str], wall: float, load1: float) -> str:
    """docs/benchmarks.md: the header, the machine table, the sections' lines, the cross-checks."""
    checks = [[c.label, f"{c.value:.1e}", f"{c.tol:.0e}", "ok" if c.ok else "**FAILED**"] for c in rep.checks]
    head = [
        "# Benchmarks: goursat_sym against what users would otherwise write",
        "",
        "Written by `python scripts/bench.py" + (" --quick" if cfg.quick else "") + "`; every number below "
        "was measured in that one run on the machine described here, and every ratio is formed from numbers "
        "of the same run. Timings are wall-clock (`time.perf_counter`), single-threaded unless a column says "
        "otherwise. The machine has 2 cores and may have been busy: ratios between methods measured in "
        "interleaved rounds are more reliable than absolute times.",
        "",
        "## Machine",
        "",
        *machine,
    ]
    tail = [
        "## Cross-checks",
        "",
        "Every method's results are compared with the others; the script exits with status 1 if one fails.",
        "",
        *table(("check", "value", "tolerance", "status"), checks),
        f"Total run time {wall:.0f} s; load average at the end {load1:.2f}.",
        "",
    ]
    return "\n".join(head + rep.lines + tail)


# --------------------------------------------------------------------------- fits and metrics
def fit_exponent(x: Sequence[float], y: Sequence[float]) -> float:
    """Slope of log y against log x (``numpy.polyfit``, degree 1)."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def max_rel_diff(a: Any, ref: Any) -> float:
    """max over outputs (columns) of max|a - ref| / max|ref|; a shape mismatch or a NaN anywhere gives inf.

    >>> max_rel_diff(np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[1.0, 2.0], [3.0, 5.0]]))
    0.2
    """
    a, ref = np.asarray(a, dtype=np.float64), np.asarray(ref, dtype=np.float64)
    if a.shape != ref.shape or not (np.all(np.isfinite(a)) and np.all(np.isfinite(ref))):
        return float("inf")
    scale = np.abs(ref).max(axis=0)
    scale[scale == 0] = 1.0
    return float((np.abs(a - ref).max(axis=0) / scale).max())


def rel1d(a: Any, ref: Any) -> float:
    """:func:`max_rel_diff` for one output: max|a - ref| / max|ref|."""
    return max_rel_diff(np.asarray(a, float)[:, None], np.asarray(ref, float)[:, None])


# --------------------------------------------------------------------------- timers
def timed(fn: Callable[[], Any]) -> float:
    """Seconds of one call."""
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def best_time(fn: Callable[[], Any], repeats: int = 3) -> tuple[float, Any]:
    """Best of ``repeats`` calls (at least one) and the last result."""
    best, val = math.inf, None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        val = fn()
        best = min(best, time.perf_counter() - t0)
    return best, val


def best_of_interleaved(fns: Mapping[Any, Callable[[], Any]], repeats: int) -> dict[Any, tuple[float, Any]]:
    """Best wall time of each callable and its last result.

    One warm-up call each, then ``repeats`` rounds calling every callable once
    per round, so that all methods see the same machine load (the ratios are
    what matters).
    """
    results = {k: fn() for k, fn in fns.items()}
    best = dict.fromkeys(fns, math.inf)
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            results[k] = fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return {k: (best[k], results[k]) for k in fns}


def time_budget(fn: Callable[[], Any], repeats: int, budget: float) -> tuple[float, Any]:
    """Best of up to ``repeats`` calls, stopping once ``budget`` seconds are spent (at least one call)."""
    best, out, spent, k = math.inf, None, 0.0, 0
    while k < max(1, repeats) and (k == 0 or spent < budget):
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        best, spent, k = min(best, dt), spent + dt, k + 1
    return best, out


# --------------------------------------------------------------------------- fresh processes
def fresh_cache_env(cache: str | os.PathLike[str], **extra: str) -> dict[str, str]:
    """This process's environment with ``GOURSAT_SYM_CACHE=cache`` and Numba's cache in its ``numba/`` folder."""
    env = dict(os.environ, GOURSAT_SYM_CACHE=str(cache), **extra)
    env.pop("NUMBA_CACHE_DIR", None)  # Numba's cache in <cache>/numba/ (runtime.jitcache)
    env.pop("NUMBA_DISABLE_JIT", None)
    return env


#: The folder holding this package (``scripts/``): a child process puts it on ``sys.path`` to import ``benchmarks``.
SCRIPTS_DIR = Path(__file__).resolve().parents[1]


def child_import(module: str, name: str) -> str:
    """The first lines of a ``python -c`` child that calls ``benchmarks.<module>.<name>`` (not an installed package).

    >>> "from benchmarks.memory import child_rss" in child_import("memory", "child_rss")
    True
    """
    return f"import sys\nsys.path.insert(0, {str(SCRIPTS_DIR)!r})\nfrom benchmarks.{module} import {name}\n"


def run_python(
    code: str,
    *args: str,
    env: Mapping[str, str] | None = None,
    what: str = "benchmark",
    cwd: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """Run ``python -c code args`` in a fresh interpreter and parse the JSON object on its last stdout line.

    The parent-measured wall time of the process (start to exit) is added as ``"wall"``, and the
    launch time (``time.time()`` just before the start, for marks the child takes) as ``"launched"``.
    A non-zero exit raises :class:`RuntimeError` with the child's stderr.
    """
    launched = time.time()
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", code, *args],
        env=None if env is None else dict(env),
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{what} subprocess: expected exit status 0, got {proc.returncode}:\n{proc.stderr}")
    lines = proc.stdout.strip().splitlines()
    if not lines:
        raise RuntimeError(f"{what} subprocess: expected a JSON line on stdout, got none:\n{proc.stderr}")
    out = json.loads(lines[-1])
    out["wall"] = wall
    out["launched"] = launched
    return out
