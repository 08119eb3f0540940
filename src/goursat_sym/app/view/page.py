"""The view's HTML page: plotly.js, the mirror script, the figure's JSON, one self-contained file.

The page holds the figure as JSON in a ``<script type="application/json">``
element (:data:`FIGURE_ID`): ``{"data", "layout", "frames", "config",
"mirror"}``, where ``mirror`` lists the base traces stored as one half
(:func:`goursat_sym.app.view.figure.mirrored_traces`).  The page's script
``js/mirror.js`` (:data:`MIRROR_JS`) appends their image y -> -y in the base
figure and in every frame, then calls ``Plotly.newPlot`` and
``Plotly.addFrames``: the file carries each vertex once.  plotly.js is inlined
(its "gl3d" bundle when it is the installed plotly's version), so the page opens
from disk with no server and no network.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

__all__ = ["FIGURE_ID", "DIV_ID", "MIRROR_JS", "GL3D", "GL3D_VERSION", "page_html"]

#: The id of the plot's div.
DIV_ID = "goursat-view"
#: The id of the ``<script type="application/json">`` element holding the figure's JSON.
FIGURE_ID = "goursat-view-figure"
_JS = Path(__file__).with_name("js")
#: The page's script: mirrors the listed traces, then plots (mirror.js, shipped as package data).
MIRROR_JS = _JS / "mirror.js"
#: plotly.js's partial "gl3d" bundle (npm plotly.js-gl3d-dist-min, MIT licence, js/plotly-gl3d.LICENSE): scatter,
#: scatter3d, mesh3d and the rest of what a view draws, in 1.75 MB instead of the full bundle's 4.8 MB.  Used when it
#: is the plotly.js version of the installed plotly (the figure JSON then matches it), else the full bundle inlines.
GL3D = _JS / "plotly-gl3d.min.js"
GL3D_VERSION = "4.1.1"
#: plotly escapes "/" as \u002f in its JSON (with "<" and ">", so no "</script>" can appear); base64 strings hold
#: no "<", so their "/" go back to one byte (base64 has 1 "/" in 64 characters: the text is 7.8 % shorter).
_BDATA = re.compile(r'"bdata":"[^"]*"')
_CONFIG = {"displaylogo": False, "responsive": True}


def _plain_slashes(m: re.Match[str]) -> str:
    return m.group(0).replace("\\u002f", "/")


def _plotly_js() -> str:
    """The plotly.js bundle to inline: the vendored gl3d bundle when it matches the installed plotly, else plotly's."""
    from plotly.offline import get_plotlyjs, get_plotlyjs_version

    if get_plotlyjs_version() == GL3D_VERSION and GL3D.is_file():
        return GL3D.read_text(encoding="utf-8")
    return str(get_plotlyjs())


def _script(text: str, kind: str = "text/javascript", element_id: str = "") -> str:
    ident = f' id="{element_id}"' if element_id else ""
    return f'<script type="{kind}"{ident}>{text}</script>'


def page_html(fig: Any, mirror: tuple[int, ...] = ()) -> str:
    """The figure as one self-contained HTML page; the base traces ``mirror`` are completed by the page's script.

    Parameters
    ----------
    fig : plotly.graph_objects.Figure
        The page's figure (mirrored traces hold one half).
    mirror : tuple of int
        Indices of the base traces (mesh3d or scatter3d) whose image y -> -y the page appends.
    """
    from plotly.io.json import to_json_plotly

    d = fig.to_dict()
    page = {"data": d["data"], "layout": d["layout"], "frames": d.get("frames", []), "config": _CONFIG}
    page["mirror"] = list(mirror)
    figure_json = _BDATA.sub(_plain_slashes, to_json_plotly(page))
    height = d["layout"].get("height")
    style = f"height:{height}px; width:100%;" if height else "height:100vh; width:100%;"
    run = f'goursatView("{DIV_ID}", JSON.parse(document.getElementById("{FIGURE_ID}").textContent));'
    return "\n".join(
        [
            "<!doctype html>",
            "<html>",
            "<head>",
            '<meta charset="utf-8" />',
            _script("window.PlotlyConfig = {MathJaxConfig: 'local'};"),
            _script(_plotly_js()),
            _script(MIRROR_JS.read_text(encoding="utf-8")),
            "</head>",
            "<body>",
            f'<div id="{DIV_ID}" class="plotly-graph-div" style="{style}"></div>',
            _script(figure_json, "application/json", FIGURE_ID),
            _script(run),
            "</body>",
            "</html>",
        ]
    )
