"""A bounded memo of the most recently used answers, for every layer (it imports nothing of the package).

A design study or a sweep builds thousands of members of one family, and many of them ask the
same question again: the shell of :class:`~goursat_sym.model.families.banana.Banana` is built
from a surface whose domain and tangency points its helper surface has just found, with the
same functions and parameter values.  :class:`LRU` keeps such answers, keyed by everything they
depend on, and forgets the least recently used beyond its size.

Examples
--------
>>> from goursat_sym.memo import LRU
>>> m = LRU(2)
>>> m.get_or("a", lambda: 1), m.get_or("a", lambda: 2), len(m)
(1, 1, 1)
>>> m.get_or("b", lambda: 3), m.get_or("c", lambda: 4), "a" in m
(3, 4, False)
"""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, Generic, TypeVar

import numpy as np

__all__ = ["LRU", "PerOwner", "forget_all", "bits"]

V = TypeVar("V")


def bits(*values: Any) -> tuple[bytes, ...]:
    """Key parts for numbers: each value's float64 bytes (``-0.0`` and ``0.0`` differ, as answers may).

    >>> bits((0.0, 1.0), 2) == bits([0.0, 1.0], 2.0), bits(0.0) == bits(-0.0)
    (True, False)
    """
    return tuple(np.asarray(v, dtype=np.float64).tobytes() for v in values)


def _checked_size(size: int) -> int:
    if not isinstance(size, int) or isinstance(size, bool) or size < 1:
        raise ValueError(f"size: expected an integer >= 1, got {size!r}. Give how many answers to keep.")
    return size


#: Every memo made, for :func:`forget_all` (weakly: a memo goes with its owner).
_ALL: weakref.WeakSet[Any] = weakref.WeakSet()


def forget_all() -> None:
    """Empty every memo of the process: what is asked next is computed (a benchmark's cold round).

    Examples
    --------
    >>> m = LRU(4)
    >>> m.get_or("a", lambda: 1)
    1
    >>> forget_all(); len(m)
    0
    """
    for memo in list(_ALL):
        memo.clear()


class LRU(Generic[V]):
    """At most ``size`` answers by key, the least recently used dropped first; safe to share between threads.

    ``make`` runs outside the lock: two threads asking for a missing key at once may both compute
    it (the answers are equal by contract: a key holds everything the answer depends on), and the
    later one is kept.  An exception from ``make`` is raised to the caller and nothing is stored.

    Parameters
    ----------
    size : int
        The number of answers kept (>= 1).
    """

    def __init__(self, size: int) -> None:
        self.size = _checked_size(size)
        self._items: OrderedDict[Hashable, V] = OrderedDict()
        self._lock = threading.Lock()
        _ALL.add(self)

    def get_or(self, key: Hashable, make: Callable[[], V]) -> V:
        """The answer kept for ``key``, or ``make()`` (then kept)."""
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        value = make()
        with self._lock:
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)
        return value

    def __contains__(self, key: Hashable) -> bool:
        with self._lock:
            return key in self._items

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)

    def clear(self) -> None:
        """Forget every answer."""
        with self._lock:
            self._items.clear()


class PerOwner(Generic[V]):
    """One :class:`LRU` of ``size`` answers per owner object, dropped with its owner (a weak reference).

    For answers that depend on an object that is not hashable by value, such as a loaded kernel
    module: ``PerOwner(64).of(module).get_or(key, make)``.

    Examples
    --------
    >>> from types import ModuleType
    >>> memo = PerOwner(8)
    >>> a, b = ModuleType("a"), ModuleType("b")
    >>> memo.of(a).get_or(1, lambda: "a"), memo.of(b).get_or(1, lambda: "b"), memo.of(a).get_or(1, lambda: "?")
    ('a', 'b', 'a')
    """

    def __init__(self, size: int) -> None:
        self.size = _checked_size(size)
        self._lrus: weakref.WeakKeyDictionary[Any, LRU[V]] = weakref.WeakKeyDictionary()
        self._lock = threading.Lock()
        _ALL.add(self)

    def of(self, owner: Any) -> LRU[V]:
        """The memo of ``owner`` (made on first use)."""
        with self._lock:
            lru = self._lrus.get(owner)
            if lru is None:
                lru = self._lrus[owner] = LRU(self.size)
            return lru

    def clear(self) -> None:
        """Forget every owner's answers."""
        with self._lock:
            self._lrus.clear()
