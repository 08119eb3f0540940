"""The vectorised drivers against the libm point-by-point kernels and mpmath: accuracy is not traded.

Each vectorised family has a vectorised driver (hoisted parameter-only
values, vecmath sin/cos, blocks per piece) and ``<family>_exact``: the same
expressions point by point with libm, as the kernels were before the
vectorised drivers (the other families' drivers are that libm code).  On random points of every piece, at the extremes
(h = 1e-12, h = h_max (1 - 1e-9), u on junctions and folds from both sides,
v at the ends of v_range) every output agrees with the libm kernel to 1e-14
relative; where it does not (values that are small against the other
outputs of their row, formed by cancellation), both are compared with a
40-digit mpmath evaluation of the same expressions, and the vectorised
value's error is within 1e-14 of the row's largest magnitude.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from benchmarks.cases import param_symbols
from goursat_sym.codegen.fragments import jet_definitions
from goursat_sym.kernelspec import FAMILIES
from goursat_sym.model.families import banana_surface
from goursat_sym.symbolic import derive
from goursat_sym.symbolic.expressions import family_expressions
from goursat_sym.symbolic.symbols import eps, h, u, v

_NO_LOC = (np.empty(0), np.empty(0, dtype=np.int64))
REL = 1e-14


@pytest.fixture(scope="module")
def surface():
    s0 = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    return banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, folds=(s0.tangency_points()[1],))


def _points(s, k: int, rng: np.random.Generator, n: int = 120):
    """Random and extreme points of piece k: (u, v, h, sign) arrays."""
    a, b = s.compiled.piece_ranges[k]
    va, vb = s.v_range
    uu = np.concatenate([rng.uniform(a, b, n), [a, b], [f for f in s.folds if a <= f <= b]])
    vv = np.concatenate([rng.uniform(va, vb, n - 4), [va, vb, va * (1 - 1e-12), vb * (1 - 1e-12)]])
    m = min(uu.size, vv.size)
    uu, vv = uu[:m], vv[:m]
    hh = np.full(m, 0.3)
    hh[: m // 3] = 1e-12
    hh[m // 3 : 2 * m // 3] = s.h_max * (1 - 1e-9)
    sg = rng.choice([-1.0, 1.0], m)
    return uu, vv, hh, sg


def _run(s, family: str, k: int, args: list[np.ndarray]):
    fam = FAMILIES[family]
    n = args[0].size
    outs = []
    for exact in (False, True):
        out = np.empty((len(fam.outputs), n))
        fn = s.kernels.driver(family, exact=exact)
        if fam.axis == "v":
            fn(*args, s.param_values, out, 0, n)
        else:
            fn(np.full(n, k, dtype=np.int64), *args, s.param_values, out, 0, n, *_NO_LOC)
        outs.append(out)
    return outs


_MP: dict = {}


def _mp_values(s, family: str, k: int, point: dict) -> list:
    """The family's outputs at ``point`` in 40-digit mpmath: the jets of piece k evaluated from their
    expressions, then the family's expressions in the jets (substituting the jets instead gives the
    same function, but lambdify then prints each piece's whole tree)."""
    if (family, k) not in _MP:
        piece = s.pieces[k]
        pv = param_symbols(s)
        jets = {j: e.xreplace(pv) for j, e in jet_definitions((piece.U1, piece.U2, piece.U3), s.V1, s.V2).items()}
        outputs = family_expressions(family, u3_zero=bool(sp.sympify(piece.U3) == 0))
        assert {x for e in outputs for x in e.free_symbols} <= {*jets, h, eps, derive.tau}
        jet_values = sp.lambdify((u, v), list(jets.values()), "mpmath")
        values = sp.lambdify((*jets, h, eps, derive.tau), outputs, "mpmath")
        _MP[family, k] = lambda uu, vv, hh, ee, tt: values(*jet_values(uu, vv), hh, ee, tt)
    return _MP[family, k](*(mp.mpf(point.get(x, 0.0)) for x in ("u", "v", "h", "eps", "tau")))


# the sensitivity families in the parameters: tests/test_gradients_energy.py (their expressions need the chain rule)
@pytest.mark.parametrize("family", [f for f in FAMILIES if FAMILIES[f].wrt != "params"])
def test_vectorised_driver_matches_libm_kernel_or_mpmath(surface, family: str) -> None:
    fam = FAMILIES[family]
    rng = np.random.default_rng(7)
    pieces = range(1) if fam.axis == "v" else range(len(surface.pieces))
    mp.mp.dps = 40
    off_total = finite_total = 0
    for k in pieces:
        uu, vv, hh, sg = _points(surface, k, rng)
        by_name = {"u": uu, "v": vv, "h": hh, "eps": sg, "tau": sg}
        args = [by_name[a] for a in fam.args]
        new, old = _run(surface, family, k, args)
        fin = np.isfinite(old)
        assert np.array_equal(np.isfinite(new), fin)
        scale = np.where(fin, np.abs(old), 0.0).max(axis=0)  # the row's largest magnitude
        off = fin & (np.abs(new - old) > REL * np.abs(old))
        off_total += int(off.sum())
        finite_total += int(fin.sum())
        for q, i in np.argwhere(off)[:40]:
            ref = _mp_values(surface, family, k, {a: float(by_name[a][i]) for a in fam.args})[q]
            err = abs(mp.mpf(float(new[q, i])) - ref)
            assert err <= REL * max(abs(ref), scale[i]), (family, k, q, i, float(err), float(ref), scale[i])
    # the mpmath branch is rare: most values agree with libm's to 1e-14 relative (measured: <= 1.2 % per piece)
    assert off_total <= 0.05 * finite_total, (off_total, finite_total)


def test_large_arguments_fall_back_to_libm_bit_for_bit() -> None:
    """A sin/cos argument beyond vecmath.XMAX: the driver reports it and the call is rerun with libm."""
    from goursat_sym.model.surface import GoursatSurface
    from goursat_sym.runtime.vecmath import XMAX

    s = GoursatSurface(
        U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2 * XMAX + 10), v_range=(-1, 1)
    )
    c = s.compiled
    uu = np.array([0.5, 1.5, XMAX + 1.0, 2 * XMAX])
    vv = np.array([0.1, -0.2, 0.3, 0.4])
    got = np.column_stack(s.curvatures(uu, vv, 0.2))
    ref = np.empty((4, 4))
    eps = c.structure.eps_at(uu)
    c.kernels.driver("curvature", exact=True)(
        c.piece_index(uu), uu, vv, np.array([0.2]), eps, c.param_values, ref, 0, 4, *_NO_LOC
    )
    assert np.array_equal(got, ref.T)
    small = np.column_stack(s.curvatures(uu[:2], vv[:2], 0.2))  # no fallback: the vectorised sin/cos
    np.testing.assert_allclose(small, ref.T[:2], rtol=1e-14)
