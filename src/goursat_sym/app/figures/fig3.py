"""Fig. 3: the closing banana shell (three sections), its saddle-point curvatures and energies against h.

h in {0, 0.26, 0.999 h_max} (the paper writes h_max = 0.52; the computed one is 0.5334);
the energies are sampled on a grid clustered at both ends (E_b grows like sqrt(h) near 0
and diverges at h_max).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...model.families import Banana, banana
from .. import plots
from .common import SECTION_COLOURS, Output, new_figure
from .geometry import closed, clustered, draw_shell, mesh_csv, shell_mesh, z0_trace

__all__ = ["STEPS", "render"]

#: Progress steps of :func:`render` (three shells, curvatures, energies, the PNG).
STEPS = 6


def _shells(fig: Any, gsp: Any, out: Output, sh: Banana, quick: bool, bar: Any) -> None:
    """(a) the shell at three h with its z = 0 section, and (b) the three sections together."""
    h_sections = (0.0, 0.26, 0.999 * sh.h_max)
    n_u, n_v = (40, 24) if quick else (100, 50)
    n_trace = 200 if quick else 600
    sec_ax = fig.add_subplot(gsp[1, 0:3])
    for k, (h, colour) in enumerate(zip(h_sections, SECTION_COLOURS)):
        ax = fig.add_subplot(gsp[0, 4 * k : 4 * k + 4], projection="3d")
        verts, tri = shell_mesh(sh, h, n_u, n_v)
        draw_shell(ax, verts, tri)
        uu, xy = z0_trace(sh, h, n_trace)
        c = closed(xy)
        ax.plot(c[:, 0], c[:, 1], np.zeros(len(c)), color=colour, lw=2.0, zorder=10)
        ax.set_title(f"(a) h = {h:.4g}" + (" = 0.999 h_max" if k == 2 else ""), fontsize=10)
        ax.view_init(elev=25, azim=-70)
        sec_ax.plot(c[:, 0], c[:, 1], color=colour, lw=1.5, label=f"h = {h:.4g}")
        hlabel = ("0", "0.26", "0.999hmax")[k]
        mesh_csv(out, f"fig3a_surface_h{hlabel}.csv", sh, h, n_u, n_v)
        out.csv(f"fig3b_section_h{hlabel}.csv", {"u": uu, "x": xy[:, 0], "y": xy[:, 1]})
        bar.update()
    sec_ax.set_aspect("equal")
    sec_ax.set_title("(b) horizontal sections z = 0", fontsize=10)
    sec_ax.set_xlabel("x")
    sec_ax.set_ylabel("y")
    sec_ax.legend(fontsize=7)


def render(out: Output, quick: bool, bar: Any) -> dict[str, Any]:
    """Draw ``fig3.png`` and write its CSVs into ``out``; return the key numbers for ``summary.json``."""
    sh = banana(1, 0.7752, 0.7752, 1, 10, 10, 0.94, fold="jun1")
    hm = sh.h_max
    n_h = 12 if quick else 60
    fig = new_figure((16, 9))
    gsp = fig.add_gridspec(2, 12, height_ratios=(1.15, 1.0))
    _shells(fig, gsp, out, sh, quick, bar)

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
    fig.suptitle(
        f"Fig. 3  R1 = 1, a1 = a2 = 0.7752, b = 1, c = d = 10, v0 = 0.94, fold at u_jun,1; "
        f"h_max = {hm:.4f}, lambda_max = {sh.lambda_max:.5f}",
        fontsize=11,
    )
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
