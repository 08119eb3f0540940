"""Fig. 4: opening against deformation and work over the banana family (vary d, vary b, constant opening).

The contour insets the paper's arrows point to are not drawn.  Fig. 4d is
``studies.vary_R1_constant_opening``; R1 values where fsolve did not converge are
NaN in the CSV (gaps in the plot) and null in the summary.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...model.families import studies
from .common import Output, grays, new_figure

__all__ = ["R10_VALUES", "STEPS", "render"]

#: R1,0 of the five Fig. 4d curves (d = 10 / R1,0^2).
R10_VALUES = (0.71, 0.96, 1.23, 1.48, 1.73)
#: Progress steps of :func:`render` (vary d, vary b, one per R1,0, the PNG).
STEPS = 3 + len(R10_VALUES)


def _curve_summary(curves: list[Any], key: str) -> list[dict[str, Any]]:
    rows = []
    for c in curves:
        i = c.i_max
        sh = c.shell
        rows.append(
            {
                "R1": sh.R1,
                key: getattr(sh, key),
                "h_max": sh.h_max,
                "h_at_max": c.h[i],
                "max_dS_bar": c.dS_bar[i],
                "one_minus_lambda_at_max": c.one_minus_lambda[i],
                "W_at_max": c.W[i],
            }
        )
    return rows


def _curve_csv(out: Output, name: str, c: Any) -> None:
    out.csv(
        name,
        {
            "h": c.h,
            "one_minus_lambda": c.one_minus_lambda,
            "dS_bar": c.dS_bar,
            "E_b": c.E_b,
            "E_fold": c.E_fold,
            "W": c.W,
        },
    )


def _plot_curves(ax: Any, curves: list[Any], x: str, key: str) -> None:
    vals = [getattr(c.shell, key) for c in curves]
    for c, g, val in zip(curves, grays(vals), vals):
        xs = c.one_minus_lambda if x == "lambda" else c.W
        ax.plot(xs, c.dS_bar, "-", color=g, lw=1.6, label=f"R1 = {c.shell.R1:g}, {key} = {val:.3g}")
        ax.plot(xs[c.i_max], c.dS_bar[c.i_max], "o", color=g, ms=4)
    ax.axhline(0, color="0.8", lw=0.6, zorder=0)
    ax.set_xlabel("1 - lambda" if x == "lambda" else "W")
    ax.set_ylabel("normalised opening dS_bar")
    ax.legend(fontsize=7, loc="lower left")
    # zoom on the opening phase (dS_bar > 0), small next to the closure by the fold
    ins = ax.inset_axes((0.5, 0.42, 0.47, 0.53))
    x_top = y_top = 0.0
    for c, g in zip(curves, grays(vals)):
        xs = c.one_minus_lambda if x == "lambda" else c.W
        ins.plot(xs, c.dS_bar, "-", color=g, lw=1.4)
        ins.plot(xs[c.i_max], c.dS_bar[c.i_max], "o", color=g, ms=3.5)
        x_top, y_top = max(x_top, xs[c.i_max]), max(y_top, c.dS_bar[c.i_max])
    if y_top > 0:
        ins.set_xlim(0.0, 2.5 * x_top)
        ins.set_ylim(-0.6 * y_top, 1.15 * y_top)
    ins.axhline(0, color="0.8", lw=0.6, zorder=0)
    ins.tick_params(labelsize=7)
    ins.set_title("opening phase", fontsize=7)


def _constant_opening(ax: Any, out: Output, ratios: np.ndarray, bar: Any) -> dict[str, Any]:
    """(d) W(h*) / min W against R1 at constant volume and opening, one curve per R1,0."""
    d_values = [10.0 / r**2 for r in R10_VALUES]
    fig4d = {}
    for R10, g in zip(R10_VALUES, grays(d_values)):
        bar.set_postfix_str(f"4d R1,0 = {R10:g}")
        st = studies.vary_R1_constant_opening(R10, ratios=ratios)
        ok = np.isfinite(st.W)
        Wn = st.W / np.nanmin(st.W) if ok.any() else np.full_like(st.W, np.nan)
        out.csv(
            f"fig4d_R10_{R10:g}.csv",
            {
                "R1": st.R1,
                "alpha1": st.alpha1,
                "alpha2": st.alpha2,
                "W": st.W,
                "W_normalised": Wn,
                "residual": st.residual,
            },
        )
        ax.plot(st.R1, Wn, "o-", color=g, lw=1.4, ms=3.5, label=f"R1,0 = {R10:g}, d = {10 / R10**2:.3g}")
        fig4d[f"R10={R10:g}"] = {
            "d": 10.0 / R10**2,
            "h_star": st.h_star,
            "R1_optimum": st.R1_optimum if ok.any() else None,
            "W_min": float(np.nanmin(st.W)) if ok.any() else None,
            "n_converged": int(ok.sum()),
            "n_total": int(ok.size),
            "R1": st.R1,
            "W": st.W,
            "fsolve_residual": st.residual,
            "feasible": st.feasible.tolist(),
            "n_feasible": int(st.feasible.sum()),
        }
        bar.update()
    ax.set_xlabel("R1")
    ax.set_ylabel("W / min W")
    ax.set_yscale("log")
    ax.set_title(
        "(d) constant Vol and dS(h*): W(h*) / min W vs R1 (b = 1, d = 10/R1,0^2)\n"
        "missing points: fsolve did not converge",
        fontsize=10,
    )
    ax.legend(fontsize=7)
    return fig4d


def render(out: Output, quick: bool, bar: Any) -> dict[str, Any]:
    """Draw ``fig4.png`` and write its CSVs into ``out``; return the key numbers for ``summary.json``."""
    n = 12 if quick else 48
    ratios = np.linspace(0.1, 1.9, 4 if quick else 10)
    fig = new_figure((12, 10))
    axes = fig.subplots(2, 2)
    cd = studies.vary_d(n=n)
    bar.update()
    cb = studies.vary_b(n=n)
    bar.update()
    for c in cd:
        _curve_csv(out, f"fig4ab_vary_d_R1_{c.shell.R1:g}.csv", c)
    for c in cb:
        _curve_csv(out, f"fig4c_vary_b_R1_{c.shell.R1:g}.csv", c)
    _plot_curves(axes[0, 0], cd, "lambda", "d")
    axes[0, 0].set_title("(a) vary d = 10/R1^2 (b = 0.5): dS_bar vs 1 - lambda", fontsize=10)
    _plot_curves(axes[0, 1], cd, "W", "d")
    axes[0, 1].set_title("(b) vary d = 10/R1^2 (b = 0.5): dS_bar vs W", fontsize=10)
    _plot_curves(axes[1, 0], cb, "W", "b")
    axes[1, 0].set_title("(c) vary b = 1/R1^2 (d = 50): dS_bar vs W", fontsize=10)
    fig4d = _constant_opening(axes[1, 1], out, ratios, bar)
    fig.suptitle(
        "Fig. 4  a1,0 = 0.54, a2,0 = 0.37, c = 10, v0 = 0.94, tangent fold; "
        "gray darker with d (a, b, d) or b (c); dots: maximal opening",
        fontsize=11,
    )
    fig.tight_layout(rect=(0, 0.01, 1, 0.93))
    out.png(fig, "fig4.png")
    bar.update()
    return {"fig4ab_vary_d": _curve_summary(cd, "d"), "fig4c_vary_b": _curve_summary(cb, "b"), "fig4d": fig4d}
