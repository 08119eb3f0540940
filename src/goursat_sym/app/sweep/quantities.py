"""What a sweep evaluates: a quantity of the family (by name, or a :class:`~goursat_sym.model.families.Quantity`),
or a user's callable ``fn(member, h)``.

A named quantity and a :class:`~goursat_sym.model.families.Quantity` (e.g. from
:func:`~goursat_sym.model.families.user_quantity`) give their ``columns``; a callable returns a
float (column ``value``) or a dict of floats (one column per key, the same keys at every point).

>>> from goursat_sym.model.families import Family, Parameter, Quantity
>>> fam = Family("demo", (Parameter("a"),), {"twice": Quantity("twice", ("y",), lambda m, h, o: (2 * h,))})
>>> q = resolve(fam, "twice")
>>> columns_of(q), value_at(fam, q, None, 0.25, None)
(('y',), (0.5,))
>>> value_at(fam, resolve(fam, lambda m, h: {"a": h, "b": -h}), None, 0.5, None)
{'a': 0.5, 'b': -0.5}
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ...errors import GoursatError, SweepError
from ...model.families import Family, Options, Quantity

__all__ = ["QuantitySpec", "resolve", "quantity_name", "needs_h", "columns_of", "value_at"]

#: What a caller passes: a quantity name of the family, a Quantity, or a callable f(member, h).
QuantitySpec = str | Quantity | Callable[..., Any]


def quantity_name(quantity: Any) -> str:
    """The name of a quantity in messages: its name, or the callable's ``__name__``."""
    if isinstance(quantity, str | Quantity):
        return quantity if isinstance(quantity, str) else quantity.name
    return getattr(quantity, "__name__", type(quantity).__name__)


def resolve(family: Family, quantity: Any) -> Quantity | Callable[..., Any]:
    """The family's :class:`Quantity` for a name (a Quantity is itself, a callable stays a callable), or SweepError."""
    if isinstance(quantity, Quantity) or (callable(quantity) and not isinstance(quantity, str)):
        return quantity
    try:
        return family.quantity(quantity)
    except GoursatError as e:
        raise SweepError(f"sweep {e}") from None


def needs_h(quantity: Quantity | Callable[..., Any]) -> bool:
    """Whether the grid must give a deformation (a callable is always given one)."""
    return quantity.needs_h if isinstance(quantity, Quantity) else True


def columns_of(quantity: Quantity | Callable[..., Any]) -> tuple[str, ...] | None:
    """The columns of a Quantity; None for a callable (known from its first value)."""
    return quantity.columns if isinstance(quantity, Quantity) else None


def value_at(
    family: Family, quantity: Quantity | Callable[..., Any], member: Any, h: float | None, options: Options | None
) -> Any:
    """The value at one point: a tuple of floats (a Quantity), or a float or a dict of floats (a callable)."""
    if isinstance(quantity, Quantity):
        return tuple(float(x) for x in family.evaluate(member, quantity, h, options or Options()))
    out = quantity(member, h)
    if isinstance(out, Mapping):
        return {str(k): float(v) for k, v in out.items()}
    return float(out)
