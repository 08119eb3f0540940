"""A scene's family: the parameters a scene may be given (``--set``), and the tables that work on its family.

A ``[surface]`` scene's family is that of its surface (its ``params``,
:func:`goursat_sym.model.families.family_of`); a scene with the table of a registered family
that family, with the scenes' defaults for it.  Before the member is built, :func:`with_values` gives some
parameters new values (the command line's ``--set name=value``), so the scene builds its
member once, with them.  ``[sweep]`` and ``[fit]`` tables are held as :class:`FamilyTable`
(the TOML table with the scene's family and parameter values), for the command that reads
them; :meth:`FamilyTable.parameter` checks a name the table gives against the family.

>>> parse_assignments(["a=2.5", "fold=jun1"])
{'a': 2.5, 'fold': 'jun1'}
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from ...errors import SceneError
from ...model.families.family import Family, Parameter
from .build import scene_error, table_family

if TYPE_CHECKING:
    from .spec import MemberSpec, SurfaceSpec

__all__ = ["FAMILY_TABLES", "FamilyTable", "parameter_names", "with_values", "parse_assignments"]

#: Tables of a scene that work on the scene's family, whichever it is (read by their commands).
FAMILY_TABLES: tuple[str, ...] = ("sweep", "fit")


def parameter_names(spec: SurfaceSpec | MemberSpec) -> tuple[str, ...]:
    """The names of the parameters of a scene's family, before its member is built.

    A ``[surface]``'s are its ``params``; a family member's those of the family its table names.
    """
    if spec.table == "surface":
        return tuple(spec.values)
    return table_family(spec.table).parameter_names


def _where_set(spec: SurfaceSpec | MemberSpec) -> str:
    return "surface.params" if spec.table == "surface" else spec.table


def with_values(spec: SurfaceSpec | MemberSpec, values: Mapping[str, Any], where: str, source: str | None) -> Any:
    """``spec`` with the parameters in ``values`` set (values are checked when the member is built).

    An unknown name raises :class:`~goursat_sym.errors.SceneError` (key ``surface.params``, or the
    family's table) naming the family's parameters, with the closest one.
    """
    names = parameter_names(spec)
    for name in values:
        if name in names:
            continue
        key = _where_set(spec)
        if not names:
            raise scene_error(
                where,
                source,
                key,
                f"expected a parameter of the scene's family to set, got {name!r}, "
                "but [surface] has no params. Fix: add params = {" + f"{name} = <value>" + "} to "
                f"[surface] and use {name} in an expression.",
            )
        close = difflib.get_close_matches(str(name), names, n=1)
        raise scene_error(
            where,
            source,
            key,
            f"expected a parameter of the scene's family among {list(names)} to set, "
            f"got {name!r}. Fix: " + (f"did you mean {close[0]!r}?" if close else "set one of those."),
        )
    return spec.with_values(values) if values else spec


def _value(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text.strip()  # a named value (fold = "jun1"), or a mistake the family refuses


def parse_assignments(items: Sequence[str]) -> dict[str, float | str]:
    """``["name=value", ...]`` (the command line's ``--set``) as a dict; numbers become floats.

    A malformed item raises :class:`~goursat_sym.errors.SceneError`.
    """
    out: dict[str, float | str] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name.strip() or not text.strip():
            raise SceneError(
                f"--set: expected NAME=VALUE (a parameter of the scene and its value), got {item!r}. "
                "Fix: write e.g. --set a=2.5.",
                key=None,
            )
        out[name.strip()] = _value(text)
    return out


@dataclass(frozen=True)
class FamilyTable:
    """A ``[sweep]`` or ``[fit]`` table of a scene, held with the scene's family (read by its command).

    ``table`` is the TOML table (read-only), ``family`` the scene's family and ``values`` its member's
    parameter values (the start of a fit, the fixed values of a sweep).
    """

    kind: str
    table: Mapping[str, Any]
    family: Family
    values: Mapping[str, Any]
    where: str = "<scene>"
    source: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "table", MappingProxyType(dict(self.table)))
        object.__setattr__(self, "values", MappingProxyType(dict(self.values)))

    @property
    def parameters(self) -> tuple[str, ...]:
        """The family's parameter names."""
        return self.family.parameter_names

    def error(self, key: str, text: str) -> SceneError:
        """A SceneError naming ``<kind>.<key>`` of this table."""
        return scene_error(self.where, self.source, f"{self.kind}.{key}" if key else self.kind, text)

    def parameter(self, name: Any, key: str) -> Parameter:
        """The family's parameter ``name`` given at ``<kind>.<key>``, or a SceneError naming the closest one."""
        if isinstance(name, str) and name in self.parameters:
            return self.family.parameter(name)
        close = difflib.get_close_matches(str(name), self.parameters, n=1)
        raise self.error(
            key,
            f"expected a parameter of the scene's family among {list(self.parameters)}, got "
            f"{name!r}. Fix: " + (f"did you mean {close[0]!r}?" if close else "use one of those."),
        )

    def _keys(self, allowed: Sequence[str]) -> None:
        bad = sorted(set(self.table) - set(allowed))
        if bad:
            close = difflib.get_close_matches(bad[0], allowed, n=1)
            raise self.error(
                bad[0],
                f"expected keys among {list(allowed)}, got {bad}. Fix: "
                + (f"did you mean {close[0]!r}?" if close else "remove them."),
            )

    def sweep_arguments(self) -> tuple[str | None, dict[str, list[Any]]]:
        """(quantity, grid) of a ``[sweep]`` table: ``quantity = "total"``, ``grid = {c = [0.3, 0.5], h_frac = [0.5]}``.

        Grid names are the family's parameters, ``h`` and ``h_frac``; each value a list (or one value).  The
        sweep checks the values; this checks the shape of the table and the names.
        """
        self._keys(("quantity", "grid"))
        quantity = self.table.get("quantity")
        if quantity is not None and not isinstance(quantity, str):
            raise self.error(
                "quantity",
                f'expected the name of a quantity of the family, got {quantity!r}. Fix: write e.g. quantity = "total".',
            )
        grid = self.table.get("grid", {})
        if not isinstance(grid, Mapping):
            raise self.error(
                "grid",
                f"expected a table of NAME = [values], got {type(grid).__name__}. Fix: write "
                "e.g. grid = {h_frac = [0.2, 0.5]}.",
            )
        for name in grid:
            if name not in ("h", "h_frac"):
                self.parameter(name, f"grid.{name}")
        return quantity, {k: list(v) if isinstance(v, (list, tuple)) else [v] for k, v in grid.items()}

    def fit_arguments(self) -> dict[str, Any]:
        """The keyword arguments of a ``[fit]`` table: ``points`` (a scan file), ``wrt`` (names), ``rigid``, ``h``."""
        self._keys(("points", "wrt", "rigid", "h"))
        out: dict[str, Any] = {}
        t = self.table
        if "points" in t:
            if not isinstance(t["points"], str):
                raise self.error("points", f'expected a file name, got {t["points"]!r}. Fix: points = "scan.ply".')
            out["points"] = t["points"]
        if "wrt" in t:
            wrt = t["wrt"]
            if not isinstance(wrt, list) or not all(isinstance(x, str) for x in wrt):
                raise self.error("wrt", f'expected a list of names, got {wrt!r}. Fix: wrt = ["c", "h"].')
            for i, name in enumerate(wrt):
                if name != "h":
                    self.parameter(name, f"wrt[{i}]")
            out["wrt"] = tuple(wrt)
        if "rigid" in t:
            if not isinstance(t["rigid"], bool):
                raise self.error("rigid", f"expected true or false, got {t['rigid']!r}. Fix: rigid = true.")
            out["rigid"] = t["rigid"]
        if "h" in t:
            h = t["h"]
            if isinstance(h, bool) or not isinstance(h, (int, float, str)):
                raise self.error("h", f'expected a number or "<fraction>*h_max", got {h!r}. Fix: h = 0.3.')
            out["h"] = h
        return out
