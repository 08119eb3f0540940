"""Fig. 4d on exact Jacobians: constant rest volume and constant opening Delta S(h*) while R1 varies.

The same study as :func:`goursat_sym.model.families.studies.vary_R1_constant_opening` (the same
reference shell, h*, residuals, walk outward from R1 = R1,0 and the same scan of the
constant-volume curve where a solve fails), with MINPACK's ``hybrj`` (``scipy.optimize.fsolve``
with ``fprime``) on the exact Jacobian of the residuals instead of ``hybrd`` on finite
differences.  The residuals are ``Vol(R1, a1, a2, b, c, d, v0) / Vol_0 - 1`` (equal to the
study's unit-shape ratio ``unit * R1^2 / (unit_0 R1,0^2) - 1``: the rest area scales as R1^2 b)
and ``Delta S(h*) / Delta S_0 - 1``; their Jacobians over (alpha1, alpha2) come from
``sh.volume(grad=True)`` and ``sh.opening_area(h*, grad=True)`` of one shell per point
(MINPACK asks a Jacobian only now and then: the residual calls are plain values).

:func:`solve_angles` is one solve (the benchmark's unit); :func:`constant_opening_exact` the study.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...errors import DesignError
from ...model.families import Options, studies
from ...model.families.banana import Banana
from ...model.families.studies import ConstantOpeningStudy
from .evaluate import ShellEvaluator

__all__ = ["Fig4dSetup", "Solve", "fig4d_setup", "solve_angles", "constant_opening_exact", "evaluator"]

_BIG = np.array([1e3, 1e3])  # the study's residual outside the family (no shell there)


def evaluator(rtol: float = 1e-8) -> ShellEvaluator:
    """The study's evaluator: banana shells with a tangent fold (volume and opening area with their gradients)."""
    return ShellEvaluator("banana", {"fold": "tangent"}, Options(rtol=rtol))


@dataclass(frozen=True)
class Fig4dSetup:
    """The reference of the study for R1,0: h*, Delta S_0 = Delta S(h*) and Vol_0 of the reference shell."""

    R10: float
    b: float
    d: float
    h_star: float
    dS0: float
    vol0: float


def fig4d_setup(R10: float, b: float = 1.0) -> Fig4dSetup:
    """The reference shell of :func:`~goursat_sym.model.families.studies.vary_R1_constant_opening` and its h*."""
    d = 10.0 / R10**2
    ref = Banana(R10, studies.ALPHA1, studies.ALPHA2, b, studies.C, d, studies.V0, fold="tangent")
    curve = studies.opening_curve(ref, n=24, energies=False)
    h_star = float(curve.h[curve.i_max])
    return Fig4dSetup(R10, b, d, h_star, float(ref.opening_area(h_star)), float(ref.volume()))


@dataclass(frozen=True)
class Solve:
    """One solve: the angles, max |residual|, MINPACK's exit flag and its residual/Jacobian calls."""

    alpha: np.ndarray
    residual: float
    ier: int
    nfev: int
    njev: int
    wall: float

    @property
    def converged(self) -> bool:
        return self.ier == 1 and self.residual < 1e-8


class _Residuals:
    """Residuals and their exact Jacobian over (alpha1, alpha2) at one R1 (one shell per point, cached)."""

    def __init__(self, setup: Fig4dSetup, R1: float, ev: ShellEvaluator) -> None:
        self.s, self.R1, self.ev = setup, R1, ev

    def _at(self, x: np.ndarray, grad: bool) -> tuple[np.ndarray, np.ndarray]:
        a1, a2 = float(x[0]), float(x[1])
        if not 0 < a2 < a1 < math.pi / 2:
            return _BIG, np.zeros((2, 2))
        s = self.s
        p = dict(R1=self.R1, alpha1=a1, alpha2=a2, b=s.b, c=studies.C, d=s.d, v0=studies.V0, h=s.h_star)
        try:
            V, gV = self.ev.quantity(p, "volume", grad)
            S, gS = self.ev.quantity(p, "opening_area", grad)
        except DesignError:  # outside the family's valid range (no tangency, no closing point)
            return _BIG, np.zeros((2, 2))
        r = np.array([V / s.vol0 - 1.0, S / s.dS0 - 1.0])
        if gV is None or gS is None:
            return r, np.zeros((2, 2))
        a1, a2 = self.ev.coordinates.index("alpha1"), self.ev.coordinates.index("alpha2")
        return r, np.array([[gV[a1] / s.vol0, gV[a2] / s.vol0], [gS[a1] / s.dS0, gS[a2] / s.dS0]])

    def value(self, x: np.ndarray) -> np.ndarray:
        """The residuals (plain model calls)."""
        return self._at(x, False)[0]

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Their Jacobian over (alpha1, alpha2) (``grad=True`` calls on the point's shell)."""
        return self._at(x, True)[1]


def solve_angles(
    setup: Fig4dSetup, R1: float, guess: Sequence[float] | np.ndarray, ev: ShellEvaluator | None = None
) -> Solve:
    """(alpha1, alpha2) with the volume and opening of the reference at R1: ``fsolve`` with the exact ``fprime``."""
    from scipy.optimize import fsolve

    ev = ev or evaluator()
    res = _Residuals(setup, R1, ev)
    t0 = time.perf_counter()
    sol, info, ier, _ = fsolve(
        res.value, np.asarray(guess, dtype=float), fprime=res.jacobian, full_output=True, xtol=1e-12
    )
    wall = time.perf_counter() - t0
    return Solve(
        np.asarray(sol, dtype=float),
        float(np.max(np.abs(info["fvec"]))),
        int(ier),
        int(info["nfev"]),
        int(info.get("njev", 0)),
        wall,
    )


def constant_opening_exact(
    R10: float,
    ratios: Sequence[float] = studies.RATIOS,
    b: float = 1.0,
    rtol: float = 1e-6,
    ev: ShellEvaluator | None = None,
) -> ConstantOpeningStudy:
    """Fig. 4d as :func:`~goursat_sym.model.families.studies.vary_R1_constant_opening`, on exact Jacobians.

    ``ev`` (optional) counts the model calls (``ev.calls``); W is the total energy at h* (``rtol``).
    """
    setup = fig4d_setup(R10, b)
    ev = ev or evaluator()
    vol_unit0 = Banana(1.0, studies.ALPHA1, studies.ALPHA2, 1.0, 1.0, 1.0, studies.V0, fold="tangent").volume()
    order = sorted(range(len(ratios)), key=lambda k: abs(ratios[k] - 1.0))
    guesses = {"low": np.array([studies.ALPHA1, studies.ALPHA2]), "high": np.array([studies.ALPHA1, studies.ALPHA2])}
    infeasible_seen = {"low": False, "high": False}
    rows: dict[int, tuple[float, ...]] = {}
    for k in order:
        R1 = float(ratios[k] * R10)
        side = "low" if ratios[k] <= 1.0 else "high"
        res = _Residuals(setup, R1, ev)
        feasible, sol = True, None
        if not infeasible_seen[side]:
            sol = solve_angles(setup, R1, guesses[side], ev)
        if sol is None or not sol.converged:
            feasible, start = studies._scan_volume_curve(R1, R10, vol_unit0, res.value)
            if feasible:
                sol = solve_angles(setup, R1, start, ev)  # type: ignore[arg-type]  # feasible: start is set
            else:
                infeasible_seen[side] = True
        if feasible and sol is not None and sol.converged:
            a1, a2 = float(sol.alpha[0]), float(sol.alpha[1])
            sh = Banana(R1, a1, a2, b, studies.C, setup.d, studies.V0, fold="tangent")
            W = float(sh.surface.total_energy(setup.h_star, rtol=rtol))
            guesses[side] = sol.alpha
            rows[k] = (R1, a1, a2, W, sol.residual, 1.0)
        else:
            resid = float(np.max(np.abs(res.value(guesses[side])))) if not feasible or sol is None else sol.residual
            rows[k] = (R1, math.nan, math.nan, math.nan, resid, float(feasible))
    cols = list(zip(*(rows[k] for k in range(len(ratios)))))
    R1_col, a1_col, a2_col, W_col, res_col = (np.array(c) for c in cols[:5])
    return ConstantOpeningStudy(
        R10, setup.h_star, R1_col, a1_col, a2_col, W_col, res_col, np.array(cols[5], dtype=bool)
    )
