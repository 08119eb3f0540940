"""Independent reference checks of the bending and fold energies.

The references read only the user inputs of a surface (the expressions of
its pieces, V1, V2, the parameter values, ``folds``, the ranges) and use
none of the package's kernels, cancellation-free differences, panels or
quadrature:

* the geometry comes from :func:`goursat_sym.symbolic.derive.derive_geometry` run on
  the explicit expressions with eps = +-1 substituted (eps = +1 before the
  first fold, flipping at each fold), and the rest state from the same
  formulas at h = 0 (so theta_u = eps sqrt(w^2) / P, no tau);
  L, M, N = det / sqrt(W2) with M kept (not assumed 0);
* the densities are the textbook ones, written out here: principal
  curvatures from K, H of the forms at h and at 0 (paper eq. 1.3.10), and
  B [(1 - nu) tr((g^-1 DII)^2) + nu (tr g^-1 DII)^2] W with the full 2 x 2
  matrices (Koiter), both with plain subtractions;
* the fold normals are built in mpmath from S_u^+- = (V1 + U3)(f_u e_r +- f theta_u e_theta)
  and S_v = f V1' e_r + sqrt(V2'^2 - h V1'^2) e_z, lambdified from SymPy
  expressions written here;
* the integrals are ``scipy.integrate.dblquad`` / ``quad``, ``mpmath.quad``
  and an mpmath Gauss-Legendre tensor rule, split at the ends, junctions,
  folds and zeros of w (found here by scanning w with ``brentq``).

Sections: 1. densities at points (kernels vs curvatures / forms vs the
reference, also at h = 1e-10 against 40-digit mpmath); 2. dblquad of the
reference density; 3. mpmath fold and bending energies of ``fold_u3``;
4. the similarity law; 5. Koiter = paper where the principal frame does not
rotate, and not on the banana; 6. the fold energy at a tangent fold.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
import sympy as sp
from mpmath import mp
from scipy import integrate
from scipy.optimize import brentq

import goursat_sym as gs
from goursat_sym.symbolic import derive
from goursat_sym.symbolic.symbols import h, u, v

SIGMA = 2 / math.sqrt(3)
NU = 0.3
#: The similarity factor of section 4.
SCALE = 1.7


# ============================================================== reference
def _subs_params(s: gs.GoursatSurface, expr: sp.Expr) -> sp.Expr:
    return sp.sympify(expr).xreplace({sp.Symbol(k, real=True): sp.Float(x) for k, x in s.params.items()})


def _eps_of(s: gs.GoursatSurface, x: float) -> int:
    """+1 before the first fold, flipping at every fold (a point on a fold belongs to the panel after it)."""
    return 1 - 2 * (int(np.searchsorted(np.asarray(s.folds, dtype=float), x, side="right")) % 2)


def _piece_of(s: gs.GoursatSurface, x: float, side: str = "right") -> int:
    return int(np.searchsorted(np.asarray(s.junctions, dtype=float), x, side=side))


class Reference:
    """Forms at h and at 0 of one surface, derived from its user expressions."""

    def __init__(self, s: gs.GoursatSurface) -> None:
        self.s = s
        self.profiles = [
            derive.Profile(*(_subs_params(s, e) for e in (p.U1, p.U2, p.U3, s.V1, s.V2))) for p in s.pieces
        ]

    @cache  # noqa: B019 - one Reference per session-scoped surface
    def exprs(self, piece: int, sign: int) -> tuple[sp.Expr, ...]:
        """E, F, G, L, M, N, W at h, then the same at h = 0 (eps = sign)."""
        p = self.profiles[piece]
        out: list[sp.Expr] = []
        for hh in (h, sp.Integer(0)):
            g = derive.derive_geometry(p, derive.deformed_inputs(p, hh, sp.Integer(sign)))
            W = sp.sqrt(g.W2)
            out += [g.E, g.F, g.G, g.det_uu / W, g.det_uv / W, g.det_vv / W, W]
        return tuple(out)

    @cache  # noqa: B019
    def fn(self, piece: int, sign: int, modules: str):
        return sp.lambdify((u, v, h), list(self.exprs(piece, sign)), modules=modules, cse=True)

    def forms(self, uu: float, vv: float, hh: float, modules: str = "math") -> list:
        """The 14 forms at a point, piece and eps of the half-open interval containing u."""
        x = float(uu)
        return self.fn(_piece_of(self.s, x), _eps_of(self.s, x), modules)(uu, vv, hh)

    @cache  # noqa: B019
    def breaks(self) -> tuple[float, ...]:
        """Ends, junctions, folds and zeros of w (scan + brentq on the reference w)."""
        s = self.s
        pts = {*s.u_range, *s.junctions, *s.folds}
        for p, pc in zip(self.profiles, s.pieces):
            wf = sp.lambdify(u, p.w, modules="math")
            x = np.linspace(*pc.u_range, 2001)
            w = np.array([wf(t) for t in x])
            for i in np.nonzero(np.sign(w[:-1]) * np.sign(w[1:]) < 0)[0]:
                pts.add(brentq(wf, x[i], x[i + 1], xtol=1e-15))
        out: list[float] = []
        for x in sorted(pts):
            if not out or x - out[-1] > 1e-9:
                out.append(float(x))
        return tuple(out)


def _principal(E, F, G, L, M, N, W, sqrt, clamp):
    W2 = E * G - F * F
    K = (L * N - M * M) / W2
    H = (L * G - 2 * M * F + N * E) / (2 * W2)
    sq = sqrt(clamp(H * H - K))
    return H + sq, H - sq


def paper_density(r, nu: float = NU, sqrt=math.sqrt, clamp=lambda x: max(x, 0.0)):
    """((Dk1)^2 + 2 nu Dk1 Dk2 + (Dk2)^2) W from the 14 forms (plain subtractions)."""
    k1, k2 = _principal(*r[:7], sqrt, clamp)
    k10, k20 = _principal(*r[7:], sqrt, clamp)
    d1, d2 = k1 - k10, k2 - k20
    return (d1 * d1 + 2 * nu * d1 * d2 + d2 * d2) * r[13]


def koiter_density(r, nu: float = NU):
    """[(1 - nu) tr((g^-1 DII)^2) + nu (tr g^-1 DII)^2] W, full 2 x 2 matrices, g from the rest forms."""
    E, F, G, L0, M0, N0, W = r[7:]
    dL, dM, dN = r[3] - L0, r[4] - M0, r[5] - N0
    W2 = E * G - F * F
    a11, a12 = (G * dL - F * dM) / W2, (G * dM - F * dN) / W2
    a21, a22 = (E * dM - F * dL) / W2, (E * dN - F * dM) / W2
    tr = a11 + a22
    return ((1 - nu) * (a11 * a11 + 2 * a12 * a21 + a22 * a22) + nu * tr * tr) * W


def _dblquad_energy(ref: Reference, hh: float, model: str, epsrel: float = 1e-12) -> float:
    """Sum of dblquad over the u intervals between the reference breakpoints."""
    dens = paper_density if model == "paper" else koiter_density
    br = ref.breaks()
    total = 0.0
    for a, b in zip(br[:-1], br[1:]):
        m = 0.5 * (a + b)
        fn = ref.fn(_piece_of(ref.s, m), _eps_of(ref.s, m), "math")
        val, _ = integrate.dblquad(
            lambda vv, uu, fn=fn: dens(fn(uu, vv, hh)), a, b, *ref.s.v_range, epsabs=0.0, epsrel=epsrel
        )
        total += val
    return total


def _kernel_bending(s: gs.GoursatSurface, uu: np.ndarray, vv: np.ndarray, hh: float) -> np.ndarray:
    """The ``bending`` kernel as energy._density calls it (flat driver here): dH2W, ds2W, trA2W, trAsqW."""
    return s.kernels(
        "bending", s.param_values, uu, vv, np.full(uu.size, hh), s.structure.eps_at(uu), pid=s.compiled.piece_index(uu)
    )


def _kernel_densities(s: gs.GoursatSurface, uu: np.ndarray, vv: np.ndarray, hh: float, nu: float = NU):
    out = _kernel_bending(s, uu, vv, hh)
    return 2 * (1 + nu) * out[:, 0] + 2 * (1 - nu) * out[:, 1], (1 - nu) * out[:, 2] + nu * out[:, 3]


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


# =============================================================== fixtures
@pytest.fixture(scope="session")
def refs() -> dict:
    return {}


@pytest.fixture
def ref_of(refs):
    def get(s: gs.GoursatSurface) -> Reference:
        if id(s) not in refs:
            refs[id(s)] = (s, Reference(s))  # keep s alive so that id() stays unique
        return refs[id(s)][1]

    return get


#: Similarity family of section 4: a = 1, c = 1 is fold_u3; U3 is scaled by c.
SCALED = dict(
    U1="a*(2 + cos(u))",
    U2="a*sin(u)",
    U3="c*0.3*u",
    V1="cos(v)",
    V2="a*2*sin(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
    params={"a": 1.0, "c": 1.0},
)


@pytest.fixture(scope="session")
def scaled_family() -> gs.GoursatSurface:
    return gs.GoursatSurface(**SCALED)


@pytest.fixture(scope="session")
def origin_circle() -> gs.GoursatSurface:
    """Profile circle about the origin (f_u = 0, so F = 0; M = 0 always): principal frame = coordinate lines."""
    return gs.GoursatSurface(
        U1="cos(u)",
        U2="sin(u)",
        U3="0.3*u",
        V1="2 + cos(v)",
        V2="sin(v)",
        u_range=(0.0, 2.0),
        v_range=(-1.0, 1.0),
        folds=(1.0,),
    )


# ===================================================== 1. densities at points
def _points(s: gs.GoursatSurface, ref: Reference) -> tuple[np.ndarray, np.ndarray]:
    """u at interior fractions and 1e-3 on both sides of every inner breakpoint, times three v."""
    a, b = s.u_range
    us = [a + f * (b - a) for f in (0.013, 0.31, 0.62, 0.97)]
    for x in ref.breaks()[1:-1]:
        us += [x - 1e-3, x + 1e-3]
    c, d = s.v_range
    vs = [c + 0.03 * (d - c), 0.5 * (c + d) + 0.1, d - 0.2 * (d - c)]
    U, V = np.meshgrid(np.array(us), np.array(vs), indexing="ij")
    return U.ravel(), V.ravel()


@pytest.mark.parametrize("name", ["fold_u3", "plain", "tangent", "banana"])
def test_density_kernel_vs_curvatures_and_forms(request, ref_of, name):
    """Kernel densities = the curvature path, the forms path and the reference, to 1e-10 relative."""
    s = request.getfixturevalue(name)
    ref = ref_of(s)
    uu, vv = _points(s, ref)
    for hh in (0.05 * s.h_max, 0.4 * s.h_max):
        for nu in (NU, -0.5):
            kp, kk = _kernel_densities(s, uu, vv, hh, nu)
            c, c0 = s.curvatures(uu, vv, hh), s.curvatures(uu, vv, 0.0)
            W = s.area_element(uu, vv)
            d1, d2 = c.k1 - c0.k1, c.k2 - c0.k2
            curv_p = (d1**2 + 2 * nu * d1 * d2 + d2**2) * W
            E, F, G = s.first_form(uu, vv)
            L, M, N = s.second_form(uu, vv, hh)
            L0, M0, N0 = s.second_form(uu, vv, 0.0)
            forms_k = koiter_density([E, F, G, L, M, N, W, E, F, G, L0, M0, N0, W], nu)
            ref_p = np.array([paper_density(ref.forms(x, y, hh), nu) for x, y in zip(uu, vv)])
            ref_k = np.array([koiter_density(ref.forms(x, y, hh), nu) for x, y in zip(uu, vv)])
            for label, got, want in (
                ("paper/curvatures", kp, curv_p),
                ("koiter/forms", kk, forms_k),
                ("paper/reference", kp, ref_p),
                ("koiter/reference", kk, ref_k),
            ):
                err = np.abs(got - want) / np.abs(want)
                i = int(np.argmax(err))
                assert err[i] < 1e-10, (
                    f"{name} {label} nu={nu} h={hh:.4g}: density {got[i]!r} vs {want[i]!r} "
                    f"(rel {err[i]:.3g}) at u={uu[i]!r}, v={vv[i]!r}"
                )


@pytest.mark.parametrize("name", ["fold_u3", "tangent", "banana"])
def test_density_small_h_against_mpmath(request, ref_of, name):
    """At h = 1e-10 (and 1e-6) the cancellation-free kernels keep ~all digits; reference: 40-digit mpmath."""
    s = request.getfixturevalue(name)
    ref = ref_of(s)
    uu, vv = _points(s, ref)
    with mp.workdps(40):
        for hh in (1e-10, 1e-6):
            kp, kk = _kernel_densities(s, uu, vv, hh)
            for i, (x, y) in enumerate(zip(uu, vv)):
                r = ref.forms(mp.mpf(x), mp.mpf(y), mp.mpf(hh), modules="mpmath")
                want_p = paper_density(r, mp.mpf(NU), sqrt=mp.sqrt, clamp=lambda t: max(t, 0))
                want_k = koiter_density(r, mp.mpf(NU))
                for label, got, want in (("paper", kp[i], want_p), ("koiter", kk[i], want_k)):
                    err = float(abs(got - want) / abs(want))
                    assert err < 1e-9, f"{name} {label} h={hh}: {got!r} vs {want} (rel {err:.3g}) at u={x!r}, v={y!r}"


# =================================================== 2. dblquad of the reference
@pytest.mark.parametrize("model", ["paper", "koiter"])
def test_plain_bending_against_dblquad(plain, ref_of, model):
    ref = ref_of(plain)
    assert ref.breaks() == plain.u_range  # no fold, no zero of w: one smooth panel
    want = _dblquad_energy(ref, 0.3, model, epsrel=1e-13)
    got = plain.bending_energy(0.3, rtol=1e-10, model=model)
    assert _rel(got, want) < 1e-8, f"plain {model}: {got!r} vs dblquad {want!r}"


# dblquad reports roundoff on fold_u3 (paper, h = 1.2) at the umbilic kinks; the agreement is 2e-12.
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
# The paper-model dblquads of banana and fold_u3 take ~3 s each: full runs only.
@pytest.mark.parametrize(
    ("name", "hh", "model"),
    [
        ("tangent", 0.1, "paper"),
        pytest.param("banana", 0.1, "paper", marks=pytest.mark.slow),
        pytest.param("fold_u3", 1.2, "paper", marks=pytest.mark.slow),
        ("tangent", 0.1, "koiter"),
        ("banana", 0.1, "koiter"),
        ("fold_u3", 1.2, "koiter"),
    ],
)
def test_piecewise_bending_against_dblquad(request, ref_of, name, hh, model):
    """Tangency points, junctions and folds: dblquad split at the reference breakpoints.

    The paper density has kinks at umbilics (k1 = k2 crossings), which cost
    dblquad digits: measured 4e-12 (tangent, banana) and 2e-12 (fold_u3) relative
    for the paper model, <= 1e-14 for Koiter; hence 1e-9.
    """
    s = request.getfixturevalue(name)
    want = _dblquad_energy(ref_of(s), hh, model, epsrel=1e-11)
    got = s.bending_energy(hh, rtol=1e-12, model=model)
    assert _rel(got, want) < 1e-9, f"{name} {model} h={hh}: {got!r} vs dblquad {want!r}"


# ============================================================ 3. mpmath (fold_u3)
class MpFold:
    """Fold i of a surface in mpmath: the one-sided normals from S_u^+- and S_v (moving frame)."""

    def __init__(self, s: gs.GoursatSurface, i: int) -> None:
        self.s, self.uf = s, s.folds[i]
        self.sides = []
        for side in ("left", "right"):
            pc = s.pieces[_piece_of(s, self.uf, side)]
            U1, U2, U3, V1, V2 = (_subs_params(s, e) for e in (pc.U1, pc.U2, pc.U3, s.V1, s.V2))
            P = U1**2 + U2**2
            w = U1 * sp.diff(U2, u) - U2 * sp.diff(U1, u)
            c2 = sp.diff(U1, u) ** 2 + sp.diff(U2, u) ** 2
            f = sp.sqrt(P + h)
            dV1, dV2 = sp.diff(V1, v), sp.diff(V2, v)
            exprs = [
                V1 + U3,
                sp.diff(f, u),
                f * sp.sqrt(w**2 + h * c2) / f**2,
                f * dV1,
                sp.sqrt(dV2**2 - h * dV1**2),
                sp.sqrt(P * dV1**2 + dV2**2),
            ]
            self.sides.append(sp.lambdify((u, v, h), exprs, modules="mpmath"))
        # eps on each side: sign of the panel just before / after the fold
        self.eps = (-_eps_of(s, self.uf), _eps_of(s, self.uf))

    @staticmethod
    def _unit_normal(A, fu, ft, b1, b3, sign):
        su = (A * fu, sign * A * ft, 0)
        sv = (b1, 0, b3)
        n = (su[1] * sv[2] - su[2] * sv[1], su[2] * sv[0] - su[0] * sv[2], su[0] * sv[1] - su[1] * sv[0])
        r = mp.sqrt(sum(x * x for x in n))
        return [x / r for x in n]

    def half_cos(self, vv, hh):
        """cos(alpha/2) = |n- + n+| / 2, and sqrt(G)."""
        uf = mp.mpf(self.uf)
        ns = []
        for fn, sg in zip(self.sides, self.eps):
            A, fu, ft, b1, b3, sqG = fn(uf, vv, hh)
            ns.append(self._unit_normal(A, fu, ft, b1, b3, sg))
        return mp.sqrt(sum((a + b) ** 2 for a, b in zip(*ns))) / 2, sqG

    def energy(self, hh: float, sigma=None, B: float = 1.0):
        """B sigma/2 int (cos(alpha/2) - cos(alpha_0/2))^2 sqrt(G) dv; quad on the integrand / h^2
        (mp.quad's stopping test is absolute, so unscaled integrands ~ h^2 stop too early)."""
        sigma = 2 / mp.sqrt(3) if sigma is None else mp.mpf(sigma)
        H = mp.mpf(hh)

        def g(vv):
            c, sqG = self.half_cos(vv, H)
            c0, _ = self.half_cos(vv, 0)
            return ((c - c0) / H) ** 2 * sqG

        return B * sigma / 2 * H**2 * mp.quad(g, list(self.s.v_range))


@pytest.fixture(scope="session")
def mp_fold_u3(fold_u3: gs.GoursatSurface) -> MpFold:
    return MpFold(fold_u3, 0)


@pytest.mark.parametrize("frac", [1e-12, 0.01, 0.2, 0.7, 0.995])
def test_fold_energy_fold_u3_against_mpmath(fold_u3, mp_fold_u3, frac):
    hh = frac * fold_u3.h_max
    with mp.workdps(30):
        want = mp_fold_u3.energy(hh)
    got = fold_u3.fold_energy(hh, rtol=1e-12)
    err = float(abs(got - want) / want)
    assert err < 1e-10, f"fold_u3 fold energy h={hh!r}: {got!r} vs mpmath {want} (rel {err:.3g})"
    assert fold_u3.fold_energy(0.0) == 0.0


@pytest.mark.parametrize("hh", [1e-8, 0.1, 0.45])
def test_fold_energy_banana_against_mpmath(banana, hh):
    with mp.workdps(30):
        want = MpFold(banana, 0).energy(hh)
    got = banana.fold_energy(hh, rtol=1e-12)
    err = float(abs(got - want) / want)
    assert err < 1e-10, f"banana fold energy h={hh!r}: {got!r} vs mpmath {want} (rel {err:.3g})"


@pytest.mark.slow
def test_bending_fold_u3_against_mpmath(fold_u3, ref_of):
    """mpmath at 20 digits, tensor Gauss-Legendre with 48 x 48 nodes on each u panel [0, 1], [1, 2].

    (mp.quad(..., method="gauss-legendre") over the same panels needs degree 5,
    6.5 s, and its error estimate is unusable: 1e-23 reported, 5e-11 actual.)
    Measured with the same rule in double: 40 nodes 8e-10, 48 nodes 5e-11 relative;
    the density has a complex singularity near the real domain (H^2 - K min 0.0025).
    """
    ref = ref_of(fold_u3)
    hh = 0.2
    with mp.workdps(20):
        x, wq = mp.gauss_quadrature(48, "legendre")
        H, nu = mp.mpf(hh), mp.mpf(NU)
        tot = {"paper": mp.mpf(0), "koiter": mp.mpf(0)}
        br = ref.breaks()
        assert br == (0.0, 1.0, 2.0)
        c, d = (mp.mpf(t) for t in fold_u3.v_range)
        vs = [(c + d) / 2 + (d - c) / 2 * t for t in x]
        for a, b in zip(br[:-1], br[1:]):
            fn = ref.fn(0, _eps_of(fold_u3, 0.5 * (a + b)), "mpmath")
            a, b = mp.mpf(a), mp.mpf(b)
            for xi, wi in zip(x, wq):
                uu = (a + b) / 2 + (b - a) / 2 * xi
                for vj, wj in zip(vs, wq):
                    r = fn(uu, vj, H)
                    wt = wi * wj * (b - a) * (d - c) / 4
                    tot["paper"] += wt * paper_density(r, nu, sqrt=mp.sqrt, clamp=lambda t: max(t, 0))
                    tot["koiter"] += wt * koiter_density(r, nu)
    for model, want in tot.items():
        got = fold_u3.bending_energy(hh, rtol=1e-12, model=model)
        err = float(abs(got - want) / want)
        assert err < 1e-8, f"fold_u3 {model} h={hh}: {got!r} vs mpmath {want} (rel {err:.3g})"


# ============================================================ 4. similarity law
def test_similarity_law(fold_u3, scaled_family):
    """U1, U2 -> s U1, s U2, V2 -> s V2, h -> s^2 h maps S to s S (U3 and V1 unchanged):
    f -> s f, theta_u and V1 + U3 unchanged, z' -> s z', so S_u, S_v -> s S_u, s S_v.
    Then bending energy is unchanged and fold energy is multiplied by s.
    """
    base = scaled_family
    sim = base.with_params(a=SCALE)
    assert math.isclose(sim.h_max, SCALE**2 * base.h_max, rel_tol=1e-13)
    for hh in (0.2, 1.0):
        eb, ef = base.bending_energy(hh, rtol=1e-12), base.fold_energy(hh, rtol=1e-12)
        # the family at a = c = 1 is fold_u3 written differently
        assert _rel(eb, fold_u3.bending_energy(hh, rtol=1e-12)) < 1e-12
        assert _rel(ef, fold_u3.fold_energy(hh, rtol=1e-12)) < 1e-12
        sb, sf = sim.bending_energy(SCALE**2 * hh, rtol=1e-12), sim.fold_energy(SCALE**2 * hh, rtol=1e-12)
        assert _rel(sb, eb) < 1e-10, f"h={hh}: bending {sb!r} at s^2 h vs {eb!r}"
        assert _rel(sf, SCALE * ef) < 1e-10, f"h={hh}: fold {sf!r} at s^2 h vs s * {ef!r}"
        kb = sim.bending_energy(SCALE**2 * hh, rtol=1e-12, model="koiter")
        assert _rel(kb, base.bending_energy(hh, rtol=1e-12, model="koiter")) < 1e-10


def test_scaling_U3_too_is_not_a_similarity(scaled_family):
    """Scaling U3 as well (S_u = (V1 + s U3) s Gamma) is not a similarity: the bending energy changes
    (measured -35 % at h = 0.2).  The normals do not see the factor V1 + U3 (> 0 here), nor does
    sqrt(G), so the fold energy still scales by s."""
    base = scaled_family
    both = base.with_params(a=SCALE, c=SCALE)
    hh = 0.2
    eb = base.bending_energy(hh, rtol=1e-10)
    assert _rel(both.bending_energy(SCALE**2 * hh, rtol=1e-10), eb) > 1e-2
    assert _rel(both.fold_energy(SCALE**2 * hh, rtol=1e-12), SCALE * base.fold_energy(hh, rtol=1e-12)) < 1e-10


# ======================================================== 5. Koiter vs paper
def test_koiter_equals_paper_when_frame_does_not_rotate(origin_circle):
    s = origin_circle
    uu, vv = (x.ravel() for x in np.meshgrid(np.linspace(*s.u_range, 201), np.linspace(*s.v_range, 201), indexing="ij"))
    E, F, G = s.first_form(uu, vv)
    assert np.max(np.abs(F) / np.sqrt(E * G)) < 1e-14
    L0, M0, N0 = s.second_form(uu, vv, 0.0)
    for hh in (0.1, 0.3):
        L, M, N = s.second_form(uu, vv, hh)
        assert np.max(np.abs(M)) == 0.0 and np.max(np.abs(M0)) == 0.0
        # No crossing: at every grid point the u-line curvature L/E is on the same side of the
        # v-line curvature N/G at h as at 0 (k1 is the same coordinate line's curvature in both
        # states), with a margin.  (Both flip sign across the fold, where L, N change sign.)
        gap, gap0 = L / E - N / G, L0 / E - N0 / G
        scale = np.max(np.abs(np.concatenate([L / E, N / G])))
        assert np.min(np.abs(gap)) > 1e-2 * scale and np.min(np.abs(gap0)) > 1e-2 * scale
        assert np.all(np.sign(gap) == np.sign(gap0))
        for nu in (NU, -0.5):
            p = s.bending_energy(hh, nu=nu, rtol=1e-12)
            k = s.bending_energy(hh, nu=nu, rtol=1e-12, model="koiter")
            assert _rel(k, p) < 1e-10, f"origin circle h={hh} nu={nu}: koiter {k!r} vs paper {p!r}"


def test_koiter_differs_from_paper_on_banana(banana):
    uu = np.linspace(*banana.u_range, 101)[1:-1]
    _, F, _ = banana.first_form(uu, np.full_like(uu, 0.5))  # F = (V1 + U3) f f_u V1', and V1'(0) = 0
    assert np.max(np.abs(F)) > 1e-2
    p = banana.bending_energy(0.1, rtol=1e-10)
    k = banana.bending_energy(0.1, rtol=1e-10, model="koiter")
    assert _rel(k, p) > 1e-3, f"banana: koiter {k!r} vs paper {p!r} should differ"


# ================================================= 6. fold at a zero of w
def test_tangent_fold_rest_angle_is_zero(banana):
    (uf,) = banana.folds
    assert any(abs(uf - t) < 1e-12 for t in banana.tangency_points())
    vv = np.linspace(*banana.v_range, 41)
    assert np.all(banana.fold_angle(0, vv, 0.0) == 0.0)


@pytest.mark.parametrize("hh", [1e-8, 0.1, 0.5])
def test_tangent_fold_energy_against_fold_angle(banana, hh):
    """E_fo = B sigma/2 int (cos(alpha/2) - 1)^2 sqrt(G) dv, with cos(alpha/2) - 1 = -2 sin^2(alpha/4)
    (the same number, without the cancellation at small alpha)."""
    (uf,) = banana.folds

    def g(vv: float) -> float:
        alpha = float(banana.fold_angle(0, vv, hh))
        G = float(banana.first_form(uf, vv)[2])
        return (2 * math.sin(alpha / 4) ** 2) ** 2 * math.sqrt(G)

    val, _ = integrate.quad(g, *banana.v_range, epsabs=0.0, epsrel=1e-12, limit=200)
    want = 0.5 * SIGMA * val
    got = banana.fold_energy(hh, rtol=1e-12)
    assert _rel(got, want) < 1e-9, f"banana tangent fold h={hh!r}: {got!r} vs quad {want!r}"
    assert _rel(banana.total_energy(hh, rtol=1e-12), banana.bending_energy(hh, rtol=1e-12) + got) < 1e-14


def test_kronrod_panels_converge_at_high_order(plain: gs.GoursatSurface) -> None:
    """Fixed tensor GK15 panels, refined uniformly: the error of the plain shell's E_b(0.3) falls at a fitted
    order that grows with refinement (5.9, then 8.6 measured: the integrand is analytic, so convergence is
    faster than any fixed algebraic order).

    The reference is the adaptive value at rtol = 1e-13 (itself checked against dblquad above).
    """
    import numpy as np

    from goursat_sym.runtime.cubature import evaluate_tensor
    from goursat_sym.runtime.energy import density_weights
    from goursat_sym.runtime.integrals import grid_density

    h = 0.3
    ref = plain.bending_energy(h, rtol=1e-13)
    sizes, errs = [], []
    for m in (1, 2, 4):
        ub = np.linspace(*plain.u_range, m + 1)
        vb = np.linspace(*plain.v_range, m + 1)
        fn = grid_density(plain.compiled, h, "bending", density_weights("paper", 0.3), "bending density")
        cells, _ = evaluate_tensor(fn, ub, vb)
        sizes.append(1.0 / m)
        errs.append(abs(cells.q.sum() - ref) / ref)
    first = np.polyfit(np.log(sizes[:2]), np.log(errs[:2]), 1)[0]
    second = np.polyfit(np.log(sizes[1:]), np.log(errs[1:]), 1)[0]
    assert first > 5 and second > 8 and second > first, (errs, first, second)
    assert errs[-1] < 1e-10
