"""The grid of a sweep: its parameter names, their defaults, and the checked points in grid order.

>>> names, points = grid_points({"R1": [1.0], "b": [0.5], "d": [10, 20], "h_frac": [0.5]})
>>> names
('R1', 'b', 'd', 'h_frac')
>>> points[1]
{'R1': 1.0, 'b': 0.5, 'd': 20.0, 'h_frac': 0.5}
>>> shell_parameters(points[1])
(1.0, 0.54, 0.37, 0.5, 10.0, 20.0, 0.94, 'tangent')
"""

from __future__ import annotations

import difflib
import itertools
import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ...constants import FIG4_DEFAULTS, FOLD_KINDS
from ...errors import SweepError

__all__ = ["PARAMETERS", "DEFAULTS", "SHELL_PARAMETERS", "REQUIRED", "grid_points", "normalised_value",
           "check_parameter_names", "shell_parameters", "describe_point"]

#: Banana parameters that may be left out of a grid (the Fig. 4 family, :data:`goursat_sym.constants.FIG4_DEFAULTS`).
DEFAULTS: dict[str, Any] = FIG4_DEFAULTS
#: The arguments of :class:`~goursat_sym.model.families.banana.Banana`, in its order.
SHELL_PARAMETERS = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0", "fold")
#: Shell parameters without a default.
REQUIRED = ("R1", "b", "d")
#: Every name a grid may use.
PARAMETERS = SHELL_PARAMETERS + ("h", "h_frac")


def describe_point(point: Mapping[str, Any]) -> str:
    """``"R1=1.0, b=0.5, ..."``: a point as it is named in messages."""
    return ", ".join(f"{k}={v!r}" for k, v in point.items())


def shell_parameters(point: Mapping[str, Any]) -> tuple:
    """The Banana arguments of a point (defaults filled in): the points of one shell share it."""
    return tuple(point.get(n, DEFAULTS.get(n)) for n in SHELL_PARAMETERS)


def _finite_real(name: str, x: Any, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise SweepError(f"sweep {name}: expected a real number, got {x!r} ({type(x).__name__}){where}. "
                         f"Give {name} as a float.")
    x = float(x)
    if not math.isfinite(x):
        raise SweepError(f"sweep {name}: expected a finite number, got {x!r}{where}. Remove NaN and inf values.")
    return x


def normalised_value(name: str, x: Any, where: str) -> float | str:
    """The normalised value of parameter ``name`` (floats, or a fold name), or SweepError naming it."""
    if name == "fold":
        if isinstance(x, str):
            if x not in FOLD_KINDS:
                raise SweepError(f"sweep fold: expected one of {FOLD_KINDS} or a number, got {x!r}{where}. "
                                 "Pick one of those.")
            return x
        return _finite_real("fold", x, where)
    x = _finite_real(name, x, where)
    if name in ("R1", "b", "c", "d") and not x > 0:
        raise SweepError(f"sweep {name}: expected a number > 0, got {x!r}{where}. Give {name} > 0.")
    if name in ("alpha1", "alpha2") and not 0 < x < math.pi / 2:
        raise SweepError(f"sweep {name}: expected 0 < {name} < pi/2, got {x!r}{where}. Choose the angle in that range.")
    if name == "v0" and not 0 < x < math.pi / 2:
        raise SweepError(f"sweep v0: expected 0 < v0 < pi/2, got {x!r}{where}. Give v0 in (0, pi/2).")
    if name == "h" and x < 0:
        raise SweepError(f"sweep h: expected h >= 0, got {x!r}{where}. The deformation is defined for 0 <= h <= h_max.")
    if name == "h_frac" and not 0 <= x <= 1:
        raise SweepError(f"sweep h_frac: expected 0 <= h_frac <= 1 (h = h_frac * h_max), got {x!r}{where}. "
                         "Give fractions of h_max in [0, 1].")
    return x


def check_parameter_names(names: Sequence[str], needs_h: bool = True, quantity_label: str = "") -> None:
    """SweepError unless ``names`` are known, include R1, b, d, and (when ``needs_h``) one of h, h_frac."""
    for n in names:
        if not isinstance(n, str) or n not in PARAMETERS:
            close = difflib.get_close_matches(str(n), PARAMETERS, n=1, cutoff=0.5)
            hint = f"Did you mean {close[0]!r}?" if close else f"Rename or remove {n!r}."
            raise SweepError(f"sweep grid: unknown parameter {n!r}, expected names among {PARAMETERS}. {hint}")
    missing = [n for n in REQUIRED if n not in names]
    if missing:
        raise SweepError(f"sweep grid: missing parameter {missing[0]!r} (R1, b and d have no default), got names "
                         f"{tuple(names)}. Add {missing[0]!r} to the grid.")
    if "h" in names and "h_frac" in names:
        raise SweepError("sweep grid: expected one of 'h' or 'h_frac', got both. Remove one of them.")
    if "h" not in names and "h_frac" not in names and needs_h:
        raise SweepError(f"sweep grid: missing parameter 'h' (or 'h_frac'), needed by quantity {quantity_label!r}. "
                         "Add 'h' or 'h_frac' (h = h_frac * h_max) to the grid.")


def _product_points(grid: Mapping[str, Any], needs_h: bool, quantity_label: str) -> tuple[tuple[str, ...], list]:
    """A mapping name -> 1-D sequence: the cartesian product, the last name varying fastest."""
    if not grid:
        raise SweepError("sweep grid: expected at least one parameter, got an empty mapping. "
                         "Give e.g. {'R1': [...], 'b': [...], 'd': [...], 'h_frac': [...]}.")
    names = tuple(grid)
    check_parameter_names(names, needs_h, quantity_label)
    axes = []
    for n, seq in grid.items():
        if isinstance(seq, str | bytes) or not isinstance(seq, Sequence | np.ndarray):
            raise SweepError(f"sweep grid {n!r}: expected a 1-D sequence of values, got {seq!r}. "
                             f"Wrap it in a list: {n!r}: [{seq!r}].")
        if np.ndim(seq) != 1 and not all(np.ndim(x) == 0 for x in seq):
            raise SweepError(f"sweep grid {n!r}: expected a 1-D sequence, got an array of shape {np.shape(seq)}. "
                             "Flatten it, or give a list of rows.")
        if len(seq) == 0:
            raise SweepError(f"sweep grid {n!r}: expected at least one value, got an empty sequence "
                             "(the grid would have no point). Give one value or more.")
        axes.append([normalised_value(n, x, f" in grid[{n!r}]") for x in seq])
    return names, [dict(zip(names, combo)) for combo in itertools.product(*axes)]


def _row_points(grid: Sequence[Any], needs_h: bool, quantity_label: str) -> tuple[tuple[str, ...], list]:
    """A list of dict rows, all with the names of row 0."""
    if len(grid) == 0:
        raise SweepError("sweep grid: expected at least one row, got an empty list. Give a list of dicts.")
    if not all(isinstance(r, Mapping) for r in grid):
        bad = next(r for r in grid if not isinstance(r, Mapping))
        raise SweepError(f"sweep grid: expected a list of dict rows, got a row {bad!r}. "
                         "Give each row as a dict {name: value}.")
    names = tuple(grid[0])
    check_parameter_names(names, needs_h, quantity_label)
    points = []
    for i, row in enumerate(grid):
        if set(row) != set(names):
            extra = sorted(set(map(str, row)) - set(names))
            lack = sorted(set(names) - set(row))
            raise SweepError(f"sweep grid row {i}: expected the names of row 0 {names}, got "
                             f"{'extra ' + repr(extra) if extra else ''}{' ' if extra and lack else ''}"
                             f"{'missing ' + repr(lack) if lack else ''}. Give every row the same names.")
        points.append({n: normalised_value(n, row[n], f" in row {i}") for n in names})
    return names, points


def grid_points(grid: Any, needs_h: bool = True, quantity_label: str = "") -> tuple[tuple[str, ...], list[dict]]:
    """(names, points): the grid's parameter names and one normalised dict per point, in grid order.

    ``needs_h``: the quantity needs a deformation, so the grid must give ``h``
    or ``h_frac`` (``quantity_label`` names the quantity in that error).
    """
    if isinstance(grid, Mapping):
        names, points = _product_points(grid, needs_h, quantity_label)
    elif isinstance(grid, Sequence) and not isinstance(grid, str | bytes):
        names, points = _row_points(grid, needs_h, quantity_label)
    else:
        raise SweepError(f"sweep grid: expected a mapping name -> sequence or a list of dict rows, got "
                         f"{type(grid).__name__}. Give e.g. {{'R1': [1.0], 'b': [0.5], 'd': [10.0], 'h_frac': [0.5]}}.")
    for i, p in enumerate(points):
        a1 = p.get("alpha1", DEFAULTS["alpha1"])
        a2 = p.get("alpha2", DEFAULTS["alpha2"])
        if not a2 <= a1:
            raise SweepError(f"sweep alpha1, alpha2: expected alpha2 <= alpha1, got alpha1={a1!r}, alpha2={a2!r} "
                             f"at point {i} ({describe_point(p)}). Choose alpha2 <= alpha1.")
    return names, points
