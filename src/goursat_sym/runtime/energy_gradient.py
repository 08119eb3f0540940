"""Exact parameter gradients of the bending and fold energies, moving boundaries included.

For a design variable x (:class:`.motion.Motion`: it moves the kernel
parameters p, the junctions, the folds and the ends of the ranges), with the
domain cut at the junctions and folds b_k into cells where the density f is
smooth, Leibniz's rule gives::

    dE_b/dx = B [ sum_p (dp/dx) int int f_p du dv                   (bending_dp or koiter_dp kernels)
                  + sum_k (db_k/dx) int (f(b_k-, v) - f(b_k+, v)) dv           (jumps: C1 junctions, folds)
                  + (du_1/dx) int f(u_1-, v) dv - (du_0/dx) int f(u_0+, v) dv  (u ends)
                  + (dv_1/dx) int f(u, v_1) du - (dv_0/dx) int f(u, v_0) du ]  (v ends)

The zeros of w are cuts too, folds or not: without a fold the rest section
is reflected there (tau = eps sign(w) changes sign), so the rest curvature,
and the density, jump; they move by -w_p / w_u (:func:`.motion.tangency_motion`).
Each fold i contributes, with
g = (c - c0)^2 sqrt(G) at u = u_i (c = |m| / 2, m = n- + n+)::

    dE_fo,i/dx = B sigma / 2 [ int (sum_p (dp/dx) g_p + (du_i/dx) g_u) dv + (dv_1/dx) g(v_1) - (dv_0/dx) g(v_0) ]

with g_p, g_u from the ``fold_dp`` / ``fold_du`` kernels (the derivatives of
n0, n - n0 and G on each side, chained by :func:`_fold_direction` in the
cancellation-free form of c - c0).  Every integral runs on the adaptive
Gauss-Kronrod schemes of the energies (:mod:`.integrals`) to
max(rtol |I|, rtol S / 2), S the largest component (one shared mesh for all, :func:`.cubature.adapt_many`), so a
component that is ~0 does not exhaust the budget.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import NonFiniteError
from . import energy, force
from .compiled import CompiledSurface
from .energy import density_weights
from .fold_line import fold_sides
from .integrals import grid_density, initial_size, line_integral, surface_integrals
from .motion import Motion, profile_at, zero_motion
from .panels import u_breaks, v_breaks

__all__ = ["bending_gradient", "fold_gradient", "energy_and_gradient"]


def _stencil(cs: CompiledSurface, h: float, u: float, side: str) -> tuple[tuple[float, float], ...]:
    """(u_k, weight_k): the density's limit from ``side`` of u is sum_k weight_k f(u_k) (computed once per cut).

    At a junction or fold the piece and panel of that side give the limit: ((u, 1),).
    At a zero z of w the kernels see the sign of w, whose rounding decides the
    limit at z itself: the limit is extrapolated quadratically from
    z -/+ d, 2 d, 3 d, 3 f(d) - 3 f(2 d) + f(3 d), with d = min(1e-6, 1e-3 h) L (at least the step
    that puts w on the side's sign): the density is noisy very near the zero and varies on the scale h, and
    this step balances the two (error O((d / h)^3) ~ 1e-9; the measurements: ``docs/design-notes.md``).
    """
    L = cs.u_range[1] - cs.u_range[0]
    if not any(abs(u - z) <= 1e-12 * L for z in cs.structure.tangency):
        return ((u, 1.0),)
    sgn = -1.0 if side == "left" else 1.0
    d = sgn * max(abs(_sign_step(cs, u, side)), min(1e-6, 1e-3 * h) * L)
    return ((u + d, 3.0), (u + 2 * d, -3.0), (u + 3 * d, 1.0))


def _limit(
    cs: CompiledSurface, h: float, coef: np.ndarray, stencil: tuple[tuple[float, float], ...], side: str, v: np.ndarray
) -> np.ndarray:
    """The weighted bending density's one-sided limit on v nodes from its :func:`_stencil`."""
    return sum(w * _density(cs, h, coef, x, side, v) for x, w in stencil)  # type: ignore[return-value]  # never empty


def _density(cs: CompiledSurface, h: float, coef: np.ndarray, u: float, side: str, v: np.ndarray) -> np.ndarray:
    """The weighted bending density at (u, v) from the piece and panel on ``side`` of u."""
    st = cs.structure
    x = np.array([u])
    pid = cs.piece_index(x, side=side)
    k = int(np.searchsorted(st.breaks, u, side="left" if side == "left" else "right")) - 1
    eps = np.array([float(st.eps[min(max(k, 0), len(st.eps) - 1)])])
    out = cs.kernels.grid("bending", cs.param_values, pid, x, v, h, eps)
    return out @ coef


def _sign_step(cs: CompiledSurface, z: float, side: str) -> float:
    """The smallest step d (signed toward ``side``) from the zero z of w with sign(w(z + d)) the side's own."""
    L = cs.u_range[1] - cs.u_range[0]
    sgn = -1.0 if side == "left" else 1.0
    far = sgn * 1e-6 * L
    want = np.sign(profile_at(cs, "profile", z + far, side)["w"])
    d = 16 * np.finfo(float).eps * max(abs(z), L)
    while d < abs(far) and np.sign(profile_at(cs, "profile", z + sgn * d, side)["w"]) != want:
        d *= 2
    return sgn * d


def _cuts(cs: CompiledSurface, motion: Motion) -> list[tuple[float, np.ndarray]]:
    """The interior cuts where the density may jump (junctions, folds) with their motion (n_variables,)."""
    L = cs.u_range[1] - cs.u_range[0]
    cuts: list[tuple[float, np.ndarray]] = []
    for i, f in enumerate(cs.folds):
        cuts.append((float(f), motion.folds[:, i]))
    for i, j in enumerate(cs.junctions):
        if not any(abs(j - c) <= 1e-12 * L for c, _ in cuts):
            cuts.append((float(j), motion.junctions[:, i]))
    for z in cs.structure.tangency:
        if not any(abs(z - c) <= 1e-12 * L for c, _ in cuts):
            cuts.append((float(z), zero_motion(cs, motion, z)))
    return sorted(cuts, key=lambda c: c[0])


def bending_gradient(
    cs: CompiledSurface,
    h: float,
    motion: Motion,
    nu: float = 0.3,
    B: float = 1.0,
    rtol: float = 1e-8,
    model: str = "paper",
) -> tuple[np.ndarray, np.ndarray]:
    """dE_b/dx for the variables of ``motion`` (shape (n,)) and its error estimate (module docstring).

    0 < h < h_max (the caller handles h = 0, where E_b = 0 for every parameter, and refuses h_max).
    """
    n = len(motion.names)
    weights = density_weights(model, nu)
    base = np.array([weights.get(o, 0.0) for o in cs.kernels.outputs("bending")])
    family = "bending_dp" if model == "paper" else "koiter_dp"
    cols = cs.kernels.outputs(family)
    ub, vb = u_breaks(cs, h, rtol), v_breaks(cs, h)
    used = [k for k in range(len(cs.param_names)) if np.any(motion.params[:, k] != 0)]
    # the weights of the bending_dp columns per used parameter: (n_columns, m)
    coef = np.array(
        [
            [weights.get(c.rsplit("__", 1)[0], 0.0) if c.endswith(f"__{cs.param_names[k]}") else 0.0 for k in used]
            for c in cols
        ]
    )

    def fn(uf: np.ndarray, vf: np.ndarray) -> np.ndarray:
        raw = cs.kernels.grid(family, cs.param_values, cs.piece_index(uf), uf, vf, h, cs.structure.eps_at(uf))
        return _checked(raw @ coef, "bending sensitivity density")

    lines: list[tuple[np.ndarray, Callable[[], tuple[float, float]]]] = []
    a, b = cs.u_range
    for u, mv in _cuts(cs, motion):
        if np.any(mv != 0):
            lines.append((mv, _jump(cs, h, base, u, vb, rtol)))
    for e, (u, side, sign) in enumerate(((a, "right", -1.0), (b, "left", 1.0))):
        if np.any(motion.u_ends[:, e] != 0):
            lines.append((sign * motion.u_ends[:, e], _side_line(cs, h, base, u, side, vb, rtol)))
    density = grid_density(cs, h, "bending", weights, "bending density")
    for e, (v, sign) in enumerate(((cs.v_range[0], -1.0), (cs.v_range[1], 1.0))):
        if np.any(motion.v_ends[:, e] != 0):
            lines.append((sign * motion.v_ends[:, e], _v_end_line(cs, h, density, v, ub, rtol)))
    grad, err = np.zeros(n), np.zeros(n)
    if used:
        q, q_err = surface_integrals(cs, h, fn, ub, vb, rtol, "bending energy gradient")
        grad += motion.params[:, used] @ q
        err += np.abs(motion.params[:, used]) @ q_err
    for mv, line in lines:
        val, val_err = line()
        grad += mv * val
        err += np.abs(mv) * val_err
    return B * grad, B * err


def _checked(dens: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(dens)):
        i = int(np.argmax(~np.isfinite(dens)))
        raise NonFiniteError(f"{what}: expected finite values, got {float(dens[i])!r}. Keep h below h_max.")
    return dens


def _jump(
    cs: CompiledSurface, h: float, coef: np.ndarray, u: float, vbr: np.ndarray, rtol: float
) -> Callable[[], tuple[float, float]]:
    """int (f(u-, v) - f(u+, v)) dv, to rtol of the larger of the jump and int |f(u+, v)| dv."""
    left, right = _stencil(cs, h, u, "left"), _stencil(cs, h, u, "right")

    def run() -> tuple[float, float]:
        size = initial_size(lambda v: _limit(cs, h, coef, right, "right", v), vbr)
        r = line_integral(
            lambda v: _limit(cs, h, coef, left, "left", v) - _limit(cs, h, coef, right, "right", v),
            vbr,
            rtol,
            f"bending density jump at u={u!r}",
            h,
            atol=rtol * size,
        )
        return r.value, r.error

    return run


def _side_line(
    cs: CompiledSurface, h: float, coef: np.ndarray, u: float, side: str, vbr: np.ndarray, rtol: float
) -> Callable[[], tuple[float, float]]:
    """int f(u, v) dv at an end u of u_range, the limit from inside."""
    stencil = _stencil(cs, h, u, side)

    def run() -> tuple[float, float]:
        r = line_integral(
            lambda v: _limit(cs, h, coef, stencil, side, v), vbr, rtol, f"bending density at the end u={u!r}", h
        )
        return r.value, r.error

    return run


def _v_end_line(
    cs: CompiledSurface,
    h: float,
    density: Callable[[np.ndarray, np.ndarray], np.ndarray],
    v: float,
    ub: np.ndarray,
    rtol: float,
) -> Callable[[], tuple[float, float]]:
    """int f(u, v) du along an end v of v_range (``density``: :func:`.integrals.grid_density`)."""
    vv = np.array([v])

    def run() -> tuple[float, float]:
        r = line_integral(lambda uu: density(uu, vv), ub, rtol, f"bending density at the end v={v!r}", h)
        return r.value, r.error

    return run


# ------------------------------------------------------------------ folds
def _fold_direction(val: tuple[np.ndarray, np.ndarray], der: tuple[np.ndarray, ...]) -> np.ndarray:
    """The derivative of g = (c - c0)^2 sqrt(G) along one direction, from values and derivatives of both sides.

    Rows of ``val`` and ``der``: n0 (3), dn = n - n0 (3), G.  c - c0 = N / D with
    N = dm . (m + m0), D = 2 (|m| + |m0|) (cancellation-free; m0 = n0- + n0+,
    dm = dn- + dn+, m = m0 + dm), so d(c - c0) = (dN D - N dD) / D^2.  G is taken
    from the right side, with its derivative.
    """
    (L, R), (dL, dR) = val, der
    m0, dm = L[:3] + R[:3], L[3:6] + R[3:6]
    m = m0 + dm
    d_m0, d_dm = dL[:3] + dR[:3], dL[3:6] + dR[3:6]
    d_m = d_m0 + d_dm
    nm, nm0 = np.sqrt((m * m).sum(0)), np.sqrt((m0 * m0).sum(0))
    N = (dm * (m + m0)).sum(0)
    D = 2 * (nm + nm0)
    dN = (d_dm * (m + m0)).sum(0) + (dm * (d_m + d_m0)).sum(0)
    dD = 2 * ((m * d_m).sum(0) / nm + (m0 * d_m0).sum(0) / nm0)
    dc = N / D
    d_dc = (dN * D - N * dD) / (D * D)
    G, dG = R[6], dR[6]
    sg = np.sqrt(G)
    return 2 * dc * d_dc * sg + dc * dc * dG / (2 * sg)


def _fold_value(val: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    L, R = val
    m0, dm = L[:3] + R[:3], L[3:6] + R[3:6]
    m = m0 + dm
    dc = (dm * (m + m0)).sum(0) / (2 * (np.sqrt((m * m).sum(0)) + np.sqrt((m0 * m0).sum(0))))
    return dc * dc * np.sqrt(R[6])


def _fold_scale(parts: Callable[[np.ndarray], tuple], vbr: np.ndarray) -> float:
    """A size of the fold energy's derivatives: |g| summed over the initial v nodes, per unit length (absolute
    floor).
    """
    return initial_size(lambda v: _fold_value(parts(v)[0]), vbr) / (vbr[-1] - vbr[0])


def _select(rows: np.ndarray, cols: tuple[str, ...], suffix: str) -> np.ndarray:
    """The 7 fold rows (n0, dn, G) of one derivative direction, by column suffix."""
    names = ("n0_r", "n0_t", "n0_z", "dn_r", "dn_t", "dn_z", "G")
    return np.stack([rows[cols.index(f"{c}__{suffix}")] for c in names])


def fold_gradient(
    cs: CompiledSurface, h: float, motion: Motion, sigma: float, B: float = 1.0, rtol: float = 1e-8
) -> tuple[np.ndarray, np.ndarray]:
    """Sum over folds of dE_fo,i/dx for the variables of ``motion`` (shape (n,)) and its error estimate."""
    n = len(motion.names)
    grad, err = np.zeros(n), np.zeros(n)
    used = [k for k in range(len(cs.param_names)) if np.any(motion.params[:, k] != 0)]
    vbr = v_breaks(cs, h)
    cols_p = cs.kernels.outputs("fold_dp")
    cols_u = cs.kernels.outputs("fold_du")
    for i in range(len(cs.folds)):
        cache: dict[bytes, tuple] = {}

        def parts(v: np.ndarray, i: int = i, cache: dict = cache) -> tuple:
            key = v.tobytes()
            if key not in cache:
                if len(cache) > 32:
                    cache.clear()
                cache[key] = (
                    fold_sides(cs, i, v, h, "fold"),
                    fold_sides(cs, i, v, h, "fold_dp"),
                    fold_sides(cs, i, v, h, "fold_du") if np.any(motion.folds[:, i] != 0) else None,
                )
            return cache[key]

        dirs: list[tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]] = []
        for k in used:

            def along(v: np.ndarray, p: str = cs.param_names[k]) -> np.ndarray:
                return _fold_direction(parts(v)[0], tuple(_select(r, cols_p, p) for r in parts(v)[1]))

            dirs.append((motion.params[:, k], along))
        if np.any(motion.folds[:, i] != 0):
            dirs.append(
                (
                    motion.folds[:, i],
                    lambda v: _fold_direction(parts(v)[0], tuple(_select(r, cols_u, "u") for r in parts(v)[2])),
                )
            )
        atol = rtol * _fold_scale(parts, vbr)
        for mv, fn in dirs:
            r = line_integral(fn, vbr, rtol, f"fold energy gradient of fold {i}", h, atol=atol)
            grad += mv * r.value
            err += np.abs(mv) * r.error
        for e, (v, sign) in enumerate(((cs.v_range[0], -1.0), (cs.v_range[1], 1.0))):
            if np.any(motion.v_ends[:, e] != 0):
                g = float(_fold_value(fold_sides(cs, i, np.array([v]), h, "fold"))[0])
                grad += sign * motion.v_ends[:, e] * g
    return 0.5 * B * sigma * grad, 0.5 * B * sigma * err


# ------------------------------------------------------------------ public
def energy_and_gradient(
    cs: CompiledSurface,
    motion: Motion,
    h: float,
    kind: str,
    nu: float = 0.3,
    sigma: float = 1.0,
    B: float = 1.0,
    rtol: float = 1e-8,
    model: str = "paper",
) -> tuple[float, float, np.ndarray]:
    """(E, dE/dh, dE/dx) of ``kind`` in {"bending", "fold", "total"} at one h, 0 <= h < h_max.

    The caller checks h and the topology (:func:`.motion.check_topology`, once for all h).

    At h = 0 the energy is 0 for every value of the variables, so dE/dx = 0;
    dE/dh is the actuation force (+inf where a zero of w makes E ~ sqrt(h)).  Without variables
    (a surface without parameters) dE/dx is empty and no sensitivity kernel is asked for.
    """
    n = len(motion.names)
    parts = ("bending", "fold") if kind == "total" else (kind,)
    E = dh = 0.0
    grad = np.zeros(n)
    for part in parts:
        if part == "bending":
            E += energy.bending_energy(cs, h, nu=nu, B=B, rtol=rtol, model=model)
            dh += force.bending_force(cs, h, nu=nu, B=B, rtol=rtol, model=model)
            if h > 0 and n:
                grad += bending_gradient(cs, h, motion, nu=nu, B=B, rtol=rtol, model=model)[0]
        elif cs.folds:
            E += energy.fold_energy(cs, h, sigma=sigma, B=B, rtol=rtol)
            dh += force.fold_force(cs, h, sigma=sigma, B=B, rtol=rtol)
            if h > 0 and n:
                grad += fold_gradient(cs, h, motion, sigma, B=B, rtol=rtol)[0]
    return float(E), float(dh), grad
