"""Section 8: exact gradients (``grad=True``) against central differences of the public energy.

The case is the biomimetic banana (``fold="tangent"``) at h = 0.1: the seven
derivatives of the total energy (R1, alpha1, alpha2, b, c, d, v0), with the
moving junctions, closing point, tangent fold and v ends.  The peer is what a
user writes without them: central differences of ``Banana(...).total_energy``,
each evaluation on a shell rebuilt at the perturbed values (14 shells and
energies per gradient, step 1e-5 times max(1, |x|)).  Both are measured in
interleaved rounds at the same rtol; the reference is the Richardson
extrapolation of central differences at rtol 1e-13 (steps 1e-4 and 2e-4).
The first exact call (in a fresh cache: Numba compiling the shipped gradient
kernels, nothing derived) is reported apart.
"""

from __future__ import annotations

import time
from typing import Any

from .common import Config, Report, table

__all__ = ["HEADING", "section_gradients"]

HEADING = "## 8. Gradients: exact (grad=True) against central differences"
SHELL = dict(R1=1.0, alpha1=0.7752, alpha2=0.5, b=1.0, c=10.0, d=10.0, v0=0.94)
H = 0.1


def _fd_gradient(fold: str, rtol: float, step: float) -> dict[str, float]:
    from goursat_sym.model.families.banana import Banana

    out = {}
    for name, x in SHELL.items():
        d = step * max(1.0, abs(x))
        hi = Banana(**{**SHELL, name: x + d}, fold=fold).total_energy(H, rtol=rtol)
        lo = Banana(**{**SHELL, name: x - d}, fold=fold).total_energy(H, rtol=rtol)
        out[name] = (hi - lo) / (2 * d)
    return out


def _reference(fold: str) -> dict[str, float]:
    a, b = _fd_gradient(fold, 1e-13, 1e-4), _fd_gradient(fold, 1e-13, 2e-4)
    return {k: (4 * a[k] - b[k]) / 3 for k in a}


def _error(g: dict[str, float], ref: dict[str, float]) -> float:
    scale = max(abs(x) for x in ref.values())
    return max(abs(g[k] - ref[k]) for k in ref) / scale


def _timed(fn: Any) -> tuple[float, Any]:
    t = time.perf_counter()
    res = fn()
    return time.perf_counter() - t, res


def section_gradients(cfg: Config, rep: Report, tmp: str = "") -> None:
    """Measure the section and add its lines (and checks) to ``rep``."""
    from goursat_sym.model.families.banana import Banana

    fold = "tangent"
    sh = Banana(**SHELL, fold=fold)
    first, _ = _timed(lambda: sh.total_energy(H, grad=True))
    ref = _reference(fold)
    rows = []
    rtols = (1e-6, 1e-8) if cfg.quick else (1e-6, 1e-8, 1e-10)
    for rtol in rtols:
        te, tf = [], []
        for _ in range(max(cfg.repeats, 1)):
            t, (_, _, g) = _timed(lambda rtol=rtol: Banana(**SHELL, fold=fold).total_energy(H, grad=True, rtol=rtol))
            te.append(t)
            t, gf = _timed(lambda rtol=rtol: _fd_gradient(fold, rtol, 1e-5))
            tf.append(t)
        e_exact, e_fd = _error(g, ref), _error(gf, ref)
        rows.append(
            [
                f"{rtol:.0e}",
                f"{min(te) * 1e3:.0f}",
                f"{e_exact:.1e}",
                f"{min(tf) * 1e3:.0f}",
                f"{e_fd:.1e}",
                f"{min(tf) / min(te):.1f}x",
            ]
        )
        if rtol <= 1e-8:
            rep.check(
                f"gradients: exact d/dx of the banana's energy at rtol {rtol:.0e} vs Richardson (relative)",
                e_exact,
                1e-6,
            )
    rep.add(
        HEADING,
        "",
        'The seven derivatives of the banana\'s total energy (`fold="tangent"`, h = 0.1) from '
        "`sh.total_energy(h, grad=True, rtol=...)` (the shell built inside the timing, as a design loop does), "
        "against central differences of the plain energy on rebuilt shells (14 shells and energies per "
        "gradient, step 1e-5 max(1, |x|)); best of "
        f"{max(cfg.repeats, 1)} interleaved rounds. Error: the largest deviation from the Richardson-extrapolated "
        "differences at rtol 1e-13, relative to the largest component.",
        "",
        *table(("rtol", "exact (ms)", "exact error", "differences (ms)", "differences error", "speed-up"), rows),
        (
            f"First exact call in a fresh cache (Numba compiles the shipped gradient kernels of "
            f"`generated/banana.py`; nothing is derived): {first:.1f} s; later processes load them from the cache."
            if cfg.fresh_cache
            else f"First exact call in the kernel cache given by `--cache` (its kernels may be compiled there "
            f"already): {first:.1f} s."
        ),
        "",
    )
