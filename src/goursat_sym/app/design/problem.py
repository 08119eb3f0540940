"""A design problem of any family of shells, as frozen dataclasses checked when built.

The family is a registered name (``DEFAULT_FAMILY`` by default), a ``GoursatSurface`` (its ``params``)
or a :class:`~goursat_sym.model.families.Family` (:func:`~goursat_sym.model.families.family_of`).
The coordinates of a design are the family's differentiable parameters and the deformation h;
the :class:`Variable` entries free some of them within bounds, the start point fixes the others
(``start`` gives values over the family's defaults; a parameter without a derivative, such as the
named choice, keeps its value).  h is fixed (``h=0.3``) or free (``h=Variable("h", lo, hi)``, or a
number that is its start with ``Variable("h", ...)`` among the variables).  Objective and
constraints are :class:`Expr` over the family's quantities that have exact gradients (one quantity,
or a ratio of two).  Every mistake raises :class:`~goursat_sym.errors.DesignError` with the ``key``
of the entry.

>>> import goursat_sym as gs
>>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", U3="0.3*u", V1="cos(v)", V2="2*sin(v)",
...                       u_range=(0, 2), v_range=(-1, 1), folds=(1.0,))     # no params: h alone may vary
>>> p = DesignProblem(family=s, h=Variable("h", 1.0, 1.5), objective=Objective(Expr.parse("energy")))
>>> p.coordinates, p.h, str(p.objective)
(('h',), 1.25, 'minimize energy')
>>> Expr.parse("bending / total").quantities
('bending', 'total')
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from ...constants import POISSON, SIGMA
from ...errors import DesignError, GoursatError
from ...model.families import DEFAULT_FAMILY, Family, Options, Parameter, family_of

__all__ = ["METHODS", "Expr", "Objective", "Constraint", "Variable", "DesignProblem", "h_max_value", "start_h_max"]

METHODS: tuple[str, ...] = ("SLSQP", "trust-constr")


def _suggest(name: str, names: tuple[str, ...] | list[str]) -> str:
    close = difflib.get_close_matches(str(name), list(names), n=1)
    return f"did you mean {close[0]!r}?" if close else f"use one of {list(names)}."


def h_max_value(family: Family, member: Any) -> float:
    """h_max of a member: the family's ``h_max`` quantity where it has one (a closed form), else
    :meth:`~goursat_sym.model.families.Family.h_max`."""
    if "h_max" in family.quantities:
        return float(family.evaluate(member, "h_max", None)[0])
    return float(family.h_max(member))


def _family(family: Any) -> Family:
    try:
        return family_of(family)
    except GoursatError as exc:
        raise DesignError(f"design family: {exc}", key="family") from None


def _refused(where: str, exc: GoursatError) -> DesignError:
    return DesignError(
        f"design start: expected a member the model accepts, got {exc.__class__.__name__}: {exc}", key=where
    )


def start_h_max(family: Any, start: Mapping[str, Any]) -> float:
    """h_max of the family's member at ``start`` (over its defaults): what ``"0.5*h_max"`` of a scene or study means."""
    fam = _family(family)
    try:
        return h_max_value(fam, fam.build(dict(start)))
    except DesignError:
        raise
    except GoursatError as exc:
        raise _refused("start", exc) from None


@dataclass(frozen=True)
class Expr:
    """A quantity (``numerator``), or the ratio ``numerator / denominator`` of two (names of the family's quantities,
    checked by :class:`DesignProblem` against its family)."""

    numerator: str
    denominator: str | None = None

    def __post_init__(self) -> None:
        for q in self.quantities:
            if not isinstance(q, str) or not q.isidentifier():
                raise DesignError(
                    f'design quantity: expected a name such as "energy", got {q!r}. Fix: write the '
                    "name of one of the family's quantities.",
                    key="quantity",
                )

    @classmethod
    def parse(cls, text: str) -> Expr:
        """``"energy"`` or ``"opening_normalised / energy"``."""
        if not isinstance(text, str) or not text.strip():
            raise DesignError(
                f'design quantity: expected a name such as "energy" or a ratio "a / b", got {text!r}. '
                'Fix: write e.g. "opening_normalised / energy".',
                key="quantity",
            )
        parts = [p.strip() for p in text.split("/")]
        if len(parts) > 2 or not all(parts):
            raise DesignError(
                f'design quantity: expected one quantity or a ratio of two, got {text!r}. Fix: write "a" or "a / b".',
                key="quantity",
            )
        return cls(parts[0], parts[1] if len(parts) == 2 else None)

    @property
    def quantities(self) -> tuple[str, ...]:
        return (self.numerator,) if self.denominator is None else (self.numerator, self.denominator)

    def __str__(self) -> str:
        return self.numerator if self.denominator is None else f"{self.numerator} / {self.denominator}"


@dataclass(frozen=True)
class Objective:
    """What to optimise: ``sense`` is ``"minimize"`` or ``"maximize"``."""

    expr: Expr
    sense: str = "minimize"

    def __post_init__(self) -> None:
        if self.sense not in ("minimize", "maximize"):
            raise DesignError(
                f'design objective: expected sense "minimize" or "maximize", got {self.sense!r}. '
                "Fix: " + _suggest(self.sense, ["minimize", "maximize"]),
                key="objective",
            )

    @property
    def sign(self) -> float:
        """+1 to minimise, -1 to maximise (the solver minimises ``sign * value``)."""
        return 1.0 if self.sense == "minimize" else -1.0

    def __str__(self) -> str:
        return f"{self.sense} {self.expr}"


@dataclass(frozen=True)
class Constraint:
    """``expr == target`` (``kind="eq"``), ``>= target`` (``"ge"``) or ``<= target`` (``"le"``).

    ``target`` None: the value at the start point (e.g. "keep the volume").  The residual is
    measured relative to the target, ``(value - target) / |target|`` (absolute if the target is 0).
    """

    expr: Expr
    kind: str = "eq"
    target: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("eq", "ge", "le"):
            raise DesignError(
                f'design constraint: expected kind "eq", "ge" or "le", got {self.kind!r}. '
                "Fix: " + _suggest(self.kind, ["eq", "ge", "le"]),
                key="constraints",
            )
        if self.target is not None and not (isinstance(self.target, (int, float)) and math.isfinite(self.target)):
            raise DesignError(
                f"design constraint {self.expr}: expected a finite target, got {self.target!r}. "
                "Fix: give a number, or leave the target out for the start's value.",
                key="constraints",
            )

    def __str__(self) -> str:
        op = {"eq": "==", "ge": ">=", "le": "<="}[self.kind]
        return f"{self.expr} {op} {'start' if self.target is None else repr(self.target)}"


@dataclass(frozen=True)
class Variable:
    """A free coordinate (a differentiable parameter of the family, or ``"h"``) and its bounds ``lower < upper``."""

    name: str
    lower: float
    upper: float

    def __post_init__(self) -> None:
        key = f"bounds.{self.name}"
        if not isinstance(self.name, str) or not self.name:
            raise DesignError(
                f'design variable: expected a name (a parameter of the family, or "h"), got '
                f'{self.name!r}. Fix: write e.g. Variable("h", 0.1, 0.5).',
                key="variables",
            )
        lo, hi = self.lower, self.upper
        if (
            not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in (lo, hi))
            or not lo < hi
        ):
            raise DesignError(
                f"design bounds of {self.name}: expected finite numbers lower < upper, got "
                f"[{lo!r}, {hi!r}]. Fix: give [lower, upper] with lower < upper.",
                key=key,
            )
        if self.name == "h" and not lo >= 0.0:
            raise DesignError(f"design bounds of h: expected lower >= 0, got [{lo!r}, {hi!r}]. Fix: h >= 0.", key=key)


def _inside(p: Parameter) -> str:
    """The open range of a parameter as a condition on bounds, in words."""
    lo, hi = math.isfinite(p.lower), math.isfinite(p.upper)
    if lo and hi:
        return f"{p.lower:g} < lower < upper < {p.upper:g}"
    return f"lower > {p.lower:g}" if lo else f"upper < {p.upper:g}"


@dataclass(frozen=True)
class DesignProblem:
    """A design problem: family, start point, free variables, objective, constraints and solver options.

    Parameters
    ----------
    family : str, GoursatSurface or Family
        a registered family's name (``DEFAULT_FAMILY`` by default), a surface with ``params`` or a family.
    start : mapping
        Values of the family's parameters at the start (its defaults fill in the rest; after the
        check every parameter is there).  With h free and no number for it, ``start["h"]`` is h's start
        (default: the middle of its bounds).
    h : float or Variable
        The deformation: fixed (a number), or free (a :class:`Variable` named ``"h"``); a number is h's
        start if ``Variable("h", ...)`` is among ``variables``.
    variables, objective, constraints
        What is free (with bounds), optimised and held.
    rtol : float
        Relative accuracy of the energies (and their gradients).
    method : {"SLSQP", "trust-constr"}
        The :func:`scipy.optimize.minimize` method.
    tol, maxiter : float, int
        The solver's tolerance (on the scaled objective) and iteration limit.
    margin : float
        Feasibility kept with a margin: ``larger - smaller >= margin`` for each of the family's
        :class:`~goursat_sym.model.families.Order` (e.g. alpha2 < alpha1), h <= (1 - margin) h_max.
    constraint_tol, gradient_tol : float
        A result is optimal when its constraint residual and its scaled projected gradient (variables in
        bound widths, objective divided by its value at the point: :class:`~.kkt.KKTReport`) are below these.
    nu, sigma, B, model
        The energy's material options (:class:`~goursat_sym.model.families.Options`).
    """

    family: Any = DEFAULT_FAMILY
    start: Mapping[str, Any] = field(default_factory=dict)
    h: float | Variable | None = None
    variables: tuple[Variable, ...] = ()
    objective: Objective | None = None
    constraints: tuple[Constraint, ...] = ()
    rtol: float = 1e-10
    method: str = "SLSQP"
    tol: float = 1e-12
    maxiter: int = 200
    margin: float = 1e-3
    constraint_tol: float = 1e-10
    gradient_tol: float = 1e-6
    nu: float = POISSON
    sigma: float = SIGMA
    B: float = 1.0
    model: str = "paper"
    fixed: Mapping[str, float] = field(init=False, repr=False, compare=False)
    shells: Family = field(init=False, repr=False, compare=False)
    start_member: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        fam = _family(self.family)
        object.__setattr__(self, "shells", fam)
        self._check_options()
        if not isinstance(self.objective, Objective):
            raise DesignError(
                f"design objective: expected an Objective(Expr(...)), got {self.objective!r}. Fix: "
                'write objective=Objective(Expr.parse("energy")).',
                key="objective",
            )
        variables, h0 = self._variables_and_h()
        if not variables:
            raise DesignError(
                "design variables: expected at least one free coordinate, got none. Fix: list some of "
                f"{list(self.coordinates)} in variables.",
                key="variables",
            )
        start = self._check_start()
        object.__setattr__(self, "variables", variables)
        object.__setattr__(self, "constraints", tuple(self.constraints))
        object.__setattr__(self, "h", h0)
        self._check_quantities()
        names = self.variable_names
        for i, n in enumerate(names):
            if n not in self.coordinates:
                raise DesignError(
                    f"design variable: expected one of {list(self.coordinates)}, got {n!r}. Fix: "
                    + _suggest(n, self.coordinates),
                    key="variables",
                )
            if n in names[:i]:
                raise DesignError(
                    f"design variables: expected each coordinate once, got {n!r} twice. Fix: remove one.",
                    key="variables",
                )
        self._check_bounds()
        self._check_h_max_gradient()
        member = self._start_member(start)
        hm = h_max_value(fam, member)
        if isinstance(h0, bool) or not isinstance(h0, (int, float)) or not (math.isfinite(h0) and 0.0 <= h0 < hm):
            raise DesignError(
                f"design h: expected 0 <= h < h_max={hm!r} at the start, got {h0!r}. Fix: lower h (the "
                'energy is infinite at h_max), or write it as a fraction, e.g. "0.5*h_max".',
                key="h",
            )
        object.__setattr__(self, "start", MappingProxyType(start))
        object.__setattr__(self, "start_member", member)
        point = {**{k: float(start[k]) for k in fam.differentiable}, "h": float(h0)}
        for v in self.variables:
            if not v.lower <= point[v.name] <= v.upper:
                raise DesignError(
                    f"design start {v.name}: expected a start inside the bounds [{v.lower!r}, "
                    f"{v.upper!r}], got {point[v.name]!r}. Fix: move the start or widen the bounds.",
                    key=f"bounds.{v.name}",
                )
        object.__setattr__(self, "fixed", MappingProxyType({k: x for k, x in point.items() if k not in names}))
        self._check_h_at_zero()

    # ----------------------------------------------------------- checks
    def _variables_and_h(self) -> tuple[tuple[Variable, ...], float]:
        """The variables (a free h appended) and h's start value."""
        variables = tuple(self.variables)
        if not all(isinstance(v, Variable) for v in variables):
            raise DesignError(
                f"design variables: expected Variable(name, lower, upper) entries, got {variables!r}. "
                'Fix: write variables=(Variable("h", 0.1, 0.5),).',
                key="variables",
            )
        h = self.h
        if isinstance(h, Variable):
            if h.name != "h":
                raise DesignError(
                    f'design h: expected a number or Variable("h", lower, upper), got a Variable named '
                    f'{h.name!r}. Fix: name it "h".',
                    key="h",
                )
            if any(v.name == "h" for v in variables):
                raise DesignError(
                    "design variables: expected each coordinate once, got 'h' twice (h=Variable(...) "
                    "and among variables). Fix: remove one.",
                    key="variables",
                )
            variables = (*variables, h)
        h_var = next((v for v in variables if v.name == "h"), None)
        if h_var is None and (h is None or isinstance(h, Variable)):
            raise DesignError(
                'design h: expected the deformation (a number, or Variable("h", lower, upper)), got '
                'none. Fix: write h=0.3 or h=Variable("h", 0.1, 0.5).',
                key="h",
            )
        if h is not None and not isinstance(h, Variable):
            return variables, h  # checked against h_max below
        assert h_var is not None
        given = self.start.get("h") if isinstance(self.start, Mapping) else None
        return variables, 0.5 * (h_var.lower + h_var.upper) if given is None else given

    def _check_start(self) -> dict[str, Any]:
        fam = self.shells
        if not isinstance(self.start, Mapping):
            raise DesignError(
                f"design start: expected a mapping of parameter values, got {self.start!r}. Fix: write start={{...}}.",
                key="start",
            )
        given = {k: x for k, x in self.start.items() if k != "h"}
        unknown = [k for k in given if k not in fam.parameter_names]
        missing = [p.name for p in fam.parameters if p.required and p.name not in given]
        if unknown or missing:
            what = f"unknown {unknown}" if unknown else f"missing {missing} (no default)"
            raise DesignError(
                f"design start: expected values of the {fam.name} family's parameters "
                f"{list(fam.parameter_names)}, got {what}. Fix: "
                + (_suggest(unknown[0], fam.parameter_names) if unknown else f"give {', '.join(missing)}."),
                key=f"start.{(unknown or missing)[0]}",
            )
        for k, x in given.items():
            p = fam.parameter(k)
            if p.differentiable and (isinstance(x, bool) or not isinstance(x, (int, float))):
                raise DesignError(
                    f"design start {k}: expected a finite number, got {x!r}. Fix: give a number.", key=f"start.{k}"
                )
            try:
                p.check(x)
            except GoursatError:
                fix = _suggest(str(x), p.choices) if isinstance(x, str) and p.choices else f"give {k} inside its range."
                raise DesignError(
                    f"design start {k}: expected {p.expected()}, got {x!r}. Fix: {fix}", key=f"start.{k}"
                ) from None
        start = fam.values(given)
        start = {k: float(x) if fam.parameter(k).differentiable else x for k, x in start.items()}
        for o in fam.orders:
            if not o.holds(start):
                raise DesignError(
                    f"design start: expected {o.smaller} < {o.larger}"
                    + (f" ({o.doc})" if o.doc else "")
                    + f", got {o.larger}={start[o.larger]!r}, {o.smaller}={start[o.smaller]!r}. Fix: start "
                    f"with {o.smaller} < {o.larger}.",
                    key=f"start.{o.smaller}",
                )
        return start

    def _start_member(self, start: Mapping[str, Any]) -> Any:
        try:
            return self.shells.build(dict(start))
        except GoursatError as exc:
            raise _refused("start", exc) from None

    def _check_quantities(self) -> None:
        fam = self.shells
        usable = fam.quantity_names(gradient=True)
        for name in self.quantities():
            try:
                q = fam.quantity(name)
            except GoursatError:
                raise DesignError(
                    f"design quantity: expected one of the {fam.name} family's quantities with an exact "
                    f"gradient {usable}, got {name!r}. Fix: " + _suggest(name, usable),
                    key="quantity",
                ) from None
            if q.gradient is None:
                raise DesignError(
                    f"design quantity {name}: expected a quantity with an exact gradient, got one without "
                    f"(the {fam.name} family has no derivatives of {q.name}). Fix: use one of {usable}, or "
                    "add a quantity with a gradient (user_quantity(..., gradient=...)).",
                    key="quantity",
                )

    def _check_bounds(self) -> None:
        fam = self.shells
        for v in self.variables:
            if v.name == "h":
                continue
            p = fam.parameter(v.name)
            if not (p.lower < v.lower and v.upper < p.upper):
                raise DesignError(
                    f"design bounds of {v.name}: expected {_inside(p)} (the {fam.name} family's range of "
                    f"{v.name}), got [{v.lower!r}, {v.upper!r}]. Fix: keep the bounds inside that range.",
                    key=f"bounds.{v.name}",
                )

    def _check_h_max_gradient(self) -> None:
        """h <= (1 - margin) h_max is kept on h_max's gradient: a family without one may free h alone."""
        free = [n for n in self.variable_names if n != "h"]
        q = self.shells.quantities.get("h_max")
        if free and (q is None or q.gradient is None):
            raise DesignError(
                f"design variables: expected the {self.shells.name} family to give h_max's gradient in {free} (an "
                "'h_max' quantity with a gradient), got none, so h <= (1 - margin) h_max cannot be kept while they "
                "vary. Fix: add an h_max quantity with a gradient to the family (family.with_quantity(user_quantity("
                '"h_max", ..., gradient=...))), or free h alone.',
                key="variables",
            )

    def _check_h_at_zero(self) -> None:
        h_var = next((v for v in self.variables if v.name == "h"), None)
        needs_h = [q for q in self.quantities() if self.shells.quantity(q).needs_h]
        if h_var is not None and h_var.lower == 0.0 and needs_h:
            raise DesignError(
                f"design bounds of h: expected a lower bound > 0 with {needs_h[0]} in the problem, got 0 "
                "(d/dh of an energy or an opening can be infinite at h = 0: where w has a zero, "
                "E ~ sqrt(h), Delta S ~ h log(1/h)). Fix: give h a lower bound such as 1e-6.",
                key="bounds.h",
            )

    def _check_options(self) -> None:
        if self.method not in METHODS:
            raise DesignError(
                f"design method: expected one of {list(METHODS)}, got {self.method!r}. Fix: "
                + _suggest(self.method, METHODS),
                key="method",
            )
        checks = (
            ("rtol", self.rtol, 1e-14, 1e-2),
            ("tol", self.tol, 1e-16, 1e-2),
            ("margin", self.margin, 1e-12, 0.5),
            ("constraint_tol", self.constraint_tol, 1e-16, 1.0),
            ("gradient_tol", self.gradient_tol, 1e-16, 1.0),
        )
        for name, x, lo, hi in checks:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not lo <= x <= hi:
                raise DesignError(
                    f"design {name}: expected a number in [{lo:g}, {hi:g}], got {x!r}. "
                    "Fix: give a value in that range.",
                    key=name,
                )
        if isinstance(self.maxiter, bool) or not isinstance(self.maxiter, int) or self.maxiter < 1:
            raise DesignError(
                f"design maxiter: expected an integer >= 1, got {self.maxiter!r}. Fix: write 200, say.", key="maxiter"
            )

    def __hash__(self) -> int:  # the mappings are read-only views: hash their items
        return hash(
            (
                self.shells.name,
                tuple(self.start.items()),
                self.h,
                self.variables,
                self.objective,
                self.constraints,
                self.rtol,
                self.method,
                self.tol,
                self.maxiter,
                self.margin,
            )
        )

    # ----------------------------------------------------------- views
    @property
    def coordinates(self) -> tuple[str, ...]:
        """The family's differentiable parameters, then ``"h"``: what a variable may free."""
        return (*self.shells.differentiable, "h")

    @property
    def settings(self) -> dict[str, Any]:
        """The start's values of the parameters without derivatives (named choices): fixed throughout."""
        return {k: x for k, x in self.start.items() if k not in self.shells.differentiable}

    @property
    def options(self) -> Options:
        """The energies' options (material and ``rtol``)."""
        return Options(nu=self.nu, sigma=self.sigma, B=self.B, rtol=self.rtol, model=self.model)

    @property
    def variable_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def x0(self) -> tuple[float, ...]:
        """The start values of the variables, in their order."""
        point = {**{k: self.start[k] for k in self.shells.differentiable}, "h": self.h}
        return tuple(float(point[n]) for n in self.variable_names)

    def point(self, x: Iterable[float]) -> dict[str, float]:
        """Every coordinate (differentiable parameters, then h) with the variables set to ``x``."""
        out = {**self.fixed, **dict(zip(self.variable_names, map(float, x)))}
        return {k: out[k] for k in self.coordinates}

    def quantities(self) -> tuple[str, ...]:
        """Every quantity the objective and constraints use, once each, in order of appearance."""
        assert self.objective is not None
        seen: list[str] = []
        for e in (self.objective.expr, *(c.expr for c in self.constraints)):
            seen += [q for q in e.quantities if q not in seen]
        return tuple(seen)
