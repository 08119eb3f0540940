"""Values and exact gradients of the design quantities at a point, each computed once per point.

A point is the eight coordinates ``R1, alpha1, alpha2, b, c, d, v0, h``; a gradient is an
array over them (:data:`~.problem.COORDINATES` order).  The values and gradients come from
the banana's ``grad=True`` API (:meth:`~goursat_sym.Banana.total_energy`, ``opening_area``,
``volume``, ``vertical_deformation``); a ratio is chained by hand,
d(a/b) = (da - (a/b) db) / b.  The shell of a point is built once and every quantity asked at
that point is computed once (an LRU cache of the last points): SLSQP asks the objective, its
gradient and the constraints' at the same x in separate calls.  A value alone is a plain call
(``grad=False``): line searches and MINPACK's residual calls want no gradient.

The closed form h_max = d^2 cos^2 v0 / (c^2 sin^2 v0) (and its gradient, for the constraint
h <= (1 - margin) h_max) is checked against the model's ``sh.h_max`` at every shell built.
"""

from __future__ import annotations

import math
from collections import Counter, OrderedDict
from collections.abc import Mapping
from typing import Any

import numpy as np

from ...errors import DesignError, GoursatError, KernelError, NonFiniteError
from ...model.families.banana import Banana
from .problem import COORDINATES, PARAMETERS, Expr, h_max_of

__all__ = ["ShellEvaluator", "h_max_gradient", "ratio"]

_H = COORDINATES.index("h")


def h_max_gradient(point: Mapping[str, float]) -> tuple[float, np.ndarray]:
    """h_max and its gradient over the coordinates (it depends on c, d, v0 only).

    >>> hm, g = h_max_gradient(dict(R1=1, alpha1=0.7, alpha2=0.5, b=1, c=10, d=10, v0=0.94, h=0))
    >>> round(hm, 6), round(float(g[5]), 6) == round(2 * hm / 10, 6)
    (0.533389, True)
    """
    c, d, v0 = point["c"], point["d"], point["v0"]
    hm = h_max_of(c, d, v0)
    g = np.zeros(len(COORDINATES))
    g[COORDINATES.index("c")] = -2.0 * hm / c
    g[COORDINATES.index("d")] = 2.0 * hm / d
    g[COORDINATES.index("v0")] = -2.0 * hm / (math.sin(v0) * math.cos(v0))
    return hm, g


def ratio(a: tuple[float, np.ndarray], b: tuple[float, np.ndarray]) -> tuple[float, np.ndarray]:
    """(a / b, its gradient) from the values and gradients of a and b.

    >>> f, g = ratio((6.0, np.array([1.0, 0.0])), (3.0, np.array([0.0, 1.0])))
    >>> f, g.tolist()
    (2.0, [0.3333333333333333, -0.6666666666666666])
    """
    (va, ga), (vb, gb) = a, b
    if vb == 0.0:
        raise DesignError("design ratio: expected a non-zero denominator, got 0. Fix: choose a denominator that does "
                          "not vanish (the opening is 0 at h = 0, the energy at h = 0).", key="objective")
    f = va / vb
    return f, (ga - f * gb) / vb


class ShellEvaluator:
    """Quantities of the banana at points, with their gradients over the eight coordinates.

    Parameters
    ----------
    fold : str or float
        The banana's fold option.
    rtol : float
        Relative accuracy of the energy and its gradient.
    energy : mapping
        ``nu``, ``sigma``, ``B``, ``model`` of the energy.
    size : int
        Points kept in the cache.
    wrt : tuple of str, optional
        The parameters whose energy derivatives are wanted (the energy's ``wrt``: fewer are cheaper); the
        other parameters' entries of the energy's gradient are 0, not computed (None: all seven).

    Attributes
    ----------
    calls : Counter
        Model calls per quantity (``"energy"``: a value, ``"energy(grad)"``: a value with its gradient), and
        ``"shell"`` for the shells built.
    """

    def __init__(self, fold: str | float, rtol: float, energy: Mapping[str, Any] | None = None, size: int = 32,
                 wrt: tuple[str, ...] | None = None) -> None:
        self.fold = fold
        self.wrt = None if wrt is None or set(wrt) >= set(PARAMETERS) else tuple(p for p in PARAMETERS if p in wrt)
        self.rtol = float(rtol)
        self.energy = dict(energy or {})
        self.size = int(size)
        self.calls: Counter[str] = Counter()
        self._cache: OrderedDict[tuple[float, ...], dict[str, Any]] = OrderedDict()

    @staticmethod
    def key(point: Mapping[str, float]) -> tuple[float, ...]:
        return tuple(float(point[k]) for k in COORDINATES)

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

    def _build(self, point: Mapping[str, float]) -> Banana:
        self.calls["shell"] += 1
        try:
            sh = Banana(*(point[k] for k in PARAMETERS), fold=self.fold)
        except GoursatError as exc:
            raise self._refused(point, exc) from exc
        hm = h_max_of(point["c"], point["d"], point["v0"])
        if not math.isclose(sh.h_max, hm, rel_tol=1e-12):
            raise KernelError(f"design h_max: expected the model's h_max to be d^2 cos^2 v0 / (c^2 sin^2 v0) = {hm!r}, "
                              f"got sh.h_max = {sh.h_max!r}. Fix: report this; the h constraint of the design assumes it.")
        return sh

    @staticmethod
    def _refused(point: Mapping[str, float], exc: GoursatError) -> DesignError:
        where = ", ".join(f"{k}={point[k]:.10g}" for k in COORDINATES)
        return DesignError(f"design point ({where}): expected a shell the model accepts, got "
                           f"{exc.__class__.__name__}: {exc} Fix: narrow the bounds (or raise margin) so that the "
                           "solver stays where the shell exists.")

    def shell(self, point: Mapping[str, float]) -> Banana:
        """The Banana of ``point`` (built once)."""
        return self._entry(point)["shell"]

    def quantity(self, point: Mapping[str, float], name: str, grad: bool = True) -> tuple[float, np.ndarray | None]:
        """(value, gradient over the coordinates) of one quantity of :data:`~.problem.QUANTITIES`.

        ``grad=False``: (value, None) from a plain call (the gradient is asked of the model only when
        wanted; a gradient computed at this point before also serves the value).
        """
        entry = self._entry(point)
        have = entry.get(name)
        if have is None or (grad and have[1] is None):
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
        return ratio(a, b)  # type: ignore[arg-type]

    def _compute(self, sh: Banana, h: float, name: str, grad: bool) -> tuple[float, np.ndarray | None]:
        self.calls[name + ("(grad)" if grad else "")] += 1
        out: Any
        if name == "energy":
            o = self.energy
            opts = dict(nu=o.get("nu", 0.3), sigma=o.get("sigma", 2 / math.sqrt(3)), B=o.get("B", 1.0),
                        rtol=self.rtol, model=o.get("model", "paper"))
            if grad and self.wrt is not None:
                if not self.wrt:  # h alone is free: dE/dh is the actuation force
                    E = sh.total_energy(h, **opts)
                    out = (E, sh.actuation_force(h, nu=opts["nu"], sigma=opts["sigma"], B=opts["B"], rtol=self.rtol,
                                                 model=opts["model"]), {})
                else:
                    out = sh.total_energy(h, grad=True, wrt=self.wrt, **opts)
                out = (out[0], out[1], {**dict.fromkeys(PARAMETERS, 0.0), **out[2]})
            else:
                out = sh.total_energy(h, grad=grad, **opts)
        elif name in ("opening", "opening_normalised"):
            out = sh.opening_area(h, normalised=name == "opening_normalised", grad=grad)
        elif name == "volume":
            out = sh.volume(grad=grad)
            out = (out[0], 0.0, out[1]) if grad else out
        elif name == "lambda":
            out = sh.vertical_deformation(h, grad=grad)
        else:  # Expr checked the names
            raise DesignError(f"design quantity: expected a known quantity, got {name!r}.", key="quantity")
        return _as_gradient(name, out) if grad else (_finite(name, out), None)


def _finite(name: str, value: Any) -> float:
    v = float(np.asarray(value))
    if not math.isfinite(v):
        raise NonFiniteError(f"design {name}: expected a finite value, got {v!r}. Fix: keep h below h_max and the "
                             "shell away from a topology change.")
    return v


def _as_gradient(name: str, out: Any) -> tuple[float, np.ndarray]:
    """(value, dv/dh, {p: dv/dp}) of the API -> (value, gradient array); checks the keys and finiteness."""
    value, d_dh, d_dp = out
    keys = set(d_dp)
    if keys != set(PARAMETERS):
        raise KernelError(f"design {name} gradient: expected d_dp over {list(PARAMETERS)}, got keys {sorted(keys)}. "
                          "Fix: report this (the gradient API's contract).")
    g = np.array([float(np.asarray(d_dp[k])) for k in PARAMETERS] + [float(np.asarray(d_dh))])
    v = float(np.asarray(value))
    if not (math.isfinite(v) and np.all(np.isfinite(g))):
        bad = [k for k, x in zip(COORDINATES, g) if not math.isfinite(x)]
        raise NonFiniteError(f"design {name}: expected a finite value and gradient, got value {v!r}, non-finite "
                             f"entries {bad}. Fix: keep h below h_max and the shell away from a topology change.")
    return v, g
