"""Invariants of the Goursat deformation, checked numerically on the conftest surfaces.

1. K(u, v, h) = K(u, v, 0) (theorema egregium), k1 >= k2, H = (k1 + k2)/2, K = k1 k2.
2. The generated kernels equal ``sympy.lambdify`` of expressions derived here,
   independently of :mod:`goursat_sym.codegen` (no jets, no tau, no CSE).
3. The rest state h = 0 with U3 = 0 and eps = sign(w) is V1 (U1, U2, 0) + (0, 0, V2).
4. Meshes at h and at 0 have equal edge lengths up to O(edge^2) (relative).
5. theta(u, 0) is exact (polar angle / quadrature of eps |w| / P).
6. theta(u, h) is continuous across folds, junctions and tangency points, and
   tends to theta(u, 0) as h -> 0.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from goursat_sym.model.families import banana_surface
from goursat_sym.model.families.banana import banana_arcs
from goursat_sym.symbolic import derive
from goursat_sym.symbolic.symbols import eps, h, u, v

SEED = 20240607
BANANA = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
H_FRACTIONS = (0.1, 0.5, 0.9)


# --------------------------------------------------------------------------- helpers
def _subs_params(s, expr: sp.Expr) -> sp.Expr:
    return sp.sympify(expr).xreplace({sp.Symbol(k, real=True): sp.Float(x) for k, x in s.params.items()})


def _piece_of(s, uu: np.ndarray) -> np.ndarray:
    return np.searchsorted(np.asarray(s.junctions, dtype=float), uu, side="right")


def _eps_of(s, uu: np.ndarray) -> np.ndarray:
    """+1 on the first panel, flipping at every fold (points on a fold belong to the panel after it)."""
    return (-1.0) ** np.searchsorted(np.asarray(s.folds, dtype=float), uu, side="right")


def _sample(s, n: int, seed: int, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Seeded random (u, v); u at least ``margin`` away from every breakpoint (folds, junctions, zeros of w)."""
    rng = np.random.default_rng(seed)
    uu = rng.uniform(*s.u_range, 4 * n)
    if margin > 0:
        br = s.structure.breaks
        uu = uu[np.min(np.abs(uu[:, None] - br[None, :]), axis=1) > margin]
    uu = uu[:n]
    assert uu.size == n
    return uu, rng.uniform(*s.v_range, n)


def _rate_bound(s) -> float:
    """max |U'| / |U| over the profile: bounds |theta_u(u, h)| = sqrt(w^2 + h |U'|^2) / (|U|^2 + h) for all h."""
    out = 0.0
    for p in s.pieces:
        U1, U2 = _subs_params(s, p.U1), _subs_params(s, p.U2)
        fn = sp.lambdify(u, sp.sqrt((sp.diff(U1, u) ** 2 + sp.diff(U2, u) ** 2) / (U1**2 + U2**2)), modules="numpy")
        x = np.linspace(*p.u_range, 4001)
        out = max(out, float(np.max(np.broadcast_to(fn(x), x.shape))))
    return out


# ------------------------------------------------------------- 1. theorema egregium
@pytest.mark.parametrize("name", ["fold_u3", "tangent", "banana"])
def test_gaussian_curvature_is_invariant(request, name):
    s = request.getfixturevalue(name)
    uu, vv = _sample(s, 400, SEED)
    c0 = s.curvatures(uu, vv, 0.0)
    assert np.all(np.abs(c0.K) > 0)
    for fr in (0.0, *H_FRACTIONS):
        c = s.curvatures(uu, vv, fr * s.h_max)
        dK = np.max(np.abs(c.K - c0.K) / np.abs(c0.K))
        assert dK < 1e-12, f"{name}: K(h={fr} h_max) differs from K(0) by {dK:.3g} (relative)"
        kmax = np.maximum(np.abs(c.k1), np.abs(c.k2))
        assert np.all(c.k1 >= c.k2), f"{name}: k1 < k2 at h={fr} h_max"
        dH = np.max(np.abs(c.H - 0.5 * (c.k1 + c.k2)) / kmax)
        assert dH < 1e-12, f"{name}: H != (k1 + k2)/2 by {dH:.3g} at h={fr} h_max"
        # k1 k2 = H^2 - (H^2 - K) loses eps H^2, hence the scale k_max^2.
        dP = np.max(np.abs(c.K - c.k1 * c.k2) / kmax**2)
        assert dP < 1e-12, f"{name}: K != k1 k2 by {dP:.3g} at h={fr} h_max"


# --------------------------------------------- 2. kernels vs independent lambdify
def _reference_forms(s, piece, sign: int, rest: bool):
    """lambdify (u, v, h) -> E, F, G, L, M, N from derive_geometry on the surface's own expressions.

    eps is substituted by ``sign``; the rest state is the plain h = 0
    substitution of the deformed expressions (sqrt(w^2) -> |w|), not the
    tau form the kernels use.
    """
    prof = derive.Profile(*(_subs_params(s, e) for e in (piece.U1, piece.U2, piece.U3, s.V1, s.V2)))
    g = derive.derive_geometry(prof, derive.deformed_inputs(prof))
    W = sp.sqrt(g.W2)
    exprs = [g.E, g.F, g.G, g.det_uu / W, g.det_uv / W, g.det_vv / W]
    exprs = [e.subs(eps, sign) for e in exprs]
    if rest:
        exprs = [e.subs(h, 0) for e in exprs]
    return sp.lambdify((u, v, h), exprs, modules="numpy")


def _reference_curvatures(E, F, G, L, M, N):
    W2 = E * G - F**2
    K = (L * N - M**2) / W2
    H = (L * G - 2 * M * F + N * E) / (2 * W2)
    sq = np.sqrt(np.maximum(H**2 - K, 0.0))
    return K, H, H + sq, H - sq


@pytest.mark.parametrize("rest", [False, True], ids=["h>0", "h=0"])
@pytest.mark.parametrize("name", ["fold_u3", "tangent", "banana"])
def test_kernels_equal_lambdify(request, name, rest):
    s = request.getfixturevalue(name)
    # away from w = 0, where L and N vanish and both sides lose digits to cancellation
    uu, vv = _sample(s, 300, SEED + 1, margin=0.02)
    hv = 0.0 if rest else 0.7 * s.h_max
    pid, sg = _piece_of(s, uu), _eps_of(s, uu)
    ref = np.empty((6, uu.size))
    for k in np.unique(pid):
        for e in np.unique(sg[pid == k]):
            m = (pid == k) & (sg == e)
            fn = _reference_forms(s, s.pieces[k], int(e), rest)
            ref[:, m] = [np.broadcast_to(np.asarray(x, dtype=float), uu[m].shape) for x in fn(uu[m], vv[m], hv)]
    E, F, G, L, M, N = ref
    got_E, got_F, got_G = s.first_form(uu, vv)
    got_L, got_M, got_N = s.second_form(uu, vv, hv)
    got = s.curvatures(uu, vv, hv)
    K, H, k1, k2 = _reference_curvatures(E, F, G, L, M, N)
    kmax = np.maximum(np.abs(k1), np.abs(k2))
    checks = {
        "E": np.abs(got_E - E) / E,
        "G": np.abs(got_G - G) / G,
        "F": np.abs(got_F - F) / np.sqrt(E * G),
        "L": np.abs(got_L - L) / np.abs(L),
        "N": np.abs(got_N - N) / np.abs(N),
        "M": (np.abs(got_M) + np.abs(M)) / (np.abs(L) + np.abs(N)),
        "K": np.abs(got.K - K) / np.abs(K),
        "H": np.abs(got.H - H) / kmax,
        "k1": np.abs(got.k1 - k1) / kmax,
        "k2": np.abs(got.k2 - k2) / kmax,
    }
    for q, err in checks.items():
        i = int(np.argmax(err))
        assert err[i] < 1e-12, (
            f"{name} h={hv}: kernel {q} differs from lambdify by {err[i]:.3g} at u={uu[i]!r}, v={vv[i]!r}"
        )


# ------------------------------------------------------------------- 3. rest state
def test_rest_state_plain(plain):
    assert np.all(plain.structure.tau == 1.0) and np.all(plain.structure.eps == 1.0)
    uu, vv = _sample(plain, 500, SEED + 2)
    uu = np.concatenate([uu, plain.u_range])
    vv = np.concatenate([vv, plain.v_range])
    got = plain.points(uu, vv, 0.0)
    ref = np.stack([np.cos(vv) * (2 + np.cos(uu)), np.cos(vv) * np.sin(uu), 2 * np.sin(vv)], axis=1)
    err = np.max(np.linalg.norm(got - ref, axis=1) / np.linalg.norm(ref, axis=1))
    assert err < 1e-13, f"plain rest state differs from V1 (U1, U2, 0) + (0, 0, V2) by {err:.3g}"


def _banana_profile(s, uu: np.ndarray) -> np.ndarray:
    """(U1, U2) of the three arcs, lambdified from families.banana.banana_arcs (not from the kernels)."""
    fs = [sp.lambdify(u, [_subs_params(s, x), _subs_params(s, y)], modules="numpy") for x, y in banana_arcs()]
    pid = _piece_of(s, uu)
    out = np.empty((uu.size, 2))
    for k in np.unique(pid):
        m = pid == k
        out[m] = np.column_stack([np.broadcast_to(np.asarray(c, dtype=float), uu[m].shape) for c in fs[k](uu[m])])
    return out


def test_rest_state_banana(banana):
    """The fixture's fold sits at the only sign change of w, so eps = sign(w) everywhere."""
    st = banana.structure
    assert np.all(st.tau == 1.0), "banana fixture: expected eps = sign(w) on every interval"
    c, d = banana.params["c"], banana.params["d"]
    uu, vv = _sample(banana, 400, SEED + 3)
    uu = np.concatenate([uu, st.breaks])
    # the z = 0 trace (v = 0) is c times the three-arc profile
    U = _banana_profile(banana, uu)
    trace = banana.points(uu, 0.0, 0.0)
    ref = np.column_stack([c * U, np.zeros(uu.size)])
    err = np.max(np.linalg.norm(trace - ref, axis=1) / np.linalg.norm(ref, axis=1))
    assert err < 1e-13, f"banana z=0 trace differs from the three-arc profile by {err:.3g}"
    vv = np.concatenate([vv, np.linspace(*banana.v_range, st.breaks.size)])
    ref = np.column_stack([c * np.cos(vv)[:, None] * U, d * np.sin(vv)])
    err = np.max(np.linalg.norm(banana.points(uu, vv, 0.0) - ref, axis=1) / np.linalg.norm(ref, axis=1))
    assert err < 1e-13, f"banana rest state differs from V1 (U1, U2, 0) + (0, 0, V2) by {err:.3g}"


def test_rest_state_banana_folds_at_both_tangency_points():
    """w has a double zero (no sign change) at u_jun1, so a fold there makes eps = -sign(w) after it.

    The rest trace is then the profile up to u_jun1 and its mirror image in
    the radial line through the tangency point beyond it; the mirror of C1r
    is C1 itself, so on [u_jun1, u_jun2] the trace stays on the circle C1.
    """
    s0 = banana_surface(*BANANA)
    t = s0.tangency_points()
    s = banana_surface(*BANANA, folds=t)
    st = s.structure
    np.testing.assert_array_equal(st.eps, [1.0, -1.0, -1.0, 1.0])
    np.testing.assert_array_equal(st.tau, [1.0, -1.0, -1.0, -1.0])
    R1, a1, c = s.params["R1"], s.params["alpha1"], s.params["c"]
    uj1, uj2 = s.junctions
    assert t[0] == pytest.approx(uj1, abs=1e-12)
    uu = np.sort(np.concatenate([np.random.default_rng(SEED + 4).uniform(*s.u_range, 400), st.breaks]))
    U = _banana_profile(s, uu)
    p = s.points(uu, 0.0, 0.0)[:, :2] / c
    ut = _banana_profile(s, np.array([t[0]]))[0]
    nt = ut / np.linalg.norm(ut)
    mirror = 2 * (U @ nt)[:, None] * nt[None, :] - U
    ref = np.where((uu <= t[0])[:, None], U, mirror)
    err = np.max(np.linalg.norm(p - ref, axis=1) / np.linalg.norm(ref, axis=1))
    assert err < 1e-13, f"banana folded at both tangency points: trace differs from the mirrored profile by {err:.3g}"
    m = (uu >= uj1) & (uu <= uj2)
    r = np.hypot(p[m, 0] - R1 / math.cos(a1), p[m, 1])
    assert np.max(np.abs(r - R1)) < 1e-13 * R1


# ------------------------------------------------------------- 4. mesh isometry
#: (9, 17, 33, 65) is pre-asymptotic at the corners v = +-1 (local rates 1.3, 1.55, 1.75 for fold_u3
#: diagonals, fitted slope 1.6); from 33 points on the local rates are 1.75 ... 1.99.
MESH_N = (33, 65, 129, 257)


def _edge_discrepancy(s, hv: float, n: int) -> float:
    X0, tri = s.mesh(0.0, n, n)
    X1, tri1 = s.mesh(hv, n, n)
    np.testing.assert_array_equal(tri, tri1)
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    l0 = np.linalg.norm(X0[e[:, 0]] - X0[e[:, 1]], axis=1)
    l1 = np.linalg.norm(X1[e[:, 0]] - X1[e[:, 1]], axis=1)
    return float(np.max(np.abs(l1 - l0) / l0))


@pytest.mark.parametrize("name", ["plain", "fold_u3"])
def test_mesh_edge_lengths_second_order(request, name):
    s = request.getfixturevalue(name)
    a, b = s.u_range
    for n in MESH_N:  # folds on grid lines: no edge crosses a crease
        for f in s.folds:
            k = (n - 1) * (f - a) / (b - a)
            assert abs(k - round(k)) < 1e-9
    errs = np.array([_edge_discrepancy(s, 0.5 * s.h_max, n) for n in MESH_N])
    slope = np.polyfit(np.log(1.0 / np.array(MESH_N)), np.log(errs), 1)[0]
    assert abs(slope - 2.0) < 0.25, f"{name}: edge-length discrepancy {errs} falls at rate {slope:.3f}, expected 2"
    assert np.all(np.diff(errs) < 0) and errs[-1] < 1e-4


# -------------------------------------------------------------------- 5. theta(u, 0)
def test_rest_theta_plain(plain):
    uu = np.linspace(*plain.u_range, 401)
    ref = np.unwrap(np.arctan2(np.sin(uu), 2 + np.cos(uu)))
    err = np.max(np.abs(plain.theta(uu, 0.0) - ref))
    assert err < 1e-14, f"plain theta(u, 0) differs from atan2(U2, U1) by {err:.3g}"


def test_rest_theta_tangent(tangent):
    us = math.acos(-2.0 / 3.0)
    assert tangent.tangency_points() == pytest.approx((us,), abs=1e-14)

    def rate(t: float) -> float:  # |w| / P, eps = +1
        U1, U2, d1, d2 = 1.5 + math.cos(t), math.sin(t), -math.sin(t), math.cos(t)
        return abs(U1 * d2 - U2 * d1) / (U1 * U1 + U2 * U2)

    uu = np.concatenate([np.linspace(0.0, 3.0, 31), [us - 1e-6, us, us + 1e-6]])
    ref = np.array(
        [quad(rate, 0.0, x, points=[us] if x > us else None, epsabs=1e-14, epsrel=1e-14, limit=200)[0] for x in uu]
    )
    err = np.max(np.abs(tangent.theta(uu, 0.0) - ref))
    assert err < 1e-12, f"tangent theta(u, 0) differs from int |w|/P by {err:.3g}"


# ------------------------------------------------------------- 6. theta(u, h)
@pytest.mark.parametrize("name", ["fold_u3", "tangent", "banana"])
def test_theta_continuous_at_breakpoints(request, name):
    s = request.getfixturevalue(name)
    br = s.structure.breaks[1:-1]
    assert br.size, name
    B = _rate_bound(s)
    delta = 1e-9
    for fr in (0.0, 1e-8, 0.3, 0.9):
        for ub in br:
            th = s.theta(np.array([ub - delta, ub, ub + delta]), fr * s.h_max)
            jump = np.abs(np.diff(th))
            assert np.all(jump <= 1.01 * B * delta + 1e-14), (
                f"{name}: theta(u, {fr} h_max) jumps by {jump} across u={ub!r} (|theta_u| <= {B:.3g})"
            )


@pytest.mark.parametrize("name", ["fold_u3", "tangent", "banana"])
def test_theta_tends_to_rest(request, name):
    s = request.getfixturevalue(name)
    uu = np.sort(np.concatenate([np.linspace(*s.u_range, 301), s.structure.breaks]))
    t0 = s.theta(uu, 0.0)
    diffs = [float(np.max(np.abs(s.theta(uu, hv) - t0))) for hv in (1e-12, 1e-8, 1e-4)]
    assert diffs[0] < 1e-5, f"{name}: |theta(u, 1e-12) - theta(u, 0)| = {diffs[0]:.3g}"
    assert diffs[0] < diffs[1] < diffs[2], f"{name}: theta(u, h) - theta(u, 0) does not shrink with h: {diffs}"


@pytest.mark.parametrize("name", ["fold_u3", "tangent", "banana"])
def test_theta_at_one_point_is_theta_bit_for_bit(request, name):
    """``shape.theta_at`` (the root finders' scalar path) gives what ``theta`` gives at that one point.

    At h = 0 also what ``theta`` gives on a whole array; at h > 0 the Chebyshev sums of an array may
    differ in the last bits from those of one point (NumPy's einsum), so the reference is the scalar call.
    """
    s = request.getfixturevalue(name)
    rng = np.random.default_rng(3)
    uu = np.concatenate([rng.uniform(*s.u_range, 40), s.structure.breaks])
    assert np.array_equal([s.shape.theta_at(x, 0.0) for x in uu], s.theta(uu, 0.0))
    for hv in (0.0, 1e-12, 0.3 * s.h_max, s.h_max):
        ref = [float(s.theta(x, hv)) for x in uu]
        assert [s.shape.theta_at(x, hv) for x in uu] == ref, (name, hv)


@pytest.mark.parametrize("hv", [1e-12, 1e-6, 0.5])
def test_theta_tangent_against_mpmath(tangent, hv):
    """theta(u, h) = int_0^u sqrt(w^2 + h |U'|^2) / (|U|^2 + h), split at the sqrt(h) layer around u*.

    Small h used to fail: the adaptive quadrature compared D's Chebyshev
    tail with max |D| ~ sqrt(h), below the rounding floor of w near u*.
    """
    p = tangent.pieces[0]
    U1, U2 = p.U1, p.U2
    w = U1 * sp.diff(U2, u) - U2 * sp.diff(U1, u)
    c2 = sp.diff(U1, u) ** 2 + sp.diff(U2, u) ** 2
    rate = sp.lambdify(u, sp.sqrt(w**2 + hv * c2) / (U1**2 + U2**2 + hv), modules="mpmath")
    with mpmath.workdps(30):
        us = mpmath.acos(mpmath.mpf(-2) / 3)
        lay = mpmath.sqrt(mpmath.mpf(hv))
        cuts = [us + k * lay for k in (-100, -10, -1, 0, 1, 10, 100)]
        uu = [0.5, 2.2, float(us) - 1e-4, float(us), float(us) + 1e-4, 2.5, 3.0]
        ref = []
        for x in uu:
            pts = [mpmath.mpf(0)] + [c for c in cuts if 0 < c < x] + [mpmath.mpf(x)]
            ref.append(float(mpmath.quad(rate, pts)))
    err = np.max(np.abs(tangent.theta(np.array(uu), hv) - np.array(ref)))
    assert err < 1e-13, f"tangent theta(u, {hv}) differs from the mpmath integral by {err:.3g}"


def test_flipped_eps_mirrors_the_shell(fold_u3):
    """eps0 = -1 flips every eps: theta -> 2 theta(u0) - theta (here theta(u0) = 0, so y -> -y), same energies."""
    f = fold_u3.flipped()
    assert f.eps0 == -1 and f.flipped().eps0 == 1
    uu, vv = np.linspace(*fold_u3.u_range, 7), np.linspace(*fold_u3.v_range, 7)
    for hv in (0.0, 0.3 * fold_u3.h_max):
        p, q = fold_u3.points(uu, vv, hv), f.points(uu, vv, hv)
        np.testing.assert_allclose(q, p * np.array([1.0, -1.0, 1.0]), rtol=0, atol=1e-14)
    hv = 0.3 * fold_u3.h_max
    assert f.bending_energy(hv) == pytest.approx(fold_u3.bending_energy(hv), rel=1e-12)
    assert f.fold_energy(hv) == pytest.approx(fold_u3.fold_energy(hv), rel=1e-12)


def test_curvatures_unpack_like_a_tuple(fold_u3) -> None:
    s = fold_u3
    K, H, k1, k2 = s.curvatures(1.5, 0.3, 0.5)
    c = s.curvatures(1.5, 0.3, 0.5)
    assert (K, H, k1, k2) == (c.K, c.H, c.k1, c.k2)
    assert float(k1) >= float(k2) and math.isclose(float(k1 * k2), float(K), rel_tol=1e-12)
