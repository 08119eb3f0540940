"""How a surface's domain moves with its design variables: the data of the moving-boundary (Leibniz) terms.

A gradient is taken with respect to *design variables* (a surface's kernel
parameters, or a family's own parameters such as the banana's v0).  Each
variable moves the kernel parameters (``params``: d p / d x) and may move the
domain: the junctions between pieces, the u ends, the v ends and the folds.
:class:`Motion` holds these derivatives, one row per variable; the model
builds it (it knows how its junctions depend on its parameters), with the
runtime's helpers for what only the kernels know:

* :func:`tangency_motion`: a simple zero x of w = U1 U2' - U2 U1' moves by
  dx/dp = -w_p / w_u (implicit function theorem; the ``profile_dp`` and
  ``profile_du`` kernels);
* :func:`rest_angle_gradient`: d theta(u, 0)/dp at an end u, from the polar
  angle phi = atan2(U2, U1): theta(u, 0) = theta0 + sum_i tau_i (phi(b_i) - phi(a_i))
  over the intervals of constant tau = eps sign(w), so its derivative needs
  only phi_p = (U1 U2_p - U2 U1_p) / P at the interval ends and phi_u = w / P
  times their motion (no integral);
* :func:`check_topology`: the typed error where the domain's topology changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import TopologyError
from .compiled import CompiledSurface

__all__ = [
    "Motion",
    "fixed_motion",
    "tangency_motion",
    "zero_motion",
    "rest_angle_gradient",
    "check_topology",
    "profile_at",
]


@dataclass(frozen=True)
class Motion:
    """d(domain)/d(variable) for the variables of a gradient; every array has one row per variable.

    Attributes
    ----------
    names : tuple of str
        The variables (n of them).
    params : ndarray, shape (n, n_params)
        d(kernel parameter)/d(variable).
    junctions : ndarray, shape (n, n_junctions)
    u_ends, v_ends : ndarray, shape (n, 2)
    folds : ndarray, shape (n, n_folds)
    """

    names: tuple[str, ...]
    params: np.ndarray
    junctions: np.ndarray
    u_ends: np.ndarray
    v_ends: np.ndarray
    folds: np.ndarray

    def select(self, names: tuple[str, ...]) -> Motion:
        """The rows of ``names`` (a subset of :attr:`names`, in that order)."""
        idx = [self.names.index(n) for n in names]
        return Motion(names, self.params[idx], self.junctions[idx], self.u_ends[idx], self.v_ends[idx], self.folds[idx])


def profile_at(cs: CompiledSurface, family: str, x: float, side: str = "right") -> dict[str, float]:
    """The outputs of a u-axis family (``profile``, ``profile_dp``, ``profile_du``) at x on one side."""
    xx = np.array([float(x)])
    pid = cs.piece_index(xx, side=side)
    rows, _ = cs.kernels.rows(family, cs.param_values, xx, pid=pid)
    return dict(zip(cs.kernels.outputs(family), (float(r[0]) for r in rows)))


def tangency_motion(cs: CompiledSurface, x: float) -> np.ndarray:
    """dx/dp (shape (n_params,)) of the simple zero x of w: -w_p / w_u on the piece that holds x.

    Raises :class:`~goursat_sym.errors.TopologyError` at a double zero (w_u = 0 there:
    two zeros meet or leave, the derivative does not exist).
    """
    du = profile_at(cs, "profile_du", x)["w__u"]
    pr = profile_at(cs, "profile", x)
    if not abs(du) > 1e-8 * math.sqrt(max(pr["c2"] * pr["P"], 1e-300)) / (cs.u_range[1] - cs.u_range[0]):
        raise TopologyError(
            f"gradient: expected a simple zero of w = U1 U2' - U2 U1' at u={x!r}, got dw/du = {du:.3g}: two zeros "
            "of w meet there, and the folds or layers they carry appear or vanish with the parameters. Move the "
            "parameters off this value."
        )
    dp = profile_at(cs, "profile_dp", x)
    return np.array([-dp[f"w__{p}"] / du for p in cs.param_names])


def fixed_motion(cs: CompiledSurface, tangent_folds: bool) -> Motion:
    """The motion of a surface whose ranges are numbers: the kernel parameters are the variables.

    Nothing moves but the folds that sit on zeros of w when ``tangent_folds``
    (``folds="tangent"``): they follow the zeros (:func:`tangency_motion`).
    """
    n = len(cs.param_names)
    folds = np.zeros((n, len(cs.folds)))
    fixed = Motion(
        tuple(cs.param_names), np.eye(n), np.zeros((n, len(cs.junctions))), np.zeros((n, 2)), np.zeros((n, 2)), folds
    )
    if not tangent_folds or n == 0:
        return fixed
    moving = np.stack([zero_motion(cs, fixed, x) for x in cs.folds], axis=1) if cs.folds else folds
    return replace(fixed, folds=moving)


def _junction_at(cs: CompiledSurface, x: float) -> int | None:
    L = cs.u_range[1] - cs.u_range[0]
    return next((i for i, j in enumerate(cs.junctions) if abs(j - x) <= 1e-9 * L), None)


def zero_motion(cs: CompiledSurface, motion: Motion, z: float) -> np.ndarray:
    """d z / d(variable) of a sign change z of w: a junction's motion if w jumps sign across one, else -w_p / w_u."""
    i = _junction_at(cs, z)
    if i is not None:
        return motion.junctions[:, i]
    return motion.params @ tangency_motion(cs, z)


def _w_rate(cs: CompiledSurface, motion: Motion, x: float, side: str, along: np.ndarray) -> tuple[float, np.ndarray]:
    """w at x on one side and its total derivative per variable when x moves by ``along`` (shape (n,))."""
    pr, dp, du = (profile_at(cs, f, x, side) for f in ("profile", "profile_dp", "profile_du"))
    wp = np.array([dp[f"w__{p}"] for p in cs.param_names])
    return pr["w"], motion.params @ wp + du["w__u"] * along


def check_topology(cs: CompiledSurface, motion: Motion, what: str) -> None:
    """Refuse a gradient where a zero of w meets a junction or a u end (within 1e-9 of the u length) and leaves it.

    There a layer of the energy (or a tangent fold) enters or leaves a piece or
    the domain as the variables change: the derivative is one-sided.  A zero
    that stays on its junction or end (w = 0 there for every value of the
    variables, as at the banana's u_jun,1, or a sign change *across* a
    junction with both sides away from 0) moves with it and is no obstacle:
    the total derivative of w at the moving point must vanish on a side where
    w does.
    """
    if not motion.names:  # nothing varies: no topology can change
        return
    a, b = cs.u_range
    L = b - a
    ends: list[tuple[float, str, np.ndarray, tuple[str, ...]]] = [
        (a, "the start of u_range", motion.u_ends[:, 0], ("right",)),
        (b, "the end of u_range", motion.u_ends[:, 1], ("left",)),
    ]
    # a zero of w exactly at an end is no sign change inside u_range: look at the ends themselves too
    for z in (*cs.structure.tangency, a, b):
        points = list(ends)
        points += [(j, "a junction", motion.junctions[:, i], ("left", "right")) for i, j in enumerate(cs.junctions)]
        for x, name, along, sides in points:
            if abs(z - x) > 1e-9 * L:
                continue
            for side in sides:
                w, rate = _w_rate(cs, motion, x, side, along)
                pr = profile_at(cs, "profile", x, side)
                scale = math.sqrt(pr["P"] * pr["c2"])
                if abs(w) <= 1e-9 * scale and np.any(np.abs(rate) > 1e-7 * scale * (1.0 + np.abs(along))):
                    raise TopologyError(
                        f"{what}: expected the zeros of w = U1 U2' - U2 U1' inside the pieces, got one at u={z!r}, "
                        f"on {name} (u={x!r}), which leaves it as the variables change (dw/dx = "
                        f"{float(np.max(np.abs(rate))):.3g} there): the derivative is one-sided. Move the "
                        "parameters (or the ranges) off this value."
                    )


def rest_angle_gradient(cs: CompiledSurface, motion: Motion, u: float) -> tuple[np.ndarray, float]:
    """d theta(u, 0)/d(variable) at fixed u (shape (n,)), and theta_u(u-, 0) (for a moving end: add theta_u u').

    Uses the polar angle (module docstring): the breaks where tau changes are
    folds (whose motion is in ``motion``) and zeros of w (where phi_u = w / P = 0,
    so their motion does not enter).
    """
    st = cs.structure
    n = len(motion.names)
    a = cs.u_range[0]
    inside = [x for x in st.breaks[1:-1] if x < u]
    mids = 0.5 * (np.array([a, *inside]) + np.array([*inside, u]))
    tau = st.tau_at(mids)

    def phi_p(x: float, side: str) -> np.ndarray:
        pr, dp = profile_at(cs, "profile", x, side), profile_at(cs, "profile_dp", x, side)
        g = np.array([(pr["U1"] * dp[f"U2__{p}"] - pr["U2"] * dp[f"U1__{p}"]) / pr["P"] for p in cs.param_names])
        return motion.params @ g

    def motion_of(x: float) -> np.ndarray:
        for i, f in enumerate(cs.folds):
            if abs(f - x) <= 1e-12 * (cs.u_range[1] - a):
                return motion.folds[:, i]
        for i, j in enumerate(cs.junctions):
            if abs(j - x) <= 1e-12 * (cs.u_range[1] - a):
                return motion.junctions[:, i]
        return np.zeros(n)  # a zero of w: phi_u = 0 there

    pa = profile_at(cs, "profile", a, "right")
    out = (1.0 - tau[0]) * (phi_p(a, "right") + pa["w"] / pa["P"] * motion.u_ends[:, 0])  # theta0 = phi(a)
    for i, x in enumerate(inside):
        pr = profile_at(cs, "profile", x, "left")
        out = out + (tau[i] - tau[i + 1]) * (phi_p(x, "left") + pr["w"] / pr["P"] * motion_of(x))
    pr = profile_at(cs, "profile", u, "left")
    out = out + tau[-1] * phi_p(u, "left")
    return out, float(tau[-1] * pr["w"] / pr["P"])
