"""A design problem of the banana seedpod shell, as frozen dataclasses checked when built.

The coordinates of a design are the shell's parameters and the deformation,
``R1, alpha1, alpha2, b, c, d, v0, h``; the :class:`Variable` entries free some of them
within bounds, the start point fixes the others.  Objective and constraints are
:class:`Expr` over the quantities of :data:`QUANTITIES` (one quantity, or a ratio of two).
Every mistake raises :class:`~goursat_sym.errors.DesignError` with the ``key`` of the entry.

>>> p = DesignProblem(start=PAPER_SHELL, fold="tangent", h=0.2, variables=(Variable("R1", 0.8, 1.2),),
...                   objective=Objective(Expr.parse("energy")))
>>> p.variable_names, p.fixed["alpha1"], str(p.objective)
(('R1',), 0.7752, 'minimize energy')
>>> Expr.parse("opening_normalised / energy").quantities
('opening_normalised', 'energy')
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from ...constants import FOLD_KINDS, POISSON, SIGMA
from ...errors import DesignError

__all__ = ["PARAMETERS", "COORDINATES", "QUANTITIES", "METHODS", "PAPER_SHELL", "Expr", "Objective", "Constraint",
           "Variable", "DesignProblem", "h_max_of"]

#: The banana's parameters (the keys of ``dE_dp`` in the gradient API), then the deformation.
PARAMETERS: tuple[str, ...] = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")
COORDINATES: tuple[str, ...] = (*PARAMETERS, "h")
#: Quantities an objective or constraint may use: name -> what it is.
QUANTITIES: Mapping[str, str] = MappingProxyType({
    "energy": "total energy E_b + E_fold at h (units of B)",
    "opening": "opening area Delta S(h)",
    "opening_normalised": "Delta S(h) / Vol^(2/3)",
    "volume": "inner volume of the closed rest shell",
    "lambda": "vertical deformation z(v0, h) / z(v0, 0)",
})
METHODS: tuple[str, ...] = ("SLSQP", "trust-constr")
#: The paper's three-arc shell (section 3), the start of the studies.
PAPER_SHELL: Mapping[str, float] = MappingProxyType(
    {"R1": 1.0, "alpha1": 0.7752, "alpha2": 0.5, "b": 1.0, "c": 10.0, "d": 10.0, "v0": 0.94})
_OPEN_HALF_PI = ("alpha1", "alpha2", "v0")


def h_max_of(c: float, d: float, v0: float) -> float:
    """h_max = d^2 cos^2 v0 / (c^2 sin^2 v0) of the banana (where sqrt(d^2 cos^2 v - h c^2 sin^2 v) vanishes at v0)."""
    return (d * math.cos(v0)) ** 2 / (c * math.sin(v0)) ** 2


def _suggest(name: str, names: tuple[str, ...] | list[str]) -> str:
    close = difflib.get_close_matches(str(name), list(names), n=1)
    return f"did you mean {close[0]!r}?" if close else f"use one of {list(names)}."


@dataclass(frozen=True)
class Expr:
    """A quantity (``numerator``), or the ratio ``numerator / denominator`` of two."""

    numerator: str
    denominator: str | None = None

    def __post_init__(self) -> None:
        for q in self.quantities:
            if q not in QUANTITIES:
                raise DesignError(f"design quantity: expected one of {list(QUANTITIES)}, got {q!r}. Fix: "
                                  + _suggest(q, list(QUANTITIES)), key="quantity")

    @classmethod
    def parse(cls, text: str) -> Expr:
        """``"energy"`` or ``"opening_normalised / energy"``."""
        if not isinstance(text, str) or not text.strip():
            raise DesignError(f"design quantity: expected a name such as \"energy\" or a ratio \"a / b\", got {text!r}. "
                              "Fix: write e.g. \"opening_normalised / energy\".", key="quantity")
        parts = [p.strip() for p in text.split("/")]
        if len(parts) > 2 or not all(parts):
            raise DesignError(f"design quantity: expected one quantity or a ratio of two, got {text!r}. "
                              "Fix: write \"a\" or \"a / b\".", key="quantity")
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
            raise DesignError(f"design objective: expected sense \"minimize\" or \"maximize\", got {self.sense!r}. "
                              "Fix: " + _suggest(self.sense, ["minimize", "maximize"]), key="objective")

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
            raise DesignError(f"design constraint: expected kind \"eq\", \"ge\" or \"le\", got {self.kind!r}. "
                              "Fix: " + _suggest(self.kind, ["eq", "ge", "le"]), key="constraints")
        if self.target is not None and not (isinstance(self.target, (int, float)) and math.isfinite(self.target)):
            raise DesignError(f"design constraint {self.expr}: expected a finite target, got {self.target!r}. "
                              "Fix: give a number, or leave the target out for the start's value.", key="constraints")

    def __str__(self) -> str:
        op = {"eq": "==", "ge": ">=", "le": "<="}[self.kind]
        return f"{self.expr} {op} {'start' if self.target is None else repr(self.target)}"


@dataclass(frozen=True)
class Variable:
    """A free coordinate of :data:`COORDINATES` and its bounds ``lower < upper``."""

    name: str
    lower: float
    upper: float

    def __post_init__(self) -> None:
        key = f"bounds.{self.name}"
        if self.name not in COORDINATES:
            raise DesignError(f"design variable: expected one of {list(COORDINATES)}, got {self.name!r}. Fix: "
                              + _suggest(self.name, COORDINATES), key="variables")
        lo, hi = self.lower, self.upper
        if not all(isinstance(x, (int, float)) and math.isfinite(x) for x in (lo, hi)) or not lo < hi:
            raise DesignError(f"design bounds of {self.name}: expected finite numbers lower < upper, got "
                              f"[{lo!r}, {hi!r}]. Fix: give [lower, upper] with lower < upper.", key=key)
        if self.name in _OPEN_HALF_PI and not (0.0 < lo and hi < math.pi / 2):
            raise DesignError(f"design bounds of {self.name}: expected 0 < lower < upper < pi/2, got [{lo!r}, {hi!r}]. "
                              "Fix: keep the angle inside (0, pi/2).", key=key)
        if self.name in ("R1", "b", "c", "d") and not lo > 0.0:
            raise DesignError(f"design bounds of {self.name}: expected lower > 0, got [{lo!r}, {hi!r}]. "
                              f"Fix: {self.name} must stay positive.", key=key)
        if self.name == "h" and not lo >= 0.0:
            raise DesignError(f"design bounds of h: expected lower >= 0, got [{lo!r}, {hi!r}]. Fix: h >= 0.", key=key)


@dataclass(frozen=True)
class DesignProblem:
    """A banana design problem: start point, free variables, objective, constraints and solver options.

    Parameters
    ----------
    start : mapping
        The seven parameters ``R1 ... v0`` at the start; the non-variables keep these values.
    fold : str or float
        The banana's fold option (``"none"``, ``"jun1"``, ``"jun2"``, ``"tangent"`` or a u position).
    h : float
        The deformation: its start value if ``"h"`` is a variable, else its fixed value.
    variables, objective, constraints
        What is free (with bounds), optimised and held.
    rtol : float
        Relative accuracy of the energies (and their gradients).
    method : {"SLSQP", "trust-constr"}
        The :func:`scipy.optimize.minimize` method.
    tol, maxiter : float, int
        The solver's tolerance (on the scaled objective) and iteration limit.
    margin : float
        Feasibility kept with a margin: alpha2 <= alpha1 - margin, h <= (1 - margin) h_max.
    constraint_tol, gradient_tol : float
        A result is optimal when its constraint residual and its scaled projected gradient (variables in
        bound widths, objective divided by its value at the point: :class:`~.kkt.KKTReport`) are below these.
    nu, sigma, B, model
        The energy's material options (:meth:`~goursat_sym.Banana.total_energy`).
    """

    start: Mapping[str, float]
    fold: str | float
    h: float
    variables: tuple[Variable, ...]
    objective: Objective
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

    def __post_init__(self) -> None:
        start = self._check_start()
        object.__setattr__(self, "start", MappingProxyType(start))
        object.__setattr__(self, "variables", tuple(self.variables))
        object.__setattr__(self, "constraints", tuple(self.constraints))
        self._check_options()
        names = self.variable_names
        if not names:
            raise DesignError("design variables: expected at least one free coordinate, got none. Fix: list some of "
                              f"{list(COORDINATES)} in variables.", key="variables")
        dup = next((n for n in names if names.count(n) > 1), None)
        if dup is not None:
            raise DesignError(f"design variables: expected each coordinate once, got {dup!r} twice. Fix: remove one.",
                              key="variables")
        point = {**start, "h": float(self.h)}
        for v in self.variables:
            if not v.lower <= point[v.name] <= v.upper:
                raise DesignError(f"design start {v.name}: expected a start inside the bounds [{v.lower!r}, "
                                  f"{v.upper!r}], got {point[v.name]!r}. Fix: move the start or widen the bounds.",
                                  key=f"bounds.{v.name}")
        object.__setattr__(self, "fixed", MappingProxyType({k: x for k, x in point.items() if k not in names}))
        h_var = next((v for v in self.variables if v.name == "h"), None)
        singular = [q for q in self.quantities() if q in ("energy", "opening", "opening_normalised")]
        if h_var is not None and h_var.lower == 0.0 and singular:
            raise DesignError(f"design bounds of h: expected a lower bound > 0 with {singular[0]} in the problem, got 0 "
                              "(d/dh of the energy and of the opening is infinite at h = 0 when w has a zero, as "
                              "E ~ sqrt(h), Delta S ~ h log(1/h)). Fix: give h a lower bound such as 1e-6.",
                              key="bounds.h")

    def _check_start(self) -> dict[str, float]:
        start = dict(self.start)
        missing = [k for k in PARAMETERS if k not in start]
        extra = [k for k in start if k not in PARAMETERS]
        if missing or extra:
            raise DesignError(f"design start: expected the parameters {list(PARAMETERS)}, got "
                              f"{'missing ' + str(missing) if missing else 'unknown ' + str(extra)}. "
                              "Fix: give each parameter once.", key=f"start.{(missing or extra)[0]}")
        for k, x in start.items():
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise DesignError(f"design start {k}: expected a finite number, got {x!r}. Fix: give a number.",
                                  key=f"start.{k}")
        start = {k: float(start[k]) for k in PARAMETERS}
        for k in ("R1", "b", "c", "d"):
            if not start[k] > 0:
                raise DesignError(f"design start {k}: expected {k} > 0, got {start[k]!r}. Fix: give {k} > 0.",
                                  key=f"start.{k}")
        a1, a2 = start["alpha1"], start["alpha2"]
        if not 0 < a2 < a1 < math.pi / 2:
            why = " (the gradients are refused at alpha1 = alpha2, a two-arc shell)" if a1 == a2 else ""
            raise DesignError(f"design start: expected 0 < alpha2 < alpha1 < pi/2{why}, got alpha1={a1!r}, "
                              f"alpha2={a2!r}. Fix: start from a three-arc shell, alpha2 < alpha1.", key="start.alpha2")
        if not 0 < start["v0"] < math.pi / 2:
            raise DesignError(f"design start v0: expected 0 < v0 < pi/2, got {start['v0']!r}. Fix: give v0 in (0, pi/2).",
                              key="start.v0")
        h, hm = self.h, h_max_of(start["c"], start["d"], start["v0"])
        if isinstance(h, bool) or not isinstance(h, (int, float)) or not (math.isfinite(h) and 0.0 <= h < hm):
            raise DesignError(f"design h: expected 0 <= h < h_max={hm!r} at the start, got {h!r}. Fix: lower h (the "
                              "energy is infinite at h_max), or write it as a fraction, e.g. \"0.5*h_max\".", key="h")
        return start

    def _check_options(self) -> None:
        f = self.fold
        if isinstance(f, str) and f not in FOLD_KINDS or not isinstance(f, (str, int, float)) or isinstance(f, bool):
            raise DesignError(f"design fold: expected one of {list(FOLD_KINDS)} or a number, got {f!r}. Fix: "
                              + _suggest(str(f), FOLD_KINDS), key="fold")
        if self.method not in METHODS:
            raise DesignError(f"design method: expected one of {list(METHODS)}, got {self.method!r}. Fix: "
                              + _suggest(self.method, METHODS), key="method")
        checks = (("rtol", self.rtol, 1e-14, 1e-2), ("tol", self.tol, 1e-16, 1e-2), ("margin", self.margin, 1e-12, 0.5),
                  ("constraint_tol", self.constraint_tol, 1e-16, 1.0), ("gradient_tol", self.gradient_tol, 1e-16, 1.0))
        for name, x, lo, hi in checks:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not lo <= x <= hi:
                raise DesignError(f"design {name}: expected a number in [{lo:g}, {hi:g}], got {x!r}. "
                                  "Fix: give a value in that range.", key=name)
        if isinstance(self.maxiter, bool) or not isinstance(self.maxiter, int) or self.maxiter < 1:
            raise DesignError(f"design maxiter: expected an integer >= 1, got {self.maxiter!r}. Fix: write 200, say.",
                              key="maxiter")

    def __hash__(self) -> int:  # the mappings are read-only views: hash their items
        return hash((tuple(self.start.items()), self.fold, self.h, self.variables, self.objective, self.constraints,
                     self.rtol, self.method, self.tol, self.maxiter, self.margin))

    # ----------------------------------------------------------- views
    @property
    def variable_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def x0(self) -> tuple[float, ...]:
        """The start values of the variables, in their order."""
        point = {**self.start, "h": float(self.h)}
        return tuple(point[n] for n in self.variable_names)

    def point(self, x: tuple[float, ...] | list[float]) -> dict[str, float]:
        """The eight coordinates ``R1 ... v0, h`` with the variables set to ``x``."""
        return {**self.fixed, **dict(zip(self.variable_names, map(float, x)))}

    def quantities(self) -> tuple[str, ...]:
        """Every quantity the objective and constraints use, once each, in order of appearance."""
        seen: list[str] = []
        for e in (self.objective.expr, *(c.expr for c in self.constraints)):
            seen += [q for q in e.quantities if q not in seen]
        return tuple(seen)
