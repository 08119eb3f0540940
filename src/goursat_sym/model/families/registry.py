"""The registered families, and the family of whatever a caller passes (a name, a parametric surface, a family).

:func:`family_of` turns a name, a surface or a family into the family to build members from;
:func:`member_family` finds the family a built member (or its surface) belongs to, for what the
views and meshes ask of it (:meth:`~.family.Family.closed_by_mirror`, :meth:`~.family.Family.describe`).

>>> family_of("banana").name, "banana" in registered()
('banana', True)
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from typing import Any

from ...errors import ParameterValueError
from ..surface import GoursatSurface
from .banana_family import banana_family
from .family import Family
from .surface_family import surface_family

__all__ = ["register", "registered", "family_of", "member_family", "DEFAULT_FAMILY"]

_FACTORIES: dict[str, Callable[[], Family]] = {"banana": banana_family}

#: The family the application layer uses when a caller names none (``gs.sweep(...)`` without ``family=``).
DEFAULT_FAMILY = "banana"


def register(name: str, factory: Callable[[], Family]) -> None:
    """Register a family under ``name`` (``factory()`` builds it when asked; a name is registered once)."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ParameterValueError(f"family name: expected an identifier such as 'shell', got {name!r}. Rename it.")
    if name in _FACTORIES and _FACTORIES[name] is not factory:
        raise ParameterValueError(
            f"family name: expected a new name, got {name!r}, already registered. Pick another name."
        )
    _FACTORIES[name] = factory


def registered() -> tuple[str, ...]:
    """The names of the registered families."""
    return tuple(_FACTORIES)


def family_of(x: Any) -> Family:
    """The family of ``x``: a :class:`~.family.Family` is itself, a registered name its family, a
    :class:`~goursat_sym.model.surface.GoursatSurface` the family of its ``params``."""
    if isinstance(x, Family):
        return x
    if isinstance(x, GoursatSurface):
        return surface_family(x)
    if isinstance(x, str) and x in _FACTORIES:
        return _FACTORIES[x]()
    close = difflib.get_close_matches(str(x), list(_FACTORIES), n=1) if isinstance(x, str) else []
    raise ParameterValueError(
        f"family: expected a registered name {list(_FACTORIES)}, a GoursatSurface with params or a Family, got "
        f"{x!r}. " + (f"Did you mean {close[0]!r}?" if close else "Pass one of those.")
    )


def member_family(x: Any) -> Family:
    """The family of a member ``x`` (or of a bare ``GoursatSurface``): the registered family that
    :meth:`~.family.Family.owns` it, else the family of its surface's ``params``.

    Raises
    ------
    ParameterValueError
        ``x`` is neither a ``GoursatSurface`` nor an object whose ``.surface`` is one.

    Examples
    --------
    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + a*cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 2), v_range=(-1, 1), params={"a": 1.0})
    >>> fam = member_family(s)
    >>> fam.parameter_names, fam.closed_by_mirror(s), fam.describe(s)
    (('a',), False, 'surface a=1')
    """
    for factory in _FACTORIES.values():
        fam = factory()
        if fam.owns(x):
            return fam
    s = getattr(x, "surface", x)
    if isinstance(s, GoursatSurface):
        return surface_family(s)
    raise ParameterValueError(
        f"member: expected a GoursatSurface or a family member (an object whose .surface is one), got "
        f"{type(x).__name__}. Pass the surface, or the member its family built."
    )
