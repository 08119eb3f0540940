"""What a sweep evaluates: one registry of named quantities (columns and evaluation together), or a callable.

>>> QUANTITIES["saddle"].columns
('k_meridional', 'k_longitudinal')
>>> [name for name, q in QUANTITIES.items() if not q.needs_h]
['volume']
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ...errors import SweepError

if TYPE_CHECKING:
    from ...model.families.banana import Banana

__all__ = ["Quantity", "QUANTITIES", "evaluate", "check_quantity", "quantity_name", "quantity_needs_h"]


@dataclass(frozen=True)
class Quantity:
    """A named sweep quantity.

    Attributes
    ----------
    name : str
        The name passed to :func:`~goursat_sym.app.sweep.sweep`.
    columns : tuple of str
        Its output columns in the table.
    evaluate : callable
        ``evaluate(shell, h, rtol)``: one float per column at deformation ``h``
        (``None`` when the grid gives no h); ``rtol`` is the energy tolerance.
    needs_h : bool
        The grid must give ``h`` or ``h_frac``.
    """

    name: str
    columns: tuple[str, ...]
    evaluate: Callable[[Banana, float | None, float], tuple[float, ...]]
    needs_h: bool = True


def _opening(shell: Banana, h: float | None, rtol: float) -> tuple[float, ...]:
    return (float(shell.opening_area(h, normalised=True)),)


def _vertical_deformation(shell: Banana, h: float | None, rtol: float) -> tuple[float, ...]:
    return (float(shell.vertical_deformation(h)),)


def _bending_energy(shell: Banana, h: float | None, rtol: float) -> tuple[float, ...]:
    return (float(shell.surface.bending_energy(h, rtol=rtol)),)


def _fold_energy(shell: Banana, h: float | None, rtol: float) -> tuple[float, ...]:
    return (float(shell.surface.fold_energy(h, rtol=rtol)),)


def _total_energy(shell: Banana, h: float | None, rtol: float) -> tuple[float, ...]:
    return (float(shell.surface.total_energy(h, rtol=rtol)),)


def _volume(shell: Banana, h: float | None, rtol: float) -> tuple[float, ...]:
    return (float(shell.volume()),)


def _saddle_curvatures(shell: Banana, h: float | None, rtol: float) -> tuple[float, ...]:
    k_meridional, k_longitudinal = shell.saddle_curvatures(h)
    return (float(k_meridional), float(k_longitudinal))


#: Quantity name -> :class:`Quantity` (its columns and how it is evaluated).
QUANTITIES: dict[str, Quantity] = {q.name: q for q in (
    Quantity("opening", ("dS_bar",), _opening),
    Quantity("lambda", ("lambda",), _vertical_deformation),
    Quantity("bending", ("E_b",), _bending_energy),
    Quantity("fold", ("E_fold",), _fold_energy),
    Quantity("total", ("W",), _total_energy),
    Quantity("volume", ("volume",), _volume, needs_h=False),
    Quantity("saddle", ("k_meridional", "k_longitudinal"), _saddle_curvatures),
)}


def quantity_name(quantity: Any) -> str:
    """The name of a quantity in messages: the registry name, or the callable's ``__name__``."""
    return quantity if isinstance(quantity, str) else getattr(quantity, "__name__", type(quantity).__name__)


def check_quantity(quantity: Any) -> None:
    """SweepError unless ``quantity`` is a registered name or a callable."""
    if isinstance(quantity, str):
        if quantity not in QUANTITIES:
            close = difflib.get_close_matches(quantity, QUANTITIES, n=1)
            hint = f"Did you mean {close[0]!r}?" if close else "Pick one of those, or pass a callable."
            raise SweepError(f"sweep quantity: expected one of {tuple(QUANTITIES)} or a callable(Banana, h), "
                             f"got {quantity!r}. {hint}")
    elif not callable(quantity):
        raise SweepError(f"sweep quantity: expected one of {tuple(QUANTITIES)} or a callable(Banana, h), got "
                         f"{type(quantity).__name__}. Pass a name or a function.")


def quantity_needs_h(quantity: str | Callable[..., Any]) -> bool:
    """Whether the grid must give a deformation (a callable is always given one)."""
    return QUANTITIES[quantity].needs_h if isinstance(quantity, str) else True


def evaluate(quantity: str | Callable[..., Any], shell: Banana, h: float | None, rtol: float) -> Any:
    """The value at one point: a tuple of floats (named quantity), or a float or dict of floats (a callable)."""
    if callable(quantity):
        out = quantity(shell, h)
        if isinstance(out, Mapping):
            return {str(k): float(v) for k, v in out.items()}
        return float(out)
    return QUANTITIES[quantity].evaluate(shell, h, rtol)
