"""The shape of an energy's or force's result: a float for one h, an array for an array of h.

Values and error estimates are computed on an array of the shape of h (one
more, last axis over the folds, for per-fold results) and returned in the
shape the caller gave h, with the error estimates only if asked.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["shape_out", "fold_out"]


def shape_out(vals: np.ndarray, errs: np.ndarray, ndim: int, return_error: bool) -> Any:
    """``vals`` (and ``errs`` if ``return_error``) as floats when h was a scalar (``ndim == 0``), else as arrays."""
    if ndim == 0:
        v, e = float(vals), float(errs)
        return (v, e) if return_error else v
    return (vals, errs) if return_error else vals


def fold_out(vals: np.ndarray, errs: np.ndarray, ndim: int, per_fold: bool, return_error: bool) -> Any:
    """Per-fold results (last axis over the folds): summed over the folds, or per fold with ``per_fold``.

    Per fold, a scalar h gives an array of shape (n_folds,).
    """
    if not per_fold:
        return shape_out(vals.sum(axis=-1), errs.sum(axis=-1), ndim, return_error)
    if ndim == 0:
        return (vals[()], errs[()]) if return_error else vals[()]
    return (vals, errs) if return_error else vals
