"""Exact gradients of the banana's section quantities: volume, opening area (plain and normalised), lambda.

Every derivative is checked against Richardson-extrapolated central differences of the plain function
(the shell rebuilt at perturbed parameters: junctions, u_cl0, tangent folds and v0 move as they do in
the model), lambda and dlambda/dh against a 30-digit mpmath quadrature of the closed-form integrand,
and d Delta S/dh at small h against the h log(1/h) law of the plain opening area.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from goursat_sym.errors import DeformationError, DivergenceWarning, TopologyError
from goursat_sym.model.families.banana import Banana, lambda_of
from goursat_sym.model.families.banana_motion import VARIABLES

BASE = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
H = 0.1
FOLDS = ("tangent", "jun1", "jun2", "none", 1.2)
#: Fold options checked in the fast suite; the others are marked slow.
FAST = ("tangent", "jun1")
TOL = 1e-6


def fold_params(names: tuple) -> list:
    return [f if f in FAST else pytest.param(f, marks=pytest.mark.slow) for f in names]


def richardson(fun, step: float) -> float:
    """d fun/dx at 0: central differences at step, step/2, step/4, extrapolated twice (error O(step^6))."""
    d = [(fun(st) - fun(-st)) / (2 * st) for st in (step, step / 2, step / 4)]
    r1 = [(4 * d[1] - d[0]) / 3, (4 * d[2] - d[1]) / 3]
    return (16 * r1[1] - r1[0]) / 15


def perturbed(fold, k: int, dx: float) -> Banana:
    args = list(BASE)
    args[k] += dx
    return Banana(*args, fold=fold)


def fd_dict(fold, quantity) -> np.ndarray:
    """Richardson central differences of quantity(shell) in each of VARIABLES."""
    return np.array(
        [
            richardson(lambda dx, k=k: quantity(perturbed(fold, k, dx)), 2e-3 * max(abs(BASE[k]), 0.1))
            for k in range(len(VARIABLES))
        ]
    )


def assert_close(grad: dict, fd: np.ndarray, what: str) -> float:
    g = np.array([grad[n] for n in VARIABLES])
    err = float(np.max(np.abs(g - fd)) / np.max(np.abs(fd)))
    assert err <= TOL, f"{what}: max error {err:.2e} of the largest component; exact {g}, differences {fd}"
    return err


@pytest.mark.parametrize("fold", fold_params(FOLDS))
def test_volume_gradient(fold) -> None:
    sh = Banana(*BASE, fold=fold)
    V, dV = sh.volume(grad=True)
    assert V == sh.volume()
    assert sorted(dV) == sorted(VARIABLES)
    assert_close(dV, fd_dict(fold, lambda s: s.volume()), f"volume, fold={fold!r}")


@pytest.mark.parametrize("fold", fold_params(FOLDS))
@pytest.mark.parametrize("normalised", [False, True])
def test_opening_gradient(fold, normalised: bool) -> None:
    sh = Banana(*BASE, fold=fold)
    S, S_h, S_p = sh.opening_area(H, normalised=normalised, grad=True)
    assert S == sh.opening_area(H, normalised=normalised)
    assert_close(
        S_p,
        fd_dict(fold, lambda s: s.opening_area(H, normalised=normalised)),
        f"opening (normalised={normalised}), fold={fold!r}",
    )
    fd_h = richardson(lambda dh: sh.opening_area(H + dh, normalised=normalised), 2e-3)
    assert abs(S_h - fd_h) <= TOL * abs(fd_h), (S_h, fd_h)


@pytest.mark.parametrize("fold", fold_params(("tangent", "none")))
def test_lambda_gradient(fold) -> None:
    sh = Banana(*BASE, fold=fold)
    lam, l_h, l_p = sh.vertical_deformation(H, grad=True)
    assert lam == sh.vertical_deformation(H)
    assert all(l_p[n] == 0.0 for n in ("R1", "alpha1", "alpha2", "b"))
    assert_close(l_p, fd_dict(fold, lambda s: s.vertical_deformation(H)), f"lambda, fold={fold!r}")
    fd_h = richardson(lambda dh: sh.vertical_deformation(H + dh), 2e-3)
    assert abs(l_h - fd_h) <= TOL * abs(fd_h), (l_h, fd_h)


def test_lambda_against_mpmath() -> None:
    """lambda and dlambda/dh at one point against mpmath.quad of the closed-form integrands at 30 digits."""
    mpmath = pytest.importorskip("mpmath")
    R1, a1, a2, b, c, d, v0 = BASE
    h = 0.3
    with mpmath.workdps(30):
        c_, d_, h_, v_ = (mpmath.mpf(x) for x in (c, d, h, v0))

        def root(t):
            return mpmath.sqrt(d_**2 * mpmath.cos(t) ** 2 - h_ * c_**2 * mpmath.sin(t) ** 2)

        base = d_ * mpmath.sin(v_)
        lam = mpmath.quad(root, [0, v_]) / base
        lam_h = mpmath.quad(lambda t: -(c_**2) * mpmath.sin(t) ** 2 / (2 * root(t)), [0, v_]) / base
        lam_v0 = (root(v_) - lam * d_ * mpmath.cos(v_)) / base
    sh = Banana(*BASE, fold="tangent")
    val, dh, dp = sh.vertical_deformation(h, grad=True)
    assert abs(val - float(lam)) <= 1e-14
    assert abs(dh - float(lam_h)) <= 1e-13 * abs(float(lam_h))
    assert abs(dp["v0"] - float(lam_v0)) <= 1e-13 * abs(float(lam_v0))
    assert abs(lambda_of(v0, c, d, h) - float(lam)) <= 1e-14


def test_arrays_of_h() -> None:
    sh = Banana(*BASE, fold="tangent")
    hh = np.array([[0.05, 0.1], [0.2, 0.3]])
    for fn in (
        lambda h, g: sh.opening_area(h, grad=g),
        lambda h, g: sh.opening_area(h, normalised=True, grad=g),
        lambda h, g: sh.vertical_deformation(h, grad=g),
    ):
        val, dh, dp = fn(hh, True)
        assert val.shape == dh.shape == hh.shape and sorted(dp) == sorted(VARIABLES)
        assert all(dp[n].shape == hh.shape for n in VARIABLES)
        one = fn(0.2, True)
        assert val[1, 0] == one[0] and dh[1, 0] == one[1]
        assert all(dp[n][1, 0] == one[2][n] for n in VARIABLES)
        assert np.all(np.isfinite(val)) and np.all(np.isfinite(dh))


def test_bad_input() -> None:
    sh = Banana(*BASE, fold="tangent")
    for h in (sh.h_max, -0.1, 1.0, math.nan):
        with pytest.raises(DeformationError):
            sh.opening_area(h, grad=True)
        with pytest.raises(DeformationError):
            sh.vertical_deformation(h, grad=True)
    with pytest.raises(DeformationError, match="h_max"):
        sh.opening_area(np.array([0.1, sh.h_max]), normalised=True, grad=True)
    circle = Banana(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94, fold="jun1")
    with pytest.raises(TopologyError, match="alpha2 < alpha1"):
        circle.volume(grad=True)
    with pytest.raises(TopologyError, match="alpha2 < alpha1"):
        circle.opening_area(H, grad=True)
    lam, l_h, l_p = circle.vertical_deformation(H, grad=True)  # lambda reads the meridian only
    assert np.isfinite([lam, l_h, *l_p.values()]).all()


@pytest.mark.parametrize("fold", fold_params(FOLDS))
def test_opening_at_rest(fold) -> None:
    """h = 0: Delta S = 0 for every parameter value, d/dp = 0; d/dh = +-inf (Delta S ~ K h log(1/h)).

    K is measured on the plain opening area (Delta S(h)/h against log(1/h) at h = 1e-6, 1e-8) and
    compared with the slope of the exact d Delta S/dh between the same h and with the sign at h = 0.
    """
    sh = Banana(*BASE, fold=fold)
    with pytest.warns(DivergenceWarning, match="inf"):
        S, S_h, S_p = sh.opening_area(0.0, grad=True)
    scale = abs(sh.opening_area(H, grad=True)[2]["alpha1"])
    assert abs(S) < 1e-11 and max(abs(v) for v in S_p.values()) < 1e-12 * scale
    h1, h2 = 1e-6, 1e-8
    K = (sh.opening_area(h2) / h2 - sh.opening_area(h1) / h1) / math.log(h1 / h2)
    slope = (sh.opening_area(h2, grad=True)[1] - sh.opening_area(h1, grad=True)[1]) / math.log(h1 / h2)
    assert abs(slope - K) <= 5e-3 * abs(K), (slope, K)  # measured <= 1.1e-3 (jun1)
    assert S_h == math.copysign(math.inf, K)


def test_no_warnings_at_working_point() -> None:
    sh = Banana(*BASE, fold="none")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sh.opening_area(1e-8, grad=True)
        sh.opening_area(0.5 * sh.h_max + 0.25 * sh.h_max, normalised=True, grad=True)
        sh.volume(grad=True)
