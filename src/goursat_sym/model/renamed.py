"""Arguments that were renamed: a clear error naming the new spelling instead of a bare TypeError.

>>> check_renamed("mesh", {"nu": 32})
Traceback (most recent call last):
...
goursat_sym.errors.RenamedArgumentError: mesh: expected n_u=..., got nu=32 (renamed in 0.2: nu is Poisson's ratio everywhere, n_u and n_v count grid points). Write n_u=32.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..errors import RenamedArgumentError

__all__ = ["RENAMED", "RENAMED_WITH_POISSON", "check_renamed"]

#: Old spelling -> new spelling of grid-count arguments.
RENAMED: dict[str, str] = {"nu": "n_u", "nv": "n_v"}

#: Where ``nu`` is already Poisson's ratio (export, plots): the old names of grid counts and Poisson's ratio.
RENAMED_WITH_POISSON: dict[str, str] = {"nv": "n_v", "poisson": "nu"}


def check_renamed(where: str, kwargs: Mapping[str, Any], renamed: Mapping[str, str] = RENAMED) -> None:
    """Raise for any keyword in ``kwargs``: a renamed one names its new spelling, others are unknown."""
    for key, value in kwargs.items():
        if key in renamed:
            raise RenamedArgumentError(
                f"{where}: expected {renamed[key]}=..., got {key}={value!r} (renamed in 0.2: nu is Poisson's "
                f"ratio everywhere, n_u and n_v count grid points). Write {renamed[key]}={value!r}."
            )
        raise RenamedArgumentError(f"{where}: expected no argument {key!r}, got {key}={value!r}. Remove it.")
