"""Exact derivatives of the shape S(u, v, h): in u and v (tangents), in h and in a family's variables.

With e_r = (cos theta, sin theta, 0), e_theta = (-sin theta, cos theta, 0) (:mod:`.shape`)::

    S     = V1 f e_r + int_{u0}^{u} U3 Gamma dt + z e_z,   Gamma = f_u e_r + eps F e_theta,  F = f |theta_u(h)|
    S_u   = (V1 + U3) Gamma                                S_v = V1' f e_r + z' e_z
    S_h   = V1 f_h e_r + V1 f theta_h e_theta + z_h e_z + int U3 Gamma_h
    S_x   = (V1_x f + V1 f_x) e_r + V1 f theta_x e_theta + z_x e_z + d/dx int_{u0}^{u} U3 Gamma dt

at fixed (u, v), x a variable of a :class:`.motion.Motion` (d(kernel parameter)/dx and the motion of folds,
junctions and ends).  The integrals are differentiated under the integral sign with the sensitivity kernels
(``theta_dh``, ``theta_dp``, ``profile_dp``, ``meridian_dh``, ``meridian_dp``) and integrated cumulatively
(:func:`.quadrature.cumulative`, cached per h):

* theta(u, h) = theta(u, 0) + int_{u0}^{u} eps D dt: theta_h = int eps (F_h f - F f_h) / f^2; theta_x = the
  rest angle's derivative at fixed u (polar-angle increments, :func:`.motion.rest_angle_gradient`: a constant
  per interval plus tau phi_x(u)) + sum_p (dp/dx) int eps D_p + the jumps of eps D at moving cuts before u
  (folds, junctions, zeros of w; Leibniz) - eps D(u0+) du0/dx, with eps D_p as in :mod:`.section_gradient`;
* z(v, h) = V2(v) + int_{v_a}^{v} dz_v: z_h = int dz_v__h, z_x = V2_x + int dz_v_x (- dz_v(v_a) dv_a/dx
  where the anchor v_a is the moving lower end of v_range);
* Gamma_h = (f_u,h - eps F theta_h) e_r + (eps F_h + f_u theta_h) e_theta with f_u,h = -f_u f_h / f (f^2 = P + h);
* the U3 term (U3 != 0): d/dx int_{u0}^{u} U3 Gamma = int (U3_x Gamma + U3 Gamma_x) - U3 Gamma(u0+) du0/dx + the
  jumps of U3 Gamma at moving cuts before u (eps F flips at a fold; Leibniz), with
  Gamma_x = f_u,x e_r + eps F_x e_theta + theta_x dGamma/dtheta, dGamma/dtheta = f_u e_theta - eps F e_r
  (``U3__p`` from ``profile_dp``, ``f_u__p`` and ``f_theta_u_abs__p`` from ``theta_dp``).  theta_x(t) is
  sum_p (dp/dx) (tau phi_p + int eps D_p)(t) plus a constant A_k(x) on each interval k between breaks (the rest
  angle's constants, the jumps at cuts, the lower end), so the integral is sum_p (dp/dx) I_p(u) (one cumulative
  integral per parameter, cached per h) + sum_k A_k int_{interval k, t < u} U3 dGamma/dtheta (one more).

At h = 0 with a zero of w on u_range theta_h diverges like log(1/h), and at h_max z_h does: both are refused
(:class:`~goursat_sym.errors.DeformationError`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import DeformationError
from ..memo import LRU
from .compiled import CompiledSurface
from .edge import z_slope
from .meridian import anchor
from .motion import Motion, check_topology, rest_angle_gradient, zero_motion
from .quadrature import PiecewiseChebyshev, cumulative
from .shape import shape_of
from .validate import check_below_max, check_u, check_v

__all__ = ["Tangents", "tangents", "shape_sensitivity", "RTOL"]

#: Relative accuracy of the cumulative integrals (of the largest column, see :func:`.quadrature.cumulative`).
RTOL = 1e-13
_CACHE = 16


@dataclass(frozen=True)
class Tangents:
    """S, S_u and S_v at flat (u, v), each shape (n, 3), and theta (n,)."""

    S: np.ndarray
    S_u: np.ndarray
    S_v: np.ndarray
    theta: np.ndarray


def _frame(theta: np.ndarray, a_r: np.ndarray, a_t: np.ndarray, a_z: np.ndarray | float = 0.0) -> np.ndarray:
    """Cartesian components of a_r e_r + a_t e_theta + a_z e_z, shape (..., 3)."""
    c, s = np.cos(theta), np.sin(theta)
    a_z = np.broadcast_to(a_z, np.broadcast(a_r, a_t).shape)
    return np.stack([a_r * c - a_t * s, a_r * s + a_t * c, a_z], axis=-1)


def _flat(cs: CompiledSurface, u: Any, v: Any) -> tuple[np.ndarray, np.ndarray]:
    uu, vv = check_u(cs, u).ravel(), check_v(cs, v).ravel()
    if uu.shape != vv.shape:
        uu, vv = (x.ravel() for x in np.broadcast_arrays(uu, vv))
    return uu, vv


def _rows(cs: CompiledSurface, family: str, x: np.ndarray, *args: float, side: str = "right") -> dict[str, np.ndarray]:
    """``family``'s outputs by name at the points x (u or v), scalar extra arguments."""
    extra = [np.array([float(a)]) for a in args]
    if family.startswith("meridian"):
        rows, _ = cs.kernels.rows(family, cs.param_values, x, *extra)
    else:
        rows, _ = cs.kernels.rows(family, cs.param_values, x, *extra, pid=cs.piece_index(x, side=side))
    return dict(zip(cs.kernels.outputs(family), rows))


def tangents(cs: CompiledSurface, u: Any, v: Any, h: float) -> Tangents:
    """S, S_u, S_v (and theta) at the flat points (u, v) at deformation h (module docstring).

    S_u is the one-sided tangent of the panel that holds u (a point on a fold belongs to the panel after it).
    """
    uu, vv = _flat(cs, u, v)
    ev = shape_of(cs)
    th = _rows(cs, "theta", uu, h)
    m = _rows(cs, "meridian", vv, h)
    theta = np.atleast_1d(ev.theta(uu, h))
    eps = cs.structure.eps_at(uu)
    gamma = _frame(theta, th["f_u"], eps * th["f_theta_u_abs"])
    S_u = (m["V1"] + th["U3"])[:, None] * gamma
    S_v = _frame(theta, m["V1_1"] * th["f"], np.zeros_like(uu), z_slope(m["V1_1"], m["V2_1"], m["dz_v"], h))
    S = np.asarray(ev.points(uu, vv, h)).reshape(-1, 3)
    return Tangents(S, S_u, S_v, theta)


# ---------------------------------------------------------------- integrals, cached per h
class _Integrals:
    """The cumulative integrals of one compiled surface at one h (built on first use)."""

    def __init__(self, cs: CompiledSurface, h: float) -> None:
        self.s, self.h = cs, h
        self._made: dict[str, PiecewiseChebyshev | None] = {}

    def _get(self, key: str, make: Callable[[], PiecewiseChebyshev | None]) -> PiecewiseChebyshev | None:
        if key not in self._made:
            self._made[key] = make()
        return self._made[key]

    def _floor(self) -> float:
        st = self.s.structure
        pr = _rows(self.s, "profile", st.knots)
        return float(np.max(np.sqrt(pr["c2"] / pr["P"])))  # max |theta_u|, as for theta itself

    def theta_h(self) -> PiecewiseChebyshev:
        s, h, st = self.s, self.h, self.s.structure

        def eD_h(x: np.ndarray) -> np.ndarray:
            th, d = _rows(s, "theta", x, h), _rows(s, "theta_dh", x, h)
            f = th["f"]
            return st.eps_at(x) * (d["f_theta_u_abs__h"] * f - th["f_theta_u_abs"] * d["f__h"]) / (f * f)

        out = self._get(
            "theta_h", lambda: cumulative(eD_h, st.breaks, rtol=RTOL, what="d theta_u/dh", scale_floor=self._floor())
        )
        assert out is not None
        return out

    def theta_p(self) -> PiecewiseChebyshev | None:
        """int eps D_p per kernel parameter (None at h = 0, where D = 0 for every parameter value)."""
        s, h, st = self.s, self.h, self.s.structure
        names = s.param_names

        def eD_p(x: np.ndarray) -> np.ndarray:
            pr, dp = _rows(s, "profile", x), _rows(s, "profile_dp", x)
            th, tp = _rows(s, "theta", x, h), _rows(s, "theta_dp", x, h)
            eps, tau, f, F, P, w = st.eps_at(x), st.tau_at(x), th["f"], th["f_theta_u_abs"], pr["P"], pr["w"]
            return np.stack(
                [
                    eps * (tp[f"f_theta_u_abs__{p}"] * f - F * tp[f"f__{p}"]) / (f * f)
                    - tau * (dp[f"w__{p}"] * P - w * dp[f"P__{p}"]) / (P * P)
                    for p in names
                ],
                axis=1,
            )

        if h == 0.0 or not names:
            return None
        return self._get(
            "theta_p", lambda: cumulative(eD_p, st.breaks, rtol=RTOL, what="d theta_u/dp", scale_floor=self._floor())
        )

    def _v_breaks(self) -> list[float]:
        a, b = self.s.v_range
        return sorted({a, anchor(self.s.v_range), b})

    def z_h(self) -> PiecewiseChebyshev:
        s, h = self.s, self.h
        out = self._get(
            "z_h",
            lambda: cumulative(
                lambda x: _rows(s, "meridian_dh", x, h)["dz_v__h"], self._v_breaks(), rtol=RTOL, what="d z'/dh"
            ),
        )
        assert out is not None
        return out

    def z_p(self) -> PiecewiseChebyshev | None:
        s, h = self.s, self.h
        if not s.param_names:
            return None

        def dz_p(x: np.ndarray) -> np.ndarray:
            d = _rows(s, "meridian_dp", x, h)
            return np.stack([d[f"dz_v__{p}"] for p in s.param_names], axis=1)

        return self._get("z_p", lambda: cumulative(dz_p, self._v_breaks(), rtol=RTOL, what="d z'/dp"))

    def u3_h(self) -> PiecewiseChebyshev | None:
        """int U3 Gamma_h (x, y), None when U3 = 0."""
        s, h, st = self.s, self.h, self.s.structure
        if not s.has_u3:
            return None
        ev, theta_h = shape_of(s), self.theta_h()

        def g(x: np.ndarray) -> np.ndarray:
            th, d = _rows(s, "theta", x, h), _rows(s, "theta_dh", x, h)
            eps, f, f_u, F = st.eps_at(x), th["f"], th["f_u"], th["f_theta_u_abs"]
            t_h = theta_h(x)[:, 0]
            a_r = -f_u * d["f__h"] / f - eps * F * t_h
            a_t = eps * d["f_theta_u_abs__h"] + f_u * t_h
            return th["U3"][:, None] * _frame(np.atleast_1d(ev.theta(x, h)), a_r, a_t)[:, :2]

        return self._get("u3_h", lambda: cumulative(g, st.breaks, rtol=RTOL, what="U3 Gamma_h"))

    def u3_turn(self) -> PiecewiseChebyshev:
        """int U3 dGamma/dtheta (x, y): dGamma/dtheta = f_u e_theta - eps F e_r (U3 != 0)."""
        s, h, st = self.s, self.h, self.s.structure
        ev = shape_of(s)

        def g(x: np.ndarray) -> np.ndarray:
            th = _rows(s, "theta", x, h)
            a_r, a_t = -st.eps_at(x) * th["f_theta_u_abs"], th["f_u"]
            return th["U3"][:, None] * _frame(np.atleast_1d(ev.theta(x, h)), a_r, a_t)[:, :2]

        out = self._get("u3_turn", lambda: cumulative(g, st.breaks, rtol=RTOL, what="U3 dGamma/dtheta"))
        assert out is not None
        return out

    def u3_p(self) -> PiecewiseChebyshev | None:
        """int U3_p Gamma + U3 Gamma_p (x, y per kernel parameter, columns (p, component)), Gamma_p's theta_p
        without its per-interval constants (:func:`_turn_p`); None without parameters or U3."""
        s, h, st = self.s, self.h, self.s.structure
        names = s.param_names
        if not s.has_u3 or not names:
            return None
        ev = shape_of(s)

        def g(x: np.ndarray) -> np.ndarray:
            th, tp, dp = _rows(s, "theta", x, h), _rows(s, "theta_dp", x, h), _rows(s, "profile_dp", x)
            eps, f_u, F, U3 = st.eps_at(x), th["f_u"], th["f_theta_u_abs"], th["U3"]
            theta, t_p = np.atleast_1d(ev.theta(x, h)), _turn_p(s, x, h)
            cols = []
            for i, p in enumerate(names):
                U3_p = dp[f"U3__{p}"]
                a_r = U3_p * f_u + U3 * (tp[f"f_u__{p}"] - eps * F * t_p[i])
                a_t = eps * (U3_p * F + U3 * tp[f"f_theta_u_abs__{p}"]) + U3 * f_u * t_p[i]
                cols.append(_frame(theta, a_r, a_t)[:, :2])
            return np.concatenate(cols, axis=1)

        return self._get("u3_p", lambda: cumulative(g, st.breaks, rtol=RTOL, what="U3 Gamma_p"))


def _integrals(cs: CompiledSurface, h: float) -> _Integrals:
    cache: LRU[_Integrals] | None = cs.memo.get("shape_gradient")
    if cache is None:
        cache = cs.memo.setdefault("shape_gradient", LRU(_CACHE))
    return cache.get_or(h, lambda: _Integrals(cs, h))


# ---------------------------------------------------------------- the rest angle and the cuts
def _phi_p(cs: CompiledSurface, x: np.ndarray) -> np.ndarray:
    """d phi/dp = (U1 U2_p - U2 U1_p) / P of the profile's polar angle, shape (n_params, len(x))."""
    if not cs.param_names:
        return np.zeros((0, x.size))
    pr, dp = _rows(cs, "profile", x), _rows(cs, "profile_dp", x)
    return np.stack([(pr["U1"] * dp[f"U2__{p}"] - pr["U2"] * dp[f"U1__{p}"]) / pr["P"] for p in cs.param_names])


def _turn_p(cs: CompiledSurface, x: np.ndarray, h: float) -> np.ndarray:
    """The part of d theta(u, h)/dp that varies along an interval: tau phi_p + int eps D_p, (n_params, len(x)).

    d theta/dx = motion.params @ this + a constant per interval between breaks (:func:`_theta_x`).
    """
    out = cs.structure.tau_at(x) * _phi_p(cs, x)
    tp = _integrals(cs, h).theta_p()
    return out if tp is None else out + tp(x).T


def _rest_theta_x(cs: CompiledSurface, motion: Motion, uu: np.ndarray) -> np.ndarray:
    """d theta(u, 0)/dx at fixed u, shape (n_var, n): per interval k a constant C_k plus tau_k phi_x(u)."""
    st = cs.structure
    M = motion.params

    def phi_x(x: np.ndarray) -> np.ndarray:  # (n_var, len(x)): phi_p through dp/dx
        return M @ _phi_p(cs, x) if cs.param_names else np.zeros((len(motion.names), x.size))

    mids = 0.5 * (st.breaks[:-1] + st.breaks[1:])
    C = np.stack([rest_angle_gradient(cs, motion, float(m))[0] for m in mids], axis=1) - st.tau * phi_x(mids)
    k = st.interval(uu)
    return C[:, k] + st.tau[k] * phi_x(uu)


def _moving_cuts(cs: CompiledSurface, motion: Motion) -> list[tuple[float, np.ndarray]]:
    """The interior u breaks (folds, junctions, zeros of w) and their motion (n_var,)."""
    L = cs.u_range[1] - cs.u_range[0]
    cuts = [(float(f), motion.folds[:, i]) for i, f in enumerate(cs.folds)]
    for i, j in enumerate(cs.junctions):
        if not any(abs(j - c) <= 1e-12 * L for c, _ in cuts):
            cuts.append((float(j), motion.junctions[:, i]))
    for z in cs.structure.tangency:
        if not any(abs(z - c) <= 1e-12 * L for c, _ in cuts) and cs.u_range[0] < z < cs.u_range[1]:
            cuts.append((float(z), zero_motion(cs, motion, z)))
    return cuts


def _eps_side(cs: CompiledSurface, u: float, side: str) -> float:
    """eps of the interval on ``side`` of the break u."""
    st = cs.structure
    k = int(np.argmin(np.abs(st.breaks - u)))
    return float(st.eps[min(max(k - 1 if side == "left" else k, 0), len(st.eps) - 1)])


def _eD(cs: CompiledSurface, u: float, h: float, side: str) -> float:
    """eps D at the break u on ``side`` (eps of the interval there)."""
    return _eps_side(cs, u, side) * float(_rows(cs, "theta", np.array([u]), h, side=side)["dtheta_u"][0])


def _u3_gamma(cs: CompiledSurface, u: float, h: float, side: str) -> np.ndarray:
    """U3 Gamma (x, y) at the break u on ``side``."""
    th = _rows(cs, "theta", np.array([u]), h, side=side)
    a_r, a_t = th["f_u"], _eps_side(cs, u, side) * th["f_theta_u_abs"]
    return th["U3"][0] * _frame(np.atleast_1d(shape_of(cs).theta(np.array([u]), h)), a_r, a_t)[0, :2]


def _theta_x(cs: CompiledSurface, motion: Motion, uu: np.ndarray, h: float) -> np.ndarray:
    """d theta(u, h)/dx at fixed u, shape (n_var, n)."""
    out = _rest_theta_x(cs, motion, uu)
    tp = _integrals(cs, h).theta_p()
    if tp is None:
        return out
    out = out + motion.params @ tp(uu).T
    for c, mv in _moving_cuts(cs, motion):
        if np.any(mv != 0):
            jump = _eD(cs, c, h, "left") - _eD(cs, c, h, "right")
            out = out + np.outer(mv, np.where(uu >= c, jump, 0.0))
    a = cs.u_range[0]
    if np.any(motion.u_ends[:, 0] != 0):
        out = out - np.outer(motion.u_ends[:, 0], np.full(uu.shape, _eD(cs, a, h, "right")))
    return out


def _u3_x(cs: CompiledSurface, motion: Motion, uu: np.ndarray, h: float) -> np.ndarray:
    """d/dx int_{u0}^{u} U3 Gamma dt (x, y) at fixed u, shape (n_var, n, 2) (module docstring)."""
    st, ig, M = cs.structure, _integrals(cs, h), motion.params
    out = np.zeros((len(motion.names), uu.size, 2))
    ip = ig.u3_p()
    if ip is not None:
        out += np.einsum("xp,npc->xnc", M, ip(uu).reshape(uu.size, -1, 2))
    # theta_x = M @ _turn_p + A_k on interval k: A_k times int U3 dGamma/dtheta over [u0, u] interval by interval
    br = st.breaks
    mids = 0.5 * (br[:-1] + br[1:])
    A = _theta_x(cs, motion, mids, h) - (M @ _turn_p(cs, mids, h) if cs.param_names else 0.0)  # (n_var, n_int)
    turn = ig.u3_turn()
    T = turn(br)  # (n_int + 1, 2)
    before = np.concatenate(
        [np.zeros((len(motion.names), 1, 2)), np.cumsum(A[:, :, None] * np.diff(T, axis=0)[None], axis=1)], axis=1
    )
    k = st.interval(uu)
    out += before[:, k] + A[:, k, None] * (turn(uu) - T[k])[None]
    # Leibniz: the moving lower end and the jumps of U3 Gamma at moving cuts before u
    if np.any(motion.u_ends[:, 0] != 0):
        out -= motion.u_ends[:, 0, None, None] * _u3_gamma(cs, cs.u_range[0], h, "right")[None, None]
    for c, mv in _moving_cuts(cs, motion):
        if np.any(mv != 0):
            jump = _u3_gamma(cs, c, h, "left") - _u3_gamma(cs, c, h, "right")
            out += mv[:, None, None] * np.where(uu >= c, 1.0, 0.0)[None, :, None] * jump[None, None]
    return out


# ---------------------------------------------------------------- public
def _check_h(cs: CompiledSurface, h: float, what: str) -> float:
    h = float(check_below_max(cs, h, what, "z_h grows like (h_max - h)^(-1/2) at the v ends"))
    L = cs.u_range[1] - cs.u_range[0]
    inside = [z for z in cs.structure.tangency if cs.u_range[0] + 1e-12 * L < z < cs.u_range[1] - 1e-12 * L]
    if h == 0.0 and inside:
        raise DeformationError(
            f"{what}: expected h > 0 where w = U1 U2' - U2 U1' vanishes on u_range (at "
            f"u={inside[0]!r}), got h=0.0: d theta/dh ~ log(1/h) diverges there. Use h > 0."
        )
    return h


def shape_sensitivity(
    cs: CompiledSurface, motion: Motion, u: Any, v: Any, h: float, what: str = "shape gradient"
) -> tuple[np.ndarray, np.ndarray]:
    """(dS/dh, dS/dx) at the flat points (u, v), fixed (u, v): shapes (n, 3) and (n_var, n, 3).

    ``motion``'s variables are x (an empty motion: dS/dh only).  0 <= h < h_max (h > 0 where w has a zero
    on u_range).

    Raises
    ------
    DeformationError
        h = h_max, or h = 0 with a zero of w on u_range.
    TopologyError
        A zero of w leaving a junction or an end as the variables change (one-sided derivative).
    """
    uu, vv = _flat(cs, u, v)
    h = _check_h(cs, h, what)
    n_var = len(motion.names)
    check_topology(cs, motion, what)
    ig = _integrals(cs, h)
    ev = shape_of(cs)
    theta = np.atleast_1d(ev.theta(uu, h))
    th, m = _rows(cs, "theta", uu, h), _rows(cs, "meridian", vv, 0.0)
    f, V1 = th["f"], m["V1"]
    va = np.array([anchor(cs.v_range)])
    # h
    f_h = _rows(cs, "theta_dh", uu, h)["f__h"]
    z_h = ig.z_h()(vv)[:, 0] - ig.z_h()(va)[0, 0]
    dS_dh = _frame(theta, V1 * f_h, V1 * f * ig.theta_h()(uu)[:, 0], z_h)
    i3 = ig.u3_h()
    if i3 is not None:
        dS_dh[:, :2] += i3(uu)
    if not n_var:
        return dS_dh, np.zeros((0, uu.size, 3))
    # the variables
    M = motion.params
    tp, mp = _rows(cs, "theta_dp", uu, h), _rows(cs, "meridian_dp", vv, h)
    names = cs.param_names
    f_x = M @ np.stack([tp[f"f__{p}"] for p in names]) if names else np.zeros((n_var, uu.size))
    V1_x = M @ np.stack([mp[f"V1__{p}"] for p in names]) if names else np.zeros((n_var, uu.size))
    z_x = np.zeros((n_var, vv.size))
    if names:
        zp = ig.z_p()
        assert zp is not None
        z_x = M @ (np.stack([mp[f"V2__{p}"] for p in names]) + (zp(vv) - zp(va)[0]).T)
    if anchor(cs.v_range) == cs.v_range[0] and np.any(motion.v_ends[:, 0] != 0):
        dz_a = float(_rows(cs, "meridian", va, h)["dz_v"][0])
        z_x = z_x - np.outer(motion.v_ends[:, 0], np.full(vv.shape, dz_a))
    theta_x = _theta_x(cs, motion, uu, h) if names or np.any(motion.folds != 0) else np.zeros((n_var, uu.size))
    dS_dx = _frame(theta[None, :], V1_x * f + V1 * f_x, V1 * f * theta_x, z_x)
    if cs.has_u3:
        dS_dx[:, :, :2] += _u3_x(cs, motion, uu, h)
    if not np.all(np.isfinite(dS_dx)) or not np.all(np.isfinite(dS_dh)):
        raise DeformationError(
            f"{what}: expected finite derivatives, got a non-finite value at h={h!r}. Keep h "
            "inside (0, h_max) and the parameters inside their ranges."
        )
    return dS_dh, dS_dx
