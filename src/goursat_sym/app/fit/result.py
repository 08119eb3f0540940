"""What a fit returns: the fitted values, their standard errors, the residuals and the fitted member."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .rigid import RigidMotion

__all__ = ["FitResult"]


@dataclass(frozen=True)
class FitResult:
    """The result of :func:`goursat_sym.app.fit.fit`.

    Attributes
    ----------
    values : dict
        Every parameter of the family (fitted or held at its start value) and ``"h"``.
    fitted : tuple of str
        The unknowns, in solver order: the fitted parameters, ``"h"`` if fitted, and with a rigid motion
        ``rot_x, rot_y, rot_z, t_x, t_y, t_z``.
    stderr : dict
        The standard error of each unknown: the square roots of the diagonal of s^2 (J^T J)^-1,
        s^2 = |r|^2 / (m - n) for m residuals and n unknowns (J the exact Jacobian at the solution).
    covariance : ndarray, shape (n, n)
        s^2 (J^T J)^-1, in the order of ``fitted``.
    residuals : ndarray
        For points given with (u, v): S - X in the points' frame, shape (n_points, 3); for a cloud: the signed
        distance of each point to its foot point (along the surface normal S_u x S_v where the foot point is
        inside the domain), shape (n_points,).
    rms : float
        sqrt(mean of the squared residual components).
    uv : (ndarray, ndarray)
        The (u, v) of each point: as given, or the foot points of a cloud.
    rigid : RigidMotion or None
        The placement of the fitted surface in the points' frame (``rigid=True``).
    member : object
        The fitted member of the family (``family.build(values)``).
    size : float
        The diagonal of the bounding box of the start member at the start h (what ``far`` is measured against).
    nfev, njev : int
        Residual and Jacobian evaluations.
    message : str
        The solver's stopping reason.
    """

    values: dict[str, Any]
    fitted: tuple[str, ...]
    stderr: dict[str, float]
    covariance: np.ndarray
    residuals: np.ndarray
    rms: float
    uv: tuple[np.ndarray, np.ndarray]
    rigid: RigidMotion | None
    member: Any = field(repr=False)
    size: float
    nfev: int
    njev: int
    message: str

    @property
    def distances(self) -> np.ndarray:
        """|residual| per point, shape (n_points,)."""
        r = np.asarray(self.residuals)
        return np.abs(r) if r.ndim == 1 else np.linalg.norm(r, axis=1)

    def value(self, name: str) -> float:
        """A fitted unknown's value (a parameter, h, or a rigid-motion component)."""
        if name in self.values:
            return float(self.values[name])
        assert self.rigid is not None
        k = ("rot_x", "rot_y", "rot_z", "t_x", "t_y", "t_z").index(name)
        return float(self.rigid.rotation[k] if k < 3 else self.rigid.translation[k - 3])

    def summary(self) -> str:
        """A table: each unknown, its value and standard error; then rms and the largest distance."""
        width = max(len(n) for n in self.fitted) if self.fitted else 4
        lines = [f"{'name':<{width}s} {'value':>22s} {'stderr':>10s}"]
        for n in self.fitted:
            se = self.stderr.get(n, math.nan)
            lines.append(f"{n:<{width}s} {self.value(n):22.15g} {se:10.3g}")
        d = self.distances
        lines.append(
            f"rms {self.rms:.3g}, max distance {float(d.max(initial=0.0)):.3g} "
            f"({float(d.max(initial=0.0)) / max(self.size, 1e-300):.2g} "
            f"of the surface's size {self.size:.4g}), {len(d)} points"
        )
        return "\n".join(lines)
