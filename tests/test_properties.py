"""Property-based tests (Hypothesis, bounded example counts) over the banana space and random profiles.

Random user profiles are random members of ``nan_probe.RANDOM_FAMILY`` (a
parametrised trigonometric profile with U3 = t u and 0-2 folds on grid lines),
so one generated module serves every example.  Each property is an identity of
the geometry, not a stored number: K(h) = K(0) (Gauss), E_b >= 0, E_fold >= 0,
E(0) = 0, eps -> -eps changes nothing, the similarity law, and mesh edge lengths
preserved to second order.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from nan_probe import banana_calls, classify, draw_point, draw_profile, random_family, surface_calls
from test_invariants import _edge_discrepancy

import goursat_sym as gs
from goursat_sym.errors import GoursatError
from goursat_sym.model.families.banana import Banana

SETTINGS = settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
RTOL = 1e-9


@pytest.fixture(scope="module")
def family() -> gs.GoursatSurface:
    return random_family()


@st.composite
def bananas(draw: st.DrawFn) -> Banana:
    alpha1 = draw(st.floats(0.45, 1.2))
    args = dict(
        R1=draw(st.floats(0.5, 2.0)),
        alpha1=alpha1,
        alpha2=draw(st.floats(0.2, 1.0)) * alpha1,
        b=draw(st.floats(0.5, 2.0)),
        c=draw(st.floats(4.0, 20.0)),
        d=draw(st.floats(4.0, 30.0)),
        v0=draw(st.floats(0.5, 1.2)),
        fold=draw(st.sampled_from(["none", "jun1", "jun2", "tangent"])),
    )
    try:
        return gs.banana(**args)
    except GoursatError:
        assume(False)
        raise


def _profile(family: gs.GoursatSurface, seed: int) -> gs.GoursatSurface:
    s = draw_profile(family, np.random.default_rng(seed))
    assume(s is not None)
    assert s is not None
    return s


def _hs(s: gs.GoursatSurface, seed: int) -> list[float]:
    rng = np.random.default_rng(seed)
    return [float(s.h_max * x) for x in (rng.uniform(0.01, 0.3), rng.uniform(0.3, 0.95))]


def _check_gauss(s: gs.GoursatSurface, seed: int) -> None:
    rng = np.random.default_rng(seed)
    u, v, _ = draw_point(s, rng, n=16)
    c0 = s.curvatures(u, v, 0.0)
    for h in _hs(s, seed):
        c = s.curvatures(u, v, h)
        scale = np.maximum(1.0, np.maximum(c.k1**2, c.k2**2) + np.maximum(c0.k1**2, c0.k2**2))
        assert np.max(np.abs(c.K - c0.K) / scale) < 1e-10, (h, c.K, c0.K)


def _check_energies(s: gs.GoursatSurface, seed: int) -> None:
    assert s.bending_energy(0.0) == 0.0
    if s.folds:
        assert s.fold_energy(0.0) == 0.0
    f = s.flipped()
    for h in _hs(s, seed):
        eb = s.bending_energy(h, rtol=RTOL)
        assert eb >= 0.0 and math.isclose(f.bending_energy(h, rtol=RTOL), eb, rel_tol=1e-11, abs_tol=1e-300)
        if s.folds:
            ef = s.fold_energy(h, rtol=RTOL)
            assert ef >= 0.0 and math.isclose(f.fold_energy(h, rtol=RTOL), ef, rel_tol=1e-11, abs_tol=1e-300)


# ------------------------------------------------------------------- no NaN
@SETTINGS
@given(seed=SEEDS)
def test_no_silent_nan(family: gs.GoursatSurface, seed: int) -> None:
    rng = np.random.default_rng(seed)
    s = _profile(family, seed)
    bn = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold=["none", "tangent"][seed % 2])
    for name, fn in surface_calls(s, rng) + surface_calls(bn.surface, rng) + banana_calls(bn, rng):
        outcome, msg = classify(fn)
        assert outcome in ("finite", "inf") or outcome.startswith("typed:"), f"{name}: {outcome}: {msg}"
        if outcome == "typed:NonFiniteError":  # says where
            assert any(k in msg for k in ("(u, v, h)=", "x=", "unresolved in")), msg


# ------------------------------------------------------------- random profiles
@SETTINGS
@given(seed=SEEDS)
def test_profile_gauss_curvature_is_invariant(family: gs.GoursatSurface, seed: int) -> None:
    _check_gauss(_profile(family, seed), seed)


@SETTINGS
@given(seed=SEEDS)
def test_profile_energies(family: gs.GoursatSurface, seed: int) -> None:
    _check_energies(_profile(family, seed), seed)


@SETTINGS
@given(seed=SEEDS, scale=st.floats(0.25, 4.0))
def test_profile_scale_law(family: gs.GoursatSurface, seed: int, scale: float) -> None:
    """U1, U2 -> s U1, s U2 and V2 -> s V2 (the family's factor a), h -> s^2 h: E_b unchanged, E_fold x s."""
    s = _profile(family, seed)
    big = s.with_params(a=scale)
    assert math.isclose(big.h_max, scale**2 * s.h_max, rel_tol=1e-12)
    for h in _hs(s, seed):
        assert math.isclose(big.bending_energy(scale**2 * h, rtol=1e-11), s.bending_energy(h, rtol=1e-11), rel_tol=1e-9)
        if s.folds:
            assert math.isclose(
                big.fold_energy(scale**2 * h, rtol=1e-11), scale * s.fold_energy(h, rtol=1e-11), rel_tol=1e-9
            )


@settings(SETTINGS, max_examples=6)
@given(seed=SEEDS)
def test_profile_mesh_is_isometric_to_second_order(family: gs.GoursatSurface, seed: int) -> None:
    """Folds lie on grid lines of both meshes (k/32 of the range), so no edge crosses a crease."""
    s = _profile(family, seed)
    h = _hs(s, seed)[1]
    coarse, fine = _edge_discrepancy(s, h, 33), _edge_discrepancy(s, h, 65)
    assert fine < 1e-3 and fine <= 0.4 * coarse, (coarse, fine)  # order >= 1.3 from 32 to 64 intervals


# ------------------------------------------------------------------- bananas
@SETTINGS
@given(bn=bananas(), seed=SEEDS)
def test_banana_gauss_curvature_is_invariant(bn: Banana, seed: int) -> None:
    _check_gauss(bn.surface, seed)


@SETTINGS
@given(bn=bananas(), seed=SEEDS)
def test_banana_energies(bn: Banana, seed: int) -> None:
    _check_energies(bn.surface, seed)


@settings(SETTINGS, max_examples=6)
@given(bn=bananas(), seed=SEEDS, scale=st.floats(0.25, 4.0))
def test_banana_scale_law(bn: Banana, seed: int, scale: float) -> None:
    """R1 -> s R1 scales U1, U2 and the arc length u; d -> s d scales V2 (V1 = c cos v fixed); h -> s^2 h.

    The deformed shell is then the old one scaled by s, so the bending energy
    (integral of curvature squared over area) is unchanged and the fold energy
    (an integral along the crease) grows by s.
    """
    big = gs.banana(scale * bn.R1, bn.alpha1, bn.alpha2, bn.b, bn.c, scale * bn.d, bn.v0, fold=bn.fold)
    assert math.isclose(big.h_max, scale**2 * bn.h_max, rel_tol=1e-12)
    for h in _hs(bn.surface, seed):
        assert math.isclose(
            big.surface.bending_energy(scale**2 * h, rtol=1e-11), bn.surface.bending_energy(h, rtol=1e-11), rel_tol=1e-9
        )
        if bn.surface.folds:
            assert math.isclose(
                big.surface.fold_energy(scale**2 * h, rtol=1e-11),
                scale * bn.surface.fold_energy(h, rtol=1e-11),
                rel_tol=1e-9,
            )


def _aligned_edge_discrepancy(s: gs.GoursatSurface, h: float, counts: np.ndarray, nv: int) -> float:
    """Max relative change of edge length, rest to h, on a grid whose u lines include every break.

    ``counts[k]`` uniform subintervals between consecutive ``s.structure.breaks``
    (junctions, folds, tangency points), ``nv - 1`` in v; edges along u, along v
    and one diagonal per cell, so no edge crosses a junction or a crease.
    """
    br = s.structure.breaks
    uu = np.unique(np.concatenate([np.linspace(a, b, m + 1) for a, b, m in zip(br[:-1], br[1:], counts)]))
    vv = np.linspace(*s.v_range, nv)
    U, V = np.meshgrid(uu, vv, indexing="ij")
    X0, X1 = (s.points(U.ravel(), V.ravel(), x).reshape(*U.shape, 3) for x in (0.0, h))
    d = 0.0
    for sl_a, sl_b in (
        ((slice(1, None), slice(None)), (slice(None, -1), slice(None))),
        ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
        ((slice(1, None), slice(1, None)), (slice(None, -1), slice(None, -1))),
    ):
        l0 = np.linalg.norm(X0[sl_a] - X0[sl_b], axis=-1)
        l1 = np.linalg.norm(X1[sl_a] - X1[sl_b], axis=-1)
        d = max(d, float(np.max(np.abs(l1 - l0) / l0)))
    return d


@settings(SETTINGS, max_examples=6)
@given(bn=bananas(), seed=SEEDS)
def test_banana_mesh_is_isometric_to_second_order(bn: Banana, seed: int) -> None:
    """Meshes with grid lines on the junctions and the fold; halving every cell must cut the edge-length change."""
    s = bn.surface
    h = _hs(s, seed)[1]
    br = s.structure.breaks
    counts = np.maximum(1, np.round(64 * np.diff(br) / (br[-1] - br[0]))).astype(int)
    coarse = _aligned_edge_discrepancy(s, h, counts, 65)
    fine = _aligned_edge_discrepancy(s, h, 2 * counts, 129)
    # order >= 1.15 (2 expected; 55 random bananas off-line: ratio 0.26-0.36 at these sizes, pre-asymptotic
    # higher at 32 -> 64 cells near h_max and beside short intervals)
    assert fine < 0.02 and fine <= 0.45 * coarse, (coarse, fine)
