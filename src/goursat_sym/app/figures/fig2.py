"""Fig. 2: z = 0 traces of four banana configurations at rest (with the mirror planes) and deformed.

The paper deforms to h = 0, 0.5, 1, but h must stay <= h_max (0.533 for c = d = 10,
v0 = 0.94), so h = 0, 0.5 h_max, 0.99 h_max are drawn.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...model.families import Banana, banana
from .common import Output, new_figure
from .geometry import closed, z0_trace

__all__ = ["CONFIGS", "STEPS", "render"]

#: (label, banana parameters R1, alpha1, alpha2, b, c, d, v0, fold) of the four rows.
CONFIGS: tuple[tuple[str, tuple[float, float, float, float, float, float, float], str | float], ...] = (
    ("(1) eps = 1, no fold", (1, 0.7752, 0.7752, 1, 10, 10, 0.94), "none"),
    ("(2) fold at u_jun,1", (1, 0.7752, 0.7752, 1, 10, 10, 0.94), "jun1"),
    ("(3) fold at u = 1.5", (1, 0.7752, 0.7752, 1, 10, 10, 0.94), 1.5),
    ("(4) a2 = 0.5, tangent fold", (1, 0.7752, 0.5, 1, 10, 10, 0.94), "tangent"),
)
#: Progress steps of :func:`render` (one per row, one for the PNG).
STEPS = len(CONFIGS) + 1


def _mirror_lines(ax: Any, sh: Banana, h: float, radius: float) -> list[float]:
    """Mirror-plane traces: lines from the origin at the polar angle theta(u_fold, h) (and its mirror)."""
    angles = []
    for uf in sh.folds:
        g = float(sh.surface.theta(uf, h))
        angles.append(g)
        colour = "k" if math.isclose(uf, sh.u_jun1, rel_tol=0, abs_tol=1e-12) else "0.55"
        for sgn in (1.0, -1.0):
            ax.plot([0.0, radius * math.cos(g)], [0.0, sgn * radius * math.sin(g)], color=colour, lw=1.0)
    return angles


def _rest_panel(
    ax: Any, out: Output, tag: str, label: str, sh: Banana, goursat: Banana, fold: Any, n: int
) -> list[float]:
    """(a) rest trace, with the Goursat (eps = 1) trace dashed on the same u range for the folded rows."""
    uu, xy = z0_trace(sh, 0.0, n)
    if fold != "none":
        ug = uu[uu <= goursat.surface.u_range[1]]  # type: ignore[index]  # not None once built
        xyg = goursat.surface.points(ug, 0.0, 0.0)[:, :2]
        c = closed(xyg)
        ax.plot(c[:, 0], c[:, 1], "--", color="tab:blue", lw=1.0, label="Goursat eps = 1")
        out.csv(f"fig2a_{tag}_goursat.csv", {"u": ug, "x": xyg[:, 0], "y": xyg[:, 1]})
    c = closed(xy)
    ax.plot(c[:, 0], c[:, 1], "-", color="tab:blue" if fold == "none" else "k", lw=1.6, label="z = 0 trace")
    radius = 1.1 * float(np.max(np.hypot(xy[:, 0], xy[:, 1])))
    gammas = _mirror_lines(ax, sh, 0.0, radius)
    out.csv(f"fig2a_{tag}_rest.csv", {"u": uu, "x": xy[:, 0], "y": xy[:, 1]})
    ax.set_title(
        f"(a) {label}\nh = 0" + (f", gamma = {', '.join(f'{g:.4f}' for g in gammas)}" if gammas else ""), fontsize=9
    )
    ax.legend(fontsize=7, loc="lower left")
    return gammas


def render(out: Output, quick: bool, bar: Any) -> dict[str, Any]:
    """Draw ``fig2.png`` and write its CSVs into ``out``; return the key numbers for ``summary.json``."""
    n = 200 if quick else 800
    fig = new_figure((14, 13))
    axes = fig.subplots(4, 4)
    summary = {}
    for row, (label, params, fold) in enumerate(CONFIGS):
        sh = banana(*params, fold=fold)
        goursat = banana(*params, fold="none")
        hm = sh.h_max
        tag = f"config{row + 1}"
        gammas = _rest_panel(axes[row, 0], out, tag, label, sh, goursat, fold, n)
        # (b) deformed traces
        hs = (0.0, 0.5 * hm, 0.99 * hm)
        for col, h in enumerate(hs, start=1):
            ax = axes[row, col]
            uu, xy = z0_trace(sh, h, n)
            c = closed(xy)
            ax.plot(c[:, 0], c[:, 1], "-", color="k", lw=1.4)
            ax.plot(xy[-1, 0], xy[-1, 1], "o", color="tab:red", ms=4)
            ax.plot(xy[-1, 0], -xy[-1, 1], "o", color="tab:red", ms=4)
            _mirror_lines(ax, sh, h, 1.1 * float(np.max(np.hypot(xy[:, 0], xy[:, 1]))))
            frac = ("0", "0.5", "0.99")[col - 1]
            ax.set_title(f"(b) {label}\nh = " + ("0" if h == 0 else f"{frac} h_max = {h:.4f}"), fontsize=9)
            out.csv(f"fig2b_{tag}_h{frac}hmax.csv", {"u": uu, "x": xy[:, 0], "y": xy[:, 1]})
        for ax in axes[row]:
            ax.set_aspect("equal")
            ax.axhline(0, color="0.85", lw=0.5, zorder=0)
            ax.axvline(0, color="0.85", lw=0.5, zorder=0)
        fr = (0.01, 0.1, 0.5, 0.99)
        dS = [sh.opening_area(f * hm) for f in fr]
        summary[tag] = {
            "label": label,
            "fold": fold,
            "folds_u": list(sh.folds),
            "mirror_angles_rest": gammas,
            "u_cl0": sh.u_cl0,
            "h_max": hm,
            "opening_area_at_h_over_hmax": dict(zip(map(str, fr), dS)),
            "opening_area_sign": dict(zip(map(str, fr), [int(np.sign(x)) for x in dS])),
        }
        bar.update()
    fig.suptitle(
        "Fig. 2  z = 0 traces (mirror image y -> -y included), R1 = 1, a1 = 0.7752, b = 1, c = d = 10, "
        "v0 = 0.94.\n(a) rest state with mirror-plane traces (black: fold at u_jun,1, gray: other folds); "
        "(b) h = 0, 0.5 h_max, 0.99 h_max\n(the paper's h = 0, 0.5, 1 exceed h_max = "
        f"{hm:.4f} for v0 = 0.94). Red dots: the end u = u_cl0 (gap > 0 opens, overlap < 0 closes).",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    out.png(fig, "fig2.png")
    bar.update()
    return summary
