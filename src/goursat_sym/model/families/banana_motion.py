"""How the banana's domain moves with its seven design variables R1, alpha1, alpha2, b, c, d, v0.

The kernel parameters are R1, alpha1, alpha2, b, c, d (v0 is not one: it is
the v range (-v0, v0)).  The junctions are closed forms,

    u_jun,1 = R1 alpha1,   u_jun,2 = R1 (2 alpha1 - alpha2),
    u_arc = u_jun,2 + R2 (pi - alpha2),   R2 = (2 sin alpha1 / sin alpha2 - 1) R1,

differentiated by hand below (each checked against central differences in
``tests/test_gradients_banana.py``).  The closing point u_cl,0 is u_arc for
tangent folds; otherwise it is the first root of sin theta(u, 0) (ERRATA 12),
and moves by du_cl/dx = -(d theta(u_cl, 0)/dx) / theta_u(u_cl-, 0)
(:func:`goursat_sym.runtime.motion.rest_angle_gradient`).  Folds at a
junction move with it; a tangent fold with its zero of w
(:func:`goursat_sym.runtime.motion.tangency_motion`); a fold given as a
number stays put.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ...errors import TopologyError
from ...runtime.motion import Motion, rest_angle_gradient, zero_motion

__all__ = ["VARIABLES", "banana_motion", "junction_derivatives"]

#: The banana's design variables, in the order of every gradient dict.
VARIABLES = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")


def junction_derivatives(R1: float, a1: float, a2: float) -> np.ndarray:
    """d(u_jun,1, u_jun,2, u_arc)/d(R1, alpha1, alpha2, b, c, d, v0): shape (7, 3)."""
    R2 = (2 * math.sin(a1) / math.sin(a2) - 1) * R1
    dR2 = np.array(
        [R2 / R1, 2 * math.cos(a1) / math.sin(a2) * R1, -2 * math.sin(a1) * math.cos(a2) / math.sin(a2) ** 2 * R1]
    )
    j1 = np.array([a1, R1, 0.0])
    j2 = np.array([2 * a1 - a2, 2 * R1, -R1])
    arc = j2 + dR2 * (math.pi - a2) - np.array([0.0, 0.0, R2])
    out = np.zeros((7, 3))
    out[:3] = np.stack([j1, j2, arc], axis=1)
    return out


def banana_motion(sh: Any) -> Motion:
    """The :class:`~goursat_sym.runtime.motion.Motion` of a :class:`~.banana.Banana`'s surface over :data:`VARIABLES`.

    (``sh`` is not annotated with the class: this module is imported by :mod:`.banana`.)
    """
    if sh.alpha2 >= sh.alpha1:
        raise TopologyError(
            f"banana gradient: expected alpha2 < alpha1, got alpha1 = alpha2 = {sh.alpha1!r}: the middle arc C1r "
            "has zero length there and appears as alpha2 decreases, so the derivatives in alpha1 and alpha2 are "
            "one-sided. Evaluate at alpha2 < alpha1 (e.g. alpha2 = alpha1 - 1e-6)."
        )
    s = sh.surface.compiled
    jd = junction_derivatives(sh.R1, sh.alpha1, sh.alpha2)
    params = np.zeros((7, len(s.param_names)))
    for k, p in enumerate(s.param_names):
        params[VARIABLES.index(p), k] = 1.0
    v_ends = np.zeros((7, 2))
    v_ends[6] = (-1.0, 1.0)
    fixed = Motion(VARIABLES, params, jd[:, :2], np.zeros((7, 2)), v_ends, np.zeros((7, len(s.folds))))
    folds = np.stack([_fold_motion(sh, f, fixed) for f in s.folds], axis=1) if s.folds else fixed.folds
    partial = replace(fixed, folds=folds)  # what the closing point's motion depends on
    if sh.u_cl0 == sh.u_arc_end:
        u_end = jd[:, 2]
    else:
        dtheta, theta_u = rest_angle_gradient(s, partial, sh.u_cl0)
        if not abs(theta_u) > 0:
            raise TopologyError(
                f"banana gradient: expected the rest section to cross y = 0 at u_cl0={sh.u_cl0!r}, "
                "got a tangential touch (theta_u = 0). Move the parameters."
            )
        u_end = -dtheta / theta_u
    return replace(partial, u_ends=np.stack([np.zeros(7), u_end], axis=1))


def _fold_motion(sh: Any, f: float, partial: Motion) -> np.ndarray:
    """A fold's motion: with its junction ("jun1", "jun2"), with its sign change of w ("tangent"), or none."""
    if sh.fold == "jun1":
        return partial.junctions[:, 0]
    if sh.fold == "jun2":
        return partial.junctions[:, 1]
    if sh.fold == "tangent":
        return zero_motion(sh.surface.compiled, partial, f)
    return np.zeros(len(partial.names))
