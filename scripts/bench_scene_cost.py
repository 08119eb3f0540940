#!/usr/bin/env python
"""What a scene costs to model: a shape-only scene beside a full one (same surface).

    python scripts/bench_scene_cost.py                        # shape_only vs quickstart
    python scripts/bench_scene_cost.py --scenes shape_only fig3.toml --repeat 3

For each scene, in fresh subprocesses with a fresh ``GOURSAT_SYM_CACHE``:

1. generation: derive (SymPy, ``codegen._generic``: every output of every family, shared),
   CSE + printing of the scene's families (``codegen.module_source``), atomic write;
2. cold compile: import the module and call every kernel driver once (Numba compiles,
   ``cache=True`` writes its cache next to the module);
3. warm load: a third process loads the same kernels from Numba's cache.

Then the module's size, its Numba cache size and the kernel counts.  Built-in family scenes
(``[banana]``) use the committed ``generated/`` module with every family, so the script
takes user-surface scenes only.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _scene(name: str):  # noqa: ANN202
    from goursat_sym.app import scene as sc

    return sc.load_scene(name) if name.endswith(".toml") or os.path.exists(name) else sc.builtin_scene(name)


# --------------------------------------------------------------------------- child steps
def _generate(name: str) -> dict:
    import sympy as sp

    from goursat_sym import codegen
    from goursat_sym.atomic import write_atomic
    from goursat_sym.codegen.store import cache_dir

    t0 = time.perf_counter()
    s = _scene(name).surface()
    es = s.expression_set
    t1 = time.perf_counter()
    for z in sorted({bool(sp.sympify(p[2]) == 0) for p in es.pieces}):
        codegen._generic(z)
    t2 = time.perf_counter()
    text = codegen.module_source(es)
    t3 = time.perf_counter()
    path = write_atomic(cache_dir() / f"{es.name}.py", text)
    t4 = time.perf_counter()
    return {"surface_s": t1 - t0, "derive_s": t2 - t1, "cse_print_s": t3 - t2, "write_s": t4 - t3,
            "generation_s": t4 - t1, "path": str(path), "families": list(es.families)}


def _kernel_calls(name: str) -> dict:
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
        assert np.all(np.isfinite(out)), fam
        if fam in GRID_FAMILIES:
            t = time.perf_counter()
            k.grid(fam, s.param_values, pid, args[0], args[1], 0.1, np.ones(1))
            times[fam + "_grid"] = time.perf_counter() - t
    return {"load_s": t_load, "calls_s": sum(times.values()), "per_family_s": times}


def _child(step: str, name: str) -> None:
    out = _generate(name) if step == "generate" else _kernel_calls(name)
    print(json.dumps(out))


# --------------------------------------------------------------------------- parent
def _run(step: str, name: str, cache: Path) -> dict:
    env = dict(os.environ, GOURSAT_SYM_CACHE=str(cache))
    t = time.perf_counter()
    res = subprocess.run([sys.executable, __file__, "--child", step, name], env=env, capture_output=True, text=True,
                         check=False)
    wall = time.perf_counter() - t
    if res.returncode != 0:
        raise SystemExit(f"bench_scene_cost: the {step} step of {name} failed:\n{res.stderr}")
    data = json.loads(res.stdout.strip().splitlines()[-1])
    data["process_s"] = wall
    return data


def _sizes(module: Path) -> dict:
    text = module.read_text(encoding="utf-8")
    cache_files = [p for p in module.parent.glob("__pycache__/*") if p.suffix in (".nbi", ".nbc")]
    return {
        "module_bytes": module.stat().st_size,
        "module_lines": text.count("\n"),
        "njit_functions": text.count("@numba.njit"),
        "scalar_kernels": sum(1 for line in text.splitlines() if line.startswith("def _")),
        "numba_cache_bytes": sum(p.stat().st_size for p in cache_files),
    }


def measure(name: str) -> dict:
    with tempfile.TemporaryDirectory(prefix="goursat_bench_") as d:
        cache = Path(d)
        gen = _run("generate", name, cache)
        cold = _run("compile", name, cache)
        warm = _run("compile", name, cache)
        sizes = _sizes(Path(gen["path"]))
    return {"generate": gen, "cold": cold, "warm": warm, "sizes": sizes}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="+", default=["shape_only", "quickstart"],
                    help="built-in scene names or .toml paths (user surfaces)")
    ap.add_argument("--repeat", type=int, default=1, help="fresh caches per scene; medians are printed")
    ap.add_argument("--json", action="store_true", help="print the raw measurements as JSON")
    ap.add_argument("--child", nargs=2, metavar=("STEP", "SCENE"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        _child(*a.child)
        return 0
    from goursat_sym.app.scene import BananaSpec

    for name in a.scenes:
        if isinstance(_scene(name).spec, BananaSpec):
            raise SystemExit(f"bench_scene_cost: {name} is a [banana] scene (prebuilt module); give a user surface.")
    results = {name: [measure(name) for _ in range(a.repeat)] for name in a.scenes}
    if a.json:
        print(json.dumps(results, indent=2))
        return 0

    def med(name: str, *path: str) -> float:
        vals = []
        for r in results[name]:
            x = r
            for p in path:
                x = x[p]
            vals.append(x)
        return statistics.median(vals)

    rows = [
        ("families", lambda n: str(len(results[n][0]["generate"]["families"]))),
        ("derive, SymPy (s)", lambda n: f"{med(n, 'generate', 'derive_s'):.2f}"),
        ("CSE + print (s)", lambda n: f"{med(n, 'generate', 'cse_print_s'):.2f}"),
        ("write (ms)", lambda n: f"{1e3 * med(n, 'generate', 'write_s'):.1f}"),
        ("generation total (s)", lambda n: f"{med(n, 'generate', 'generation_s'):.2f}"),
        ("cold compile, all kernels (s)", lambda n: f"{med(n, 'cold', 'calls_s'):.2f}"),
        ("warm load from Numba cache (s)", lambda n: f"{med(n, 'warm', 'calls_s'):.2f}"),
        ("process wall: gen / cold / warm (s)", lambda n: f"{med(n, 'generate', 'process_s'):.1f} / "
                                                          f"{med(n, 'cold', 'process_s'):.1f} / "
                                                          f"{med(n, 'warm', 'process_s'):.1f}"),
        ("module size (kB)", lambda n: f"{results[n][0]['sizes']['module_bytes'] / 1e3:.1f}"),
        ("module lines", lambda n: str(results[n][0]["sizes"]["module_lines"])),
        ("njit functions", lambda n: str(results[n][0]["sizes"]["njit_functions"])),
        ("private kernels (def _...)", lambda n: str(results[n][0]["sizes"]["scalar_kernels"])),
        ("Numba cache (kB)", lambda n: f"{results[n][0]['sizes']['numba_cache_bytes'] / 1e3:.1f}"),
    ]
    w0 = max(len(r[0]) for r in rows)
    widths = [max(len(n), 22) for n in a.scenes]
    print(f"{'':{w0}s}  " + "  ".join(f"{n:>{w}s}" for n, w in zip(a.scenes, widths)))
    for label, fn in rows:
        print(f"{label:{w0}s}  " + "  ".join(f"{fn(n):>{w}s}" for n, w in zip(a.scenes, widths)))
    print(f"({a.repeat} fresh cache(s) per scene, medians; the derivation computes every family's expressions "
          "whatever the scene asks for)")
    for n in a.scenes:
        per = results[n][0]["cold"]["per_family_s"]
        print(f"cold compile per family, {n}: " + ", ".join(f"{k} {v:.2f}" for k, v in per.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
