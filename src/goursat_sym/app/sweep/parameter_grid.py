"""The grid of a sweep: its names (the family's parameters and a deformation), the checked points in grid order.

Names are the family's :attr:`~goursat_sym.model.families.Family.parameter_names` and the
deformation, ``h`` or ``h_frac`` (h = h_frac * h_max of each member).  Each value is checked
by the family's :class:`~goursat_sym.model.families.Parameter` (the family's message, in a
:class:`~goursat_sym.errors.SweepError` naming where it was given); parameters left out take
the family's defaults (:func:`member_values`).

>>> from goursat_sym.model.families import Family, Parameter
>>> fam = Family("demo", (Parameter("a", lower=0.0), Parameter("b", default=2.0)))
>>> names, points = grid_points({"a": [1, 3], "h_frac": [0.5]}, fam)
>>> names, points[1]
(('a', 'h_frac'), {'a': 3.0, 'h_frac': 0.5})
>>> member_values(fam, points[1])
{'a': 3.0, 'b': 2.0}
"""

from __future__ import annotations

import difflib
import itertools
import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ...errors import GoursatError, SweepError
from ...model.families import Family

__all__ = ["DEFORMATION", "grid_names", "grid_points", "member_values", "check_parameter_names", "describe_point"]

#: The names of the deformation in a grid: h itself, or a fraction of the member's h_max.
DEFORMATION = ("h", "h_frac")


def grid_names(family: Family) -> tuple[str, ...]:
    """Every name a grid over ``family`` may use: its parameters, then ``h`` and ``h_frac``."""
    return family.parameter_names + DEFORMATION


def describe_point(point: Mapping[str, Any]) -> str:
    """``"a=1.0, h_frac=0.5"``: a point as it is named in messages."""
    return ", ".join(f"{k}={v!r}" for k, v in point.items())


def _deformation(name: str, x: Any, where: str) -> float:
    """``h`` (>= 0) or ``h_frac`` (in [0, 1]) as a float, or SweepError."""
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise SweepError(
            f"sweep {name}: expected a real number, got {x!r} ({type(x).__name__}){where}. Give {name} as a float."
        )
    x = float(x)
    if not math.isfinite(x):
        raise SweepError(f"sweep {name}: expected a finite number, got {x!r}{where}. Remove NaN and inf values.")
    if name == "h" and x < 0:
        raise SweepError(f"sweep h: expected h >= 0, got {x!r}{where}. The deformation is defined for 0 <= h <= h_max.")
    if name == "h_frac" and not 0 <= x <= 1:
        raise SweepError(
            f"sweep h_frac: expected 0 <= h_frac <= 1 (h = h_frac * h_max), got {x!r}{where}. "
            "Give fractions of h_max in [0, 1]."
        )
    return x


def normalised_value(family: Family, name: str, x: Any, where: str) -> float | str:
    """The value of ``name`` as the family normalises it (a float or a choice), or SweepError with its message."""
    if name in DEFORMATION:
        return _deformation(name, x, where)
    try:
        return family.parameter(name).check(x, where)
    except GoursatError as e:
        raise SweepError(f"sweep {e}", cause=f"{type(e).__name__}: {e}") from None


def check_parameter_names(names: Sequence[str], family: Family, needs_h: bool = True, quantity_label: str = "") -> None:
    """SweepError unless ``names`` are the family's or h / h_frac, include every parameter without a default,
    and (when ``needs_h``) one of h, h_frac."""
    known = grid_names(family)
    for n in names:
        if not isinstance(n, str) or n not in known:
            close = difflib.get_close_matches(str(n), known, n=1, cutoff=0.5)
            hint = f"Did you mean {close[0]!r}?" if close else f"Rename or remove {n!r}."
            expected = (
                f"names among the {family.name} family's parameters {family.parameter_names} and 'h' or 'h_frac'"
                if family.parameters
                else f"'h' or 'h_frac' (the {family.name} family has no parameters: a surface's are its params=)"
            )
            raise SweepError(f"sweep grid: expected {expected}, got an unknown parameter {n!r}. {hint}")
    required = [p.name for p in family.parameters if p.required]
    missing = [n for n in required if n not in names]
    if missing:
        raise SweepError(
            f"sweep grid: missing parameter {missing[0]!r} ({', '.join(required)} have no default in the "
            f"{family.name} family), got names {tuple(names)}. Add {missing[0]!r} to the grid."
        )
    if "h" in names and "h_frac" in names:
        raise SweepError("sweep grid: expected one of 'h' or 'h_frac', got both. Remove one of them.")
    if "h" not in names and "h_frac" not in names and needs_h:
        raise SweepError(
            f"sweep grid: missing parameter 'h' (or 'h_frac'), needed by quantity {quantity_label!r}. "
            "Add 'h' or 'h_frac' (h = h_frac * h_max) to the grid."
        )


def _product_points(
    grid: Mapping[str, Any], family: Family, needs_h: bool, quantity_label: str
) -> tuple[tuple[str, ...], list]:
    """A mapping name -> 1-D sequence: the cartesian product, the last name varying fastest."""
    if not grid:
        raise SweepError(
            f"sweep grid: expected at least one parameter, got an empty mapping. Give e.g. "
            f"{{{', '.join(repr(n) + ': [...]' for n in grid_names(family)[:2])}}} (names among "
            f"{grid_names(family)})."
        )
    names = tuple(grid)
    check_parameter_names(names, family, needs_h, quantity_label)
    axes = []
    for n, seq in grid.items():
        if isinstance(seq, str | bytes) or not isinstance(seq, Sequence | np.ndarray):
            raise SweepError(
                f"sweep grid {n!r}: expected a 1-D sequence of values, got {seq!r}. "
                f"Wrap it in a list: {n!r}: [{seq!r}]."
            )
        if np.ndim(seq) != 1 and not all(np.ndim(x) == 0 for x in seq):
            raise SweepError(
                f"sweep grid {n!r}: expected a 1-D sequence, got an array of shape {np.shape(seq)}. "
                "Flatten it, or give a list of rows."
            )
        if len(seq) == 0:
            raise SweepError(
                f"sweep grid {n!r}: expected at least one value, got an empty sequence "
                "(the grid would have no point). Give one value or more."
            )
        axes.append([normalised_value(family, n, x, f" in grid[{n!r}]") for x in seq])
    return names, [dict(zip(names, combo)) for combo in itertools.product(*axes)]


def _row_points(
    grid: Sequence[Any], family: Family, needs_h: bool, quantity_label: str
) -> tuple[tuple[str, ...], list]:
    """A list of dict rows, all with the names of row 0."""
    if len(grid) == 0:
        raise SweepError("sweep grid: expected at least one row, got an empty list. Give a list of dicts.")
    if not all(isinstance(r, Mapping) for r in grid):
        bad = next(r for r in grid if not isinstance(r, Mapping))
        raise SweepError(
            f"sweep grid: expected a list of dict rows, got a row {bad!r}. Give each row as a dict {{name: value}}."
        )
    names = tuple(grid[0])
    check_parameter_names(names, family, needs_h, quantity_label)
    points = []
    for i, row in enumerate(grid):
        if set(row) != set(names):
            extra = sorted(set(map(str, row)) - set(names))
            lack = sorted(set(names) - set(row))
            raise SweepError(
                f"sweep grid row {i}: expected the names of row 0 {names}, got "
                f"{'extra ' + repr(extra) if extra else ''}{' ' if extra and lack else ''}"
                f"{'missing ' + repr(lack) if lack else ''}. Give every row the same names."
            )
        points.append({n: normalised_value(family, n, row[n], f" in row {i}") for n in names})
    return names, points


def grid_points(
    grid: Any, family: Family, needs_h: bool = True, quantity_label: str = ""
) -> tuple[tuple[str, ...], list[dict]]:
    """(names, points): the grid's names and one normalised dict per point, in grid order.

    ``needs_h``: the quantity needs a deformation, so the grid must give ``h``
    or ``h_frac`` (``quantity_label`` names the quantity in that error).
    """
    if isinstance(grid, Mapping):
        return _product_points(grid, family, needs_h, quantity_label)
    if isinstance(grid, Sequence) and not isinstance(grid, str | bytes):
        return _row_points(grid, family, needs_h, quantity_label)
    raise SweepError(
        f"sweep grid: expected a mapping name -> sequence or a list of dict rows, got "
        f"{type(grid).__name__}. Give names among {grid_names(family)}, e.g. "
        f"{{{grid_names(family)[0]!r}: [...], 'h_frac': [0.5]}}."
    )


def member_values(family: Family, point: Mapping[str, Any], where: str = "") -> dict[str, float | str]:
    """Every parameter of the member at ``point`` (the family's defaults for those the grid leaves out)."""
    given = {k: v for k, v in point.items() if k not in DEFORMATION}
    try:
        return family.values(given, where)
    except GoursatError as e:
        raise SweepError(f"sweep {e}", point=dict(point), cause=f"{type(e).__name__}: {e}") from None
