"""Constants shared by every layer (no imports from the package).

>>> round(SIGMA, 12)
1.154700538379
"""

from __future__ import annotations

import math

__all__ = [
    "VERSION",
    "SIGMA",
    "FOLD_KINDS",
    "MESH_FORMATS",
    "MESH_FIELD_FORMATS",
    "BANANA_DEFAULTS",
    "FIG4_DEFAULTS",
    "SCENE_DEFAULTS",
    "POISSON",
]

#: The package version (``pyproject.toml`` reads it from here).
VERSION = "0.2.0"

#: The fold constant of the paper (Fig. 3 caption: sigma = 2/sqrt(3)).
SIGMA: float = 2.0 / math.sqrt(3.0)

#: Default Poisson's ratio.
POISSON: float = 0.3

#: Named fold options of the banana family (or a number: the fold position).
FOLD_KINDS: tuple[str, ...] = ("none", "jun1", "jun2", "tangent")

#: Mesh file formats, and those that can carry point data (K, H, k1, k2, density).
MESH_FORMATS: tuple[str, ...] = ("vtu", "vtk", "ply", "obj", "stl")
MESH_FIELD_FORMATS: tuple[str, ...] = ("vtu", "vtk")

#: The banana of Fig. 3 (closing shell), the default of scenes and the CLI.
BANANA_DEFAULTS: dict[str, float | str] = {
    "R1": 1.0,
    "alpha1": 0.7752,
    "alpha2": 0.7752,
    "b": 1.0,
    "c": 10.0,
    "d": 10.0,
    "v0": 0.94,
    "fold": "none",
}

#: The defaults of a registered family in a scene's table named after it (``[banana]``: the Fig. 3 shell), by name.
SCENE_DEFAULTS: dict[str, dict[str, float | str]] = {"banana": BANANA_DEFAULTS}

#: The biomimetic banana family of Fig. 4 (tangent fold): the shape parameters a sweep may leave out
#: (R1, b and d vary along the figure and have no default).
FIG4_DEFAULTS: dict[str, float | str] = {"alpha1": 0.54, "alpha2": 0.37, "c": 10.0, "v0": 0.94, "fold": "tangent"}
