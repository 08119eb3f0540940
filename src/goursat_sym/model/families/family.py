"""A family of shells: named parameters, how to build a member from values, and what can be asked of a member.

The application layer (sweeps, design, fitting, scenes, views, the CLI) works on a
:class:`Family` and never names a particular one: it asks the family for its
:attr:`~Family.parameters` (defaults, bounds, the check of a value), builds members with
:meth:`Family.build`, and evaluates the family's :attr:`~Family.quantities` on them, each a
:class:`Quantity` with its columns, its value and, where the model has one, its exact
gradient in the family's differentiable parameters and h.

Two kinds are registered (:mod:`.registry`): the banana seedpod
(:mod:`~goursat_sym.model.families.banana_family`) and any
:class:`~goursat_sym.model.surface.GoursatSurface` with ``params``
(:mod:`~goursat_sym.model.families.surface_family`).  A new family is a subclass that states its
parameters and quantities and builds a member; ``docs/architecture.md`` shows one in a few lines.

Examples
--------
>>> p = Parameter("c", default=0.5, lower=0.0)
>>> p.check(0.7), p.required
(0.7, False)
>>> Parameter("n", choices=("a", "b"), numeric=False).check("b")
'b'
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from ...constants import POISSON, SIGMA
from ...errors import GradientError, ParameterValueError, RangeError

__all__ = ["Parameter", "Options", "Quantity", "Order", "Family", "user_quantity"]

#: A value of a quantity: one float per column.
Values = tuple[float, ...]
#: A value with its gradient: (value, d value / dh, {parameter: d value / d parameter}).
Gradient = tuple[float, float, dict[str, float]]


@dataclass(frozen=True)
class Parameter:
    """A named parameter of a family.

    Attributes
    ----------
    name : str
    default : float, str or None
        The value used when none is given (None: the parameter must be given).
    lower, upper : float
        Open bounds of a numeric value (``lower < x < upper``); infinite by default.
    choices : tuple of str
        Named values the parameter may also take (the banana's ``fold``: "none", "jun1", ...).
    numeric : bool
        Whether a number is a value (False: only the ``choices``).
    differentiable : bool
        Whether quantities have exact derivatives in it (a choice parameter has none).
    doc : str
        One line for listings (``goursat-sym info``).
    """

    name: str
    default: float | str | None = None
    lower: float = -math.inf
    upper: float = math.inf
    choices: tuple[str, ...] = ()
    numeric: bool = True
    differentiable: bool = True
    doc: str = ""

    @property
    def required(self) -> bool:
        """No default: every member must be given a value."""
        return self.default is None

    def expected(self) -> str:
        """What a value must be, in words."""
        parts = []
        if self.numeric:
            lo, hi = self.lower, self.upper
            rng = (
                f" in ({lo:g}, {hi:g})"
                if math.isfinite(lo) and math.isfinite(hi)
                else f" > {lo:g}"
                if math.isfinite(lo)
                else f" < {hi:g}"
                if math.isfinite(hi)
                else ""
            )
            parts.append(f"a finite number{rng}")
        if self.choices:
            parts.append(f"one of {self.choices}")
        return " or ".join(parts)

    def check(self, x: Any, where: str = "") -> float | str:
        """The value ``x`` normalised (a float or a choice), or a typed error saying what was expected.

        Either error's ``field`` is the parameter's name.

        Raises
        ------
        ParameterValueError
            Not a number (nor a choice).
        RangeError
            A number outside the bounds, or a string that is not a choice.
        """
        if isinstance(x, str) and self.choices:
            if x in self.choices:
                return x
            close = difflib.get_close_matches(x, self.choices, n=1)
            raise RangeError(
                f"{self.name}: expected {self.expected()}, got {x!r}{where}. "
                + (f"Did you mean {close[0]!r}?" if close else "Pick one of those."),
                field=self.name,
            )
        if not self.numeric or isinstance(x, bool) or not isinstance(x, numbers.Real):
            raise ParameterValueError(
                f"{self.name}: expected {self.expected()}, got {x!r} ({type(x).__name__})"
                f"{where}. Give {self.name} as {self.expected()}.",
                field=self.name,
            )
        v = float(x)
        if not (math.isfinite(v) and self.lower < v < self.upper):
            raise RangeError(
                f"{self.name}: expected {self.expected()}, got {v!r}{where}. Give {self.name} within its bounds.",
                field=self.name,
            )
        return v


@dataclass(frozen=True)
class Options:
    """The material and accuracy options of the energies: Poisson's ratio, fold constant, bending modulus, rtol.

    >>> Options().rtol, Options(rtol=1e-10).energy()["rtol"]
    (1e-08, 1e-10)
    """

    nu: float = POISSON
    sigma: float = SIGMA
    B: float = 1.0
    rtol: float = 1e-8
    model: str = "paper"

    def energy(self) -> dict[str, Any]:
        """Keyword arguments of ``total_energy`` (``bending_energy`` takes all but ``sigma``)."""
        return {"nu": self.nu, "sigma": self.sigma, "B": self.B, "rtol": self.rtol, "model": self.model}


@dataclass(frozen=True)
class Quantity:
    """Something a family computes on a member.

    Attributes
    ----------
    name : str
    columns : tuple of str
        The names of its values (a sweep's table columns).
    value : callable
        ``value(member, h, options) -> tuple of float`` (one per column); ``h`` is None when the
        quantity does not need one.
    gradient : callable, optional
        For a one-column quantity: ``gradient(member, h, options, wrt) -> (value, d_dh, {p: d_dp})``,
        exact, over the differentiable parameters ``wrt`` (a tuple of names; d_dh is 0 for a quantity
        that does not need h).  None where the model has no gradient.
    needs_h : bool
        Whether it is evaluated at a deformation.
    doc : str
    """

    name: str
    columns: tuple[str, ...]
    value: Callable[[Any, float | None, Options], Values]
    gradient: Callable[[Any, float | None, Options, tuple[str, ...]], Gradient] | None = None
    needs_h: bool = True
    doc: str = ""

    def __post_init__(self) -> None:
        if self.gradient is not None and len(self.columns) != 1:
            raise ValueError(f"quantity {self.name}: a gradient needs one column, got {self.columns}")


def user_quantity(
    name: str,
    fn: Callable[..., Any],
    columns: Sequence[str] | None = None,
    gradient: Callable[..., Any] | None = None,
    needs_h: bool = True,
) -> Quantity:
    """A :class:`Quantity` from a user's callable ``fn(member, h)`` returning a float or a sequence of floats.

    ``gradient(member, h, wrt)``, if given, returns ``(value, d_dh, {p: d_dp})`` for a one-column quantity.

    >>> q = user_quantity("twice_h", lambda m, h: 2 * h)
    >>> q.columns, q.value(None, 0.25, Options())
    (('twice_h',), (0.5,))
    """
    cols = (name,) if columns is None else tuple(columns)

    def value(member: Any, h: float | None, options: Options) -> Values:
        out = fn(member, h)
        vals = (float(out),) if isinstance(out, numbers.Real) else tuple(float(x) for x in out)
        if len(vals) != len(cols):
            raise ValueError(f"quantity {name}: expected {len(cols)} values ({cols}), got {len(vals)}")
        return vals

    grad = None
    if gradient is not None:

        def grad(member: Any, h: float | None, options: Options, wrt: tuple[str, ...]) -> Gradient:
            v, dh, dp = gradient(member, h, wrt)
            return float(v), float(dh), {str(k): float(x) for k, x in dp.items()}

    return Quantity(name, cols, value, grad, needs_h=needs_h, doc=getattr(fn, "__doc__", None) or "")


@dataclass(frozen=True)
class Order:
    """Two parameters whose values must stay ordered, ``smaller < larger``, for a member to have its gradients.

    A design keeps ``larger - smaller >= margin`` (a linear row named ``name``) while either is free.

    >>> Order("alpha", "alpha2", "alpha1", "the middle arc vanishes at alpha1 = alpha2").holds(
    ...     {"alpha1": 0.7, "alpha2": 0.5}
    ... )
    True
    """

    name: str
    smaller: str
    larger: str
    doc: str = ""

    def holds(self, values: Mapping[str, Any]) -> bool:
        """Whether ``values[smaller] < values[larger]``."""
        return bool(values[self.smaller] < values[self.larger])


@dataclass(frozen=True)
class Family:
    """A family of shells (see the module docstring).  Subclasses give ``name``, ``parameters``, ``quantities``
    and :meth:`build`; the rest has defaults that suit a member exposing a ``GoursatSurface``.

    Attributes
    ----------
    name : str
        How the family is named in messages and registered.
    parameters : tuple of Parameter
    quantities : mapping of str to Quantity
    aliases : mapping of str to str
        Other names of quantities (``"energy"`` for ``"total"``), resolved by :meth:`quantity`.
    orders : tuple of Order
        Parameters that must stay ordered (the banana's alpha2 < alpha1).
    """

    name: str
    parameters: tuple[Parameter, ...]
    quantities: Mapping[str, Quantity] = field(default_factory=dict)
    aliases: Mapping[str, str] = field(default_factory=dict)
    orders: tuple[Order, ...] = ()

    # ---------------------------------------------------------------- parameters
    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def differentiable(self) -> tuple[str, ...]:
        """The parameters quantities have exact derivatives in (a gradient's ``wrt``)."""
        return tuple(p.name for p in self.parameters if p.differentiable)

    def parameter(self, name: str) -> Parameter:
        """The parameter ``name``, or a typed error naming the family's parameters."""
        for p in self.parameters:
            if p.name == name:
                return p
        close = difflib.get_close_matches(str(name), self.parameter_names, n=1)
        raise ParameterValueError(
            f"{self.name}: expected a parameter among {list(self.parameter_names)}, got {name!r}. "
            + (f"Did you mean {close[0]!r}?" if close else "Use one of those."),
            field=str(name),
        )

    def values(self, given: Mapping[str, Any], where: str = "") -> dict[str, float | str]:
        """Every parameter's checked value: ``given`` over the defaults, in the family's order.

        An error's ``field`` is the name of the parameter at fault.

        Raises
        ------
        ParameterValueError
            An unknown name, a required parameter left out, a value that is not a number.
        RangeError
            A value outside its bounds.
        """
        for k in given:
            self.parameter(k)
        missing = [p.name for p in self.parameters if p.required and p.name not in given]
        if missing:
            raise ParameterValueError(
                f"{self.name}: expected values for {missing} (no default){where}, got {sorted(given)}. "
                f"Give {', '.join(missing)}.",
                field=missing[0],
            )
        return {p.name: p.check(given.get(p.name, p.default), where) for p in self.parameters}

    def with_defaults(self, values: Mapping[str, Any]) -> Family:
        """This family with ``values`` as the defaults of those parameters (checked): a sweep around a member.

        >>> Family("f", (Parameter("c"),)).with_defaults({"c": 0.3}).values({})
        {'c': 0.3}
        """
        checked = {k: self.parameter(k).check(x) for k, x in values.items()}
        return replace(
            self,
            parameters=tuple(replace(p, default=checked[p.name]) if p.name in checked else p for p in self.parameters),
        )

    # ------------------------------------------------------------------ members
    def build(self, values: Mapping[str, Any]) -> Any:
        """The member of the family at ``values`` (checked by :meth:`values`)."""
        raise NotImplementedError

    def surface(self, member: Any) -> Any:
        """The ``GoursatSurface`` of a member (a member that is one is its own)."""
        return getattr(member, "surface", member)

    def h_max(self, member: Any) -> float:
        """The largest deformation of a member."""
        return float(self.surface(member).h_max)

    def expression_sets(self) -> tuple[Any, ...]:
        """The expression sets of the family's kernel modules (what ``generate`` writes)."""
        return ()

    # ------------------------------------------------- what views and meshes ask
    def owns(self, x: Any) -> bool:
        """Whether ``x`` (a member, or a bare ``GoursatSurface``) is this family's (:func:`~.registry.member_family`).

        False by default: the family of a surface's ``params`` needs no claim.  A registered family whose
        members or surfaces are told apart by more than their ``params`` (its own member class, the names
        of its built-in modules) says so here.
        """
        return False

    def closed_by_mirror(self, member: Any) -> bool:
        """Whether ``member`` is one half of a closed shell: its mirror image y -> -y joins it along the seams
        (the u ends on the x axis) and a planar cap closes each v end (z the same for every u there).

        Views draw the mirror image by default and meshes take ``caps=True`` only then.  False by default.
        """
        return False

    def describe(self, member: Any) -> str:
        """One line naming ``member`` in titles: its surface's name and parameter values (a one-piece surface
        without parameters: its U1 ... V2)."""
        s = self.surface(member)
        what = s.name or "surface"
        if s.params:
            what += " " + ", ".join(f"{k}={float(x):.6g}" for k, x in s.params.items())
        elif len(s.pieces) == 1:
            what += f" U1={s.U1}, U2={s.U2}, U3={s.U3}, V1={s.V1}, V2={s.V2}"
        return what

    def motion(self, member: Any) -> Any:
        """How a member's kernel parameters and domain move with the differentiable parameters: a
        :class:`~goursat_sym.runtime.motion.Motion` with one row per parameter (what exact shape derivatives, and
        so fitting, need).  A family without one raises :class:`~goursat_sym.errors.GradientError`."""
        raise GradientError(
            f"{self.name}: expected a family that states how its members move with its parameters (a motion), got "
            "none. Vary h only, or give the family a motion(member) method (see docs/architecture.md)."
        )

    # --------------------------------------------------------------- quantities
    def quantity(self, name: str | Quantity | Callable[..., Any]) -> Quantity:
        """A quantity by name or alias (or a callable ``fn(member, h)``, or a :class:`Quantity`), else a typed error."""
        if isinstance(name, Quantity):
            return name
        if callable(name):
            return user_quantity(getattr(name, "__name__", "value"), name)
        if name in self.quantities:
            return self.quantities[name]
        if name in self.aliases and self.aliases[name] in self.quantities:
            return self.quantities[self.aliases[name]]
        names = self.quantity_names()
        close = difflib.get_close_matches(str(name), names, n=1)
        raise ParameterValueError(
            f"{self.name} quantity: expected one of {names} or a callable(member, h), got {name!r}. "
            + (f"Did you mean {close[0]!r}?" if close else "Pick one of those, or pass a callable.")
        )

    def quantity_names(self, gradient: bool = False) -> list[str]:
        """The quantities' names, then their aliases; with ``gradient``, only those with an exact gradient."""
        names = list(self.quantities) + [a for a, q in self.aliases.items() if q in self.quantities]
        return [n for n in names if not gradient or self.quantity(n).gradient is not None]

    def with_quantity(self, quantity: Quantity) -> Family:
        """This family with one more quantity (a user's, from :func:`user_quantity`)."""
        return replace(self, quantities={**self.quantities, quantity.name: quantity})

    def evaluate(
        self, member: Any, quantity: str | Quantity, h: float | None, options: Options | None = None
    ) -> Values:
        """The values of ``quantity`` on ``member`` at ``h``."""
        q = self.quantity(quantity)
        return q.value(member, h if q.needs_h else None, options or Options())

    def gradient(
        self,
        member: Any,
        quantity: str | Quantity,
        h: float | None,
        options: Options | None = None,
        wrt: Sequence[str] | None = None,
    ) -> Gradient:
        """(value, d_dh, {p: d_dp}) of a one-column quantity, exact, over ``wrt`` (default: every differentiable
        parameter); a typed error where the model has no gradient."""
        q = self.quantity(quantity)
        if q.gradient is None:
            raise ParameterValueError(
                f"{self.name} quantity {q.name}: expected one with an exact gradient, got one without. Quantities "
                f"with gradients: {self.quantity_names(gradient=True)}."
            )
        names = self.differentiable if wrt is None else tuple(wrt)
        return q.gradient(member, h if q.needs_h else None, options or Options(), names)
