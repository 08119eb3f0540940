#!/usr/bin/env python
"""Define a folded Goursat surface, prove its isometry, print a point and K.

python scripts/quickstart.py
"""

from __future__ import annotations

import time

import goursat_sym as gs
from goursat_sym.codegen import module_path, module_status
from goursat_sym.runtime.jitcache import numba_dir


def _cache_state(s: gs.GoursatSurface) -> str:
    """Whether this surface's kernels were already generated (and compiled), before anything runs.

    The calls below are on single points: a driver that is not compiled yet runs its interpreted
    twin (``goursat_sym.runtime.interpreted``) instead of compiling.
    """
    path = module_path(s.expression_set, builtin=False)
    if module_status(path, s.expression_set) != "ok":
        return "including kernel generation (cold cache)"
    compiled = any(numba_dir().rglob(f"{path.stem}.*.nbi"))  # Numba's cache of the module's kernels
    return "warm cache: kernels loaded from " + str(path.parent) + (" (compiled ones too)" if compiled else "")


def main() -> None:
    t0 = time.perf_counter()
    s = gs.GoursatSurface(
        U1="2 + cos(u)",
        U2="sin(u)",
        U3="0.3*u",
        V1="cos(v)",
        V2="2*sin(v)",
        u_range=(0, 2),
        v_range=(-1, 1),
        folds=(1.0,),
    )
    state = _cache_state(s)
    print("symbolic proof E(h)-E(0), F(h)-F(0), G(h)-G(0), M:", s.verify_isometry())
    print(f"h_max = {s.h_max:.10g}")
    for h in (0.0, 0.5):
        p = s.points(1.5, 0.3, h)
        c = s.curvatures(1.5, 0.3, h)
        print(f"h = {h}: S(1.5, 0.3) = {p.round(12).tolist()}  K = {float(c.K):.15g}  k1 = {float(c.k1):.12g}")
    print(f"fold angle at v = 0.3, h = 0.5: {float(s.fold_angle(0, 0.3, 0.5)):.12g} rad")
    print(f"({time.perf_counter() - t0:.1f} s, {state})")


if __name__ == "__main__":
    main()
