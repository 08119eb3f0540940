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
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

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


def opening_curve(
    shell: Banana, n: int = 24, rtol: float = 1e-6, energies: bool = True, top: float = 0.995
) -> OpeningCurve:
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
    return [
        opening_curve(Banana(R1, ALPHA1, ALPHA2, b, C, 10.0 / R1**2, V0, fold="tangent"), n=n, rtol=rtol)
        for R1 in R1_values
    ]


def vary_b(R1_values=R1_VALUES, d: float = 50.0, n: int = 24, rtol: float = 1e-6) -> list[OpeningCurve]:
    """Fig. 4c: b = 1 / R1^2 (constant Vol), d = 50."""
    return [
        opening_curve(Banana(R1, ALPHA1, ALPHA2, 1.0 / R1**2, C, d, V0, fold="tangent"), n=n, rtol=rtol)
        for R1 in R1_values
    ]


@dataclass(frozen=True)
class ConstantOpeningStudy:
    """Fig. 4d for one R1,0: R1 values, solved angles, cost W(h*) / min W, residuals and feasibility.

    ``feasible[k]`` is False when a scan along the constant-volume curve in (alpha1, alpha2) finds no
    sign change of the opening residual (or no constant-volume angles at all): then no solution
    exists in 0 < alpha2 <= alpha1 < pi/2 and the entry is NaN by proof of scan, not by solver failure.
    """

    R10: float
    h_star: float
    R1: np.ndarray
    alpha1: np.ndarray
    alpha2: np.ndarray
    W: np.ndarray
    residual: np.ndarray
    feasible: np.ndarray

    @property
    def W_normalised(self) -> np.ndarray:
        return self.W / np.nanmin(self.W)

    @property
    def R1_optimum(self) -> float:
        return float(self.R1[int(np.nanargmin(self.W))])


RATIOS = tuple(np.linspace(0.1, 1.9, 10))
_SCAN_A1 = tuple(np.linspace(0.06, 1.5, 13))


def _residuals(
    R1: float, R10: float, b: float, d: float, h_star: float, dS0: float, vol_unit0: float, a1: float, a2: float
) -> np.ndarray:
    if not (0 < a2 <= a1 < math.pi / 2):
        return np.array([1e3, 1e3])
    try:
        unit = Banana(1.0, a1, a2, 1.0, 1.0, 1.0, V0, fold="tangent").volume()
        sh = Banana(R1, a1, a2, b, C, d, V0, fold="tangent")
        return np.array([unit * R1**2 / (vol_unit0 * R10**2) - 1.0, sh.opening_area(h_star) / dS0 - 1.0])
    except Exception:  # outside the family's valid range (no tangency, no closing point)
        return np.array([1e3, 1e3])


def _scan_volume_curve(
    R1: float, R10: float, vol_unit0: float, res: Callable[[np.ndarray], np.ndarray]
) -> tuple[bool, np.ndarray | None]:
    """Walk the constant-volume curve alpha2(alpha1) (brentq) and look for a sign change of the opening residual."""
    from scipy.optimize import brentq

    pts = []
    for a1 in _SCAN_A1:

        def vol(a2: float, a1: float = a1) -> float:
            return Banana(1.0, a1, a2, 1.0, 1.0, 1.0, V0, fold="tangent").volume() * R1**2 / (vol_unit0 * R10**2) - 1

        try:
            lo, hi = 1e-3, a1 * (1 - 1e-9)
            if vol(lo) * vol(hi) > 0:
                continue
            a2 = brentq(vol, lo, hi, xtol=1e-6)
        except Exception:  # outside the family's valid range
            continue
        r = res(np.array([a1, a2]))
        if abs(r[1]) < 1e2:
            pts.append((a1, a2, r[1]))
    for (a1, a2, r), (b1, b2, q) in zip(pts, pts[1:]):
        if r * q <= 0:
            t = r / (r - q)
            return True, np.array([a1 + t * (b1 - a1), a2 + t * (b2 - a2)])
    return False, None


def vary_R1_constant_opening(R10: float, ratios=RATIOS, b: float = 1.0, rtol: float = 1e-6) -> ConstantOpeningStudy:
    """Fig. 4d: R1 = ratio R1,0 at constant rest volume and constant Delta S(h*), solving (alpha1, alpha2).

    Unit-shape volume: Vol(1, a1, a2, 1, 1, 1, v0) R1^2 = Vol(1, a1_0, a2_0, 1, 1, 1, v0) R1_0^2, and
    Delta S(R1, a1, a2, b, c, d, v0, h*) = Delta S(R1_0, a1_0, a2_0, ...), by ``scipy.optimize.fsolve``
    from the previous solution; where that fails, a scan of the constant-volume curve either brackets
    a root (and fsolve restarts there) or shows that none exists.
    """
    from scipy.optimize import fsolve  # imported by this study only (importing the module stays light)

    d = 10.0 / R10**2
    ref = Banana(R10, ALPHA1, ALPHA2, b, C, d, V0, fold="tangent")
    curve = opening_curve(ref, n=24, energies=False)
    h_star = float(curve.h[curve.i_max])
    dS0 = ref.opening_area(h_star)
    vol_unit0 = Banana(1.0, ALPHA1, ALPHA2, 1.0, 1.0, 1.0, V0, fold="tangent").volume()
    out: dict[str, list[float]] = {k: [] for k in ("R1", "a1", "a2", "W", "res", "ok")}
    guess = np.array([ALPHA1, ALPHA2])
    # walk outward from ratio 1 so that every solve starts next to a solution
    order = sorted(range(len(ratios)), key=lambda k: abs(ratios[k] - 1.0))
    rows: dict[int, tuple[float, ...]] = {}
    guesses = {"low": guess, "high": guess}
    infeasible_seen = {"low": False, "high": False}
    for k in order:
        R1 = float(ratios[k] * R10)
        side = "low" if ratios[k] <= 1.0 else "high"

        def res(x: np.ndarray, R1: float = R1) -> np.ndarray:
            return _residuals(R1, R10, b, d, h_star, dS0, vol_unit0, float(x[0]), float(x[1]))

        if infeasible_seen[side]:  # farther from R1,0 than an infeasible R1: go straight to the scan
            ier, resid, sol = 0, math.inf, guesses[side]
        else:
            sol, info, ier, _ = fsolve(res, guesses[side], full_output=True, xtol=1e-12)
            resid = float(np.max(np.abs(info["fvec"])))
        feasible = True
        if not (ier == 1 and resid < 1e-8):
            feasible, start = _scan_volume_curve(R1, R10, vol_unit0, res)
            if feasible:
                sol, info, ier, _ = fsolve(res, start, full_output=True, xtol=1e-12)
                resid = float(np.max(np.abs(info["fvec"])))
            else:
                infeasible_seen[side] = True
                resid = float(np.max(np.abs(res(guesses[side]))))
        if ier == 1 and resid < 1e-8:
            a1, a2 = float(sol[0]), float(sol[1])
            W = float(Banana(R1, a1, a2, b, C, d, V0, fold="tangent").surface.total_energy(h_star, rtol=rtol))
            guesses[side] = sol
        else:
            a1 = a2 = W = math.nan
        rows[k] = (R1, a1, a2, W, resid, float(feasible))
    for k in range(len(ratios)):
        for key, val in zip(("R1", "a1", "a2", "W", "res", "ok"), rows[k]):
            out[key].append(val)
    return ConstantOpeningStudy(
        R10,
        h_star,
        np.array(out["R1"]),
        np.array(out["a1"]),
        np.array(out["a2"]),
        np.array(out["W"]),
        np.array(out["res"]),
        np.array(out["ok"], dtype=bool),
    )
