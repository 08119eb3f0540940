"""Checks of numeric arguments before any kernel runs (typed errors, never NaN)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import DeformationError, DomainError
from .compiled import CompiledSurface

__all__ = ["as_float_array", "check_u", "check_v", "check_h"]


def _first(arr: np.ndarray, mask: np.ndarray) -> str:
    """The first offending value, with its index when ``arr`` is not a scalar: '-0.1 (index 3 of 10)'."""
    flat, m = arr.ravel(), np.asarray(mask).ravel()
    i = int(np.argmax(m))
    where = f" (index {np.unravel_index(i, arr.shape) if arr.ndim > 1 else i} of {arr.size})" if arr.size > 1 else ""
    return f"{float(flat[i])!r}{where}"


def as_float_array(x: Any, what: str) -> np.ndarray:
    """``x`` as a float64 array; TypeError-like DomainError for non-numbers."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise DomainError(f"{what}: expected real numbers (scalar or array), got {type(x).__name__}. Pass floats.") from None
    if not np.all(np.isfinite(arr)):
        raise DomainError(f"{what}: expected finite numbers, got {_first(arr, ~np.isfinite(arr))}. "
                          "Remove NaN and inf values.")
    return arr


def _check_range(x: np.ndarray, rng: tuple[float, float], what: str) -> np.ndarray:
    a, b = rng
    tol = 1e-12 * max(1.0, abs(a), abs(b))
    bad = (x < a - tol) | (x > b + tol)
    if bad.any():
        raise DomainError(
            f"{what}: expected values in {what}_range=({a!r}, {b!r}), got {_first(x, bad)}. "
            f"Evaluate inside the range or widen {what}_range."
        )
    return np.clip(x, a, b)


def check_u(surface: CompiledSurface, x: Any) -> np.ndarray:
    return _check_range(as_float_array(x, "u"), surface.u_range, "u")


def check_v(surface: CompiledSurface, x: Any) -> np.ndarray:
    return _check_range(as_float_array(x, "v"), surface.v_range, "v")


def check_h(surface: CompiledSurface, x: Any) -> np.ndarray:
    """h must be finite and in [0, h_max]."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise DeformationError(f"h: expected real numbers, got {type(x).__name__}. Pass floats.") from None
    if not np.all(np.isfinite(arr)):
        raise DeformationError(f"h: expected a finite deformation, got {_first(arr, ~np.isfinite(arr))}. "
                               "Pass 0 <= h <= h_max.")
    if np.any(arr < 0):
        raise DeformationError(f"h: expected h >= 0, got {_first(arr, arr < 0)}. "
                               "The Goursat deformation is defined for h >= 0.")
    hm = surface.h_max
    if math.isfinite(hm) and np.any(arr > hm):
        raise DeformationError(
            f"h: expected h <= h_max={hm!r} (V2'^2 - h V1'^2 >= 0 on v_range={surface.v_range!r}), got "
            f"{_first(arr, arr > hm)}. "
            "Reduce h or narrow v_range."
        )
    return arr
