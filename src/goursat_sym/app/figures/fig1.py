"""Fig. 1b: the folded Goursat surface at rest and deformed, with the coordinate lines through the saddle point."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...model.families import banana
from .common import Output, new_figure
from .geometry import draw_shell, mesh_csv, shell_mesh, u_grid

__all__ = ["STEPS", "render"]

#: Progress steps of :func:`render` (one per panel, one for the PNG).
STEPS = 3


def render(out: Output, quick: bool, bar: Any) -> dict[str, Any]:
    """Draw ``fig1.png`` and write its CSVs into ``out``; return the key numbers for ``summary.json``."""
    sh = banana(0.58, 0.7752, 0.7752, 0.5, 10, 30, 0.94, fold="jun1")
    n_u, n_v = (40, 24) if quick else (120, 60)
    fig = new_figure((12, 6.5))
    for k, h in enumerate((0.0, 0.05)):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        verts, tri = shell_mesh(sh, h, n_u, n_v)
        draw_shell(ax, verts, tri, z_scale=0.4)
        # coordinate lines through the saddle point: u (gray dashed, v = 0) and v (black dashed, u = 0)
        uu = u_grid(sh, 200)
        pu = sh.surface.points(uu, 0.0, h)
        vv = np.linspace(*sh.surface.v_range, 200)  # type: ignore[call-overload, misc]  # not None once built
        pv = sh.surface.points(0.0, vv, h)
        for sign in (1.0, -1.0):
            ax.plot(pu[:, 0], sign * pu[:, 1], pu[:, 2], "--", color="0.45", lw=1.3, zorder=10)
        ax.plot(pv[:, 0], pv[:, 1], pv[:, 2], "--", color="k", lw=1.3, zorder=10)
        ax.set_title(f"({'Left' if k == 0 else 'Right'}) {'rest state' if h == 0 else 'deformed'} h = {h:g}")
        ax.view_init(elev=20, azim=-50)
        mesh_csv(out, f"fig1b_surface_h{h:g}.csv", sh, h, n_u, n_v)
        out.csv(f"fig1b_uline_h{h:g}.csv", {"u": uu, "x": pu[:, 0], "y": pu[:, 1], "z": pu[:, 2]})
        out.csv(f"fig1b_vline_h{h:g}.csv", {"v": vv, "x": pv[:, 0], "y": pv[:, 1], "z": pv[:, 2]})
        bar.update()
    fig.suptitle(
        "Fig. 1b  folded Goursat surface: R1=0.58, a1=a2=0.7752, b=0.5, c=10, d=30, v0=0.94, "
        "fold at u_jun,1\n(mirror image y -> -y included; z axis drawn 2.5x shorter). "
        "Dashed: u line v = 0 (gray), v line u = 0 (black) through the saddle point",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.01, 1, 0.93))
    out.png(fig, "fig1.png")
    bar.update()
    return {"h_max": sh.h_max, "u_jun1": sh.u_jun1, "u_cl0": sh.u_cl0, "folds": list(sh.folds)}
