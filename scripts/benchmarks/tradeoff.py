"""Speed against accuracy of the energy integrators (docs/tradeoff.md and docs/tradeoff.png), measured in one run.

The case is the folded three-arc banana (:func:`.cases.folded_surface`) at h = 0.1
and h = 1e-4.  For rtol = 1e-2 ... 1e-12 goursat_sym's adaptive Gauss-Kronrod
integrator is timed (best of 3) and its error measured against a reference at
rtol = 1e-14 (or the tightest rtol that converges); beside it, in the same run, a
uniform-grid trapezoid rule on the same compiled density and
``scipy.integrate.nquad`` (the dblquad engine, given the same u breakpoints) on
the same density.
"""

from __future__ import annotations

import datetime
import os
import platform
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from goursat_sym.app.figures.common import new_figure
from goursat_sym.app.plots import save_figure
from goursat_sym.atomic import write_atomic
from goursat_sym.errors import AccuracyWarning
from goursat_sym.model.surface import GoursatSurface

from .cases import density, folded_surface, reference
from .common import best_time
from .energies import bending_nodes

__all__ = ["run_tradeoff"]


def trapezoid(s: GoursatSurface, h: float, n: int) -> float:
    """Bending energy by the trapezoid rule on a uniform n x n grid of the compiled density."""
    from scipy import integrate

    uu = np.linspace(*s.u_range, n)
    vv = np.linspace(*s.v_range, n)
    U, V = np.meshgrid(uu, vv, indexing="ij")
    F = density(s, U.ravel(), V.ravel(), h).reshape(n, n)
    return float(integrate.trapezoid(integrate.trapezoid(F, vv, axis=1), uu))


def nquad(s: GoursatSurface, h: float, epsrel: float) -> float:
    """Bending energy by ``scipy.integrate.nquad`` on the compiled density (one point per call)."""
    from scipy import integrate

    pts = [float(x) for x in s.structure.breaks[1:-1]]

    def f(u: float, v: float) -> float:
        return float(density(s, np.array([u]), np.array([v]), h)[0])

    val, _ = integrate.nquad(
        f,
        [s.u_range, s.v_range],
        opts=[{"points": pts, "epsrel": epsrel, "limit": 200}, {"epsrel": epsrel, "limit": 200}],
    )
    return val


def measure(quick: bool) -> tuple[list[tuple], list[tuple], list[tuple], list[tuple]]:
    """The rows of the four tables: goursat_sym (with the reference), trapezoid, nquad, fold energy."""
    s = folded_surface()
    s.bending_energy(0.1)  # compile
    s.fold_energy(0.1)
    rtols = [1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12] if not quick else [1e-4, 1e-8]
    grids = [25, 50, 100, 200, 400, 800] if not quick else [50, 200]
    quads = [1e-4, 1e-6, 1e-8] if not quick else [1e-4]
    rows: list[tuple] = []
    trap_rows: list[tuple] = []
    quad_rows: list[tuple] = []
    fold_rows: list[tuple] = []
    for h in (0.1, 1e-4):
        ref, ref_err, ref_rtol = reference(s, h)
        for rtol in rtols:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", AccuracyWarning)
                t, (v, e) = best_time(lambda h=h, rtol=rtol: s.bending_energy(h, rtol=rtol, return_error=True))
                nodes = bending_nodes(s, h, rtol)
            rows.append((h, rtol, v, abs(v - ref) / ref, e / ref, nodes, t))
            tf, vf = best_time(lambda h=h, rtol=rtol: s.fold_energy(h, rtol=rtol))
            fold_rows.append((h, rtol, vf, tf))
        for n in grids:
            t, v = best_time(lambda h=h, n=n: trapezoid(s, h, n), repeats=1 if n > 400 else 3)
            trap_rows.append((h, n * n, v, abs(v - ref) / ref, t))
        for eq in quads:
            t0 = time.perf_counter()
            v = nquad(s, h, eq)
            t = time.perf_counter() - t0
            quad_rows.append((h, eq, v, abs(v - ref) / ref, t))
        rows.append((h, "ref", ref, 0.0, ref_err / ref, 0, ref_rtol))
    return rows, trap_rows, quad_rows, fold_rows


def document(rows: list[tuple], trap_rows: list[tuple], quad_rows: list[tuple], fold_rows: list[tuple]) -> list[str]:
    """The lines of docs/tradeoff.md."""
    lines = [
        "# Speed against accuracy of the energy integrators",
        "",
        f"Measured {datetime.date.today()} on {platform.machine()}, {platform.python_version()}, "
        "2 cores, by `python scripts/bench_tradeoff.py`. Case: three-arc banana "
        "(R1=1, alpha1=0.7752, alpha2=0.5, b=1, c=d=10, v0=0.94) with a tangent fold; bending energy, nu=0.3.",
        "Errors are relative to a reference from the same integrator at the tightest rtol that converges "
        "(row `ref`); the reference's own estimate is given. Times are per h value, best of 3.",
        "",
        "## goursat_sym (adaptive tensor Gauss-Kronrod)",
        "",
        "| h | rtol | E_b | achieved rel. error | estimated rel. error | nodes | time [ms] |",
        "|---|---|---|---|---|---|---|",
    ]
    for h, rtol, v, err, est, nodes, t in rows:
        if rtol == "ref":
            lines.append(f"| {h:g} | ref (rtol {t:g}) | {v:.15g} | - | {est:.1e} | - | - |")
        else:
            lines.append(f"| {h:g} | {rtol:g} | {v:.15g} | {err:.1e} | {est:.1e} | {nodes} | {t * 1e3:.2f} |")
    lines += [
        "",
        "## Uniform trapezoid grid (same compiled density)",
        "",
        "| h | nodes | E_b | rel. error | time [ms] |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {h:g} | {n} | {v:.12g} | {err:.1e} | {t * 1e3:.1f} |" for h, n, v, err, t in trap_rows]
    lines += [
        "",
        "## scipy.integrate.nquad (dblquad engine, same density, same u breakpoints)",
        "",
        "| h | epsrel | E_b | rel. error | time [s] |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {h:g} | {eq:g} | {v:.12g} | {err:.1e} | {t:.2f} |" for h, eq, v, err, t in quad_rows]
    lines += [
        "",
        "## Fold energy (1-D, adaptive Gauss-Kronrod)",
        "",
        "| h | rtol | E_fold | time [ms] |",
        "|---|---|---|---|",
    ]
    lines += [f"| {h:g} | {rtol:g} | {v:.12g} | {t * 1e3:.2f} |" for h, rtol, v, t in fold_rows]
    lines += ["", "## Targets", ""]
    r8 = [r for r in rows if r[1] == 1e-8]
    t8 = max(r[6] for r in r8) if r8 else float("nan")
    lines.append(
        f"- rtol 1e-8 in <= 5 ms per h value: worst measured {t8 * 1e3:.1f} ms -> "
        f"{'reached' if t8 <= 5e-3 else 'not reached'}"
    )
    speedups = []
    for h, eq, _v, err, t in quad_rows:
        ours = [r for r in rows if r[0] == h and r[1] != "ref" and r[3] <= max(err, 1e-15)]
        if ours:
            fastest = min(ours, key=lambda r: r[6])
            speedups.append((h, eq, err, t / fastest[6]))
    for h, eq, err, sp in speedups:
        lines.append(
            f"- vs nquad at h={h:g}, epsrel={eq:g} (achieved {err:.1e}): goursat_sym is {sp:.0f}x faster "
            "at equal or better accuracy"
        )
    if speedups:
        ok = min(sp for *_, sp in speedups) >= 100
        lines.append(f"- >= 100x faster than dblquad/nquad at equal accuracy: {'reached' if ok else 'not reached'}")
    lines.append("")
    return lines


def plot(rows: list[tuple], trap_rows: list[tuple], quad_rows: list[tuple]) -> Any:
    """Achieved error against time per h value, the three methods at both h (log-log)."""
    fig = new_figure((6, 4))
    ax = fig.add_subplot()
    for h, mk in ((0.1, "o"), (1e-4, "s")):
        g = [r for r in rows if r[0] == h and r[1] != "ref"]
        ax.loglog([r[6] for r in g], [max(r[3], 1e-16) for r in g], "-" + mk, label=f"goursat_sym, h={h:g}")
        t_ = [r for r in trap_rows if r[0] == h]
        ax.loglog([r[4] for r in t_], [max(r[3], 1e-16) for r in t_], "--" + mk, label=f"trapezoid, h={h:g}")
        q_ = [r for r in quad_rows if r[0] == h]
        ax.loglog([r[4] for r in q_], [max(r[3], 1e-16) for r in q_], ":" + mk, label=f"nquad, h={h:g}")
    ax.set_xlabel("time per h value [s]")
    ax.set_ylabel("achieved relative error")
    ax.set_title("Bending energy: accuracy against time")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def run_tradeoff(out_dir: str | os.PathLike[str] = "docs", quick: bool = False) -> list[Path]:
    """Measure, write ``tradeoff.md`` and ``tradeoff.png`` into ``out_dir`` atomically, print the document.

    ``quick``: two rtol values, two grids, one nquad tolerance.  Returns the two paths.
    """
    rows, trap_rows, quad_rows, fold_rows = measure(quick)
    lines = document(rows, trap_rows, quad_rows, fold_rows)
    out = Path(out_dir)
    md = write_atomic(out / "tradeoff.md", "\n".join(lines))
    png = save_figure(plot(rows, trap_rows, quad_rows), out / "tradeoff.png", dpi=120)
    print("\n".join(lines))
    return [md, png]
