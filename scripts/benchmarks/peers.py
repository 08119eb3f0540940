"""The energy peers: what a user would write with ``sympy.lambdify`` and SciPy instead of goursat_sym.

The bending density per piece and the fold integrand's parts, lambdified for
``math`` (scalar calls from ``nquad``) and for NumPy (the trapezoid grid), with
their pointwise agreement against the compiled integrands.
"""

from __future__ import annotations

import bisect
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from goursat_sym.model.surface import GoursatSurface
from goursat_sym.runtime.energy import _fold_integrand
from goursat_sym.runtime.profile import piece_index
from goursat_sym.symbolic.symbols import eps, h, u, v

from .cases import NU, SIGMA, density
from .common import Report, rel1d
from .expressions import family_exprs

__all__ = [
    "DENSITY_TOL",
    "Peers",
    "build_peers",
    "fold_scalar",
    "fold_vector",
    "density_np",
    "density_math",
    "check_peers",
    "nquad_energy",
    "trapezoid_energy",
]

#: Agreement of the lambdified bending density / fold integrand with the compiled ones (max|a-b| / max|b|).
DENSITY_TOL = 1e-10


@dataclass
class Peers:
    """Lambdified integrands (what a user would write): bending density per piece, fold normals, G."""

    s: GoursatSurface
    bend_math: list[Callable[..., float]]
    bend_np: list[Callable[..., Any]]
    fold: list[dict[str, Any]]
    build_s: float


def build_peers(s: GoursatSurface) -> Peers:
    """``sympy.lambdify`` (cse=True) of the bending density and of the fold integrand's parts."""
    import sympy as sp

    t0 = time.perf_counter()
    bm, bn = [], []
    for k in range(len(s.pieces)):
        eb = family_exprs(s, k, "bending")
        dens = 2 * (1 + NU) * eb[0] + 2 * (1 - NU) * eb[1]
        bm.append(sp.lambdify((u, v, h, eps), dens, "math", cse=True))
        bn.append(sp.lambdify((u, v, h, eps), dens, "numpy", cse=True))
    st = s.structure
    folds = []
    for uf in s.folds:
        x = np.array([uf])
        kl, kr = int(piece_index(s.junctions, x, side="left")[0]), int(piece_index(s.junctions, x)[0])
        il = int(np.clip(st.interval(x) - 1, 0, len(st.eps) - 1)[0])
        ir = int(st.interval(x)[0])
        sides = []
        for k, e in ((kl, float(st.eps[il])), (kr, float(st.eps[ir]))):
            nd = family_exprs(s, k, "normal_delta")
            sides.append(
                (
                    sp.lambdify((u, v, h, eps), nd, "math", cse=True),
                    sp.lambdify((u, v, h, eps), nd, "numpy", cse=True),
                    e,
                )
            )
        G = family_exprs(s, kr, "forms")[2]
        folds.append(
            {
                "u": float(uf),
                "sides": sides,
                "G_math": sp.lambdify((u, v, h, eps), G, "math"),
                "G_np": sp.lambdify((u, v, h, eps), G, "numpy"),
                "eps_r": float(st.eps[ir]),
            }
        )
    return Peers(s, bm, bn, folds, time.perf_counter() - t0)


def fold_scalar(fd: dict[str, Any], v: float, h: float) -> float:
    """(cos(alpha/2) - cos(alpha0/2))^2 sqrt(G) at one v (the formula of ``energy._fold_integrand``)."""
    (fl, _, el), (fr, _, er) = fd["sides"]
    a, b = fl(fd["u"], v, h, el), fr(fd["u"], v, h, er)
    m0 = [a[i] + b[i] for i in range(3)]
    dm = [a[i + 3] + b[i + 3] for i in range(3)]
    m = [m0[i] + dm[i] for i in range(3)]
    den = math.sqrt(sum(x * x for x in m)) + math.sqrt(sum(x * x for x in m0))
    dc = sum(dm[i] * (m[i] + m0[i]) for i in range(3)) / (2 * den) if den > 0 else 0.0
    return dc * dc * math.sqrt(fd["G_math"](fd["u"], v, 0.0, fd["eps_r"]))


def fold_vector(fd: dict[str, Any], v: np.ndarray, h: float) -> np.ndarray:
    """:func:`fold_scalar` on an array of v (NumPy lambdified parts)."""
    (_, fl, el), (_, fr, er) = fd["sides"]
    uu, hh = np.full(v.shape, fd["u"]), np.full(v.shape, h)
    a = np.column_stack([np.broadcast_to(x, v.shape) for x in fl(uu, v, hh, np.full(v.shape, el))])
    b = np.column_stack([np.broadcast_to(x, v.shape) for x in fr(uu, v, hh, np.full(v.shape, er))])
    m0, dm = a[:, :3] + b[:, :3], a[:, 3:] + b[:, 3:]
    m = m0 + dm
    den = np.linalg.norm(m, axis=1) + np.linalg.norm(m0, axis=1)
    dc = np.where(den > 0, np.einsum("ij,ij->i", dm, m + m0) / np.where(den > 0, 2 * den, 1.0), 0.0)
    G = np.broadcast_to(fd["G_np"](uu, v, np.zeros(v.shape), np.full(v.shape, fd["eps_r"])), v.shape)
    return dc**2 * np.sqrt(G)


def density_np(peers: Peers, uu: np.ndarray, vv: np.ndarray, h: float, chunk: int = 65_536) -> np.ndarray:
    """The lambdified bending density on points (piece and eps by u, as the integrator; chunked for memory)."""
    s = peers.s
    out = np.empty(uu.shape)
    for lo in range(0, uu.size, chunk):
        u_, v_ = uu[lo : lo + chunk], vv[lo : lo + chunk]
        pid, e = piece_index(s.junctions, u_), s.structure.eps_at(u_)
        o = out[lo : lo + chunk]
        for k, f in enumerate(peers.bend_np):
            m = pid == k
            if m.any():
                o[m] = np.broadcast_to(f(u_[m], v_[m], np.full(int(m.sum()), h), e[m]), (int(m.sum()),))
    return out


def density_math(peers: Peers, h: float, count: list[int] | None = None) -> Callable[[float, float], float]:
    """The scalar bending density f(u, v) that nquad integrates (piece and eps looked up by ``bisect``).

    ``count[0]`` is incremented once per call when ``count`` is given.
    """
    s = peers.s
    st = s.structure
    junc, br, eps_ = list(s.junctions), st.breaks.tolist(), st.eps.tolist()
    funcs = peers.bend_math
    calls = [0] if count is None else count

    def f(u: float, v: float) -> float:
        calls[0] += 1
        k = bisect.bisect_right(junc, u)
        i = min(max(bisect.bisect_right(br, u) - 1, 0), len(eps_) - 1)
        return funcs[k](u, v, h, eps_[i])

    return f


def check_peers(peers: Peers, h: float, seed: int, rep: Report) -> None:
    """Pointwise agreement of the lambdified integrands with goursat_sym's compiled ones."""
    s = peers.s
    rng = np.random.default_rng(seed)
    uu, vv = rng.uniform(*s.u_range, 4000), rng.uniform(*s.v_range, 4000)
    mine, ref = density_np(peers, uu, vv, h), density(s, uu, vv, h, NU)
    f = density_math(peers, h)
    scalar = np.array([f(a, b) for a, b in zip(uu[:500], vv[:500])])
    rep.check(
        f"bending density at h={h:g}: lambdified NumPy vs compiled (4000 random points)", rel1d(mine, ref), DENSITY_TOL
    )
    rep.check(
        f"bending density at h={h:g}: lambdified math (nquad's) vs compiled (500 points)",
        rel1d(scalar, ref[:500]),
        DENSITY_TOL,
    )
    for i, fd in enumerate(peers.fold):
        v = rng.uniform(*s.v_range, 500)
        ref_f = _fold_integrand(s.compiled, i, v, h)
        rep.check(
            f"fold {i} integrand at h={h:g}: lambdified NumPy vs compiled",
            rel1d(fold_vector(fd, v, h), ref_f),
            DENSITY_TOL,
        )
        sc = np.array([fold_scalar(fd, x, h) for x in v[:100]])
        rep.check(f"fold {i} integrand at h={h:g}: lambdified math vs compiled", rel1d(sc, ref_f[:100]), DENSITY_TOL)


def nquad_energy(peers: Peers, h: float, epsrel: float) -> tuple[float, int, int]:
    """Bending by ``nquad`` (u inner, the same u breakpoints) plus each fold by ``quad``; value, evaluations, warnings.

    ``epsabs=0`` so that ``epsrel`` alone sets the accuracy (the default
    1.5e-8 absolute would cap the relative accuracy of the h = 1e-4 energy,
    0.07, at 2e-7); ``limit=200`` subintervals per level as in the tradeoff benchmark.
    """
    from scipy import integrate

    s = peers.s
    br = s.structure.breaks.tolist()
    count = [0]
    f = density_math(peers, h, count)
    opts = {"epsrel": epsrel, "epsabs": 0.0, "limit": 200}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        vb, _ = integrate.nquad(f, [s.u_range, s.v_range], opts=[{"points": br[1:-1], **opts}, opts])
        vf = 0.0
        for fd in peers.fold:
            q, _ = integrate.quad(
                lambda v, fd=fd: fold_scalar(fd, v, h),
                *s.v_range,
                epsrel=epsrel,
                epsabs=0.0,
                limit=200,
                full_output=False,
            )
            vf += 0.5 * SIGMA * q
    return vb + vf, count[0], len(caught)


def trapezoid_energy(peers: Peers, h: float, n: int) -> float:
    """Bending on a uniform n x n grid plus each fold on the same n v nodes, trapezoid rule (NumPy lambdified)."""
    from scipy import integrate

    s = peers.s
    uu, vv = np.linspace(*s.u_range, n), np.linspace(*s.v_range, n)
    U, V = np.meshgrid(uu, vv, indexing="ij")
    F = density_np(peers, U.ravel(), V.ravel(), h).reshape(n, n)
    e = integrate.trapezoid(integrate.trapezoid(F, vv, axis=1), uu)
    for fd in peers.fold:
        e += 0.5 * SIGMA * integrate.trapezoid(fold_vector(fd, vv, h), vv)
    return float(e)
