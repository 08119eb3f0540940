"""A stand-in family with closed-form quantities and gradients, for testing the design solver apart from the banana.

:func:`stub_family` is a :class:`~goursat_sym.model.families.Family` with the banana's parameters (R1 ... v0 with
their ranges, and a fold without derivatives), the order alpha2 < alpha1 and the quantities of the banana's design
vocabulary (``energy``, ``opening``, ``opening_normalised``, ``volume``, ``lambda``, and ``h_max`` in the banana's
closed form), each with its exact gradient; its members are :class:`StubShell`.  Its optima are known in closed
form.  The CLI tests register it under the name ``"banana"`` (``monkeypatch.setitem``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from goursat_sym.errors import DeformationError, RangeError
from goursat_sym.model.families import Family, Order, Parameter, Quantity

NAMES = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")


class StubShell:
    """E = (R1 - 1.2)^2 + (b - 0.8)^2 + (a1 - 0.5)^2 + (a2 - 0.7)^2 + h^2 + d / 100, Vol = R1^2 b d,
    dS = h R1 b, lambda = 1 - h / h_max.  ``R1 > 3`` is refused (a RangeError, as the model refuses a shell)."""

    built = 0

    def __init__(
        self,
        R1: float,
        alpha1: float,
        alpha2: float,
        b: float,
        c: float,
        d: float,
        v0: float,
        fold: str | float = "none",
    ) -> None:
        if R1 > 3.0:
            raise RangeError(f"stub R1: expected R1 <= 3, got {R1!r}. Choose a smaller R1.")
        self.R1, self.alpha1, self.alpha2, self.b, self.c, self.d, self.v0 = R1, alpha1, alpha2, b, c, d, v0
        self.fold = fold
        self.h_max = (d * math.cos(v0)) ** 2 / (c * math.sin(v0)) ** 2
        StubShell.built += 1

    def _zero(self) -> dict[str, float]:
        return dict.fromkeys(NAMES, 0.0)

    def _h(self, h: float) -> None:
        if not 0 <= h < self.h_max:
            raise DeformationError(f"stub h: expected 0 <= h < h_max={self.h_max!r}, got {h!r}. Lower h.")

    def total_energy(self, h, nu=0.3, sigma=1.0, B=1.0, rtol=1e-8, model="paper", grad=False, wrt=None):
        self._h(h)
        E = (
            (self.R1 - 1.2) ** 2
            + (self.b - 0.8) ** 2
            + (self.alpha1 - 0.5) ** 2
            + (self.alpha2 - 0.7) ** 2
            + h * h
            + self.d / 100
        )
        if not grad:
            return E
        dp = self._zero()
        dp.update(
            R1=2 * (self.R1 - 1.2),
            b=2 * (self.b - 0.8),
            alpha1=2 * (self.alpha1 - 0.5),
            alpha2=2 * (self.alpha2 - 0.7),
            d=0.01,
        )
        return E, 2 * h, dp if wrt is None else {n: dp[n] for n in wrt}

    def actuation_force(self, h, **options):
        self._h(h)
        return 2 * h

    def volume(self, grad=False):
        V = self.R1**2 * self.b * self.d
        if not grad:
            return V
        dp = self._zero()
        dp.update(R1=2 * self.R1 * self.b * self.d, b=self.R1**2 * self.d, d=self.R1**2 * self.b)
        return V, dp

    def opening_area(self, h, normalised=False, grad=False):
        self._h(h)
        S = h * self.R1 * self.b
        dp = self._zero()
        dp.update(R1=h * self.b, b=h * self.R1)
        dh = self.R1 * self.b
        if normalised:
            V, dV = self.volume(grad=True)
            k = V ** (-2 / 3)
            dp = {n: dp[n] * k - S * (2 / 3) * V ** (-5 / 3) * dV[n] for n in NAMES}
            S, dh = S * k, dh * k
        return (S, dh, dp) if grad else S

    def vertical_deformation(self, h, grad=False):
        self._h(h)
        lam = 1.0 - h / self.h_max
        if not grad:
            return lam
        dp = self._zero()
        hm = self.h_max
        dhm = dict(c=-2 * hm / self.c, d=2 * hm / self.d, v0=-2 * hm / (math.sin(self.v0) * math.cos(self.v0)))
        dp.update({n: h / hm**2 * x for n, x in dhm.items()})
        return lam, -1.0 / hm, dp


def _select(out, wrt):
    value, dh, dp = out
    return float(value), float(dh), {k: float(dp[k]) for k in wrt}


def _quantities() -> dict[str, Quantity]:
    def energy(sh, h, o, wrt=None):
        if wrt is not None and not wrt:  # h alone: the force, as the real families do
            return sh.total_energy(h), sh.actuation_force(h), {}
        return _select(sh.total_energy(h, grad=True), wrt)

    def opening(normalised):
        return (
            lambda sh, h, o: (sh.opening_area(h, normalised=normalised),),
            lambda sh, h, o, wrt: _select(sh.opening_area(h, normalised=normalised, grad=True), wrt),
        )

    def volume(sh, h, o, wrt):
        V, dp = sh.volume(grad=True)
        return _select((V, 0.0, dp), wrt)

    def h_max(sh, h, o, wrt):
        hm = sh.h_max
        dp = dict.fromkeys(NAMES, 0.0)
        dp.update(c=-2 * hm / sh.c, d=2 * hm / sh.d, v0=-2 * hm / (math.sin(sh.v0) * math.cos(sh.v0)))
        return _select((hm, 0.0, dp), wrt)

    qs = [
        Quantity("energy", ("E",), lambda sh, h, o: (sh.total_energy(h),), energy),
        Quantity("opening", ("dS",), *opening(False)),
        Quantity("opening_normalised", ("dS_bar",), *opening(True)),
        Quantity("volume", ("volume",), lambda sh, h, o: (sh.volume(),), volume, needs_h=False),
        Quantity(
            "lambda",
            ("lambda",),
            lambda sh, h, o: (sh.vertical_deformation(h),),
            lambda sh, h, o, wrt: _select(sh.vertical_deformation(h, grad=True), wrt),
        ),
        Quantity("h_max", ("h_max",), lambda sh, h, o: (sh.h_max,), h_max, needs_h=False),
    ]
    return {q.name: q for q in qs}


@dataclass(frozen=True)
class StubFamily(Family):
    """The stand-in family: members are :class:`StubShell`."""

    def build(self, values):
        v = self.values(values)
        return StubShell(*(v[n] for n in NAMES), fold=v["fold"])


def stub_family() -> StubFamily:
    """The stand-in family (banana-like parameters and defaults, closed-form quantities)."""
    half = math.pi / 2
    bounds = dict(
        R1=(0, math.inf),
        alpha1=(0, half),
        alpha2=(0, half),
        b=(0, math.inf),
        c=(0, math.inf),
        d=(0, math.inf),
        v0=(0, half),
    )
    defaults = dict(R1=1.0, alpha1=0.7752, alpha2=0.5, b=1.0, c=10.0, d=10.0, v0=0.94)
    params = [Parameter(n, default=defaults[n], lower=bounds[n][0], upper=bounds[n][1]) for n in NAMES]
    params.append(Parameter("fold", default="none", choices=("none", "jun1", "jun2", "tangent"), differentiable=False))
    return StubFamily(
        "stub",
        tuple(params),
        _quantities(),
        orders=(Order("alpha", "alpha2", "alpha1", "the gradients are refused at alpha1 = alpha2"),),
    )
