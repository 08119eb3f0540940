"""What a scene costs to model: a shape-only scene beside a full one (same surface).

For each scene, in fresh subprocesses with a fresh ``GOURSAT_SYM_CACHE``:

1. generation: derive (SymPy, ``symbolic.expressions._generic``: every output of every
   family, shared), CSE + printing of the scene's families (``codegen.emit.module_source``),
   atomic write;
2. cold compile: import the module and call every kernel driver once (Numba compiles,
   ``cache=True`` writes its cache into the cache's ``numba/`` folder; ``GOURSAT_SYM_INTERPRET=0``,
   since a call on one point would otherwise run the driver's interpreted twin);
3. warm load: a third process loads the same kernels from Numba's cache.

Then the module's size, its Numba cache size and the kernel counts.  Built-in family
scenes (``[banana]``) use the committed ``generated/`` module with every family, so
only user-surface scenes are measured.
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from .common import child_import, fresh_cache_env, run_python

__all__ = ["measure", "run_scene_cost"]

_CHILD = child_import("scene_cost", "child") + "child(sys.argv[1], sys.argv[2])\n"


def _scene(name: str) -> Any:
    from goursat_sym.app.scene import builtin_scene, load_scene

    return load_scene(name) if name.endswith(".toml") or os.path.exists(name) else builtin_scene(name)


# --------------------------------------------------------------------------- child steps
def _generate(name: str) -> dict[str, Any]:
    import sympy as sp

    from goursat_sym.atomic import write_atomic
    from goursat_sym.codegen import cache_dir
    from goursat_sym.codegen.emit import module_source
    from goursat_sym.symbolic.expressions import _generic

    t0 = time.perf_counter()
    s = _scene(name).surface()
    es = s.expression_set
    t1 = time.perf_counter()
    # es.pieces hold SymPy expressions (ExpressionSet refuses strings): sympify only wraps numbers
    for z in sorted({bool(sp.sympify(p[2]) == 0) for p in es.pieces}):
        _generic(z)
    t2 = time.perf_counter()
    text = module_source(es)
    t3 = time.perf_counter()
    path = write_atomic(cache_dir() / f"{es.name}.py", text)
    t4 = time.perf_counter()
    return {
        "surface_s": t1 - t0,
        "derive_s": t2 - t1,
        "cse_print_s": t3 - t2,
        "write_s": t4 - t3,
        "generation_s": t4 - t1,
        "path": str(path),
        "families": list(es.families),
    }


def _kernel_calls(name: str) -> dict[str, Any]:
    """Call every driver of the module once; per-family wall times (compile on a cold Numba cache)."""
    import numpy as np

    from goursat_sym.kernelspec import FAMILIES, GRID_FAMILIES

    t0 = time.perf_counter()
    s = _scene(name).surface()
    k = s.kernels  # finds the module written by the generation step (hash checked)
    t_load = time.perf_counter() - t0
    a, b = s.u_range
    values = {"u": 0.5 * (a + b), "v": 0.5 * sum(s.v_range), "h": 0.1, "eps": 1.0, "tau": 1.0}
    pid = np.zeros(1, dtype=np.int64)
    times: dict[str, float] = {}
    for fam in k.families:
        args = [np.array([values[x]]) for x in FAMILIES[fam].args]
        t = time.perf_counter()
        out = k(fam, s.param_values, *args, pid=None if FAMILIES[fam].axis == "v" else pid)
        times[fam] = time.perf_counter() - t
        if not np.all(np.isfinite(out)):
            raise RuntimeError(f"scene {name}: expected finite {fam} outputs at the middle of the ranges, got {out}")
        if fam in GRID_FAMILIES:
            t = time.perf_counter()
            k.grid(fam, s.param_values, pid, args[0], args[1], 0.1, np.ones(1))
            times[fam + "_grid"] = time.perf_counter() - t
    return {"load_s": t_load, "calls_s": sum(times.values()), "per_family_s": times}


def child(step: str, name: str) -> None:
    """In a fresh process: run ``step`` ("generate" or "compile") for scene ``name``; print one JSON line."""
    out = _generate(name) if step == "generate" else _kernel_calls(name)
    print(json.dumps(out))


# --------------------------------------------------------------------------- parent
def _sizes(module: Path) -> dict[str, int]:
    text = module.read_text(encoding="utf-8")
    cache_files = [p for p in module.parent.glob(f"numba/*/{module.stem}.*") if p.suffix in (".nbi", ".nbc")]
    return {
        "module_bytes": module.stat().st_size,
        "module_lines": text.count("\n"),
        "njit_functions": text.count("@numba.njit"),
        "scalar_kernels": sum(1 for line in text.splitlines() if line.startswith("def _")),
        "numba_cache_bytes": sum(p.stat().st_size for p in cache_files),
    }


def measure(name: str) -> dict[str, Any]:
    """Generation, cold compile and warm load of scene ``name`` in three fresh processes sharing a new cache."""
    with tempfile.TemporaryDirectory(prefix="goursat_bench_") as d:
        env = fresh_cache_env(d, GOURSAT_SYM_INTERPRET="0")  # one point per driver: compiled, not interpreted
        steps = {}
        for key, step in (("generate", "generate"), ("cold", "compile"), ("warm", "compile")):
            steps[key] = run_python(_CHILD, step, name, env=env, what=f"scene cost: the {step} step of {name}")
            steps[key]["process_s"] = steps[key].pop("wall")
        sizes = _sizes(Path(steps["generate"]["path"]))
    return {**steps, "sizes": sizes}


def run_scene_cost(
    scenes: tuple[str, ...] = ("shape_only", "quickstart"), repeat: int = 1, as_json: bool = False
) -> dict[str, list[dict[str, Any]]]:
    """Measure each scene ``repeat`` times (fresh caches) and print a table of medians (or the raw JSON).

    Raises ValueError for a ``[banana]`` scene (its module is prebuilt).
    """
    from goursat_sym.app.scene import SurfaceSpec

    for name in scenes:
        if not isinstance(_scene(name).spec, SurfaceSpec):
            raise ValueError(
                f"scene cost: expected user-surface scenes, got {name}, a [banana] scene (prebuilt "
                "module). Give a scene with a [surface] table."
            )
    results = {name: [measure(name) for _ in range(repeat)] for name in scenes}
    if as_json:
        print(json.dumps(results, indent=2))
        return results
    _print_table(results, scenes, repeat)
    return results


def _print_table(results: dict[str, list[dict[str, Any]]], scenes: tuple[str, ...], repeat: int) -> None:
    def med(name: str, *path: str) -> float:
        vals = []
        for r in results[name]:
            x: Any = r
            for p in path:
                x = x[p]
            vals.append(x)
        return statistics.median(vals)

    def first(n: str, key: str) -> Any:
        return results[n][0]["sizes"][key]

    rows = [
        ("families", lambda n: str(len(results[n][0]["generate"]["families"]))),
        ("derive, SymPy (s)", lambda n: f"{med(n, 'generate', 'derive_s'):.2f}"),
        ("CSE + print (s)", lambda n: f"{med(n, 'generate', 'cse_print_s'):.2f}"),
        ("write (ms)", lambda n: f"{1e3 * med(n, 'generate', 'write_s'):.1f}"),
        ("generation total (s)", lambda n: f"{med(n, 'generate', 'generation_s'):.2f}"),
        ("cold compile, all kernels (s)", lambda n: f"{med(n, 'cold', 'calls_s'):.2f}"),
        ("warm load from Numba cache (s)", lambda n: f"{med(n, 'warm', 'calls_s'):.2f}"),
        (
            "process wall: gen / cold / warm (s)",
            lambda n: (
                f"{med(n, 'generate', 'process_s'):.1f} / "
                f"{med(n, 'cold', 'process_s'):.1f} / "
                f"{med(n, 'warm', 'process_s'):.1f}"
            ),
        ),
        ("module size (kB)", lambda n: f"{first(n, 'module_bytes') / 1e3:.1f}"),
        ("module lines", lambda n: str(first(n, "module_lines"))),
        ("njit functions", lambda n: str(first(n, "njit_functions"))),
        ("private kernels (def _...)", lambda n: str(first(n, "scalar_kernels"))),
        ("Numba cache (kB)", lambda n: f"{first(n, 'numba_cache_bytes') / 1e3:.1f}"),
    ]
    w0 = max(len(r[0]) for r in rows)
    widths = [max(len(n), 22) for n in scenes]
    print(f"{'':{w0}s}  " + "  ".join(f"{n:>{w}s}" for n, w in zip(scenes, widths)))
    for label, fn in rows:
        print(f"{label:{w0}s}  " + "  ".join(f"{fn(n):>{w}s}" for n, w in zip(scenes, widths)))
    print(
        f"({repeat} fresh cache(s) per scene, medians; the derivation computes every family's expressions "
        "whatever the scene asks for)"
    )
    for n in scenes:
        per = results[n][0]["cold"]["per_family_s"]
        print(f"cold compile per family, {n}: " + ", ".join(f"{k} {v:.2f}" for k, v in per.items()))
