"""Warming a family before its points are evaluated: here once, then once in each worker process.

A family's kernels are found, generated (SymPy), compiled (Numba) or loaded when a
member first calls them.  Left to the workers, every worker of a pool would derive and
compile a new surface's kernels at once, each on its own (on 2 cores, a new
user surface's first 8-point ``total`` sweep took 49 s on 2 processes against 19 s in
one).  So :func:`warm_here` evaluates the quantity once in the planning process on a
few sample members (:func:`~.plan.samples`: the first, and the first of each named
choice), before the tasks go out: whatever is missing is derived and compiled once, into
the cache the workers share.  Then :func:`warm_in_worker` does the same in a worker the
first time it serves that family and quantity (its first task of it): the kernel modules
are loaded from the cache and Numba's dispatchers find their compiled code, once per
worker process, which keeps them (a second sweep pays nothing).  :func:`warmups` counts
them per process.

Only a quantity of the family is evaluated (:func:`warm_samples`); for a user's callable
(code with effects of its own, evaluated where and as often as the grid says) the sample
members are only built, which loads their shape kernels.  Warming keeps nothing: errors
and warnings are dropped (a failing member is reported by its own point), and every point
is evaluated again by its task, so tables do not depend on it.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Sequence
from typing import Any

from ...model.families import Family, Options
from ...runtime.interpreted import compiled_calls
from .plan import PointJob, deformation
from .quantities import value_at

__all__ = ["Sample", "warm_samples", "warm_here", "warm_in_worker", "warmups"]

#: A member's values and the point jobs to try on it (the first that succeeds is evaluated).
Sample = tuple[dict[str, Any], Sequence[PointJob]]

_WARMED: dict[str, int] = {}
_LOCK = threading.RLock()  # re-entrant: a quantity evaluated while warming may ask for warmups()


def warm_samples(family: Family, quantity: Any, samples: Sequence[Sample]) -> list[Sample]:
    """``samples`` to warm ``family`` for ``quantity`` (as the caller gave it): with their jobs for a quantity of the
    family (by name, or one of its own), with none (build only) for a user's callable or Quantity."""
    own = isinstance(quantity, str) or any(quantity is q for q in family.quantities.values())
    return [(values, list(jobs) if own else []) for values, jobs in samples]


def warm_here(family: Family, quantity: Any, options: Options, samples: Sequence[Sample]) -> list[Any]:
    """Build each sample member and evaluate ``quantity`` (resolved) on it at its first job that succeeds (a sample
    without jobs is only built); the surfaces built.

    A member or value that fails is skipped (its task reports it); warnings are dropped.
    """
    surfaces = []
    with warnings.catch_warnings(), compiled_calls():  # compiled and saved: the workers load machine code
        warnings.simplefilter("ignore")
        for values, jobs in samples:
            try:
                member = family.build(values)
                surfaces.append(family.surface(member))
                h_max = family.h_max(member) if any(kind is not None for _, kind, _ in jobs) else None
            except Exception:
                continue  # the task builds it again and reports the error with its points
            for _, kind, x in jobs:
                try:
                    h = deformation(h_max, kind, x) if h_max is not None else None
                    value_at(family, quantity, member, h, options)
                    break
                except Exception:
                    continue
    return surfaces


def warm_in_worker(key: str, family: Family, quantity: Any, options: Options, samples: Sequence[Sample]) -> bool:
    """:func:`warm_here` once per process and ``key`` (a family and quantity: :func:`~.payload.payload_key`);
    whether it ran now."""
    with _LOCK:
        if key in _WARMED:
            return False
        warm_here(family, quantity, options, samples)
        _WARMED[key] = _WARMED.get(key, 0) + 1
        return True


def warmups() -> dict[str, int]:
    """key -> how many times this process warmed that family and quantity (1 once warmed; none before)."""
    with _LOCK:
        return dict(_WARMED)
