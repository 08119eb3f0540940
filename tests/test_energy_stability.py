"""Numerical stability of the energies: h -> 0, tangency layers, h -> h_max, rtol, bad input.

Sections: 1. :func:`goursat_sym.symbolic.difference.delta` against 50-digit mpmath;
2. E_b / h^2 -> const without tangency points (``plain``); 3. E_b ~ sqrt(h)
with a tangency line (``tangent``) and a nested-quad reference; 4. the
log(1 / (h_max - h)) growth of E_b and the bounded fold energy (``banana``);
5. the error estimate and rtol; 6. typed errors for bad input, E(0) = 0,
shapes, no NaN.  ``pytest -s`` prints the measured series.
"""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import mpmath
import numpy as np
import pytest
import sympy as sp
from scipy import integrate

import goursat_sym as gs
from goursat_sym.errors import DeformationError, DivergenceWarning, EnergyError
from goursat_sym.symbolic import derive
from goursat_sym.symbolic.difference import delta
from goursat_sym.symbolic.symbols import eps as eps_sym
from goursat_sym.symbolic.symbols import h as h_sym

NU = 0.3


# ================================================ 1. cancellation-free delta
@pytest.fixture(scope="module")
def jet_LN():
    g = derive.jet_geometry(False, "deformed")
    syms = sorted((g["L"].free_symbols | g["N"].free_symbols) - {h_sym, eps_sym}, key=str)
    args = [*syms, eps_sym, h_sym]
    out = {}
    for name in ("L", "N"):
        e = g[name]
        out[name] = (
            sp.lambdify(args, e, "mpmath"),
            sp.lambdify(args, delta(e), "math"),
            sp.lambdify(args, e, "math"),
        )
    return syms, out


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("name", ["L", "N"])
def test_delta_matches_50_digit_mpmath(jet_LN, name, seed):
    syms, funcs = jet_LN
    f_mp, f_delta, f_plain = funcs[name]
    rng = np.random.default_rng(seed)
    vals = {str(s): rng.uniform(0.2, 1.5) for s in syms}
    vals["V2_1"] = vals["V1_1"] + rng.uniform(0.5, 1.0)  # V2'^2 - h V1'^2 > 0
    x = [vals[str(s)] for s in syms] + [1.0 if seed % 2 == 0 else -1.0]
    for hv in (1e-12, 1e-8, 1e-3):
        with mpmath.workdps(50):
            xm = [mpmath.mpf(t) for t in x]
            ref = f_mp(*xm, mpmath.mpf(hv)) - f_mp(*xm, mpmath.mpf(0))
            assert abs(ref) > 0
            rel_delta = float(abs(mpmath.mpf(f_delta(*x, hv)) / ref - 1))
            rel_plain = float(abs(mpmath.mpf(f_plain(*x, hv) - f_plain(*x, 0.0)) / ref - 1))
        print(f"{name} seed={seed} h={hv:.0e}: delta rel err {rel_delta:.1e}, plain difference {rel_plain:.1e}")
        assert rel_delta < 1e-12, (name, hv, rel_delta)
        if hv == 1e-12:
            assert rel_plain > 1e-6, (name, rel_plain)  # why delta matters


# ============================================= 2. h -> 0 without tangency
def test_plain_bending_over_h2_converges(plain):
    """E_b / h^2 = a + b h + c h^2 + ...; no cancellation noise down to h = 1e-12."""
    hs = 10.0 ** -np.arange(4, 13)
    E, err = plain.bending_energy(hs, rtol=1e-10, return_error=True)
    assert np.all(np.isfinite(E)) and np.all(E > 0)
    assert np.all(err <= 1e-10 * E)
    r = E / hs**2
    rel = r / r[-1] - 1
    print("\nplain: h, E_b/h^2, E_b/h^2 / (E_b/h^2 at 1e-12) - 1")
    for hv, rv, d in zip(hs, r, rel):
        print(f"  {hv:.0e} {rv:.15e} {d:+.3e}")
    assert np.all(np.abs(rel[hs <= 1e-8]) < 1e-6)
    # successive values differ by O(h): (r(h_k) - r(h_k+1)) / (h_k - h_k+1) / r is the constant b/a
    k = slice(1, 6)  # pairs (1e-5, 1e-6) ... (1e-9, 1e-10)
    slope = np.diff(r)[k] / np.diff(hs)[k] / r[-1]
    print(
        "  successive (r(h_k) - r(h_k+1)) / (h_k - h_k+1) / r, h_k = 1e-5 ... 1e-9:",
        np.array2string(slope, precision=5),
    )
    assert np.all(np.abs(slope / slope[0] - 1) < 1e-2), slope
    # Richardson: a + b h + c h^2 through h = 1e-4, 1e-5, 1e-6 predicts the small-h values
    coef = np.polyfit(hs[:3], r[:3], 2)
    small = np.append(hs[3:], 1e-10 * plain.h_max)
    Es = np.append(E[3:], plain.bending_energy(1e-10 * plain.h_max, rtol=1e-10))
    pred = np.polyval(coef, small) * small**2
    acc = np.abs(Es / pred - 1)
    print("  Richardson a, b/a:", coef[2], coef[1] / coef[2], " max rel deviation below 1e-6:", acc.max())
    assert acc.max() <= 1e-6, acc


# ==================================================== 3. tangency line
def test_tangent_bending_grows_like_sqrt_h(tangent):
    hs = np.logspace(-8, -4, 9)
    E, err = tangent.bending_energy(hs, return_error=True)
    assert np.all(err <= 1e-8 * E)
    p = np.polyfit(np.log(hs), np.log(E), 1)
    print(
        f"\ntangent: fitted exponent of E_b over h = 1e-8 ... 1e-4: {p[0]:.7f}; E_b/sqrt(h) =",
        np.array2string(E / np.sqrt(hs), precision=8),
    )
    assert abs(p[0] - 0.5) < 0.02


def _nested_quad_reference(s, h: float, epsrel: float = 1e-10) -> float:
    """int dv int du of the bending density (kernel "bending", as energy's grid does), by nested scipy quad.

    points=[u*] alone is not enough: QUADPACK's extrapolation then stops early
    for |v| < 0.05 (5e-8 relative error of the inner integral, 3e-9 of the
    total, measured), so the sqrt(h) layer is pinned by geometric points.
    """
    ustar = s.tangency_points()[0]
    a, b = s.u_range
    mid = np.array([0.5 * (a + ustar), 0.5 * (ustar + b)])
    epsv, pid = s.structure.eps_at(mid), s.compiled.piece_index(mid)
    U, V, H = np.zeros(1), np.zeros(1), np.full(1, h)
    c1, c2 = 2 * (1 + NU), 2 * (1 - NU)

    def dens(x: float, k: int) -> float:
        U[0] = x
        o = s.kernels("bending", s.param_values, U, V, H, epsv[k : k + 1], pid=pid[k : k + 1])
        return c1 * o[0, 0] + c2 * o[0, 1]

    d = math.sqrt(h) * 2.0 ** np.arange(-12, 12)
    left = [float(x) for x in ustar - d if x > a]
    right = [float(x) for x in ustar + d if x < b]

    def inner(y: float) -> float:
        V[0] = y
        qa = integrate.quad(dens, a, ustar, args=(0,), points=left, epsabs=0, epsrel=epsrel, limit=500)[0]
        qb = integrate.quad(dens, ustar, b, args=(1,), points=right, epsabs=0, epsrel=epsrel, limit=500)[0]
        return qa + qb

    with warnings.catch_warnings():
        warnings.simplefilter("error", integrate.IntegrationWarning)
        return integrate.quad(inner, *s.v_range, epsabs=0, epsrel=epsrel, limit=500)[0]


@pytest.mark.parametrize("hv", [1e-6, 1e-8])
def test_tangent_bending_matches_nested_quad(tangent, hv):
    ref = _nested_quad_reference(tangent, hv)
    E8 = tangent.bending_energy(hv)
    E10, e10 = tangent.bending_energy(hv, rtol=1e-10, return_error=True)
    print(
        f"\ntangent h={hv:.0e}: nested quad {ref:.15e}, rtol=1e-8: {E8:.15e} ({E8 / ref - 1:+.2e}), "
        f"rtol=1e-10: {E10:.15e} ({E10 / ref - 1:+.2e}, estimate {e10 / E10:.1e})"
    )
    assert abs(E8 / ref - 1) < 1e-7
    assert abs(E10 / ref - 1) < 1e-9


# ================================================ 4. h -> h_max (banana)
def test_banana_near_h_max_log_growth_and_bounded_fold(banana):
    ds = 10.0 ** -np.arange(3, 10)
    hs = banana.h_max * (1 - ds)
    E, err = banana.bending_energy(hs, return_error=True)
    F, ferr = banana.fold_energy(hs, return_error=True)
    print("\nbanana: delta, E_b, est/E_b, E_fold, est/E_fold")
    for d, e, ee, f, fe in zip(ds, E, err, F, ferr):
        print(f"  {d:.0e} {e:.12e} {ee / e:.1e} {f:.15e} {fe / f:.1e}")
    assert np.all(np.isfinite(E)) and np.all(np.isfinite(F))
    assert np.all(err <= 1e-8 * E) and np.all(ferr <= 1e-8 * F)
    x = np.log(1 / ds)
    p = np.polyfit(x, E, 1)
    res = E - np.polyval(p, x)
    inc = np.diff(E)  # per decade of delta: tends to slope * ln 10
    print(
        f"  E_b vs log(1/delta): slope {p[0]:.5f}, max residual {np.abs(res).max() / np.ptp(E):.2e} of the range;"
        f" increments per decade {np.array2string(inc, precision=5)}"
    )
    assert p[0] > 0 and np.all(inc > 0)
    assert np.abs(res).max() < 0.02 * np.ptp(E)
    assert abs(inc[-1] / inc[-2] - 1) < 1e-2
    rel = abs(F[-1] / F[3] - 1)
    print(f"  fold energy, delta = 1e-9 vs 1e-6: {rel:.2e} relative")
    assert rel < 1e-3


@pytest.mark.slow
def test_banana_at_h_max_is_infinite_with_a_warning(banana):
    """E_b(h_max) is infinite; at h = h_max V2'^2 - h V1'^2 rounds to -7e-15 at v = +-v0.

    (Before the fix in quadrature.graded_breaks the negative grading target
    made v_breaks loop forever, until MemoryError or the OOM killer; so that
    is checked first in a memory- and time-limited subprocess.)
    """
    code = (
        "import resource; resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30)); "
        "from goursat_sym.runtime.quadrature import graded_breaks; "
        "print(len(graded_breaks(-0.94, 0.94, -7.1e-15, -7.1e-15)))"
    )
    try:
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("graded_breaks with a negative target does not terminate")
    assert run.returncode == 0, run.stderr[-500:]
    assert int(run.stdout) < 200
    with pytest.warns(DivergenceWarning, match=r"h_max.*log\(1/delta\)"):
        assert banana.bending_energy(banana.h_max) == math.inf
    f = banana.fold_energy(banana.h_max)
    assert math.isfinite(f) and f > 0
    assert abs(f / banana.fold_energy(banana.h_max * (1 - 1e-9)) - 1) < 1e-6


# ========================================================== 5. rtol honoured
def _check_rtol(fn, label: str) -> None:
    ref, ref_err = fn(1e-12)
    assert ref_err <= 1e-12 * abs(ref)
    print(f"\n{label}: reference {ref:.15e}")
    for rtol in (1e-4, 1e-6, 1e-8):
        q, e = fn(rtol)
        true = abs(q - ref)
        print(f"  rtol={rtol:.0e}: estimate/|Q| {e / abs(q):.2e}, true/|Q| {true / abs(q):.2e}")
        assert e <= rtol * abs(q)
        assert true <= 10 * e + ref_err
        assert true <= 10 * rtol * abs(q)


def test_rtol_honoured_bending_banana(banana):
    _check_rtol(lambda r: banana.bending_energy(0.1, rtol=r, return_error=True), "banana E_b(0.1)")


def test_rtol_honoured_bending_banana_koiter(banana):
    _check_rtol(
        lambda r: banana.bending_energy(0.1, rtol=r, model="koiter", return_error=True), "banana E_b(0.1), koiter"
    )


def test_rtol_honoured_bending_tangent(tangent):
    _check_rtol(lambda r: tangent.bending_energy(1e-6, rtol=r, return_error=True), "tangent E_b(1e-6)")


@pytest.mark.parametrize("frac", [0.1, 1 - 1e-6])
def test_rtol_honoured_fold(fold_u3, frac):
    hv = 0.1 if frac == 0.1 else fold_u3.h_max * frac
    _check_rtol(lambda r: fold_u3.fold_energy(hv, rtol=r, return_error=True), f"fold_u3 E_fold({hv:.6g})")


# ============================================================ 6. bad input
def _expect(exc_type, call):
    with pytest.raises(exc_type) as info:
        call()
    msg = str(info.value)
    assert "expected" in msg and "got" in msg, msg


@pytest.mark.parametrize(
    "kw",
    [
        dict(nu=0.6),
        dict(nu=-1.0),
        dict(nu=float("nan")),
        dict(nu="0.3"),
        dict(B=0.0),
        dict(B=-1.0),
        dict(rtol=1e-15),
        dict(rtol=0.5),
        dict(model="x"),
    ],
)
def test_bad_bending_arguments(banana, kw):
    _expect(EnergyError, lambda: banana.bending_energy(0.1, **kw))
    _expect(EnergyError, lambda: banana.total_energy(0.1, **kw))


@pytest.mark.parametrize("kw", [dict(sigma=0.0), dict(sigma=-1.0), dict(B=0.0), dict(rtol=1e-15), dict(rtol=0.5)])
def test_bad_fold_arguments(banana, kw):
    _expect(EnergyError, lambda: banana.fold_energy(0.1, **kw))
    _expect(EnergyError, lambda: banana.total_energy(0.1, **kw))


@pytest.mark.parametrize("hv", [-1e-3, "above", float("nan"), float("inf"), -float("inf")])
@pytest.mark.parametrize("which", ["bending_energy", "fold_energy", "total_energy"])
def test_bad_h(banana, hv, which):
    if hv == "above":
        hv = banana.h_max * (1 + 1e-9)
    fn = getattr(banana, which)
    _expect(DeformationError, lambda: fn(hv))
    _expect(DeformationError, lambda: fn(np.array([0.1, hv])))


def test_zero_shape_and_finite(banana, plain):
    for s in (banana, plain):
        for fn in (s.bending_energy, s.fold_energy, s.total_energy):
            e0 = fn(0.0)
            assert e0 == 0.0 and isinstance(e0, float)
    rng = np.random.default_rng(7)
    hs = banana.h_max * rng.uniform(0, 1, size=(2, 3))
    hs[0, 0], hs[1, 2] = 1e-12, banana.h_max * (1 - 1e-9)
    hs[0, 1] = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no AccuracyWarning, no RuntimeWarning from NaN arithmetic
        for fn in (banana.bending_energy, banana.fold_energy, banana.total_energy):
            E, err = fn(hs, return_error=True)
            assert E.shape == hs.shape and err.shape == hs.shape
            assert np.all(np.isfinite(E)) and np.all(np.isfinite(err))
            assert E[0, 1] == 0.0 and np.all(E[hs > 0] > 0)
        per = banana.fold_energy(hs, per_fold=True)
        assert per.shape == hs.shape + (len(banana.folds),) and np.all(np.isfinite(per))


def test_banana_very_close_to_h_max_typed_error_or_value(banana):
    """delta = 1e-12: V2'^2 - h V1'^2 at v = +-v0 is ~3.5e-11 with ~7e-15 rounding, so the density next
    to the ends carries ~2e-4 relative noise (2e-6 at delta = 1e-10, where the estimate stalls at
    ~1.2e-8 relative, measured).  rtol=1e-8 then ends in the node budget: an AccuracyWarning with the
    estimate reached (not NaN); rtol=1e-6 converges and continues the log growth."""
    from goursat_sym import AccuracyWarning

    hv = banana.h_max * (1 - 1e-12)
    with pytest.warns(AccuracyWarning, match="not reached"):
        e, err = banana.bending_energy(hv, return_error=True)
    assert math.isfinite(e) and 1e-8 * e < err < 1e-5 * e
    e6, err6 = banana.bending_energy(hv, rtol=1e-6, return_error=True)
    e9 = banana.bending_energy(banana.h_max * (1 - 1e-9), rtol=1e-6)
    print(f"\nbanana delta=1e-12, rtol=1e-6: E_b = {e6:.10g} (estimate {err6 / e6:.1e}); E_b(1e-9) = {e9:.10g}")
    assert err6 <= 1e-6 * e6
    assert 2.5 * 9.0 < e6 - e9 < 3.5 * 9.6  # three more decades at ~9.4 per decade


@pytest.mark.parametrize("delta", [1e-3, 1e-6, 1e-9, 1e-14, 0.0])
def test_height_up_to_h_max_against_mpmath(delta: float) -> None:
    """z(v, h) = V2(0) + int_0^v sqrt(V2'^2 - h V1'^2) has square-root end points at h = h_max: rounding floors
    the Chebyshev tails there, and the integrator must still converge (it used to give up after 2e5 panels)."""
    import mpmath as mp

    s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1))
    h = s.h_max * (1 - delta)
    vs = np.array([-1.0, -0.3, 0.5, 1.0])
    got = s.z(vs, h)
    with mp.workdps(30):
        hh = mp.mpf(h)
        want = [mp.quad(lambda x: mp.sqrt(max(4 * mp.cos(x) ** 2 - hh * mp.sin(x) ** 2, 0)), [0, float(x)]) for x in vs]
    assert np.max(np.abs(got - np.array([float(w) for w in want]))) < 1e-14
    assert np.isfinite(s.points(np.array([0.3, 1.7]), np.array([1.0, -1.0]), h)).all()
