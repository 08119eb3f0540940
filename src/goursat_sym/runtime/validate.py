"""Checks of numeric arguments before any kernel runs (typed errors, never NaN)."""

from __future__ import annotations

import decimal
import math
import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import DeformationError, DomainError, EnergyError, GoursatError
from .compiled import CompiledSurface

__all__ = [
    "as_float_array",
    "as_real_array",
    "real_dtype",
    "shown",
    "broadcast_shape",
    "check_u",
    "check_v",
    "check_h",
    "check_h_scalar",
    "checked",
    "operands",
    "H_MAX_RTOL",
    "diverges_at",
    "check_below_max",
    "check_material",
]

#: dtype kinds taken as real numbers: floats, signed and unsigned integers (bools, complex, strings are not).
_REAL_KINDS = "fiu"


def _first(arr: np.ndarray, mask: np.ndarray) -> str:
    """The first offending value, with its index when ``arr`` is not a scalar: '-0.1 (index 3 of 10)'."""
    flat, m = arr.ravel(), np.asarray(mask).ravel()
    i = int(np.argmax(m))
    where = f" (index {np.unravel_index(i, arr.shape) if arr.ndim > 1 else i} of {arr.size})" if arr.size > 1 else ""
    return f"{float(flat[i])!r}{where}"


def shown(x: Any, width: int = 60) -> str:
    """``x`` for a message: its type and a short repr ("str '0.5'", "complex (0.5+1j)"; NumPy scalars as Python's)."""
    if isinstance(x, np.generic):
        x = x.item()
    text = repr(x)
    return f"{type(x).__name__} {text if len(text) <= width else text[:width] + '...'}"


def _describe(x: Any, arr: np.ndarray | None) -> str:
    """What a non-real input is, for a message: 'complex (0.5+1j)', "str '0.5'", 'an array of dtype <U1'."""
    if arr is None:
        return shown(x) if isinstance(x, (list, tuple)) else type(x).__name__
    if arr.ndim == 0 and not isinstance(x, np.ndarray):
        return shown(x)
    if arr.dtype.kind == "O":
        odd = next((e for e in arr.ravel() if not _is_real_number(e)), None)
        return f"an array or list holding {shown(odd, 40)}"
    return f"an array of dtype {arr.dtype}"


def _is_real_number(e: Any) -> bool:
    return isinstance(e, (numbers.Real, decimal.Decimal)) and not isinstance(e, (bool, np.bool_))


def real_dtype(x: Any) -> np.ndarray | None:
    """``x`` as an array of a real dtype (floats, integers) without copying, or None if it is not one.

    Bools, complex numbers (even with a zero imaginary part), strings, None, dates and
    object arrays other than of real numbers are not real numbers.
    """
    if isinstance(x, (bool, np.bool_, str, bytes, complex, np.complexfloating)) or x is None:
        return None
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError, OverflowError):  # a ragged list
        return None
    if arr.dtype.kind in _REAL_KINDS:
        return arr
    if arr.dtype.kind == "O" and arr.size and all(_is_real_number(e) for e in arr.ravel()):
        try:
            return arr.astype(np.float64)
        except (TypeError, ValueError, OverflowError):  # an int beyond the float range
            return None
    return None


def as_real_array(x: Any, what: str, error: type[GoursatError] = DomainError, fix: str = "Pass floats.") -> np.ndarray:
    """``x`` as a float64 array of real numbers (no finiteness check); ``error`` for anything else.

    Complex input is refused, never cast (NumPy would drop the imaginary part), and
    so are bools, strings, None and lists mixing such values.
    """
    arr = real_dtype(x)
    if arr is None:
        try:
            seen = np.asarray(x) if not isinstance(x, (list, tuple)) else None
        except (TypeError, ValueError, OverflowError):
            seen = None
        if isinstance(x, (complex, np.complexfloating)) or (seen is not None and seen.dtype.kind == "c"):
            fix = (
                "Pass real numbers: a complex value is refused, not cut to its real part (np.real(x) if that is meant)."
            )
        raise error(
            f"{what}: expected real numbers (a float, an int or an array of them), got {_describe(x, seen)}. {fix}"
        )
    try:
        return arr.astype(np.float64, copy=False)
    except OverflowError:  # pragma: no cover - integer dtypes always fit a float64
        raise error(f"{what}: expected numbers within the float range, got {shown(x)}. {fix}") from None


def as_float_array(x: Any, what: str) -> np.ndarray:
    """``x`` as a float64 array of finite real numbers; DomainError for anything else."""
    arr = as_real_array(x, what)
    if not np.all(np.isfinite(arr)):
        raise DomainError(
            f"{what}: expected finite numbers, got {_first(arr, ~np.isfinite(arr))}. Remove NaN and inf values."
        )
    return arr


def broadcast_shape(names: Sequence[str], arrays: Sequence[np.ndarray]) -> tuple[int, ...]:
    """The NumPy broadcast shape of ``arrays``; DomainError naming each shape if they do not broadcast."""
    try:
        return np.broadcast_shapes(*(a.shape for a in arrays))
    except ValueError:
        got = ", ".join(f"{n} {a.shape}" for n, a in zip(names, arrays))
        raise DomainError(
            f"{', '.join(names)}: expected shapes that broadcast together (NumPy rules), got {got}. "
            "Give arrays of one shape, or scalars, or add axes (e.g. u[:, None]) for a grid."
        ) from None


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
    arr = as_real_array(x, "h", DeformationError, "Pass floats 0 <= h <= h_max.")
    if not np.all(np.isfinite(arr)):
        raise DeformationError(
            f"h: expected a finite deformation, got {_first(arr, ~np.isfinite(arr))}. Pass 0 <= h <= h_max."
        )
    if np.any(arr < 0):
        raise DeformationError(
            f"h: expected h >= 0, got {_first(arr, arr < 0)}. The Goursat deformation is defined for h >= 0."
        )
    hm = surface.h_max
    if math.isfinite(hm) and np.any(arr > hm):
        raise DeformationError(
            f"h: expected h <= h_max={hm!r} (V2'^2 - h V1'^2 >= 0 on v_range={surface.v_range!r}), got "
            f"{_first(arr, arr > hm)}. "
            "Reduce h or narrow v_range."
        )
    return arr


def check_h_scalar(surface: CompiledSurface, x: Any, what: str) -> float:
    """One h (a number or a 0-d array) checked as :func:`check_h`; DeformationError for an array of h."""
    arr = check_h(surface, x)
    if arr.ndim != 0:
        raise DeformationError(f"{what}: expected one number, got an array of shape {arr.shape}. Call it once per h.")
    return float(arr)


_CHECKS = {"u": check_u, "v": check_v, "h": check_h}


def checked(surface: CompiledSurface, **named: Any) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """The broadcast shape and the flat broadcast arrays of the checked coordinates ``u``, ``v``, ``h``.

    Each is checked (:func:`check_u`, :func:`check_v`, :func:`check_h`: typed errors
    for non-real, non-finite or out-of-range values), then their shapes are
    broadcast (DomainError naming them if they do not).  An empty shape (a size-0
    axis) gives empty flat arrays: callers return empty results without
    running a kernel.
    """
    arrs = [_CHECKS[k](surface, x) for k, x in named.items()]
    shape = broadcast_shape(tuple(named), arrs)
    return shape, [np.broadcast_to(a, shape).ravel() for a in arrs]


def operands(surface: CompiledSurface, **named: Any) -> list[np.ndarray]:
    """The checked coordinates ``u``, ``v``, ``h`` as given (not expanded), once their shapes are known to broadcast.

    The inputs of :func:`goursat_sym.runtime.chunks.map_points`, which broadcasts them chunk by chunk
    (an empty shape gives an empty result without a kernel call); the checks are :func:`checked`'s.
    """
    arrs = [_CHECKS[k](surface, x) for k, x in named.items()]
    broadcast_shape(tuple(named), arrs)
    return arrs


# ------------------------------------------------------------ h near h_max
#: h within this relative distance of h_max is h_max (its own rounding); h_max (1 - 1e-12) is finite.
H_MAX_RTOL = 4e-16

#: Why h = h_max is refused (the forces' and energy gradients' reason).
WHY_BELOW_MAX = (
    "the bending energy diverges like log(1/(h_max - h)) and its derivative like 1/(h_max - h): no "
    "finite force holds the shell there"
)


def diverges_at(cs: CompiledSurface, h: float) -> bool:
    """Whether the bending energy is infinite at h: h = h_max (to rounding), where z' vanishes on a u line."""
    return math.isfinite(cs.h_max) and cs.h_max > 0 and h >= cs.h_max * (1.0 - H_MAX_RTOL)


def check_below_max(cs: CompiledSurface, h: Any, what: str, why: str = WHY_BELOW_MAX) -> np.ndarray:
    """h as for the energies (typed errors for h < 0, > h_max, NaN), and h = h_max refused (``why`` in the message)."""
    hh = check_h(cs, h)
    at_max = np.array([diverges_at(cs, float(x)) for x in hh.ravel()], dtype=bool).reshape(hh.shape)
    if at_max.any():
        x = float(hh[at_max].ravel()[0])
        raise DeformationError(
            f"{what}: expected h < h_max={cs.h_max!r}, got h={x!r}. At h_max {why}. "
            "Evaluate at h < h_max (e.g. 0.999 * h_max)."
        )
    return hh


# ------------------------------------------------------ material, accuracy
#: ``check_material``'s default sigma: a call that takes no fold constant (None is a bad value, not "none").
_NO_SIGMA: Any = object()


def check_material(nu: float, B: float, rtol: float, sigma: Any = _NO_SIGMA) -> None:
    """Typed errors (EnergyError) for material and accuracy arguments out of range or not real numbers (bools too)."""
    given = (("nu", nu), ("B", B), ("rtol", rtol)) + ((("sigma", sigma),) if sigma is not _NO_SIGMA else ())
    for name, x in given:
        if (
            isinstance(x, (bool, np.bool_))
            or not isinstance(x, (int, float, np.floating, np.integer))
            or not math.isfinite(float(x))
        ):
            raise EnergyError(f"{name}: expected a finite real number, got {x!r}. Pass a float.")
    if sigma is _NO_SIGMA:
        sigma = None
    if not -1.0 < nu <= 0.5:
        raise EnergyError(f"nu: expected Poisson's ratio in (-1, 0.5], got {nu!r}. Pass e.g. nu=0.3.")
    if not B > 0:
        raise EnergyError(f"B: expected a bending modulus > 0, got {B!r}. Pass e.g. B=1.0.")
    if sigma is not None and not sigma > 0:
        raise EnergyError(f"sigma: expected a fold constant > 0, got {sigma!r}. Pass e.g. sigma=2/sqrt(3).")
    if not 1e-14 <= rtol <= 1e-1:
        raise EnergyError(f"rtol: expected 1e-14 <= rtol <= 1e-1, got {rtol!r}. Pass e.g. rtol=1e-8.")
