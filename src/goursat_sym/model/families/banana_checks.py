"""Checks of the banana's inputs: its seven parameters, and the scalars its section methods take.

Non-numbers (strings, None, lists, bools, complex numbers, arrays) raise
:class:`~goursat_sym.errors.ParameterValueError`; numbers out of range
:class:`~goursat_sym.errors.RangeError`, as do parameters whose derived scales
(h_max, the volume) leave [1e-100, 1e100], where the energies overflow or
underflow (e.g. d = 1e308 gave h_max = inf and lambda_max = NaN).
"""

from __future__ import annotations

import math
from typing import Any

from ...errors import GoursatError, ParameterValueError, RangeError
from ...runtime.validate import real_dtype, shown

__all__ = ["LOG_SPAN", "checked_parameters", "scalar"]

_NAMES = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")


def _number(name: str, x: Any) -> float:
    """A banana parameter as a float; ParameterValueError for anything but one real number."""
    arr = real_dtype(x)
    if arr is None or arr.ndim != 0:
        raise ParameterValueError(
            f"banana {name}: expected a real number, got {shown(x)}. Give {name} as a float.", field=name
        )
    return float(arr)


def scalar(x: Any, what: str, error: type[GoursatError], fix: str) -> float:
    """One finite real number (a float, an int, a 0-d array), else ``error`` saying that ``what`` takes a scalar."""
    arr = real_dtype(x)
    if arr is None or arr.ndim != 0 or not math.isfinite(float(arr)):
        got = f"an array of shape {arr.shape}" if arr is not None and arr.ndim else shown(x)
        raise error(f"{what}: expected one finite real number, got {got}. {fix}")
    return float(arr)


def checked_parameters(*values: Any) -> tuple[float, ...]:
    """(R1, alpha1, alpha2, b, c, d, v0) as floats, checked: ParameterValueError for non-numbers, RangeError for
    the rest.
    """
    R1v, alpha1, alpha2, bv, cv, dv, v0 = (_number(n, x) for n, x in zip(_NAMES, values))
    for name, x in (("R1", R1v), ("b", bv), ("c", cv), ("d", dv)):
        if not (math.isfinite(x) and x > 0):
            raise RangeError(f"banana {name}: expected a finite number > 0, got {x!r}. Give {name} > 0.", field=name)
    if not (0 < alpha2 <= alpha1 < math.pi / 2):
        raise RangeError(
            f"banana alpha1, alpha2: expected 0 < alpha2 <= alpha1 < pi/2, got alpha1={alpha1!r}, alpha2={alpha2!r}. "
            "Choose the angles in that range.",
            field="alpha2" if 0 < alpha1 < math.pi / 2 else "alpha1",
        )
    if not (0 < v0 < math.pi / 2):
        raise RangeError(f"banana v0: expected 0 < v0 < pi/2, got {v0!r}. Give v0 in (0, pi/2).", field="v0")
    lg = math.log10
    _representable(
        "h_max = d^2 / (c^2 tan^2 v0)",
        {"c": -2 * lg(cv), "d": 2 * lg(dv), "v0": -2 * lg(math.tan(v0))},
        "bring d / c closer to 1 (the shell's proportions)",
    )
    _representable(
        "the volume scale R1^2 b c^2 d",
        {"R1": 2 * lg(R1v), "b": lg(bv), "c": 2 * lg(cv), "d": lg(dv)},
        "rescale the lengths (units closer to the shell's size)",
    )
    return R1v, alpha1, alpha2, bv, cv, dv, v0


#: A derived quantity of the shell must lie in [10^-LOG_SPAN, 10^LOG_SPAN]: squares and products of it
#: (energies, gradients, the normalised opening Delta S / Vol^(2/3)) then stay finite and nonzero.
LOG_SPAN = 100.0


def _representable(what: str, terms: dict[str, float], fix: str) -> None:
    """RangeError unless 10^sum(terms) lies within 10^+-LOG_SPAN; its field: the parameter whose term pushes most."""
    log10_value = sum(terms.values())
    if not abs(log10_value) <= LOG_SPAN:
        worst = max(terms, key=lambda n: math.copysign(1.0, log10_value) * terms[n])
        raise RangeError(
            f"banana {', '.join(terms)}: expected {what} between 1e-{LOG_SPAN:g} and 1e{LOG_SPAN:g}, got "
            f"10^{log10_value:.4g}, beyond what double precision carries through the energies. Fix: {fix}.",
            field=worst,
        )
