"""The paper's Fig. 4 studies of the banana family, as plain functions returning arrays.

Interpretations (recorded in docs/paper.md):

* the fold of the biomimetic family is ``fold="tangent"`` (eps switches where w changes sign,
  inside C2; the paper writes u_jun,2, which has a rest crease when alpha2 < alpha1, ERRATA 7);
* the energetic cost W is the total energy (bending + fold), nu = 0.3, B = 1, sigma = 2/sqrt(3);
* Fig. 4d: for each R1 the angles (alpha1, alpha2) keep the rest volume and the opening Delta S
  at one deformation h* (the reference shape's maximal opening) equal to the reference shape's;
  the cost is W(h*), normalised by its minimum over R1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import fsolve

from .banana import Banana

__all__ = ["OpeningCurve", "opening_curve", "vary_d", "vary_b", "vary_R1_constant_opening"]

ALPHA1, ALPHA2, V0, C = 0.54, 0.37, 0.94, 10.0
R1_VALUES = (0.71, 0.96, 1.23, 1.48, 1.73)


@dataclass(frozen=True)
class OpeningCurve:
    """Arrays over h for one shell: h, 1 - lambda, normalised opening, bending, fold and total energy."""

    shell: Banana
    h: np.ndarray
    one_minus_lambda: np.ndarray
    dS_bar: np.ndarray
    E_b: np.ndarray
    E_fold: np.ndarray

    @property
    def W(self) -> np.ndarray:
        return self.E_b + self.E_fold

    @property
    def i_max(self) -> int:
        """Index of the maximal opening."""
        return int(np.argmax(self.dS_bar))


def opening_curve(shell: Banana, n: int = 24, rtol: float = 1e-6, energies: bool = True,
                  top: float = 0.995) -> OpeningCurve:
    """Delta S / Vol^(2/3), 1 - lambda and the energies on h = top h_max t^2, t = linspace(0, 1, n)."""
    h = top * shell.h_max * np.linspace(0.0, 1.0, n) ** 2  # clustered at small h, where openings start
    vol23 = shell.volume() ** (2.0 / 3.0)
    dS = np.array([shell.opening_area(x) for x in h]) / vol23
    lam = np.array([shell.vertical_deformation(x) for x in h])
    if energies:
        Eb = np.asarray(shell.surface.bending_energy(h, rtol=rtol))
        Ef = np.asarray(shell.surface.fold_energy(h, rtol=rtol)) if shell.folds else np.zeros_like(h)
    else:
        Eb = Ef = np.full_like(h, np.nan)
    return OpeningCurve(shell, h, 1.0 - lam, dS, Eb, Ef)


def vary_d(R1_values=R1_VALUES, b: float = 0.5, n: int = 24, rtol: float = 1e-6) -> list[OpeningCurve]:
    """Fig. 4a, b: d = 10 / R1^2 (constant Vol since Vol ~ R1^2 b c^2 d)."""
    return [opening_curve(Banana(R1, ALPHA1, ALPHA2, b, C, 10.0 / R1**2, V0, fold="tangent"), n=n, rtol=rtol)
            for R1 in R1_values]


def vary_b(R1_values=R1_VALUES, d: float = 50.0, n: int = 24, rtol: float = 1e-6) -> list[OpeningCurve]:
    """Fig. 4c: b = 1 / R1^2 (constant Vol), d = 50."""
    return [opening_curve(Banana(R1, ALPHA1, ALPHA2, 1.0 / R1**2, C, d, V0, fold="tangent"), n=n, rtol=rtol)
            for R1 in R1_values]


@dataclass(frozen=True)
class ConstantOpeningStudy:
    """Fig. 4d for one R1,0: R1 values, solved angles, cost W(h*) / min W, and the solver residuals."""

    R10: float
    h_star: float
    R1: np.ndarray
    alpha1: np.ndarray
    alpha2: np.ndarray
    W: np.ndarray
    residual: np.ndarray

    @property
    def W_normalised(self) -> np.ndarray:
        return self.W / np.nanmin(self.W)

    @property
    def R1_optimum(self) -> float:
        return float(self.R1[int(np.nanargmin(self.W))])


RATIOS = tuple(np.linspace(0.1, 1.9, 10))


def vary_R1_constant_opening(R10: float, ratios=RATIOS, b: float = 1.0,
                             rtol: float = 1e-6) -> ConstantOpeningStudy:
    """Fig. 4d: R1 = ratio R1,0 at constant rest volume and constant Delta S(h*), solving (alpha1, alpha2).

    Unit-shape volume: Vol(1, a1, a2, 1, 1, 1, v0) R1^2 = Vol(1, a1_0, a2_0, 1, 1, 1, v0) R1_0^2, and
    Delta S(R1, a1, a2, b, c, d, v0, h*) = Delta S(R1_0, a1_0, a2_0, ...), with ``scipy.optimize.fsolve``.
    """
    d = 10.0 / R10**2
    ref = Banana(R10, ALPHA1, ALPHA2, b, C, d, V0, fold="tangent")
    curve = opening_curve(ref, n=24, energies=False)
    h_star = float(curve.h[curve.i_max])
    dS0 = ref.opening_area(h_star)
    vol_unit0 = Banana(1.0, ALPHA1, ALPHA2, 1.0, 1.0, 1.0, V0, fold="tangent").volume()
    R1s, a1s, a2s, Ws, res = [], [], [], [], []
    guess = np.array([ALPHA1, ALPHA2])
    for r in ratios:
        R1 = float(r * R10)

        def equations(x: np.ndarray, R1: float = R1) -> np.ndarray:
            a1, a2 = float(x[0]), float(x[1])
            if not (0 < a2 <= a1 < math.pi / 2):
                return np.array([1e3, 1e3])
            try:
                unit = Banana(1.0, a1, a2, 1.0, 1.0, 1.0, V0, fold="tangent").volume()
                sh = Banana(R1, a1, a2, b, C, d, V0, fold="tangent")
                return np.array([unit * R1**2 / (vol_unit0 * R10**2) - 1.0, sh.opening_area(h_star) / dS0 - 1.0])
            except Exception:  # noqa: BLE001 - outside the family's valid range
                return np.array([1e3, 1e3])

        sol, info, ier, _ = fsolve(equations, guess, full_output=True, xtol=1e-12)
        resid = float(np.max(np.abs(info["fvec"])))
        R1s.append(R1)
        if ier == 1 and resid < 1e-8:
            a1, a2 = float(sol[0]), float(sol[1])
            sh = Banana(R1, a1, a2, b, C, d, V0, fold="tangent")
            W = float(sh.surface.total_energy(h_star, rtol=rtol))
            guess = sol
        else:
            a1 = a2 = W = math.nan
        a1s.append(a1)
        a2s.append(a2)
        Ws.append(W)
        res.append(resid)
    return ConstantOpeningStudy(R10, h_star, np.array(R1s), np.array(a1s), np.array(a2s), np.array(Ws), np.array(res))
