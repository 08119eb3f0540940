"""The ``[design]`` table of a scene -> a :class:`~goursat_sym.app.design.DesignProblem`.

::

    [design]
    variables = ["R1", "alpha1", "alpha2", "b", "d"]     # among the family's parameters and h
    h = "0.5*h_max"           # the fixed deformation (h_max of the start), or h's start if "h" is a variable
    maximize = "opening_normalised / energy"               # or minimize = ...; a quantity or a ratio of two
    constraints = [{quantity = "volume", equals = "start"}]  # equals, or min and/or max: a number or "start"
    method = "SLSQP"          # or "trust-constr"; also rtol, tol, maxiter, margin, constraint_tol,
                              # gradient_tol, and the energy's nu, sigma, B, model
    [design.bounds]           # one [lower, upper] per variable (h: numbers or "<fraction>*h_max")
    R1 = [0.7, 1.5]

The family and the start point are the scene's: a registered family's table (that family, its
values), or a ``[surface]`` (the family of its ``params``, their values the start; a surface
without params has h alone to vary).  The quantities are the family's that have exact gradients
(the energies ``energy``/``total``, ``bending``, ``fold``, ``h_max``, and the family's own, such
as a seedpod's ``opening`` or ``volume``).  The parser checks the TOML types here
and lets the dataclasses check the values; a :class:`~goursat_sym.errors.DesignError` becomes a
:class:`~goursat_sym.errors.SceneError` keyed ``design.<its key>`` (a start value: the scene's own key).
"""

from __future__ import annotations

import difflib
from typing import Any, Protocol

from ...constants import POISSON, SIGMA
from ...errors import DesignError, GoursatError, SceneError
from ...model.families import Family, family_of
from ..design.problem import METHODS, Constraint, DesignProblem, Expr, Objective, Variable, start_h_max
from .spec import HValue, MemberSpec

__all__ = ["DESIGN_KEYS", "parse_design"]

DESIGN_KEYS: tuple[str, ...] = (
    "variables",
    "h",
    "minimize",
    "maximize",
    "constraints",
    "bounds",
    "method",
    "rtol",
    "tol",
    "maxiter",
    "margin",
    "constraint_tol",
    "gradient_tol",
    "nu",
    "sigma",
    "B",
    "model",
)
_NONE = "nothing (the key is missing)"


class ParserLike(Protocol):
    """What :func:`parse_design` uses of the scene parser (:class:`goursat_sym.app.scene.reader._Parser`)."""

    def error(self, key: str, expected: str, got: Any, fix: str, raw: bool = False) -> SceneError: ...
    def keys(self, table: dict, prefix: str, allowed: tuple[str, ...]) -> None: ...
    def number(
        self,
        table: dict,
        prefix: str,
        key: str,
        default: Any = ...,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        fix: str = "",
    ) -> float: ...
    def as_number(
        self,
        value: Any,
        key: str,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        fix: str = "",
    ) -> float: ...
    def integer(self, table: dict, prefix: str, key: str, default: int, lo: int = 2, hi: int = ...) -> int: ...
    def choice(self, table: dict, prefix: str, key: str, choices: tuple[str, ...], default: str) -> str: ...
    def h_values(self, table: dict, prefix: str) -> tuple[HValue, ...]: ...


def _h(p: ParserLike, t: dict, h_max: float) -> float:
    """``design.h``: a number or ``"<fraction>*h_max"`` (of the start's h_max)."""
    if isinstance(t["h"], list):
        raise p.error("design.h", 'one value (a number or "<fraction>*h_max")', t["h"], 'write h = "0.5*h_max".')
    return p.h_values(t, "design")[0].resolve(h_max)


def _quantities(fam: Family) -> list[str]:
    return fam.quantity_names(gradient=True)


def _objective(p: ParserLike, t: dict, fam: Family) -> Objective:
    given = [k for k in ("minimize", "maximize") if k in t]
    if len(given) != 1:
        got = "both" if given else _NONE
        raise p.error(
            "design.minimize",
            'exactly one of minimize = "..." or maximize = "..."',
            got,
            'write e.g. maximize = "opening_normalised / energy".',
            raw=True,
        )
    text = t[given[0]]
    if not isinstance(text, str):
        raise p.error(
            f"design.{given[0]}",
            f'a quantity among {_quantities(fam)} or a ratio "a / b" (a string)',
            text,
            'quote it: maximize = "opening_normalised / energy".',
        )
    return Objective(_expr(p, text, f"design.{given[0]}", fam), given[0])


def _expr(p: ParserLike, text: str, key: str, fam: Family) -> Expr:
    names = _quantities(fam)
    try:
        e = Expr.parse(text)
    except DesignError as exc:
        raise p.error(
            key, f'a quantity among {names} or a ratio "a / b"', text, str(exc).split("Fix: ", 1)[-1]
        ) from None
    for q in e.quantities:
        if q not in names:
            close = difflib.get_close_matches(q, names, n=1)
            raise p.error(
                key,
                f'a quantity among {names} (the {fam.name} family\'s, with exact gradients) or a ratio "a / b"',
                text,
                f"did you mean {close[0]!r}?" if close else "use one of those.",
            )
    return e


def _constraints(p: ParserLike, raw: Any, fam: Family) -> tuple[Constraint, ...]:
    if not isinstance(raw, list) or not all(isinstance(c, dict) for c in raw):
        raise p.error(
            "design.constraints",
            "an array of tables {quantity = ..., equals | min | max = ...}",
            raw,
            'write constraints = [{quantity = "volume", equals = "start"}].',
        )
    out: list[Constraint] = []
    for i, c in enumerate(raw):
        pre = f"design.constraints[{i}]"
        p.keys(c, pre, ("quantity", "equals", "min", "max"))
        q = c.get("quantity")
        if not isinstance(q, str):
            raise p.error(
                f"{pre}.quantity",
                f"a quantity among {_quantities(fam)} or a ratio (a string)",
                q if "quantity" in c else _NONE,
                'write quantity = "volume".',
                raw="quantity" not in c,
            )
        e = _expr(p, q, f"{pre}.quantity", fam)
        kinds = [(k, kind) for k, kind in (("equals", "eq"), ("min", "ge"), ("max", "le")) if k in c]
        if not kinds or ("equals" in c and len(kinds) > 1):
            raise p.error(
                pre,
                "equals = <target>, or min and/or max",
                ", ".join(k for k, _ in kinds) or _NONE,
                'write equals = "start" (the start\'s value) or min = <number>.',
                raw=True,
            )
        for k, kind in kinds:
            v = c[k]
            if v == "start":
                out.append(Constraint(e, kind, None))
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                out.append(Constraint(e, kind, p.number(c, pre, k)))
            else:
                raise p.error(
                    f"{pre}.{k}",
                    'a number or "start" (the value at the start point)',
                    v,
                    f'write {k} = "start" or a number.',
                )
    return tuple(out)


def _variables(p: ParserLike, t: dict, h_max: float, fam: Family) -> tuple[Variable, ...]:
    coordinates = (*fam.differentiable, "h")
    names = t.get("variables")
    if not (isinstance(names, list) and names and all(isinstance(n, str) for n in names)):
        raise p.error(
            "design.variables",
            f"a non-empty array of names among {list(coordinates)}",
            names if "variables" in t else _NONE,
            f"write variables = {list(coordinates[:2])!r}.".replace("'", '"'),
            raw="variables" not in t,
        )
    bounds = t.get("bounds", {})
    if not isinstance(bounds, dict):
        raise p.error("design.bounds", "a table name = [lower, upper]", bounds, "write [design.bounds] R1 = [0.5, 2].")
    p.keys(bounds, "design.bounds", tuple(names))
    out = []
    for i, n in enumerate(names):
        if n not in coordinates:
            close = difflib.get_close_matches(n, coordinates, n=1)
            raise p.error(
                f"design.variables[{i}]",
                f"one of {list(coordinates)}",
                n,
                f"did you mean {close[0]!r}?" if close else "use one of those.",
            )
        b = bounds.get(n)
        key = f"design.bounds.{n}"
        if not (isinstance(b, list) and len(b) == 2):
            raise p.error(
                key,
                "[lower, upper] (two numbers)",
                b if n in bounds else _NONE,
                f"write {n} = [lower, upper] under [design.bounds] (every variable needs bounds).",
                raw=n not in bounds,
            )
        if n == "h":  # numbers >= 0 or fractions of the start's h_max, keyed design.bounds.h[j]
            lo, hi = (v.resolve(h_max) for v in p.h_values({"h": b}, "design.bounds"))
        else:
            lo, hi = (p.as_number(x, f"{key}[{j}]") for j, x in enumerate(b))
        out.append(Variable(n, lo, hi))
    return tuple(out)


def parse_design(
    p: ParserLike, t: Any, spec: object, where: str, source: str | None, surface: Any = None
) -> DesignProblem:
    """The design problem of the ``[design]`` table ``t`` of a scene whose model is ``spec``: a registered family's
    table, or a ``[surface]`` (``surface``: the scene's GoursatSurface)."""
    if isinstance(spec, MemberSpec):
        family: Any = spec.table
        start: dict[str, Any] = spec.values
        start_key = spec.table
    else:
        family, start, start_key = surface, dict(getattr(spec, "params", ())), "surface.params"
    if not isinstance(t, dict):
        raise p.error("design", "a table", t, "write [design] with keys below it.")
    p.keys(t, "design", DESIGN_KEYS)

    def refused(exc: DesignError) -> SceneError:
        key = "design" + (f".{exc.key}" if exc.key else "")
        if exc.key and exc.key.startswith("start."):
            key = f"{start_key}.{exc.key.split('.', 1)[1]}"
        return SceneError(f"scene {where}: {key}: {exc}", key=key, path=source)

    try:
        fam = family_of(family)
        h_max = start_h_max(fam, start)
    except DesignError as exc:
        raise refused(exc) from None
    except GoursatError as exc:
        raise SceneError(f"scene {where}: design: {exc}", key="design", path=source) from None
    if "h" not in t:
        raise p.error(
            "design.h", 'the deformation h (a number or "<fraction>*h_max")', _NONE, 'write h = "0.5*h_max".', raw=True
        )
    h = _h(p, t, h_max)
    opts: dict[str, Any] = {
        k: p.number(t, "design", k)
        for k in ("rtol", "tol", "margin", "constraint_tol", "gradient_tol", "sigma", "B")
        if k in t
    }
    if "nu" in t:
        opts["nu"] = p.number(
            t,
            "design",
            "nu",
            POISSON,
            lo=-1.0,
            hi=0.5,
            lo_open=True,
            fix=f"nu is Poisson's ratio, in (-1, 0.5]: write nu = {POISSON}.",
        )
    if "maxiter" in t:
        opts["maxiter"] = p.integer(t, "design", "maxiter", 200, lo=1, hi=100_000)
    opts["method"] = p.choice(t, "design", "method", METHODS, "SLSQP")
    opts["model"] = p.choice(t, "design", "model", ("paper", "koiter"), "paper")
    opts.setdefault("sigma", SIGMA)
    try:  # the dataclasses check the values
        return DesignProblem(
            family=family,
            start=start,
            h=h,
            variables=_variables(p, t, h_max, fam),
            objective=_objective(p, t, fam),
            constraints=_constraints(p, t.get("constraints", []), fam),
            **opts,
        )
    except DesignError as exc:
        raise refused(exc) from None
