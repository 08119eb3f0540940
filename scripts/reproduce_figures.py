#!/usr/bin/env python
"""Regenerate the paper's Figures 1-4 (banana-shaped seedpod shells) from the stated parameters.

    python scripts/reproduce_figures.py                 # docs/figures/fig1.png ... fig4.png
    python scripts/reproduce_figures.py --quick --quiet --out /tmp/figs

Writes ``fig1.png`` ... ``fig4.png``, one CSV per plotted curve (``numpy.savetxt``
with a header line naming the columns) and ``summary.json`` with the key numbers.
All files are written atomically (temporary file in the destination folder, then
``os.replace``).

Notes on the choices made (the paper's figures are blank in the source text):

* Fig. 2b: the paper deforms to h = 0, 0.5, 1, but h must stay <= h_max (0.533 for
  c = d = 10, v0 = 0.94), so h = 0, 0.5 h_max, 0.99 h_max are drawn.
* Fig. 3: h in {0, 0.26, 0.999 h_max} (the paper writes h_max = 0.52; the computed one is 0.5334);
  the energies are sampled on a grid clustered at both ends (E_b grows like sqrt(h) near 0
  and diverges at h_max).
* Fig. 4: the contour insets the paper's arrows point to are not drawn.
  Fig. 4d is ``studies.vary_R1_constant_opening``; R1 values where fsolve did not
  converge are NaN in the CSV (gaps in the plot) and null in the summary.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

import goursat_sym as gs  # noqa: E402
from goursat_sym.app import plots  # noqa: E402
from goursat_sym.atomic import write_atomic  # noqa: E402
from goursat_sym.model.families import studies  # noqa: E402

R10_VALUES = (0.71, 0.96, 1.23, 1.48, 1.73)
SECTION_COLOURS = ("tab:red", "tab:green", "gold")


# --------------------------------------------------------------------------- output helpers
class Output:
    """Atomic writers for CSV, PNG and JSON files in one folder."""

    def __init__(self, directory: Path) -> None:
        self.dir = directory
        self.dir.mkdir(parents=True, exist_ok=True)
        self.files: list[str] = []

    def csv(self, name: str, columns: dict[str, np.ndarray]) -> None:
        data = np.column_stack([np.asarray(c, dtype=float).ravel() for c in columns.values()])
        buf = io.StringIO()
        np.savetxt(buf, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
        write_atomic(self.dir / name, buf.getvalue())
        self.files.append(name)

    def png(self, fig: plt.Figure, name: str, dpi: int = 130) -> None:
        buf = io.BytesIO()
        try:
            fig.savefig(buf, format="png", dpi=dpi)
        finally:
            plt.close(fig)
        write_atomic(self.dir / name, buf.getvalue())
        self.files.append(name)

    def json(self, name: str, obj: dict) -> None:
        write_atomic(self.dir / name, json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n")
        self.files.append(name)


def _jsonable(x):  # noqa: ANN001, ANN202
    """Plain Python types for json; NaN/inf become None."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


# --------------------------------------------------------------------------- geometry helpers
def u_grid(sh: gs.Banana, n: int) -> np.ndarray:
    """u on [0, u_cl0] with the junctions and folds included (the trace has corners there)."""
    lo, hi = sh.surface.u_range
    extra = [x for x in (sh.u_jun1, sh.u_jun2, *sh.folds) if lo < x < hi]
    return np.union1d(np.linspace(lo, hi, n), extra)


def z0_trace(sh: gs.Banana, h: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """u and the (x, y) points of the z = 0 trace (v = 0) at deformation h (half contour)."""
    uu = u_grid(sh, n)
    return uu, sh.surface.points(uu, 0.0, h)[:, :2]


def closed(xy: np.ndarray) -> np.ndarray:
    """Half contour followed by its mirror image y -> -y (traversed backwards)."""
    mirror = xy[::-1] * np.array([1.0, -1.0])
    return np.vstack([xy, mirror])


def shell_mesh(sh: gs.Banana, h: float, nu: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of the shell and of its mirror image y -> -y."""
    verts, tri = sh.surface.mesh(h, nu, nv)
    mirror = verts * np.array([1.0, -1.0, 1.0])
    return np.vstack([verts, mirror]), np.vstack([tri, tri + len(verts)])


def draw_shell(ax, verts: np.ndarray, tri: np.ndarray, colour: str = "lightsteelblue",  # noqa: ANN001
               z_scale: float = 1.0) -> None:
    """plot_trisurf with equal axis scales (the z axis drawn z_scale times shorter if z_scale < 1)."""
    ax.plot_trisurf(verts[:, 0], verts[:, 1], verts[:, 2], triangles=tri, color=colour, linewidth=0.0,
                    antialiased=True, shade=True)
    span = np.ptp(verts, axis=0) * np.array([1.0, 1.0, z_scale])
    ax.set_box_aspect(np.maximum(span, 1e-3 * span.max()))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


def mesh_csv(out: Output, name: str, sh: gs.Banana, h: float, nu: int, nv: int) -> None:
    uu = np.linspace(*sh.surface.u_range, nu)
    vv = np.linspace(*sh.surface.v_range, nv)
    U, V = np.meshgrid(uu, vv, indexing="ij")
    P = sh.surface.points(U.ravel(), V.ravel(), h)
    out.csv(name, {"u": U.ravel(), "v": V.ravel(), "x": P[:, 0], "y": P[:, 1], "z": P[:, 2]})


def grays(values) -> list[str]:  # noqa: ANN001
    """Gray levels, darker for larger values (0.75 = light gray ... 0 = black)."""
    v = np.asarray(values, dtype=float)
    order = np.argsort(np.argsort(v))
    n = max(len(v) - 1, 1)
    return [str(0.75 * (1.0 - k / n)) for k in order]


def clustered(top: float, n: int) -> np.ndarray:
    """n points on [0, top], clustered at both ends."""
    return top * 0.5 * (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n)))


# --------------------------------------------------------------------------- figures
def figure1(out: Output, quick: bool, bar: tqdm) -> dict:
    sh = gs.banana(0.58, 0.7752, 0.7752, 0.5, 10, 30, 0.94, fold="jun1")
    nu, nv = (40, 24) if quick else (120, 60)
    fig = plt.figure(figsize=(12, 6.5))
    for k, h in enumerate((0.0, 0.05)):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        verts, tri = shell_mesh(sh, h, nu, nv)
        draw_shell(ax, verts, tri, z_scale=0.4)
        # coordinate lines through the saddle point: u (gray dashed, v = 0) and v (black dashed, u = 0)
        uu = u_grid(sh, 200)
        pu = sh.surface.points(uu, 0.0, h)
        vv = np.linspace(*sh.surface.v_range, 200)
        pv = sh.surface.points(0.0, vv, h)
        for sign in (1.0, -1.0):
            ax.plot(pu[:, 0], sign * pu[:, 1], pu[:, 2], "--", color="0.45", lw=1.3, zorder=10)
        ax.plot(pv[:, 0], pv[:, 1], pv[:, 2], "--", color="k", lw=1.3, zorder=10)
        ax.set_title(f"({'Left' if k == 0 else 'Right'}) {'rest state' if h == 0 else 'deformed'} h = {h:g}")
        ax.view_init(elev=20, azim=-50)
        mesh_csv(out, f"fig1b_surface_h{h:g}.csv", sh, h, nu, nv)
        out.csv(f"fig1b_uline_h{h:g}.csv", {"u": uu, "x": pu[:, 0], "y": pu[:, 1], "z": pu[:, 2]})
        out.csv(f"fig1b_vline_h{h:g}.csv", {"v": vv, "x": pv[:, 0], "y": pv[:, 1], "z": pv[:, 2]})
        bar.update()
    fig.suptitle("Fig. 1b  folded Goursat surface: R1=0.58, a1=a2=0.7752, b=0.5, c=10, d=30, v0=0.94, "
                 "fold at u_jun,1\n(mirror image y -> -y included; z axis drawn 2.5x shorter). "
                 "Dashed: u line v = 0 (gray), v line u = 0 (black) through the saddle point", fontsize=10)
    fig.tight_layout(rect=(0, 0.01, 1, 0.93))
    out.png(fig, "fig1.png")
    bar.update()
    return {"h_max": sh.h_max, "u_jun1": sh.u_jun1, "u_cl0": sh.u_cl0, "folds": list(sh.folds)}


FIG2_CONFIGS = (
    ("(1) eps = 1, no fold", (1, 0.7752, 0.7752, 1, 10, 10, 0.94), "none"),
    ("(2) fold at u_jun,1", (1, 0.7752, 0.7752, 1, 10, 10, 0.94), "jun1"),
    ("(3) fold at u = 1.5", (1, 0.7752, 0.7752, 1, 10, 10, 0.94), 1.5),
    ("(4) a2 = 0.5, tangent fold", (1, 0.7752, 0.5, 1, 10, 10, 0.94), "tangent"),
)


def _mirror_lines(ax, sh: gs.Banana, h: float, radius: float) -> list[float]:  # noqa: ANN001
    """Mirror-plane traces: lines from the origin at the polar angle theta(u_fold, h) (and its mirror)."""
    angles = []
    for uf in sh.folds:
        g = float(sh.surface.theta(uf, h))
        angles.append(g)
        colour = "k" if math.isclose(uf, sh.u_jun1, rel_tol=0, abs_tol=1e-12) else "0.55"
        for sgn in (1.0, -1.0):
            ax.plot([0.0, radius * math.cos(g)], [0.0, sgn * radius * math.sin(g)], color=colour, lw=1.0)
    return angles


def figure2(out: Output, quick: bool, bar: tqdm) -> dict:
    n = 200 if quick else 800
    fig, axes = plt.subplots(4, 4, figsize=(14, 13))
    summary = {}
    for row, (label, params, fold) in enumerate(FIG2_CONFIGS):
        sh = gs.banana(*params, fold=fold)
        goursat = gs.banana(*params, fold="none")
        hm = sh.h_max
        tag = f"config{row + 1}"
        # (a) rest trace, with the Goursat (eps = 1) trace dashed on the same u range for (2)-(4)
        ax = axes[row, 0]
        uu, xy = z0_trace(sh, 0.0, n)
        if fold != "none":
            ug = uu[uu <= goursat.surface.u_range[1]]
            xyg = goursat.surface.points(ug, 0.0, 0.0)[:, :2]
            c = closed(xyg)
            ax.plot(c[:, 0], c[:, 1], "--", color="tab:blue", lw=1.0, label="Goursat eps = 1")
            out.csv(f"fig2a_{tag}_goursat.csv", {"u": ug, "x": xyg[:, 0], "y": xyg[:, 1]})
        c = closed(xy)
        ax.plot(c[:, 0], c[:, 1], "-", color="tab:blue" if fold == "none" else "k", lw=1.6, label="z = 0 trace")
        radius = 1.1 * float(np.max(np.hypot(xy[:, 0], xy[:, 1])))
        gammas = _mirror_lines(ax, sh, 0.0, radius)
        out.csv(f"fig2a_{tag}_rest.csv", {"u": uu, "x": xy[:, 0], "y": xy[:, 1]})
        ax.set_title(f"(a) {label}\nh = 0" + (f", gamma = {', '.join(f'{g:.4f}' for g in gammas)}" if gammas else ""),
                     fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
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
    fig.suptitle("Fig. 2  z = 0 traces (mirror image y -> -y included), R1 = 1, a1 = 0.7752, b = 1, c = d = 10, "
                 "v0 = 0.94.\n(a) rest state with mirror-plane traces (black: fold at u_jun,1, gray: other folds); "
                 "(b) h = 0, 0.5 h_max, 0.99 h_max\n(the paper's h = 0, 0.5, 1 exceed h_max = "
                 f"{hm:.4f} for v0 = 0.94). Red dots: the end u = u_cl0 (gap > 0 opens, overlap < 0 closes).",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    out.png(fig, "fig2.png")
    bar.update()
    return summary


def figure3(out: Output, quick: bool, bar: tqdm) -> dict:
    sh = gs.banana(1, 0.7752, 0.7752, 1, 10, 10, 0.94, fold="jun1")
    hm = sh.h_max
    h_sections = (0.0, 0.26, 0.999 * hm)
    nu, nv = (40, 24) if quick else (100, 50)
    n_trace = 200 if quick else 600
    n_h = 12 if quick else 60
    fig = plt.figure(figsize=(16, 9))
    gsp = fig.add_gridspec(2, 12, height_ratios=(1.15, 1.0))
    sec_ax = fig.add_subplot(gsp[1, 0:3])
    for k, (h, colour) in enumerate(zip(h_sections, SECTION_COLOURS)):
        ax = fig.add_subplot(gsp[0, 4 * k:4 * k + 4], projection="3d")
        verts, tri = shell_mesh(sh, h, nu, nv)
        draw_shell(ax, verts, tri)
        uu, xy = z0_trace(sh, h, n_trace)
        c = closed(xy)
        ax.plot(c[:, 0], c[:, 1], np.zeros(len(c)), color=colour, lw=2.0, zorder=10)
        ax.set_title(f"(a) h = {h:.4g}" + (" = 0.999 h_max" if k == 2 else ""), fontsize=10)
        ax.view_init(elev=25, azim=-70)
        sec_ax.plot(c[:, 0], c[:, 1], color=colour, lw=1.5, label=f"h = {h:.4g}")
        hlabel = ("0", "0.26", "0.999hmax")[k]
        mesh_csv(out, f"fig3a_surface_h{hlabel}.csv", sh, h, nu, nv)
        out.csv(f"fig3b_section_h{hlabel}.csv", {"u": uu, "x": xy[:, 0], "y": xy[:, 1]})
        bar.update()
    sec_ax.set_aspect("equal")
    sec_ax.set_title("(b) horizontal sections z = 0", fontsize=10)
    sec_ax.set_xlabel("x")
    sec_ax.set_ylabel("y")
    sec_ax.legend(fontsize=7)

    hs = clustered(0.999 * hm, n_h)
    k_mer, k_long = sh.saddle_curvatures(hs)
    k_mer, k_long = np.broadcast_to(k_mer, hs.shape), np.broadcast_to(k_long, hs.shape)
    out.csv("fig3c_meridional_curvature.csv", {"h": hs, "k_meridional": k_mer})
    out.csv("fig3d_longitudinal_curvature.csv", {"h": hs, "k_longitudinal": k_long})
    for slot, y, name, letter in ((gsp[1, 3:6], k_mer, "meridional", "c"), (gsp[1, 6:9], k_long, "longitudinal", "d")):
        ax = fig.add_subplot(slot)
        ax.plot(hs, y, "k-")
        ax.axvline(hm, color="0.6", ls=":", lw=0.8)
        ax.set_xlabel("h")
        ax.set_ylabel(f"k_{name[:4]}")
        ax.set_title(f"({letter}) {name} curvature at the saddle point", fontsize=10)
    bar.update()

    Eb = np.asarray(sh.surface.bending_energy(hs, rtol=1e-6), dtype=float)
    Ef = np.asarray(sh.surface.fold_energy(hs, rtol=1e-6), dtype=float)
    Et = Eb + Ef
    out.csv("fig3e_energy.csv", {"h": hs, "E_b": Eb, "E_fold": Ef, "E_total": Et})
    ax = fig.add_subplot(gsp[1, 9:12])
    plots.energy_lines(ax, hs, Eb, Ef, paper_style=True)
    ax.axvline(hm, color="0.6", ls=":", lw=0.8)
    ax.set_ylabel("energy")
    ax.set_title("(e) energies (nu = 0.3, sigma = 2/sqrt 3)", fontsize=10)
    bar.update()
    fig.suptitle(f"Fig. 3  R1 = 1, a1 = a2 = 0.7752, b = 1, c = d = 10, v0 = 0.94, fold at u_jun,1; "
                 f"h_max = {hm:.4f}, lambda_max = {sh.lambda_max:.5f}", fontsize=11)
    fig.tight_layout(rect=(0, 0.01, 1, 0.93))
    out.png(fig, "fig3.png")
    bar.update()
    km0, kl0 = sh.saddle_curvatures(0.0)
    km1, kl1 = sh.saddle_curvatures(0.999 * hm)
    return {
        "h_max": hm,
        "lambda_max": sh.lambda_max,
        "u_cl0": sh.u_cl0,
        "saddle_curvatures": {
            "h=0": {"meridional": float(km0), "longitudinal": float(kl0)},
            "h=0.999hmax": {"meridional": float(km1), "longitudinal": float(kl1)},
        },
        "energies_at_0.999hmax": {"E_b": float(Eb[-1]), "E_fold": float(Ef[-1]), "E_total": float(Et[-1])},
    }


def _curve_summary(curves: list, key: str) -> list[dict]:
    rows = []
    for c in curves:
        i = c.i_max
        sh = c.shell
        rows.append({"R1": sh.R1, key: getattr(sh, key), "h_max": sh.h_max, "h_at_max": c.h[i],
                     "max_dS_bar": c.dS_bar[i], "one_minus_lambda_at_max": c.one_minus_lambda[i], "W_at_max": c.W[i]})
    return rows


def _plot_curves(ax, curves: list, x: str, key: str) -> None:  # noqa: ANN001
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


def figure4(out: Output, quick: bool, bar: tqdm) -> dict:
    n = 12 if quick else 48
    ratios = np.linspace(0.1, 1.9, 4 if quick else 10)
    fig, axes = plt.subplots(2, 2, figsize=(12, 10))
    cd = studies.vary_d(n=n)
    bar.update()
    cb = studies.vary_b(n=n)
    bar.update()
    for c in cd:
        out.csv(f"fig4ab_vary_d_R1_{c.shell.R1:g}.csv",
                {"h": c.h, "one_minus_lambda": c.one_minus_lambda, "dS_bar": c.dS_bar, "E_b": c.E_b,
                 "E_fold": c.E_fold, "W": c.W})
    for c in cb:
        out.csv(f"fig4c_vary_b_R1_{c.shell.R1:g}.csv",
                {"h": c.h, "one_minus_lambda": c.one_minus_lambda, "dS_bar": c.dS_bar, "E_b": c.E_b,
                 "E_fold": c.E_fold, "W": c.W})
    _plot_curves(axes[0, 0], cd, "lambda", "d")
    axes[0, 0].set_title("(a) vary d = 10/R1^2 (b = 0.5): dS_bar vs 1 - lambda", fontsize=10)
    _plot_curves(axes[0, 1], cd, "W", "d")
    axes[0, 1].set_title("(b) vary d = 10/R1^2 (b = 0.5): dS_bar vs W", fontsize=10)
    _plot_curves(axes[1, 0], cb, "W", "b")
    axes[1, 0].set_title("(c) vary b = 1/R1^2 (d = 50): dS_bar vs W", fontsize=10)

    ax = axes[1, 1]
    d_values = [10.0 / r**2 for r in R10_VALUES]
    fig4d = {}
    for R10, g in zip(R10_VALUES, grays(d_values)):
        bar.set_postfix_str(f"4d R1,0 = {R10:g}")
        st = studies.vary_R1_constant_opening(R10, ratios=ratios)
        ok = np.isfinite(st.W)
        Wn = st.W / np.nanmin(st.W) if ok.any() else np.full_like(st.W, np.nan)
        out.csv(f"fig4d_R10_{R10:g}.csv", {"R1": st.R1, "alpha1": st.alpha1, "alpha2": st.alpha2, "W": st.W,
                                          "W_normalised": Wn, "residual": st.residual})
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
    ax.set_title("(d) constant Vol and dS(h*): W(h*) / min W vs R1 (b = 1, d = 10/R1,0^2)\n"
                 "missing points: fsolve did not converge", fontsize=10)
    ax.legend(fontsize=7)
    fig.suptitle("Fig. 4  a1,0 = 0.54, a2,0 = 0.37, c = 10, v0 = 0.94, tangent fold; "
                 "gray darker with d (a, b, d) or b (c); dots: maximal opening", fontsize=11)
    fig.tight_layout(rect=(0, 0.01, 1, 0.93))
    out.png(fig, "fig4.png")
    bar.update()
    return {"fig4ab_vary_d": _curve_summary(cd, "d"), "fig4c_vary_b": _curve_summary(cb, "b"), "fig4d": fig4d}


# --------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/figures"), help="output folder (default docs/figures)")
    ap.add_argument("--quick", action="store_true", help="coarse grids (for tests)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    ap.add_argument("--only", default=None, help="comma-separated subset, e.g. fig1,fig3 (default: all)")
    args = ap.parse_args(argv)
    only = None if args.only is None else {x.strip() for x in args.only.split(",") if x.strip()}
    t0 = time.perf_counter()
    verbose = not args.quiet and sys.stderr.isatty()
    out = Output(args.out)
    summary: dict = {"quick": args.quick}
    timings: dict[str, float] = {}
    steps = (("fig1", 3, lambda bar: figure1(out, args.quick, bar)),
             ("fig2", 5, lambda bar: figure2(out, args.quick, bar)),
             ("fig3", 6, lambda bar: figure3(out, args.quick, bar)),
             ("fig4", 3 + len(R10_VALUES), lambda bar: figure4(out, args.quick, bar)))
    for name, total, fn in steps:
        if only is not None and name not in only:
            continue
        t = time.perf_counter()
        with tqdm(total=total, desc=name, disable=not verbose) as bar:
            summary[name] = fn(bar)
        timings[name] = round(time.perf_counter() - t, 2)
    wall = time.perf_counter() - t0
    summary["wall_time_s"] = {**timings, "total": round(wall, 2)}
    out.json("summary.json", summary)
    print(f"wrote {len(out.files)} files to {args.out}")
    print(f"wall time: {wall:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
