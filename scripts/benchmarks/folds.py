"""Section 10: fold lines evaluated once (rows screened) against the double evaluation they replaced.

The point-by-point drivers do not screen their outputs; :meth:`Kernels.rows` now checks the rows itself,
so the fold energy, fold force and fold gradient take the general (edge-limit) path only where an output is
not finite.  The peer is the same code with every row reported "maybe not finite" (what ``rows`` used to
return for those drivers), which evaluates each fold line a second time through the general path.  Both
run in interleaved rounds in this process, on the README surface and on the folded banana; their results
must be bit-identical.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from typing import Any

from .common import Config, Report, table
from .machine import cpu_model

__all__ = ["HEADING", "section_folds"]

HEADING = "## 10. Fold lines: evaluated once against the double evaluation"
README_SURFACE = dict(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1))
H = 0.1


@contextlib.contextmanager
def _rows_unscreened() -> Iterator[None]:
    """Every ``Kernels.rows`` call reports its rows as maybe not finite (the behaviour before the screen)."""
    from goursat_sym.runtime.kernels import Kernels

    screened = Kernels.rows

    def unscreened(self: Any, *args: Any, **kwargs: Any) -> tuple[Any, bool]:
        rows, _ = screened(self, *args, **kwargs)
        return rows, True

    Kernels.rows = unscreened  # type: ignore[method-assign]
    try:
        yield
    finally:
        Kernels.rows = screened  # type: ignore[method-assign]


def _best(fn: Callable[[], Any], calls: int) -> tuple[float, Any]:
    """The best of ``calls`` timings of ``fn()`` (seconds) and its last result."""
    best, out = float("inf"), None
    for _ in range(calls):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _cases() -> list[tuple[str, Callable[[], Any]]]:
    import goursat_sym as gs

    readme = gs.GoursatSurface(**README_SURFACE, folds=(1.0,))
    banana = gs.banana(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1").surface
    return [
        ("README surface, `fold_energy(0.1, rtol=1e-10)`", lambda: readme.fold_energy(H, rtol=1e-10)),
        ("README surface, `fold_force(0.1, rtol=1e-10)`", lambda: readme.fold_force(H, rtol=1e-10)),
        ("banana (jun1), `fold_energy(0.1, rtol=1e-10)`", lambda: banana.fold_energy(H, rtol=1e-10)),
        ("banana (jun1), `fold_force(0.1, rtol=1e-10)`", lambda: banana.fold_force(H, rtol=1e-10)),
    ]


def section_folds(cfg: Config, rep: Report, tmp: str = "") -> None:
    """Measure the section and add its lines (and checks) to ``rep``."""
    calls = 20 if cfg.quick else 200
    rounds = max(cfg.repeats, 1)
    rows = []
    load = os.getloadavg()[0]
    for label, fn in _cases():
        fn()  # compile and warm both paths before timing
        with _rows_unscreened():
            fn()
        once, twice = float("inf"), float("inf")
        for _ in range(rounds):
            t, a = _best(fn, calls)
            once = min(once, t)
            with _rows_unscreened():
                t, b = _best(fn, calls)
            twice = min(twice, t)
        same = float(a) == float(b)
        rep.check(
            f"folds: {label}: screened and unscreened results equal (0 = bit-identical)", 0.0 if same else 1.0, 0.0
        )
        rows.append([label, f"{once * 1e3:.3f}", f"{twice * 1e3:.3f}", f"{twice / once:.2f}x", "yes" if same else "NO"])
    rep.add(
        HEADING,
        "",
        "The fold energy and the fold force (dE_fold/dh) with the rows screened by "
        "`Kernels.rows`, against the same calls with every row reported maybe not finite, the behaviour before "
        f"the screen (each fold line evaluated a second time through the general path). Best of {calls} calls, "
        f"best of {rounds} interleaved rounds, in one process; {cpu_model()}, load average {load:.1f} at the "
        "start.",
        "",
        *table(("call", "once (ms)", "twice (ms)", "speed-up", "bit-identical"), rows),
    )
