"""A memo of Numba's typing of built-in scalar operations: ``x * y`` on two float64 is resolved once.

Numba types every call in a function it compiles, ``operator.mul(float64, float64)`` included, by
trying the templates registered for that function in turn (NumPy's ufunc rules among them) and
keeping the first that matches.  For ``*`` on two doubles that takes about 0.23 ms, and a generated
kernel has thousands of them: the README's first steps resolve about 5000 such calls, about a
fifth of their cold compile time.

:func:`install` wraps ``BaseFunction.get_call_type`` so that a call of a built-in function (from
the ``operator``, ``math`` or ``builtins`` modules) whose arguments are all plain scalars (float,
integer or boolean types, no literal types) and no keywords returns the signature found the first
time for the same function type, typing context and argument types.  The answer cannot go stale:
a function type's key is its typing key and its tuple of templates, and when more templates are
registered for a function Numba makes a new type (``BaseFunction.augment``), so a new key.  Every
other call (arrays, literals, keywords, dispatchers) goes through Numba as before.
``_impl_keys``, which lowering reads, is set by Numba on the first resolution as usual.
``tests/test_typing_memo.py`` checks that the types and call signatures of a compiled function are
those of Numba alone, and that a second compile is answered by the memo.
"""

from __future__ import annotations

import threading
from typing import Any

from numba.core import types
from numba.core.types import functions

__all__ = ["install", "installed", "memo_size"]

_SCALARS = (types.Float, types.Integer, types.Boolean)
_MODULES = frozenset({"_operator", "operator", "math", "builtins"})
_MEMO: dict[tuple[Any, Any, tuple[Any, ...]], Any] = {}
_LOCK = threading.Lock()
_ORIGINAL = functions.BaseFunction.get_call_type


def _memoisable(fnty: Any, args: tuple[Any, ...], kws: dict[str, Any]) -> bool:
    """A built-in function of plain scalars, without keywords."""
    if kws or not args:
        return False
    key = getattr(fnty, "typing_key", None)
    if getattr(key, "__module__", None) not in _MODULES:
        return False
    return all(isinstance(a, _SCALARS) and not isinstance(a, types.Literal) for a in args)


def _get_call_type(self: Any, context: Any, args: Any, kws: Any) -> Any:
    args = tuple(args)
    if not _memoisable(self, args, kws):
        return _ORIGINAL(self, context, args, kws)
    key = (self, context, args)
    sig = _MEMO.get(key)
    if sig is None:
        sig = _ORIGINAL(self, context, args, kws)
        if sig is not None:
            with _LOCK:
                _MEMO[key] = sig
    return sig


def install() -> None:
    """Put the memo in front of Numba's call typing (once per process; idempotent)."""
    with _LOCK:
        if functions.BaseFunction.get_call_type is not _get_call_type:
            functions.BaseFunction.get_call_type = _get_call_type  # type: ignore[method-assign]  # the wrapper


def installed() -> bool:
    """Whether :func:`install` has run."""
    return functions.BaseFunction.get_call_type is _get_call_type


def memo_size() -> int:
    """The number of signatures kept."""
    return len(_MEMO)
