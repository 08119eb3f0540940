"""``fit``: a family's parameters and h (and a rigid motion) from measured points, by least squares on exact Jacobians.

SciPy's ``least_squares`` (trust-region reflective, the family's bounds, h in [0, h_max)) runs on the
residuals of :mod:`.residuals` and their exact Jacobian.  A cloud is fitted by variable projection: every
evaluation matches each point to its foot point on the current member, so the unknowns are only the
parameters, h and the rigid motion, and the Jacobian of the distances follows from the envelope theorem.

Checks before the solve, each a :class:`~goursat_sym.errors.FitError`: the points (finite, (n, 3)), their
number (more residuals than unknowns; a cloud at least :data:`MIN_CLOUD_POINTS`), the start (the family's
own checks, 0 <= h < h_max), a cloud's distance to the start member (median at most ``far`` times the
surface's size), and the Jacobian's rank at the start and at the solution (singular values below
:data:`RANK_RTOL` of the largest, columns scaled to unit length): the message names the unknowns the points
cannot determine and the combination they cannot see.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ...errors import FitError
from ...model.families import family_of
from ...runtime.validate import as_real_array
from .problem import Problem
from .residuals import CloudResiduals, UVResiduals
from .result import FitResult
from .rigid import RigidMotion
from .scan import Scan, as_points, check_fit_budget, read_scan

__all__ = ["fit", "MIN_CLOUD_POINTS", "RANK_RTOL", "FAR"]

#: Fewest points of a cloud (and more than the unknowns).
MIN_CLOUD_POINTS = 10
#: A singular value of the column-scaled Jacobian below this fraction of the largest: rank-deficient.
RANK_RTOL = 1e-8
#: The largest median distance of a cloud to the start member, relative to the surface's size.
FAR = 0.1


def fit(
    family: Any,
    points: Any,
    uv: Sequence[Any] | None = None,
    wrt: Sequence[str] | str | None = None,
    start: Mapping[str, Any] | None = None,
    rigid: bool = False,
    *,
    far: float = FAR,
    max_nfev: int = 100,
    tol: float = 1e-12,
) -> FitResult:
    """Fit a family's parameters and h to measured points.

    Parameters
    ----------
    family : GoursatSurface, str or Family
        A parametric surface (its ``params`` the parameters, their values the start), a registered family
        name, or a :class:`~goursat_sym.model.families.Family` (:func:`~goursat_sym.model.families.family_of`).
    points : array_like (n, 3), path, or Scan
        Measured points, or a scan file: PLY, STL, OBJ, VTU, VTK (meshio) or CSV (x, y, z columns).
    uv : (u, v), optional
        The surface coordinates of each point (arrays of length n): residuals S(u_i, v_i) - X_i.  None: the
        points are a cloud, matched to their nearest surface points.
    wrt : sequence of str, optional
        The unknowns among the family's differentiable parameters and ``"h"`` (default: all of them); ``()``
        with ``rigid`` fits the rigid motion alone (a registration of the points on the start member).
    start : mapping, optional
        Start values of the parameters (the others keep the family's defaults), ``"h"`` (default h_max / 4),
        and with ``rigid`` ``"rotation"`` (a rotation vector) and ``"translation"``.
    rigid : bool
        Also fit a rigid motion: the points are Q S + b (Q a rotation, b a translation).
    far : float
        A cloud whose median distance to the start member exceeds ``far`` times the surface's size is refused.
    max_nfev : int
        Most residual evaluations of the solver.
    tol : float
        ``xtol``, ``ftol`` and ``gtol`` of ``scipy.optimize.least_squares``.

    Returns
    -------
    FitResult
        ``values`` (every parameter and h), ``stderr``, ``covariance``, ``residuals``, ``rms``, ``uv``,
        ``rigid``, ``member``.

    Raises
    ------
    FitError
        See the module docstring.
    GradientError, DeformationError
        A family without a motion fitted in its parameters (fit h only); h where dS/dh diverges.

    Examples
    --------
    >>> import numpy as np, goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="1.2 + c*cos(u)", U2="sin(u)*(1 + 0.2*cos(u))", V1="cos(v)", V2="1.5*sin(v)",
    ...                       u_range=(0, 1.5), v_range=(-1, 1), params={"c": 0.3})
    >>> u, v = np.meshgrid(np.linspace(0, 1.5, 5), np.linspace(-1, 1, 5))
    >>> X = s.with_params(c=0.35).points(u.ravel(), v.ravel(), 0.4)
    >>> r = fit(s, X, uv=(u.ravel(), v.ravel()), start={"h": 0.2})
    >>> round(r.values["c"], 10), round(r.values["h"], 10)
    (0.35, 0.4)
    """
    fam = family_of(family)
    scan = points if isinstance(points, Scan) else (read_scan(points) if _is_path(points) else Scan(as_points(points)))
    X = scan.points
    problem = Problem.make(fam, wrt, start, rigid)
    n_unknowns = len(problem.names)
    if uv is not None:
        u, v = _check_uv(uv, len(X), problem)
        _check_count(3 * len(X), n_unknowns, len(X), "points with (u, v)", 1)
        res: UVResiduals | CloudResiduals = UVResiduals(problem, X, u, v)
    else:
        _check_count(len(X), n_unknowns, len(X), "points of a cloud", MIN_CLOUD_POINTS)
        res = CloudResiduals(problem, X)
    check_fit_budget(len(X), n_unknowns)
    z0 = problem.x0
    res.residuals(z0)
    st0 = res.state
    assert st0 is not None
    size = _surface_size(st0.surface, st0.h)
    if isinstance(res, CloudResiduals):
        _check_far(res, size, far)
    _check_rank(res.jacobian(z0), problem.names, "at the start")
    from scipy.optimize import least_squares

    lo, hi = problem.bounds()
    sol = least_squares(
        res.residuals,
        np.clip(z0, lo, hi),
        jac=res.jacobian,
        bounds=(lo, hi),
        method="trf",
        x_scale="jac",
        xtol=tol,
        ftol=tol,
        gtol=tol,
        max_nfev=max_nfev,
    )
    z = sol.x
    r = res.residuals(z)
    J = res.jacobian(z)
    _check_rank(J, problem.names, "at the solution")
    cov = _covariance(J, r)
    st = res.state
    assert st is not None
    values = problem.fitted_values(z)
    values["h"] = st.h
    k = 3 if isinstance(res, UVResiduals) else 1
    residuals = r.reshape(-1, 3) if k == 3 else r
    u_fit, v_fit = res.points_uv()
    return FitResult(
        values=values,
        fitted=problem.names,
        stderr={n: float(math.sqrt(max(cov[i, i], 0.0))) for i, n in enumerate(problem.names)},
        covariance=cov,
        residuals=residuals,
        rms=float(math.sqrt(np.mean(r * r))),
        uv=(np.array(u_fit), np.array(v_fit)),
        rigid=RigidMotion(st.omega, st.translation) if problem.rigid else None,
        member=st.member,
        size=size,
        nfev=int(sol.nfev),
        njev=int(sol.njev or 0),
        message=str(sol.message),
    )


def _is_path(x: Any) -> bool:
    return isinstance(x, (str, os.PathLike))


def _check_uv(uv: Any, n: int, problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(uv, (tuple, list)) or len(uv) != 2:
        raise FitError(f"uv: expected a pair (u, v) of arrays of length {n}, got {type(uv).__name__}. Pass uv=(u, v).")
    surface = problem.family.surface(problem.member(problem.values))
    out = []
    for name, a, (lo, hi) in zip("uv", uv, (surface.u_range, surface.v_range)):
        arr = as_real_array(a, f"uv {name}", FitError, "Pass real numbers.").ravel()
        if arr.shape != (n,):
            raise FitError(
                f"uv {name}: expected {n} values (one per point), got shape {arr.shape}. Pass one {name} per point."
            )
        bad = ~(np.isfinite(arr) & (arr >= lo) & (arr <= hi))
        if bad.any():
            i = int(np.argmax(bad))
            raise FitError(
                f"uv {name}: expected finite values in {name}_range [{lo!r}, {hi!r}], got {float(arr[i])!r} at point "
                f"{i}. Give each point's surface coordinates, or pass uv=None to match a cloud."
            )
        out.append(arr)
    return out[0], out[1]


def _check_count(m: int, n_unknowns: int, n_points: int, what: str, minimum: int) -> None:
    if m <= n_unknowns or n_points < minimum:
        need = max(minimum, n_unknowns + 1) if minimum > 1 else n_unknowns // 3 + 1
        raise FitError(
            f"fit: expected at least {need} {what} ({m} residuals for {n_unknowns} unknown"
            f"{'s' if n_unknowns != 1 else ''}: more "
            f"residuals than unknowns{f', and at least {minimum} points' if minimum > 1 else ''}), got "
            f"{n_points}. Give more points, or fit fewer unknowns (wrt=...)."
        )


def _surface_size(surface: Any, h: float) -> float:
    """The diagonal of the bounding box of a 17 x 17 grid of the surface at h."""
    uu, vv = surface.mesh_nodes(17, 17)
    P = surface.points(uu[:, None], vv[None, :], h).reshape(-1, 3)
    return float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))


def _check_far(res: CloudResiduals, size: float, far: float) -> None:
    assert res.feet is not None
    d = np.abs(res.feet.distance)
    med, mx = float(np.median(d)), float(np.max(d))
    if med > far * size:
        raise FitError(
            f"points: expected a cloud near the start surface (median distance at most {far:g} of its "
            f"size {size:.4g}), got a median distance {med:.4g} ({med / size:.3g} of the size) and a "
            f"largest one {mx:.4g} ({mx / size:.3g}). Check the units and the frame of the points, move "
            "them onto the surface, or start closer (start=..., with rigid=True a start rotation and "
            "translation)."
        )


def _scaled_svd(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    norms = np.linalg.norm(J, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    _, s, Vt = np.linalg.svd(J / safe, full_matrices=False)
    return norms, s, Vt


def _by_size(vec: np.ndarray, idx: Iterable[int]) -> list[int]:
    """``idx`` by decreasing |vec|, equal sizes (to 1e-6) in the unknowns' order: the same on every CPU, where
    two columns that are equal in exact arithmetic differ in their last bits."""
    idx = list(idx)
    top = max((abs(float(vec[i])) for i in idx), default=0.0) or 1.0
    return sorted(idx, key=lambda i: (-round(abs(float(vec[i])) / top, 6), i))


def _check_rank(J: np.ndarray, names: tuple[str, ...], where: str) -> None:
    if not np.all(np.isfinite(J)):
        raise FitError(
            f"fit: expected a finite Jacobian {where}, got a non-finite entry. Keep h inside (0, h_max) "
            "and the parameters inside their ranges."
        )
    norms, s, Vt = _scaled_svd(J)
    zero = [names[i] for i in np.flatnonzero(norms == 0)]
    small = np.flatnonzero(s <= RANK_RTOL * max(float(s[0]), 1e-300)) if len(s) else np.array([], dtype=int)
    if not zero and not small.size:
        return
    undetermined = list(zero)
    combos = []
    for k in small:
        vec = Vt[k] / np.where(norms > 0, norms, 1.0)  # the null direction in the unknowns themselves
        involved = [
            i
            for i in _by_size(Vt[k], range(len(names)))
            if abs(Vt[k][i]) > 0.1 * np.max(np.abs(Vt[k])) and norms[i] > 0
        ]
        undetermined += [names[i] for i in involved if names[i] not in undetermined]
        if involved:
            order = _by_size(vec, involved)
            vec = vec / vec[order[0]]
            combos.append(_combination([(float(vec[i]), names[i]) for i in order]))
    how = (
        (f"the points do not move with {', '.join(zero)}" if zero else "")
        + ("; " if zero and combos else "")
        + (
            f"they cannot see the change {'; '.join(combos[:2])}"
            f"{f' (and {len(combos) - 2} more)' if len(combos) > 2 else ''}"
            if combos
            else ""
        )
    )
    raise FitError(
        f"fit: expected points that determine every unknown, got a rank-deficient Jacobian {where} "
        f"(smallest scaled singular value {float(s[-1]) / max(float(s[0]), 1e-300):.2g}): "
        f"{', '.join(undetermined)} cannot be determined ({how}). Hold some of them (leave them out "
        "of wrt=, give their values in start=), or add points that tell them apart.",
        undetermined=tuple(undetermined),
    )


def _combination(terms: list[tuple[float, str]]) -> str:
    """``dc - 0.5 dk`` from [(1.0, "c"), (-0.5, "k")]."""
    out = ""
    for i, (a, n) in enumerate(terms):
        sign = "-" if a < 0 else "+"
        mag = "" if abs(abs(a) - 1) < 5e-4 else f"{abs(a):.3g} "
        out += (("-" if a < 0 else "") if i == 0 else f" {sign} ") + f"{mag}d{n}"
    return out


def _covariance(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """s^2 (J^T J)^-1 with s^2 = |r|^2 / (m - n), from the SVD of the column-scaled J."""
    m, n = J.shape
    norms, s, Vt = _scaled_svd(J)
    s2 = float(r @ r) / (m - n)
    inv = (Vt.T / s**2) @ Vt
    return s2 * inv / np.outer(norms, norms)
