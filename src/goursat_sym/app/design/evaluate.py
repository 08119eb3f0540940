"""Values and exact gradients of a family's quantities at design points, each computed once per point.

A point is the design's coordinates, the family's differentiable parameters then ``h``; a
gradient is an array over them in that order.  The member of a point is built once
(:meth:`~goursat_sym.model.families.Family.build`, with the fixed values of the parameters that
have no derivative, such as a named choice) and every quantity asked at that point is
computed once (an LRU cache of the last points): SLSQP asks the objective, its gradient and the
constraints' at the same x in separate calls.  A value alone is a plain call
(:meth:`~goursat_sym.model.families.Family.evaluate`): line searches and MINPACK's residual calls
want no gradient; a gradient is the family's exact one
(:meth:`~goursat_sym.model.families.Family.gradient`), over the free parameters only (``wrt``: the
other entries are 0, not computed).  A ratio is chained by hand, d(a/b) = (da - (a/b) db) / b.

h_max and its gradient (the constraint h <= (1 - margin) h_max) come from the family's ``h_max``
quantity (:meth:`ShellEvaluator.h_max`).
"""

from __future__ import annotations

import math
from collections import Counter, OrderedDict
from collections.abc import Mapping
from typing import Any

import numpy as np

from ...errors import DesignError, GoursatError, KernelError, NonFiniteError
from ...model.families import Family, Options, family_of
from .problem import DesignProblem, Expr, h_max_value

__all__ = ["ShellEvaluator", "ratio"]


def ratio(a: tuple[float, np.ndarray], b: tuple[float, np.ndarray]) -> tuple[float, np.ndarray]:
    """(a / b, its gradient) from the values and gradients of a and b.

    >>> f, g = ratio((6.0, np.array([1.0, 0.0])), (3.0, np.array([0.0, 1.0])))
    >>> f, g.tolist()
    (2.0, [0.3333333333333333, -0.6666666666666666])
    """
    (va, ga), (vb, gb) = a, b
    if vb == 0.0:
        raise DesignError(
            "design ratio: expected a non-zero denominator, got 0. Fix: choose a denominator that does "
            "not vanish (an energy or an opening is 0 at h = 0).",
            key="objective",
        )
    f = va / vb
    return f, (ga - f * gb) / vb


class ShellEvaluator:
    """Quantities of a family's members at design points, with their gradients over the coordinates.

    Parameters
    ----------
    family : str, GoursatSurface or Family
        The family (:func:`~goursat_sym.model.families.family_of`).
    settings : mapping, optional
        Values of the parameters without derivatives (fixed: a named choice); the others come from
        the points, the family's defaults fill in the rest.
    options : Options, optional
        The energies' material options and ``rtol``.
    size : int
        Points kept in the cache.
    wrt : tuple of str, optional
        The parameters whose derivatives are wanted (fewer are cheaper); the other parameters' entries of a
        gradient are 0, not computed (None: all the differentiable parameters).

    Attributes
    ----------
    coordinates : tuple of str
        The family's differentiable parameters, then ``"h"``.
    calls : Counter
        Model calls per quantity (``"energy"``: a value, ``"energy(grad)"``: a value with its gradient), and
        ``"shell"`` for the members built.
    """

    def __init__(
        self,
        family: Any,
        settings: Mapping[str, Any] | None = None,
        options: Options | None = None,
        size: int = 32,
        wrt: tuple[str, ...] | None = None,
    ) -> None:
        self.family: Family = family if isinstance(family, Family) else family_of(family)
        self.params = self.family.differentiable
        self.coordinates = (*self.params, "h")
        self.settings = {k: x for k, x in dict(settings or {}).items() if k not in self.params}
        self.options = options or Options()
        self.wrt = self.params if wrt is None else tuple(p for p in self.params if p in wrt)
        self.size = int(size)
        self.calls: Counter[str] = Counter()
        self._cache: OrderedDict[tuple[float, ...], dict[str, Any]] = OrderedDict()

    @classmethod
    def of(cls, problem: DesignProblem, rtol: float | None = None, size: int = 32) -> ShellEvaluator:
        """The evaluator of ``problem``: its family, fixed settings and options (``rtol`` to override), gradients
        over its free parameters; the start's member is reused."""
        o = problem.options
        if rtol is not None:
            o = Options(nu=o.nu, sigma=o.sigma, B=o.B, rtol=float(rtol), model=o.model)
        free = tuple(n for n in problem.variable_names if n != "h")
        ev = cls(problem.shells, problem.settings, o, size=size, wrt=free)
        ev._cache[ev.key(problem.point(problem.x0))] = {"shell": problem.start_member}
        ev.calls["shell"] += 1  # built by the problem's check
        return ev

    @property
    def rtol(self) -> float:
        return self.options.rtol

    def key(self, point: Mapping[str, float]) -> tuple[float, ...]:
        return tuple(float(point[k]) for k in self.coordinates)

    def _entry(self, point: Mapping[str, float]) -> dict[str, Any]:
        k = self.key(point)
        entry = self._cache.get(k)
        if entry is None:
            entry = {"shell": self._build(point)}
            self._cache[k] = entry
            if len(self._cache) > self.size:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(k)
        return entry

    def _build(self, point: Mapping[str, float]) -> Any:
        self.calls["shell"] += 1
        try:
            return self.family.build({**self.settings, **{k: point[k] for k in self.params}})
        except GoursatError as exc:
            raise self._refused(point, exc) from exc

    def _refused(self, point: Mapping[str, float], exc: GoursatError) -> DesignError:
        where = ", ".join(f"{k}={point[k]:.10g}" for k in self.coordinates)
        return DesignError(
            f"design point ({where}): expected a member of the {self.family.name} family the model "
            f"accepts, got {exc.__class__.__name__}: {exc} Fix: narrow the bounds (or raise margin) so "
            "that the solver stays where the family's members exist."
        )

    def shell(self, point: Mapping[str, float]) -> Any:
        """The member of ``point`` (built once)."""
        return self._entry(point)["shell"]

    def quantity(self, point: Mapping[str, float], name: str, grad: bool = True) -> tuple[float, np.ndarray | None]:
        """(value, gradient over the coordinates) of one of the family's quantities (a name or an alias).

        ``grad=False``: (value, None) from a plain call (the gradient is asked of the model only when
        wanted; a gradient computed at this point before also serves the value).
        """
        entry = self._entry(point)
        have = entry.get(name)
        if have is None or (grad and have[1] is None):
            self.calls[name + ("(grad)" if grad else "")] += 1
            try:
                entry[name] = self._compute(entry["shell"], float(point["h"]), name, grad)
            except DesignError:
                raise
            except GoursatError as exc:
                raise self._refused(point, exc) from exc
        return entry[name]

    def expr(self, point: Mapping[str, float], e: Expr, grad: bool = True) -> tuple[float, np.ndarray | None]:
        """(value, gradient) of a quantity or ratio (gradient None if not ``grad``)."""
        a = self.quantity(point, e.numerator, grad)
        if e.denominator is None:
            return a
        b = self.quantity(point, e.denominator, grad)
        if not grad:
            return ratio((a[0], np.zeros(1)), (b[0], np.zeros(1)))[0], None
        return ratio(a, b)  # type: ignore[arg-type]  # grad=True: both gradients are arrays

    def h_max(self, point: Mapping[str, float], grad: bool = True) -> tuple[float, np.ndarray | None]:
        """(h_max, its gradient over the coordinates) of the point's member, from the family's ``h_max`` quantity.

        Raises :class:`~goursat_sym.errors.DesignError` for a gradient the family does not have (no ``h_max``
        quantity with one) while parameters are free: whether h_max moves with them is then unknown.
        """
        entry = self._entry(point)
        have = entry.get("h_max()")
        if have is not None and (have[1] is not None or not grad):
            return have
        sh = entry["shell"]
        try:
            q = self.family.quantities.get("h_max")
            if not grad:
                out: tuple[float, np.ndarray | None] = (h_max_value(self.family, sh), None)
            elif not self.wrt:  # only h free: h_max is a number here
                out = (h_max_value(self.family, sh), np.zeros(len(self.coordinates)))
            elif q is None or q.gradient is None:
                raise DesignError(
                    f"design h_max: expected the {self.family.name} family to give h_max's gradient "
                    f"in {list(self.wrt)} "
                    f"(an 'h_max' quantity with a gradient), got none, so h <= (1 - margin) h_max cannot be kept while "
                    "they vary. Fix: add an h_max quantity with a gradient to the family "
                    '(family.with_quantity(user_quantity("h_max", ..., gradient=...))), or fix those parameters.',
                    key="variables",
                )
            else:
                self.calls["h_max(grad)"] += 1
                out = self._as_gradient("h_max", self.family.gradient(sh, q, None, self.options, self.wrt))
        except DesignError:
            raise
        except GoursatError as exc:
            raise self._refused(point, exc) from exc
        entry["h_max()"] = out
        return out

    def _compute(self, sh: Any, h: float, name: str, grad: bool) -> tuple[float, np.ndarray | None]:
        q = self.family.quantity(name)
        hh = h if q.needs_h else None
        if not grad:
            return _finite(name, self.family.evaluate(sh, q, hh, self.options)[0]), None
        return self._as_gradient(name, self.family.gradient(sh, q, hh, self.options, self.wrt))

    def _as_gradient(self, name: str, out: Any) -> tuple[float, np.ndarray]:
        """(value, dv/dh, {p: dv/dp}) of the family -> (value, gradient array); checks the keys and finiteness."""
        value, d_dh, d_dp = out
        if set(d_dp) != set(self.wrt):
            raise KernelError(
                f"design {name} gradient: expected d_dp over {list(self.wrt)}, got keys {sorted(d_dp)}. "
                f"Fix: the {self.family.name} family's gradient must return the names it is asked for."
            )
        d = {**dict.fromkeys(self.params, 0.0), **{k: float(np.asarray(x)) for k, x in d_dp.items()}}
        g = np.array([d[k] for k in self.params] + [float(np.asarray(d_dh))])
        v = float(np.asarray(value))
        if not (math.isfinite(v) and np.all(np.isfinite(g))):
            bad = [k for k, x in zip(self.coordinates, g) if not math.isfinite(x)]
            raise NonFiniteError(
                f"design {name}: expected a finite value and gradient, got value {v!r}, non-finite "
                f"entries {bad}. Fix: keep h below h_max and the member away from a topology change."
            )
        return v, g


def _finite(name: str, value: Any) -> float:
    v = float(np.asarray(value))
    if not math.isfinite(v):
        raise NonFiniteError(
            f"design {name}: expected a finite value, got {v!r}. Fix: keep h below h_max and the "
            "member away from a topology change."
        )
    return v
