"""The registered families, and the family of whatever a caller passes (a name, a parametric surface, a family).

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

__all__ = ["register", "registered", "family_of", "DEFAULT_FAMILY"]

_FACTORIES: dict[str, Callable[[], Family]] = {"banana": banana_family}

#: The family the application layer uses when a caller names none (``gs.sweep(...)`` without ``family=``).
DEFAULT_FAMILY = "banana"


def register(name: str, factory: Callable[[], Family]) -> None:
    """Register a family under ``name`` (``factory()`` builds it when asked; a name is registered once)."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ParameterValueError(f"family name: expected an identifier such as 'shell', got {name!r}. Rename it.")
    if name in _FACTORIES and _FACTORIES[name] is not factory:
        raise ParameterValueError(f"family name: expected a new name, got {name!r}, already registered. "
                                  "Pick another name.")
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
        f"{x!r}. " + (f"Did you mean {close[0]!r}?" if close else "Pass one of those."))
