"""Exact gradients of the section quantities of a closed shell: volume, closing angle, opening area, lambda.

The shell's profile (U3 = 0) closes at the rest state at the end b = u_range[1]
(the banana's u_cl,0: sin theta(b, 0) = 0); a design variable x moves the
kernel parameters p, the junctions, the folds, b and the v ends
(:class:`.motion.Motion`).  Leibniz's rule gives, for d/dx int_a^b g du with
g jumping across the cuts c_k (junctions, folds, zeros of w)::

    sum_p (dp/dx) int g_p du + sum_k (g(c_k-) - g(c_k+)) dc_k/dx + g(b-) db/dx - g(a+) da/dx

and likewise in v.  The quantities:

* rest area A = int_a^b tau w du (x y' - y x' = r^2 theta_u = tau w, tau = eps sign(w)); tau w = eps |w|
  jumps at a fold where w != 0 only.  Volume Vol = |A M|, M = int V1^2 V2' dv (the rest section at v is the
  contour scaled by V1(v), at height V2(v)).
* closing angle theta(b, h) = theta(b, 0) + int_a^b eps D du, D = |theta_u(h)| - |theta_u(0)| (the ``theta``
  kernel's ``dtheta_u``).  The rest part's total derivative comes from the polar angle
  (:func:`.motion.rest_angle_gradient` plus theta_u(b-, 0) db/dx; it vanishes where b follows the root of
  sin theta(u, 0)); the h part is O(h) and is differentiated as it is, so nothing O(1) cancels:
  eps D_p = eps (F_p f - F f_p) / f^2 - tau (w_p P - w P_p) / P^2 with F = f |theta_u(h)|, f = sqrt(P + h)
  (``theta_dp``, ``profile_dp``); eps D jumps at folds (eps flips; at a tangent fold by 2 eps D).
  d theta/dh = int eps (F_h f - F f_h) / f^2 du (``theta_dh``).
* opening Delta S(h) = y(b, 0, h) / V1(0) int V1 z' dv = f(b, h) sin theta(b, h) J(h), J = int V1 z' dv,
  z' = V2' + dz_v; f_x = (P_x + P_u db/dx) / (2 f), f_h = 1 / (2 f); J_x = int (V1_p z' + V1 z'_p) dv plus the
  v ends, J_h = int V1 dz_v__h dv (integrable ~ (h_max - h)^(-1/2) growth at the v ends near h_max).
* lambda(h) = Z(h) / (V2(v1) - V2(v_a)), Z = int_{v_a}^{v1} z' dv (v_a the z anchor, 0 for the banana).

Every integral is adaptive Gauss-Kronrod (:func:`.integrals.line_integral`) to max(rtol |I|, rtol S / 2),
S = int |g| on the first panels (the largest over the parameter components), so a component that is ~0 does
not exhaust the budget.  Callers check h (0 <= h < h_max) and the topology.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..errors import DeformationError, DivergenceWarning, GradientError, NonFiniteError
from ..warn import warn
from .compiled import CompiledSurface
from .integrals import initial_size, line_integral
from .meridian import anchor
from .motion import Motion, check_topology, rest_angle_gradient, zero_motion
from .panels import u_breaks, v_breaks
from .shape import shape_of

__all__ = [
    "RTOL",
    "rest_area_gradient",
    "volume_gradient",
    "closing_angle_gradient",
    "log_coefficient",
    "opening_gradient",
    "normalised_opening_gradient",
    "lambda_gradient",
]

#: Default relative accuracy of the gradients' integrals.
RTOL = 1e-12
_EPS = float(np.finfo(float).eps)

Rows = dict[str, np.ndarray]


# ------------------------------------------------------------------ helpers
def _rows(cs: CompiledSurface, family: str, x: float | np.ndarray, *args: float, side: str = "right") -> Rows:
    """The outputs of ``family`` at the points x (u or v), scalar extra arguments (h), by name."""
    xx = np.atleast_1d(np.asarray(x, dtype=float))
    extra = [np.array([float(a)]) for a in args]
    if family.startswith("meridian"):
        rows, _ = cs.kernels.rows(family, cs.param_values, xx, *extra)
    else:
        rows, _ = cs.kernels.rows(family, cs.param_values, xx, *extra, pid=cs.piece_index(xx, side=side))
    return dict(zip(cs.kernels.outputs(family), rows))


def _at(cs: CompiledSurface, family: str, x: float, *args: float, side: str = "right") -> dict[str, float]:
    """:func:`_rows` at one point, as floats (checked finite)."""
    out = {k: float(v[0]) for k, v in _rows(cs, family, x, *args, side=side).items()}
    bad = [k for k, v in out.items() if not math.isfinite(v)]
    if bad:
        raise NonFiniteError(
            f"section gradient: expected finite {family} values at {x!r}, got {bad[0]} = "
            f"{out[bad[0]]!r}. Keep h below h_max and the parameters inside their ranges."
        )
    return out


def _signs(cs: CompiledSurface, u: float, side: str) -> tuple[float, float]:
    """(eps, tau) of the interval on ``side`` of the breakpoint (or end) u."""
    st = cs.structure
    k = int(np.argmin(np.abs(st.breaks - u)))
    i = min(max(k - 1 if side == "left" else k, 0), len(st.eps) - 1)
    return float(st.eps[i]), float(st.tau[i])


def _cuts(cs: CompiledSurface, motion: Motion) -> list[tuple[float, np.ndarray]]:
    """The interior u breaks (folds, junctions, zeros of w) with their motion (n_variables,)."""
    L = cs.u_range[1] - cs.u_range[0]
    cuts = [(float(f), motion.folds[:, i]) for i, f in enumerate(cs.folds)]
    for i, j in enumerate(cs.junctions):
        if not any(abs(j - c) <= 1e-12 * L for c, _ in cuts):
            cuts.append((float(j), motion.junctions[:, i]))
    for z in cs.structure.tangency:
        if not any(abs(z - c) <= 1e-12 * L for c, _ in cuts) and cs.u_range[0] < z < cs.u_range[1]:
            cuts.append((float(z), zero_motion(cs, motion, z)))
    return sorted(cuts, key=lambda c: c[0])


def _memo(fn: Callable[[np.ndarray], np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
    """``fn`` with its recent results kept by node array (the components' panels start alike)."""
    kept: dict[bytes, np.ndarray] = {}

    def g(x: np.ndarray) -> np.ndarray:
        key = x.tobytes()
        if key not in kept:
            if len(kept) > 32:
                kept.clear()
            kept[key] = fn(x)
        return kept[key]

    return g


def _integrate(
    density: Callable[[np.ndarray], np.ndarray],
    k: int | None,
    breaks: np.ndarray,
    rtol: float,
    what: str,
    h: float,
    atol: float | None = None,
) -> float:
    """int density (row k, or the whole scalar density) over ``breaks``, to max(rtol |I|, atol)."""
    fn = density if k is None else (lambda x: density(x)[k])
    if atol is None:
        fn = _memo(fn)
        atol = 0.5 * rtol * initial_size(fn, breaks)
    return line_integral(fn, breaks, rtol, what, h, atol=atol).value


def _components(
    cs: CompiledSurface,
    motion: Motion,
    density: Callable[[np.ndarray], np.ndarray],
    breaks: np.ndarray,
    rtol: float,
    what: str,
    h: float,
    floor: float = 0.0,
) -> np.ndarray:
    """sum_p (dp/dx) int density_p: rows of ``density`` are the kernel parameters; shape (n_variables,).

    ``floor``: an absolute tolerance below which the integrals are not refined (a rounding floor).
    """
    fn = _memo(density)
    atol = max(0.5 * rtol * initial_size(fn, breaks), floor)
    comp = np.zeros(len(cs.param_names))
    for k, p in enumerate(cs.param_names):
        if np.any(motion.params[:, k] != 0):
            comp[k] = _integrate(fn, k, breaks, rtol, f"{what} (d/d{p})", h, atol)
    return motion.params @ comp


def _v_integral(
    cs: CompiledSurface,
    motion: Motion,
    h: float,
    value: Callable[[Rows], np.ndarray],
    d_param: Callable[[Rows, str], np.ndarray],
    rtol: float,
    what: str,
    lower: float | None = None,
) -> tuple[float, np.ndarray]:
    """(I, dI/dx) of I = int value dv from ``lower`` (fixed; None: v_range[0], moving) to v_range[1].

    ``value`` and ``d_param`` read the merged rows of ``meridian`` and ``meridian_dp`` at h.
    """
    va, vb = cs.v_range
    br = v_breaks(cs, h)
    if lower is not None:
        br = np.unique(np.concatenate([[lower], br[br > lower]]))

    def rows(v: np.ndarray) -> Rows:
        return {**_rows(cs, "meridian", v, h), **_rows(cs, "meridian_dp", v, h)}

    total = _integrate(lambda v: value(rows(v)), None, br, rtol, what, h)
    grad = _components(
        cs,
        motion,
        lambda v: np.array([d_param(m, p) for m in [rows(v)] for p in cs.param_names]),
        br,
        rtol,
        f"{what} gradient",
        h,
    )
    end = float(value(rows(np.array([vb])))[0])
    grad = grad + end * motion.v_ends[:, 1]
    if lower is None:
        grad = grad - float(value(rows(np.array([va])))[0]) * motion.v_ends[:, 0]
    return total, grad


def _v_plain(
    cs: CompiledSurface,
    h: float,
    value: Callable[[Rows], np.ndarray],
    rtol: float,
    what: str,
    lower: float | None = None,
) -> float:
    """int value dv over v_range (from ``lower``), value reading ``meridian`` and ``meridian_dh`` at h."""
    br = v_breaks(cs, h)
    if lower is not None:
        br = np.unique(np.concatenate([[lower], br[br > lower]]))
    return _integrate(
        lambda v: value({**_rows(cs, "meridian", v, h), **_rows(cs, "meridian_dh", v, h)}), None, br, rtol, what, h
    )


# ------------------------------------------------------------------ volume
def rest_area_gradient(cs: CompiledSurface, motion: Motion, rtol: float = RTOL) -> tuple[float, np.ndarray]:
    """(A, dA/dx) of the signed rest area A = int_a^b tau w du (module docstring)."""
    st = cs.structure
    a, b = cs.u_range
    br = u_breaks(cs, 0.0, rtol)

    def tw(x: np.ndarray) -> np.ndarray:
        return st.tau_at(x) * _rows(cs, "profile", x)["w"]

    def tw_p(x: np.ndarray) -> np.ndarray:
        dp, tau = _rows(cs, "profile_dp", x), st.tau_at(x)
        return np.array([tau * dp[f"w__{p}"] for p in cs.param_names])

    def side(u: float, sd: str) -> float:
        return _signs(cs, u, sd)[1] * _at(cs, "profile", u, side=sd)["w"]

    A = _integrate(tw, None, br, rtol, "rest area", 0.0)
    grad = _components(cs, motion, tw_p, br, rtol, "rest area gradient", 0.0)
    for c, mv in _cuts(cs, motion):
        grad = grad + (side(c, "left") - side(c, "right")) * mv
    grad = grad + side(b, "left") * motion.u_ends[:, 1] - side(a, "right") * motion.u_ends[:, 0]
    return A, grad


def volume_gradient(cs: CompiledSurface, motion: Motion, rtol: float = RTOL) -> tuple[float, np.ndarray]:
    """(Vol, dVol/dx) of Vol = |A M|, M = int V1^2 V2' dv (h-free: no d/dh)."""
    check_topology(cs, motion, "volume gradient")
    A, dA = rest_area_gradient(cs, motion, rtol)
    M, dM = _v_integral(
        cs,
        motion,
        0.0,
        lambda m: m["V1"] ** 2 * m["V2_1"],
        lambda m, p: 2 * m["V1"] * m[f"V1__{p}"] * m["V2_1"] + m["V1"] ** 2 * m[f"V2_1__{p}"],
        rtol,
        "volume meridian factor",
    )
    sign = 1.0 if A * M >= 0 else -1.0
    return abs(A * M), sign * (dA * M + A * dM)


# ------------------------------------------------------------------ closing angle
def closing_angle_gradient(
    cs: CompiledSurface, motion: Motion, h: float, rtol: float = RTOL
) -> tuple[float, float, np.ndarray]:
    """(theta, d theta/dh, d theta/dx) of theta(b, h), b = u_range[1] moving (module docstring); 0 <= h < h_max.

    At h = 0 with a zero of w on u_range d theta/dh is infinite (:func:`log_coefficient`): refused.
    """
    st = cs.structure
    a, b = cs.u_range
    names = cs.param_names
    if h == 0.0 and _zeros_inside(cs):
        raise DeformationError(
            f"closing angle gradient: expected h > 0 where w = U1 U2' - U2 U1' vanishes on "
            f"u_range (at u={_zeros_inside(cs)[0]!r}), got h=0.0: d theta/dh ~ C log(1/h) "
            "diverges there. Evaluate at h > 0."
        )
    br = u_breaks(cs, h, rtol)
    theta = float(shape_of(cs).theta(b, h))
    d_rest, theta_u0 = rest_angle_gradient(cs, motion, b)

    def rest_p(pr: Rows, dp: Rows, tau: np.ndarray) -> np.ndarray:  # d(tau w / P)/dp = eps d|theta_u(0)|/dp
        P, w = pr["P"], pr["w"]
        return np.array([tau * (dp[f"w__{p}"] * P - w * dp[f"P__{p}"]) / (P * P) for p in names])

    def eD_p(x: np.ndarray) -> np.ndarray:
        pr, dp = _rows(cs, "profile", x), _rows(cs, "profile_dp", x)
        th, tp = _rows(cs, "theta", x, h), _rows(cs, "theta_dp", x, h)
        eps, f, F = st.eps_at(x), th["f"], th["f_theta_u_abs"]
        X_p = np.array([eps * (tp[f"f_theta_u_abs__{p}"] * f - F * tp[f"f__{p}"]) / (f * f) for p in names])
        return X_p - rest_p(pr, dp, st.tau_at(x))

    def eD_h(x: np.ndarray) -> np.ndarray:
        th, tdh = _rows(cs, "theta", x, h), _rows(cs, "theta_dh", x, h)
        f = th["f"]
        return st.eps_at(x) * (tdh["f_theta_u_abs__h"] * f - th["f_theta_u_abs"] * tdh["f__h"]) / (f * f)

    def eD(u: float, sd: str) -> float:
        return _signs(cs, u, sd)[0] * _at(cs, "theta", u, h, side=sd)["dtheta_u"]

    # eps D_p is a difference of O(1) terms: its rounding floor sets the smallest useful tolerance.
    floor = (
        64
        * _EPS
        * initial_size(lambda x: rest_p(_rows(cs, "profile", x), _rows(cs, "profile_dp", x), st.tau_at(x)), br)
    )
    grad = d_rest + theta_u0 * motion.u_ends[:, 1]  # total derivative of theta(b, 0)
    if h > 0:
        grad = grad + _components(cs, motion, eD_p, br, rtol, "closing angle gradient", h, floor)
        for c, mv in _cuts(cs, motion):
            grad = grad + (eD(c, "left") - eD(c, "right")) * mv  # eps D jumps at folds only
        grad = grad + eD(b, "left") * motion.u_ends[:, 1] - eD(a, "right") * motion.u_ends[:, 0]
    d_h = _integrate(eD_h, None, br, rtol, "closing angle d/dh", h)
    return theta, d_h, grad


def _zeros_inside(cs: CompiledSurface) -> list[float]:
    a, b = cs.u_range
    L = b - a
    return [z for z in cs.structure.tangency if a + 1e-12 * L < z < b - 1e-12 * L]


def log_coefficient(cs: CompiledSurface) -> float:
    """C of d theta(b, h)/dh ~ C log(1/h) as h -> 0: sum over zeros z of w and their sides of eps c2 / (4 P |w_u|).

    Near a zero, f^2 theta_u^2 = w^2 / P + (U.U')^2 h / (P (P + h)) (isometry: f_u^2 + f^2 theta_u^2 = c2), so
    D_h ~ c2 / (2 P^(3/2)) / sqrt(w^2 / P + c2 h / P) and each side of the ~sqrt(h) layer adds
    eps c2 / (4 P |w_u|) log(1/h).  A tangent fold's two sides cancel (eps flips, |w_u| is continuous).
    """
    C = 0.0
    for z in _zeros_inside(cs):
        for sd in ("left", "right"):
            pr, du = _at(cs, "profile", z, side=sd), _at(cs, "profile_du", z, side=sd)
            C += _signs(cs, z, sd)[0] * pr["c2"] / (4 * pr["P"] * abs(du["w__u"]))
    return C


# ------------------------------------------------------------------ opening
def _check_u3(cs: CompiledSurface, what: str) -> None:
    if cs.has_u3:
        raise GradientError(
            f"{what}: expected a surface with U3 = 0 (y = V1 f sin theta at the closing line), got "
            "U3 != 0. The opening-area gradient covers U3 = 0 profiles only."
        )


def opening_gradient(
    cs: CompiledSurface, motion: Motion, h: float, rtol: float = RTOL
) -> tuple[float, float, np.ndarray]:
    """(Delta S, d Delta S/dh, d Delta S/dx) at 0 <= h < h_max (module docstring; U3 = 0).

    At h = 0 with a zero of w on u_range, Delta S ~ K h log(1/h) and d Delta S/dh = sign(K) inf, returned with
    a :class:`~goursat_sym.errors.DivergenceWarning` (K = f cos theta J C, :func:`log_coefficient`).
    """
    _check_u3(cs, "opening area gradient")
    check_topology(cs, motion, "opening area gradient")
    b = cs.u_range[1]
    zero = h == 0.0 and bool(_zeros_inside(cs))
    pr, dp, du = (_at(cs, fam, b, side="left") for fam in ("profile", "profile_dp", "profile_du"))
    f = math.sqrt(pr["P"] + h)
    if zero:
        theta = float(shape_of(cs).theta(b, 0.0))
        d_rest, theta_u0 = rest_angle_gradient(cs, motion, b)
        th_h, th_x = 0.0, d_rest + theta_u0 * motion.u_ends[:, 1]  # th_h unused: d/dh is the divergent limit
    else:
        theta, th_h, th_x = closing_angle_gradient(cs, motion, h, rtol)
    P_x = motion.params @ np.array([dp[f"P__{p}"] for p in cs.param_names]) + du["P__u"] * motion.u_ends[:, 1]
    f_x, f_h = P_x / (2 * f), 1.0 / (2 * f)
    J, J_x = _v_integral(
        cs,
        motion,
        h,
        lambda m: m["V1"] * (m["V2_1"] + m["dz_v"]),
        lambda m, p: m[f"V1__{p}"] * (m["V2_1"] + m["dz_v"]) + m["V1"] * (m[f"V2_1__{p}"] + m[f"dz_v__{p}"]),
        rtol,
        "opening meridian integral",
    )
    J_h = _v_plain(cs, h, lambda m: m["V1"] * m["dz_v__h"], rtol, "opening meridian integral d/dh")
    sn, cn = math.sin(theta), math.cos(theta)
    y = f * sn
    y_x = f_x * sn + f * cn * th_x
    if zero:
        K = f * cn * J * log_coefficient(cs)
        if K == 0.0:
            raise DeformationError(
                "opening area gradient: expected h > 0, got h=0.0 where the log(1/h) terms of the "
                "zeros of w cancel: the limit of d Delta S/dh is not computed at h = 0. Evaluate "
                "at h > 0."
            )
        warn(
            f"opening area gradient at h=0: d Delta S/dh = {'+' if K > 0 else '-'}inf: Delta S ~ K h log(1/h) "
            f"with K = {K:.6g}, from the ~sqrt(h) layers at the zeros of w at u="
            f"{', '.join(f'{z:.6g}' for z in _zeros_inside(cs))}. The other entries are finite; evaluate at "
            "h > 0 for a finite d/dh.",
            DivergenceWarning,
        )
        return y * J, math.copysign(math.inf, K), y_x * J + y * J_x
    y_h = f_h * sn + f * cn * th_h
    return y * J, y_h * J + y * J_h, y_x * J + y * J_x


def normalised_opening_gradient(
    cs: CompiledSurface, motion: Motion, h: float, rtol: float = RTOL
) -> tuple[float, float, np.ndarray]:
    """(Delta S / Vol^(2/3), d/dh, d/dx): the quotient rule on :func:`opening_gradient` and :func:`volume_gradient`."""
    S, S_h, S_x = opening_gradient(cs, motion, h, rtol)
    V, V_x = volume_gradient(cs, motion, rtol)
    k = V ** (-2.0 / 3.0)
    return S * k, S_h * k, (S_x - (2.0 / 3.0) * S * V_x / V) * k


# ------------------------------------------------------------------ lambda
def lambda_gradient(
    cs: CompiledSurface, motion: Motion, h: float, rtol: float = RTOL
) -> tuple[float, float, np.ndarray]:
    """(lambda, d lambda/dh, d lambda/dx) of lambda = (z(v1, h) - z(v_a, h)) / (V2(v1) - V2(v_a)), 0 <= h < h_max.

    v1 = v_range[1], v_a = :func:`.meridian.anchor` (fixed unless it is v_range[0]).
    """
    va, vb = cs.v_range
    lo = anchor(cs.v_range)
    if not lo < vb:
        raise GradientError(
            f"lambda gradient: expected the z anchor {lo!r} below v_range[1]={vb!r}, got none. "
            "Use a v_range that contains 0 or starts below its end."
        )
    lower = None if lo == va else lo  # None: the anchor is the (moving) lower end of v_range
    Z, Z_x = _v_integral(
        cs,
        motion,
        h,
        lambda m: m["V2_1"] + m["dz_v"],
        lambda m, p: m[f"V2_1__{p}"] + m[f"dz_v__{p}"],
        rtol,
        "lambda meridian rise",
        lower=lower,
    )
    Z_h = _v_plain(cs, h, lambda m: m["dz_v__h"], rtol, "lambda meridian rise d/dh", lower=lower)
    top, bot = _at(cs, "meridian", vb, 0.0), _at(cs, "meridian", lo, 0.0)
    dtop, dbot = _at(cs, "meridian_dp", vb, 0.0), _at(cs, "meridian_dp", lo, 0.0)
    H0 = top["V2"] - bot["V2"]
    H0_x = motion.params @ np.array([dtop[f"V2__{p}"] - dbot[f"V2__{p}"] for p in cs.param_names])
    H0_x = H0_x + top["V2_1"] * motion.v_ends[:, 1] - (bot["V2_1"] * motion.v_ends[:, 0] if lo == va else 0.0)
    lam = Z / H0
    return lam, Z_h / H0, (Z_x - lam * H0_x) / H0
