"""Section 3: cold start, a new process to the first energy with no kernel cache, a warm one, and the built-in."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from goursat_sym.codegen import generated_dir

from .cases import SURFACE_ARGS
from .common import Config, Report, fresh_cache_env, run_python, table, timed

__all__ = ["START_KEYS", "run_start_child", "section_start"]

# Runs in a fresh interpreter: times each import and stage up to the second energy; prints one JSON line.
_START_CHILD = r"""
import json, sys, time
t = [time.perf_counter()]
import numpy
t.append(time.perf_counter())
import scipy.optimize
t.append(time.perf_counter())
import scipy.integrate, scipy.fft
t.append(time.perf_counter())
import sympy
t.append(time.perf_counter())
import numba
t.append(time.perf_counter())
from goursat_sym.model.families import banana_surface
from goursat_sym.model.loading import load_module
t.append(time.perf_counter())
args, mode, h, rtol = json.loads(sys.argv[1])
s0 = banana_surface(*args)
t.append(time.perf_counter())
# "user": the module from GOURSAT_SYM_CACHE (generated there if missing); "builtin": generated/ as shipped
mod = load_module(s0.expression_set, builtin=False) if mode == "user" else s0.kernels.module
t.append(time.perf_counter())
s = banana_surface(*args, folds=(s0.tangency_points()[1],))
assert s.kernels.module is mod
t.append(time.perf_counter())
e1 = s.total_energy(h, rtol=rtol)
t.append(time.perf_counter())
e2 = s.total_energy(h, rtol=rtol)
t.append(time.perf_counter())
hits = misses = 0
for name in dir(mod):
    st = getattr(getattr(mod, name), "stats", None)
    if st is not None and hasattr(st, "cache_hits"):
        hits += sum(st.cache_hits.values()); misses += sum(st.cache_misses.values())
d = [b - a for a, b in zip(t[:-1], t[1:])]
keys = ["numpy", "scipy_optimize", "scipy_integrate", "sympy", "numba", "goursat_sym", "surface", "module",
        "structure", "first_energy", "second_energy"]
print(json.dumps(dict(zip(keys, d)) | {"file": mod.__file__, "hits": hits, "misses": misses, "energy": e1}))
"""

#: The stages the child times, in order.
START_KEYS = (
    "numpy",
    "scipy_optimize",
    "scipy_integrate",
    "sympy",
    "numba",
    "goursat_sym",
    "surface",
    "module",
    "structure",
    "first_energy",
    "second_energy",
)


def run_start_child(mode: str, cache: str, h: float, rtol: float) -> dict[str, Any]:
    """One fresh process ("user": the module from ``cache``; "builtin": as shipped); its stage times and wall."""
    return run_python(
        _START_CHILD, json.dumps([SURFACE_ARGS, mode, h, rtol]), env=fresh_cache_env(cache), what=f"cold-start ({mode})"
    )


def _where(path: str) -> str:
    p = Path(path).resolve()
    builtin = generated_dir()
    return f"`generated/{p.relative_to(builtin)}`" if p.is_relative_to(builtin) else "temporary cache dir"


def section_start(cfg: Config, rep: Report, tmp: str) -> None:
    h, rtol = 0.1, 1e-8
    cache = tempfile.mkdtemp(prefix="cold_", dir=tmp)
    cold = run_start_child("user", cache, h, rtol)
    warm = run_start_child("user", cache, h, rtol)
    builtin = run_start_child("builtin", tempfile.mkdtemp(prefix="empty_", dir=tmp), h, rtol)
    runs = {"(a) no cache": cold, "(b) warm cache": warm, "(c) built-in, as shipped": builtin}
    bare = min(timed(lambda: subprocess.run([sys.executable, "-c", "pass"], check=True)) for _ in range(3))
    rep.values["start"] = runs
    rep.values["bare_python"] = bare
    # Since the warm path finds built-in modules from their text key, (a) may load generated/ itself (no
    # generation, no Numba misses); the cold user-surface rows of the start-up section measure generation.
    from_builtin = Path(cold["file"]).resolve().is_relative_to(generated_dir())
    if not from_builtin and not (cold["misses"] > 0 and warm["misses"] == 0 and warm["hits"] > 0):
        rep.check("cold start: expected Numba cache misses in (a) and only hits in (b) (1 = not so)", 1.0, 0.0)
    e = [r["energy"] for r in runs.values()]
    rep.check("cold start: the three processes' first energies agree (relative)", (max(e) - min(e)) / abs(e[0]), 1e-14)
    labels = [
        "import numpy",
        "import scipy.optimize (with scipy.linalg)",
        "import scipy.integrate, scipy.fft (rest)",
        "import sympy",
        "import numba",
        "import goursat_sym",
        "banana_surface(...)",
        "load_module (a: derive + CSE + print + write; all: import + hash check)",
        "folded surface (tangency points: profile kernel)",
        "first total_energy (compile or cache load + run)",
        "second total_energy (run only)",
    ]
    rows = [[lab] + [f"{r[k]:.2f}" for r in runs.values()] for k, lab in zip(START_KEYS, labels)]
    rows.append(["Numba cache hits / misses"] + [f"{r['hits']} / {r['misses']}" for r in runs.values()])
    rows.append(["module loaded from"] + [_where(r["file"]) for r in runs.values()])
    rows.append(["**process wall time** (interpreter start to exit)"] + [f"**{r['wall']:.2f}**" for r in runs.values()])
    rep.add(
        "## 3. Cold start",
        "",
        f"A new process computes `total_energy(h={h}, rtol={rtol:g})` of the folded banana and exits; seconds "
        "per stage, timed inside the process, and the process wall time measured by the parent.",
        "",
        "* **(a) no cache**: `GOURSAT_SYM_CACHE` is a new empty temporary directory and the process loads "
        "the banana kernels with `load_module(es, builtin=False)`, the path of a user-defined surface: "
        "the module is derived (SymPy jets and geometry), CSE'd, printed and written there, imported, and "
        "Numba compiles every family the energy uses, writing its cache to `numba/` there. "
        "Not cold: Python's own bytecode caches and the OS file cache (the packages were imported before).",
        "* **(b) warm cache**: the same directory again: the module's hash is checked and Numba loads the "
        "machine code from its cache.",
        "* **(c) built-in**: `banana_surface(...)` as a user gets it: `generated/banana.py` and the Numba cache "
        "in the kernel cache's `numba/` (warm: this run's own section 2 used it).",
        "",
        *table(("stage [s]", *runs), rows),
        f"For scale: a bare `python -c pass` takes {bare:.2f} s (interpreter start and exit, site packages).",
        "",
    )
