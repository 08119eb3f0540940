"""Expressions known by their text until someone reads them: the fields U1 ... V2 of the inputs.

A process that finds a surface's kernel module from the input text (the text
key, :mod:`.textkey`) needs no SymPy: it validated nothing because a process
before it did, on the same text.  So :class:`~.piece.Piece` and
:class:`~.surface.GoursatSurface` keep such an input as a :class:`LazyExpr`
and parse it when the field is first read: ``s.U1`` is a SymPy expression as
always.  Equality, hashing and ``repr`` read the fields, so they parse too
(with the same result as an eager parse: the same function on the same text).

:class:`ExprField` is the data descriptor behind those dataclass fields: it
stores what ``__init__`` was given (a LazyExpr, a SymPy expression, a string
or a number) and returns the SymPy expression.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import MISSING
from typing import Any

__all__ = ["LazyExpr", "ExprField", "raw_field"]

_LOCK = threading.RLock()


class LazyExpr:
    """``make(*args)`` computed on first use of :attr:`value`; ``text`` stands for it in text keys.

    ``make`` must be a module-level function (so the object pickles) and
    deterministic: the same arguments give the same expression in every
    process.
    """

    __slots__ = ("text", "make", "args", "_value")

    def __init__(self, text: str, make: Callable[..., Any], *args: Any) -> None:
        self.text = text
        self.make = make
        self.args = args
        self._value: Any = None

    @property
    def parsed(self) -> bool:
        """Whether :attr:`value` was computed already."""
        return self._value is not None

    @property
    def value(self) -> Any:
        """The SymPy expression (computed once)."""
        if self._value is None:
            with _LOCK:
                if self._value is None:
                    self._value = self.make(*self.args)
        return self._value

    def __reduce__(self) -> tuple[Any, ...]:
        return (LazyExpr, (self.text, self.make, *self.args))

    def __repr__(self) -> str:
        return f"LazyExpr({self.text!r})"


class ExprField:
    """A dataclass field holding a SymPy expression that may still be a :class:`LazyExpr`.

    ``default`` is the field's default (leave it out for a required field).
    Reading the field returns the expression (parsing a LazyExpr on first
    read); :func:`raw_field` returns what is stored, without parsing.
    """

    def __init__(self, default: Any = MISSING) -> None:
        self.default = default
        self.name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            if self.default is MISSING:
                raise AttributeError(self.name)  # dataclasses: a field without a default
            return self.default
        try:
            value = obj.__dict__["_raw_" + self.name]
        except KeyError:
            raise AttributeError(self.name) from None
        return value.value if isinstance(value, LazyExpr) else value

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__["_raw_" + self.name] = value


def raw_field(obj: Any, name: str) -> Any:
    """What the field ``name`` of ``obj`` stores: a LazyExpr, an expression or the user's value."""
    return obj.__dict__["_raw_" + name]
