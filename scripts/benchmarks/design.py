"""Section 9: Fig. 4d's constant-volume, constant-opening solve on exact Jacobians against fsolve on finite differences.

Two measurements, both on the reference R1,0 = 0.96 of Fig. 4d (alpha = (0.54, 0.37), b = 1,
d = 10 / R1,0^2, tangent fold, h* = the reference's maximal opening):

* the whole study: :func:`goursat_sym.model.families.studies.vary_R1_constant_opening` (MINPACK
  ``hybrd``: the Jacobian by forward differences, two shells per residual) against
  :func:`goursat_sym.app.design.fig4d.constant_opening_exact` (``hybrj`` with the exact Jacobian from
  ``volume(grad=True)`` and ``opening_area(h*, grad=True)``, one shell per point), both with
  the same walk over R1 and the same scan where a solve fails; best wall time of the rounds,
  and the model calls of one round, counted by wrapping the Banana's methods (``--quick``: one
  round, the counted one);
* one solve per feasible R1, from the same start (the previous R1's solution): ``hybrd`` on today's
  two-shell residual, ``hybrd`` on the same residual from one shell (what the exact path evaluates),
  and ``hybrj``: MINPACK's residual and Jacobian calls, wall time (best of the rounds), final residual.

``python scripts/bench.py --only design`` measures this section alone and splices it into
docs/benchmarks.md.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import time
from collections import Counter
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from goursat_sym.memo import forget_all

from .common import Config, Report, table

__all__ = ["HEADING", "section_design", "counting_calls"]

HEADING = "## 9. Design: Fig. 4d on exact Jacobians"
R10 = 0.96
_METHODS = ("__init__", "volume", "opening_area", "total_energy")


@contextlib.contextmanager
def counting_calls() -> Iterator[Counter[str]]:
    """Count Banana constructions and calls of its quantities (``name`` or ``name(grad)``) inside the block."""
    from goursat_sym.model.families.banana import Banana as banana

    counts: Counter[str] = Counter()
    saved = {m: banana.__dict__[m] for m in _METHODS if m in banana.__dict__}

    def wrap(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def counted(*args: Any, **kwargs: Any) -> Any:
            counts["Banana()" if name == "__init__" else name + ("(grad)" if kwargs.get("grad") else "")] += 1
            return fn(*args, **kwargs)

        return counted

    for m, fn in saved.items():
        setattr(banana, m, wrap(m, fn))
    try:
        yield counts
    finally:
        for m, fn in saved.items():
            setattr(banana, m, fn)


def _best(fn: Callable[[], Any], rounds: int) -> tuple[float, Any]:
    """(best seconds, result) of ``rounds`` runs, each with the memos emptied (every round computes all)."""
    best, out = math.inf, None
    for _ in range(rounds):
        forget_all()
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _counted(fn: Callable[[], Any]) -> tuple[float, Any, Counter[str]]:
    """(seconds, result, calls) of one run of ``fn`` under :func:`counting_calls`, the memos emptied first."""
    forget_all()
    with counting_calls() as counts:
        t0 = time.perf_counter()
        out = fn()
        seconds = time.perf_counter() - t0
    return seconds, out, counts


def _calls(c: Counter[str]) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(c.items())) or "-"


def _per_solve(rep: Report, rounds: int, study: Any) -> list[list[str]]:
    """One row per feasible R1, same start: hybrd on today's residual, hybrd on the one-shell residual, hybrj exact."""
    from scipy.optimize import fsolve

    from goursat_sym.app.design.fig4d import _Residuals, evaluator, fig4d_setup, solve_angles
    from goursat_sym.model.families import studies
    from goursat_sym.model.families.banana import Banana

    setup = fig4d_setup(R10)
    vol_unit0 = Banana(1.0, studies.ALPHA1, studies.ALPHA2, 1.0, 1.0, 1.0, studies.V0, fold="tangent").volume()
    rows, guess = [], np.array([studies.ALPHA1, studies.ALPHA2])
    for k in np.argsort(np.abs(study.R1 / R10 - 1.0)):
        if not study.feasible[k]:
            continue
        R1 = float(study.R1[k])

        def today(x: np.ndarray, R1: float = R1) -> np.ndarray:
            return studies._residuals(
                R1, R10, 1.0, setup.d, setup.h_star, setup.dS0, vol_unit0, float(x[0]), float(x[1])
            )

        def one_shell(g: np.ndarray = guess, R1: float = R1) -> tuple[Any, ...]:
            return fsolve(_Residuals(setup, R1, evaluator()).value, g, full_output=True, xtol=1e-12)

        t_fd, (sol_fd, info, ier, _) = _best(lambda g=guess: fsolve(today, g, full_output=True, xtol=1e-12), rounds)
        t_one, (_, info1, ier1, _) = _best(one_shell, rounds)
        t_ex, ex = _best(lambda g=guess, R1=R1: solve_angles(setup, R1, g, evaluator()), rounds)
        r_fd = float(np.max(np.abs(info["fvec"])))
        if not (ier == 1 and ier1 == 1 and ex.converged):  # too far for one of them: the study's scan is in the totals
            rows.append([f"{R1:.3f}", "not from this start", *[""] * 8])
            continue
        diff = float(np.max(np.abs(sol_fd - ex.alpha)))
        rep.check(f"design: Fig. 4d at R1 = {R1:.3f}, |alpha exact - alpha FD|", diff, 1e-8)
        rows.append(
            [
                f"{R1:.3f}",
                f"{ex.alpha[0]:.8f}, {ex.alpha[1]:.8f}",
                str(info["nfev"]),
                f"{t_fd * 1e3:.0f}",
                f"{r_fd:.1e}",
                f"{info1['nfev']}",
                f"{t_one * 1e3:.0f}",
                f"{ex.nfev} + {ex.njev}",
                f"{t_ex * 1e3:.0f}",
                f"{ex.residual:.1e}",
                f"{diff:.1e}",
            ]
        )
        guess = ex.alpha
    return rows


def section_design(cfg: Config, rep: Report, tmp: str) -> None:
    """Measure the section and add its lines and checks to ``rep``."""
    from goursat_sym.app.design.fig4d import constant_opening_exact
    from goursat_sym.model.families import studies

    rounds = 1 if cfg.quick else 3
    # quick: three R1 values (two feasible, one not: both paths of the study), no warm-up run
    ratios = (0.5, 0.9, 1.1) if cfg.quick else studies.RATIOS
    t0, load0 = time.perf_counter(), os.getloadavg()[0]
    if not cfg.quick:
        studies.vary_R1_constant_opening(R10, ratios)  # warm-up: kernels compiled, for both paths
    t_fd, fd, c_fd = _counted(lambda: studies.vary_R1_constant_opening(R10, ratios))
    t_ex, ex, c_ex = _counted(lambda: constant_opening_exact(R10, ratios))
    if not cfg.quick:  # quick: the counted runs are the timed ones (the counter adds ~1 us a call)
        t_fd, fd = _best(lambda: studies.vary_R1_constant_opening(R10, ratios), rounds)
        t_ex, ex = _best(lambda: constant_opening_exact(R10, ratios), rounds)
    ok = fd.feasible & ex.feasible
    same = bool(np.array_equal(fd.feasible, ex.feasible))
    d_alpha = float(max(np.max(np.abs(fd.alpha1[ok] - ex.alpha1[ok])), np.max(np.abs(fd.alpha2[ok] - ex.alpha2[ok]))))
    rep.check("design: Fig. 4d study, same feasible R1 values (1 = not so)", 0.0 if same else 1.0, 0.0)
    rep.check("design: Fig. 4d study, max |alpha exact - alpha FD|", d_alpha, 1e-8)
    rep.check("design: Fig. 4d study, max residual of the exact solves", float(np.max(ex.residual[ok])), 1e-10)
    rows = _per_solve(rep, rounds, ex)
    wall = time.perf_counter() - t0
    rep.add(
        HEADING,
        "",
        f"Measured {time.strftime('%Y-%m-%dT%H:%M:%S')} by `python scripts/bench.py"
        f"{' --quick' if cfg.quick else ''} --only design` or the full run, in {wall:.0f} s; load average "
        f"{load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end (2 cores: other work slows every row).",
        "",
        f"Fig. 4d for R1,0 = {R10} (`studies.vary_R1_constant_opening`: alpha = ({studies.ALPHA1}, "
        f"{studies.ALPHA2}), b = 1, d = 10/R1,0^2, c = {studies.C}, v0 = {studies.V0}, tangent fold, "
        f"h* = {fd.h_star:.6g}; {len(fd.R1)} values of R1 = ratio R1,0, {int(ok.sum())} feasible). Finite "
        "differences: MINPACK `hybrd` (`fsolve`, forward differences, two shells per residual: the unit shape's "
        "volume and the shell's opening). Exact: `hybrj` (`fsolve` with `fprime`) on the Jacobian from "
        "`volume(grad=True)` and `opening_area(h*, grad=True)` of one shell per point (value and Jacobian at "
        f"one point computed once). Wall times: best of {rounds} round(s)"
        + (", no warm-up run" if cfg.quick else ", after a warm-up run")
        + ", each round with the process's memos emptied (`goursat_sym.memo.forget_all`: every shell "
        "built as in a new study).",
        "",
        *table(
            ("the whole study", "wall [s]", "model calls (one round)", "max residual (feasible R1)"),
            [
                [
                    "fsolve on finite differences (today's path)",
                    f"{t_fd:.2f}",
                    _calls(c_fd),
                    f"{np.max(fd.residual[ok]):.1e}",
                ],
                ["fsolve with the exact Jacobian", f"{t_ex:.2f}", _calls(c_ex), f"{np.max(ex.residual[ok]):.1e}"],
                ["ratio", f"{t_fd / t_ex:.2f}x", "", ""],
            ],
        ),
        f"Same feasible R1 values: {'yes' if same else '**no**'}; largest difference of the solved angles "
        f"{d_alpha:.1e}.",
        "",
        "One solve per feasible R1, all three from the same start (the previous R1's solution, walking out "
        "from R1,0); calls are MINPACK's residual calls (finite differences: the difference quotients "
        "included) and, for the exact path, its Jacobian calls, each one `grad=True` call of the volume and of "
        "the opening on the point's shell. Today's residual builds two shells (the unit shape's volume, the "
        "shell's opening); the one-shell residual is the same function from one shell (the rest area "
        "scales as R1^2 b), which isolates what the exact Jacobian itself saves. Wall times: best of "
        f"{rounds} round(s).",
        "",
        *table(
            (
                "R1",
                "alpha1, alpha2",
                "FD calls",
                "FD [ms]",
                "FD residual",
                "FD one-shell calls",
                "FD one-shell [ms]",
                "exact calls",
                "exact [ms]",
                "exact residual",
                "max diff of alpha",
            ),
            rows,
        ),
        "MINPACK recomputes the Jacobian only when its rank-1 (Broyden) updates stop making progress, so "
        "residual calls dominate both paths: the exact Jacobian saves the two difference quotients of each "
        "recomputation (compare the one-shell columns), the one-shell residual halves the shells built, "
        "and both reach the same angles to rounding.",
        "",
    )
