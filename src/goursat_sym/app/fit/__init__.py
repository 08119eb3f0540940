"""Fitting a family to measured shapes: its parameters and h (and a rigid motion) from points or a scan.

    r = gs.fit(s, points, uv=None, wrt=("c", "h"), start={"c": 0.5, "h": 0.3})
    r.values, r.stderr, r.rms, r.residuals

With ``uv=(u, v)`` each point corresponds to the surface point S(u_i, v_i); with ``uv=None`` the points are a
cloud (a scan: PLY, STL, OBJ through meshio, CSV) matched to their nearest surface points (a k-d tree on a
mesh to start, Gauss-Newton on (u, v) to finish), optionally with a rigid motion (``rigid=True``).  Least
squares on exact Jacobians: the shape's derivatives in the parameters and h come from the sensitivity kernel
families (:mod:`goursat_sym.runtime.shape_gradient`), the motion of the domain from the family
(:meth:`~goursat_sym.model.families.Family.motion`).

Modules: :mod:`.scan` (reading points), :mod:`.rigid` (rotations), :mod:`.foot` (nearest surface points),
:mod:`.problem` (the unknowns and members), :mod:`.residuals` (residuals and Jacobians), :mod:`.solve`
(:func:`fit`), :mod:`.result` (:class:`FitResult`), :mod:`.scene_io` and :mod:`.command` (``goursat-sym fit``).
"""

from __future__ import annotations

from .result import FitResult
from .rigid import RIGID_NAMES, RigidMotion
from .scan import Scan, read_scan
from .solve import FAR, MIN_CLOUD_POINTS, RANK_RTOL, fit

__all__ = [
    "fit",
    "FitResult",
    "RigidMotion",
    "RIGID_NAMES",
    "Scan",
    "read_scan",
    "FAR",
    "MIN_CLOUD_POINTS",
    "RANK_RTOL",
]
