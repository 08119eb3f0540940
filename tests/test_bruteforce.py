"""Brute-force check of points, theta, z and the fundamental forms against mpmath.

The reference :class:`MpSurface` is independent of the package.  From a
surface it reads only the user inputs (the expressions U1, U2, U3, V1, V2,
``u_range``, ``v_range`` and ``folds``) and turns the expressions into mpmath
functions with ``sympy.lambdify(..., "mpmath")``.  It uses none of the
package's derivation, generated kernels, Chebyshev quadrature, profile
structure (eps, tau, tangency points) or meridian code.  At mp.dps = 30 it
codes the definition directly:

    S(u, v, h) = V1(v) f e_r(theta) + int_{u0}^{u} U3 Gamma dt + z(v, h) e_z,
    f = sqrt(U1^2 + U2^2 + h),  Gamma = d(f e_r)/du = f_u e_r + f theta_u e_theta,
    theta(u, h) = atan2(U2(u0), U1(u0)) + int_{u0}^{u} eps sqrt(w^2 + h |U'|^2) / f^2,
    z(v, h) = V2(v_a) + int_{v_a}^{v} sqrt(V2'^2 - h V1'^2),  v_a = 0 clipped to v_range,

with eps = +1 before the first fold and switching sign at each fold.  Every
integral is an ``mp.quad`` split at the folds (and at the zeros of w, found
here with ``mp.findroot``); the U3 integral nests the theta quadrature.

All derivatives S_u, S_v, S_uu, S_uv, S_vv are central finite differences
(``mp.diff`` with an explicit step) of this S, so E, F, G, L, M, N owe nothing
to the package's symbolic derivation: a wrong S_uu or theta_uu (ERRATA items
1-2) would show up as a mismatch in L, and ``test_reference_rejects_errata``
checks that the printed formulas would indeed fail the tolerance.  For the
derivatives S is anchored at the evaluation point (theta and z there from the
full integrals, the U3 integral's constant dropped, which no derivative sees),
so the stencils only integrate over their own width of 2 * STEP; all points
are farther than that from the fold, so each stencil lies in one panel.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import sympy as sp
from mpmath import mp

import goursat_sym as gs

DPS = 30
#: Working precision of the values that enter the finite differences.
FD_DPS = 45
#: Finite-difference step: truncation error ~ (2 STEP)^2 ~ 4e-16 relative, rounding ~ 1e-45 / STEP^2.
STEP = mp.mpf("1e-8")
FORM_RTOL = 1e-8
POINT_RTOL = 1e-12
ANGLE_ATOL = 1e-12
#: Intervals shorter than this (finite-difference stencils) use Gauss-Legendre: 9 nodes instead of ~140.
SHORT = 1e-4

Vec = list  # three mpf components
GL = "gauss-legendre"


@pytest.fixture(autouse=True)
def _mp_precision() -> Iterator[None]:
    with mp.workdps(DPS):
        yield


def _lambdify(expr: sp.Expr, name: str) -> tuple[Callable, Callable]:
    """(g, g') of a user expression of one variable, as mpmath functions."""
    x = sp.Symbol(name)
    e = sp.sympify(expr)
    e = e.xreplace({s: x for s in e.free_symbols if s.name == name})
    assert e.free_symbols <= {x}, f"unexpected symbols in {e}"
    fns = [sp.lambdify(x, sp.diff(e, x, k), "mpmath") for k in range(2)]
    return tuple((lambda t, fn=fn: mp.mpf(1) * fn(t)) for fn in fns)  # type: ignore[return-value]


def _quad(fn: Callable, p: mp.mpf, q: mp.mpf, method: str = "tanh-sinh") -> mp.mpf:
    """mp.quad on [p, q] (Gauss-Legendre on stencil-sized intervals), with its error estimate checked."""
    if abs(q - p) < SHORT:
        method = "gauss-legendre"
    val, err = mp.quad(fn, [p, q], method=method, error=True)
    assert err < 1e6 * mp.eps * max(1, abs(val)), f"mp.quad did not converge on [{p}, {q}]: error {err}"
    return val


def _dot(a: Vec, b: Vec) -> mp.mpf:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Vec, b: Vec) -> Vec:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


class MpSurface:
    """S(u, v, h) coded from the definition in mpmath (see the module docstring)."""

    def __init__(self, s: gs.GoursatSurface) -> None:
        assert len(s.pieces) == 1 and not s.params, "the reference handles one smooth piece without parameters"
        self.U1, self.dU1 = _lambdify(s.U1, "u")
        self.U2, self.dU2 = _lambdify(s.U2, "u")
        self.U3, self.dU3 = _lambdify(s.U3, "u")
        self.has_u3 = sp.sympify(s.U3) != 0
        self.V1, self.dV1 = _lambdify(s.V1, "v")
        self.V2, self.dV2 = _lambdify(s.V2, "v")
        self.u0, self.u1 = (mp.mpf(x) for x in s.u_range)
        a, b = s.v_range
        self.va = mp.mpf(min(max(0.0, a), b))
        self.folds = [mp.mpf(x) for x in s.folds]
        self.theta0 = mp.atan2(self.U2(self.u0), self.U1(self.u0))
        self.tangency = self._zeros_of_w()
        self.cuts = sorted(set(self.folds) | set(self.tangency))
        self._i3_cache: dict[tuple[mp.mpf, mp.mpf], Vec] = {}
        self._fd_cache: dict[tuple[float, float, float], dict[str, Vec]] = {}

    # ------------------------------------------------------------- profile
    def w(self, t: mp.mpf) -> mp.mpf:
        return self.U1(t) * self.dU2(t) - self.U2(t) * self.dU1(t)

    def _zeros_of_w(self) -> list[mp.mpf]:
        grid = mp.linspace(self.u0, self.u1, 401)
        vals = [self.w(t) for t in grid]
        zeros = []
        for p, q, wp, wq in zip(grid, grid[1:], vals, vals[1:]):
            if wp == 0:
                zeros.append(p)
            elif wp * wq < 0:
                zeros.append(mp.findroot(self.w, (p, q), solver="anderson"))
        return [x for x in zeros if self.u0 < x < self.u1]

    def eps(self, t: mp.mpf) -> int:
        """+1 before the first fold, sign switching at each fold (t not on a fold)."""
        return (-1) ** sum(1 for x in self.folds if x < t)

    def theta_u(self, t: mp.mpf, h: mp.mpf, e: int) -> mp.mpf:
        U1, U2, d1, d2 = self.U1(t), self.U2(t), self.dU1(t), self.dU2(t)
        w = U1 * d2 - U2 * d1
        return e * mp.sqrt(w**2 + h * (d1**2 + d2**2)) / (U1**2 + U2**2 + h)

    def f(self, t: mp.mpf, h: mp.mpf) -> mp.mpf:
        return mp.sqrt(self.U1(t) ** 2 + self.U2(t) ** 2 + h)

    def gamma(self, t: mp.mpf, h: mp.mpf, e: int, th: mp.mpf) -> Vec:
        """Gamma = d(f e_r)/du = f_u e_r + f theta_u e_theta (Cartesian x, y)."""
        f = self.f(t, h)
        f_u = (self.U1(t) * self.dU1(t) + self.U2(t) * self.dU2(t)) / f
        ft = f * self.theta_u(t, h, e)
        c, s = mp.cos(th), mp.sin(th)
        return [f_u * c - ft * s, f_u * s + ft * c]

    def _walk(self, a: mp.mpf, b: mp.mpf) -> list[tuple[mp.mpf, mp.mpf, int]]:
        """Sub-intervals (p, q, eps) from a to b (either direction), split at folds and zeros of w."""
        inner = [c for c in self.cuts if min(a, b) < c < max(a, b)]
        pts = [a, *(inner if b > a else inner[::-1]), b]
        return [(p, q, self.eps((p + q) / 2)) for p, q in zip(pts, pts[1:]) if p != q]

    # ----------------------------------------------------------- integrals
    def theta(self, u: mp.mpf, h: mp.mpf, anchor: tuple[mp.mpf, mp.mpf] | None = None) -> mp.mpf:
        a, th = anchor if anchor is not None else (self.u0, self.theta0)
        for p, q, e in self._walk(a, u):
            th += _quad(lambda t, e=e: self.theta_u(t, h, e), p, q)
        return th

    def u3_integral(self, u: mp.mpf, h: mp.mpf, anchor: tuple[mp.mpf, mp.mpf, Vec] | None = None) -> Vec:
        """int U3 Gamma dt (x, y) from the anchor (u_a, theta(u_a), I(u_a)) to u; nested quadrature.

        Gauss-Legendre at both levels (the integrands are analytic on each panel): ~50 x 50 nodes per
        panel instead of ~140 x 140 with tanh-sinh.
        """
        a, th, acc = anchor if anchor is not None else (self.u0, self.theta0, [mp.mpf(0), mp.mpf(0)])
        acc = list(acc)
        for p, q, e in self._walk(a, u):
            memo: dict[mp.mpf, Vec] = {}

            def integrand(t: mp.mpf, th_p: mp.mpf = th, p: mp.mpf = p, e: int = e, memo: dict = memo) -> Vec:
                if t not in memo:
                    th_t = th_p + _quad(lambda x: self.theta_u(x, h, e), p, t, GL)
                    memo[t] = [self.U3(t) * g for g in self.gamma(t, h, e, th_t)]
                return memo[t]

            for i in range(2):
                acc[i] += _quad(lambda t, i=i, g=integrand: g(t)[i], p, q, GL)
            th += _quad(lambda t, e=e: self.theta_u(t, h, e), p, q)
        return acc

    def z(self, v: mp.mpf, h: mp.mpf, anchor: tuple[mp.mpf, mp.mpf] | None = None) -> mp.mpf:
        a, za = anchor if anchor is not None else (self.va, self.V2(self.va))
        return za + _quad(lambda t: mp.sqrt(self.dV2(t) ** 2 - h * self.dV1(t) ** 2), a, v)

    # -------------------------------------------------------------- points
    def point(self, u: mp.mpf, v: mp.mpf, h: mp.mpf, anchor_u=None, anchor_v=None) -> Vec:  # type: ignore[no-untyped-def]
        """S(u, v, h); with anchors, theta, the U3 integral and z are integrated from them."""
        th = self.theta(u, h, None if anchor_u is None else anchor_u[:2])
        r = self.V1(v) * self.f(u, h)
        S = [r * mp.cos(th), r * mp.sin(th), self.z(v, h, anchor_v)]
        if self.has_u3:
            if anchor_u is None:
                key = (u, h)
                if key not in self._i3_cache:
                    self._i3_cache[key] = self.u3_integral(u, h)
                I3 = self._i3_cache[key]
            else:
                I3 = self.u3_integral(u, h, anchor_u)
            S[0] += I3[0]
            S[1] += I3[1]
        return S

    def derivatives(self, u: float, v: float, h: float) -> dict[str, Vec]:
        """S_u, S_v, S_uu, S_uv, S_vv by mp.diff of S (central differences, step STEP)."""
        if (u, v, h) in self._fd_cache:
            return self._fd_cache[(u, v, h)]
        uu, vv, hh = mp.mpf(u), mp.mpf(v), mp.mpf(h)
        with mp.workdps(FD_DPS):
            anchor_u = (uu, self.theta(uu, hh), [mp.mpf(0), mp.mpf(0)])
            anchor_v = (vv, self.z(vv, hh))
        memo: dict[tuple[mp.mpf, mp.mpf], Vec] = {}

        def S(x: mp.mpf, y: mp.mpf) -> Vec:
            if (x, y) not in memo:
                assert not any(abs(x - c) < 10 * STEP for c in self.cuts), "stencil crosses a fold"
                with mp.workdps(FD_DPS):
                    memo[(x, y)] = self.point(x, y, hh, anchor_u, anchor_v)
            return memo[(x, y)]

        out = {}
        for name, order in (("S_u", (1, 0)), ("S_v", (0, 1)), ("S_uu", (2, 0)), ("S_uv", (1, 1)), ("S_vv", (0, 2))):
            out[name] = [mp.diff(lambda x, y, i=i: S(x, y)[i], (uu, vv), order, h=STEP) for i in range(3)]
        self._fd_cache[(u, v, h)] = out
        return out

    def forms(self, u: float, v: float, h: float) -> dict[str, mp.mpf]:
        d = self.derivatives(u, v, h)
        cr = _cross(d["S_u"], d["S_v"])
        W = mp.sqrt(_dot(cr, cr))
        n = [c / W for c in cr]
        out = {
            "E": _dot(d["S_u"], d["S_u"]),
            "F": _dot(d["S_u"], d["S_v"]),
            "G": _dot(d["S_v"], d["S_v"]),
            "L": _dot(d["S_uu"], n),
            "M": _dot(d["S_uv"], n),
            "N": _dot(d["S_vv"], n),
        }
        out["n"] = n  # type: ignore[assignment]
        return out


_REFS: dict[str, MpSurface] = {}


@pytest.fixture
def surf(request: pytest.FixtureRequest) -> tuple[gs.GoursatSurface, MpSurface]:
    """(package surface, mpmath reference) for the fixture named by the parameter."""
    s = request.getfixturevalue(request.param)
    if request.param not in _REFS:
        _REFS[request.param] = MpSurface(s)
    return s, _REFS[request.param]


#: Observed discrepancies, printed at the end of the module (pytest -s).
OBSERVED: dict[str, float] = {}


def _record(name: str, err: float) -> None:
    OBSERVED[name] = max(OBSERVED.get(name, 0.0), err)


@pytest.fixture(scope="module", autouse=True)
def _report() -> Iterator[None]:
    yield
    if OBSERVED:
        print("\nmax discrepancies vs mpmath:", {k: f"{v:.2e}" for k, v in sorted(OBSERVED.items())})


# --------------------------------------------------------------------------
# fundamental forms
# --------------------------------------------------------------------------

# (fixture, u, v, h): both sides of the fold u = 1 of fold_u3, at rest and deformed.
FORM_POINTS = [
    ("fold_u3", 0.6, 0.5, 0.0),
    ("fold_u3", 1.4, -0.7, 0.0),
    ("fold_u3", 0.6, -0.3, 0.2),
    ("fold_u3", 1.4, 0.5, 0.2),
    ("fold_u3", 1.8, 0.9, 1.5),
    ("plain", 0.6, 0.5, 0.0),
    ("plain", 1.4, -0.7, 0.2),
]


@pytest.mark.parametrize(("surf", "u", "v", "h"), FORM_POINTS, indirect=["surf"])
def test_forms_match_finite_differences(surf, u: float, v: float, h: float) -> None:  # type: ignore[no-untyped-def]
    s, ref = surf
    want = ref.forms(u, v, h)
    E, F, G = (float(x) for x in s.first_form(u, v))
    L, M, N = (float(x) for x in s.second_form(u, v, h))
    got = dict(E=E, F=F, G=G, L=L, M=M, N=N)
    scale_1 = math.sqrt(float(want["E"] * want["G"]))  # F may vanish (e.g. at v = 0)
    scale_2 = max(abs(float(want["L"])), abs(float(want["N"])))
    for name in ("E", "F", "G", "L", "M", "N"):
        ref_val = float(want[name])
        if name == "M":
            err = abs(got[name] - ref_val) / scale_2
            assert abs(ref_val) < 1e-12 * scale_2, f"reference M = {ref_val} is not ~ 0"
        elif name == "F":
            err = abs(got[name] - ref_val) / max(abs(ref_val), scale_1)
        else:
            err = abs(got[name] - ref_val) / abs(ref_val)
        _record(name, err)
        assert err < FORM_RTOL, f"{name} at (u, v, h)=({u}, {v}, {h}): package {got[name]!r}, mpmath {ref_val!r}"


@pytest.mark.parametrize(
    ("surf", "u", "v", "h"), [("fold_u3", 0.6, 0.5, 0.0), ("fold_u3", 1.4, 0.5, 0.2)], indirect=["surf"]
)
def test_reference_rejects_errata(surf, u: float, v: float, h: float) -> None:  # type: ignore[no-untyped-def]
    """The printed S_uu (ERRATA 2) and theta_uu (ERRATA 1) give an L far outside FORM_RTOL.

    Both are built from the finite-difference vectors of the reference:
    Gamma = S_u / (V1 + U3), Gamma_u = (S_uu - U3' Gamma) / (V1 + U3);
    item 2 replaces (V1 + U3) Gamma_u by V1 Gamma_u; item 1 adds
    (V1 + U3) f (theta_uu,paper - theta_uu) e_theta to S_uu.
    """
    s, ref = surf
    L_pkg = float(s.second_form(u, v, h)[0])
    uu, vv, hh = mp.mpf(u), mp.mpf(v), mp.mpf(h)
    d = ref.derivatives(u, v, h)
    n = ref.forms(u, v, h)["n"]
    a = ref.V1(vv) + ref.U3(uu)
    gamma = [x / a for x in d["S_u"]]
    gamma_u = [(x - ref.dU3(uu) * g) / a for x, g in zip(d["S_uu"], gamma)]
    S_uu_item2 = [x - ref.U3(uu) * gu for x, gu in zip(d["S_uu"], gamma_u)]
    e = ref.eps(uu)
    th_u, f = ref.theta_u(uu, hh, e), ref.f(uu, hh)
    p = ref.U1(uu) * ref.dU1(uu) + ref.U2(uu) * ref.dU2(uu)
    delta = -th_u * p / f**4 + 2 * th_u * p / f**2  # paper minus correct theta_uu
    th = ref.theta(uu, hh)
    e_theta = [-mp.sin(th), mp.cos(th), mp.mpf(0)]
    S_uu_item1 = [x + a * f * delta * et for x, et in zip(d["S_uu"], e_theta)]
    L_ok = float(_dot(d["S_uu"], n))
    assert abs(L_ok - L_pkg) < FORM_RTOL * abs(L_ok)
    for wrong in (S_uu_item1, S_uu_item2):
        L_wrong = float(_dot(wrong, n))
        assert abs(L_wrong - L_pkg) > 1e3 * FORM_RTOL * abs(L_ok)


# --------------------------------------------------------------------------
# points, theta, z
# --------------------------------------------------------------------------

HMAX = "hmax"  # h = 0.99 * s.h_max, resolved in the test

# Past the fold the mpmath reference nests the theta quadrature in the U3 integral (~1 s a point): the
# three costliest points run in full runs only.
POINTS = [
    ("fold_u3", 0.3, 0.5, 0.0),
    ("fold_u3", 1.6, -0.8, 0.0),
    ("fold_u3", 1.0, 0.2, 0.2),
    pytest.param("fold_u3", 1.7, 0.95, 0.2, marks=pytest.mark.slow),
    pytest.param("fold_u3", 1.9, -0.98, HMAX, marks=pytest.mark.slow),
    pytest.param("fold_u3", 2.0, 1.0, HMAX, marks=pytest.mark.slow),
    ("plain", 1.5, 0.7, 0.2),
    ("plain", 1.9, -0.95, HMAX),
]


def _h(s: gs.GoursatSurface, h: float | str) -> float:
    return 0.99 * s.h_max if h == HMAX else float(h)


@pytest.mark.parametrize(("surf", "u", "v", "h"), POINTS, indirect=["surf"])
def test_points(surf, u: float, v: float, h: float | str) -> None:  # type: ignore[no-untyped-def]
    s, ref = surf
    hh = _h(s, h)
    want = np.array([float(x) for x in ref.point(mp.mpf(u), mp.mpf(v), mp.mpf(hh))])
    got = s.points(u, v, hh)
    assert got.shape == (3,)
    err = float(np.linalg.norm(got - want) / np.linalg.norm(want))
    _record("points", err)
    assert err < POINT_RTOL, f"S({u}, {v}, {hh}): package {got}, mpmath {want}"


THETA_POINTS = (
    [("fold_u3", u, h) for u in (0.0, 0.45, 1.0, 1.3, 2.0) for h in (0.0, 0.2, HMAX)]
    + [("plain", u, h) for u in (0.7, 1.8) for h in (0.0, 0.05)]
    + [
        # tangent: w changes sign at acos(-2/3) ~ 2.3005 (eps = +1 throughout)
        ("tangent", u, h)
        for u in (2.2, 2.30, 2.31, 2.9)
        for h in (0.0, 1e-4, 0.3)
    ]
)


@pytest.mark.parametrize(("surf", "u", "h"), THETA_POINTS, indirect=["surf"])
def test_theta(surf, u: float, h: float | str) -> None:  # type: ignore[no-untyped-def]
    s, ref = surf
    hh = _h(s, h)
    want = float(ref.theta(mp.mpf(u), mp.mpf(hh)))
    got = float(s.theta(u, hh))
    _record("theta", abs(got - want))
    assert abs(got - want) < ANGLE_ATOL, f"theta({u}, {hh}): package {got!r}, mpmath {want!r}"


Z_POINTS = [("fold_u3", v, h) for v in (-1.0, -0.6, 0.0, 0.35, 0.99, 1.0) for h in (0.0, 0.2, 1.0, HMAX)]


@pytest.mark.parametrize(("surf", "v", "h"), Z_POINTS, indirect=["surf"])
def test_z(surf, v: float, h: float | str) -> None:  # type: ignore[no-untyped-def]
    s, ref = surf
    hh = _h(s, h)
    want = float(ref.z(mp.mpf(v), mp.mpf(hh)))
    got = float(s.z(v, hh))
    _record("z", abs(got - want))
    assert abs(got - want) < ANGLE_ATOL, f"z({v}, {hh}): package {got!r}, mpmath {want!r}"
