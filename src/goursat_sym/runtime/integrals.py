"""The integrals of the energies and forces: a grid density, the adaptive surface and line integrals.

* :func:`grid_density`: a weighted sum of the output columns of a tensor-grid
  kernel family (``bending``, ``bending_dh``) on u x v, checked finite.
* :func:`surface_integral`: its integral over u_range x v_range by the
  adaptive Gauss-Kronrod cells of :func:`.cubature.adapt`, with the
  :class:`~goursat_sym.errors.AccuracyWarning` that names where and why a
  budget ran out.
* :func:`line_integral`: adaptive Gauss-Kronrod (7, 15) panels in one
  variable (the fold lines): the panels within 1/4 of the largest
  Kronrod-Gauss difference halved until the sum is below rtol |Q|.

The energies (:mod:`.energy`) and their h-derivatives (:mod:`.force`) use the
same three, so a change of the scheme reaches both.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import AccuracyWarning, NonFiniteError
from ..warn import warn
from .compiled import CompiledSurface
from .cubature import Cells, adapt, adapt_many
from .panels import refine
from .quadrature import kronrod_panels

__all__ = [
    "Integral",
    "MAX_ITER",
    "MAX_NODES",
    "grid_density",
    "surface_integral",
    "surface_integrals",
    "line_integral",
    "initial_size",
]

MAX_ITER = 40
MAX_NODES = 4_000_000


@dataclass(frozen=True)
class Integral:
    """An integral value, its error estimate and the number of integrand evaluations."""

    value: float
    error: float
    nodes: int


def grid_density(
    cs: CompiledSurface, h: float, family: str, weights: Mapping[str, float], what: str, threads: int = 1
) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``fn(u, v)``: sum of weights[name] x output ``name`` of ``family``'s grid driver on u x v (checked finite)."""
    coef = np.array([weights.get(name, 0.0) for name in cs.kernels.outputs(family)])

    def fn(uf: np.ndarray, vf: np.ndarray) -> np.ndarray:
        out = cs.kernels.grid(
            family, cs.param_values, cs.piece_index(uf), uf, vf, h, cs.structure.eps_at(uf), threads=threads
        )
        dens = out @ coef  # any memory layout of out; the result is contiguous
        if not math.isfinite(float(dens.sum())):
            bad = ~np.isfinite(dens)
            if bad.any():
                i = int(np.argmax(bad))
                raise NonFiniteError(
                    f"{what}: expected finite values, got {float(dens[i])!r} at (u, v, h)=("
                    f"{float(uf[i // vf.size])!r}, {float(vf[i % vf.size])!r}, {float(h)!r}). Keep h below h_max "
                    "and the domain away from degenerate points."
                )
        return dens

    return fn


def surface_integral(
    cs: CompiledSurface,
    h: float,
    fn: Callable[[np.ndarray, np.ndarray], np.ndarray],
    ub: np.ndarray,
    vb: np.ndarray,
    rtol: float,
    what: str,
    atol: float = 0.0,
) -> Integral:
    """The integral of ``fn`` over the panels ub x vb to max(rtol |Q|, atol) (:func:`.cubature.adapt`); warns if not
    reached."""
    r = adapt(fn, ub, vb, rtol, MAX_NODES, MAX_ITER, atol)
    Q, err = r.value, r.error
    if r.status == "budget":
        warn(
            f"{what} at h={h!r}: rtol={rtol!r} not reached within {MAX_NODES} integrand evaluations "
            f"(error estimate {err:.3g} for value {Q:.6g}, {err / max(abs(Q), 1e-300):.1e} relative); "
            f"{_budget_cause(cs, h, r.cells)} "
            f"Loosen rtol to {min(max(2 * err / max(abs(Q), 1e-300), 1e-14), 0.1):.0e} or more.",
            AccuracyWarning,
        )
    elif r.status == "passes":
        warn(
            f"{what} at h={h!r}: rtol={rtol!r} not reached, error estimate {err:.3g} for value {Q:.6g}.",
            AccuracyWarning,
        )
    return Integral(Q, err, r.nodes)


def surface_integrals(
    cs: CompiledSurface,
    h: float,
    fn: Callable[[np.ndarray, np.ndarray], np.ndarray],
    ub: np.ndarray,
    vb: np.ndarray,
    rtol: float,
    what: str,
) -> tuple[np.ndarray, np.ndarray]:
    """The integrals of the m components of ``fn`` (shape (n_nodes, m)) on one adaptive mesh
    (:func:`.cubature.adapt_many`): values and error estimates, shape (m,); warns if rtol is not reached."""
    r, q, err = adapt_many(fn, ub, vb, rtol, MAX_NODES, MAX_ITER)
    if r.status != "ok":
        k = int(np.argmax(err / np.maximum(rtol * np.abs(q), 1e-300)))
        cause = _budget_cause(cs, h, Cells(r.cells.box, r.cells.q[:, k], r.cells.eu[:, k], r.cells.ev[:, k]))
        warn(
            f"{what} at h={h!r}: rtol={rtol!r} not reached within {r.nodes} integrand evaluations (component {k}: "
            f"error estimate {err[k]:.3g} for value {q[k]:.6g}); {cause}",
            AccuracyWarning,
        )
    return q, err


def initial_size(func: Callable[[np.ndarray], np.ndarray], breaks: np.ndarray) -> float:
    """int |func| on the initial Gauss-Kronrod panels of ``breaks`` (the largest row's for a (k, n) result):
    the size a tolerance floor of a ~0 integral is measured against (checked finite; > 0)."""
    xn, wk, _ = kronrod_panels(breaks)
    y = np.asarray(func(xn.ravel()))
    if not np.all(np.isfinite(y)):
        raise NonFiniteError(
            "integrand: expected finite values on the initial panels, got a non-finite value. Keep h below h_max."
        )
    return float(np.max(np.abs(y.reshape(-1, wk.size)) @ wk.ravel(), initial=0.0)) + 1e-300


def line_integral(
    func: Callable[[np.ndarray], np.ndarray], breaks: np.ndarray, rtol: float, what: str, h: float, atol: float = 0.0
) -> Integral:
    """int func over the panels ``breaks`` (1-D adaptive Gauss-Kronrod (7, 15)) to max(rtol |Q|, atol); ``what``,
    ``h`` for messages."""
    nodes, Q, err = 0, 0.0, math.inf
    for _ in range(MAX_ITER):
        xn, wk, wg = kronrod_panels(breaks)
        y = func(xn.ravel()).reshape(xn.shape)
        bad = ~np.isfinite(y)
        if bad.any():
            i = np.unravel_index(int(np.argmax(bad)), y.shape)
            raise NonFiniteError(
                f"{what}: expected finite values, got {float(y[i])!r} at v={float(xn[i])!r}, "
                f"h={h!r}. Keep h below h_max."
            )
        nodes += y.size
        qk = np.sum(wk * y, axis=1)
        e = np.abs(qk - np.sum(wg * y, axis=1))
        Q, err = float(qk.sum()), float(e.sum())
        if err <= max(rtol * abs(Q), atol) or Q == 0.0:
            return Integral(Q, err, nodes)
        breaks = refine(breaks, e >= 0.25 * e.max())
    warn(f"{what} at h={h!r}: rtol={rtol!r} not reached (error {err:.3g}).", AccuracyWarning)
    return Integral(Q, err, nodes)


def _budget_cause(cs: CompiledSurface, h: float, cells: Cells) -> str:
    """Why the node budget ran out: where the largest cell error sits, and what makes it hard there."""
    ua, ub, va, vb = (float(x) for x in cells.box[int(np.argmax(cells.eu + cells.ev))])
    where = f"the largest error is in the cell u in [{ua:.6g}, {ub:.6g}], v in [{va:.6g}, {vb:.6g}]"
    at_v_end = va <= cs.v_range[0] or vb >= cs.v_range[1]
    if at_v_end and h > 0.5 * cs.h_max:
        return (
            f"{where}, at an end of v_range where V2'^2 - h V1'^2 is small: h is close to h_max={cs.h_max:.6g}, "
            "and the density there is only known to about eps / (V2'^2 - h V1'^2)."
        )
    L = cs.u_range[1] - cs.u_range[0]
    near = [z for z in cs.structure.tangency if ua - 10 * math.sqrt(h) * L <= z <= ub + 10 * math.sqrt(h) * L]
    if near:
        return (
            f"{where}, next to the zero of w = U1 U2' - U2 U1' at u={near[0]:.6g}, where theta_u changes "
            f"across a layer of width ~sqrt(h) = {math.sqrt(h):.2g} and the density is known only to rounding."
        )
    return (
        f"{where}; the estimate stops decreasing there: it has reached the rounding floor of the density "
        "(float64), not a feature of the surface."
    )
