"""Peak memory of the size-proportional requests, one fresh process each: the per-element costs of the budget.

    python scripts/measure_memory.py                 # every case at its default size (~2 minutes)
    python scripts/measure_memory.py points mesh     # the cases whose name starts with these
    python scripts/measure_memory.py --scale 10 points   # 10x the points (10^7)

Each case runs in a child process: it builds the surface, runs the request once at a small size (compile,
cache load, first call), creates the inputs, resets the resident-memory high-water mark
(``echo 5 > /proc/self/clear_refs``; without it the peak so far, ``ru_maxrss``, is the baseline), runs the
request, and reports the increase of ``VmHWM``.  The children run with ``MALLOC_MMAP_THRESHOLD_=65536`` so
that a freed array's pages go back to the system (the peak measures live arrays, not allocator history).
The costs in ``runtime/budget.py``, ``app/meshing.py``, ``app/export.py``, ``app/view/frames.py`` and
``app/scene/footprint.py`` are these numbers per point, node or vertex-frame, rounded up.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CHILD = r"""
import gc, json, resource, sys, tempfile, time, warnings
from pathlib import Path
import numpy as np
import goursat_sym as gs
warnings.simplefilter("ignore")

def hwm():
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

surface, setup, stmt, n = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
if surface == "banana":
    S = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold="jun1").surface
else:
    S = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", U3="0.3*u" if surface == "u3" else "0", V1="cos(v)",
                          V2="2*sin(v)", u_range=(0.0, 2.0), v_range=(-1.0, 1.0), folds=(1.0,))
from goursat_sym.app.export import write_mesh
from goursat_sym.app.meshing import build_mesh, grid_fields
d = Path(tempfile.mkdtemp())
ns = dict(S=S, np=np, gs=gs, d=d, write_mesh=write_mesh, build_mesh=build_mesh, grid_fields=grid_fields)
ns["n"] = min(n, 5000)
exec(setup, ns); exec(stmt, ns)  # warm-up: compile, load, first call
ns["n"] = n
exec(setup, ns)
ns.pop("R", None)
gc.collect()
try:
    Path("/proc/self/clear_refs").write_text("5")
except OSError:
    pass
before = hwm()
t = time.perf_counter()
exec(stmt, ns)
seconds = time.perf_counter() - t
R = ns.get("R")
arrays = [R] if isinstance(R, np.ndarray) else list(R.values()) if isinstance(R, dict) else list(R or ())
print(json.dumps({"peak": hwm() - before, "result": sum(getattr(a, "nbytes", 0) for a in arrays),
                  "seconds": seconds, "file": ns.get("F", 0)}))
"""

_N = "u = np.linspace(0, S.u_range[1], n); v = np.linspace(-0.9, 0.9, n)"
_G = "m = int(round(n ** 0.5))"
#: name -> (surface, setup, statement, n, unit)
CASES = {
    "points": ("base", _N, "R = S.points(u, v, 0.3)", 10**6, "point"),
    "points-u3": ("u3", _N, "R = S.points(u, v, 0.3)", 10**6, "point"),
    "points-banana": ("banana", _N, "R = S.points(u, v, 0.3)", 10**6, "point"),
    "points-h-array": ("base", _N + "; h = np.where(u < 1, 0.3, 0.2)", "R = S.points(u, v, h)", 10**6, "point"),
    "theta": ("base", _N, "R = S.theta(u, 0.3)", 10**6, "point"),
    "z": ("base", _N, "R = S.z(v, 0.3)", 10**6, "point"),
    "curvatures": ("base", _N, "R = tuple(S.curvatures(u, v, 0.3))", 10**6, "point"),
    "curvatures-mixed-h": (
        "base",
        _N + "; h = np.where(u < 1, 0.3, 0.0)",
        "R = tuple(S.curvatures(u, v, h))",
        10**6,
        "point",
    ),
    "normal": ("base", _N, "R = S.normal(u, v, 0.3)", 10**6, "point"),
    "fold-angle": ("base", _N, "R = S.fold_angle(0, v, 0.3)", 10**6, "point"),
    "mesh": ("base", _G, "R = S.mesh(0.3, m, m)", 10**6, "node"),
    "mesh-app": ("base", _G, "R = build_mesh(S, 0.3, m, m)", 10**6, "node"),
    "mesh-app-mirror": ("banana", _G, "R = build_mesh(S, 0.3, m, m, True)", 10**6, "node"),
    "mesh-fields": ("base", _G, "R = grid_fields(S, 0.3, m, m)", 10**6, "node"),
    "isometry": ("base", _G, "S.isometry_report(0.3, m, m)", 10**6, "node"),
    **{
        f"export-{f}": ("base", _G, f"F = write_mesh(S, d / 'm.{f}', 0.3, m, m).stat().st_size", 10**6, "node")
        for f in ("vtu", "vtk", "ply", "obj", "stl")
    },
    "export-vtu-mirror": (
        "banana",
        _G,
        "F = write_mesh(S, d / 'm.vtu', 0.3, m, m, mirror=True).stat().st_size",
        10**6,
        "node",
    ),
    "view-1-frame": (
        "base",
        _G,
        "F = gs.view(S, [0.2], out=d / 'v.html', n_u=m, n_v=m, energy=False).size",
        10**6,
        "vertex-frame",
    ),
}


def run_case(name: str, scale: float) -> dict:
    surface, setup, stmt, n, unit = CASES[name]
    n = int(n * scale)
    env = dict(os.environ, MALLOC_MMAP_THRESHOLD_="65536")
    out = subprocess.run(
        [sys.executable, "-c", CHILD, surface, setup, stmt, str(n)],
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    if out.returncode != 0:
        raise SystemExit(f"{name}: {out.stderr.strip().splitlines()[-1]}")
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res.update(name=name, n=n, unit=unit)
    return res


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("names", nargs="*", help="cases to run (prefixes); default all")
    p.add_argument("--scale", type=float, default=1.0, help="multiply every case's size (default 1)")
    a = p.parse_args(argv)
    names = [c for c in CASES if not a.names or any(c.startswith(x) for x in a.names)]
    print(
        f"{'case':20s} {'n':>11s} {'peak MiB':>9s} {'B/unit':>7s} {'result MiB':>10s} {'peak/result':>11s} "
        f"{'file B/unit':>11s} {'s':>6s}"
    )
    for name in names:
        r = run_case(name, a.scale)
        ratio = f"{r['peak'] / r['result']:.2f}" if r["result"] else ""
        file = f"{r['file'] / r['n']:.1f}" if r["file"] else ""
        print(
            f"{name:20s} {r['n']:>11,d} {r['peak'] / 2**20:9.1f} {r['peak'] / r['n']:7.1f} "
            f"{r['result'] / 2**20:10.1f} {ratio:>11s} {file:>11s} {r['seconds']:6.2f}  per {r['unit']}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
