"""The plotly figure of the interactive view: a Mesh3d shell, fold lines, an E(h) panel, one frame per h.

Trace order: 0 the shell (Mesh3d), then the fold lines (Scatter3d, only with
folds), then the bending / fold / total curves and the marker trace (only with
energies).  Each frame restyles the shell (x, y, z, intensity), the fold lines
and the marker; the triangles (i, j, k), the colour scale and the curves are
given once in the base figure.  Float arrays are float32 numpy arrays, which
plotly >= 6 writes as base64 typed arrays (``{"dtype": "f4", "bdata": ...}``).

With the mirror the shell and the fold lines hold one half
(:func:`mirrored_traces` names them): the page appends the image y -> -y
(:mod:`goursat_sym.app.view.mirror`); the scene box already spans it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .frames import ViewFrames, colour_range

__all__ = ["build_figure", "mirrored_traces", "triangle_dtype", "SHELL_DOMAIN"]

#: Horizontal share of the 3-D scene; the E(h) panel sits to its right.
SHELL_DOMAIN = (0.0, 0.66)
_CURVES = (
    ("bending", "bending", "#1f77b4", "dot"),
    ("fold", "fold", "#ff7f0e", "dash"),
    ("total", "total", "#222222", "solid"),
)


def triangle_dtype(n_vertices: int) -> type[np.integer[Any]]:
    """The triangle indices' dtype for ``n_vertices`` vertices: uint16 ("u2", half the bytes) when they fit."""
    return np.uint16 if n_vertices <= 1 << 16 else np.int32


def mirrored_traces(fr: ViewFrames) -> tuple[int, ...]:
    """The base traces the page completes by their mirror image: the shell and the fold lines (when drawn)."""
    if not fr.mirror:
        return ()
    return (0, 1) if fr.folds.shape[1] else (0,)


def _finite_or_none(x: np.ndarray) -> list[float | None]:
    return [float(t) if np.isfinite(t) else None for t in np.asarray(x, dtype=np.float64)]


def _frame_traces(go: Any, fr: ViewFrames, k: int, lo: float, hi: float) -> list[Any]:
    """What frame k restyles: the shell's vertices and colours, the fold lines, the E(h) markers."""
    V = fr.vertices[k]
    out = [go.Mesh3d(x=V[:, 0], y=V[:, 1], z=V[:, 2], intensity=np.clip(fr.values[k], lo, hi).astype(np.float32))]
    if fr.folds.shape[1]:
        P = fr.folds[k]
        out.append(go.Scatter3d(x=P[:, 0], y=P[:, 1], z=P[:, 2]))
    if fr.energies:
        i = int(fr.frame_index[k])
        ys = np.array([fr.energies[name][i] for name, *_ in _CURVES])
        out.append(go.Scatter(x=[float(fr.hs[k])] * ys.size, y=_finite_or_none(ys)))
    return out


def _scene_box(fr: ViewFrames) -> dict[str, Any]:
    """Fixed axis ranges over all frames and the mirror image (the shell moves inside a still box), equal scales."""
    V = fr.vertices.reshape(-1, 3).astype(np.float64)
    lo, hi = V.min(axis=0), V.max(axis=0)
    if fr.mirror:  # the image y -> -y spans [-hi_y, -lo_y]
        lo[1], hi[1] = min(lo[1], -hi[1]), max(hi[1], -lo[1])
    span = np.maximum(hi - lo, 1e-9 * max(float(np.max(np.abs(V))), 1.0))
    pad = 0.02 * float(span.max())
    lo, hi, span = lo - pad, hi + pad, span + 2 * pad
    ratio = span / span.max()
    axes = {f"{c}axis": dict(range=[float(lo[n]), float(hi[n])], autorange=False, title=c) for n, c in enumerate("xyz")}
    return dict(
        aspectmode="manual",
        aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
        domain=dict(x=list(SHELL_DOMAIN), y=[0.12, 1.0]),
        uirevision="keep",
        camera=dict(eye=dict(x=1.15, y=-1.25, z=0.75)),
        **axes,
    )


def _slider(fr: ViewFrames, names: list[str]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    still = {"frame": {"duration": 0, "redraw": True}, "mode": "immediate", "transition": {"duration": 0}}
    steps = [dict(method="animate", label=f"{float(h):.4g}", args=[[n], still]) for h, n in zip(fr.hs, names)]
    sliders = [
        dict(
            active=0,
            steps=steps,
            x=0.02,
            len=0.62,
            y=0.02,
            xanchor="left",
            yanchor="bottom",
            currentvalue=dict(prefix="h = ", font=dict(size=14)),
            pad=dict(t=10, b=10),
        )
    ]
    play = {
        "frame": {"duration": 250, "redraw": True},
        "fromcurrent": True,
        "transition": {"duration": 0},
        "mode": "immediate",
    }
    buttons = [
        dict(
            type="buttons",
            direction="left",
            x=0.02,
            y=0.13,
            xanchor="left",
            yanchor="bottom",
            showactive=False,
            pad=dict(r=6, t=0),
            buttons=[
                dict(label="Play", method="animate", args=[None, play]),
                dict(label="Pause", method="animate", args=[[None], still]),
            ],
        )
    ]
    return sliders, buttons


def build_figure(go: Any, fr: ViewFrames, field_label: str, title: str) -> Any:
    """The plotly Figure (``go`` is ``plotly.graph_objects``)."""
    lo, hi = colour_range(fr.values)
    base = _frame_traces(go, fr, 0, lo, hi)
    shell = base.pop(0)
    tri = fr.triangles.astype(triangle_dtype(fr.vertices.shape[1]))
    shell.update(
        i=tri[:, 0],
        j=tri[:, 1],
        k=tri[:, 2],
        cmin=lo,
        cmax=hi,
        colorscale="Viridis",
        name="shell",
        showscale=True,
        flatshading=False,
        colorbar=dict(
            title=dict(text=field_label, side="right"), x=SHELL_DOMAIN[1] + 0.005, len=0.75, y=0.56, thickness=14
        ),
        lighting=dict(ambient=0.55, diffuse=0.7, specular=0.15, roughness=0.6),
        hovertemplate="x %{x:.4g}<br>y %{y:.4g}<br>z %{z:.4g}<br>value %{intensity:.4g}<extra></extra>",
    )
    data = [shell]
    if fr.folds.shape[1]:
        fold = base.pop(0)
        fold.update(mode="lines", line=dict(color="#d62728", width=5), name="folds", hoverinfo="skip", showlegend=False)
        data.append(fold)
    layout: dict[str, Any] = {}
    if fr.energies:
        for name, label, colour, dash in _CURVES:
            data.append(
                go.Scatter(
                    x=fr.energy_h,
                    y=_finite_or_none(fr.energies[name]),
                    mode="lines",
                    name=label,
                    line=dict(color=colour, dash=dash, width=2),
                    xaxis="x",
                    yaxis="y",
                )
            )
        marker = base.pop(0)
        marker.update(
            mode="markers",
            name="at h",
            showlegend=False,
            xaxis="x",
            yaxis="y",
            cliponaxis=False,
            marker=dict(size=10, color=[c for _, _, c, _ in _CURVES], line=dict(color="white", width=1)),
        )
        data.append(marker)
        layout.update(
            xaxis=dict(
                domain=[0.78, 0.99],
                anchor="y",
                title="h",
                range=[-0.02 * float(fr.energy_h.max()), 1.02 * float(fr.energy_h.max())],
            ),
            yaxis=dict(domain=[0.55, 0.95], anchor="x", title="energy (B = 1)", rangemode="tozero"),
            legend=dict(x=0.78, y=0.45, xanchor="left", yanchor="top"),
        )
    traces = [0] + ([1] if fr.folds.shape[1] else []) + ([len(data) - 1] if fr.energies else [])
    names = [f"frame{k}" for k in range(fr.hs.size)]
    frames = [go.Frame(name=n, traces=traces, data=_frame_traces(go, fr, k, lo, hi)) for k, n in enumerate(names)]
    sliders, buttons = _slider(fr, names)
    layout.update(
        title=dict(text=title, x=0.01, xanchor="left", font=dict(size=13)),
        scene=_scene_box(fr),
        sliders=sliders,
        updatemenus=buttons,
        margin=dict(l=0, r=10, t=70, b=0),
        height=680,
        template="plotly_white",
    )
    return go.Figure(data=data, layout=layout, frames=frames)
