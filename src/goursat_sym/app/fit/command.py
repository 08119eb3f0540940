"""``goursat-sym fit SCENE --points scan.ply``: fit a scene's family to a scan, write the fitted scene and residuals.

Files (in ``out``): ``<scene>_fit.toml``, the fitted scene (:func:`.scene_io.fitted_scene`; ``goursat-sym run``
computes its mesh and points at the fitted h), and ``<scene>_residuals.vtu``, the scan's points (with its
triangles, if it had any) carrying the point fields ``distance`` (signed, to the fitted surface), ``u`` and
``v`` (the foot points).  Both are built before either is written; each is written atomically.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ...atomic import write_atomic
from ..export import write_points
from ..scene import Scene, parse_scene
from .result import FitResult
from .scan import read_scan
from .scene_io import fitted_scene, scene_document, scene_family
from .solve import fit

__all__ = ["run_fit", "parse_wrt"]


def parse_wrt(text: str | None) -> tuple[str, ...] | None:
    """``"c,h"`` -> ("c", "h"); None -> None (every differentiable parameter and h)."""
    if text is None:
        return None
    return tuple(x.strip() for x in text.split(",") if x.strip())


def run_fit(
    scene: Scene,
    points: str | Path,
    wrt: Sequence[str] | None = None,
    rigid: bool = False,
    h: float | None = None,
    out: str | Path = ".",
) -> tuple[FitResult, dict[str, Path]]:
    """Fit ``scene``'s family to the scan ``points`` (module docstring); returns the result and the files written."""
    scan = read_scan(points)  # first: a missing or bad file fails before any kernel is loaded
    doc = scene_document(scene)
    family, start, table = scene_family(scene, doc)
    if h is not None:
        start = {**start, "h": h}
    r = fit(family, scan, wrt=wrt, start=start, rigid=rigid)
    text = fitted_scene(scene, doc, table, r, str(points))
    parse_scene(text, name=f"{scene.name}_fit")  # the written scene reads back (a SceneError otherwise)
    outdir = Path(out)
    fields = {"distance": r.residuals, "u": r.uv[0], "v": r.uv[1]}
    written = {
        "scene": write_atomic(outdir / f"{scene.name}_fit.toml", text),
        "residuals": write_points(outdir / f"{scene.name}_residuals.vtu", scan.points, scan.triangles, fields),
    }
    return r, written
