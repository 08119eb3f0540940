"""Kernel values on a fold line: the rows of a family on both sides, and the fold angle's parts.

A fold i sits at one u = u_fold,i, so every node of a fold line has the same
piece and panel sign on each side: they are scalars given to the drivers
(no arrays of them).  The rows come from :meth:`.kernels.Kernels.rows`, which
says exactly whether an output is not finite; only then does a family take
the general path (:func:`.fields.evaluate_flat`: the limits on the edge
V2'^2 = h V1'^2, or the :class:`~goursat_sym.errors.NonFiniteError` that names
the point), so a fold line is evaluated once (twice only where it must be).
The fold energy, its h-derivative (the fold force) and its parameter
gradient all read the fold line through :func:`fold_sides`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .compiled import CompiledSurface
from .fields import evaluate_flat
from .integrals import Integral

__all__ = ["fold_sides", "fold_parts", "fold_integrals"]


def fold_integrals(
    hh: np.ndarray, n_folds: int, once: Callable[[int, float], Integral], scale: float
) -> tuple[np.ndarray, np.ndarray]:
    """Values and error estimates, shape ``hh.shape + (n_folds,)``, of ``scale * once(i, h)`` (0 at h = 0).

    The loop that the fold energy and the fold force share: one line integral per fold and h.
    """
    vals, errs = np.zeros(hh.shape + (n_folds,)), np.zeros(hh.shape + (n_folds,))
    for idx, hv in np.ndenumerate(hh):
        if hv == 0.0:
            continue
        for i in range(n_folds):
            r = once(i, float(hv))
            vals[idx + (i,)], errs[idx + (i,)] = scale * r.value, scale * r.error
    return vals, errs


def fold_sides(cs: CompiledSurface, i: int, v: np.ndarray, h: float, family: str) -> tuple[np.ndarray, np.ndarray]:
    """Rows (n_outputs, n) of ``family`` (args u, v, h, eps) at fold i on v nodes, from the left and from the right.

    Where any output is not finite, both sides take the general path
    (:func:`.fields.evaluate_flat`: edge limits, or the error naming the point).
    """
    uf = cs.folds[i]
    st = cs.structure
    x = np.array([uf])
    k = int(st.interval(x)[0])
    pid_l, pid_r = int(cs.piece_index(x, side="left")[0]), int(cs.piece_index(x)[0])
    left, bad_l = cs.kernels.rows(family, cs.param_values, uf, v, h, float(st.eps[max(k - 1, 0)]), pid=pid_l)
    right, bad_r = cs.kernels.rows(family, cs.param_values, uf, v, h, float(st.eps[k]), pid=pid_r)
    if bad_l or bad_r:
        uu, hh = np.full(v.shape, uf), np.full(v.shape, h)
        left = evaluate_flat(cs, family, uu, v, hh, side=-1).T
        right = evaluate_flat(cs, family, uu, v, hh).T
    return left, right


def _rest_sqrt_g(cs: CompiledSurface, i: int, v: np.ndarray) -> np.ndarray:
    """sqrt(G) at fold i on v nodes (G is h-free and continuous across the fold: the rest forms after it)."""
    uf = cs.folds[i]
    x = np.array([uf])
    tau = float(cs.structure.tau[int(cs.structure.interval(x)[0])])
    forms, bad = cs.kernels.rows("forms_rest", cs.param_values, uf, v, tau, pid=int(cs.piece_index(x)[0]))
    if bad:
        forms = evaluate_flat(cs, "forms", np.full(v.shape, uf), v, np.zeros_like(v)).T
    return np.sqrt(forms[cs.kernels.column("forms_rest", "G")])


def fold_parts(cs: CompiledSurface, i: int, v: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """At fold i on v nodes: c - c0 (cancellation-free), m = n- + n+ (rows, (3, n)) and sqrt(G).

    c = cos(alpha/2) = |m| / 2, from the ``normal_delta`` rows of both sides
    (:func:`fold_sides`): c - c0 = (Dm . (m + m0)) / (2 (|m| + |m0|)).
    """
    left, right = fold_sides(cs, i, v, h, "normal_delta")
    m0 = left[:3] + right[:3]
    dm = left[3:] + right[3:]
    m = m0 + dm
    den = np.sqrt((m * m).sum(axis=0)) + np.sqrt((m0 * m0).sum(axis=0))
    dc = np.where(den > 0, (dm * (m + m0)).sum(axis=0) / np.where(den > 0, 2 * den, 1.0), 0.0)
    return dc, m, _rest_sqrt_g(cs, i, v)
