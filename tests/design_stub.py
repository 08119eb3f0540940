"""A stand-in shell with closed-form quantities and gradients, for testing the design solver apart from the banana.

It has the banana's gradient API (``total_energy`` with ``wrt``, ``actuation_force``, ``opening_area``, ``volume``,
``vertical_deformation`` with ``grad=True`` returning ``(value, d_dh, d_dp)``; ``h_max`` of the
banana's closed form), so ``goursat_sym.app.design.evaluate.Banana`` can be replaced by it
(``monkeypatch.setattr(evaluate, "Banana", StubShell)``).  Its optima are known in closed form.
"""

from __future__ import annotations

import math

from goursat_sym.errors import DeformationError, RangeError

NAMES = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")


class StubShell:
    """E = (R1 - 1.2)^2 + (b - 0.8)^2 + (a1 - 0.5)^2 + (a2 - 0.7)^2 + h^2 + d / 100, Vol = R1^2 b d,
    dS = h R1 b, lambda = 1 - h / h_max.  ``R1 > 3`` is refused (a RangeError, as the model refuses a shell)."""

    built = 0

    def __init__(self, R1: float, alpha1: float, alpha2: float, b: float, c: float, d: float, v0: float,
                 fold: str | float = "none") -> None:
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
        E = ((self.R1 - 1.2) ** 2 + (self.b - 0.8) ** 2 + (self.alpha1 - 0.5) ** 2 + (self.alpha2 - 0.7) ** 2
             + h * h + self.d / 100)
        if not grad:
            return E
        dp = self._zero()
        dp.update(R1=2 * (self.R1 - 1.2), b=2 * (self.b - 0.8), alpha1=2 * (self.alpha1 - 0.5),
                  alpha2=2 * (self.alpha2 - 0.7), d=0.01)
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
